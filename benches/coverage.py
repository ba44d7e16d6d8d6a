"""What the camera searched in a mission against where the targets lay (issue 17): at the
end of each mission, the share of the site the navigator's camera coverage holds
searched, how many of the targets (as the world was built) lie in searched cells, how
many of those and of all were found (collected, or a confirmed track of their colour
within 2 m), and the searched ground per metre driven.

    .venv/bin/python benches/coverage.py [--scenario moon] [--seeds 1 2 3 4 5 6]
        [--duration 600]
"""

from __future__ import annotations

import argparse
import math

from held import navigator_and_robot

from rascal_nav import mission
from rascal_nav.exploration import COVERAGE_CELL_M

FOUND_M = 2.0


def searched(scenario: str, seed: int, duration_s: float) -> dict:
    with navigator_and_robot() as held:
        result = mission.run(scenario, seed, duration_s)
        nav, robot = held["nav"], held["robot"]
    world, cov = robot.sim.world(), nav.coverage
    names = list(world["rock_columns"])
    ix, iy, ipt, ip = (names.index(k) for k in ("x", "y", "points", "present"))
    tracks = [t for t in nav.tracker.tracks if t.confirmed(nav.m["rock_min_sightings"])]
    row = {"targets": 0, "in_searched": 0, "found": 0, "found_in_searched": 0}
    for rock, colour in zip(world["rocks"], world["rock_colours"], strict=True):
        if rock[ipt] <= 0:
            continue
        # (The map frame stays within a metre or two of the world's: cells are 1 m.)
        r = int((rock[iy] + cov.half) // COVERAGE_CELL_M)
        c = int((rock[ix] + cov.half) // COVERAGE_CELL_M)
        inside = 0 <= r < cov.n and 0 <= c < cov.n and bool(cov.seen[r, c])
        found = rock[ip] < 0.5 or any(
            t.colour == colour and math.dist((t.x, t.y), (rock[ix], rock[iy])) < FOUND_M
            for t in tracks
        )
        row["targets"] += 1
        row["in_searched"] += inside
        row["found"] += found
        row["found_in_searched"] += found and inside
    area = cov.seen.sum() * COVERAGE_CELL_M**2
    row.update(
        seed=seed, share=cov.covered_share(), driven_m=result.summary["distance_driven_m"],
        per_m=area / max(result.summary["distance_driven_m"], 1e-9),
        collected=result.summary["rocks_collected"],
    )  # fmt: skip
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="moon")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6])
    ap.add_argument("--duration", type=float, default=600.0)
    args = ap.parse_args()
    print(
        "| seed | searched | m^2 per m driven | targets in searched | found there | found "
        "| collected |"
    )
    print("|---|---|---|---|---|---|---|")
    rows = []
    for seed in args.seeds:
        r = searched(args.scenario, seed, args.duration)
        rows.append(r)
        print(
            f"| {seed} | {r['share']:.0%} | {r['per_m']:.1f} | {r['in_searched']}/{r['targets']} "
            f"| {r['found_in_searched']} | {r['found']} | {r['collected']} |"
        )
    total = {
        k: sum(r[k] for r in rows) for k in ("targets", "in_searched", "found_in_searched", "found")
    }
    print(
        f"all: {total['in_searched']} of {total['targets']} targets in searched cells, "
        f"{total['found_in_searched']} of them found, {total['found']} found in all"
    )


if __name__ == "__main__":
    main()
