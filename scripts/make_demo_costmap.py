"""Builds the demo costmap shipped in python/rascal_nav/data/ (run once; the output is
committed). A 20 m x 20 m patch of rock yard at 5 cm per cell: grey rocks and a crater
rim as lethal cells, a slope band of graded cost, an unexplored wedge behind the big
boulder, and Nav2-style inflation (inscribed radius 0.35 m, cost_scaling_factor 3.0,
inflation radius 1.0 m).

    .venv/bin/python scripts/make_demo_costmap.py
"""

from pathlib import Path

import numpy as np
from scipy.ndimage import distance_transform_edt

import rascal_nav
from rascal_nav.costmap_io import save_costmap

RESOLUTION = 0.05  # [m/cell]
SIZE = 400  # cells per side
ORIGIN = (-10.0, -10.0)  # world corner of cell (0, 0) [m]
INSCRIBED = 0.35  # [m]
INFLATION = 1.0  # [m]
SCALING = 3.0  # [1/m]

rng = np.random.default_rng(2026)
y, x = (np.mgrid[0:SIZE, 0:SIZE] + 0.5) * RESOLUTION
x += ORIGIN[0]
y += ORIGIN[1]
lethal = np.zeros((SIZE, SIZE), bool)
for _ in range(45):
    cx, cy = rng.uniform(-9, 9, 2)
    if np.hypot(cx + 8.5, cy + 8.5) < 2.0 or np.hypot(cx - 8.5, cy - 8.5) < 2.0:
        continue  # keep start and goal clear
    lethal |= np.hypot(x - cx, y - cy) < rng.uniform(0.08, 0.5)
big = (1.5, -1.0, 1.2)  # boulder x, y, radius
lethal |= np.hypot(x - big[0], y - big[1]) < big[2]
crater_r = np.hypot(x + 3.5, y - 4.0)
lethal |= (crater_r > 2.2) & (crater_r < 2.5)  # rim
lethal[(crater_r > 2.2) & (crater_r < 2.5) & (x > -3.5) & (y < 4.0)] = False  # a breach in the rim
distance = distance_transform_edt(~lethal) * RESOLUTION
cost = np.zeros((SIZE, SIZE))
cost[(distance > 0) & (distance <= INSCRIBED)] = 253
ring = (distance > INSCRIBED) & (distance <= INFLATION)
cost[ring] = 252 * np.exp(-SCALING * (distance[ring] - INSCRIBED))
slope = np.clip(60 * np.exp(-((x + y - 6.0) ** 2) / 4.0), 0, None)  # a ridge running NW-SE
cost = np.maximum(cost, np.where(distance > INSCRIBED, slope, 0))
cells = np.round(cost).astype(np.uint8)
cells[lethal] = 254
angle = np.arctan2(y - big[1], x - big[0])
shadow = (np.hypot(x - big[0], y - big[1]) > big[2]) & (np.abs(angle - 0.6) < 0.35) & ~lethal
cells[shadow & (cells < 253)] = 255  # unexplored behind the boulder
out = Path(__file__).resolve().parents[1] / "python/rascal_nav/data/rockyard_costmap.png"
save_costmap(rascal_nav.Costmap(cells, RESOLUTION, ORIGIN), out)
print(f"wrote {out} ({SIZE} x {SIZE}, {RESOLUTION} m/cell)")
