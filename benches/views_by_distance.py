"""Places to explore from given up, by how far they lay (issue 17), from a campaign's
results.json (`make evaluate` -> runs/evaluation/): for each waypoint goal that ended
(reached or given up), its straight distance from where the rover truly stood when the
goal before it ended, binned by 4 m; how many, the share given up, and the mean seconds
from given to ended.

    .venv/bin/python benches/views_by_distance.py runs/evaluation/results.json
"""

from __future__ import annotations

import argparse
import json
import math
from collections import defaultdict
from pathlib import Path

BIN_M, LAST_BIN_M = 4, 24


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path)
    missions = json.loads(ap.parse_args().results.read_text())
    print("| scenario | distance | views | given up | s each |")
    print("|---|---|---|---|---|")
    for scenario in ("rockyard", "mars", "moon"):
        bins = defaultdict(lambda: [0, 0, 0.0])
        for m in missions:
            if m["scenario"] != scenario:
                continue
            before = None
            for g in m["summary"]["goals"]:
                ended = g["outcome"] in ("reached", "abandoned")
                if before is not None and g["kind"] == "waypoint" and ended:
                    d = math.dist(before, (g["x"], g["y"]))
                    b = bins[min(int(d // BIN_M) * BIN_M, LAST_BIN_M)]
                    b[0] += 1
                    b[1] += g["outcome"] == "abandoned"
                    b[2] += g["t_end"] - g["t_given"]
                if g.get("rover_true_xy"):
                    before = tuple(g["rover_true_xy"])
        for lo, (n, lost, s) in sorted(bins.items()):
            span = f"{lo}+ m" if lo == LAST_BIN_M else f"{lo}-{lo + BIN_M} m"
            print(f"| {scenario} | {span} | {n} | {lost / n:.0%} | {s / n:.0f} |")


if __name__ == "__main__":
    main()
