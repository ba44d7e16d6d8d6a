import math

import numpy as np
import pytest

from rascal_nav import errors
from rascal_nav.localization import PoseUkf
from rascal_nav.peers import FilterpyPoseUkf, rotation, wrap

# alpha = 0.5: with robot_localization's 1e-3 the centre weight is about -1e6 and both
# implementations lose about 1e-10 per step to cancellation, which no two codes share.
ALPHA, BETA, KAPPA = 0.5, 2.0, 0.0


def test_pose_ukf_equals_filterpy_to_1e_9_on_a_simulated_log():
    rng = np.random.default_rng(3)
    ours = PoseUkf(x=1.0, y=-2.0, heading=3.0, alpha=ALPHA, beta=BETA, kappa=KAPPA)  # near the wrap
    ref = FilterpyPoseUkf(ours.x, ours.covariance, alpha=ALPHA, beta=BETA, kappa=KAPPA)
    truth = np.array([1.0, -2.0, 3.0])
    for k in range(1500):
        rate = 0.3 * math.sin(k / 90)
        ours.predict_yaw_rate(rate, 0.01)
        ref.predict_yaw_rate(rate, 0.01)
        truth[2] = wrap(truth[2] + rate * 0.01)
        if k % 2 == 0:
            d = 0.01 + 0.002 * rng.standard_normal()
            left, right = d - 0.01 * rate, d + 0.01 * rate
            roll, pitch = 0.05 * math.sin(k / 40), 0.08 * math.cos(k / 55)
            ours.predict_encoders(left, right, roll, pitch)
            ref.predict_encoders(left, right, roll, pitch)
            truth[:2] += rotation(roll, pitch, truth[2])[:2] @ np.array([(left + right) / 2, 0, 0])
        if k % 20 == 0:
            e, n = truth[:2] + rng.normal(0, 1.0, 2)
            with_heading = k % 40 == 0
            heading = wrap(truth[2] + rng.normal(0, 0.05)) if with_heading else None
            outcome, _ = ours.update_gps(e, n, 1.0, heading, 1.0 if with_heading else 0.0, 0.0)
            assert outcome == ("fused+heading" if with_heading else "fused")
            ref.update_gps(e, n, 1.0, heading, 1.0)
        diff = ours.x - ref.x
        diff[2] = wrap(diff[2])
        assert np.abs(diff).max() < 1e-9, f"step {k}: {ours.x} vs {ref.x}"
        np.testing.assert_allclose(ours.covariance, ref.covariance, rtol=1e-9, atol=1e-12)


def test_bad_inputs_are_rejected_counted_and_harmless():
    f = PoseUkf()
    before = f.x.copy()
    with pytest.raises(errors.BadMessage, match="yaw rate"):
        f.predict_yaw_rate(float("nan"), 0.01)
    with pytest.raises(errors.BadMessage, match="negative"):
        f.predict_yaw_rate(0.1, -0.01)
    with pytest.raises(errors.BadMessage, match="GPS"):
        f.update_gps(float("inf"), 0.0, 1.0)
    np.testing.assert_array_equal(f.x, before)
    assert f.counters["rejected_non_finite"] == 2
    with pytest.raises(errors.InvalidConfig, match="gps_gate"):
        PoseUkf(gps_gate=-1.0)
    assert any(p[0] == "gyro_noise" and p[1] == "rad/sqrt(s)" for p in PoseUkf.params())


def test_geodesy_agrees_with_pymap3d_to_a_millimetre_within_10_km():
    import pymap3d

    from rascal_nav.geodesy import enu_from_geodetic, geodetic_from_enu

    datum = (29.5648, -95.0813, 10.0)
    rng = np.random.default_rng(1)
    enu = np.column_stack(
        [
            rng.uniform(-10_000, 10_000, 500),
            rng.uniform(-10_000, 10_000, 500),
            rng.uniform(-50, 200, 500),
        ]
    )
    lat, lon, alt = pymap3d.enu2geodetic(enu[:, 0], enu[:, 1], enu[:, 2], *datum)
    ours = geodetic_from_enu(enu, *datum)
    back = enu_from_geodetic(lat, lon, alt, *datum)
    np.testing.assert_allclose(back, enu, atol=1e-3)
    e, n, u = pymap3d.geodetic2enu(ours[:, 0], ours[:, 1], ours[:, 2], *datum)
    np.testing.assert_allclose(np.column_stack([e, n, u]), enu, atol=1e-3)
    np.testing.assert_allclose(ours[:, 2], alt, atol=1e-3)


def test_the_pipeline_beats_raw_gps_on_a_simulated_drive():
    from rascal_nav import sim
    from rascal_nav.geodesy import enu_from_geodetic
    from rascal_nav.localization import localize_batch

    s = sim.Simulator(
        "rockyard",
        seed=1,
        overrides={"camera.enabled": False, "lidar.enabled": False, "world.rocks": 0},
    )
    parts = []
    for k in range(3000):
        s.command(*sim.lawnmower(k / 10))
        parts.append(s.run((k + 1) / 10))
    batch = {
        key: np.concatenate([p[key] for p in parts]) for key in ("imu", "wheels", "gps", "truth")
    }
    batch["ticks_per_rev"] = parts[0]["ticks_per_rev"]
    world = s.world()
    out = localize_batch(batch, world, wheel_radius=0.15)
    truth = batch["truth"]
    est = out["estimates"]
    at = np.searchsorted(truth[:, 0], est[:, 0])
    ate = np.sqrt(((est[:, 1:3] - truth[at, 1:3]) ** 2).sum(axis=1).mean())
    heading = np.degrees(
        np.sqrt((((est[:, 3] - truth[at, 6] + np.pi) % (2 * np.pi) - np.pi) ** 2).mean())
    )
    fixes = batch["gps"]
    enu = enu_from_geodetic(fixes[:, 2], fixes[:, 3], fixes[:, 4], *world["datum"])
    at_fix = np.searchsorted(truth[:, 0], fixes[:, 0])
    raw = np.sqrt(((enu[:, :2] - truth[at_fix, 1:3]) ** 2).sum(axis=1).mean())
    print(
        f"\nATE RMSE {ate:.2f} m (raw GPS {raw:.2f} m), heading RMSE {heading:.1f} deg, "
        f"mean NIS {out['gps_nis'].mean():.2f}"
    )
    assert out["started_at"] < 5.0 and out["rejected"] == 0 and out["gps_gated"] == 0
    assert ate < 0.8 * raw
    assert heading < 5.0
    assert 1.0 < out["gps_nis"].mean() < 3.0  # chi-square with 2 dof has mean 2
