"""The navigator and the simulator as two ROS 2 processes over loopback DDS: a mission
audited against the simulator's truth, the safety of the live loop (a robot gone, a
navigator gone, SIGINT), and bad messages rejected and counted."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("cyclonedds")

from conftest import rascal  # noqa: E402

from rascal_nav.ros2 import messages as M  # noqa: E402
from rascal_nav.ros2 import sensors  # noqa: E402

RASCAL = [sys.executable, "-m", "rascal_nav.cli"]


def _domain() -> int:
    """A domain of its own per test, so that tests never hear each other."""
    return 150 + (os.getpid() + time.monotonic_ns() // 1000) % 80


def test_a_mission_across_two_processes_is_audited_clean(tmp_path):
    """90 s on the rock yard at 4x over DDS: goals reached, no contact in the truth."""
    out = tmp_path / "mission"
    r = rascal("ros2-mission", "--duration", 90, "--rate", 4, "--out", out,
               "--domain-id", _domain())  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr + (out / "navigator.log").read_text()
    s = json.loads((out / "summary.json").read_text())
    assert s["rate"] == 4 and s["mission_clock_s"] == pytest.approx(90.0)
    assert s["collisions"] == 0 and s["audit"]["contacts"] == 0 and s["audit"]["tip_overs"] == 0
    assert s["audit"]["goals_reached"] >= 1
    # Free-running, the sweeps fall where the timing puts them: now and then one leaves
    # an unseen patch in front that the navigator will not drive onto (it does not drive
    # where it has not looked), and a goal is given up after its recoveries (2 runs in 9
    # here since a9e9f32; the in-process mission of this seed reaches every goal).
    assert s["audit"]["goals_reached"] >= s["audit"]["goals_reachable"] - 1
    assert s["distance_driven_m"] > 5.0
    assert s["rejected_messages"] == {}, "the simulator's own messages are all good"
    assert s["navigator_ticks"] >= 880  # every tick of the 90 s, none lost


def _serve(tmp_path, domain, duration=60, rate=4, name="robot"):
    return subprocess.Popen(
        RASCAL + ["sim", "--serve", "ros2", "--duration", str(duration), "--rate", str(rate),
                  "--out", str(tmp_path / name), "--quiet", "--wait-for-navigator",
                  "--domain-id", str(domain)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def _drive(tmp_path, domain, *extra):
    toml = tmp_path / "robot" / "robot.toml"
    deadline = time.monotonic() + 30
    while not toml.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    return subprocess.Popen(
        RASCAL + ["drive", "--robot", "ros2", "--use-sim-time", "--robot-config", str(toml),
                  "--out", str(tmp_path / "nav"), "--domain-id", str(domain), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


class CmdWatcher:
    """Listens to /cmd_vel from the test process."""

    def __init__(self, domain):
        from rascal_nav.ros2.dds import Node

        self.node = Node(domain)
        self.sub = self.node.subscription("/cmd_vel", "geometry_msgs/msg/Twist", "sensor")
        self.seen = []

    def poll(self):
        """(when it was written [s, wall clock], v, omega) of every command so far."""
        for m in self.sub.take():
            self.seen.append((m.sample_info.source_timestamp * 1e-9, m.linear.x, m.angular.z))
        return self.seen


def _wait_moving(watcher, seconds=40):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if any(abs(v) > 0.05 for _, v, _ in watcher.poll()):
            return True
        time.sleep(0.05)
    return False


def test_killing_the_simulator_stops_drive_and_it_says_so(tmp_path):
    domain = _domain()
    sim = _serve(tmp_path, domain)
    drive = _drive(tmp_path, domain)
    watcher = CmdWatcher(domain)
    try:
        assert _wait_moving(watcher), "the navigator never drove"
        sim.kill()
        sim.communicate()
        killed = time.time()
        time.sleep(3.0)
        watcher.poll()
        after = [v for t, v, _ in watcher.seen if t > killed + 1.5]
        assert after and all(v == 0.0 for v in after), "drive kept commanding motion"
    finally:
        drive.send_signal(signal.SIGINT)
        _, err = drive.communicate(timeout=30)
        if sim.poll() is None:
            sim.kill()
            sim.communicate()
    assert "/clock silent" in err and "rover stopped" in err, err


def test_killing_drive_stops_the_rover_within_the_command_timeout(tmp_path):
    domain = _domain()
    sim = _serve(tmp_path, domain, duration=40)
    drive = _drive(tmp_path, domain)
    watcher = CmdWatcher(domain)
    try:
        assert _wait_moving(watcher), "the navigator never drove"
        drive.kill()  # no clean-up at all: the robot's watchdog must stop it
        drive.communicate()
        _, err = sim.communicate(timeout=120)
    finally:
        for p in (sim, drive):
            if p.poll() is None:
                p.kill()
                p.communicate()
    assert sim.returncode == 0, err
    assert "no command for" in err and "rover stopped" in err, err
    stopped_at = float(err.split("rascal sim: t=")[1].split(" s")[0])
    truth = np.load(tmp_path / "robot" / "truth.npy")  # t, x, y, yaw, roll, pitch
    summary = json.loads((tmp_path / "robot" / "summary.json").read_text())
    assert summary["watchdog_stops"] >= 1
    # Stopped at most rover.cmd_timeout_s (1 s) after the last command, then at rest
    # once braked (1.5 s at most from the rover's top speed).
    rest = truth[truth[:, 0] > stopped_at + 1.5]
    assert len(rest) > 10
    assert np.ptp(rest[:, 1]) < 0.01 and np.ptp(rest[:, 2]) < 0.01


def test_sigint_leaves_zero_velocity_published(tmp_path):
    domain = _domain()
    sim = _serve(tmp_path, domain, duration=60)
    drive = _drive(tmp_path, domain)
    watcher = CmdWatcher(domain)
    try:
        assert _wait_moving(watcher), "the navigator never drove"
        drive.send_signal(signal.SIGINT)
        drive.communicate(timeout=30)
        time.sleep(0.5)
        watcher.poll()
    finally:
        sim.kill()
        sim.communicate()
    assert drive.returncode == 0
    assert watcher.seen[-1][1:] == (0.0, 0.0)
    assert json.loads((tmp_path / "nav" / "summary.json").read_text())["ended"].startswith("signal")


def test_bad_messages_are_rejected_counted_and_never_crash(tmp_path):
    """NaN, a wrong frame, a stamp far in the past or the future, a goal in no known
    frame: each rejected and counted by stream and reason; the good ones are kept."""
    from rascal_nav import mission
    from rascal_nav.ros2 import robot_config
    from rascal_nav.ros2.dds import Node
    from rascal_nav.ros2.live import Ros2Robot

    domain = _domain()
    node = Node(domain)
    rc = robot_config.RobotConfig()
    robot = Ros2Robot(node, rc, mission.mission_config("rockyard"), use_sim_time=True)
    pub = {
        "clock": node.publisher("/clock", "rosgraph_msgs/msg/Clock", "sensor"),
        "imu": node.publisher("/imu/data", "sensor_msgs/msg/Imu", "sensor"),
        "fix": node.publisher("/fix", "sensor_msgs/msg/NavSatFix", "sensor"),
        "goal": node.publisher("/goal_pose", "geometry_msgs/msg/PoseStamped", "sensor"),
    }
    time.sleep(1.0)  # discovery
    now = 100.0
    pub["clock"].publish(M.idl("rosgraph_msgs/msg/Clock")(clock=M.stamp(now)))
    time.sleep(0.2)
    robot.poll()
    assert robot.clock() == now
    good = sensors.imu(now, (0, 0, 0.1), (0, 0, 9.8), "imu_link")
    nan_fix = sensors.nav_sat_fix((now, 3, 29.5, -95.0, 10, 1, 1.5, 0, 0, 12), "gps_link")
    nan_fix.latitude = math.nan  # a fix (status 0) without a position
    sends = [
        ("imu", sensors.imu(now, (math.nan, 0, 0), (0, 0, 9.8), "imu_link")),
        ("imu", sensors.imu(now, (0, 0, 0), (0, 0, 9.8), "base_link")),  # wrong frame
        ("imu", sensors.imu(now - 60, (0, 0, 0), (0, 0, 9.8), "imu_link")),  # stale
        ("imu", sensors.imu(now + 60, (0, 0, 0), (0, 0, 9.8), "imu_link")),  # future
        ("imu", good),
        ("fix", nan_fix),
        ("goal", M.idl("geometry_msgs/msg/PoseStamped")(header=M.header(now, "moon"),
                                                        pose=M.pose(1, 2, 0))),
        ("goal", M.idl("geometry_msgs/msg/PoseStamped")(header=M.header(now, "map"),
                                                        pose=M.pose(math.nan, 2, 0))),
        ("goal", M.idl("geometry_msgs/msg/PoseStamped")(header=M.header(now, "map"),
                                                        pose=M.pose(3, 4, 0))),
    ]  # fmt: skip
    for name, msg in sends:
        pub[name].publish(msg)
        time.sleep(0.02)
    time.sleep(0.3)
    robot.poll()
    assert robot.rejected["imu"] == {
        "not_finite": 1, "wrong_frame": 1, "stale_stamp": 1, "future_stamp": 1,
    }  # fmt: skip
    assert robot.rejected["fix"] == {"not_finite": 1}
    assert robot.rejected["goal"] == {"wrong_frame": 1, "not_finite": 1}
    assert len(robot.imu_rows) == 1 and robot.imu_rows[0][0] == now
    assert [(g.x, g.y, g.frame) for g in robot.goals] == [(3.0, 4.0, "world")]
    frame = robot.sense(now)
    assert frame is not None and len(frame.imu) == 1


def test_drive_refuses_a_bad_robot_toml(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text("[joints]\ntilt = 3\n")
    r = rascal("drive", "--robot", "ros2", "--robot-config", path, "--out", tmp_path / "o")
    assert r.returncode != 0 and "joints.tilt" in r.stderr and "Traceback" not in r.stderr


def test_a_robots_bag_over_dds_ends_where_localize_puts_it(tmp_path):
    """test2.bag's odometry and IMU (a Jackal), published live with /clock into
    `rascal drive` (wheels from /odom, the IMU's orientation as heading), end within 5 cm
    of where `rascal localize` puts them offline."""
    from conftest import data_dir

    from rascal_nav.ros2.dds import Node
    from rascal_nav.ros2.play import play_bag

    bag = data_dir("ros_bags") / "test2.bag"
    fuse = "imu-yaw,wheels"
    offline = rascal("localize", bag, "--fuse", fuse, "--out", tmp_path / "offline")
    assert offline.returncode == 0, offline.stderr
    expected = json.loads((tmp_path / "offline" / "metrics.json").read_text())["final_xy"]
    toml = tmp_path / "robot.toml"
    toml.write_text(
        '[topics]\nodom = "/jackal_velocity_controller/odom"\n[frames]\nimu = "base_link"\n'
        '[drive]\nwheels = "odom"\narm = false\n'
    )
    domain = _domain()
    drive = subprocess.Popen(
        RASCAL + ["drive", "--robot", "ros2", "--use-sim-time", "--robot-config", str(toml),
                  "--fuse", fuse, "--out", str(tmp_path / "live"), "--domain-id", str(domain),
                  "--give-up-after", "3"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        sent = play_bag(bag, Node(domain), rate=4.0, start_delay_s=2.0,
                        topics=["/imu/data", "/jackal_velocity_controller/odom"])  # fmt: skip
        _, err = drive.communicate(timeout=60)
    finally:
        if drive.poll() is None:
            drive.kill()
            drive.communicate()
    assert sent == 6121 and drive.returncode == 0, err
    assert "no LIDAR" in err  # it says what the missing streams disable
    live = np.load(tmp_path / "live" / "trajectory.npy")  # t, x, y, heading (the filter)
    assert math.dist(live[-1, 1:3], expected) < 0.05, (live[-1, 1:3], expected)
    summary = json.loads((tmp_path / "live" / "summary.json").read_text())
    assert summary["rejected_messages"] == {} and summary["goals"] == []


def test_lockstep_missions_are_the_same_at_any_rate(tmp_path):
    """With --lockstep the robot's clock waits for each tick's command: a mission over
    DDS is then deterministic, the same true path bit for bit at 8x and as fast as the
    two processes go (messages of separate topics paired at the tick, deep readers)."""
    paths = []
    for rate in (8, 1000):
        out = tmp_path / f"rate{rate}"
        r = rascal("ros2-mission", "--duration", 20, "--rate", rate, "--lockstep", "--out", out,
                   "--domain-id", _domain())  # fmt: skip
        assert r.returncode == 0, r.stdout + r.stderr
        paths.append(np.load(out / "robot" / "truth.npy"))
    assert paths[0].shape == paths[1].shape and np.array_equal(paths[0], paths[1])
    assert np.ptp(paths[0][:, 1]) + np.ptp(paths[0][:, 2]) > 1.0  # it drove


def test_the_look_ahead_holds_the_servo_over_dds(tmp_path):
    """mission.look_ahead over DDS: the navigator's holds go out on /lidar_tilt/command,
    the simulator's servo takes them, and the scans come back at the held tilt (their
    tilt from the tilt joint): most of the held time's scans (40 Hz) at it (the rest
    while the servo turns there)."""
    out = tmp_path / "dds"
    r = rascal("ros2-mission", "--duration", 20, "--rate", 1000, "--lockstep", "--out", out,
               "--domain-id", _domain(), "--set", "mission.look_ahead=true")  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert "tilt_command = true" in (out / "robot" / "robot.toml").read_text()
    look = json.loads((out / "navigator" / "summary.json").read_text())["look_ahead"]
    assert look["held_s"] > 3.0 and look["scans"] > 25 * look["held_s"], look
