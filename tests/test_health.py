"""The navigator's watch on its inputs (rascal_nav.health): every fault of the campaigns
raised as the condition it is, in its window and not before; a clean mission raises
nothing; the rover stands while it cannot see the ground; the wheel repair."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rascal_nav import campaign, mission
from rascal_nav.campaign import faults, spec
from rascal_nav.health import Health, WheelRepair, despeckle, isolated_returns

DURATION = 160.0  # windowed faults from 40 s for 80 s
RAISES = {
    "gps-dropout": "gps.no_fix",
    "gps-multipath": "gps.jumps",
    "gps-degraded": "gps.degraded_fix",
    "lidar-dropout": "lidar.no_scans",
    "lidar-spurious": "lidar.spurious",
    "tilt-stuck": "lidar.tilt_stuck",
    "wheel-slip": "wheels.slip",
    "encoder-dead": "encoders.left_dead",
    "imu-bias-jump": "imu.gyro_bias",
    "camera-blind": "camera.blind",
}


@pytest.fixture(scope="module")
def under_faults(tmp_path_factory):
    c = spec.Campaign(
        scenarios=["rockyard"], seeds=[3], duration_s=DURATION, faults=["none", *RAISES]
    )
    results = campaign.run_campaign(c, tmp_path_factory.mktemp("faults"), jobs=2, progress=False)
    return {r["fault"]: r for r in results}


def test_every_fault_is_watched_for():
    assert set(RAISES) == set(faults.FAULTS) - {"none"}


def test_a_clean_mission_raises_nothing(under_faults):
    assert under_faults["none"]["degraded"] == []


@pytest.mark.parametrize("fault", sorted(RAISES))
def test_each_fault_is_reported_as_what_degraded(under_faults, fault):
    r = under_faults[fault]
    assert r["status"] == "done"
    raised = [d for d in r["degraded"] if d["condition"] == RAISES[fault]]
    assert raised, r["degraded"]
    keys = faults.fault_keys(fault, DURATION)
    start = next((v for k, v in keys.items() if k.endswith(("_from_s", "_at_s"))), 0.0)
    assert raised[0]["from_s"] >= start, raised
    # Nothing raised that the fault does not explain (slip and a dead encoder both
    # read as the wheels disagreeing with the gyro and GPS; a dropout as a lost fix).
    explained = {RAISES[fault], "gps.no_fix", "wheels.slip", "encoders.left_dead", "gps.jumps"}
    assert {d["condition"] for d in r["degraded"]} <= explained, r["degraded"]
    # And under it, no contact and no tip-over.
    assert r["audit"]["contacts"] == 0 and r["audit"]["tip_overs"] == 0, fault


def test_the_rover_stands_while_its_tilt_servo_is_stuck():
    duration = 120.0
    keys = faults.fault_keys("tilt-stuck", duration)  # from 30 s for 60 s
    config = mission.mission_config("rockyard", keys)
    r = mission.run("rockyard", 2, duration, config=config)
    (stuck,) = [d for d in r.summary["degraded"] if d["condition"] == "lidar.tilt_stuck"]
    assert 30.0 <= stuck["from_s"] < 33.0 and 90.0 <= stuck["to_s"] < 93.0
    t, x, y = r.trajectory[:, 0], r.trajectory[:, 1], r.trajectory[:, 2]
    held = (t > stuck["from_s"] + 1.0) & (t < stuck["to_s"])
    moved = np.hypot(np.diff(x[held]), np.diff(y[held])).sum()
    assert moved < 0.3  # braking from its speed, then standing
    after = t > stuck["to_s"] + 5.0
    assert np.hypot(np.diff(x[after]), np.diff(y[after])).sum() > 1.0  # and goes on after


def test_speckle_is_what_stands_in_front_of_both_neighbours():
    scan = np.array([[5.0, 5.01, 1.2, 5.02, 5.0, np.inf, 3.0, np.inf, 8.0, 8.05, 8.1]])
    alone = isolated_returns(scan)
    assert alone.tolist() == [[False, False, True, False, False, False, True, False,
                               False, False, False]]  # fmt: skip
    cleaned = despeckle(scan)
    assert math.isinf(cleaned[0, 2]) and math.isinf(cleaned[0, 6]) and cleaned[0, 8] == 8.0
    # A rock two rays wide stays.
    rock = np.array([[6.0, 6.0, 2.0, 2.01, 6.0, 6.0]])
    assert not isolated_returns(rock).any()


def test_a_dead_encoder_is_rebuilt_from_the_other_wheel_and_the_gyro():
    k = 2 * math.pi * 0.15 / 4096  # metres per tick
    track = 0.55
    repair = WheelRepair(track, k)

    class Dead:
        active = ["encoders.left_dead"]
        slip = None

    t = np.arange(0.0, 2.0, 0.025)
    v, omega = 0.4, 0.2  # a gentle left turn
    right = np.floor((v + omega * track / 2) * t / k)
    wheels = np.column_stack([t, np.zeros_like(t), right])
    imu_t = np.arange(0.0, 2.0, 0.01)
    imu = np.zeros((len(imu_t), 10))
    imu[:, 0], imu[:, 3] = imu_t, omega
    fixed = repair(wheels, imu, Dead())
    left_true = (v - omega * track / 2) * t[-1] / k
    assert fixed[-1, 1] == pytest.approx(left_true, rel=0.02)
    np.testing.assert_array_equal(fixed[:, 2], right)  # the live wheel untouched
    # Healthy wheels pass through as they came.
    clean = WheelRepair(track, k)

    class Fine:
        active = []
        slip = None

    assert clean(wheels, imu, Fine()) is wheels
    # Alive again after the repair: the real counts carry on from the rebuilt one (the
    # first real step taken as it came), moved by the offset the repair left.
    later = wheels[-1, 0] + 0.025 * np.arange(1, 5)
    back = np.column_stack([later, 10.0 * np.arange(1, 5), right[-1] + 10 * np.arange(1, 5)])
    again = repair(back, imu[:0], Fine())
    assert repair.offset[0] == pytest.approx(fixed[-1, 1], abs=0.5)  # the dead count was 0
    np.testing.assert_array_equal(again[:, 1], np.round(back[:, 1] + repair.offset[0]))
    np.testing.assert_array_equal(again[:, 2], back[:, 2])


def test_health_needs_no_wheels_or_lidar_it_was_never_given():
    from rascal_nav.robot import SensorFrame

    class Robot:
        wheel_odometry = True

    h = Health(Robot(), track_m=0.55, metres_per_tick=1e-4)
    empty = np.zeros((0, 3))
    for k in range(50):
        imu = np.array([[k * 0.1, 0, 0, 0, 0, 0, 9.8, np.nan, np.nan, np.nan]])
        h.feed(SensorFrame(k * 0.1, imu, empty, np.zeros((0, 10)), np.zeros(0), np.zeros(0),
                           np.zeros((0, 1081))), None)  # fmt: skip
    assert h.active == [] and h.holding == []


def _tilts_fed(tilt_at, hold_at=None, hold=None, seconds=12.0):
    """A Health fed only a LIDAR's tilts (40 Hz, `tilt_at(t)` [rad]), told at `hold_at`
    that the servo holds `hold`; its tilt-stuck condition's log."""
    from rascal_nav.robot import SensorFrame

    class Robot:
        wheel_odometry = True

    h = Health(Robot(), track_m=0.55, metres_per_tick=1e-4)
    told = False
    for k in range(int(seconds * 10)):
        t = k * 0.1
        if hold_at is not None and t >= hold_at and not told:
            h.hold_tilt(t, hold)
            told = True
        ts = t + 0.025 * np.arange(4)
        tilts = np.array([tilt_at(s) for s in ts])
        h.feed(SensorFrame(t + 0.1, np.zeros((0, 10)), np.zeros((0, 3)), np.zeros((0, 10)),
                           ts, tilts, np.ones((4, 10))), None)  # fmt: skip
    return [e for e in h.log if e["condition"] == "lidar.tilt_stuck"]


