"""Standing still is a measurement (issue 15, item 1): drives that stop for 0, 60 and
300 s, and a rover that stands on a slope. While it stands the heading holds and the
gyro's bias is learned from what it reads; `rascal localize`'s default filter keeps the
heading within 2 degrees RMS over every row of trajectory.tum."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import rascal

FLAT = ["--set", "world.rocks=0", "--set", "world.craters=0", "--set", "world.targets=0"]


def drive_with_a_stop(path, stop_s: float) -> float:
    """Straight (the calibration), a stop of stop_s, then a turn and a straight; the
    duration it needs."""
    rows = [
        (0.0, 0.4, 0.0),
        (40.0, 0.0, 0.0),
        (40.0 + stop_s, 0.4, 0.0),
        (55.0 + stop_s, 0.4, 0.2),
        (70.0 + stop_s, 0.4, 0.0),
        (90.0 + stop_s, 0.0, 0.0),
    ]
    path.write_text("t,v,omega\n" + "".join(f"{t},{v},{w}\n" for t, v, w in rows))
    return 95.0 + stop_s


def localized(tmp_path, name: str, stop_s: float, scenario="rockyard", seed=3, extra=()):
    drive = tmp_path / f"{name}.csv"
    duration = drive_with_a_stop(drive, stop_s)
    sim = tmp_path / f"{name}-sim"
    r = rascal("sim", "--scenario", scenario, "--seed", str(seed), "--duration", str(duration),
               "--drive", drive, *FLAT, *extra, "--out", sim)  # fmt: skip
    assert r.returncode == 0, r.stderr
    loc = tmp_path / f"{name}-loc"
    r = rascal("localize", sim / "log.mcap", "--out", loc)
    assert r.returncode == 0, r.stderr
    return json.loads((loc / "metrics.json").read_text()), sim / "log.mcap"


@pytest.mark.parametrize("stop_s", [0.0, 60.0, 300.0])
def test_the_heading_holds_through_a_stop(tmp_path, stop_s):
    m, log = localized(tmp_path, f"stop{int(stop_s)}", stop_s)
    assert m["heading_rmse_deg"] <= 2.0, m["heading_rmse_deg"]
    if stop_s >= 300.0:
        # Without the updates the gyro's bias turns the standing rover's heading.
        r = rascal("localize", log, "--zero-rate-updates", "off", "--out", tmp_path / "off")
        assert r.returncode == 0, r.stderr
        off = json.loads((tmp_path / "off" / "metrics.json").read_text())
        assert off["heading_rmse_deg"] > 2.0 * m["heading_rmse_deg"], (off, m)
        assert off["standing"]["spans"] == []
    stood = m["standing"]["stood_s"]
    if stop_s:
        # The stop was seen (less the settling), and nothing else was taken for one.
        assert stop_s - 2.0 <= stood <= stop_s + 6.0, m["standing"]
    else:
        assert stood <= 6.0, m["standing"]  # (the rest at the very end)


def test_the_heading_holds_on_a_slope(tmp_path):
    from rascal_nav.logs import read_sim_mcap

    slope = ["--set", "world.relief_m=3.0"]  # it stops on 9.5 degrees of rolling ground
    m, log = localized(tmp_path, "slope", 120.0, scenario="rockyard", seed=7, extra=slope)
    truth = read_sim_mcap(log).truth
    at_stop = truth[(truth[:, 0] > 45.0) & (truth[:, 0] < 155.0)]
    tilt = np.degrees(np.hypot(at_stop[:, 4], at_stop[:, 5])).mean()
    assert tilt > 5.0, f"the rover stood on {tilt:.1f} deg: not a slope"
    assert m["heading_rmse_deg"] <= 2.0 and m["standing"]["stood_s"] >= 115.0, m


@pytest.mark.parametrize("stop_s", [0.0, 60.0, 300.0])
def test_nees_and_nis_stay_in_their_bands_through_stops(tmp_path, capsys, stop_s):
    """Ten seeds of each stop: average NEES of [x, y, heading] over every row and
    average GPS NIS inside their 95% bands (Bar-Shalom's Monte Carlo test), the heading
    within 2 deg RMS. Standing, the fixes are not fused (their errors repeat): fused,
    the covariance shrank to 9 cm over the stop while the error stayed at 17 cm."""
    from rascal_nav import evaluation as ev
    from rascal_nav import sim
    from rascal_nav.localization import localize_batch

    duration = drive_with_a_stop(tmp_path / "stop.csv", stop_s)
    pattern = sim.command_file(tmp_path / "stop.csv")
    quiet = {"world.rocks": 0, "world.craters": 0, "world.targets": 0}
    quiet |= {"lidar.enabled": False, "camera.enabled": False}
    rows = []
    for seed in range(1, 11):
        s = sim.Simulator("rockyard", seed=seed, overrides=quiet)
        parts = []
        for k in range(int(duration * 10)):
            s.command(*pattern(k / 10))
            parts.append(s.run((k + 1) / 10))
        batch = {
            k: np.concatenate([p[k] for p in parts]) for k in ("imu", "wheels", "gps", "truth")
        }
        batch["ticks_per_rev"] = parts[0]["ticks_per_rev"]
        out = localize_batch(batch, s.world(), wheel_radius=0.15)
        est, truth = out["estimates"], batch["truth"]
        rows.append(
            (
                ev.nees(est, out["covariance"], truth).mean(),
                out["gps_nis"].mean(),
                ev.heading_rmse_deg(est, truth),
                out["gps_standing"],
                ev.ate(est, truth)["rmse"],
            )
        )
    nees, nis, heading, held, ate = np.array(rows).T
    nees_band, nis_band = ev.average_band(10, 3), ev.average_band(10, 2)
    with capsys.disabled():
        print(f"\n{stop_s:.0f} s stops, 10 seeds: ANEES {nees.mean():.2f} in "
              f"{np.round(nees_band, 2)}, ANIS {nis.mean():.2f} in {np.round(nis_band, 2)}, "
              f"heading RMSE at most {heading.max():.2f} deg, ATE {ate.mean():.2f} m")  # fmt: skip
    assert nees_band[0] < nees.mean() < nees_band[1]
    assert nis_band[0] < nis.mean() < nis_band[1]
    assert heading.max() <= 2.0
    # The stop's fixes, less the settling, are held (and at the end, the rest).
    assert (held >= 5 * (stop_s - 1.0)).all() and (held <= 5 * (stop_s + 6.0)).all()
