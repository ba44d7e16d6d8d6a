"""Mapping (Rust core, crates/rascal-mapping): tilting-LIDAR sweeps -> 3D points in the
world frame -> ground, obstacles, slopes and negative obstacles per cell -> a Nav2
costmap inflated by the footprint -> a global map that persists as the robot moves.

>>> import numpy as np
>>> from rascal_nav.mapping import inflate
>>> cells = np.zeros((9, 9), np.uint8); cells[4, 4] = 254
>>> inflate(cells, resolution=0.1, inscribed_radius=0.2, inflation_radius=0.3)[4, 2:7]
array([253, 253, 254, 253, 253], dtype=uint8)

Scoring against the simulator's true world (`truth_hazards`, `score_sweep`) is here
too, so that tests, benchmarks and `rascal map` report the same figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rascal_nav import _core
from rascal_nav.errors import MappingInputError

#: Cell classes of `SweepMap.cls` (rascal_mapping::CellClass).
CLASSES = ("unknown", "ground", "obstacle", "slope", "negative")
UNKNOWN, GROUND, OBSTACLE, SLOPE, NEGATIVE = range(5)


def params() -> list[tuple]:
    """Every mapping parameter: (key, unit, meaning, default, min, max)."""
    return _core.Mapper.params()


def inflate(
    cells: np.ndarray,
    resolution: float,
    inscribed_radius: float = 0.3,
    inflation_radius: float = 0.75,
    cost_scaling_factor: float = 10.0,
) -> np.ndarray:
    """Nav2's inflation of a uint8 costmap (see rascal_mapping::inflate)."""
    cells = np.ascontiguousarray(cells, dtype=np.uint8)
    return _core.inflate(
        cells, float(resolution), inscribed_radius, inflation_radius, cost_scaling_factor
    )


@dataclass
class SweepMap:
    """One sweep: its points and its terrain over `window` (row0, col0, rows, cols)."""

    points: np.ndarray
    window: tuple[int, int, int, int] | None
    origin: tuple[float, float] | None = None
    cls: np.ndarray | None = None
    cost: np.ndarray | None = None
    inflated: np.ndarray | None = None
    hits: np.ndarray | None = None
    ground_z: np.ndarray | None = None
    slope: np.ndarray | None = None
    roughness: np.ndarray | None = None
    cleared: np.ndarray | None = None
    z_offset: float = 0.0
    sensor_xy: tuple[float, float] | None = None
    #: Time of the sweep's middle scan [s].
    t: float = 0.0


