"""A mission checked against the true world, not against the rover's own report.

- Contact: the footprint rectangle at every true pose against every rock taller than the
  rover's clearance (the simulator stops the rover at first contact, so contact shows
  as a clearance under one simulator step, `CONTACT_M`).
- Tip-over: the true roll and pitch against the simulator's limits.
- Reachability: a goal is reachable when the true world has a path for the footprint
  from where the rover was when it got the goal to within its slack of it (the
  mission's: how near the plan may end when the goal itself cannot be entered). The
  true hazards are the mapper's (rocks over the clearance, terrain over the slope
  limit), grown by the footprint's inscribed radius; free cells are connected 8-ways.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from rascal_nav.mapping import heightmap_slope_deg, rock_cells

#: Clearance under which the footprint touches a rock [m]: the simulator stops the
#: rover short of contact by less than one physics step (0.5 m/s x 5 ms); a pass this
#: close counts as a contact too.
CONTACT_M = 0.003


def footprint_clearance(world: dict, poses: np.ndarray, length_m: float, width_m: float,
                        clearance_m: float) -> np.ndarray:  # fmt: skip
    """Per true pose (N, 3: x, y, yaw): the distance [m] from the footprint rectangle
    to the nearest rock taller than `clearance_m` (inf with none within 5 m)."""
    names = list(world["rock_columns"])
    rocks = np.asarray(world["rocks"], float).reshape(-1, len(names))
    ix, iy, ir, ih, ip = (names.index(k) for k in ("x", "y", "radius", "height", "present"))
    tall = rocks[(rocks[:, ih] > clearance_m) & (rocks[:, ip] > 0.5)]
    out = np.full(len(poses), np.inf)
    if not len(tall) or not len(poses):
        return out
    hl, hw = length_m / 2, width_m / 2
    for start in range(0, len(poses), 2048):
        p = poses[start : start + 2048]
        dx = tall[None, :, ix] - p[:, None, 0]
        dy = tall[None, :, iy] - p[:, None, 1]
        c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
        bx, by = c * dx + s * dy, -s * dx + c * dy
        outside = np.hypot(np.maximum(np.abs(bx) - hl, 0), np.maximum(np.abs(by) - hw, 0))
        gap = outside - tall[None, :, ir]
        gap[np.hypot(dx, dy) > 5.0] = np.inf
        out[start : start + 2048] = gap.min(axis=1)
    return np.maximum(out, 0.0)


class Reachability:
    """Which places the footprint can reach from which, in the true world."""

    def __init__(self, world: dict, inscribed_radius_m: float = 0.3, clearance_m: float = 0.15,
                 max_slope_deg: float = 20.0):  # fmt: skip
        self.resolution = float(world["heightmap_resolution"])
        self.origin = tuple(world["heightmap_origin"])
        hazard = rock_cells(world, clearance_m) | (heightmap_slope_deg(world) > max_slope_deg)
        grow = int(math.ceil(inscribed_radius_m / self.resolution))
        yy, xx = np.mgrid[-grow : grow + 1, -grow : grow + 1]
        disc = np.hypot(yy, xx) * self.resolution <= inscribed_radius_m + 1e-9
        self.free = ~ndimage.binary_dilation(hazard, structure=disc)
        self.free[[0, -1], :] = self.free[:, [0, -1]] = False  # the world's edge
        self.labels, _ = ndimage.label(self.free, structure=np.ones((3, 3)))

    def _cells_near(self, xy, radius_m: float):
        r = int((xy[1] - self.origin[1]) // self.resolution)
        c = int((xy[0] - self.origin[0]) // self.resolution)
        n = int(math.ceil(radius_m / self.resolution))
        rows, cols = self.labels.shape
        r0, r1, c0, c1 = max(r - n, 0), min(r + n + 1, rows), max(c - n, 0), min(c + n + 1, cols)
        if r0 >= r1 or c0 >= c1:
            return np.zeros(0, int)
        rr, cc = np.mgrid[r0:r1, c0:c1]
        near = np.hypot(rr - r, cc - c) * self.resolution <= radius_m
        return self.labels[r0:r1, c0:c1][near]

    def reachable(self, start_xy, goal_xy, slack_m: float) -> bool:
        """A free path from `start_xy` (or a free cell within 0.5 m of it: the true pose
        may stand inside the grown margin) to within `slack_m` of `goal_xy`."""
        start = {int(k) for k in self._cells_near(start_xy, 0.5) if k}
        goal = {int(k) for k in self._cells_near(goal_xy, slack_m) if k}
        return bool(start & goal)


def _episodes(mask: np.ndarray) -> int:
    """Runs of consecutive True samples: one contact (or tip-over) however long it lasts."""
    return int(np.count_nonzero(mask[1:] & ~mask[:-1]) + mask[:1].sum())


def audit(
    world: dict, params: dict, trajectory: np.ndarray, goals: list[dict], sim_tip_overs: int = 0
) -> dict:
    """The mission's trajectory (MissionResult.trajectory) and goal records checked
    against the true world (the world before the mission: rocks collected on the way
    were in place until then). `sim_tip_overs`: the simulator's own tip-over events,
    from its body's attitude at every physics step; the trajectory has one sample per
    tick and misses a tilt past the limit shorter than that (three missions of `make
    faults` pitched past 0.6 rad for less than a tick, their ticks at 33.5 deg)."""
    length, width = float(params["rover.length_m"]), float(params["rover.width_m"])
    clearance = float(params["rover.clearance_m"])
    gap = footprint_clearance(world, trajectory[:, [1, 2, 3]], length, width, clearance)
    roll, pitch = np.abs(trajectory[:, 7]), np.abs(trajectory[:, 8])
    tipped = (roll > float(params["rover.tip_roll_rad"])) | (
        pitch > float(params["rover.tip_pitch_rad"])
    )
    reach = Reachability(world, inscribed_radius_m=width / 2, clearance_m=clearance)
    ended = [g for g in goals if g["outcome"] in ("reached", "abandoned")]
    for g in ended:
        g["reachable"] = reach.reachable(g["rover_true_xy"], (g["x"], g["y"]), g["slack_m"])
    reachable = [g for g in ended if g["reachable"]]
    return {
        "contacts": _episodes(gap < CONTACT_M),
        "min_clearance_m": float(gap.min()) if len(gap) else None,
        "tip_overs": max(_episodes(tipped), int(sim_tip_overs)),
        "max_tilt_deg": float(np.degrees(max(roll.max(), pitch.max()))) if len(roll) else None,
        "goals_ended": len(ended),
        "goals_reachable": len(reachable),
        "goals_reached": sum(1 for g in reachable if g["outcome"] == "reached"),
        "unreachable_reached": sum(
            1 for g in ended if not g["reachable"] and g["outcome"] == "reached"
        ),
    }
