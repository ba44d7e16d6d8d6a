"""`rascal drive --robot ros2`: the Navigator live on a ROS 2 robot's topics.

`Ros2Robot` is the robot seam (rascal_nav.robot.Robot) over DDS: it takes the drivers'
messages (rascal_nav.ros2.sensors), checks each (its frame against robot.toml, its stamp
against the robot's clock, its values), keeps the good ones in stamp order and hands the
navigator everything up to each tick. A message that fails a check is counted by stream
and reason (`rejected`), never raised. `drive` runs the navigator's loop on it and
publishes what the navigator publishes (docs/ros2.md lists the topics).

Time. Without `use_sim_time` the robot's clock is the wall clock; with it, /clock
(rosgraph_msgs/Clock). The navigator's clock starts at zero at its first tick
(`origin_s` of robot time) and every stamp it publishes is put back on the robot's.

Safety. A stream that has spoken and falls silent past its timeout (robot.toml
[timeouts]) stops the rover and says which; the rover drives again when it returns.
/clock silent (a simulator gone) stops it too. On SIGINT, SIGTERM or a crash the last
thing published on /cmd_vel is a zero twist.
"""

from __future__ import annotations

import bisect
import functools
import json
import math
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rascal_nav.robot import CollectResult, RobotDescription, SensorFrame
from rascal_nav.ros2 import messages as M
from rascal_nav.ros2 import sensors
from rascal_nav.ros2.dds import Node
from rascal_nav.rotations import base_yaw

#: A stamp further than this behind the robot's clock is stale, ahead of it is from the
#: future [s] (a driver with a wrong clock, a replayed bag into a live graph).
STALE_S, FUTURE_S = 5.0, 0.5
#: How long a scan waits for the tilt joint's angle at its stamp [s of robot time].
TILT_WAIT_S = 0.25
#: The streams whose silence stops the rover (the rest disable what they feed).
ESSENTIAL = ("imu", "wheels", "scan")


@dataclass
class StreamHealth:
    timeout_s: float
    last_stamp: float | None = None  # robot time of the latest good message
    lost: bool = False
    messages: int = 0


