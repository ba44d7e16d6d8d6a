"""Missions over seeded worlds: safety (collisions and tip-overs from the simulator's
ground truth), goals reached, rocks collected per 10 minutes of mission clock, and the
wall-clock speed (issue 6: a 10-minute mission in at most 30 s).

    .venv/bin/python benches/missions.py [--seeds 20] [--duration 600] [--scenarios ...]
"""

from __future__ import annotations

import argparse
import statistics

from rascal_nav import mission


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=300.0)
    ap.add_argument("--scenarios", nargs="+", default=["rockyard", "mars", "moon"])
    args = ap.parse_args()
    print(
        "| scenario | missions | collisions | tip-overs | goals reached | rocks / 10 min "
        "| points / 10 min | wall s per 10 min |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for scenario in args.scenarios:
        rows = []
        for seed in range(1, args.seeds + 1):
            r = mission.run(scenario, seed, args.duration)
            reached = sum(1 for t in r.transitions if t["reason"].endswith("reached"))
            given_up = len(r.summary["goals_abandoned"])
            rows.append((r.summary, reached, given_up))
        per10 = 600.0 / args.duration
        collisions = sum(s["collisions"] for s, _, _ in rows)
        tips = sum(s["tip_overs"] for s, _, _ in rows)
        reached = sum(r for _, r, _ in rows)
        tried = reached + sum(g for _, _, g in rows)
        rocks = statistics.mean(s["rocks_collected"] for s, _, _ in rows) * per10
        points = statistics.mean(s["points"] for s, _, _ in rows) * per10
        wall = statistics.mean(s["wall_clock_s"] for s, _, _ in rows) * per10
        print(
            f"| {scenario} | {len(rows)} | {collisions} | {tips} | {reached}/{tried} "
            f"| {rocks:.1f} | {points:.1f} | {wall:.1f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
