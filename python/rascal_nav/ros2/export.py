"""`rascal export ros2 LOG --out DIR`: a rascal log as a ROS 2 bag (rosbag2, MCAP
storage, the ros2 profile) in standard message types, written with rosbags. Every
message is built with this package's DDS types, whose CDR is byte for byte rosbags' and
ROS 2's (tests/test_ros2_messages.py); stamps are the log's mission clock (as a
simulator's /clock), the bag's record times the log's.

    /imu (sensor_msgs/Imu), /imu/mag (MagneticField), /gps (NavSatFix),
    /gps/velocity (TwistWithCovarianceStamped, ENU), /lidar/scan (LaserScan),
    /joint_states (JointState: wheel positions as the encoders, the LIDAR's tilt joint),
    /wheel/odometry (nav_msgs/Odometry, dead reckoning from the encoders),
    /estimate/pose (nav_msgs/Odometry), /cmd_vel (Twist), /tf and /tf_static
    (TFMessage), /map/costmap (OccupancyGrid, Nav2's values), /plan/path (Path),
    /camera/image (CompressedImage), /rascal/robot (std_msgs/String: the datum and the
    rover's keys, what `rascal localize` needs to read the encoders back).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from rascal_nav.ros2 import messages as M
from rascal_nav.ros2 import sensors

#: The rover's keys a bag carries for its encoders and filters (/rascal/robot).
ROBOT_KEYS = ("rover.wheel_radius_m", "rover.track_m", "rover.width_m", "rover.clearance_m",
              "encoders.ticks_per_rev", "imu.mag_field_ut", "imu.mag_inclination_deg",
              "imu.mag_declination_deg", "lidar.mount_x_m", "lidar.mount_z_m",
              "lidar.offset_z_m", "lidar.range_min_m", "lidar.range_max_m",
              "lidar.rate_hz")  # fmt: skip
MISSION_TOPICS = ["/cmd_vel", "/estimate/pose", "/map/costmap", "/plan/path", "/tf",
                  "/tf_static", "/camera/image"]  # fmt: skip


def export(log_path: str | Path, out: str | Path) -> dict:
    """Writes the bag folder `out`; returns the messages written per topic."""
    from mcap_protobuf.decoder import DecoderFactory
    from rosbags.rosbag2 import StoragePlugin, Writer

    from rascal_nav import mcap_io
    from rascal_nav.logs import read_sim_mcap
    from rascal_nav.recording import EPOCH_NS

    log = read_sim_mcap(log_path, lidar=True)
    contents = mcap_io.read(log_path, topics=MISSION_TOPICS)
    scenario = contents.metadata.get("scenario", {})
    out = Path(out)
    store = M.typestore()
    counts: dict[str, int] = {}
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = {}

    def put(topic: str, msgtype: str, t: float, sample) -> None:
        if topic not in connections:
            connections[topic] = writer.add_connection(topic, msgtype, typestore=store)
        writer.write(connections[topic], EPOCH_NS + int(round(t * 1e9)), sample.serialize())
        counts[topic] = counts.get(topic, 0) + 1

    try:
        robot = {"datum": list(log.datum), "scenario": {k: scenario[k] for k in ROBOT_KEYS
                                                        if k in scenario}}  # fmt: skip
        put("/rascal/robot", "std_msgs/msg/String", 0.0, M.string(json.dumps(robot)))
        _sensors(log, put, float(scenario.get("lidar.rate_hz", 40.0)))
        _mission(contents, put, DecoderFactory())
    except BaseException:
        writer.close()
        raise
    writer.close()
    return counts


def _sensors(log, put, lidar_hz: float) -> None:
    tpr = log.ticks_per_rev
    for row in log.imu:
        put(
            "/imu",
            "sensor_msgs/msg/Imu",
            row[0],
            sensors.imu(row[0], row[1:4], row[4:7], "imu_link"),
        )
        if np.isfinite(row[7:10]).all():
            put("/imu/mag", "sensor_msgs/msg/MagneticField", row[0],
                sensors.magnetic_field(row[0], row[7:10], "imu_link"))  # fmt: skip
    for row in log.gps:
        put("/gps", "sensor_msgs/msg/NavSatFix", row[0], sensors.nav_sat_fix(row, "gps_link"))
        if math.isfinite(row[7]) and math.isfinite(row[8]):
            put("/gps/velocity", "geometry_msgs/msg/TwistWithCovarianceStamped", row[0],
                sensors.fix_velocity(row, "gps_link"))  # fmt: skip
    names = ("left_wheel_joint", "right_wheel_joint")
    metres = sensors.TAU * log.wheel_radius_m / tpr
    x = y = h = 0.0
    previous = None
    for t, left, right in log.wheels:
        positions = (left * sensors.TAU / tpr, right * sensors.TAU / tpr)
        put(
            "/joint_states",
            "sensor_msgs/msg/JointState",
            t,
            sensors.joint_state(t, names, positions),
        )
        v = omega = 0.0
        if previous is not None and t > previous[0]:
            dl, dr = (left - previous[1]) * metres, (right - previous[2]) * metres
            d, turn = (dl + dr) / 2, (dr - dl) / log.track_m
            x, y = x + d * math.cos(h + turn / 2), y + d * math.sin(h + turn / 2)
            h = math.atan2(math.sin(h + turn), math.cos(h + turn))
            v, omega = d / (t - previous[0]), turn / (t - previous[0])
        previous = (t, left, right)
        put("/wheel/odometry", "nav_msgs/msg/Odometry", t, _odometry(t, "odom", x, y, h, v, omega))
    if log.scan_t is not None:
        for t, tilt, ranges in zip(log.scan_t, log.scan_tilt, log.scan_ranges, strict=True):
            put("/joint_states", "sensor_msgs/msg/JointState", t,
                sensors.joint_state(t, ("lidar_tilt_joint",), (tilt,)))  # fmt: skip
            scan = sensors.laser_scan(t, ranges, log.lidar_angles, "lidar_link", lidar_hz)
            put("/lidar/scan", "sensor_msgs/msg/LaserScan", t, scan)


def _odometry(t, frame, x, y, h, v, omega):
    zero = [0.0] * 36
    pose = M.idl("geometry_msgs/msg/PoseWithCovariance")(pose=M.pose(x, y, h), covariance=zero)
    twist = M.idl("geometry_msgs/msg/TwistWithCovariance")(twist=M.twist(v, omega), covariance=zero)
    return M.idl("nav_msgs/msg/Odometry")(
        header=M.header(t, frame), child_frame_id="base_link", pose=pose, twist=twist
    )


def _mission(contents, put, factory) -> None:
    from rascal_nav.recording import EPOCH_NS

    decoders = {}
    for schema, channel, message in contents.messages:
        t = (message.log_time - EPOCH_NS) * 1e-9
        topic = channel.topic
        if topic == "/cmd_vel":
            d = json.loads(message.data)
            put("/cmd_vel", "geometry_msgs/msg/Twist", t, M.twist(d["v"], d["omega"]))
            continue
        if channel.message_encoding != "protobuf":
            continue
        if channel.id not in decoders:
            decoders[channel.id] = factory.decoder_for("protobuf", schema)
        m = decoders[channel.id](message.data)
        if topic == "/estimate/pose":
            p, q = m.pose.position, m.pose.orientation
            yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
            put(
                topic, "nav_msgs/msg/Odometry", t, _odometry(t, m.frame_id, p.x, p.y, yaw, 0.0, 0.0)
            )
        elif topic in ("/tf", "/tf_static"):
            transforms = [
                M.idl("geometry_msgs/msg/TransformStamped")(
                    header=M.header(t, tr.parent_frame_id), child_frame_id=tr.child_frame_id,
                    transform=M.idl("geometry_msgs/msg/Transform")(
                        translation=M.vector3(tr.translation.x, tr.translation.y, tr.translation.z),
                        rotation=M.idl("geometry_msgs/msg/Quaternion")(
                            x=tr.rotation.x, y=tr.rotation.y, z=tr.rotation.z, w=tr.rotation.w),
                    ),
                )
                for tr in m.transforms
            ]  # fmt: skip
            put(
                topic,
                "tf2_msgs/msg/TFMessage",
                t,
                M.idl("tf2_msgs/msg/TFMessage")(transforms=transforms),
            )
        elif topic == "/map/costmap":
            cells = np.frombuffer(m.data, np.uint8).reshape(-1, m.column_count)
            origin = (m.pose.position.x, m.pose.position.y)
            put(topic, "nav_msgs/msg/OccupancyGrid", t,
                M.occupancy_grid(t, m.frame_id, cells, m.cell_size.x, origin))  # fmt: skip
        elif topic == "/plan/path":
            xy = [(p.position.x, p.position.y) for p in m.poses]
            put(topic, "nav_msgs/msg/Path", t, M.path(t, m.frame_id, xy))
        elif topic == "/camera/image":
            image = M.idl("sensor_msgs/msg/CompressedImage")(
                header=M.header(t, m.frame_id), format=m.format, data=bytes(m.data)
            )
            put(topic, "sensor_msgs/msg/CompressedImage", t, image)


def read_encoder_bag(path: str | Path):
    """A bag `export` wrote, back into a rascal Log (imu, wheels, gps rows, the datum and
    the rover's keys): `rascal localize` then runs the simulator log's pipeline on it.
    None when the bag has no /rascal/robot (another robot's bag: its odometry path)."""
    from rosbags.highlevel import AnyReader

    from rascal_nav.logs import Log
    from rascal_nav.recording import EPOCH_NS

    path = Path(path)
    with AnyReader([path]) as reader:
        robot_c = [c for c in reader.connections if c.topic == "/rascal/robot"]
        if not robot_c:
            return None
        wanted = {"/rascal/robot", "/imu", "/imu/mag", "/gps", "/gps/velocity", "/joint_states"}
        conns = [c for c in reader.connections if c.topic in wanted]
        raw = {}
        for c, _t, data in reader.messages(connections=conns):
            raw.setdefault(c.topic, []).append(M.idl(c.msgtype).deserialize(bytes(data)))
    robot = json.loads(raw["/rascal/robot"][0].data)
    sc = robot["scenario"]
    tpr = int(sc.get("encoders.ticks_per_rev", 4096))
    mags = {M.stamp_ns(m.header.stamp): m.magnetic_field for m in raw.get("/imu/mag", [])}
    imu = []
    for m in raw.get("/imu", []):
        f = mags.get(M.stamp_ns(m.header.stamp))
        mag = (f.x * 1e6, f.y * 1e6, f.z * 1e6) if f is not None else (math.nan,) * 3
        w, a = m.angular_velocity, m.linear_acceleration
        imu.append((M.seconds(m.header.stamp), w.x, w.y, w.z, a.x, a.y, a.z, *mag))
    velocities = {M.stamp_ns(v.header.stamp): v for v in raw.get("/gps/velocity", [])}
    gps = [
        sensors.gps_row(f, velocities.get(M.stamp_ns(f.header.stamp))) for f in raw.get("/gps", [])
    ]
    wheels = []
    for m in raw.get("/joint_states", []):
        position = dict(zip(m.name, m.position, strict=False))
        if "left_wheel_joint" in position:
            k = tpr / sensors.TAU
            wheels.append((M.seconds(m.header.stamp), round(position["left_wheel_joint"] * k),
                           round(position["right_wheel_joint"] * k)))  # fmt: skip
    field = None
    if all(
        k in sc for k in ("imu.mag_field_ut", "imu.mag_inclination_deg", "imu.mag_declination_deg")
    ):
        field = tuple(float(sc[k]) for k in ("imu.mag_field_ut", "imu.mag_inclination_deg",
                                             "imu.mag_declination_deg"))  # fmt: skip
    return Log(
        path=path,
        epoch_s=EPOCH_NS * 1e-9,  # its headers carry mission time; the bag clock starts here
        imu=np.array(imu, float).reshape(-1, 10),
        wheels=np.array(wheels, float).reshape(-1, 3),
        gps=np.array(gps, float).reshape(-1, 10),
        truth=None,
        datum=tuple(robot["datum"]),
        ticks_per_rev=tpr,
        wheel_radius_m=float(sc.get("rover.wheel_radius_m", 0.15)),
        track_m=float(sc.get("rover.track_m", 0.55)),
        magnetic_field=field,
    )
