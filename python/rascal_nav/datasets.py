"""Readers for reference data sets (they live in ../shared/data, never in the project)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile

GRAVITY = 9.80665


def load_upenn_attitude(imu_path: str | Path, vicon_path: str | Path) -> dict:
    """The UPenn ESE 650 IMU set: raw 10-bit ADC counts and Vicon rotations.

    Calibration (the set ships raw counts): 3.3 V over 1023 counts; accelerometer
    330 mV/g (ratiometric ADXL335 class), gyro 3.33 mV/(deg/s). Biases from the first
    second, when the board is still and level (the z accelerometer then reads 1 g).
    Channel order and signs, checked against the Vicon rotations: rows are
    (ax, ay, az, wz, wx, wy), and ax, ay are mirrored.

    Returns t [s] (from the first IMU sample), gyro and accel (N, 3) in the body frame
    [rad/s, m/s^2], and vicon_t [s] (same clock) with vicon_R (M, 3, 3) body to world.
    """
    from scipy.io import loadmat

    try:
        imu, vicon = loadmat(str(imu_path)), loadmat(str(vicon_path))
    except (OSError, ValueError) as e:
        raise BadFile(f"{imu_path} / {vicon_path}: not readable .mat files: {e}") from None
    vals = imu["vals"].astype(float)
    ts = imu["ts"].ravel()
    still = (ts - ts[0]) < 1.0
    counts_to_volts = 3.3 / 1023
    accel_scale = counts_to_volts / 0.330 * GRAVITY  # m/s^2 per count
    gyro_scale = counts_to_volts / 0.00333 * np.pi / 180  # rad/s per count
    rest = vals[:, still].mean(axis=1)
    accel_bias = rest[:3] - np.array([0.0, 0.0, GRAVITY / accel_scale])
    accel = (vals[:3] - accel_bias[:, None]).T * accel_scale * np.array([-1.0, -1.0, 1.0])
    gyro_counts = vals[3:] - rest[3:, None]
    gyro = np.stack([gyro_counts[1], gyro_counts[2], gyro_counts[0]], axis=1) * gyro_scale
    return {
        "t": ts - ts[0],
        "gyro": gyro,
        "accel": accel,
        "vicon_t": vicon["ts"].ravel() - ts[0],
        "vicon_R": np.transpose(vicon["rots"], (2, 0, 1)),
    }