class Mapper:
    """A global map over a fixed grid (rows along +y, columns along +x, `origin` the
    corner of cell (0, 0)); `integrate` adds one sweep. Keyword arguments override the
    mapping parameters (`params()`)."""

    def __init__(self, rows, cols, resolution, origin, mount=(0.35, 0.45, 0.05), **config):
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self._core = _core.Mapper(
            int(rows), int(cols), self.resolution, self.origin, tuple(mount), config
        )

    def integrate(self, scan_t, scan_ranges, angles, tilts, poses) -> SweepMap:
        """scan_t (N,), scan_ranges (N, R), angles (angle_min, increment, range_min,
        range_max), tilts (M, 2: t, tilt), poses (K, 7: t, x, y, z, roll, pitch, yaw)."""
        angles = tuple(float(a) for a in angles)
        if not all(math.isfinite(a) for a in angles) or angles[1] <= 0 or angles[3] <= angles[2]:
            raise MappingInputError(
                f"scan geometry (angle_min, increment, range_min, range_max) = {angles}: "
                "needs finite numbers, a positive increment and range_max above range_min"
            )
        out = self._core.integrate(
            np.ascontiguousarray(scan_t, np.float64),
            np.ascontiguousarray(scan_ranges, np.float32),
            tuple(float(a) for a in angles),
            np.ascontiguousarray(tilts, np.float64),
            np.ascontiguousarray(poses, np.float64),
        )
        t_mid = float(scan_t[len(scan_t) // 2])
        mid = poses[np.searchsorted(poses[:, 0], t_mid).clip(0, len(poses) - 1)]
        sweep = SweepMap(
            points=out["points"], window=out["window"], sensor_xy=(mid[1], mid[2]), t=t_mid
        )
        if out["window"] is not None:
            sweep.origin = out["origin"]
            sweep.cls = out["class"]
            for key in ("cost", "inflated", "hits", "ground_z", "slope", "roughness", "cleared"):
                setattr(sweep, key, out[key])
            sweep.z_offset = out["z_offset"]
        return sweep

    @property
    def costmap(self) -> np.ndarray:
        """The inflated global costmap (what the planner uses)."""
        return self._core.costmap

    @property
    def base(self) -> np.ndarray:
        return self._core.base

    @property
    def ground_z(self) -> np.ndarray:
        return self._core.ground_z

    @property
    def classes(self) -> np.ndarray:
        """Each cell's class as the map holds it (`CLASSES`)."""
        return self._core.classes

    @property
    def observations(self) -> np.ndarray:
        """Sweeps whose returns landed in each cell."""
        return self._core.observations

    @property
    def ledge_reach_m(self) -> float:
        """How near each sweep's sensor ledges are looked for (0: not at all)."""
        return self._core.ledge_reach_m

    @ledge_reach_m.setter
    def ledge_reach_m(self, reach_m: float) -> None:
        self._core.ledge_reach_m = float(reach_m)

    @property
    def ledges(self) -> np.ndarray:
        """Cells the fused ground heights show as a ledge's top (rows x cols, bool)."""
        return self._core.ledges

    @property
    def sweeps(self) -> int:
        return self._core.sweeps

    def local_costmap(self, x: float, y: float, size: float):
        """(cells, origin) of the inflated map's square window centred on (x, y)."""
        return self._core.local_costmap(float(x), float(y), float(size))


def sweep_bounds(scan_tilt: np.ndarray, half: bool = False) -> list[tuple[int, int]]:
    """Index ranges [start, end) of full tilt cycles: from one lowest tilt (the servo's
    turn at its top end, scan plane up) to the next. `half`: from one turn of the servo
    to the next, either end (every tilt once, in half the time)."""
    tilt = np.asarray(scan_tilt)
    if len(tilt) < 3:
        return []
    low = [i for i in range(1, len(tilt) - 1) if tilt[i] <= tilt[i - 1] and tilt[i] < tilt[i + 1]]
    if half:
        high = [
            i for i in range(1, len(tilt) - 1) if tilt[i] >= tilt[i - 1] and tilt[i] > tilt[i + 1]
        ]
        turns = sorted(low + high)
        return [(a, b + 1) for a, b in zip(turns, turns[1:], strict=False) if b - a > 2]
    starts = [0, *low] if low and tilt[0] < tilt[1] else low
    return [(a, b + 1) for a, b in zip(starts, starts[1:], strict=False) if b - a > 2]


def truth_hazards(
    world: dict, clearance: float = 0.15, max_slope_deg: float = 20.0, window_m: float = 0.5
) -> tuple[np.ndarray, np.ndarray]:
    """Cells (on the world's heightmap grid) the rover cannot drive: rocks standing more
    than `clearance` above the ground under them, and terrain steeper than the slope limit
    over `window_m` (crater walls and rims, steep dunes). Returns (rocks, terrain)."""
    return rock_cells(world, clearance), heightmap_slope_deg(world, window_m) > max_slope_deg


def rock_cells(world: dict, clearance: float = 0.15) -> np.ndarray:
    """Heightmap cells where a present rock stands more than `clearance` above the ground."""
    h = np.asarray(world["heightmap"], float)
    res = float(world["heightmap_resolution"])
    x0, y0 = world["heightmap_origin"]
    _rows, cols = h.shape
    xs = x0 + (np.arange(cols) + 0.5) * res
    ys = y0 + (np.arange(h.shape[0]) + 0.5) * res
    rocks = np.zeros(h.shape, bool)
    names = list(world["rock_columns"])
    ix, iy, iz, ir = (names.index(k) for k in ("x", "y", "z", "radius"))
    present = names.index("present")
    for rock in world["rocks"]:
        if rock[present] < 0.5:
            continue
        cx, cy, cz, r = rock[ix], rock[iy], rock[iz], rock[ir]
        c0, c1 = np.searchsorted(xs, [cx - r, cx + r])
        r0, r1 = np.searchsorted(ys, [cy - r, cy + r])
        gx, gy = np.meshgrid(xs[c0:c1], ys[r0:r1])
        d2 = (gx - cx) ** 2 + (gy - cy) ** 2
        top = cz + np.sqrt(np.clip(r * r - d2, 0, None))
        rocks[r0:r1, c0:c1] |= (d2 < r * r) & (top - h[r0:r1, c0:c1] > clearance)
    return rocks


def heightmap_slope_deg(world: dict, window_m: float = 0.5) -> np.ndarray:
    """The true terrain's slope [deg] per heightmap cell: central differences of the
    heightmap smoothed by a box of `window_m` (the size of the mapper's plane fits)."""
    h = np.asarray(world["heightmap"], float)
    res = float(world["heightmap_resolution"])
    k = max(1, int(round(window_m / res / 2)))
    padded = np.pad(h, k, mode="edge")
    box = np.pad(np.cumsum(np.cumsum(padded, 0), 1), ((1, 0), (1, 0)))
    n = 2 * k + 1
    smooth = (box[n:, n:] - box[:-n, n:] - box[n:, :-n] + box[:-n, :-n]) / (n * n)
    gy, gx = np.gradient(smooth, res)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


def _dilate(mask: np.ndarray, cells: int = 1) -> np.ndarray:
    """`mask` grown by `cells` in every direction (no wrap-around at the edges)."""
    rows, cols = mask.shape
    padded = np.pad(mask, cells)
    out = np.zeros_like(mask)
    for dr in range(2 * cells + 1):
        for dc in range(2 * cells + 1):
            out |= padded[dr : dr + rows, dc : dc + cols]
    return out


@dataclass
class Truth:
    """The world's hazards on its heightmap grid, computed once per world."""

    rocks: np.ndarray
    steep: np.ndarray
    slope_deg: np.ndarray
    origin: tuple[float, float]
    resolution: float

    @classmethod
    def of(cls, world: dict, clearance: float = 0.15, max_slope_deg: float = 20.0) -> Truth:
        slope = heightmap_slope_deg(world)
        return cls(
            rock_cells(world, clearance),
            slope > max_slope_deg,
            slope,
            tuple(world["heightmap_origin"]),
            float(world["heightmap_resolution"]),
        )


SCORE_COUNTS = (
    "seen_cells",
    "rock_cells_seen",
    "rock_found",
    "obstacle_cells",
    "obstacle_true",
    "lethal_cells",
    "lethal_true",
    "ground_cells",
    "ground_lethal",
    "hazard_cells_seen",
    "hazard_found",
)


def score_sweep(sweep: SweepMap, truth: Truth, grid_origin, radius_m=10.0, **kw) -> dict:
    """Counts of a sweep's classes against the true world (see `score_cells`)."""
    return score_cells(
        sweep.cls, sweep.hits, sweep.window, sweep.origin, sweep.sensor_xy, truth, grid_origin,
        radius_m, **kw,
    )  # fmt: skip


def score_map(mapper: Mapper, truth: Truth, sensor_xy, radius_m: float = 10.0, **kw) -> dict:
    """Counts of the global map's lethal cells against the true world, over the cells
    any sweep saw within `radius_m` of `sensor_xy` (see `score_cells`)."""
    cls = mapper.classes
    rows, cols = cls.shape
    return score_cells(
        cls, mapper.observations, (0, 0, rows, cols), mapper.origin, sensor_xy, truth,
        mapper.origin, radius_m, **kw,
    )  # fmt: skip


def score_cells(
    cls: np.ndarray,
    hits: np.ndarray,
    window: tuple[int, int, int, int],
    window_origin: tuple[float, float],
    sensor_xy: tuple[float, float],
    truth: Truth,
    grid_origin: tuple[float, float],
    radius_m: float = 10.0,
    moderate_slope_deg: float = 15.0,
    tolerance_cells: int = 1,
) -> dict:
    """Counts of cell classes against the true world, over the cells seen within
    `radius_m` of the sensor, with `tolerance_cells` of slack at obstacle edges (see
    `rates`). `window` (row0, col0, rows, cols) places the classes in the grid whose
    cell (0, 0) has its corner at `grid_origin`, which must share the heightmap's cell
    boundaries."""
    res = truth.resolution
    row0, col0, rows, cols = window
    r_off = int(round((grid_origin[1] - truth.origin[1]) / res)) + row0
    c_off = int(round((grid_origin[0] - truth.origin[0]) / res)) + col0
    hr, hc = truth.rocks.shape
    rr, cc = np.mgrid[0:rows, 0:cols]
    inside = (rr + r_off >= 0) & (rr + r_off < hr) & (cc + c_off >= 0) & (cc + c_off < hc)
    ri, ci = np.clip(rr + r_off, 0, hr - 1), np.clip(cc + c_off, 0, hc - 1)
    rock = inside & truth.rocks[ri, ci]
    steep = inside & truth.steep[ri, ci]
    true_slope = np.where(inside, truth.slope_deg[ri, ci], 90.0)
    x = window_origin[0] + (cc + 0.5) * res
    y = window_origin[1] + (rr + 0.5) * res
    near = np.hypot(x - sensor_xy[0], y - sensor_xy[1]) <= radius_m
    seen = near & (cls != UNKNOWN)
    lethal = seen & np.isin(cls, (OBSTACLE, SLOPE, NEGATIVE))
    lethal_near = _dilate(lethal, tolerance_cells)
    hazard_near = _dilate(rock | steep, tolerance_cells)
    observed = near & (hits > 0)
    clear_ground = seen & ~hazard_near & (true_slope <= moderate_slope_deg)
    return {
        "seen_cells": int(seen.sum()),
        "rock_cells_seen": int((rock & observed).sum()),
        "rock_found": int((rock & observed & lethal_near).sum()),
        "obstacle_cells": int((seen & (cls == OBSTACLE)).sum()),
        "obstacle_true": int((seen & (cls == OBSTACLE) & hazard_near).sum()),
        "lethal_cells": int(lethal.sum()),
        "lethal_true": int((lethal & hazard_near).sum()),
        "ground_cells": int(clear_ground.sum()),
        "ground_lethal": int((clear_ground & lethal).sum()),
        "hazard_cells_seen": int((steep & observed).sum()),
        "hazard_found": int((steep & observed & lethal_near).sum()),
    }


def rates(counts: dict) -> dict:
    """Recall of rocks taller than the clearance (true rock cells seen that are marked
    lethal), obstacle precision (cells classed obstacle, a step over the clearance, that
    are a true rock or terrain hazard), lethal precision (the same for every lethal class:
    obstacle, slope, negative), ground false-obstacle rate on flat to moderate slopes,
    and recall of terrain hazards (crater walls and rims, slopes over the limit)."""
    ratio = lambda a, b: float(counts[a] / counts[b]) if counts[b] else float("nan")  # noqa: E731
    return {
        "rock_recall": ratio("rock_found", "rock_cells_seen"),
        "precision": ratio("obstacle_true", "obstacle_cells"),
        "lethal_precision": ratio("lethal_true", "lethal_cells"),
        "ground_false_obstacle": ratio("ground_lethal", "ground_cells"),
        "hazard_recall": ratio("hazard_found", "hazard_cells_seen"),
    }


@dataclass
class MapRun:
    """A log replayed through the mapper."""

    mapper: Mapper
    sweeps: list[SweepMap]
    #: Seconds each sweep took to become an updated, inflated global costmap.
    seconds: list[float]
    #: The poses the sweeps were placed with (K, 7: t, x, y, z, roll, pitch, yaw).
    poses: np.ndarray
    pose_source: str


def grid_around(xy: np.ndarray, margin: float, resolution: float):
    """(rows, cols, origin) of a grid covering points `xy` (N, 2) plus `margin`, its
    origin on a multiple of the resolution (so that grids of one resolution align)."""
    lo = np.floor((xy.min(axis=0) - margin) / resolution) * resolution
    hi = np.ceil((xy.max(axis=0) + margin) / resolution) * resolution
    cols, rows = np.round((hi - lo) / resolution).astype(int)
    return int(rows), int(cols), (float(lo[0]), float(lo[1]))


def estimated_poses(log) -> np.ndarray:
    """(K, 7) poses from the localization pipeline: x, y, heading from the pose UKF, roll
    and pitch from the attitude UKF, z = 0 (the global map registers sweeps vertically)."""
    from rascal_nav.localization import localize_batch

    out = localize_batch(
        log.batch(), {"datum": log.datum}, log.wheel_radius_m, pose={"track_m": log.track_m}
    )
    est = out["estimates"]
    if len(est) == 0:
        raise ValueError("the localization never started (no good GPS fix while driving straight)")
    t, x, y, heading, roll, pitch = est.T
    return np.column_stack([t, x, y, np.zeros_like(t), roll, pitch, heading])


def map_log(log, *, pose: str = "estimate", progress=None, **config_in) -> MapRun:
    """Replays a simulator log's LIDAR through a global map, one full tilt cycle per
    sweep, placed with the localization's poses (`pose="estimate"`) or the recorded
    truth (`pose="truth"`). `progress(done, total)` is called after each sweep."""
    import time

    if pose == "truth":
        if log.truth is None:
            raise ValueError("--pose truth: the log has no ground truth")
        poses = log.truth[:, :7]
    elif pose == "estimate":
        poses = estimated_poses(log)
    else:
        raise ValueError(f"pose = {pose!r}: use 'estimate' or 'truth'")
    resolution = float(config_in.get("resolution_m", 0.1))
    reach = float(config_in.get("max_range_m", 12.0)) + 1.0
    rows, cols, origin = grid_around(poses[:, 1:3], reach, resolution)
    # The run's own mapping keys, the recorded rover's footprint and clearance (its
    # robot model), then the caller's.
    config = dict(log.mapping)
    config |= {"inscribed_radius_m": log.rover_width_m / 2, "clearance_m": log.rover_clearance_m}
    config |= {k: v for k, v in config_in.items() if k != "resolution_m"}
    if "clear_ray_stride" in config:
        config["clear_ray_stride"] = int(config["clear_ray_stride"])
    mapper = Mapper(rows, cols, resolution, origin, mount=log.lidar_mount, **config)
    tilts = np.column_stack([log.scan_t, log.scan_tilt])
    inside = (log.scan_t >= poses[0, 0]) & (log.scan_t <= poses[-1, 0])
    bounds = [(a, b) for a, b in sweep_bounds(log.scan_tilt) if inside[a] and inside[b - 1]]
    run = MapRun(mapper, [], [], poses, pose)
    for k, (a, b) in enumerate(bounds):
        t0 = time.perf_counter()
        sweep = mapper.integrate(
            log.scan_t[a:b], log.scan_ranges[a:b], log.lidar_angles, tilts, poses
        )
        run.seconds.append(time.perf_counter() - t0)
        run.sweeps.append(sweep)
        if progress:
            progress(k + 1, len(bounds))
    return run


def _survey(scenario: str, seed: int, start_xy, segments, step_s: float):
    """The rover of a seeded world started at `start_xy` (no rocks within 1 m of it),
    driven through `segments` of (duration, v, omega) in steps of `step_s`: (world,
    streams, ranges, an empty Mapper over the world's heightmap)."""
    from rascal_nav import sim

    overrides = {
        "camera.enabled": False,
        "world.start_x_m": float(start_xy[0]),
        "world.start_y_m": float(start_xy[1]),
        "world.start_clear_m": 1.0,
    }
    s = sim.Simulator(scenario, seed=seed, overrides=overrides)
    world = s.world()
    parts, t = [], 0.0
    for duration, v, omega in segments:
        end = t + duration
        while t < end - 1e-9:
            s.command(v, omega)
            t = min(end, t + step_s)
            parts.append(s.run(t))
    b = {k: np.concatenate([p[k] for p in parts]) for k in ("truth", "scan_t", "scan_tilt")}
    ranges = np.concatenate([p["scan_ranges"] for p in parts])
    h = world["heightmap"]
    mapper = Mapper(
        h.shape[0], h.shape[1], world["heightmap_resolution"], world["heightmap_origin"],
        mount=world["lidar_mount"],
    )  # fmt: skip
    return world, b, ranges, mapper


def scan_in_place(scenario: str, seed: int, start_xy, headings: int = 4):
    """The paper's Scan state at `start_xy` of a seeded world: the rover turns to each of
    `headings` directions and stands still through one full tilt sweep there. Sweeps are
    placed with the true pose; those taken while turning are left out. Returns (mapper,
    sweeps, world, truth): the protocol of the mapping accuracy figures (tests,
    docs/benchmarks.md)."""
    turn_s, still_s, omega = 2 * np.pi / headings / 0.5, 6.2, 0.5
    segments = [(turn_s, 0.0, omega), (still_s, 0.0, 0.0)] * headings
    world, b, ranges, mapper = _survey(scenario, seed, start_xy, segments, 0.5)
    poses, tilts = b["truth"][:, :7], np.column_stack([b["scan_t"], b["scan_tilt"]])
    sweeps = []
    for a, e in sweep_bounds(b["scan_tilt"]):
        during = (poses[:, 0] >= b["scan_t"][a]) & (poses[:, 0] <= b["scan_t"][e - 1])
        yaw = np.unwrap(poses[during, 6])
        if len(yaw) and yaw.max() - yaw.min() < 0.02:
            sweeps.append(
                mapper.integrate(b["scan_t"][a:e], ranges[a:e], world["lidar_angles"], tilts, poses)
            )
    return mapper, sweeps, world, Truth.of(world)


def drive_and_map(scenario: str, seed: int, start_xy, duration_s: float = 60.0):
    """Sweeps on the move at `start_xy` of a seeded world: the rover drives a figure of
    eight (`rascal_nav.sim.figure_eight`: 3 m circles at 0.4 m/s) while the LIDAR
    tilts, and every pass of the servo (a half sweep, as Follow takes them) goes into the
    map, each scan placed with the true pose at its own time. Returns (mapper, sweeps,
    world, truth), as `scan_in_place` does."""
    from rascal_nav import sim

    ticks = int(round(duration_s / 0.1))
    segments = [(0.1, *sim.figure_eight(k * 0.1)) for k in range(ticks)]
    world, b, ranges, mapper = _survey(scenario, seed, start_xy, segments, 0.1)
    poses, tilts = b["truth"][:, :7], np.column_stack([b["scan_t"], b["scan_tilt"]])
    inside = (b["scan_t"] >= poses[0, 0]) & (b["scan_t"] <= poses[-1, 0])
    sweeps = [
        mapper.integrate(b["scan_t"][a:e], ranges[a:e], world["lidar_angles"], tilts, poses)
        for a, e in sweep_bounds(b["scan_tilt"], half=True)
        if inside[a] and inside[e - 1]
    ]
    return mapper, sweeps, world, Truth.of(world)


def evaluate(scenario: str, locations: int, seed0: int = 1, moving: bool = False) -> dict:
    """Mapping accuracy over `locations` seeded worlds and random starts: per-sweep and
    global-map counts and rates (see `rates`). Standing sweeps (`scan_in_place`), or
    with `moving` sweeps taken on the move (`drive_and_map`)."""
    rng = np.random.default_rng(seed0)
    per_sweep = dict.fromkeys(SCORE_COUNTS, 0)
    global_map = dict.fromkeys(SCORE_COUNTS, 0)
    for seed in range(seed0, seed0 + locations):
        start = rng.uniform(-15, 15, 2)
        survey = drive_and_map if moving else scan_in_place
        mapper, sweeps, _world, truth = survey(scenario, seed, start)
        for sweep in sweeps:
            for k, v in score_sweep(sweep, truth, mapper.origin).items():
                per_sweep[k] += v
        for k, v in score_map(mapper, truth, tuple(start)).items():
            global_map[k] += v
    return {
        "scenario": scenario,
        "locations": locations,
        "moving": moving,
        "per_sweep": rates(per_sweep) | {"counts": per_sweep},
        "global": rates(global_map) | {"counts": global_map},
    }
