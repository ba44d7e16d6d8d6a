"""Roll-pitch-yaw (ZYX, REP-103) <-> unit quaternion (x, y, z, w), as rascal-core does;
2D rigid transforms between frames."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def rpy_from_quaternion(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def rotation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Body -> world rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    sy, cy = math.sin(yaw), math.cos(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def base_yaw(quaternions, mount_ypr=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The heading of base_link from an IMU's orientations (N, 4: x, y, z, w) and its
    mount (the base_link -> imu_link rotation yaw, pitch, roll [rad], as a static
    transform gives it): `R_base = R_imu * R_mount^T`."""
    from scipy.spatial.transform import Rotation

    mount_inv = Rotation.from_euler("ZYX", mount_ypr).inv()
    base = Rotation.from_quat(np.asarray(quaternions, float).reshape(-1, 4)) * mount_inv
    return base.as_euler("ZYX")[:, 0]


def base_yaw_rate(gyros, mount_ypr=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The yaw rate of base_link from an IMU's rates (N, 3) and its mount: the z of
    `R_mount * gyro`."""
    from scipy.spatial.transform import Rotation

    mount = Rotation.from_euler("ZYX", mount_ypr)
    return mount.apply(np.asarray(gyros, float).reshape(-1, 3))[:, 2]


@dataclass(frozen=True)
class Rigid2:
    """A 2D rigid transform: where one frame's origin and x axis are in another."""

    x: float
    y: float
    heading: float

    @classmethod
    def between(cls, pose_to, pose_from) -> Rigid2:
        """The transform that takes `pose_from` (x, y, heading) to `pose_to`: one body's
        pose in two frames, so that it carries anything else between them too."""
        h = math.atan2(math.sin(pose_to[2] - pose_from[2]), math.cos(pose_to[2] - pose_from[2]))
        c, s = math.cos(h), math.sin(h)
        return cls(pose_to[0] - (c * pose_from[0] - s * pose_from[1]),
                   pose_to[1] - (s * pose_from[0] + c * pose_from[1]), h)  # fmt: skip

    def local(self, x, y):
        """A point (or arrays of them) in this frame's own axes: forward and left of it."""
        c, s = math.cos(self.heading), math.sin(self.heading)
        dx, dy = x - self.x, y - self.y
        return c * dx + s * dy, -s * dx + c * dy

    def point(self, x, y):
        """A point (or arrays of them) carried by the transform."""
        c, s = math.cos(self.heading), math.sin(self.heading)
        return self.x + c * x - s * y, self.y + s * x + c * y

    def pose(self, pose) -> tuple[float, float, float]:
        """A pose (x, y, heading) carried by the transform, its heading wrapped."""
        h = self.heading + pose[2]
        return (*self.point(pose[0], pose[1]), math.atan2(math.sin(h), math.cos(h)))
