"""The paper's unscented particle filter (`--filter upf`, issue 15 item 2): it starts with
the heading unknown and finds it, it holds through GPS multipath that moves the UKF, and
it is the navigator's pose filter when chosen (no calibration drive)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from rascal_nav import errors, sim
from rascal_nav import evaluation as ev
from rascal_nav.localization import localize_batch, upf_params

# Blind drives: no rocks, craters or target rocks in the way (the rolling ground stays).
# Driven blind over a crater's rim the rover tumbles 20 deg at 4 rad/s, and both filters'
# headings err up to 11 deg there: the attitude in a tumble, not the heading's finding.
FLAT = {"camera.enabled": False, "lidar.enabled": False}
FLAT |= {"world.rocks": 0, "world.craters": 0, "world.targets": 0}


def drive(seed: int, seconds: float, start_yaw: float, extra: dict | None = None):
    """A lawnmower drive (0.4 m/s, 15 m legs, half turns of 2 m radius) from `start_yaw`."""
    overrides = FLAT | {"world.start_yaw_rad": start_yaw} | (extra or {})
    s = sim.Simulator("rockyard", seed=seed, overrides=overrides)
    parts = []
    for k in range(int(seconds * 10)):
        s.command(*sim.lawnmower(k / 10))
        parts.append(s.run((k + 1) / 10))
    batch = {k: np.concatenate([p[k] for p in parts]) for k in ("imu", "wheels", "gps", "truth")}
    batch["ticks_per_rev"] = parts[0]["ticks_per_rev"]
    return batch, s.world()


def position_errors(est: np.ndarray, truth: np.ndarray) -> np.ndarray:
    ref = ev.at_times(est[:, 0], truth[:, 0], truth[:, 1:3])
    return np.hypot(*(est[:, 1:3] - ref).T)


def test_the_heading_is_found_from_any_start_on_twenty_seeds(capsys):
    """No calibration drive: the filter starts at the first good fix with the heading
    unknown. From the point where the true path has covered 10 m, every estimate is
    within 5 degrees, on 20 seeds with random start headings."""
    rng = np.random.default_rng(15)
    rows = []
    for seed in range(1, 21):
        start_yaw = float(rng.uniform(-math.pi, math.pi))
        batch, world = drive(seed, 45.0, start_yaw)
        out = localize_batch(batch, world, wheel_radius=0.15, filter="upf")
        est, truth = out["estimates"], batch["truth"]
        first_fix = batch["gps"][batch["gps"][:, 1] >= 2][0, 0]
        assert out["started_at"] == first_fix  # no calibration drive
        assert np.degrees(np.sqrt(out["covariance"][0, 5])) > 90  # it did not know
        past_10m = est[ev.distance_driven(truth, est[:, 0]) >= 10.0]
        worst = ev.heading_errors_deg(past_10m, truth).max()
        rows.append((worst, ev.converged_after_m(est, truth, hold_m=5.0)))
        assert worst <= 5.0, f"seed {seed}, start {math.degrees(start_yaw):.0f} deg: {worst:.1f}"
    with capsys.disabled():
        worst, far = np.max(rows, axis=0)
        print(f"\nUPF from unknown headings, 20 seeds: worst past 10 m {worst:.2f} deg; within "
              f"5 deg (held 5 m) after {far:.2f} m at most")  # fmt: skip


def test_it_holds_through_multipath_that_moves_the_ukf(capsys):
    """GPS multipath (8 m jumps for 3 s, twice a minute on average): the UKF follows
    each jump part way; the particle filter explains it as an episode and holds."""
    jumps = {"gps.multipath_per_min": 2.0, "gps.multipath_m": 8.0}
    rows = []
    for seed in (1, 2, 3):
        clean, world = drive(seed, 200.0, 0.5)
        jumped, _ = drive(seed, 200.0, 0.5, jumps)
        got = {}
        for name, batch in (("clean", clean), ("jumps", jumped)):
            for f in ("ukf", "upf"):
                est = localize_batch(batch, world, wheel_radius=0.15, filter=f)["estimates"]
                est = est[est[:, 0] > 10.0]  # both started and converged
                err = position_errors(est, batch["truth"])
                got[name, f] = (ev.ate(est, batch["truth"])["rmse"], err.max())
        rows.append(got)
        ukf, upf = got["jumps", "ukf"], got["jumps", "upf"]
        assert upf[0] < ukf[0] and upf[1] < ukf[1]
        # The UPF under jumps stays near its clean self; the UKF does not.
        assert upf[1] < 1.5 * got["clean", "upf"][1] + 0.2
        assert ukf[1] > 1.5 * got["clean", "ukf"][1]
    with capsys.disabled():
        mean = {k: np.mean([r[k] for r in rows], axis=0).round(2) for k in rows[0]}
        print(f"\nmultipath, ATE / max error [m]: UKF {mean['jumps', 'ukf']} (clean "
              f"{mean['clean', 'ukf']}), UPF {mean['jumps', 'upf']} "
              f"(clean {mean['clean', 'upf']})")  # fmt: skip


def test_bad_filter_settings_are_refused_by_name():
    batch, world = drive(1, 5.0, 0.0)
    with pytest.raises(errors.InvalidConfig, match="filter"):
        localize_batch(batch, world, wheel_radius=0.15, filter="ekf")
    with pytest.raises(errors.InvalidConfig, match="particles"):
        localize_batch(batch, world, wheel_radius=0.15, filter="upf", upf={"particles": 0})
    with pytest.raises(errors.InvalidConfig, match="upf"):
        localize_batch(batch, world, wheel_radius=0.15, filter="ukf", upf={"particles": 8})
    assert {row[0] for row in upf_params()} >= {"particles", "multipath_per_min", "seed"}


def test_rascal_localize_runs_it_and_reports_convergence(tmp_path):
    rascal = [sys.executable, "-m", "rascal_nav.cli"]
    log = tmp_path / "sim"
    subprocess.run([*rascal, "sim", "--duration", "40", "--seed", "2", "--drive", "lawnmower",
                    "--set", "world.start_yaw_rad=2.8", "--out", str(log), "--quiet"],
                   check=True, capture_output=True)  # fmt: skip
    got = {}
    for f in ("ukf", "upf"):
        out = tmp_path / f
        argv = [*rascal, "localize", str(log / "log.mcap"), "--filter", f, "--out", str(out)]
        subprocess.run(argv, check=True, capture_output=True)
        got[f] = json.loads((out / "metrics.json").read_text())
    assert got["upf"]["filter"] == "upf" and got["ukf"]["filter"] == "ukf"
    assert got["upf"]["started_at_s"] < got["ukf"]["started_at_s"]  # no calibration drive
    assert got["upf"]["heading_converged_after_m"] < 10.0
    assert got["upf"]["ate_m"]["rmse"] < 0.8
    argv = [*rascal, "localize", str(log / "log.mcap"), "--particles", "8"]
    bad = subprocess.run([*argv, "--out", str(tmp_path / "bad")], capture_output=True, text=True)
    assert bad.returncode != 0 and "--particles" in bad.stderr


def test_the_navigator_runs_on_it_without_a_calibration_drive():
    """The mission's Initial state ends as soon as the particle filter's heading is sure:
    here at once, from the magnetometer the mission's rover carries, with no drive."""
    from rascal_nav import mission

    result = mission.run("rockyard", 2, 60.0, overrides={"mission.pose_filter": "upf"})
    first = result.transitions[0]
    assert first["from"] == "Initial" and first["t"] <= 0.5, first
    assert result.summary["collisions"] == 0 and result.summary["tip_overs"] == 0
    assert result.summary["localization_error_m"]["rmse"] < 0.6
    assert any(g["outcome"] == "reached" for g in result.summary["goals"])
    with pytest.raises(errors.InvalidConfig, match="mission.pose_filter"):
        mission.run("rockyard", 2, 5.0, overrides={"mission.pose_filter": "kalman"})
