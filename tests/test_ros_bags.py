"""robot_localization's own regression values on its test bags, with --fuse wheels,imu-yaw."""

import json
import math
import subprocess
import sys

import pytest
from conftest import data_dir

from rascal_nav.errors import BadFile
from rascal_nav.logs import read_ros_bag


def localize(bag, out, *extra, fuse="wheels,imu-yaw"):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "rascal_nav.cli",
            "localize",
            str(bag),
            "--fuse",
            fuse,
            "--out",
            str(out),
            *extra,
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.parametrize(
    "bag, mount, expected, tolerance",
    [
        # Jackal: IMU and odometry, no GPS; IMU mounted as base_link.
        ("test2.bag", None, (1.04, 3.49), 0.25),
        # Husky: the IMU is mounted rotated, base_link -> imu_link yaw -pi/2, roll pi/2.
        ("test1.bag", f"{-math.pi / 2},0,{math.pi / 2}", (-39.73, -76.98), 1.3),
    ],
)
def test_ends_where_robot_localization_ends(tmp_path, bag, mount, expected, tolerance):
    path = data_dir("ros_bags") / bag
    metrics = localize(path, tmp_path, *([f"--imu-mount={mount}"] if mount else []))
    x, y = metrics["final_xy"]
    assert math.hypot(x - expected[0], y - expected[1]) < tolerance, (x, y)
    assert metrics["rejected"] == {} and metrics["skipped_messages"] == {}
    assert (tmp_path / "trajectory.png").stat().st_size > 10_000


HUSKY_MOUNT = f"--imu-mount={-math.pi / 2},0,{math.pi / 2}"


@pytest.mark.parametrize("fuse", ["wheels,imu,gps", "wheels,gps", "wheels,imu-yaw,gps"])
def test_with_gps_the_husky_follows_the_gps_track_without_jumps(tmp_path, fuse):
    """test1.bag's NavSatFix at 2.5 Hz: after the straight-drive calibration the filter
    follows the GPS (residual about 1 m) with no fix gated, no reset and no jump."""
    path = data_dir("ros_bags") / "test1.bag"
    metrics = localize(path, tmp_path, HUSKY_MOUNT, fuse=fuse)
    gps, nis = metrics["gps"], metrics["nis"]["gps"]
    print(f"\n{fuse}: residual {metrics['gps_residual_rms_m']:.2f} m, NIS {nis}")
    assert metrics["frame"] == "enu" and metrics["started_at_s"] is not None
    assert gps["gps_gated"] == 0 and gps["gps_resets"] == 0 and gps["gps_fused"] > 800
    assert metrics["largest_step_m"] < 0.5  # 10 Hz odometry at up to 1 m/s plus corrections
    assert metrics["gps_residual_rms_m"] < (1.4 if "imu-yaw" in fuse else 1.1)
    # With the IMU's yaw the mean NIS is inside its 95% band (over the effective number of
    # independent fixes); on yaw rates alone the filter is conservative, never overconfident.
    if "imu-yaw" in fuse:
        assert nis["in_band"]
    assert nis["mean"] <= nis["band_95"][1] and nis["inside_95"] > 0.85


def test_bag_errors_are_clear(tmp_path):
    with pytest.raises(BadFile, match="no such file"):
        read_ros_bag(tmp_path / "none.bag")
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag")
    with pytest.raises(BadFile, match="junk.bag"):
        read_ros_bag(junk)
    with pytest.raises(BadFile, match="no sensor_msgs/msg/Imu topic /nope"):
        read_ros_bag(data_dir("ros_bags") / "test2.bag", imu_topic="/nope")


def test_a_ros2_bag_gives_the_same_trajectory(tmp_path):
    """test2.bag converted to ROS 2 (sqlite3) by rosbags: the same final pose."""
    from pathlib import Path

    from rosbags.convert import convert
    from rosbags.typesys import Stores, get_typestore

    ros1 = data_dir("ros_bags") / "test2.bag"
    ros2 = tmp_path / "test2_ros2"
    humble = get_typestore(Stores.ROS2_HUMBLE)
    convert([Path(ros1)], ros2, "sqlite3", 8, None, "file", humble, None, [], [], [], [])
    one = localize(ros1, tmp_path / "one")
    two = localize(ros2, tmp_path / "two")
    assert two["final_xy"] == pytest.approx(one["final_xy"], abs=1e-9)


def test_a_bare_ros2_mcap_is_read_as_a_bag_and_topics_can_be_chosen(tmp_path):
    """A ROS 2 bag's .mcap file alone is recognised by its profile, not taken for a
    simulator log; --topic picks the topics, and a bag with several candidates warns."""
    from pathlib import Path

    from conftest import rascal
    from rosbags.convert import convert
    from rosbags.typesys import Stores, get_typestore

    ros1 = data_dir("ros_bags") / "test2.bag"
    ros2 = tmp_path / "r2"
    convert([Path(ros1)], ros2, "mcap", 8, None, "file", get_typestore(Stores.ROS2_HUMBLE),
            None, [], [], [], [])  # fmt: skip
    bare = next(ros2.glob("*.mcap"))
    one = localize(ros1, tmp_path / "one")
    two = localize(
        bare, tmp_path / "two", "--topic", "imu=/imu/data,odom=/jackal_velocity_controller/odom"
    )
    assert two["final_xy"] == pytest.approx(one["final_xy"], abs=1e-9)
    fuse = ["--fuse", "wheels,imu-yaw"]
    r = rascal("localize", bare, *fuse, "--topic", "odom=/nope", "--out", tmp_path / "x")
    assert r.returncode != 0 and "/nope" in r.stderr and "Traceback" not in r.stderr
    r = rascal("localize", bare, *fuse, "--topic", "wheels=/odom", "--out", tmp_path / "y")
    assert r.returncode == 2 and "--topic" in r.stderr