class Ros2Robot:
    """A ROS 2 robot as the navigator's Robot (see the module's docstring)."""

    def __init__(
        self, node: Node, rc, config, *, use_sim_time: bool = False, fuse=("gps", "imu", "wheels")
    ):
        self.node, self.rc, self.config = node, rc, config
        #: What the robot is told: /cmd_vel and the arm's request (and what the navigator
        #: publishes beside them).
        self.publishers = Publishers(node, rc)
        self.use_sim_time = use_sim_time
        self.fuse = tuple(fuse)
        t, sub = rc.topics, node.subscription
        self.subs = {
            "imu": sub(t["imu"], "sensor_msgs/msg/Imu", "sensor"),
            "mag": sub(t["mag"], "sensor_msgs/msg/MagneticField", "sensor"),
            "fix": sub(t["fix"], "sensor_msgs/msg/NavSatFix", "sensor"),
            "fix_velocity": sub(
                t["fix_velocity"], "geometry_msgs/msg/TwistWithCovarianceStamped", "sensor"
            ),
            "scan": sub(t["scan"], "sensor_msgs/msg/LaserScan", "sensor"),
            "joint_states": sub(t["joint_states"], "sensor_msgs/msg/JointState", "sensor"),
            "image": sub(t["image"], "sensor_msgs/msg/Image", "sensor"),
            "compressed_image": sub(
                t["compressed_image"], "sensor_msgs/msg/CompressedImage", "sensor"
            ),
            "goal": sub(t["goal"], "geometry_msgs/msg/PoseStamped", "sensor"),
            "collect_result": sub(t["collect_result"], "std_msgs/msg/String", "events"),
            "tf_static": sub(t["tf_static"], "tf2_msgs/msg/TFMessage", "latched"),
        }
        if rc.wheels == "odom":
            self.subs["odom"] = sub(t["odom"], "nav_msgs/msg/Odometry", "sensor")
        if use_sim_time:
            self.subs["clock"] = sub(t["clock"], "rosgraph_msgs/msg/Clock", "sensor")
        to = rc.timeouts
        self.health = {k: StreamHealth(to[k]) for k in ("imu", "wheels", "fix", "scan", "image")}
        self.sim_time = None
        self.clock_wall = None  # wall time of the latest /clock
        self.rejected: dict[str, dict[str, int]] = {}
        self.imu_rows, self.wheel_rows, self.gps_rows, self.images = [], [], [], []
        self.imu_paired = []  # IMU rows with their magnetometer columns
        self.scans = []  # (t, ranges) waiting for their tilt
        self.scan_rows = []  # (t, tilt, ranges)
        self.tilts_t, self.tilts = [], []
        self.mags = {}  # stamp (ns) -> body field [uT]
        self.mag_messages = 0
        self.velocities = []  # (t, message)
        self.fixes = []  # (t, NavSatFix) waiting for their velocity
        self.goals = []  # operator goals (navigator.Goal)
        self.results = []
        self.static_frames = {}
        self.lidar_geometry = None
        self.odom_rows = []  # (t, v, omega) from /odom
        self.imu_yaw_rows = []  # (t, quaternion x, y, z, w) of IMUs that report one
        self.ticks_per_rev = int(config["encoders.ticks_per_rev"])
        self.metres_per_tick = (
            sensors.TAU * float(config["rover.wheel_radius_m"]) / self.ticks_per_rev
        )
        self.origin_s = 0.0

    # The clock.

    def clock(self) -> float:
        """Robot time [s]: /clock's with use_sim_time, else the wall clock's."""
        if self.use_sim_time:
            return self.sim_time if self.sim_time is not None else math.nan
        return time.time()

    def clock_silent_s(self) -> float:
        """Wall seconds since /clock last ticked (0 without use_sim_time)."""
        if not self.use_sim_time:
            return 0.0
        return math.inf if self.clock_wall is None else time.monotonic() - self.clock_wall

    # Taking messages.

    def reject(self, stream: str, reason: str) -> None:
        """Counts a message of `stream` rejected for `reason` (said once per stream)."""
        by = self.rejected.setdefault(stream, {})
        by[reason] = by.get(reason, 0) + 1
        if sum(by.values()) == 1:
            print(
                f"rascal drive: warning: {self.rc.topics.get(stream, stream)}: a message "
                f"rejected ({reason}); further ones are counted",
                file=sys.stderr,
            )

    def _stamp_ok(self, stream: str, msg, frame: str | None) -> float | None:
        t = M.seconds(msg.header.stamp)
        if frame is not None and msg.header.frame_id != frame:
            self.reject(stream, "wrong_frame")
            return None
        now = self.clock()
        if not math.isfinite(t) or (math.isfinite(now) and t < now - STALE_S):
            self.reject(stream, "stale_stamp")
            return None
        if math.isfinite(now) and t > now + FUTURE_S:
            self.reject(stream, "future_stamp")
            return None
        return t

    def poll(self) -> None:
        """Takes every message that has arrived."""
        if "clock" in self.subs:
            for msg in self.subs["clock"].take():
                t = M.seconds(msg.clock)
                if math.isfinite(t) and (self.sim_time is None or t >= self.sim_time):
                    self.sim_time, self.clock_wall = t, time.monotonic()
        frames = self.rc.frames
        for msg in self.subs["mag"].take():
            t = self._stamp_ok("mag", msg, frames["imu"])
            f = msg.magnetic_field
            if t is not None and all(math.isfinite(v) for v in (f.x, f.y, f.z)):
                self.mags[round(t * 1e9)] = (f.x * 1e6, f.y * 1e6, f.z * 1e6)
                self.mag_messages += 1
            elif t is not None:
                self.reject("mag", "not_finite")
        if len(self.mags) > 500:  # fields whose IMU sample never came
            for k in sorted(self.mags)[:-100]:
                del self.mags[k]
        for msg in self.subs["imu"].take():
            t = self._stamp_ok("imu", msg, frames["imu"])
            if t is None:
                continue
            w, a = msg.angular_velocity, msg.linear_acceleration
            values = (w.x, w.y, w.z, a.x, a.y, a.z)
            if not all(math.isfinite(v) for v in values):
                self.reject("imu", "not_finite")
                continue
            self.imu_rows.append((t, *values))  # its field is paired in `sense`
            q = msg.orientation
            quaternion = (q.x, q.y, q.z, q.w)
            norm = math.sqrt(sum(c * c for c in quaternion))
            if msg.orientation_covariance[0] >= 0 and abs(norm - 1.0) < 0.01:
                self.imu_yaw_rows.append((t, *quaternion))  # REP-145: -1 is no orientation
            self._heard("imu", t)
        for msg in self.subs["fix_velocity"].take():
            t = self._stamp_ok("fix_velocity", msg, frames["gps"])
            if t is not None:
                self.velocities.append((t, msg))

        for msg in self.subs["fix"].take():
            t = self._stamp_ok("fix", msg, frames["gps"])
            if t is None:
                continue
            if msg.status.status >= 0 and not (
                math.isfinite(msg.latitude) and math.isfinite(msg.longitude)
            ):
                self.reject("fix", "not_finite")
                continue
            self.fixes.append((t, msg))  # its velocity is paired in `sense`
            self._heard("fix", t)
        for msg in self.subs["joint_states"].take():
            self._joint_state(msg)
        if "odom" in self.subs:
            for msg in self.subs["odom"].take():
                self._odometry(msg)
        for msg in self.subs["scan"].take():
            t = self._stamp_ok("scan", msg, frames["laser"])
            if t is None:
                continue
            geometry = (msg.angle_min, msg.angle_increment, msg.range_min, msg.range_max)
            if self.lidar_geometry is None:
                self.lidar_geometry = (geometry, len(msg.ranges))
            if (geometry, len(msg.ranges)) != self.lidar_geometry:
                self.reject("scan", "geometry_changed")
                continue
            self.scans.append((t, np.asarray(msg.ranges, np.float32)))
        self._match_tilts()
        for name in ("image", "compressed_image"):
            for msg in self.subs[name].take():
                t = self._stamp_ok("image", msg, frames["camera"])
                if t is None:
                    continue
                rgb = sensors.rgb_of(msg)
                if rgb is None:
                    self.reject("image", "undecodable")
                    continue
                self.images.append((t, rgb))
                self._heard("image", t)
        for msg in self.subs["goal"].take():
            self._goal(msg)
        for msg in self.subs["collect_result"].take():
            try:
                self.results.append(json.loads(msg.data))
            except ValueError:
                self.reject("collect_result", "not_json")
        for msg in self.subs["tf_static"].take():
            for tr in msg.transforms:
                self.static_frames[tr.child_frame_id] = tr.header.frame_id

    def _heard(self, stream: str, t: float) -> None:
        h = self.health[stream]
        h.messages += 1
        if h.last_stamp is None or t > h.last_stamp:
            h.last_stamp = t
        if h.lost:
            h.lost = False
            print(f"rascal drive: {self.rc.topics.get(stream, stream)} is back", file=sys.stderr)

    def _joint_state(self, msg) -> None:
        t = self._stamp_ok("joint_states", msg, None)
        if t is None:
            return
        joints = self.rc.joints
        names = list(msg.name)
        if len(msg.position) < len(names):
            self.reject("joint_states", "no_positions")
            return
        position = dict(zip(names, msg.position, strict=False))
        if joints["tilt"] in position:
            tilt = position[joints["tilt"]]
            if math.isfinite(tilt) and (not self.tilts_t or t > self.tilts_t[-1]):
                self.tilts_t.append(t)
                self.tilts.append(tilt)
            elif not math.isfinite(tilt):
                self.reject("joint_states", "not_finite")
        if self.rc.wheels == "joint_states" and joints["left_wheel"] in position:
            left, right = (
                position[joints["left_wheel"]],
                position.get(joints["right_wheel"], math.nan),
            )
            if not (math.isfinite(left) and math.isfinite(right)):
                self.reject("joint_states", "not_finite")
                return
            k = self.ticks_per_rev / sensors.TAU
            self.wheel_rows.append((t, round(left * k), round(right * k)))
            self._heard("wheels", t)

    def _odometry(self, msg) -> None:
        """nav_msgs/Odometry: its twist's forward speed and yaw rate are the wheels'."""
        t = self._stamp_ok("odom", msg, None)
        if t is None:
            return
        v, w = msg.twist.twist.linear.x, msg.twist.twist.angular.z
        if not (math.isfinite(v) and math.isfinite(w)):
            self.reject("odom", "not_finite")
            return
        self.odom_rows.append((t, v, w))
        self._heard("wheels", t)

    def _match_tilts(self) -> None:
        """Scans get the tilt joint's angle at their stamp (interpolated); one whose stamp
        the joint's stream has not passed within TILT_WAIT_S is rejected."""
        waiting = []
        for t, ranges in self.scans:
            k = bisect.bisect_left(self.tilts_t, t)
            if k < len(self.tilts_t) and self.tilts_t[k] == t:
                tilt = self.tilts[k]
            elif 0 < k < len(self.tilts_t):
                a, b = self.tilts_t[k - 1], self.tilts_t[k]
                tilt = self.tilts[k - 1] + (self.tilts[k] - self.tilts[k - 1]) * (t - a) / (b - a)
            else:
                now = self.clock()
                if math.isfinite(now) and now - t > TILT_WAIT_S:
                    self.reject("scan", "no_tilt")
                else:
                    waiting.append((t, ranges))
                continue
            self.scan_rows.append((t, tilt, ranges))
            self._heard("scan", t)
        self.scans = waiting
        if len(self.tilts_t) > 400:
            del self.tilts_t[:-200], self.tilts[:-200]

    def _goal(self, msg) -> None:
        from rascal_nav.navigator import Goal

        frames = self.rc.frames
        p = msg.pose.position
        if not (math.isfinite(p.x) and math.isfinite(p.y)):
            self.reject("goal", "not_finite")
            return
        frame = {frames["map"]: "world", frames["odom"]: "map"}.get(msg.header.frame_id)
        if frame is None:
            self.reject("goal", "wrong_frame")
            return
        self.goals.append(Goal(float(p.x), float(p.y), frame))

    # The Robot protocol.

    def describe(self, datum=None, magnetometer: bool = True) -> RobotDescription:
        """The robot as robot.toml and the rover's keys give it; `datum` when robot.toml
        has none (a first fix's), the magnetometer fused when it has one."""
        from rascal_nav.classifier import CLASS_RGB, Camera

        c, rc = self.config, self.rc
        field_ = None
        if c["imu.magnetometer"] and magnetometer:
            field_ = tuple(
                float(c[f"imu.mag_{k}"]) for k in ("field_ut", "inclination_deg", "declination_deg")
            )
        fov, step = (
            math.radians(float(c["lidar.fov_deg"])),
            math.radians(float(c["lidar.step_deg"])),
        )
        angles = (-fov / 2, step, float(c["lidar.range_min_m"]), float(c["lidar.range_max_m"]))
        if self.lidar_geometry is not None:
            angles = tuple(float(v) for v in self.lidar_geometry[0])
        datum = rc.datum or datum or (0.0, 0.0, 0.0)
        return RobotDescription(
            model=c.robot,
            datum=tuple(datum),
            wheel_radius_m=float(c["rover.wheel_radius_m"]),
            ticks_per_rev=self.ticks_per_rev,
            lidar_angles=angles,
            lidar_mount=(
                float(c["lidar.mount_x_m"]),
                float(c["lidar.mount_z_m"]),
                float(c["lidar.offset_z_m"]),
            ),
            camera=Camera.from_params(c.values) if c["camera.enabled"] else None,
            magnetic_field=field_,
            has_arm=rc.arm,
            site_half_size_m=rc.half_size_m,
            start_xy=tuple(rc.start_xy),
            points={k: int(c[f"world.points_{k}"]) for k in CLASS_RGB},
            wheel_odometry=rc.wheels == "odom",
            imu_mount_ypr=tuple(rc.imu_mount_ypr),
            holds_tilt=rc.tilt_command,
        )

    def sense(self, until_s: float, *, timeout_s: float = 1.0) -> SensorFrame | None:
        """Every message up to robot time `until_s`, in the navigator's time (robot time less
        `origin_s`); waits for the clock to get there, at most `timeout_s` of wall time
        (None: the clock did not get there)."""
        deadline = time.monotonic() + timeout_s
        while True:
            self.poll()
            now = self.clock()
            if math.isfinite(now) and now >= until_s:
                break
            if time.monotonic() > deadline:
                return None
            time.sleep(0.001 if self.use_sim_time else min(0.005, max(0.0, until_s - now)))
        o = self.origin_s
        self._pair(until_s)

        def upto(rows, width):
            keep = [r for r in rows if r[0] > until_s]
            take = sorted((r for r in rows if r[0] <= until_s), key=lambda r: r[0])
            rows[:] = keep
            arr = np.array(take, float).reshape(-1, width)
            arr[:, 0] -= o
            return arr

        imu, wheels, gps = (
            upto(self.imu_paired, 10),
            upto(self.wheel_rows, 3),
            upto(self.gps_rows, 10),
        )
        if "gps" not in self.fuse:
            gps = gps[:0]
        odometry, quaternions = upto(self.odom_rows, 3), upto(self.imu_yaw_rows, 5)
        imu_yaw = np.zeros((0, 2))
        if len(quaternions):
            yaw = base_yaw(quaternions[:, 1:], self.rc.imu_mount_ypr)
            imu_yaw = np.column_stack([quaternions[:, 0], yaw])
        scans = sorted((s for s in self.scan_rows if s[0] <= until_s), key=lambda s: s[0])
        self.scan_rows = [s for s in self.scan_rows if s[0] > until_s]
        width = self.lidar_geometry[1] if self.lidar_geometry else 0
        images = [(t - o, rgb) for t, rgb in self.images if t <= until_s]
        self.images = [(t, rgb) for t, rgb in self.images if t > until_s]
        return SensorFrame(
            t=until_s - o,
            imu=imu,
            wheels=wheels,
            gps=gps,
            scan_t=np.array([s[0] - o for s in scans]),
            scan_tilt=np.array([s[1] for s in scans]),
            scan_ranges=np.stack([s[2] for s in scans])
            if scans
            else np.zeros((0, width), np.float32),
            images=images,
            odometry=odometry,
            imu_yaw=imu_yaw,
        )

    def _pair(self, until_s: float) -> None:
        """Each IMU sample with its field, each fix with its velocity, up to `until_s`.
        Done here, not as they arrive: topics are separate writers, and a sample's partner
        may come a moment after it. The poll that saw the clock pass `until_s` took every
        stream after the clock, so all that was published before that tick is here."""
        keep = []
        for row in self.imu_rows:
            if row[0] > until_s:
                keep.append(row)
                continue
            mag = self.mags.pop(round(row[0] * 1e9), (math.nan,) * 3)
            self.imu_paired.append((*row, *mag))
        self.imu_rows = keep
        keep = []
        for t, msg in self.fixes:
            if t > until_s:
                keep.append((t, msg))
                continue
            velocity = min(self.velocities, key=lambda v: abs(v[0] - t), default=None)
            near = velocity if velocity is not None and abs(velocity[0] - t) <= 0.1 else None
            self.gps_rows.append(sensors.gps_row(msg, near[1] if near else None))
        self.fixes = keep
        self.velocities = [v for v in self.velocities if v[0] > until_s - 1.0]

    def lost_streams(self) -> list[tuple[str, float]]:
        """Streams that spoke and are now silent past their timeout: (stream, seconds)."""
        now = self.clock()
        out = []
        for name, h in self.health.items():
            if h.last_stamp is None or not math.isfinite(now):
                continue
            silent = now - h.last_stamp
            if silent > h.timeout_s:
                if not h.lost:
                    h.lost = True
                    print(
                        f"rascal drive: {self.rc.topics.get(name, name)} silent for {silent:.1f} s"
                        + (": rover stopped" if name in ESSENTIAL else ""),
                        file=sys.stderr,
                    )
                out.append((name, silent))
        return out

    def command(self, v: float, omega: float) -> None:
        self.publishers.command(v, omega)

    def hold_tilt(self, tilt_rad: float | None) -> None:
        """The tilt servo told to hold `tilt_rad` (None: to sweep; NaN on the wire)."""
        if self.publishers.tilt is not None:
            self.publishers.tilt.publish(
                M.idl("std_msgs/msg/Float64")(data=math.nan if tilt_rad is None else tilt_rad)
            )

    def collect(self, request, timeout_s: float = 5.0) -> CollectResult:
        if not self.rc.arm:
            return CollectResult(request, False, reason="no arm")
        self.publishers.collect.publish(
            M.string(
                json.dumps(
                    {
                        "goal_id": request.goal_id,
                        "track_id": request.track_id,
                        "colour": request.colour,
                    }
                )
            )
        )
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.poll()
            for k, d in enumerate(self.results):
                if d.get("goal_id") == request.goal_id:
                    del self.results[k]
                    return CollectResult(
                        request,
                        bool(d.get("collected")),
                        int(d.get("points") or 0),
                        d.get("rock_id"),
                        str(d.get("reason", "")),
                    )
            time.sleep(0.002)
        return CollectResult(
            request, False, reason=f"the arm did not answer within {timeout_s:g} s"
        )


