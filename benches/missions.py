"""Missions over seeded worlds, audited against the true world (rascal_nav.campaign):
collisions and tip-overs from the true trajectory, moves into cells the rover's own map
held lethal, reachable goals reached, rocks collected per 10 minutes of mission clock,
and the wall-clock speed (issue 6: a 10-minute mission in at most 30 s).

    .venv/bin/python benches/missions.py [--seeds 3] [--duration 600] [--scenarios ...]

`make evaluate` runs the full check (20 missions of 10 minutes per scenario).

First, one 10-minute mission alone (rockyard, seed 1, not recorded), timed beside the
figure the same measurement gave before the navigator became a component (commit
d9a8f50, the mission loop with its guard in numpy): the ratio is quoted, not a unit.
"""

from __future__ import annotations

import argparse
import time

from rascal_nav import campaign, mission

#: One mission alone (rockyard, seed 1, 600 s) at d9a8f50, the commit before the
#: navigator split: `rascal_nav.mission.run("rockyard", 1, 600)` timed as below, on this
#: project's 2-core machine.
BEFORE_S, BEFORE_COMMIT = 23.2, "d9a8f50"


def one_alone(duration_s: float) -> None:
    t0 = time.perf_counter()
    r = mission.run("rockyard", 1, duration_s)
    wall = time.perf_counter() - t0
    lat = r.summary["latency_ms"]
    print(
        f"one {duration_s:.0f} s mission alone (rockyard seed 1): {wall:.1f} s wall "
        f"({duration_s / wall:.0f}x real time); {BEFORE_COMMIT}: {BEFORE_S:.1f} s "
        f"-> {BEFORE_S / wall:.2f}x; sensor-to-command per tick p50 {lat['p50']:.2f} ms, "
        f"p99 {lat['p99']:.1f} ms, max {lat['max']:.0f} ms"
    )


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--scenarios", nargs="+", default=["rockyard", "mars", "moon"])
    ap.add_argument("--jobs", type=int, default=None)
    args = ap.parse_args()
    one_alone(args.duration)
    results = campaign.run(args.scenarios, range(1, args.seeds + 1), args.duration, args.jobs)
    print(campaign.table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