def test_a_tilt_held_where_it_was_told_is_not_stuck_and_one_that_never_gets_there_is():
    """The look-ahead holds the servo (Navigator._look_ahead): a held tilt stands still,
    which the sweep's watch would call stuck; held, the servo is judged by whether it
    gets to the tilt it was told (within a pass of its sweep)."""
    span, rate = math.radians(45.0), math.radians(30.0)

    def sweep(t):  # -10 to 35 degrees at 30 degrees a second
        phase = (t * rate) % (2 * span)
        return math.radians(-10.0) + (phase if phase < span else 2 * span - phase)

    hold = math.radians(9.0)

    # Told at 4 s to hold 9 degrees: it turns there at its rate and stays.
    def obeys(t):
        if t < 4.0:
            return sweep(t)
        return hold + max(sweep(4.0) - hold - rate * (t - 4.0), 0.0)

    assert _tilts_fed(sweep) == []
    assert _tilts_fed(obeys, hold_at=4.0, hold=hold) == []
    # Stuck at 4 s where it was (20 degrees), told to hold 9: raised.
    stuck = _tilts_fed(lambda t: sweep(min(t, 4.0)), hold_at=4.0, hold=hold)
    assert stuck and stuck[0]["raised"] and 4.0 < stuck[0]["t"] < 10.0, stuck
    # Not told, the same standing tilt is stuck too.
    assert _tilts_fed(lambda t: sweep(min(t, 4.0)))[0]["raised"]