#: Robot time after the start by which each stream should have spoken [s]; then the
#: navigator says what each silent one disables.
STARTUP_S = 2.0


def wait_until_ready(robot: Ros2Robot, *, quiet: bool = False, timeout_s=None) -> None:
    """Polls until the robot's clock runs: /clock with sim time, else the IMU (at most
    `timeout_s` of wall time: then a TimeoutError that names the topic)."""
    t0 = time.monotonic()
    said = False
    while True:
        robot.poll()
        if robot.sim_time is not None if robot.use_sim_time else robot.health["imu"].messages:
            return
        if not said and time.monotonic() - t0 > 2.0 and not quiet:
            what = robot.rc.topics["clock" if robot.use_sim_time else "imu"]
            print(f"rascal drive: waiting for {what}", file=sys.stderr)
            said = True
        if timeout_s is not None and time.monotonic() - t0 > timeout_s:
            what = robot.rc.topics["clock" if robot.use_sim_time else "imu"]
            raise TimeoutError(f"nothing on {what} in {timeout_s:g} s: is the robot running?")
        time.sleep(0.01)


def missing_streams(robot: Ros2Robot) -> dict:
    """What each stream that has not spoken disables."""
    missing = {}
    topics = robot.rc.topics
    if robot.health["imu"].messages == 0:
        missing[topics["imu"]] = "no IMU: no attitude or yaw rate (goals refused)"
    if robot.health["wheels"].messages == 0:
        missing[topics["odom" if robot.rc.wheels == "odom" else "joint_states"]] = (
            "no wheel travel: the pose does not move with the rover (goals refused)"
        )
    if robot.health["scan"].messages == 0 and not robot.scans:
        missing[topics["scan"]] = (
            "no LIDAR: no map, so no goals are accepted (it localizes and publishes)"
        )
    if robot.health["fix"].messages == 0 and "gps" in robot.fuse:
        missing[topics["fix"]] = "no GPS: the pose is dead reckoning in the odom frame"
    if robot.health["image"].messages == 0:
        missing[topics["image"]] = "no camera: no rocks are detected"
    return missing


