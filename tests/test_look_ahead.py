"""The fixed-tilt look-ahead (mission.look_ahead, rascal_nav.look_ahead): the held scan
plane where the simulator puts it, the returns that stand clear of the mapped ground in
the corridor found and no others, and a navigator that repairs its plan round what its
sweeps missed without stopping."""

import math

import numpy as np
from test_navigator import _drive

from rascal_nav import mission
from rascal_nav.look_ahead import held_tilt, scan_points, spot
from rascal_nav.navigator import Navigator
from rascal_nav.robot import SimRobot
from rascal_nav.rotations import Rigid2


def test_the_held_scan_plane_lies_on_the_ground_where_the_simulator_puts_it():
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, 3)
    d = robot.describe()
    assert d.holds_tilt
    robot.sense(1.0)
    tilt = held_tilt(d.lidar_mount, d.wheel_radius_m, 4.0)
    robot.hold_tilt(tilt)
    frame = robot.sense(3.0)
    held = np.abs(frame.scan_tilt - tilt) < 1e-9
    assert held[-40:].all()  # at 40 Hz, the last second all held
    truth, world = robot.truth(), robot.world()
    pose = (truth["x"], truth["y"], truth["yaw"], truth["roll"], truth["pitch"])
    points, valid = scan_points(frame.scan_ranges[-1:], frame.scan_tilt[-1:], d.lidar_angles,
                                d.lidar_mount, pose)  # fmt: skip
    p = points[valid]
    hm, (ox, oy), res = world["heightmap"], world["heightmap_origin"], world["heightmap_resolution"]
    ground = np.asarray(hm)[((p[:, 1] - oy) / res).astype(int), ((p[:, 0] - ox) / res).astype(int)]
    err = p[:, 2] + truth["z"] - ground
    assert len(p) > 300 and np.percentile(np.abs(err), 90) < 0.01
    # The centre ray meets the (near level) ground about 4 m ahead of the tilt axis.
    ahead = (p[:, 0] - truth["x"]) * math.cos(truth["yaw"]) + (p[:, 1] - truth["y"]) * math.sin(
        truth["yaw"]
    )
    across = -(p[:, 0] - truth["x"]) * math.sin(truth["yaw"]) + (p[:, 1] - truth["y"]) * math.cos(
        truth["yaw"]
    )
    centre = ahead[np.abs(across) < 0.2] - d.lidar_mount[0]
    assert 3.2 < np.median(centre) < 4.8


def _line(across, z):
    """One scan's points, the rover at the origin heading along x: the line meets the
    ground 4 m ahead; where `z` stands above it the ray met something 3 m ahead."""
    across = np.asarray(across, float)
    x = np.where(np.asarray(z) > 0.0, 3.0, 4.0)
    return np.stack([x, across * x / 4.0, np.asarray(z, float)], axis=-1)[None]


