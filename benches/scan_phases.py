"""Where a mission's standing time goes (issue 17): runs missions and sums the time spent
in each state and Scan phase (facing the goal, sweeping, planning) from the state
machine's log, with how many times each was entered.

    .venv/bin/python benches/scan_phases.py rockyard:2 mars:5 [--duration 600]
"""

from __future__ import annotations

import argparse
from collections import Counter

from rascal_nav import mission


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("missions", nargs="+", help="scenario:seed")
    ap.add_argument("--duration", type=float, default=600.0)
    args = ap.parse_args()
    print("| mission | rocks | state | s | entered |")
    print("|---|---|---|---|---|")
    for spec in args.missions:
        scenario, seed = spec.split(":")
        r = mission.run(scenario, int(seed), args.duration)
        seconds, entered = Counter(), Counter()
        log = r.transitions
        ends = [t["t"] for t in log[1:]] + [args.duration]
        for t, end in zip(log, ends, strict=True):
            seconds[t["to"]] += end - t["t"]
            entered[t["to"]] += 1
        rocks = r.summary["rocks_collected"]
        for state, s in seconds.most_common():
            print(f"| {spec} | {rocks} | {state} | {s:.0f} | {entered[state]} |")


if __name__ == "__main__":
    main()
