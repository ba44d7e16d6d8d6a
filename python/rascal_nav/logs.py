"""Reading recorded logs into the stream layout the filters take (see rascal_nav.sim).

Simulator MCAP files (rascal sim): /imu, /wheels, /gps/pvt (JSON) and
/ground_truth/pose (Foxglove protobuf), the datum and the scenario from the metadata.
A message that does not decode is skipped, counted per topic and reported; every good
message is kept.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile
from rascal_nav.recording import PVT_FIELDS
from rascal_nav.rotations import rpy_from_quaternion


@dataclass
class Log:
    path: Path
    imu: np.ndarray  # (N, 10): t, gyro xyz, accel xyz, mag xyz (NaN when absent)
    wheels: np.ndarray  # (M, 3): t, left ticks, right ticks
    gps: np.ndarray  # (K, 10): PVT_FIELDS
    truth: np.ndarray | None  # (L, 7): t, x, y, z, roll, pitch, yaw
    datum: tuple[float, float, float]
    ticks_per_rev: int
    wheel_radius_m: float
    track_m: float
    skipped: dict = field(default_factory=dict)
    #: LIDAR scans (read with `lidar=True`): stamps (N,), platform tilts (N,) [rad] from
    #: /lidar/tilt, ranges (N, R) [m] (+inf: no return).
    scan_t: np.ndarray | None = None
    scan_tilt: np.ndarray | None = None
    scan_ranges: np.ndarray | None = None
    #: (angle_min, angle_increment, range_min, range_max) and the mount (tilt axis x,
    #: tilt axis z, optical centre above the axis) [m], from the scenario.
    lidar_angles: tuple | None = None
    lidar_mount: tuple | None = None
    #: The site's magnetic field (strength [uT], dip [deg], declination [deg]) the
    #: simulator used; a real robot takes it from a world magnetic model.
    magnetic_field: tuple[float, float, float] | None = None
    #: The recorded rover's footprint width and clearance [m] (the scenario's rover.*).
    rover_width_m: float = 0.6
    rover_clearance_m: float = 0.15
    #: The mapping keys the run was configured with (`mapping.*` without the prefix).
    mapping: dict = field(default_factory=dict)
    #: What reading a damaged file lost (rascal_nav.mcap_io.Recovery.as_dict).
    recovery: dict = field(default_factory=dict)
    #: Log time of t = 0 [s since the Unix epoch]: what TUM files are stamped in.
    epoch_s: float = 0.0

    def batch(self) -> dict:
        return {
            "imu": self.imu,
            "wheels": self.wheels,
            "gps": self.gps,
            "ticks_per_rev": self.ticks_per_rev,
        }


def read_sim_mcap(path: str | Path, *, lidar: bool = False) -> Log:
    """Reads a `rascal sim` (or `rascal run`) log; with `lidar`, its scans and tilts too."""
    from google.protobuf.message import DecodeError
    from mcap.exceptions import McapError
    from mcap_protobuf.decoder import DecoderFactory

    from rascal_nav import mcap_io

    path = Path(path)
    if not path.exists():
        raise BadFile(f"{path}: no such file")
    imu, wheels, gps, truth = [], [], [], []
    scans, tilts, scan_angles = [], {}, None
    skipped: dict[str, int] = {}
    ticks_per_rev = None
    topics = ["/imu", "/wheels", "/gps/pvt", "/ground_truth/pose"]
    if lidar:
        topics += ["/lidar/scan", "/lidar/tilt"]
    contents = mcap_io.read(path, topics=topics)
    metadata = contents.metadata
    recovery = contents.recovery
    try:
        epoch_ns = int(metadata.get("clock", {}).get("epoch_ns", 0))
        factory, decoders = DecoderFactory(), {}
        for schema, channel, message in contents.messages:
            topic = channel.topic
            try:
                if topic == "/lidar/scan":
                    if channel.id not in decoders:
                        decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                    scan = decoders[channel.id](message.data)
                    ranges = np.asarray(scan.ranges, np.float32)
                    stamp = scan.timestamp.seconds * 10**9 + scan.timestamp.nanos
                    step = (scan.end_angle - scan.start_angle) / max(1, len(ranges) - 1)
                    scan_angles = (scan.start_angle, step)
                    scans.append(((stamp - epoch_ns) * 1e-9, ranges))
                    continue
                if topic == "/lidar/tilt":
                    d = json.loads(message.data)
                    tilts[round(d["t"], 9)] = float(d["tilt_rad"])
                    continue
                if topic == "/ground_truth/pose":
                    if channel.id not in decoders:
                        decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                    pose = decoders[channel.id](message.data).pose
                    t = (message.log_time - epoch_ns) * 1e-9
                    p = pose.position
                    o = pose.orientation
                    truth.append((t, p.x, p.y, p.z, *rpy_from_quaternion(o.x, o.y, o.z, o.w)))
                    continue
                d = json.loads(message.data)
                if topic == "/imu":
                    mag = d.get("mag") or [math.nan] * 3
                    imu.append((d["t"], *d["gyro"], *d["accel"], *mag))
                elif topic == "/wheels":
                    wheels.append((d["t"], d["left_ticks"], d["right_ticks"]))
                    ticks_per_rev = d["ticks_per_rev"]
                else:
                    gps.append(tuple(math.nan if d.get(k) is None else d[k] for k in PVT_FIELDS))
            except (KeyError, TypeError, ValueError, AttributeError, DecodeError):
                skipped[topic] = skipped.get(topic, 0) + 1
    except (McapError, OSError, ValueError) as e:
        raise BadFile(f"{path}: not a readable MCAP file: {e}") from None
    if recovery.damaged:
        print(f"rascal: warning: {recovery.describe()}; every complete message kept",
              file=sys.stderr)  # fmt: skip
    if "datum" not in metadata:
        raise BadFile(f"{path}: no 'datum' metadata record (not a rascal sim log?)")
    datum = tuple(float(metadata["datum"][k]) for k in ("lat", "lon", "alt"))
    scenario = metadata.get("scenario", {})
    lidar_fields = {}
    if lidar:
        lidar_fields = _lidar_fields(path, scans, tilts, scan_angles, scenario, skipped)
    return Log(
        **lidar_fields,
        path=path,
        imu=_by_time(np.array(imu, float).reshape(-1, 10)),
        wheels=_by_time(np.array(wheels, float).reshape(-1, 3)),
        gps=_by_time(np.array(gps, float).reshape(-1, 10)),
        truth=_by_time(np.array(truth, float).reshape(-1, 7)) if truth else None,
        recovery=recovery.as_dict(),
        epoch_s=epoch_ns * 1e-9,
        datum=datum,
        ticks_per_rev=int(ticks_per_rev or scenario.get("encoders.ticks_per_rev", 4096)),
        wheel_radius_m=float(scenario.get("rover.wheel_radius_m", 0.15)),
        track_m=float(scenario.get("rover.track_m", 0.55)),
        rover_width_m=float(scenario.get("rover.width_m", 0.6)),
        rover_clearance_m=float(scenario.get("rover.clearance_m", 0.15)),
        mapping=_mapping_keys(scenario),
        skipped=skipped,
        magnetic_field=tuple(
            float(scenario[k])
            for k in ("imu.mag_field_ut", "imu.mag_inclination_deg", "imu.mag_declination_deg")
        )
        if all(k in scenario for k in ("imu.mag_field_ut", "imu.mag_inclination_deg"))
        and "imu.mag_declination_deg" in scenario
        else None,
    )


def _by_time(rows: np.ndarray) -> np.ndarray:
    """Rows in stamp order (a damaged file is read in its own order, chunk by chunk)."""
    return rows[np.argsort(rows[:, 0], kind="stable")] if len(rows) else rows


def _mapping_keys(scenario: dict) -> dict:
    """The `mapping.*` numbers of a log's scenario metadata (older logs have none)."""
    out = {}
    for key, value in scenario.items():
        if key.startswith("mapping.") and key != "mapping.resolution_m":
            try:
                out[key[len("mapping.") :]] = float(value)
            except ValueError:
                continue
    return out


