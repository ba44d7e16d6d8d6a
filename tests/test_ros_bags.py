"""robot_localization's own regression values on its test bags, with --fuse wheels,imu-yaw."""

import json
import math
import subprocess
import sys

import pytest
from conftest import data_dir

from rascal_nav.errors import BadFile
from rascal_nav.logs import read_ros_bag


def localize(bag, out, *extra):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "rascal_nav.cli",
            "localize",
            str(bag),
            "--fuse",
            "wheels,imu-yaw",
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
    assert metrics["rejected"] == 0 and metrics["skipped_messages"] == {}
    assert (tmp_path / "trajectory.png").stat().st_size > 10_000


def test_bag_errors_are_clear(tmp_path):
    with pytest.raises(BadFile, match="no such file"):
        read_ros_bag(tmp_path / "none.bag")
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag")
    with pytest.raises(BadFile, match="junk.bag"):
        read_ros_bag(junk)
    with pytest.raises(BadFile, match="no sensor_msgs/msg/Imu topic /nope"):
        read_ros_bag(data_dir("ros_bags") / "test2.bag", imu_topic="/nope")
