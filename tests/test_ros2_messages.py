"""ROS 2 messages over DDS are ROS 2's: every type rascal-nav sends or receives
serialises to the bytes rosbags' ROS 2 CDR gives for the same values, and decodes what
rosbags serialises (rosbags ships the official definitions; rascal_nav.ros2.messages
builds its types from them)."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

pytest.importorskip("cyclonedds")

from rascal_nav.ros2 import messages as M  # noqa: E402
from rascal_nav.ros2 import robot_config, sensors  # noqa: E402

#: Every message type on a topic rascal-nav publishes or subscribes to.
TYPES = [
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/MagneticField",
    "sensor_msgs/msg/NavSatFix",
    "geometry_msgs/msg/TwistWithCovarianceStamped",
    "sensor_msgs/msg/LaserScan",
    "sensor_msgs/msg/JointState",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/CompressedImage",
    "geometry_msgs/msg/PoseStamped",
    "rosgraph_msgs/msg/Clock",
    "geometry_msgs/msg/Twist",
    "geometry_msgs/msg/TwistStamped",
    "nav_msgs/msg/OccupancyGrid",
    "nav_msgs/msg/Path",
    "tf2_msgs/msg/TFMessage",
    "std_msgs/msg/String",
]


def random_message(name: str, rng):
    """A rosbags message of `name` with random values in every field (sequences of a
    random length, strings of random characters)."""
    store = M.typestore()
    _consts, fields = store.fielddefs[name]
    values = {}
    for field, (kind, arg) in fields:
        values[field] = _random_value(kind.name, arg, rng)
    return store.types[name](**values)


def _random_value(kind, arg, rng):
    if kind == "NAME":
        return random_message(arg, rng)
    if kind == "BASE":
        base = arg[0]
        if base == "string":
            return "".join(rng.choice(list("abc_/xyzé")) for _ in range(rng.integers(0, 12)))
        if base == "bool":
            return bool(rng.integers(0, 2))
        if base.startswith("float"):
            return float(np.dtype(base).type(rng.normal() * 100))
        info = np.iinfo(base if base not in ("byte", "char") else "uint8")
        return int(rng.integers(info.min, info.max, endpoint=True))
    inner_kind, inner = arg[0]
    n = arg[1] if kind == "ARRAY" else int(rng.integers(0, 5))
    if inner_kind.name == "NAME":
        return [random_message(inner, rng) for _ in range(n)]
    base = inner[0]
    if base == "string":
        return [_random_value("BASE", inner, rng) for _ in range(n)]
    if base.startswith("float"):
        return (rng.normal(size=n) * 100).astype(base)
    dtype = "uint8" if base in ("byte", "char") else base
    info = np.iinfo(dtype)
    return rng.integers(info.min, info.max, size=n, endpoint=True).astype(dtype)


@pytest.mark.parametrize("name", TYPES)
def test_every_type_serialises_as_rosbags_does(name):
    store = M.typestore()
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    for _ in range(20):
        message = random_message(name, rng)
        reference = bytes(store.serialize_cdr(message, name))
        mine = M.from_rosbags(message, name)
        assert mine.serialize() == reference
        decoded = M.idl(name).deserialize(reference)
        assert decoded.serialize() == reference
        # and back: rosbags reads what the DDS type writes
        again = store.deserialize_cdr(decoded.serialize(), name)
        assert bytes(store.serialize_cdr(again, name)) == reference


def test_type_names_are_ros2s_on_the_wire():
    assert M.idl("sensor_msgs/msg/Imu").__idl_typename__ == "sensor_msgs::msg::dds_::Imu_"
    assert M.dds_type_name("nav_msgs/msg/OccupancyGrid") == "nav_msgs::msg::dds_::OccupancyGrid_"


def test_built_messages_match_rosbags_bytes():
    """What the simulator and the navigator build (sensors.*, messages.*) is valid ROS 2."""
    store = M.typestore()
    gps_row = (1.2, 3, 29.5, -95.1, 10.0, 1.0, 1.5, 0.4, 45.0, 12)
    built = {
        "sensor_msgs/msg/Imu": sensors.imu(1.25, (0.1, 0.2, 0.3), (0, 0, 9.81), "imu_link"),
        "sensor_msgs/msg/NavSatFix": sensors.nav_sat_fix(gps_row, "gps_link"),
        "sensor_msgs/msg/LaserScan": sensors.laser_scan(
            2.0, [1.0, math.inf, 2.5], (-1.0, 0.5, 0.1, 30.0), "laser", 40.0
        ),
        "nav_msgs/msg/OccupancyGrid": M.occupancy_grid(
            3.0, "odom", np.array([[0, 1, 128], [252, 253, 254], [255, 0, 0]], np.uint8), 0.1,
            (-5.0, -5.0),
        ),
        "nav_msgs/msg/Path": M.path(3.0, "odom", [(0.0, 0.0), (1.0, 1.0), (2.0, 1.0)]),
    }  # fmt: skip
    for name, sample in built.items():
        data = sample.serialize()
        back = store.deserialize_cdr(data, name)
        assert bytes(store.serialize_cdr(back, name)) == data
    fix = store.deserialize_cdr(
        built["sensor_msgs/msg/NavSatFix"].serialize(), "sensor_msgs/msg/NavSatFix"
    )
    assert fix.status.status == 0 and fix.position_covariance[0] == pytest.approx(1.0)
    row = sensors.gps_row(M.from_rosbags(fix, "sensor_msgs/msg/NavSatFix"),
                          sensors.fix_velocity(gps_row, "gps_link"))  # fmt: skip
    assert row[7] == pytest.approx(0.4) and row[8] == pytest.approx(45.0)
    assert row[5] == pytest.approx(1.0) and row[6] == pytest.approx(1.5)


def test_occupancy_values_are_nav2s():
    """Nav2's CostTranslationTable: 0 -> 0, 1..252 -> 1..98, 253 -> 99, 254 -> 100, 255 -> -1."""
    costs = np.arange(256, dtype=np.uint8)
    values = M.nav2_occupancy(costs)
    assert values[0] == 0 and values[253] == 99 and values[254] == 100 and values[255] == -1
    assert values[1] == 1 and values[252] == 98
    assert np.all(np.diff(values[1:253].astype(int)) >= 0)