def _batch(frame: SensorFrame, ticks_per_rev: int) -> dict:
    """A sensor frame in the recorder's batch layout (a robot has no truth)."""
    imu = frame.imu
    return {
        "truth": np.zeros((0, 13)), "imu": imu, "wheels": frame.wheels, "gps": frame.gps,
        "imu_has_mag": bool(len(imu)) and bool(np.isfinite(imu[:, 7:10]).all()),
        "ticks_per_rev": ticks_per_rev, "scan_t": frame.scan_t, "scan_tilt": frame.scan_tilt,
        "scan_ranges": frame.scan_ranges, "images": frame.images, "events": [],
    }  # fmt: skip


def _can_navigate(robot: Ros2Robot) -> bool:
    heard = all(robot.health[k].messages > 0 for k in ("imu", "wheels"))
    return heard and (robot.health["scan"].messages > 0 or bool(robot.scans))


@dataclass
class DriveResult:
    ticks: int = 0
    latencies_ms: list = field(default_factory=list)
    stopped_for: dict = field(default_factory=dict)


def drive(
    rc,
    config,
    out: Path,
    *,
    use_sim_time: bool = False,
    domain_id: int = 0,
    fuse=("gps", "imu", "wheels"),
    duration_s: float | None = None,
    quiet: bool = False,
    give_up_after_s: float | None = None,
    link=None,
    allow_unsafe_teleop: bool = False,
) -> dict:
    """Runs the navigator on the robot until `duration_s` of robot time (None: until
    SIGINT/SIGTERM), or until the robot has been silent `give_up_after_s` of wall time.
    It records what it took and published to out/log.mcap (Foxglove schemas, as `rascal
    run` does); `link` (rascal_nav.station.OperatorLink) streams it live and takes the
    operator's inputs."""
    from rascal_nav import mission, outputs
    from rascal_nav.navigator import Cancel, Navigator
    from rascal_nav.recording import Recorder

    node = Node(domain_id)
    robot = Ros2Robot(node, rc, config, use_sim_time=use_sim_time, fuse=fuse)
    pubs = robot.publishers
    stop = {"signal": None}

    def on_signal(signum, frame):
        stop["signal"] = signum

    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in previous:
        signal.signal(sig, on_signal)
    result = DriveResult()
    summary = {}
    recorder = view = nav = None
    if link is not None:
        from rascal_nav.station import StationView

        view = StationView(link)
    try:
        wait_until_ready(robot, quiet=quiet, timeout_s=None if give_up_after_s is None else 60.0)
        robot.command(0.0, 0.0)  # a navigator starts by holding the rover still
        tick = float(config["mission.tick_s"])
        robot.origin_s = origin = math.floor(robot.clock() / tick) * tick
        missing = None
        nav = None
        early = []  # frames before the navigator starts
        datum = rc.datum
        with_gps = "gps" in fuse
        k = 0
        silent_since = None
        reported_silence = False
        while stop["signal"] is None:
            k += 1
            until = round(origin + k * tick, 9)  # the clock's own steps, not k * 0.1 in binary
            if duration_s is not None and until - origin > duration_s + 1e-9:
                break
            frame = robot.sense(until, timeout_s=max(1.0, 2 * tick))
            if frame is None:
                # The robot's clock stopped (a simulator gone, a bag ended): stop, say so.
                robot.command(0.0, 0.0)
                silent_since = silent_since or time.monotonic()
                if not reported_silence:
                    what = rc.topics["clock"] if use_sim_time else "the sensors"
                    print(
                        f"rascal drive: {what} silent for {robot.clock_silent_s():.1f} s: rover "
                        "stopped (is the robot running?)",
                        file=sys.stderr,
                    )
                    reported_silence = True
                    result.stopped_for["clock"] = result.stopped_for.get("clock", 0) + 1
                if (
                    give_up_after_s is not None
                    and time.monotonic() - silent_since > give_up_after_s
                ):
                    summary["ended"] = "robot silent"
                    break
                k -= 1
                continue
            if reported_silence:
                print("rascal drive: the robot's clock runs again", file=sys.stderr)
            silent_since, reported_silence = None, False
            received = time.perf_counter()
            if nav is None:
                # The navigator starts at the first tick, fusing what the rover's keys
                # say it has; without a datum in robot.toml it waits for a first fix.
                if datum is None:
                    good = [r for r in frame.gps if r[1] > 0 and math.isfinite(r[2])]
                    if not good and with_gps and frame.t < STARTUP_S:
                        early.append(frame)
                        robot.command(0.0, 0.0)
                        continue
                    datum = tuple(float(v) for v in good[0][2:5]) if good else (0.0, 0.0, 0.0)
                magnetometer = bool(config["imu.magnetometer"])
                nav = Navigator(config, robot.describe(datum, magnetometer), with_gps=with_gps,
                                fuse=fuse)  # fmt: skip
                nav.allow_unsafe_teleop = allow_unsafe_teleop
                pubs.static(robot, origin)
                d = nav.robot
                where = {
                    "datum": d.datum,
                    "lidar_mount": d.lidar_mount,
                    "lidar_angles": d.lidar_angles,
                }
                recorder = Recorder(
                    out / "log.mcap", where, config.rows, robot=config.robot.as_dict(), belief=True
                )
                if link is not None:
                    relog = functools.partial(recorder.tf_static.log, recorder.static_transforms)
                    link.remember("/tf_static", relog)
                for earlier in early:
                    recorder.write(_batch(earlier, d.ticks_per_rev))
                    mission._record(recorder, earlier.t, nav.step(earlier), nav, link)
                early.clear()
            if missing is None and frame.t >= STARTUP_S:
                # Each stream has had STARTUP_S to speak: say what a silent one disables,
                # and start again without a GPS or magnetometer that never came (still
                # calibrating: nothing is lost but the seconds so far).
                missing = missing_streams(robot)
                for topic, what in missing.items():
                    print(f"rascal drive: {topic}: nothing received: {what}", file=sys.stderr)
                no_fix = with_gps and robot.health["fix"].messages == 0
                no_mag = (
                    nav.robot.magnetic_field is not None
                    and robot.mag_messages == 0
                    and not nav.robot.wheel_odometry
                )
                if no_fix or no_mag:
                    with_gps = with_gps and not no_fix
                    what = "GPS" if no_fix else "the magnetometer"
                    print(
                        f"rascal drive: the navigator starts again without {what}", file=sys.stderr
                    )
                    description = robot.describe(datum, robot.mag_messages > 0)
                    nav = Navigator(config, description, with_gps=with_gps, fuse=fuse)
                if not _can_navigate(robot) and nav.machine.goal is not None:
                    nav.operator(Cancel())
            if missing is None or frame.t <= STARTUP_S + tick:
                # Goals only with a map to plan on: a LIDAR, the IMU and the wheels heard.
                nav.accepts_goals = _can_navigate(robot)
            for goal in robot.goals:
                if nav.accepts_goals:
                    nav.operator(goal)
                else:
                    robot.reject("goal", "no_map_no_goals")
            robot.goals.clear()
            if link is not None:
                mission._operate(nav, link)
            out_ = nav.step(frame)
            for request in out_.requests:
                nav.collected_result(robot.collect(request))
            for tilt in out_.tilt:
                robot.hold_tilt(tilt)
            lost = [name for name, _ in robot.lost_streams() if name in ESSENTIAL]
            v, omega = out_.cmd
            if lost:
                v, omega = 0.0, 0.0
                for name in lost:
                    result.stopped_for[name] = result.stopped_for.get(name, 0) + 1
            robot.command(v, omega)
            result.latencies_ms.append(1e3 * (time.perf_counter() - received))
            pubs.outputs(out_, nav, origin, lost)
            recorder.write(_batch(frame, nav.robot.ticks_per_rev))
            mission._record(recorder, frame.t, out_, nav, link)
            if link is not None:
                link.report(out_)
                view.update(frame.t, out_, nav, sensed_wall=time.time())
                if frame.images:
                    view.image(frame.t, frame.images[-1][1])
            result.ticks += 1
        summary.setdefault("ended", f"signal {stop['signal']}" if stop["signal"] else "duration")
    finally:
        # Whatever ended the loop (a signal, a crash), the last command is zero.
        for _ in range(3):
            robot.command(0.0, 0.0)
            time.sleep(0.01)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if recorder is not None:
            recorder.close()
    lat = np.asarray(result.latencies_ms)
    mine = nav.summary() if nav is not None else {}
    summary.update(
        {
            "robot": str(rc.path) if rc.path else "defaults",
            "use_sim_time": use_sim_time,
            "clock_origin_s": origin,
            "ticks": result.ticks,
            "fuse": list(fuse),
            "tick_latency_ms": {
                "p50": float(np.percentile(lat, 50)),
                "p99": float(np.percentile(lat, 99)),
                "max": float(lat.max()),
            }
            if len(lat)
            else None,
            "stopped_ticks_by_stream": result.stopped_for,
            "rejected_messages": robot.rejected,
            "undecodable_messages": {s.name: s.bad for s in robot.subs.values() if s.bad},
            "messages_received": {s.name: s.received for s in robot.subs.values() if s.received},
            "missing_at_start": missing,
            **mine,
        }
    )
    outputs.write_json(out / "summary.json", summary)
    np.save(out / "trajectory.npy", np.array(pubs.trajectory, float).reshape(-1, 7))
    return summary


