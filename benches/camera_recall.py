"""How far the camera finds painted rocks (issue 17): per camera frame, each painted rock
still in place that lies within 25 degrees of the rover's true heading (inside the 60
degree view with a margin) is counted in its range bin, and as found if a sighting of
its colour that frame was placed (carried into the world by the rover's map pose against
its true pose) within 1.5 m plus a quarter of the range of it. Nothing is corrected for
rocks hidden behind others or behind a crater's rim: those count as not found.

What it measures is what `classifier.SEARCHED_RANGE_M` rests on: out to where a rock in
view is found in most frames, ground the camera has looked at has been searched.

    .venv/bin/python benches/camera_recall.py [--scenario rockyard] [--seeds 11 12]
        [--duration 200]
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

from held import navigator_and_robot

from rascal_nav import classifier, mission, navigator

BIN_M = 2.0
HALF_VIEW_RAD = math.radians(25.0)
MATCH_M, MATCH_PER_M = 1.5, 0.25
FARTHEST_M = 14.0


def recall(scenario: str, seeds, duration_s: float) -> tuple[Counter, Counter]:
    """Frames with a painted rock in view, and frames it was found in, by range bin."""
    frame = []
    in_view, found = Counter(), Counter()
    classify, add = navigator.Navigator._classify, classifier.Tracker.add

    def watched(self, colour, xy, confidence, robot_xy, on_map=True):
        truth, est = held["robot"].sim.rover(), held["nav"].est
        dyaw = truth["yaw"] - est[3]
        px, py = xy[0] - est[1], xy[1] - est[2]
        frame.append((
            colour,
            truth["x"] + math.cos(dyaw) * px - math.sin(dyaw) * py,
            truth["y"] + math.sin(dyaw) * px + math.cos(dyaw) * py,
        ))  # fmt: skip
        return add(self, colour, xy, confidence, robot_xy, on_map)

    def counted(self, image, out):
        frame.clear()
        classify(self, image, out)
        sim = held["robot"].sim
        truth, world = sim.rover(), sim.world()
        names = list(world["rock_columns"])
        ix, iy, ip = names.index("x"), names.index("y"), names.index("present")
        for row, colour in zip(world["rocks"], world["rock_colours"], strict=True):
            if colour == "grey" or row[ip] < 0.5:
                continue
            dx, dy = row[ix] - truth["x"], row[iy] - truth["y"]
            rng = math.hypot(dx, dy)
            off = abs((math.atan2(dy, dx) - truth["yaw"] + math.pi) % (2 * math.pi) - math.pi)
            if off > HALF_VIEW_RAD or rng >= FARTHEST_M:
                continue
            b = int(rng // BIN_M)
            in_view[b] += 1
            tolerance = MATCH_M + MATCH_PER_M * rng
            if any(c == colour and math.dist(xy, (row[ix], row[iy])) < tolerance
                   for c, *xy in frame):  # fmt: skip
                found[b] += 1

    navigator.Navigator._classify, classifier.Tracker.add = counted, watched
    try:
        with navigator_and_robot() as held:
            for seed in seeds:
                mission.run(scenario, seed, duration_s)
    finally:
        navigator.Navigator._classify, classifier.Tracker.add = classify, add
    return in_view, found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="rockyard")
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 12])
    ap.add_argument("--duration", type=float, default=200.0)
    a = ap.parse_args()
    in_view, found = recall(a.scenario, a.seeds, a.duration)
    print(f"{a.scenario}, seeds {a.seeds}, {a.duration:.0f} s: frames with a painted rock in "
          f"view, and the share in which a sighting of its colour placed it")  # fmt: skip
    print("| range | frames in view | found |")
    print("|---|---|---|")
    for b in sorted(in_view):
        lo = b * BIN_M
        print(f"| {lo:.0f}-{lo + BIN_M:.0f} m | {in_view[b]} | {found[b] / in_view[b]:.2f} |")


if __name__ == "__main__":
    main()