def test_robot_toml_names_a_bad_key(tmp_path):
    from rascal_nav.errors import InvalidConfig

    path = tmp_path / "robot.toml"
    path.write_text('[topics]\nimu = "/imu/data"\nlidar = "/scan"\n')
    with pytest.raises(InvalidConfig, match="topics.lidar"):
        robot_config.load(path)
    path.write_text("[timeouts]\nimu = -1\n")
    with pytest.raises(InvalidConfig, match="timeouts.imu"):
        robot_config.load(path)
    path.write_text('[topics]\nscan = "/front/scan"\n[frames]\nlaser = "front_laser"\n')
    rc = robot_config.load(path)
    assert rc.topics["scan"] == "/front/scan" and rc.frames["laser"] == "front_laser"
    assert rc.topics["imu"] == "/imu/data"  # the rest keep ROS's conventions


def test_robot_toml_says_whether_the_tilt_servo_takes_a_hold(tmp_path):
    from rascal_nav.errors import InvalidConfig

    path = tmp_path / "robot.toml"
    assert robot_config.load(None).tilt_command is False  # (most servos only sweep)
    path.write_text("[drive]\ntilt_command = true\n")
    rc = robot_config.load(path)
    assert rc.tilt_command and rc.topics["tilt_command"] == "/lidar_tilt/command"
    path.write_text('[drive]\ntilt_command = "yes"\n')
    with pytest.raises(InvalidConfig, match="drive.tilt_command"):
        robot_config.load(path)
    # Written as read (rascal sim writes the robot.toml a navigator reads).
    out = tmp_path / "written.toml"
    robot_config.write(rc, out)
    assert robot_config.load(out).tilt_command
