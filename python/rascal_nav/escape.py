"""Getting a trapped rover out: the way off a pocket its own map has closed round it.

A rover can stand where every motion its map allows is blocked: it drove towards ground
that looked flat, and the sweeps near it then read the ground round it over the slope
limit (a crater's wall seen from its foot, or the small pose errors of sweeps taken on
the move). It gives up goal after goal without moving (moon seeds 5, 11, 14 and 16 of
`make evaluate` at e3ad6e0 stood so from about 200 s to the end, and gave up 23-64
goals in a row: benches/trapped.py).

Of what the map holds lethal, a slope is the one hazard the rover can judge itself: the
IMU gives the tilt of the ground under it. Rocks and drops stay lethal. So `relax`
makes the slope cells round the place the rover is trapped passable but as dear as a
cell may be (252, the footprint's margin), and `target` picks the nearest place the
unrelaxed map holds free (the footprint fits there with the safe margin) that a plan on
the relaxed map reaches most cheaply. The navigator drives there watching the tilt.
"""

from __future__ import annotations

import math

import numpy as np

from rascal_nav.errors import PlanningError
from rascal_nav.mapping import SLOPE, inflate
from rascal_nav.planning import plan

#: What a relaxed slope cell costs (FOOTPRINT_FREE: the most a cell the footprint may
#: cover costs, so the plan keeps off them where it can).
RELAXED_COST = 252
#: Bearings round the rover the candidate places are drawn from: one place, the
#: nearest, per sector.
SECTORS = 12


def relax(base, costmap, classes, centre, radius_cells: int, inflation: dict) -> None:
    """Slope cells within `radius_cells` of `centre` (row, col), lethal in `base`, cost
    RELAXED_COST there, and `costmap` is re-inflated round them (both in place).
    `inflation`: inflate's keyword arguments (resolution, radii, scaling)."""
    rows, cols = base.shape
    r, c = centre
    r0, r1 = max(r - radius_cells, 0), min(r + radius_cells + 1, rows)
    c0, c1 = max(c - radius_cells, 0), min(c + radius_cells + 1, cols)
    if r0 >= r1 or c0 >= c1:
        return
    rr, cc = np.mgrid[r0:r1, c0:c1]
    within = (rr - r) ** 2 + (cc - c) ** 2 <= radius_cells**2
    slope = within & (classes[r0:r1, c0:c1] == SLOPE) & (base[r0:r1, c0:c1] == 254)
    if not slope.any():
        return
    base[r0:r1, c0:c1][slope] = RELAXED_COST
    # Re-inflated where the relaxed cells inflated (the window and the inflation's reach
    # round it), from the base a reach wider again, so each cell costs what it would on
    # the whole map.
    reach = int(math.ceil(inflation["inflation_radius"] / inflation["resolution"])) + 1
    p0, p1 = max(r0 - reach, 0), min(r1 + reach, rows)
    q0, q1 = max(c0 - reach, 0), min(c1 + reach, cols)
    w0, w1 = max(p0 - reach, 0), min(p1 + reach, rows)
    v0, v1 = max(q0 - reach, 0), min(q1 + reach, cols)
    inflated = inflate(base[w0:w1, v0:v1], **inflation)[p0 - w0 : p1 - w0, q0 - v0 : q1 - v0]
    here = costmap[p0:p1, q0:q1]
    lowered = here < inflated  # (cells the navigator lowered: driven ground)
    costmap[p0:p1, q0:q1] = np.where(lowered, here, inflated)


def target(normal, relaxed, here, min_cells: int, max_cells: int, free_below: int,
           resolution: float):  # fmt: skip
    """The place to escape to, (row, col), or None: among the cells `min_cells` to
    `max_cells` from `here` that `normal` holds under `free_below` (and seen), the
    nearest in each of SECTORS bearings; of those, the one the plan on `relaxed` (cells
    up to 252 entered) reaches at least cost."""
    rows, cols = normal.shape
    r, c = here
    r0, r1 = max(r - max_cells, 0), min(r + max_cells + 1, rows)
    c0, c1 = max(c - max_cells, 0), min(c + max_cells + 1, cols)
    rr, cc = np.mgrid[r0:r1, c0:c1]
    d = np.hypot(rr - r, cc - c)
    window = normal[r0:r1, c0:c1]
    ok = (d >= min_cells) & (d <= max_cells) & (window < free_below)
    if not ok.any():
        return None
    rr, cc, d = rr[ok], cc[ok], d[ok]
    sector = ((np.arctan2(rr - r, cc - c) + math.pi) / (2 * math.pi) * SECTORS).astype(int)
    best = None
    for s in np.unique(sector):
        k = np.flatnonzero(sector == s)
        k = k[np.argmin(d[k])]
        goal = (int(rr[k]), int(cc[k]))
        try:
            p = plan(relaxed, here, goal, resolution=resolution, lethal=253)
        except PlanningError:  # (no way there, even relaxed)
            continue
        if best is None or p.cost < best[0]:
            best = (p.cost, goal)
    return None if best is None else best[1]
