"""`rascal sim --serve ros2`: the built-in simulator as a ROS 2 robot.

It publishes what a rover's drivers publish (rascal_nav.ros2.sensors: /imu/data,
/imu/mag, /fix and /fix_velocity, /scan, /joint_states with the wheels and the tilt
joint, /camera/image_raw) and /clock, and obeys geometry_msgs/Twist on /cmd_vel: a
command older than `rover.cmd_timeout_s` of robot time stops the rover, as a motor
controller's watchdog does. The arm is a topic pair (/rascal/collect, a JSON request;
/rascal/collect/result, its answer). The truth (every true pose, contacts, tip-overs)
goes to its own MCAP, `log.mcap`, for the audit; the navigator never sees it.

The simulation advances in steps of `STEP_S` of robot time, paced to `rate` times the
wall clock; /clock follows each step, after its sensor messages.
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from pathlib import Path

import numpy as np

from rascal_nav import outputs
from rascal_nav.ros2 import messages as M
from rascal_nav.ros2 import robot_config, sensors
from rascal_nav.ros2.dds import Node

#: Robot time per simulation step [s]: commands take effect within it.
STEP_S = 0.02


class SimServer:
    def __init__(
        self,
        config,
        seed: int,
        out: Path,
        *,
        rate: float = 1.0,
        domain_id: int = 0,
        robot: robot_config.RobotConfig | None = None,
        compressed_images: bool = False,
        raw_log_images: bool = False,
        lockstep: bool = False,
    ):
        from rascal_nav.recording import Recorder
        from rascal_nav.robot import SimRobot

        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"--rate {rate}: must be a positive number")
        self.config, self.seed, self.out, self.rate = config, seed, out, rate
        self.robot = SimRobot(config, seed)
        self.rc = robot or robot_config.RobotConfig()
        world = self.robot.world()
        self.world = world
        self.node = Node(domain_id)
        topics, self.frames = self.rc.topics, self.rc.frames
        pub = self.node.publisher
        self.pub = {
            "imu": pub(topics["imu"], "sensor_msgs/msg/Imu", "sensor"),
            "mag": pub(topics["mag"], "sensor_msgs/msg/MagneticField", "sensor"),
            "fix": pub(topics["fix"], "sensor_msgs/msg/NavSatFix", "sensor"),
            "fix_velocity": pub(
                topics["fix_velocity"], "geometry_msgs/msg/TwistWithCovarianceStamped", "sensor"
            ),
            "scan": pub(topics["scan"], "sensor_msgs/msg/LaserScan", "sensor"),
            "joint_states": pub(topics["joint_states"], "sensor_msgs/msg/JointState", "sensor"),
            "clock": pub(topics["clock"], "rosgraph_msgs/msg/Clock", "sensor"),
            "collect_result": pub(topics["collect_result"], "std_msgs/msg/String", "events"),
        }
        self.compressed = compressed_images
        if compressed_images:
            self.pub["image"] = pub(
                topics["compressed_image"], "sensor_msgs/msg/CompressedImage", "sensor"
            )
        else:
            self.pub["image"] = pub(topics["image"], "sensor_msgs/msg/Image", "sensor")
        cmd_type = (
            "geometry_msgs/msg/TwistStamped" if self.rc.cmd_stamped else "geometry_msgs/msg/Twist"
        )
        # Best effort takes a reliable publisher's commands as well as a best-effort one's.
        self.cmd_sub = self.node.subscription(topics["cmd_vel"], cmd_type, "sensor")
        self.collect_sub = self.node.subscription(
            topics["collect"], "std_msgs/msg/String", "events"
        )
        # The simulated servo holds a tilt when told (robot.toml says so: tilt_command).
        self.tilt_sub = self.node.subscription(
            topics["tilt_command"], "std_msgs/msg/Float64", "default"
        )
        self.cmd_timeout = float(config["rover.cmd_timeout_s"])
        self.tpr = int(config["encoders.ticks_per_rev"])
        self.angles = tuple(world["lidar_angles"])
        self.lidar_rate = float(config["lidar.rate_hz"])
        self.gyro_var = float(config["imu.gyro_noise_radps"]) ** 2
        self.accel_var = float(config["imu.accel_noise_mps2"]) ** 2
        self.recorder = Recorder(
            out / "log.mcap",
            world,
            config.rows,
            robot=config.robot.as_dict(),
            raw_images=raw_log_images,
        )
        self.cmd = (0.0, 0.0)
        self.cmd_at = None  # robot time the last command arrived
        self.commands = 0
        self.watchdog_stops = 0
        self.trajectory, self.events, self.collections = [], [], []
        self.stopping = False
        self.tick_s = float(config["mission.tick_s"])
        self.tick_sent, self.latencies = None, []
        #: Lockstep (Gazebo's, Webots' synchronous mode): at each navigator tick the
        #: clock waits for that tick's command, so the mission is the in-process one
        #: whatever the rate and the machine's load.
        self.lockstep = lockstep
        self.lockstep_waits = 0
        self.write_robot_toml()

    def write_robot_toml(self) -> None:
        c = self.config
        rc = self.rc.with_(
            scenario=str(c.scenario),
            set={k: v for k, v in c.overrides.items() if k not in _sensor_overrides()},
            tilt_command=self.robot.describe().holds_tilt,
            datum=tuple(float(v) for v in self.world["datum"]),
            half_size_m=float(c["world.size_m"]) / 2,
            start_xy=(float(c["world.start_x_m"]), float(c["world.start_y_m"])),
        )
        robot_config.write(rc, self.out / "robot.toml")

    def wait_for_navigator(self, timeout_s: float = 120.0) -> bool:
        """Holds the clock at zero (published every 50 ms) until a first command arrives:
        the mission starts with its navigator, as the in-process one does."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not self.stopping:
            self.pub["clock"].publish(M.idl("rosgraph_msgs/msg/Clock")(clock=M.stamp(0.0)))
            self._take_commands(0.0)
            if self.commands:
                return True
            time.sleep(0.05)
        return False

    def run(self, duration_s: float, progress=None, *, wait_for_navigator: bool = False) -> dict:
        steps = int(round(duration_s / STEP_S))
        if wait_for_navigator and not self.wait_for_navigator():
            raise TimeoutError("no navigator sent a command on " + self.rc.topics["cmd_vel"])
        wall0 = time.perf_counter()
        previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
        for sig in previous:
            signal.signal(sig, self._stop)
        try:
            for k in range(steps):
                if self.stopping:
                    break
                t = round((k + 1) * STEP_S, 9)
                self._take_commands(t - STEP_S)
                self.robot.command(*self._command_now(t - STEP_S))
                self.robot.sense(t)
                batch = self.robot.last_batch
                self._publish(batch, t)
                if self.lockstep and self.tick_sent is not None:
                    self._await_command(t)
                self.recorder.write(batch)
                self.recorder.log_cmd(t, *self.cmd)
                self._record_truth(batch)
                self._serve_arm()
                if progress:
                    progress(k + 1, steps)
                # Paced, taking commands as they come (each tick's latency measured).
                while (ahead := wall0 + t / self.rate - time.perf_counter()) > 0:
                    time.sleep(min(ahead, 0.001))
                    self._take_commands(t)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            self.recorder.close()
        return self._summary(duration_s, time.perf_counter() - wall0)

    def _await_command(self, t: float) -> None:
        """Lockstep: this tick's command, or after the command timeout (wall clock) none
        (the watchdog then stops the rover as it would on a real one)."""
        deadline = time.monotonic() + self.cmd_timeout
        before = self.commands
        while self.commands == before and time.monotonic() < deadline and not self.stopping:
            self._take_commands(t)
            if self.commands == before:
                time.sleep(0.0002)
        self.lockstep_waits += 1

    def _stop(self, signum, frame):
        self.stopping = True

    def _take_commands(self, now: float) -> None:
        for msg in self.tilt_sub.take():
            tilt = float(msg.data)
            self.robot.hold_tilt(tilt if math.isfinite(tilt) else None)
        for msg in self.cmd_sub.take():
            if self.tick_sent is not None:
                # A navigator tick's sensor messages and /clock published, its command
                # written (the writer's stamp: the same machine's clock).
                written = msg.sample_info.source_timestamp
                self.latencies.append(max(0, written - self.tick_sent) * 1e-9)
                self.tick_sent = None
            twist = msg.twist if self.rc.cmd_stamped else msg
            v, omega = float(twist.linear.x), float(twist.angular.z)
            if not (math.isfinite(v) and math.isfinite(omega)):
                continue  # a NaN command is no command: the watchdog runs on
            self.cmd, self.cmd_at = (v, omega), now
            self.commands += 1

    def _command_now(self, now: float):
        if self.cmd_at is None:
            return (0.0, 0.0)
        if now - self.cmd_at > self.cmd_timeout:
            if self.cmd != (0.0, 0.0):
                self.watchdog_stops += 1
                print(
                    f"rascal sim: t={now:.2f} s: no command for {now - self.cmd_at:.2f} s "
                    f"(rover.cmd_timeout_s {self.cmd_timeout:g}): rover stopped",
                    file=sys.stderr,
                )
            self.cmd = (0.0, 0.0)
        return self.cmd

    def _publish(self, batch: dict, t: float) -> None:
        f, pub = self.frames, self.pub
        for row in batch["imu"]:
            pub["imu"].publish(
                sensors.imu(row[0], row[1:4], row[4:7], f["imu"], self.gyro_var, self.accel_var)
            )
            if batch["imu_has_mag"] and np.isfinite(row[7:10]).all():
                pub["mag"].publish(sensors.magnetic_field(row[0], row[7:10], f["imu"]))
        joints = self.rc.joints
        for row in batch["wheels"]:
            positions = (row[1] * sensors.TAU / self.tpr, row[2] * sensors.TAU / self.tpr)
            pub["joint_states"].publish(
                sensors.joint_state(
                    row[0], (joints["left_wheel"], joints["right_wheel"]), positions
                )
            )
        for row in batch["gps"]:
            pub["fix"].publish(sensors.nav_sat_fix(row, f["gps"]))
            if math.isfinite(row[7]) and math.isfinite(row[8]):
                pub["fix_velocity"].publish(sensors.fix_velocity(row, f["gps"]))
        for ts, tilt, ranges in zip(
            batch["scan_t"], batch["scan_tilt"], batch["scan_ranges"], strict=True
        ):
            pub["joint_states"].publish(sensors.joint_state(ts, (joints["tilt"],), (tilt,)))
            pub["scan"].publish(
                sensors.laser_scan(ts, ranges, self.angles, f["laser"], self.lidar_rate)
            )
        for ts, rgb in batch["images"]:
            make = sensors.compressed_image if self.compressed else sensors.image
            pub["image"].publish(make(ts, rgb, f["camera"]))
        pub["clock"].publish(M.idl("rosgraph_msgs/msg/Clock")(clock=M.stamp(t)))
        ticks = t / self.tick_s
        if abs(ticks - round(ticks)) < 1e-6:
            self.tick_sent = time.time_ns()

    def _record_truth(self, batch: dict) -> None:
        for row in batch["truth"]:
            self.trajectory.append((row[0], row[1], row[2], row[6], row[4], row[5]))
        self.events += batch["events"]

    def _serve_arm(self) -> None:
        from rascal_nav.robot import CollectRequest

        for msg in self.collect_sub.take():
            try:
                d = json.loads(msg.data)
                request = CollectRequest(int(d["goal_id"]), int(d["track_id"]), str(d["colour"]))
            except (ValueError, KeyError, TypeError) as e:
                answer = {"collected": False, "reason": f"bad request: {e}"}
            else:
                result = self.robot.collect(request)
                answer = {
                    "goal_id": request.goal_id,
                    "track_id": request.track_id,
                    "collected": result.collected,
                    "points": result.points,
                    "rock_id": result.rock_id,
                    "reason": result.reason,
                }
                self.collections.append({"t": self.robot.clock(), **answer})
            self.pub["collect_result"].publish(M.string(json.dumps(answer)))

    def _summary(self, duration_s: float, wall_s: float) -> dict:
        traj = np.array(self.trajectory, float).reshape(-1, 6)
        np.save(self.out / "truth.npy", traj)
        summary = {
            "scenario": str(self.config.scenario),
            "seed": self.seed,
            "mission_clock_s": float(traj[-1, 0]) if len(traj) else 0.0,
            "requested_s": duration_s,
            "wall_clock_s": wall_s,
            "rate": self.rate,
            "lockstep": self.lockstep,
            "commands_received": self.commands,
            "watchdog_stops": self.watchdog_stops,
            "sensor_to_command_ms": _percentiles(self.latencies),
            "collisions": sum(1 for e in self.events if e.get("kind") == "collision"),
            "tip_overs": sum(1 for e in self.events if e.get("kind") == "tip_over"),
            "distance_driven_m": float(np.hypot(*np.diff(traj[:, 1:3], axis=0).T).sum())
            if len(traj) > 1
            else 0.0,
            "collected": self.collections,
            "events": self.events,
            "log": str(self.out / "log.mcap"),
        }
        outputs.write_json(self.out / "summary.json", summary)
        return summary


def _percentiles(seconds: list) -> dict | None:
    if not seconds:
        return None
    ms = 1e3 * np.asarray(seconds)
    return {
        "p50": float(np.percentile(ms, 50)),
        "p95": float(np.percentile(ms, 95)),
        "p99": float(np.percentile(ms, 99)),
        "max": float(ms.max()),
        "count": len(ms),
    }


def _sensor_overrides():
    from rascal_nav.robot import SENSOR_OVERRIDES

    return SENSOR_OVERRIDES