def mcap_profile(path: str | Path) -> str | None:
    """An MCAP file's profile ("ros2" for a ROS 2 bag's file; "" for a rascal log), or
    None when it is not a readable MCAP."""
    from mcap.reader import make_reader

    try:
        with Path(path).open("rb") as f:
            return make_reader(f).get_header().profile
    except Exception:  # noqa: BLE001 - anything unreadable is for the log reader to name
        return None


def read_world(path: str | Path) -> dict | None:
    """The simulator's true world from a log's world.json and world.npz attachments, in
    the layout of `Simulator.world()` (None when the log has none, as a robot's)."""
    import io

    from rascal_nav import mcap_io

    found = {}
    for attachment in mcap_io.read(path, topics=[], attachments=True).attachments:
        if attachment.name in ("world.json", "world.npz"):
            found[attachment.name] = attachment.data
    if len(found) < 2:
        return None
    meta = json.loads(found["world.json"])
    arrays = np.load(io.BytesIO(found["world.npz"]))
    rock_columns = [k for k in (meta["rocks"][0] if meta["rocks"] else {}) if k != "colour"]
    return {
        "kind": meta["kind"],
        "datum": tuple(meta["datum"][k] for k in ("lat", "lon", "alt")),
        "heightmap": arrays["heightmap"],
        "heightmap_origin": tuple(float(v) for v in arrays["heightmap_origin"]),
        "heightmap_resolution": float(arrays["heightmap_resolution"]),
        "rocks": arrays["rocks"],
        "rock_columns": rock_columns
        or ["id", "x", "y", "z", "radius", "height", "points", "present"],
        "rock_colours": [r.get("colour", "grey") for r in meta["rocks"]],
        "craters": arrays["craters"],
        "crater_columns": list(meta["craters"][0]) if meta["craters"] else [],
    }


