"""Peer implementations configured like ours, for cross-checks and benchmarks.

`filterpy_pose_ukf` builds filterpy's UnscentedKalmanFilter with the models, noises and
sigma points of rascal_nav's pose UKF (rascal-estimation/src/pose.rs): the same
weighted means (offsets from the first sigma point) and angle residuals. filterpy is a
test/bench dependency, imported only when used.
"""

from __future__ import annotations

import math

import numpy as np

from rascal_nav.rotations import rotation_matrix


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def residual(a, b):
    # States [x, y, heading, bias] and measurements [e, n(, heading)]: index 2 is an angle.
    d = np.asarray(a, float) - np.asarray(b, float)
    if len(d) >= 3:
        d[2] = wrap(d[2])
    return d


def mean(sigmas, weights):
    ref = sigmas[0]
    x = ref + sum(w * residual(s, ref) for s, w in zip(sigmas, weights, strict=True))
    if len(x) >= 3:
        x[2] = wrap(x[2])
    return x


rotation = rotation_matrix


class FilterpyPoseUkf:
    """The pose UKF in filterpy: state [x, y, heading, gyro bias]; yaw-rate and encoder
    predictions, GPS updates."""

    def __init__(
        self,
        x0,
        p0,
        *,
        alpha=1e-3,
        beta=2.0,
        kappa=0.0,
        track=0.55,
        gyro_noise=0.01,
        encoder_noise=0.05,
        encoder_floor=0.001,
        heading_sigma=0.05,
        gyro_bias_walk=1e-4,
        gps_noise_scale=1.0,
    ):
        from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

        self.points = MerweScaledSigmaPoints(4, alpha, beta, kappa, subtract=residual)
        self.f = UnscentedKalmanFilter(
            dim_x=4,
            dim_z=2,
            dt=1.0,
            hx=lambda s: s[:2],
            fx=lambda s, dt: s,
            points=self.points,
            x_mean_fn=mean,
            z_mean_fn=mean,
            residual_x=residual,
            residual_z=residual,
        )
        self.f.x, self.f.P = np.array(x0, float), np.array(p0, float)
        self.track, self.gyro, self.enc, self.floor = (
            track,
            gyro_noise,
            encoder_noise,
            encoder_floor,
        )
        self.heading_sigma, self.bias_walk = heading_sigma, gyro_bias_walk
        self.gps_scale = gps_noise_scale

    @classmethod
    def like_rascal(cls, x0, p0, **overrides):
        """Configured with rascal_nav's pose UKF defaults (PoseUkf.params())."""
        from rascal_nav.localization import PoseUkf

        names = {
            "track_m": "track",
            "encoder_floor_m": "encoder_floor",
            "gps_heading_sigma_rad": "heading_sigma",
        }
        kwargs = {"alpha", "beta", "kappa", "track", "gyro_noise", "encoder_noise"}
        kwargs |= {"encoder_floor", "heading_sigma", "gyro_bias_walk", "gps_noise_scale"}
        config = {names.get(p[0], p[0]): float(p[3]) for p in PoseUkf.params()}
        config = {k: v for k, v in config.items() if k in kwargs}
        return cls(x0, p0, **(config | overrides))

    def predict_yaw_rate(self, rate, dt):
        self.f.Q = np.diag([0.0, 0.0, self.gyro**2 * dt, self.bias_walk**2 * dt])
        self.f.predict(
            fx=lambda s, dt_: np.array([s[0], s[1], wrap(s[2] + (rate - s[3]) * dt), s[3]])
        )

    def predict_encoders(self, left, right, roll, pitch):
        d, turn = (left + right) / 2, (right - left) / self.track
        chord = 2 * d / turn * math.sin(turn / 2) if abs(turn) > 1e-9 else d
        body = np.array([chord * math.cos(turn / 2), chord * math.sin(turn / 2), 0.0])
        var = max(self.enc**2 * abs(d), self.floor**2)
        self.f.Q = np.diag([var, var, 0.0, 0.0])

        def fx(s, dt_):
            dw = rotation(roll, pitch, s[2]) @ body
            return np.array([s[0] + dw[0], s[1] + dw[1], s[2], s[3]])

        self.f.predict(fx=fx)

    def update_gps(self, e, n, sigma, heading=None, speed=0.0):
        f = self.f
        f.sigmas_f = self.points.sigma_points(f.x, f.P)  # drawn afresh, as the Rust UKF does
        sigma = sigma * self.gps_scale
        if heading is None:
            f.update(np.array([e, n]), R=np.diag([sigma**2] * 2), hx=lambda s: s[:2])
        else:
            sh = self.heading_sigma / speed
            f.update(
                np.array([e, n, heading]),
                R=np.diag([sigma**2, sigma**2, sh**2]),
                hx=lambda s: s[:3],
            )

    @property
    def x(self):
        return self.f.x

    @property
    def covariance(self):
        return self.f.P