def test_spot_finds_what_stands_clear_of_the_ground_in_the_corridor_and_nothing_else():
    res, origin = 0.1, (-5.0, -5.0)
    ground = np.zeros((100, 100))
    known = np.zeros((100, 100), bool)
    across = np.linspace(-3.0, 3.0, 121)  # every 5 cm
    corridor = np.column_stack([np.linspace(0.0, 5.0, 51), np.zeros(51)])
    kw = dict(ground_z=ground, origin=origin, resolution=res, corridor=corridor,
              radius_m=0.6, clearance_m=0.15, known=known, sensor_xy=(0.0, 0.0))  # fmt: skip

    def spotted(z, shift=0.0):
        points = _line(across, z)
        points[0, :, 2] += shift
        return spot(points, np.ones(points.shape[:2], bool), **kw)

    assert len(spotted(np.zeros_like(across))) == 0  # level ground
    box = np.where(np.abs(across - 0.2) <= 0.1, 0.25, 0.0)  # 0.25 m high, in the corridor
    cells = spotted(box)
    rows, cols = np.divmod(cells, 100)
    ys = origin[1] + (rows + 0.5) * res
    assert len(cells) >= 1 and np.all(np.abs(ys - 0.15) <= 0.15)
    assert np.all(np.abs(origin[0] + (cols + 0.5) * res - 3.0) <= 0.1)
    lone = np.where((across > 0.18) & (across < 0.27), 0.25, 0.0)  # two returns: a glint
    assert len(spotted(lone)) == 0
    # Where the line meets the ground, a return high by the map's error is no rock.
    points = _line(across, np.where(np.abs(across - 0.2) <= 0.1, 0.2, 0.0))
    points[0, :, 0] = 4.0
    assert len(spot(points, np.ones(points.shape[:2], bool), **kw)) == 0
    low = np.where(np.abs(across - 0.2) <= 0.1, 0.1, 0.0)  # under the clearance
    assert len(spotted(low)) == 0
    outside = np.where(np.abs(across - 2.0) <= 0.1, 0.25, 0.0)  # 2 m off the plan
    assert len(spotted(outside)) == 0
    # The scan's heights registered on the map's: the pose 0.3 m low changes nothing.
    assert np.array_equal(spotted(box, shift=-0.3), cells)
    known[cells // 100, cells % 100] = True  # a rock the map holds already
    assert len(spotted(box)) == 0


class _PhantomRobot(SimRobot):
    """The simulator, with a box the sweeps never saw: it shows in scans taken at the held
    tilt once `box` is set (x, y, half side, height over the ground), in the world frame."""

    box = None

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.held = None

    def hold_tilt(self, tilt_rad):
        super().hold_tilt(tilt_rad)
        self.held = tilt_rad

    def sense(self, until_s):
        frame = super().sense(until_s)
        if self.box is None or self.held is None or not len(frame.scan_t):
            return frame
        bx, by, half, height = self.box
        d, t = self.describe(), self.truth()
        world = self.world()
        res, (ox, oy) = world["heightmap_resolution"], world["heightmap_origin"]
        floor = float(np.asarray(world["heightmap"])[int((by - oy) / res), int((bx - ox) / res)])
        pose = (t["x"], t["y"], t["yaw"], t["roll"], t["pitch"])
        n = frame.scan_ranges.shape[1]
        for k in np.flatnonzero(np.abs(frame.scan_tilt - self.held) < 1e-9):
            tilt = frame.scan_tilt[k : k + 1]
            o, _ = scan_points(np.zeros((1, n)), tilt, d.lidar_angles, d.lidar_mount, pose)
            u, _ = scan_points(np.ones((1, n)), tilt, d.lidar_angles, d.lidar_mount, pose)
            o, u = o[0] + [0, 0, t["z"]], u[0] + [0, 0, t["z"]]
            u = u - o
            lo = np.array([bx - half, by - half, floor]) - o
            hi = np.array([bx + half, by + half, floor + height]) - o
            with np.errstate(divide="ignore", invalid="ignore"):
                a, b = lo / u, hi / u
            near = np.nanmax(np.minimum(a, b), axis=1)
            far = np.nanmin(np.maximum(a, b), axis=1)
            hit = (near <= far) & (near > 0)
            ranges = frame.scan_ranges[k]
            frame.scan_ranges[k] = np.where(hit & (near < ranges), near, ranges)
        return frame


def test_the_look_ahead_repairs_the_plan_round_what_the_sweeps_missed_without_stopping():
    cfg = mission.mission_config("rockyard", {"mission.look_ahead": True})
    robot = _PhantomRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    outs = _drive(nav, robot, 2.0)

    def step():
        robot.command(*outs[-1].cmd)  # (as _drive does, the last command carried on)
        out = nav.step(robot.sense(round(nav.t + nav.tick_s, 9)))
        for tilt in out.tilt:
            robot.hold_tilt(tilt)
        outs.append(out)

    # Following with the tilt held and moving, the plan running on 4 m ahead.
    while not (nav.tilt_hold is not None and outs[-1].cmd[0] > 0.2
               and np.hypot(*(nav._path_ahead(5.0)[-1] - nav.est[1:3])) > 4.0):  # fmt: skip
        assert nav.t < 200.0, "never held on a long plan"
        step()
    ahead = nav._path_ahead(3.0)[-1]
    # The box where the plan is 3 m ahead: carried into the world by the rover's pose in
    # both (the map frame drifts from the world's).
    truth = robot.truth()
    world_from_map = Rigid2.between((truth["x"], truth["y"], truth["yaw"]), tuple(nav.est[1:4]))
    bx, by = world_from_map.point(*ahead)
    robot.box = (bx, by, 0.15, 0.3)
    before = dict(nav.look_ahead)
    start = len(outs)
    while nav.t < outs[start - 1].t + 1.5:
        step()
    outs = outs[start:]
    spotted = np.concatenate(nav.spotted)
    rows, cols = np.divmod(spotted, nav.base.shape[1])
    xs = nav.origin[0] + (cols + 0.5) * nav.res
    ys = nav.origin[1] + (rows + 0.5) * nav.res
    assert len(spotted) and np.all(np.hypot(xs - ahead[0], ys - ahead[1]) < 0.6)
    assert nav.look_ahead["repairs"] > before["repairs"]
    # The new plan keeps the footprint off the box, and the rover never stood.
    plan = nav.path
    assert np.min(np.hypot(plan[:, 0] - ahead[0], plan[:, 1] - ahead[1])) > nav.inscribed_m
    assert all(o.state == "Follow" for o in outs)
    assert min(o.cmd[0] for o in outs) > 0.05
