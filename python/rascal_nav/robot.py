"""The robot the navigator drives: sensors in, commands and requests out, a clock.

`Robot` is the seam (docs/architecture.md): the Navigator (rascal_nav.navigator) sees a
robot only through it, so the built-in simulator, a replayed log and a live ROS 2
robot are the same to it. `SimRobot` is the simulator in-process: deterministic, the
same seed gives the same streams bit for bit. What only a simulator knows (the true
pose, the rocks, contacts) is `SimRobot.truth` and `SimRobot.world`, for the harness and
its audit; the navigator never reads them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from rascal_nav.classifier import CLASS_RGB, Camera

#: The simulated rover's sensors differ from a scenario's defaults only here: the camera
#: takes the classifier's two frames a second (rendering the scenario's five cost a
#: quarter of the mission's time), and the IMU has its magnetometer (one of the paper's
#: improvements): GPS course alone let the heading drift 6-9 degrees between straight
#: drives, and the map's rocks with it.
SENSOR_OVERRIDES = {"camera.rate_hz": 2.0, "imu.magnetometer": True}


@dataclass
class SensorFrame:
    """Every sensor message since the previous frame, up to `t` [s]. The columns are
    those of rascal-core's message types: imu (t, gyro xyz [rad/s], accel xyz [m/s^2],
    magnetometer xyz [uT] or NaN), wheels (t, left ticks, right ticks), gps (t, status
    0/2/3, lat, lon, alt, h_acc, v_acc, ground speed, course clockwise from north [deg],
    satellites); scans: their stamps, the tilt of the platform [rad] and ranges (one row
    per scan, the geometry in the robot's description); images: (t, H x W x 3 RGB).
    A robot whose wheels come as odometry (nav_msgs/Odometry) gives `odometry` (t, forward
    speed [m/s], yaw rate [rad/s]) instead of encoder ticks, and an IMU that reports its
    orientation gives `imu_yaw` (t, base_link heading [rad])."""

    t: float
    imu: np.ndarray
    wheels: np.ndarray
    gps: np.ndarray
    scan_t: np.ndarray
    scan_tilt: np.ndarray
    scan_ranges: np.ndarray
    images: list = field(default_factory=list)
    odometry: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    imu_yaw: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))


@dataclass(frozen=True)
class RobotDescription:
    """What the navigator knows of the robot and its site before it starts: its model
    (footprint, limits, response), sensor geometry and calibration, the arm, and the
    site (the datum of its local frame, its extent, where the rover starts, the points
    each rock colour scores)."""

    model: object  # rascal_nav._core.RobotModel
    datum: tuple
    wheel_radius_m: float
    ticks_per_rev: int
    #: angle_min, angle_increment, range_min, range_max of a scan.
    lidar_angles: tuple
    #: the tilt axis's x and z on the body, and the LIDAR's offset above it [m].
    lidar_mount: tuple
    camera: Camera | None
    #: (field strength [uT], inclination [deg], declination [deg]) or None: no magnetometer.
    magnetic_field: tuple | None
    has_arm: bool
    site_half_size_m: float
    start_xy: tuple
    points: dict
    #: The wheels' travel comes as odometry twist (SensorFrame.odometry), not ticks.
    wheel_odometry: bool = False
    #: The base_link -> imu_link rotation (yaw, pitch, roll) [rad].
    imu_mount_ypr: tuple = (0.0, 0.0, 0.0)
    #: Distance between the left and right wheels [m] (the pose filter's default).
    track_m: float = 0.55
    #: The LIDAR's tilt servo holds a tilt when told to (Robot.hold_tilt).
    holds_tilt: bool = False


@dataclass(frozen=True)
class CollectRequest:
    """Pick up the rock a goal was for: a `colour` rock within the arm's reach."""

    goal_id: int
    track_id: int
    colour: str


@dataclass(frozen=True)
class CollectResult:
    request: CollectRequest
    collected: bool
    points: int = 0
    #: The robot's own id of the rock it took (the simulator's rock index).
    rock_id: int | None = None
    #: Why nothing was collected: "no arm", or no such rock within reach.
    reason: str = ""


class Robot(Protocol):
    """What the navigator is driven through."""

    def describe(self) -> RobotDescription: ...

    def clock(self) -> float:
        """The robot's time [s]."""

    def sense(self, until_s: float) -> SensorFrame:
        """Every sensor message up to `until_s` (a simulator advances to it; a live
        robot waits for it)."""

    def command(self, v: float, omega: float) -> None:
        """Drive at v [m/s] and omega [rad/s] until the next command or the timeout."""

    def collect(self, request: CollectRequest) -> CollectResult:
        """Run the collecting arm (a robot without one answers "no arm")."""

    # Optional: a robot whose LIDAR's tilt servo takes a command also has
    #     def hold_tilt(self, tilt_rad: float | None) -> None:
    #         """Hold the scan plane at `tilt_rad` (positive: tipped down); None: sweep."""
    # (the navigator's look-ahead, mission.look_ahead, holds it: see Navigator._look_ahead).


class SimRobot:
    """The built-in simulator as a robot, in-process and deterministic."""

    def __init__(self, config, seed: int, *, arm: bool = True):
        from rascal_nav import sim

        self.config = config
        self.sim = sim.Simulator(config.scenario, seed=seed, overrides=config.sim_overrides)
        self._world = self.sim.world()
        self._arm = arm and config["rover.arm_reach_m"] > 0

    def describe(self) -> RobotDescription:
        c = self.config
        field_ = None
        if c["imu.magnetometer"]:
            field_ = tuple(
                float(c[f"imu.mag_{k}"]) for k in ("field_ut", "inclination_deg", "declination_deg")
            )
        return RobotDescription(
            model=c.robot,
            datum=tuple(self._world["datum"]),
            wheel_radius_m=float(c["rover.wheel_radius_m"]),
            ticks_per_rev=int(c["encoders.ticks_per_rev"]),
            track_m=float(c["rover.track_m"]),
            lidar_angles=tuple(self._world["lidar_angles"]),
            lidar_mount=tuple(self._world["lidar_mount"]),
            camera=Camera.from_params(c.values) if c["camera.enabled"] else None,
            magnetic_field=field_,
            has_arm=self._arm,
            site_half_size_m=float(c["world.size_m"]) / 2,
            start_xy=(float(c["world.start_x_m"]), float(c["world.start_y_m"])),
            points={k: int(c[f"world.points_{k}"]) for k in CLASS_RGB},
            holds_tilt=c["lidar.tilt_rate_dps"] > 0
            and c["lidar.tilt_max_deg"] > c["lidar.tilt_min_deg"],
        )

    def clock(self) -> float:
        return self.sim.time

    def sense(self, until_s: float) -> SensorFrame:
        batch = self.sim.run(until_s)
        self.last_batch = batch  # the harness records it whole (truth included)
        return SensorFrame(
            t=until_s, imu=batch["imu"], wheels=batch["wheels"], gps=batch["gps"],
            scan_t=batch["scan_t"], scan_tilt=batch["scan_tilt"],
            scan_ranges=batch["scan_ranges"], images=batch["images"],
        )  # fmt: skip

    def command(self, v: float, omega: float) -> None:
        self.sim.command(v, omega)

    def hold_tilt(self, tilt_rad: float | None) -> None:
        self.sim.hold_tilt(None if tilt_rad is None else math.degrees(tilt_rad))

    def collect(self, request: CollectRequest) -> CollectResult:
        if not self._arm:
            return CollectResult(request, False, reason="no arm")
        rover = self.sim.rover()
        rock = nearest_target(self.sim.world(), request.colour, (rover["x"], rover["y"]))
        reach = self.config.robot.reach_from_centre_m
        if rock is not None and rock[1] <= reach:
            got = self.sim.collect(rock[0])
            if got is not None:
                return CollectResult(request, True, points=int(got), rock_id=int(rock[0]))
        near = "none" if rock is None else f"{rock[1]:.2f} m"
        why = f"no {request.colour} rock within reach (nearest {near})"
        return CollectResult(request, False, reason=why)

    # The harness's side: truth, never the navigator's.

    def truth(self) -> dict:
        """The rover's true state now."""
        return self.sim.rover()

    def world(self) -> dict:
        """The world as it was built, every rock in place."""
        return self._world


#: The sensors' frames by role, as ROS names them by default (robot.toml renames them).
SENSOR_FRAMES = {
    "base": "base_link", "imu": "imu_link", "gps": "gps_link", "tilt": "lidar_tilt_link",
    "camera": "camera", "camera_optical": "camera_optical",
}  # fmt: skip


def sensor_mounts(params: dict, frames: dict | None = None) -> list[tuple]:
    """The sensors' mounts as static transforms (parent, child, x, z, roll, pitch, yaw) [m,
    rad] from the rover's keys: the IMU and GPS at base_link's origin, the LIDAR's tilt
    axis (the laser turns about it), the camera pitched down and its optical frame (x
    right, y down, z forward)."""
    f = {**SENSOR_FRAMES, **(frames or {})}
    g = lambda key, default: float(params.get(key, default))  # noqa: E731
    return [
        (f["base"], f["imu"], 0.0, 0.0, 0.0, 0.0, 0.0),
        (f["base"], f["gps"], 0.0, 0.0, 0.0, 0.0, 0.0),
        (f["base"], f["tilt"], g("lidar.mount_x_m", 0.35), g("lidar.mount_z_m", 0.45),
         0.0, 0.0, 0.0),
        (f["base"], f["camera"], g("camera.mount_x_m", 0.4), g("camera.mount_z_m", 0.7), 0.0,
         math.radians(g("camera.pitch_deg", 20.0)), 0.0),
        (f["camera"], f["camera_optical"], 0.0, 0.0, -math.pi / 2, 0.0, -math.pi / 2),
    ]  # fmt: skip


def nearest_target(world: dict, colour: str, rover_xy):
    """The present target rock of `colour` nearest the rover: (id, distance) or None."""
    names = list(world["rock_columns"])
    ix, iy, ip = names.index("x"), names.index("y"), names.index("present")
    best = None
    for k, (row, c) in enumerate(zip(world["rocks"], world["rock_colours"], strict=True)):
        if c != colour or row[ip] < 0.5:
            continue
        d = math.dist((row[ix], row[iy]), rover_xy)
        if best is None or d < best[1]:
            best = (k, d)
    return best
