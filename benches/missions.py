"""Missions over seeded worlds, audited against the true world (rascal_nav.campaign):
collisions and tip-overs from the true trajectory, moves into cells the rover's own map
held lethal, reachable goals reached, rocks collected per 10 minutes of mission clock,
and the wall-clock speed (issue 6: a 10-minute mission in at most 30 s).

    .venv/bin/python benches/missions.py [--seeds 3] [--duration 600] [--scenarios ...]

`make evaluate` runs the full check (20 missions of 10 minutes per scenario).
"""

from __future__ import annotations

import argparse

from rascal_nav import campaign


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--scenarios", nargs="+", default=["rockyard", "mars", "moon"])
    ap.add_argument("--jobs", type=int, default=None)
    args = ap.parse_args()
    results = campaign.run(args.scenarios, range(1, args.seeds + 1), args.duration, args.jobs)
    print(campaign.table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
