"""Where a campaign's time went on goals given up, and where the arm missed (issue 17),
from a campaign's results.json (`make evaluate` -> runs/evaluation/).

Per scenario: the goals given up by why (stuck, no plan, no valid trajectory, the
guard, ground ahead unseen, other), how many and the seconds a mission they took from
given to given up, and how many of them the audit found reachable; then the arm's misses
by how far the robot's arm found the nearest rock of the track's colour (the robot's
report, "no red rock within reach (nearest 1.04 m)": just past the reach, or no such
rock near at all), beside the rock goals reached and the rocks collected.

    .venv/bin/python benches/abandoned.py runs/evaluation/results.json
"""

from __future__ import annotations

import argparse
import json
import re
from collections import Counter
from pathlib import Path

KINDS = (
    ("stuck", "stuck"),
    ("no plan", "no plan"),
    ("no valid trajectory", "no valid trajectory"),
    ("the guard", "the guard"),
    ("unseen", "the way ahead stays unseen"),
)
#: The arm's misses, by the nearest rock of the colour [m]: upper bounds of the bins.
MISS_BINS = (1.2, 1.5, 3.0, float("inf"))


def why(reason: str) -> str:
    return next((name for name, text in KINDS if text in reason), "other")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="a campaign's results.json")
    args = ap.parse_args()
    missions = json.loads(args.results.read_text())
    scenarios = sorted({m["scenario"] for m in missions})
    print("| scenario | why given up | goals | s a mission | reachable |")
    print("|---|---|---|---|---|")
    misses = {}
    for sc in scenarios:
        ms = [m for m in missions if m["scenario"] == sc]
        count, seconds, reachable = Counter(), Counter(), Counter()
        for m in ms:
            for g in m["summary"]["goals"]:
                if g["outcome"] != "abandoned":
                    continue
                k = why(g.get("reason", ""))
                count[k] += 1
                seconds[k] += g.get("t_end", m["duration_s"]) - g["t_given"]
                reachable[k] += int(bool(g.get("reachable")))
        for k, n in count.most_common():
            print(f"| {sc} | {k} | {n} | {seconds[k] / len(ms):.0f} | {reachable[k]} |")
        bins = Counter()
        for m in ms:
            for a in m["summary"]["goals_abandoned"]:
                found = re.search(r"nearest ([0-9.]+) m", a.get("reason", ""))
                if found:
                    d = float(found.group(1))
                    bins[next(b for b in MISS_BINS if d < b)] += 1
        misses[sc] = bins
    print()
    heads = ["under 1.2 m", "1.2-1.5 m", "1.5-3 m", "3 m and more"]
    print(
        "| scenario | rock goals reached | rocks collected | arm's misses | "
        + " | ".join(heads)
        + " |"
    )
    print("|---|---|---|---|" + "---|" * len(heads))
    for sc, bins in misses.items():
        ms = [m for m in missions if m["scenario"] == sc]
        reached = sum(
            g["kind"] == "rock" and g["outcome"] == "reached"
            for m in ms
            for g in m["summary"]["goals"]
        )
        collected = sum(m["rocks_collected"] for m in ms)
        cells = " | ".join(str(bins[b]) for b in MISS_BINS)
        share = f"{collected} ({collected / reached:.0%})" if reached else str(collected)
        print(f"| {sc} | {reached} | {share} | {sum(bins.values())} | {cells} |")


if __name__ == "__main__":
    main()