def _lidar_fields(path, scans, tilts, scan_angles, scenario, skipped) -> dict:
    """Scans with a tilt of the same stamp; a scan without one is skipped and counted."""
    if not scans:
        raise BadFile(f"{path}: no /lidar/scan messages (was the LIDAR enabled?)")
    width = max(len(r) for _, r in scans)
    scans = sorted(scans, key=lambda s: s[0])
    kept = [(t, r) for t, r in scans if len(r) == width and round(t, 9) in tilts]
    if len(kept) < len(scans):
        skipped["/lidar/scan"] = skipped.get("/lidar/scan", 0) + len(scans) - len(kept)
    f = lambda key, default: float(scenario.get(key, default))  # noqa: E731
    return {
        "scan_t": np.array([t for t, _ in kept]),
        "scan_tilt": np.array([tilts[round(t, 9)] for t, _ in kept]),
        "scan_ranges": np.stack([r for _, r in kept]),
        "lidar_angles": (
            scan_angles[0],
            scan_angles[1],
            f("lidar.range_min_m", 0.1),
            f("lidar.range_max_m", 30.0),
        ),
        "lidar_mount": (
            f("lidar.mount_x_m", 0.35),
            f("lidar.mount_z_m", 0.45),
            f("lidar.offset_z_m", 0.05),
        ),
    }


@dataclass
class OdometryLog:
    """A robot log: odometry twist, IMU headings and yaw rates, GPS fixes."""

    path: Path
    twist: np.ndarray  # (N, 3): t, forward speed [m/s], yaw rate [rad/s]
    headings: np.ndarray  # (M, 2): t, base_link heading from the IMU orientation [rad]
    yaw_rates: np.ndarray  # (M, 2): t, base_link yaw rate from the IMU gyro [rad/s]
    gps: np.ndarray  # (K, 6): t, lat, lon, alt [deg, deg, m], NavSatFix status, sigma [m]
    skipped: dict = field(default_factory=dict)
    #: The base_link -> IMU rotation used (yaw, pitch, roll) [rad], and where it came from.
    imu_mount_ypr: tuple = (0.0, 0.0, 0.0)
    imu_mount_source: str = "given"

    def good_fixes(self) -> np.ndarray:
        """Fixes with a position (status >= STATUS_FIX) and finite values."""
        ok = (self.gps[:, 4] >= 0) & np.isfinite(self.gps[:, 1:4]).all(axis=1)
        return self.gps[ok]


