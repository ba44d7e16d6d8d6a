"""Trapped rovers in a campaign (issue 17): the missions whose goals were given up one
after another, from a campaign's results.json (`make evaluate` -> runs/evaluation/).

A rover its own map closed in gives up goal after goal without moving; each counts as a
reachable goal lost. Per mission: the longest run of goals given up in a row, the time
it spans, and the escapes it made (rascal_nav.escape: where from, the outcome).

    .venv/bin/python benches/trapped.py runs/evaluation/results.json [--scenario moon]
        [--min-run 5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def longest_run(goals: list[dict]) -> tuple[int, float, float]:
    """(length, first given, last ended) of the longest run of abandoned goals."""
    best, run = (0, 0.0, 0.0), []
    for g in goals:
        if g["outcome"] == "replaced":
            continue
        if g["outcome"] == "abandoned":
            run.append(g)
            if len(run) > best[0]:
                best = (len(run), run[0]["t_given"], run[-1].get("t_end", run[-1]["t_given"]))
        else:
            run = []
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--scenario", default=None)
    ap.add_argument("--min-run", type=int, default=5, help="runs shorter than this are left out")
    a = ap.parse_args()
    missions = json.loads(a.results.read_text())
    print("| scenario | seed | goals given up in a row | over [s] | goals reached | escapes |")
    print("|---|---|---|---|---|---|")
    shown = 0
    for m in missions:
        if a.scenario and m["scenario"] != a.scenario:
            continue
        s = m.get("summary") or {}
        goals = s.get("goals", [])
        n, t0, t1 = longest_run(goals)
        if n < a.min_run:
            continue
        shown += 1
        reached = sum(g["outcome"] == "reached" for g in goals)
        escapes = ", ".join(
            f"{e['t']:.0f} s: {e.get('outcome', 'under way')[:30]}" for e in s.get("escapes", [])
        )
        print(f"| {m['scenario']} | {m['seed']} | {n} | {t0:.0f}-{t1:.0f} | "
              f"{reached}/{len(goals)} | {escapes or '-'} |")  # fmt: skip
    print(f"\n{shown} missions with {a.min_run} or more goals given up in a row")


if __name__ == "__main__":
    main()
