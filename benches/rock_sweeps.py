"""What each sweep made of one rock (issue 17: a contact explained): runs a mission to a
time and, for every sweep within 14 m of the rock, where the map frame then had the rover
against the truth and what the sweep held at the rock's true place (carried into the map
frame by the rover's two poses then): its class there, and its obstacle cells round it
(how many, their mean offset from the rock [m]).

    .venv/bin/python benches/rock_sweeps.py mars 16 562 37
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from rascal_nav import mapping, mission
from rascal_nav.mapping import CLASSES, OBSTACLE

WINDOW = 4  # cells each side of the rock's cell


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("seed", type=int)
    ap.add_argument("until_s", type=float, help="mission time to run to [s]")
    ap.add_argument("rock", type=int, help="the world's rock index (a contact's rock_id)")
    args = ap.parse_args()
    sweeps, integrate = [], mapping.Mapper.integrate

    def recorded(self, *a, **k):
        sweeps.append(integrate(self, *a, **k))
        return sweeps[-1]

    mapping.Mapper.integrate = recorded
    r = mission.run(args.scenario, args.seed, args.until_s)
    names = list(r.world["rock_columns"])
    rock = np.asarray(r.world["rocks"])[args.rock]
    rx, ry = rock[names.index("x")], rock[names.index("y")]
    print(f"rock {args.rock} at ({rx:.2f}, {ry:.2f}), radius {rock[names.index('radius')]:.2f} m")
    print("| t s | range m | map frame error m | heading error deg | class there | "
          "obstacle cells round | their offset m |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    traj, res = r.trajectory, r.mapper.resolution
    for s in sweeps:
        if s.window is None or math.dist(s.sensor_xy, (rx, ry)) > 14.0:
            continue
        tr = traj[np.searchsorted(traj[:, 0], s.t).clip(0, len(traj) - 1)]
        # The rock where the map frame had it: the truth's offset from the rover, turned
        # by the map frame's heading error, from the rover's map pose.
        dyaw = tr[11] - tr[3]
        px, py = rx - tr[1], ry - tr[2]
        mx = tr[9] + math.cos(dyaw) * px - math.sin(dyaw) * py
        my = tr[10] + math.sin(dyaw) * px + math.cos(dyaw) * py
        row, col = int((my - s.origin[1]) / res), int((mx - s.origin[0]) / res)
        cls = s.cls
        if not (WINDOW <= row < cls.shape[0] - WINDOW and WINDOW <= col < cls.shape[1] - WINDOW):
            continue
        window = cls[row - WINDOW : row + WINDOW + 1, col - WINDOW : col + WINDOW + 1]
        hits = np.argwhere(window == OBSTACLE)
        offset = "" if len(hits) == 0 else f"{np.hypot(*(hits.mean(0) - WINDOW)) * res:.2f}"
        print(
            f"| {s.t:.1f} | {math.hypot(mx - tr[9], my - tr[10]):.1f} | "
            f"{math.dist(tr[1:3], tr[9:11]):.2f} | {math.degrees(dyaw):.2f} | "
            f"{CLASSES[cls[row, col]]} | {len(hits)} | {offset} |"
        )


if __name__ == "__main__":
    main()