def read_ros_bag(
    path: str | Path,
    *,
    imu_topic: str | None = None,
    odom_topic: str | None = None,
    gps_topic: str | None = None,
    imu_mount_ypr=None,
    gps_sigma_m: float = 1.5,
) -> OdometryLog:
    """sensor_msgs/Imu, nav_msgs/Odometry and (when there is one) sensor_msgs/NavSatFix
    from a ROS 1 or 2 bag (read by rosbags, no ROS).

    `imu_mount_ypr` is the base_link -> imu_link rotation (yaw, pitch, roll) [rad]; None:
    the bag's /tf_static chain to the IMU's frame, when it has one, else none. The
    heading is that of base_link:
    `R_base = R_imu * R_mount^T`, and the yaw rate is the z of `R_mount * gyro`. Topics
    default to the bag's only Imu, Odometry and NavSatFix ones. A fix's sigma is the root
    of its larger horizontal covariance, or `gps_sigma_m` when the covariance is unknown.
    Times are header stamps.
    """
    from rosbags.highlevel import AnyReader

    from rascal_nav.rotations import base_yaw, base_yaw_rate

    path = Path(path)
    if not path.exists():
        raise BadFile(f"{path}: no such file")
    skipped: dict[str, int] = {}
    try:
        with AnyReader([path]) as reader:

            def pick(msgtype, wanted):
                found = [
                    c
                    for c in reader.connections
                    if c.msgtype == msgtype and (wanted is None or c.topic == wanted)
                ]
                if not found:
                    topics = ", ".join(f"{c.topic} ({c.msgtype})" for c in reader.connections)
                    raise BadFile(f"{path}: no {msgtype} topic {wanted or ''} (has {topics})")
                if wanted is None and len({c.topic for c in found}) > 1:
                    # Several fit (a robot's /odom beside /odometry/filtered): say which.
                    names = ", ".join(sorted({c.topic for c in found}))
                    print(
                        f"rascal: warning: {path.name}: {msgtype} on {names}; using "
                        f"{found[0].topic} (choose with --topic)",
                        file=sys.stderr,
                    )
                return [c for c in found if c.topic == found[0].topic]

            imu_c, odom_c = (
                pick("sensor_msgs/msg/Imu", imu_topic),
                pick("nav_msgs/msg/Odometry", odom_topic),
            )
            has_fix = any(c.msgtype == "sensor_msgs/msg/NavSatFix" for c in reader.connections)
            fix_c = pick("sensor_msgs/msg/NavSatFix", gps_topic) if has_fix or gps_topic else []
            quats, gyros, imu_t, twist, fixes = [], [], [], [], []
            statics = [c for c in reader.connections if c.topic == "/tf_static"]
            static = {}  # child -> (parent, (x, y, z, w))
            # (an empty list of connections would read every message)
            for connection, _t, raw in reader.messages(connections=statics) if statics else ():
                for tr in reader.deserialize(raw, connection.msgtype).transforms:
                    q = tr.transform.rotation
                    static[tr.child_frame_id] = (tr.header.frame_id, (q.x, q.y, q.z, q.w))
            imu_frame = None
            for connection, _t, raw in reader.messages(connections=imu_c + odom_c + fix_c):
                try:
                    m = reader.deserialize(raw, connection.msgtype)
                    stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                    if connection in imu_c:
                        imu_frame = imu_frame or m.header.frame_id
                        o, w = m.orientation, m.angular_velocity
                        quats.append((o.x, o.y, o.z, o.w))
                        gyros.append((w.x, w.y, w.z))
                        imu_t.append(stamp)
                    elif connection in fix_c:
                        c = m.position_covariance
                        known = m.position_covariance_type > 0 and max(c[0], c[4]) > 0
                        sigma = math.sqrt(max(c[0], c[4])) if known else gps_sigma_m
                        row = (stamp, m.latitude, m.longitude, m.altitude, m.status.status, sigma)
                        fixes.append(row)
                    else:
                        twist.append((stamp, m.twist.twist.linear.x, m.twist.twist.angular.z))
                except Exception:  # noqa: BLE001 - an undecodable message is skipped, counted
                    skipped[connection.topic] = skipped.get(connection.topic, 0) + 1
    except BadFile:
        raise
    except Exception as e:  # rosbags raises its own error types for damaged bags
        raise BadFile(f"{path}: not a readable bag: {e}") from None
    if not quats or not twist:
        raise BadFile(f"{path}: needs both IMU orientation and odometry messages")
    mount_source = "given"
    if imu_mount_ypr is None:
        imu_mount_ypr, mount_source = (0.0, 0.0, 0.0), "none (the IMU taken as base_link)"
        if imu_frame in static:
            imu_mount_ypr = _mount_from_static(static, imu_frame)
            mount_source = f"/tf_static ({static[imu_frame][0]} -> {imu_frame})"
    headings = base_yaw(quats, imu_mount_ypr)
    rates = base_yaw_rate(gyros, imu_mount_ypr)
    return OdometryLog(
        path=path,
        twist=np.array(twist),
        skipped=skipped,
        headings=np.column_stack([np.array(imu_t), headings]),
        yaw_rates=np.column_stack([np.array(imu_t), rates]),
        gps=np.array(fixes, float).reshape(-1, 6),
        imu_mount_ypr=tuple(float(v) for v in imu_mount_ypr),
        imu_mount_source=mount_source,
    )


def _mount_from_static(static: dict, frame: str) -> tuple:
    """The rotation of `frame` in the root of its /tf_static chain (base_link, as a
    robot's robot_state_publisher gives it): yaw, pitch, roll [rad]."""
    from scipy.spatial.transform import Rotation

    rotation, seen = Rotation.identity(), set()
    while frame in static and frame not in seen:
        seen.add(frame)
        parent, q = static[frame]
        rotation = Rotation.from_quat(q) * rotation
        frame = parent
    return tuple(float(v) for v in rotation.as_euler("ZYX"))
