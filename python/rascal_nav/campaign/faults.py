"""Faults a campaign injects, as axes: each a named set of simulator keys (`gps.*`,
`lidar.*`, ...; every one off by default, see `rascal config`). A fault that lasts a
while starts a quarter into the mission and lasts half of it, so that the mission
shows the navigator before, during and after it; the Poisson ones (dropouts,
multipath) run the whole mission.

    >>> from rascal_nav.campaign.faults import fault_keys
    >>> fault_keys("gps-degraded", 600.0)["gps.degraded_from_s"]
    150.0
"""

from __future__ import annotations

from rascal_nav.errors import InvalidConfig


def _window(prefix: str, duration_s: float) -> dict:
    return {f"{prefix}_from_s": 0.25 * duration_s, f"{prefix}_for_s": 0.5 * duration_s}


#: name -> (what it does, keys for a mission of duration_s).
FAULTS = {
    "none": ("no fault", lambda d: {}),
    "gps-dropout": (
        "GPS lost for 20 s, once a minute on average",
        lambda d: {"gps.dropout_per_min": 1.0, "gps.dropout_s": 20.0},
    ),
    "gps-multipath": (
        "GPS jumps 5 m for 5 s, twice a minute on average",
        lambda d: {"gps.multipath_per_min": 2.0, "gps.multipath_m": 5.0, "gps.multipath_s": 5.0},
    ),
    "gps-degraded": (
        "a degraded fix (5 m accuracy) for half the mission",
        lambda d: _window("gps.degraded", d) | {"gps.degraded_sigma_m": 5.0},
    ),
    "lidar-dropout": (
        "no LIDAR scans for 3 s, twice a minute on average",
        lambda d: {"lidar.dropout_per_min": 2.0, "lidar.dropout_s": 3.0},
    ),
    "lidar-spurious": (
        "1% of the LIDAR's rays return a spurious range within 5 m",
        lambda d: {"lidar.spurious_fraction": 0.01, "lidar.spurious_max_m": 5.0},
    ),
    "tilt-stuck": (
        "the LIDAR's tilt servo stuck for half the mission",
        lambda d: _window("lidar.tilt_stuck", d),
    ),
    "wheel-slip": (
        "30% extra wheel slip for half the mission",
        lambda d: _window("rover.slip", d) | {"rover.slip_extra": 0.3},
    ),
    "encoder-dead": (
        "the left wheel's encoder dead for half the mission",
        lambda d: _window("encoders.left_dead", d),
    ),
    "imu-bias-jump": (
        "the gyro's bias jumps by 0.01 rad/s (0.57 deg/s) on every axis a quarter in",
        lambda d: {"imu.gyro_bias_jump_radps": 0.01, "imu.gyro_bias_jump_at_s": 0.25 * d},
    ),
    "camera-blind": (
        "the camera blinded (a white frame) for half the mission",
        lambda d: _window("camera.blind", d),
    ),
}


def fault_keys(name: str, duration_s: float, custom: dict | None = None) -> dict:
    """The simulator keys of fault `name` (built in, or one of `custom`: name -> keys)."""
    if custom and name in custom:
        return dict(custom[name])
    if name not in FAULTS:
        known = ", ".join([*FAULTS, *(custom or {})])
        raise InvalidConfig(f"fault {name!r}: not one of {known}")
    return FAULTS[name][1](float(duration_s))
