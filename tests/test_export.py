"""`rascal export ros2`: a mission log as a ROS 2 bag (rosbag2, MCAP storage, ros2
profile) in standard message types; rosbags' AnyReader reads it, and `rascal localize`
on it gives the source log's result."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import rascal

pytest.importorskip("cyclonedds")

TOPICS = {
    "/imu": "sensor_msgs/msg/Imu",
    "/gps": "sensor_msgs/msg/NavSatFix",
    "/lidar/scan": "sensor_msgs/msg/LaserScan",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/estimate/pose": "nav_msgs/msg/Odometry",
    "/wheel/odometry": "nav_msgs/msg/Odometry",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/map/costmap": "nav_msgs/msg/OccupancyGrid",
    "/plan/path": "nav_msgs/msg/Path",
    "/camera/image": "sensor_msgs/msg/CompressedImage",
}


def test_export_reads_in_rosbags_and_localizes_as_its_source(tmp_path):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    assert rascal("run", "--duration", 30, "--out", tmp_path / "run", "--quiet").returncode == 0
    log = tmp_path / "run" / "log.mcap"
    r = rascal("export", "ros2", log, "--out", tmp_path / "bag")
    assert r.returncode == 0, r.stderr
    bag = tmp_path / "bag"
    with open(next(bag.glob("*.mcap")), "rb") as f:
        assert make_reader(f).get_header().profile == "ros2"
    with AnyReader([bag]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for topic, msgtype in TOPICS.items():
            assert types.get(topic) == msgtype, topic
        costmaps = [c for c in reader.connections if c.topic == "/map/costmap"]
        grid = next(reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages(costmaps))
        assert grid.header.frame_id == "odom" and set(np.unique(grid.data)) <= set(range(-1, 101))
    for source, out in ((log, "from-log"), (bag, "from-bag")):
        r = rascal("localize", source, "--out", tmp_path / out)
        assert r.returncode == 0, r.stderr
    a = np.loadtxt(tmp_path / "from-log" / "trajectory.tum")
    b = np.loadtxt(tmp_path / "from-bag" / "trajectory.tum")
    assert a.shape == b.shape and np.abs(a[:, 1:3] - b[:, 1:3]).max() < 1e-4
    assert np.abs(a[:, 0] - b[:, 0]).max() < 1e-5  # both in the log's clock
    metrics = json.loads((tmp_path / "from-bag" / "metrics.json").read_text())
    assert metrics["skipped_messages"] == {}
    again = rascal("export", "ros2", log, "--out", bag)
    assert again.returncode != 0 and "--force" in again.stderr
