"""Localization: the paper's pose UKF over [x, y, heading] (Rust core).

>>> from rascal_nav.localization import PoseUkf
>>> f = PoseUkf(x=0.0, y=0.0, heading=0.0)
>>> f.predict_encoders(0.5, 0.5, 0.0, 0.0)
>>> f.update_gps(0.6, 0.0, 1.0)[0]
'fused'
"""

from __future__ import annotations

import math

from rascal_nav import _core


class PoseUkf:
    """IMU yaw rate drives the heading, wheel travel (rotated by roll and pitch) drives
    x and y, GPS position and (when moving straight) course correct all three."""

    def __init__(self, *, x: float = 0.0, y: float = 0.0, heading: float = 0.0, **config):
        self._core = _core.PoseUkf(config, x, y, heading)

    @staticmethod
    def params() -> list[tuple]:
        return _core.PoseUkf.params()

    def predict_yaw_rate(self, yaw_rate: float, dt: float) -> None:
        self._core.predict_yaw_rate(yaw_rate, dt)

    def predict_encoders(self, left: float, right: float, roll: float, pitch: float) -> None:
        self._core.predict_encoders(left, right, roll, pitch)

    def update_gps(self, east, north, sigma, heading=None, speed=0.0, yaw_rate=0.0):
        """Returns (outcome, NIS); outcome is fused, fused+heading, gated or reset."""
        return self._core.update_gps(east, north, sigma, heading, speed, yaw_rate)

    @property
    def x(self):
        return self._core.x

    @property
    def covariance(self):
        return self._core.covariance

    @property
    def counters(self) -> dict:
        return self._core.counters


class AttitudeUkf:
    """Quaternion attitude UKF after Kraft (2003): gyro drives it, the accelerometer's
    gravity corrects roll and pitch; the gyro bias is estimated."""

    def __init__(self, first_accel, **config):
        self._core = _core.AttitudeUkf(config, [float(v) for v in first_accel])

    def run(self, t, gyro, accel):
        """(N, 4): roll, pitch, yaw [rad], yaw rate [rad/s] after each IMU sample."""
        import numpy as np

        return self._core.run(
            np.ascontiguousarray(t, float),
            np.ascontiguousarray(gyro, float),
            np.ascontiguousarray(accel, float),
        )

    @property
    def bias(self):
        return self._core.bias


def magnetic_field_enu(strength_ut: float, inclination_deg: float, declination_deg: float):
    """The Earth's field in ENU [uT] from its strength, dip (down positive) and declination
    (east of true north positive), as a world magnetic model gives them."""
    dip, dec = math.radians(inclination_deg), math.radians(declination_deg)
    horizontal = strength_ut * math.cos(dip)
    return (
        horizontal * math.sin(dec),
        horizontal * math.cos(dec),
        -strength_ut * math.sin(dip),
    )


def localize_batch(
    batch: dict,
    world: dict,
    wheel_radius: float,
    *,
    attitude=None,
    pose=None,
    magnetic_field=None,
    heading_sigma: float = 0.05,
    heading_interval: float = 1.0,
    initial_heading: str = "calibrate",
    zero_rate_updates: bool = True,
    filter: str = "ukf",
    upf: dict | None = None,
) -> dict:
    """Algorithm 1 over a recorded batch (the `rascal_nav.sim` layout): the attitude UKF
    feeds roll, pitch and yaw rate to the pose UKF, which takes encoder travel and GPS.
    With `magnetic_field` (ENU [uT], see `magnetic_field_enu`) the IMU's magnetometer is
    fused too and the attitude's yaw becomes a heading measurement (`heading_sigma` [rad],
    at most every `heading_interval` [s]). Returns estimates (N, 6: t, x, y, heading, roll,
    pitch) at the encoder rate, their covariance, the GPS NIS values and counters.
    `initial_heading`: "calibrate" (the paper's straight drive, averaging GPS courses) or
    "zero" (start at the first good fix with heading 0 and let GPS pull it in).
    `zero_rate_updates`: the heading holds and the gyro bias is read while the rover
    stands (rascal_estimation::standstill). `filter`: "ukf" (the paper's pose UKF) or
    "upf" (its unscented particle filter: no calibration drive, the heading unknown at the
    first good fix; `upf` sets its keys, `upf_params()` lists them)."""
    aiding = None
    if magnetic_field is not None:
        aiding = (*(float(v) for v in magnetic_field), heading_sigma, heading_interval)
    return _core.localize(
        batch["imu"],
        batch["wheels"],
        batch["gps"],
        world["datum"],
        float(wheel_radius),
        int(batch["ticks_per_rev"]),
        attitude or {},
        pose or {},
        magnetometer=aiding,
        initial_heading=initial_heading,
        zero_rate_updates=zero_rate_updates,
        filter=filter,
        upf=upf,
    )


