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
