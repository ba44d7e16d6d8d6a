"""What the fixed-tilt look-ahead (mission.look_ahead) saw in missions (issue 17, item 1):
the share of Follow it held the tilt, the held scans it checked, the cells it found
lethal and whether the world has a hazard there (a rock over the clearance or terrain
over the slope limit within 0.3 m, carried into the world by the rover's true pose
against its own at that moment), how far ahead of the rover they were, and the plans it
repaired. Run with the look-ahead off as well, it gives the missions side by side.

    .venv/bin/python benches/look_ahead.py [--scenarios rockyard mars moon] [--seeds 1 2]
        [--duration 600]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from held import navigator_and_robot

from rascal_nav import mission, navigator
from rascal_nav.mapping import _dilate, truth_hazards
from rascal_nav.rotations import Rigid2

NEAR_M = 0.3


def watch(scenario: str, seed: int, duration_s: float) -> dict:
    spots = []  # (world x, y, metres ahead of the rover)
    look = navigator.Navigator._look_ahead

    def watched(self, out):
        before = len(self.spotted)
        look(self, out)
        if len(self.spotted) == before:
            return
        cells = self.spotted[-1]
        rows, cols = np.divmod(cells, self.base.shape[1])
        xs = self.origin[0] + (cols + 0.5) * self.res
        ys = self.origin[1] + (rows + 0.5) * self.res
        t = held["robot"].truth()
        world_from_map = Rigid2.between((t["x"], t["y"], t["yaw"]), tuple(self.est[1:4]))
        wx, wy = world_from_map.point(xs, ys)
        ahead, _ = Rigid2(*self.est[1:4]).local(xs, ys)
        spots.extend(zip(wx, wy, ahead, strict=True))

    navigator.Navigator._look_ahead = watched
    try:
        with navigator_and_robot() as held:
            result = mission.run(scenario, seed, duration_s, overrides={"mission.look_ahead": True})
            world = held["robot"].world()
    finally:
        navigator.Navigator._look_ahead = look
    rocks, steep = truth_hazards(world)
    hazard = _dilate(rocks | steep, int(round(NEAR_M / float(world["heightmap_resolution"]))))
    res, (ox, oy) = float(world["heightmap_resolution"]), world["heightmap_origin"]
    true = 0
    for x, y, _ in spots:
        r, c = int((y - oy) // res), int((x - ox) // res)
        inside = 0 <= r < hazard.shape[0] and 0 <= c < hazard.shape[1]
        true += bool(inside and hazard[r, c])
    s = result.summary
    return {
        "mission": f"{scenario}:{seed}",
        "follow_s": s["time_in_states_s"].get("Follow", 0.0),
        "look": s["look_ahead"],
        "spotted": len(spots),
        "on_hazards": true,
        "ahead_m": float(np.median([a for *_, a in spots])) if spots else math.nan,
        "rocks": s["rocks_collected"],
        "contacts": s["collisions"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["rockyard", "mars", "moon"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--duration", type=float, default=600.0)
    args = ap.parse_args()
    print("| mission | held / Follow s | held scans | cells spotted | on a hazard | "
          "median ahead m | plans repaired | rocks | contacts |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for scenario in args.scenarios:
        for seed in args.seeds:
            r = watch(scenario, seed, args.duration)
            look = r["look"]
            print(
                f"| {r['mission']} | {look['held_s']:.0f} / {r['follow_s']:.0f} | "
                f"{look['scans']} | {r['spotted']} | {r['on_hazards']} | {r['ahead_m']:.1f} | "
                f"{look['repairs']} | {r['rocks']} | {r['contacts']} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