def upf_params() -> list[tuple]:
    """The particle filter's parameters: (key, unit, meaning, default, min, max)."""
    return _core.upf_params()


def odometry_settings(fuse, heading_sigma=None, heading_interval=None, odom_yaw_noise=0.05,
                      gps_noise_scale=None) -> dict:  # fmt: skip
    """How the odometry pipeline weighs a robot's sensors (`rascal localize` on a bag and
    `rascal drive` with `/odom` alike). With GPS as the absolute reference, the IMU's
    yaw (whose error wanders with nearby steel) is fused at 1 Hz and 0.1 rad, not at
    every sample and 0.01 rad."""
    gps = "gps" in fuse
    return {
        "heading_sigma": heading_sigma or (0.1 if gps else 0.01),
        "heading_interval": heading_interval or (1.0 if gps else 0.0),
        "pose": {"gyro_noise": odom_yaw_noise, "gps_noise_scale": gps_noise_scale or 1.0},
    }


class OdometryFusion:
    """The pose filter on a robot's own odometry (nav_msgs/Odometry) behind the
    navigator's localizer interface: `_core.OdometryLocalizer` fed from sensor frames
    (`frame.odometry` twist, the IMU's yaw rate about base_link, `frame.imu_yaw` headings,
    GPS fixes in ENU of `datum`). Roll and pitch are not estimated (zero)."""

    def __init__(self, fuse, datum, imu_mount_ypr=(0.0, 0.0, 0.0), **settings):
        s = odometry_settings(fuse, **settings)
        self.fuse, self.datum, self.mount = tuple(fuse), tuple(datum), tuple(imu_mount_ypr)
        self._core = _core.OdometryLocalizer(
            "gps" in fuse, "imu" in fuse, "imu-yaw" in fuse, s["heading_sigma"], pose=s["pose"],
            heading_interval=s["heading_interval"],
        )  # fmt: skip

    def feed_frame(self, frame):
        import numpy as np

        from rascal_nav.geodesy import enu_from_geodetic
        from rascal_nav.rotations import base_yaw_rate

        none = np.zeros((0, 4))
        rates = none[:, :2]
        if "imu" in self.fuse and len(frame.imu):
            rates = np.column_stack([frame.imu[:, 0], base_yaw_rate(frame.imu[:, 1:4], self.mount)])
        headings = frame.imu_yaw if "imu-yaw" in self.fuse else none[:, :2]
        gps = none
        if "gps" in self.fuse and len(frame.gps):
            good = frame.gps[(frame.gps[:, 1] > 0) & np.isfinite(frame.gps[:, 2])]
            if len(good):
                enu = enu_from_geodetic(good[:, 2], good[:, 3], good[:, 4], *self.datum)
                gps = np.column_stack([good[:, 0], enu[:, :2], good[:, 5]])
        return self._core.feed(np.ascontiguousarray(frame.odometry, float).reshape(-1, 3),
                               rates, headings, gps)  # fmt: skip

    @property
    def odometry(self):
        return self._core.odometry

    @property
    def started(self) -> bool:
        return self._core.started

    @property
    def rejected(self) -> dict:
        return self._core.rejected