def _write_two_odometry_bag(path):
    """A ROS 2 bag (MCAP) with an Imu and two Odometry topics: /odometry/filtered
    standing still, /wheel/odom driving at 0.5 m/s for 10 s."""
    import numpy as np
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]
    Header = T["std_msgs/msg/Header"]
    Q = T["geometry_msgs/msg/Quaternion"]
    V = T["geometry_msgs/msg/Vector3"]
    P = T["geometry_msgs/msg/Point"]
    Pose = T["geometry_msgs/msg/Pose"]
    PoseCov = T["geometry_msgs/msg/PoseWithCovariance"]
    Twist = T["geometry_msgs/msg/Twist"]
    TwistCov = T["geometry_msgs/msg/TwistWithCovariance"]
    Imu = T["sensor_msgs/msg/Imu"]
    Odom = T["nav_msgs/msg/Odometry"]
    z9, z36 = np.zeros(9), np.zeros(36)
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        ci = w.add_connection("/imu/data", Imu.__msgtype__, typestore=ts)
        cf = w.add_connection("/odometry/filtered", Odom.__msgtype__, typestore=ts)
        co = w.add_connection("/wheel/odom", Odom.__msgtype__, typestore=ts)
        for k in range(200):
            t = 1_700_000_000 + k * 0.05
            stamp = Time(sec=int(t), nanosec=int((t % 1) * 1e9))
            h = Header(stamp=stamp, frame_id="base_link")
            imu = Imu(
                header=h,
                orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0),
                orientation_covariance=z9,
                angular_velocity=V(x=0.0, y=0.0, z=0.0),
                angular_velocity_covariance=z9,
                linear_acceleration=V(x=0.0, y=0.0, z=9.81),
                linear_acceleration_covariance=z9,
            )
            ns = int(t * 1e9)
            w.write(ci, ns, ts.serialize_cdr(imu, Imu.__msgtype__))
            for c, v in ((cf, 0.0), (co, 0.5)):
                odom = Odom(
                    header=h,
                    child_frame_id="base_link",
                    pose=PoseCov(
                        pose=Pose(
                            position=P(x=0.0, y=0.0, z=0.0),
                            orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0),
                        ),
                        covariance=z36,
                    ),
                    twist=TwistCov(
                        twist=Twist(linear=V(x=v, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=0.0)),
                        covariance=z36,
                    ),
                )
                w.write(c, ns, ts.serialize_cdr(odom, Odom.__msgtype__))


def test_several_fitting_topics_are_named_and_one_can_be_chosen(tmp_path):
    from conftest import rascal

    bag = tmp_path / "two"
    _write_two_odometry_bag(bag)
    r = rascal("localize", bag, "--fuse", "wheels,imu-yaw", "--out", tmp_path / "a")
    assert r.returncode == 0, r.stderr
    assert "/odometry/filtered, /wheel/odom; using /odometry/filtered" in r.stderr
    chosen = localize(bag, tmp_path / "b", "--topic", "odom=/wheel/odom")
    assert chosen["final_xy"][0] == pytest.approx(5.0, abs=0.1)


def test_the_imu_mount_is_read_from_tf_static(tmp_path):
    """test1.bag (the Husky, its IMU mounted yaw -pi/2, roll pi/2) as a ROS 2 bag with
    robot_state_publisher's /tf_static beside it: without --imu-mount the mount comes
    from the bag, and the trajectory is the one --imu-mount gives."""
    from pathlib import Path

    from rosbags.convert import convert
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from rascal_nav.rotations import quaternion_from_rpy

    ts = get_typestore(Stores.ROS2_HUMBLE)
    converted = tmp_path / "converted"
    convert([Path(data_dir("ros_bags") / "test1.bag")], converted, "mcap", 8, None, "file", ts,
            None, [], [], [], [])  # fmt: skip
    with_tf = tmp_path / "with_tf"
    T = ts.types
    writer = Writer(with_tf, version=8, storage_plugin=StoragePlugin.MCAP)
    with AnyReader([converted]) as reader, writer as w:
        imu = next(c for c in reader.connections if c.msgtype == "sensor_msgs/msg/Imu")
        frame = next(reader.deserialize(raw, c.msgtype).header.frame_id
                     for c, _t, raw in reader.messages([imu]))  # fmt: skip
        x, y, z, qw = quaternion_from_rpy(math.pi / 2, 0.0, -math.pi / 2)
        stamp = T["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
        transform = T["geometry_msgs/msg/TransformStamped"](
            header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="base_link"),
            child_frame_id=frame,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.2),
                rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=qw),
            ),
        )
        static = w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=ts)
        message = T["tf2_msgs/msg/TFMessage"](transforms=[transform])
        w.write(static, reader.start_time, ts.serialize_cdr(message, "tf2_msgs/msg/TFMessage"))
        out = {c.id: w.add_connection(c.topic, c.msgtype, typestore=ts) for c in reader.connections}
        for c, t, raw in reader.messages():
            w.write(out[c.id], t, raw)
    given = localize(data_dir("ros_bags") / "test1.bag", tmp_path / "given", HUSKY_MOUNT)
    found = localize(with_tf, tmp_path / "found")
    assert "/tf_static" in found["imu_mount_from"]
    assert found["imu_mount_ypr"] == pytest.approx([-math.pi / 2, 0.0, math.pi / 2], abs=1e-9)
    assert found["final_xy"] == pytest.approx(given["final_xy"], abs=1e-6)