class Publishers:
    """What the navigator publishes (docs/ros2.md)."""

    def __init__(self, node: Node, rc):
        t, pub = rc.topics, node.publisher
        self.rc = rc
        self.stamped = rc.cmd_stamped
        cmd_type = "geometry_msgs/msg/TwistStamped" if self.stamped else "geometry_msgs/msg/Twist"
        self.cmd = pub(t["cmd_vel"], cmd_type, "default")
        self.odometry = pub(t["odometry"], "nav_msgs/msg/Odometry", "default")
        self.map = pub(t["map"], "nav_msgs/msg/OccupancyGrid", "latched")
        self.plan = pub(t["plan"], "nav_msgs/msg/Path", "default")
        self.tf = pub(t["tf"], "tf2_msgs/msg/TFMessage", "default")
        self.tf_static = pub(t["tf_static"], "tf2_msgs/msg/TFMessage", "latched")
        self.state = pub(t["state"], "std_msgs/msg/String", "latched")
        self.transitions = pub(t["transitions"], "std_msgs/msg/String", "events")
        self.goals = pub(t["goals"], "std_msgs/msg/String", "events")
        self.collect = pub(t["collect"], "std_msgs/msg/String", "events")
        self.tilt = (
            pub(t["tilt_command"], "std_msgs/msg/Float64", "default") if rc.tilt_command else None
        )
        self.last_pose = None
        self.now = 0.0
        self.trajectory = []  # (t robot, x, y, heading world, x, y, heading map)

    def command(self, v: float, omega: float) -> None:
        twist = M.twist(v, omega)
        if self.stamped:
            twist = M.idl("geometry_msgs/msg/TwistStamped")(
                header=M.header(self.now, self.rc.frames["base"]), twist=twist
            )
        self.cmd.publish(twist)

    def static(self, robot: Ros2Robot, origin: float) -> None:
        """The sensors' mounts (rascal_nav.robot.sensor_mounts, robot.toml's frame names)
        on /tf_static, but those another node already publishes there."""
        from rascal_nav.robot import sensor_mounts

        if not self.rc.publish_static_tf:
            return
        frames = {**self.rc.frames, "camera_optical": self.rc.frames["camera"] + "_optical"}
        transforms = [
            M.transform(origin, parent, child, x, 0.0, z, yaw, roll, pitch)
            for parent, child, x, z, roll, pitch, yaw in sensor_mounts(robot.config.values, frames)
            if child not in robot.static_frames
        ]
        if transforms:
            self.tf_static.publish(M.idl("tf2_msgs/msg/TFMessage")(transforms=transforms))

    def outputs(self, out, nav, origin: float, lost: list) -> None:
        f = self.rc.frames
        t = origin + out.t
        self.now = t
        tf = []
        if out.map_in_world is not None:
            x, y, h = out.map_in_world
            tf.append(M.transform(t, f["map"], f["odom"], x, y, 0.0, h))
        if out.map_pose is not None:
            x, y, h = out.map_pose
            roll, pitch = (out.pose[4], out.pose[5]) if out.pose is not None else (0.0, 0.0)
            tf.append(M.transform(t, f["odom"], f["base"], x, y, 0.0, h, roll, pitch))
        if tf:
            self.tf.publish(M.idl("tf2_msgs/msg/TFMessage")(transforms=tf))
        if out.pose is not None:
            _, x, y, h = out.pose[:4]
            v = w = 0.0
            if self.last_pose is not None and t > self.last_pose[0]:
                dt = t - self.last_pose[0]
                v = math.hypot(x - self.last_pose[1], y - self.last_pose[2]) / dt
                w = (
                    math.atan2(math.sin(h - self.last_pose[3]), math.cos(h - self.last_pose[3]))
                    / dt
                )
            self.last_pose = (t, x, y, h)
            self.odometry.publish(
                M.idl("nav_msgs/msg/Odometry")(
                    header=M.header(t, f["map"]),
                    child_frame_id=f["base"],
                    pose=M.idl("geometry_msgs/msg/PoseWithCovariance")(
                        pose=M.pose(x, y, h), covariance=[0.0] * 36
                    ),
                    twist=M.idl("geometry_msgs/msg/TwistWithCovariance")(
                        twist=M.twist(v, w), covariance=[0.0] * 36
                    ),
                )
            )
            mp = out.map_pose or (math.nan,) * 3
            self.trajectory.append((t, x, y, h, *mp))
        if out.costmap is not None:
            self.map.publish(M.occupancy_grid(t, f["odom"], out.costmap, nav.res, nav.origin))
        if out.plan is not None:
            self.plan.publish(M.path(t, f["odom"], out.plan))
        for tr in out.transitions:
            self.transitions.publish(M.string(json.dumps({**tr, "t": origin + tr["t"]})))
        for g in out.goals:
            self.goals.publish(
                M.string(json.dumps({**g, "t": origin + g["t"], "frame": f["odom"]}))
            )
        goal = nav.machine.goal
        self.state.publish(
            M.string(
                json.dumps(
                    {
                        "t": t,
                        "state": out.state,
                        "mode": out.mode,
                        "guard": out.guard,
                        "goal": None
                        if goal is None
                        else {
                            "id": goal.id,
                            "x": goal.x,
                            "y": goal.y,
                            "source": goal.source,
                            "frame": f["odom"],
                        },
                        "stopped_for": [self.rc.topics.get(n, n) for n in lost],
                    }
                )
            )
        )
