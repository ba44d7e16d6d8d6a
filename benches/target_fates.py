"""Where a mission's targets went (issue 17): for each painted rock of the world as built,
the nearest range at which it lay in the camera's view (within 28 degrees of the rover's
true heading, out to 40 m), the nearest from which a sighting of its colour placed it
(carried into the world by the rover's map pose against its true pose; within 1.5 m plus
a quarter of the range), and how it ended: collected, confirmed, a track (a lead), or
none. Tallied by those two ranges' bins.

    .venv/bin/python benches/target_fates.py [--scenario moon] [--seeds 1 2 3]
        [--duration 600]
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

from held import navigator_and_robot

from rascal_nav import classifier, mission, navigator

HALF_VIEW_RAD, FARTHEST_M = math.radians(28.0), 40.0
MATCH_M, MATCH_PER_M, TRACK_M = 1.5, 0.25, 3.0
BINS = ((0.0, 8.0), (8.0, 12.0), (12.0, 20.0), (20.0, math.inf))


def _bin(rng: float) -> str:
    if not math.isfinite(rng):
        return "never"
    return next(f"{lo:.0f}-{hi:.0f} m" for lo, hi in BINS if rng < hi)


def fates(scenario: str, seed: int, duration_s: float) -> list[tuple[str, str, str]]:
    """(in view, placed, outcome) per target of one mission."""
    classify, add = navigator.Navigator._classify, classifier.Tracker.add
    in_view, placed, frame = {}, {}, []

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
        ix, iy, ip, ipt = (names.index(k) for k in ("x", "y", "present", "points"))
        for i, (row, colour) in enumerate(zip(world["rocks"], world["rock_colours"], strict=True)):
            if row[ipt] <= 0 or row[ip] < 0.5:
                continue
            dx, dy = row[ix] - truth["x"], row[iy] - truth["y"]
            rng = math.hypot(dx, dy)
            off = abs((math.atan2(dy, dx) - truth["yaw"] + math.pi) % (2 * math.pi) - math.pi)
            if off > HALF_VIEW_RAD or rng > FARTHEST_M:
                continue
            in_view[i] = min(in_view.get(i, math.inf), rng)
            tolerance = MATCH_M + MATCH_PER_M * rng
            if any(c == colour and math.dist(xy, (row[ix], row[iy])) < tolerance
                   for c, *xy in frame):  # fmt: skip
                placed[i] = min(placed.get(i, math.inf), rng)

    navigator.Navigator._classify, classifier.Tracker.add = counted, watched
    try:
        with navigator_and_robot() as held:
            mission.run(scenario, seed, duration_s)
            nav, robot = held["nav"], held["robot"]
    finally:
        navigator.Navigator._classify, classifier.Tracker.add = classify, add
    world = robot.sim.world()
    names = list(world["rock_columns"])
    ix, iy, ip, ipt = (names.index(k) for k in ("x", "y", "present", "points"))
    n = nav.m["rock_min_sightings"]
    out = []
    for i, (row, colour) in enumerate(zip(world["rocks"], world["rock_colours"], strict=True)):
        if row[ipt] <= 0:
            continue
        tracks = [
            t for t in nav.tracker.tracks
            if t.colour == colour and math.dist((t.x, t.y), (row[ix], row[iy])) < TRACK_M
        ]  # fmt: skip
        if row[ip] < 0.5:
            outcome = "collected"
        elif any(t.confirmed(n) for t in tracks):
            outcome = "confirmed"
        else:
            outcome = "a track" if tracks else "none"
        out.append((_bin(in_view.get(i, math.inf)), _bin(placed.get(i, math.inf)), outcome))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="moon")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--duration", type=float, default=600.0)
    a = ap.parse_args()
    tally = Counter()
    for seed in a.seeds:
        tally.update(fates(a.scenario, seed, a.duration))
        print(f"seed {seed} done", flush=True)
    print(f"{a.scenario}, seeds {a.seeds}, {a.duration:.0f} s: targets by the nearest range "
          f"in view and the nearest placed, and how they ended")  # fmt: skip
    print("| nearest in view | nearest placed | ended | targets |")
    print("|---|---|---|---|")
    order = [_bin(lo) for lo, _ in BINS] + ["never"]
    outcomes = ["collected", "confirmed", "a track", "none"]

    def key(item):
        (view, seen, outcome), _ = item
        return order.index(view), order.index(seen), outcomes.index(outcome)

    for (view, seen, outcome), count in sorted(tally.items(), key=key):
        print(f"| {view} | {seen} | {outcome} | {count} |")


if __name__ == "__main__":
    main()
