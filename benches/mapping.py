"""Mapping speed beside scipy, in one process, interleaved (medians of 11 runs):

- one full tilt sweep (the servo at 14 deg/s: 258 scans, over 100,000 returns within
  the mapped 12 m) -> an updated, inflated 60 x 60 m global costmap, called from Python;
- inflating a 1000 x 1000 costmap (2% lethal): rascal-nav against scipy's
  distance_transform_edt plus Nav2's formula in numpy, the same result cell for cell.

    .venv/bin/python benches/mapping.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from scipy import ndimage

from rascal_nav import sim
from rascal_nav.mapping import Mapper, inflate, sweep_bounds


def scipy_inflate(cells, res=0.1, inscribed=0.3, radius=0.75, k=10.0):
    d = ndimage.distance_transform_edt(cells != 254) * res
    graded = np.where(d <= radius + 1e-9, (252 * np.exp(-k * (d - inscribed))).astype(np.uint8), 0)
    cost = np.where(d == 0, 254, np.where(d <= inscribed + 1e-9, 253, graded)).astype(np.uint8)
    out = np.maximum(cells, cost)
    unknown = cells == 255
    out[unknown] = np.where(cost[unknown] >= 253, cost[unknown], 255)
    return out


def timed(f, runs=11):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> int:
    s = sim.Simulator(
        "rockyard", seed=1, overrides={"camera.enabled": False, "lidar.tilt_rate_dps": 14.0}
    )
    s.command(0.0, 0.1)
    b = s.run(6.6)
    world = s.world()
    a, e = sweep_bounds(b["scan_tilt"])[0]
    poses, tilts = b["truth"][:, :7], np.column_stack([b["scan_t"], b["scan_tilt"]])
    h = world["heightmap"]
    mapper = Mapper(
        h.shape[0], h.shape[1], 0.1, world["heightmap_origin"], mount=world["lidar_mount"]
    )
    args = (b["scan_t"][a:e], b["scan_ranges"][a:e], world["lidar_angles"], tilts, poses)
    points = len(mapper.integrate(*args).points)
    sweep_s = timed(lambda: mapper.integrate(*args))
    rng = np.random.default_rng(7)
    cells = rng.integers(0, 200, (1000, 1000)).astype(np.uint8)
    cells[rng.random(cells.shape) < 0.02] = 254
    assert (inflate(cells, 0.1) == scipy_inflate(cells)).all()
    ours, peer = [], []
    for _ in range(11):
        ours.append(timed(lambda: inflate(cells, 0.1), 1))
        peer.append(timed(lambda: scipy_inflate(cells), 1))
    o, p = statistics.median(ours), statistics.median(peer)
    print(
        f"| sweep -> inflated global costmap, {e - a} scans, {points} points "
        f"| {sweep_s * 1e3:.1f} ms | target 20 ms |"
    )
    print(
        f"| inflate 1000 x 1000 | rascal-nav {o * 1e3:.1f} ms "
        f"| scipy EDT + numpy {p * 1e3:.1f} ms | {p / o:.1f}x |"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
