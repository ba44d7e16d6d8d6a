"""How far the camera's sightings fall from their rocks, by range (issue 17): the error
along the bearing, whose spread grows about as range^2 (so its variance as range^4;
`classifier.Tracker` weighs sightings by 1 / range^2: weighing them by 1 / range^4 was
measured and left out, docs/benchmarks.md).

Each sighting the tracker is given in a mission is carried into the world frame (by
the rover's map pose against its true pose at that tick) and matched to the nearest
rock of its colour within 1.5 m; its error along the bearing from the rover (+: placed
beyond the rock) is binned by range, for the sightings placed on the mapped ground.

    .venv/bin/python benches/sightings.py [--scenario rockyard] [--seeds 11 12]
        [--duration 200]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from held import navigator_and_robot

from rascal_nav import classifier, mission

BINS_M = ((0, 2), (2, 3), (3, 4), (4, 6), (6, 9))
MATCH_M = 1.5


def sightings(scenario: str, seeds, duration_s: float) -> np.ndarray:
    """(range, along-bearing error) of every matched sighting on the mapped ground."""
    rows = []
    add = classifier.Tracker.add

    def watched(self, colour, xy, confidence, robot_xy, on_map=True):
        nav, sim = held["nav"], held["robot"].sim
        truth, est = sim.rover(), nav.est
        dyaw = truth["yaw"] - est[3]
        px, py = xy[0] - est[1], xy[1] - est[2]
        wx = truth["x"] + math.cos(dyaw) * px - math.sin(dyaw) * py
        wy = truth["y"] + math.sin(dyaw) * px + math.cos(dyaw) * py
        world = held["robot"]._world
        names = list(world["rock_columns"])
        ix, iy = names.index("x"), names.index("y")
        coloured = zip(world["rocks"], world["rock_colours"], strict=True)
        rocks = [(row[ix], row[iy]) for row, c in coloured if c == colour]
        if on_map and rocks:
            rx, ry = min(rocks, key=lambda r: math.dist(r, (wx, wy)))
            if math.dist((rx, ry), (wx, wy)) < MATCH_M:
                rng = math.dist((truth["x"], truth["y"]), (rx, ry))
                bx, by = (rx - truth["x"]) / rng, (ry - truth["y"]) / rng
                rows.append((rng, (wx - rx) * bx + (wy - ry) * by))
        return add(self, colour, xy, confidence, robot_xy, on_map)

    classifier.Tracker.add = watched
    try:
        with navigator_and_robot() as held:
            for seed in seeds:
                mission.run(scenario, seed, duration_s)
    finally:
        classifier.Tracker.add = add
    return np.array(rows).reshape(-1, 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="rockyard")
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 12])
    ap.add_argument("--duration", type=float, default=200.0)
    a = ap.parse_args()
    rows = sightings(a.scenario, a.seeds, a.duration)
    print(f"{a.scenario}, seeds {a.seeds}, {a.duration:.0f} s: sightings on the mapped ground "
          f"within {MATCH_M} m of a rock of their colour, error along the bearing [m]")  # fmt: skip
    print("| range | sightings | median | 10% | 90% | half the 10-90% spread |")
    print("|---|---|---|---|---|---|")
    for lo, hi in BINS_M:
        e = rows[(rows[:, 0] >= lo) & (rows[:, 0] < hi), 1]
        if len(e):
            p10, p50, p90 = np.percentile(e, [10, 50, 90])
            print(f"| {lo}-{hi} m | {len(e)} | {p50:+.2f} | {p10:+.2f} | {p90:+.2f} | "
                  f"{(p90 - p10) / 2:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
