"""The fixed-tilt look-ahead: the paper's "online obstacle detection ... by fixing the
LIDAR at a particular angle" (mission.look_ahead; the navigator holds the servo).

With the tilt held, the scan plane meets the ground a few metres ahead, and every scan
(the LIDAR's rate, faster than the controller's) is a line across the corridor the rover
is about to drive. The map there was made by sweeps; a return that stands more than the
rover's clearance above the mapped ground under it is something the sweeps missed (a
rock seen by too few of a moving sweep's scans) and is lethal at once. A line meeting
level ground at L ahead crosses a rock of height h at L (1 - h / H) from the LIDAR, H its
height over the ground: a rock just over the clearance is seen 3 m ahead with L = 4 m.

`held_tilt` is the hold for a look-ahead distance; `scan_points` places scans in the map
frame (the navigator's pose, the LIDAR's mount); `spot` finds the returns the map did
not expect in the corridor.
"""

from __future__ import annotations

import math

import numpy as np

from rascal_nav.rotations import rotation_matrix

#: The scan's own heights are registered on the mapped ground (the median of the
#: differences, as the mapper registers a sweep) from at least this many returns on it.
MIN_GROUND_RETURNS = 20
#: A return counts only between two that stand as high (a glint is one return; a rock
#: over the clearance spans a dozen of a 0.25-degree scan's rays at 3 m).
RUN = 3
#: ... and only nearer than this share of the distance to the line's own ground returns
#: beside it (their median, within BESIDE_RAYS of it either side): a return where the
#: line meets the ground stands high only by the map's error there (far out, the sweeps'
#: heights err by a decimetre on rough ground), and the held line crosses a rock over
#: the clearance short of the ground (module doc).
NEARER_THAN_GROUND, BESIDE_RAYS = 0.85, 40
#: Returns within this of the mapped ground are the line's ground [m].
GROUND_BAND_M = 0.05


def held_tilt(lidar_mount, base_height_m: float, look_ahead_m: float) -> float:
    """The tilt [rad] (positive: tipped down) at which the scan plane's centre ray meets
    level ground `look_ahead_m` ahead of the tilt axis; `lidar_mount` is (axis x, axis z,
    optical centre above the axis) on the body, `base_height_m` the body over the ground."""
    _, axis_z, offset_z = lidar_mount
    height = base_height_m + axis_z + offset_z
    return math.atan2(height, look_ahead_m)


def scan_points(ranges, tilts, lidar_angles, lidar_mount, pose) -> tuple[np.ndarray, np.ndarray]:
    """Scans' returns in the map frame: `ranges` (k, n), `tilts` (k,) [rad], the scan's
    (angle_min, increment, range_min, range_max), the mount as in `held_tilt`, and the
    rover's pose (x, y, heading, roll, pitch) with its body origin at z = 0. Returns the
    points (k, n, 3) and which are returns within the LIDAR's range (k, n)."""
    ranges = np.atleast_2d(np.asarray(ranges, float))
    tilts = np.asarray(tilts, float).reshape(-1, 1)
    angle_min, increment, range_min, range_max = lidar_angles
    axis_x, axis_z, offset_z = lidar_mount
    theta = angle_min + increment * np.arange(ranges.shape[1])
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(ranges) & (ranges >= range_min) & (ranges <= range_max)
    r = np.where(valid, ranges, 0.0)
    lx, ly = r * np.cos(theta), r * np.sin(theta)
    c, s = np.cos(tilts), np.sin(tilts)
    # The scan plane turned about the body's y axis by the tilt, the optical centre
    # offset_z above the axis and turned with it.
    body = np.stack([c * lx + axis_x + s * offset_z, ly, -s * lx + axis_z + c * offset_z], axis=-1)
    x, y, heading, roll, pitch = pose
    world = body @ rotation_matrix(roll, pitch, heading).T
    world[..., 0] += x
    world[..., 1] += y
    return world, valid


def spot(points, valid, ground_z, origin, resolution: float, corridor, radius_m: float,
         clearance_m: float, known, sensor_xy) -> np.ndarray:  # fmt: skip
    """The cells (flat indices into `ground_z`'s grid, sorted, unique) where returns stand
    more than `clearance_m` above the mapped ground, within `radius_m` of a `corridor`
    point (m, 2), in a run of RUN such returns of one scan, nearer to `sensor_xy` (the
    rover) than NEARER_THAN_GROUND of the ground returns beside it (BESIDE_RAYS either
    side), on cells `known` (a bool grid) does not already hold an obstacle. `points`,
    `valid` as `scan_points` gives them; `ground_z` NaN where no ground is mapped (no
    judgement there)."""
    points, valid = np.asarray(points), np.asarray(valid)
    rows, cols = ground_z.shape
    col = np.floor((points[..., 0] - origin[0]) / resolution).astype(int)
    row = np.floor((points[..., 1] - origin[1]) / resolution).astype(int)
    inside = valid & (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
    flat = np.where(inside, row * cols + col, 0)
    gz = np.where(inside, ground_z.reshape(-1)[flat], np.nan)
    rise = points[..., 2] - gz
    on_ground = np.isfinite(rise)
    if on_ground.sum() < MIN_GROUND_RETURNS:
        return np.zeros(0, dtype=np.int64)
    # The scan's heights on the map's: the pose's z (0 here) against the map's frame.
    rise = rise - np.median(rise[on_ground])
    with np.errstate(invalid="ignore"):
        high = on_ground & (rise > clearance_m)
        ground = on_ground & (np.abs(rise) < GROUND_BAND_M)
    high &= ~known.reshape(-1)[flat]
    corridor = np.asarray(corridor, float).reshape(-1, 2)
    if not high.any() or len(corridor) == 0:
        return np.zeros(0, dtype=np.int64)
    k = np.flatnonzero(high)
    xy = points[..., :2].reshape(-1, 2)[k]
    near = np.hypot(*(xy[:, None, :] - corridor[None, :, :]).transpose(2, 0, 1)) <= radius_m
    high.reshape(-1)[k[~near.any(axis=1)]] = False
    # Nearer than the line's ground beside it (the candidates are few: one by one).
    reach = np.hypot(points[..., 0] - sensor_xy[0], points[..., 1] - sensor_xy[1])
    n = high.shape[1]
    for scan, i in zip(*np.nonzero(high), strict=True):
        lo, hi = max(0, i - BESIDE_RAYS), min(n, i + BESIDE_RAYS + 1)
        beside = reach[scan, lo:hi][ground[scan, lo:hi]]
        if len(beside) < BESIDE_RAYS or reach[scan, i] >= NEARER_THAN_GROUND * np.median(beside):
            high[scan, i] = False
    # In runs of at least RUN returns along the scan.
    run = np.zeros_like(high)
    for start in range(RUN):
        window = np.ones_like(high)
        for d in range(RUN):
            shift = d - start
            shifted = np.zeros_like(high)
            if shift >= 0:
                shifted[:, : high.shape[1] - shift] = high[:, shift:]
            else:
                shifted[:, -shift:] = high[:, :shift]
            window &= shifted
        run |= window
    return np.unique(flat[high & run])
