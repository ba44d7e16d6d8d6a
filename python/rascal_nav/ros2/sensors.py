"""The sensor streams of rascal-core's layout (rascal_nav.robot.SensorFrame) as ROS 2
messages and back: what `rascal sim --serve ros2` publishes and `rascal drive` reads.

Conventions (REP-103/105/145, and the drivers that publish them):
- sensor_msgs/Imu: orientation unknown (orientation_covariance[0] = -1) unless the
  driver fuses one; rates in rad/s, specific force in m/s^2, body frame.
- sensor_msgs/MagneticField in tesla (the layout's microtesla x 1e-6).
- sensor_msgs/NavSatFix: status -1 no fix, >= 0 a fix; the covariance's diagonal is
  (h_acc^2, h_acc^2, v_acc^2). Course and speed come from a velocity topic
  (geometry_msgs/TwistWithCovarianceStamped, ENU, as ublox_gps's fix_velocity).
- sensor_msgs/JointState: the wheels' positions in rad are the encoders
  (ticks = position / 2 pi x ticks per revolution), the tilt joint's is the platform's
  tilt [rad] (positive nose down).
- sensor_msgs/LaserScan: +inf where nothing returned.
"""

from __future__ import annotations

import math

import numpy as np

from rascal_nav.ros2 import messages as M

TAU = 2 * math.pi
#: A fix's horizontal sigma when its covariance is unknown [m] (the paper's 1-1.5 m).
UNKNOWN_SIGMA_M = 1.5


def imu(t, gyro, accel, frame, gyro_var=0.0, accel_var=0.0):
    unknown = [-1.0] + [0.0] * 8
    return M.idl("sensor_msgs/msg/Imu")(
        header=M.header(t, frame),
        orientation=M.idl("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=unknown,
        angular_velocity=M.vector3(*gyro),
        angular_velocity_covariance=_diag3(gyro_var),
        linear_acceleration=M.vector3(*accel),
        linear_acceleration_covariance=_diag3(accel_var),
    )


def magnetic_field(t, mag_ut, frame):
    return M.idl("sensor_msgs/msg/MagneticField")(
        header=M.header(t, frame),
        magnetic_field=M.vector3(*(1e-6 * float(v) for v in mag_ut)),
        magnetic_field_covariance=[0.0] * 9,
    )


def nav_sat_fix(row, frame):
    """A layout GPS row (t, status, lat, lon, alt, h_acc, v_acc, speed, course, sats)."""
    t, status, lat, lon, alt, h_acc, v_acc = (float(v) for v in row[:7])
    fix = status > 0 and math.isfinite(lat)
    known = math.isfinite(h_acc) and math.isfinite(v_acc)
    cov = [h_acc**2, 0, 0, 0, h_acc**2, 0, 0, 0, v_acc**2] if known else [0.0] * 9
    return M.idl("sensor_msgs/msg/NavSatFix")(
        header=M.header(t, frame),
        status=M.idl("sensor_msgs/msg/NavSatStatus")(status=0 if fix else -1, service=1),
        latitude=lat,
        longitude=lon,
        altitude=alt,
        position_covariance=[float(c) for c in cov],
        position_covariance_type=2 if known else 0,
    )


def fix_velocity(row, frame):
    """Ground speed and course (clockwise from north) as an ENU velocity."""
    t, speed, course = float(row[0]), float(row[7]), math.radians(float(row[8]))
    twist = M.idl("geometry_msgs/msg/Twist")(
        linear=M.vector3(speed * math.sin(course), speed * math.cos(course), 0.0),
        angular=M.vector3(),
    )
    return M.idl("geometry_msgs/msg/TwistWithCovarianceStamped")(
        header=M.header(t, frame),
        twist=M.idl("geometry_msgs/msg/TwistWithCovariance")(twist=twist, covariance=[0.0] * 36),
    )


def joint_state(t, names, positions):
    return M.idl("sensor_msgs/msg/JointState")(
        header=M.header(t, ""),
        name=list(names),
        position=[float(p) for p in positions],
        velocity=[],
        effort=[],
    )


def laser_scan(t, ranges, angles, frame, rate_hz):
    angle_min, increment, range_min, range_max = angles
    return M.idl("sensor_msgs/msg/LaserScan")(
        header=M.header(t, frame),
        angle_min=float(angle_min),
        angle_max=float(angle_min + increment * (len(ranges) - 1)),
        angle_increment=float(increment),
        time_increment=0.0,
        scan_time=1.0 / rate_hz,
        range_min=float(range_min),
        range_max=float(range_max),
        ranges=np.asarray(ranges, np.float32).tolist(),
        intensities=[],
    )


def image(t, rgb, frame):
    h, w = rgb.shape[:2]
    return M.idl("sensor_msgs/msg/Image")(
        header=M.header(t, frame),
        height=h,
        width=w,
        encoding="rgb8",
        is_bigendian=0,
        step=3 * w,
        data=np.ascontiguousarray(rgb, np.uint8).tobytes(),
    )


def compressed_image(t, rgb, frame, quality=90):
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb, np.uint8)).save(buf, format="JPEG", quality=quality)
    return M.idl("sensor_msgs/msg/CompressedImage")(
        header=M.header(t, frame), format="rgb8; jpeg compressed bgr8", data=buf.getvalue()
    )


def _diag3(var):
    return [float(var), 0, 0, 0, float(var), 0, 0, 0, float(var)]


# Back into the layout.


def rgb_of(msg) -> np.ndarray | None:
    """An Image (rgb8 / bgr8) or CompressedImage (JPEG, PNG) as H x W x 3 RGB, or None
    when it is neither."""
    if hasattr(msg, "encoding"):
        data = np.frombuffer(bytes(msg.data), np.uint8)
        if msg.encoding not in ("rgb8", "bgr8") or len(data) != msg.step * msg.height:
            return None
        rows = data.reshape(msg.height, msg.step)[:, : 3 * msg.width]
        rgb = rows.reshape(msg.height, msg.width, 3)
        return rgb[:, :, ::-1].copy() if msg.encoding == "bgr8" else rgb.copy()
    import io

    from PIL import Image

    try:
        return np.asarray(Image.open(io.BytesIO(bytes(msg.data))).convert("RGB"))
    except Exception:  # noqa: BLE001 - an image that does not decode is rejected, counted
        return None


def gps_row(fix, velocity) -> tuple:
    """A NavSatFix (and the velocity of the same moment, or None) as a layout row."""
    c = fix.position_covariance
    known = fix.position_covariance_type > 0 and max(c[0], c[4]) > 0
    h_acc = math.sqrt(max(c[0], c[4])) if known else UNKNOWN_SIGMA_M
    v_acc = math.sqrt(c[8]) if known and c[8] > 0 else 1.5 * h_acc
    status = 3.0 if fix.status.status >= 0 else 0.0
    speed = course = math.nan
    if velocity is not None:
        east, north = velocity.twist.twist.linear.x, velocity.twist.twist.linear.y
        speed = math.hypot(east, north)
        course = math.degrees(math.atan2(east, north)) % 360.0
    return (
        M.seconds(fix.header.stamp),
        status,
        fix.latitude,
        fix.longitude,
        fix.altitude,
        h_acc,
        v_acc,
        speed,
        course,
        math.nan,
    )
