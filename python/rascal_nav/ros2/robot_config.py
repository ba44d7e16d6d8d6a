"""robot.toml: how a ROS 2 robot's topics, frames and joints are named, what the rover
is, where it works, and how long each stream may stay silent (docs/ros2.md).

Every table and key has a default that follows ROS conventions (REP-105 frames,
`/imu/data`, `/fix`, `/scan`, `/joint_states`, `/cmd_vel`); a file sets only what
differs. An unknown table or key, or a value of the wrong type, is an error that names
it and the file.

    [rover]                 # the rover model and sensors: a scenario's keys
    scenario = "rockyard"   #   (rover.*, encoders.*, lidar.*, camera.*, imu.*)
    set = { "rover.width_m" = 0.6 }
    [site]
    datum = [29.56, -95.09, 0.0]   # lat, lon, alt of the local frame (default: first fix)
    half_size_m = 30.0
    start_xy = [0.0, 0.0]
    [topics] ...  [frames] ...  [joints] ...  [timeouts] ...
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

from rascal_nav.errors import InvalidConfig

TOPICS = {
    "imu": "/imu/data",
    "mag": "/imu/mag",
    "fix": "/fix",
    "fix_velocity": "/fix_velocity",
    "scan": "/scan",
    "joint_states": "/joint_states",
    "odom": "/odom",
    "image": "/camera/image_raw",
    "compressed_image": "/camera/image_raw/compressed",
    "goal": "/goal_pose",
    "clock": "/clock",
    "cmd_vel": "/cmd_vel",
    "tilt_command": "/lidar_tilt/command",
    "odometry": "/odometry/filtered",
    "map": "/map",
    "plan": "/plan",
    "tf": "/tf",
    "tf_static": "/tf_static",
    "state": "/rascal/state",
    "transitions": "/rascal/transitions",
    "goals": "/rascal/goals",
    "collect": "/rascal/collect",
    "collect_result": "/rascal/collect/result",
}
FRAMES = {
    "map": "map",
    "odom": "odom",
    "base": "base_link",
    "imu": "imu_link",
    "gps": "gps_link",
    "laser": "laser",
    "tilt": "lidar_tilt_link",
    "camera": "camera_link",
}
JOINTS = {
    "left_wheel": "left_wheel_joint",
    "right_wheel": "right_wheel_joint",
    "tilt": "lidar_tilt_joint",
}
#: Seconds of silence after which a stream that has spoken counts as lost.
TIMEOUTS = {"imu": 0.5, "wheels": 0.5, "fix": 5.0, "scan": 1.0, "image": 5.0, "clock": 1.0}


@dataclass(frozen=True)
class RobotConfig:
    path: Path | None = None
    scenario: str = "rockyard"
    set: dict = field(default_factory=dict)
    datum: tuple | None = None
    half_size_m: float = 30.0
    start_xy: tuple = (0.0, 0.0)
    topics: dict = field(default_factory=lambda: dict(TOPICS))
    frames: dict = field(default_factory=lambda: dict(FRAMES))
    joints: dict = field(default_factory=lambda: dict(JOINTS))
    timeouts: dict = field(default_factory=lambda: dict(TIMEOUTS))
    #: Where the wheels' travel comes from: "joint_states" (encoder positions) or "odom".
    wheels: str = "joint_states"
    #: geometry_msgs/TwistStamped on cmd_vel instead of Twist.
    cmd_stamped: bool = False
    #: Publish the sensors' mounts on /tf_static (off when robot_state_publisher does).
    publish_static_tf: bool = True
    #: The robot has a collecting arm behind the collect topics.
    arm: bool = True
    #: The LIDAR's tilt servo takes a tilt to hold on the tilt_command topic
    #: (std_msgs/Float64 [rad], NaN: sweep again): the navigator's look-ahead uses it.
    tilt_command: bool = False
    #: The base_link -> imu_link rotation (yaw, pitch, roll) [rad], as a static transform
    #: gives it (an IMU's orientation and rates are turned into base_link's by it).
    imu_mount_ypr: tuple = (0.0, 0.0, 0.0)

    def with_(self, **kw) -> RobotConfig:
        return replace(self, **kw)


def load(path: str | Path | None) -> RobotConfig:
    if path is None:
        return RobotConfig()
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InvalidConfig(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise InvalidConfig(f"{path}: not TOML: {e}") from None
    cfg = RobotConfig(path=path)
    known = {"rover", "site", "topics", "frames", "joints", "timeouts", "drive"}
    for table in data:
        if table not in known:
            raise InvalidConfig(
                f"{path}: unknown table [{table}] (known: {', '.join(sorted(known))})"
            )
        if not isinstance(data[table], dict):
            raise InvalidConfig(f"{path}: '{table}' must be a table")
    kw = {}
    rover = data.get("rover", {})
    _keys(path, "rover", rover, {"scenario": str, "set": dict})
    kw.update({k: v for k, v in rover.items()})
    site = data.get("site", {})
    _keys(path, "site", site, {"datum": list, "half_size_m": (int, float), "start_xy": list})
    if "datum" in site:
        kw["datum"] = _numbers(path, "site.datum", site["datum"], 3)
    if "start_xy" in site:
        kw["start_xy"] = _numbers(path, "site.start_xy", site["start_xy"], 2)
    if "half_size_m" in site:
        if not site["half_size_m"] > 0:
            raise InvalidConfig(f"{path}: site.half_size_m = {site['half_size_m']}: must be > 0")
        kw["half_size_m"] = float(site["half_size_m"])
    for table, defaults in (("topics", TOPICS), ("frames", FRAMES), ("joints", JOINTS)):
        given = data.get(table, {})
        _keys(path, table, given, {k: str for k in defaults})
        if table == "topics":
            for k, v in given.items():
                if not v.startswith("/"):
                    raise InvalidConfig(f"{path}: topics.{k} = {v!r}: a topic starts with '/'")
        kw[table] = {**defaults, **given}
    timeouts = data.get("timeouts", {})
    _keys(path, "timeouts", timeouts, {k: (int, float) for k in TIMEOUTS})
    for k, v in timeouts.items():
        if not v > 0:
            raise InvalidConfig(f"{path}: timeouts.{k} = {v}: must be > 0 s")
    kw["timeouts"] = {**TIMEOUTS, **{k: float(v) for k, v in timeouts.items()}}
    drive = data.get("drive", {})
    _keys(
        path,
        "drive",
        drive,
        {
            "wheels": str,
            "cmd_stamped": bool,
            "publish_static_tf": bool,
            "arm": bool,
            "tilt_command": bool,
            "imu_mount_ypr": list,
        },
    )
    if drive.get("wheels", "joint_states") not in ("joint_states", "odom"):
        raise InvalidConfig(f"{path}: drive.wheels = {drive['wheels']!r}: joint_states or odom")
    if "imu_mount_ypr" in drive:
        drive["imu_mount_ypr"] = _numbers(path, "drive.imu_mount_ypr", drive["imu_mount_ypr"], 3)
    kw.update(drive)
    return replace(cfg, **kw)


def _keys(path, table, given: dict, types: dict) -> None:
    for key, value in given.items():
        if key not in types:
            raise InvalidConfig(f"{path}: unknown key {table}.{key} (known: {', '.join(types)})")
        if not isinstance(value, types[key]) or isinstance(value, bool) and types[key] is not bool:
            raise InvalidConfig(f"{path}: {table}.{key} = {value!r}: wrong type")


def _numbers(path, key, value, n):
    if len(value) != n or not all(isinstance(v, int | float) for v in value):
        raise InvalidConfig(f"{path}: {key} = {value!r}: expected {n} numbers")
    return tuple(float(v) for v in value)


def write(cfg: RobotConfig, path: Path) -> None:
    """A robot.toml for `cfg` (what `rascal sim --serve ros2` hands to `rascal drive`)."""
    import json

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, tuple | list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    lines = [
        "# The robot `rascal drive --robot ros2` drives (docs/ros2.md).",
        "[rover]",
        f"scenario = {value(str(cfg.scenario))}",
    ]
    if cfg.set:
        lines.append(
            "set = { "
            + ", ".join(f"{json.dumps(k)} = {value(v)}" for k, v in cfg.set.items())
            + " }"
        )
    lines += ["", "[site]"]
    if cfg.datum is not None:
        lines.append(f"datum = {value(cfg.datum)}")
    lines += [f"half_size_m = {cfg.half_size_m!r}", f"start_xy = {value(cfg.start_xy)}", ""]
    lines += ["[drive]", f"wheels = {value(cfg.wheels)}", f"arm = {value(cfg.arm)}"]
    lines += [f"tilt_command = {value(cfg.tilt_command)}", ""]
    path.write_text("\n".join(lines) + "\n")


__all__ = ["RobotConfig", "load", "write", "TOPICS", "FRAMES", "JOINTS", "TIMEOUTS"]
