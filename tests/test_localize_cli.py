import json

import foxglove
import numpy as np
import pytest
from conftest import rascal

from rascal_nav.errors import BadFile
from rascal_nav.logs import read_sim_mcap


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sim")
    r = rascal(
        "sim", "--duration", "40", "--seed", "2", "--drive", "straight", "--out", folder, "--quiet"
    )
    assert r.returncode == 0, r.stderr
    return folder / "log.mcap"


def test_localize_writes_trajectory_metrics_and_figure(sim_log, tmp_path):
    r = rascal("localize", sim_log, "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["frame"] == "enu" and metrics["rejected"] == {}
    assert metrics["ate_m"]["rmse"] < 3.0 and np.isfinite(metrics["rpe_m"]["rmse"])
    assert metrics["nis"]["gps"]["count"] > 150 and 0.5 < metrics["nis"]["gps"]["mean"] < 4.0
    assert {"raw_gps_ate_m", "dead_reckoning_ate_m", "heading_rmse_deg"} <= set(metrics)
    lines = (tmp_path / "trajectory.tum").read_text().splitlines()
    assert len(lines) > 1000 and len(lines[0].split()) == 8
    assert (tmp_path / "trajectory.png").stat().st_size > 10_000


def test_tum_files_are_in_the_logs_clock_and_evo_reads_the_ate_metrics_has(sim_log, tmp_path):
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    from rascal_nav.recording import EPOCH_NS

    truth = tmp_path / "truth.tum"
    r = rascal("localize", sim_log, "--out", tmp_path / "loc", "--truth-tum", truth)
    assert r.returncode == 0, r.stderr
    est = np.loadtxt(tmp_path / "loc" / "trajectory.tum")
    ref = np.loadtxt(truth)
    # Seconds since the Unix epoch, as the log's topics have them (t = 0 at EPOCH_NS).
    assert ref[0, 0] == pytest.approx(EPOCH_NS * 1e-9, abs=1e-6)
    assert est[0, 0] > ref[0, 0] and est[-1, 0] <= ref[-1, 0] + 0.1
    assert np.ptp(ref[:, 3]) > 0.01  # the truth's height is there
    assert np.median(np.diff(ref[:, 0])) == pytest.approx(0.02, abs=1e-6)  # its own 50 Hz
    evo = Path(sys.executable).parent / "evo_ape"
    if not evo.exists():
        evo = shutil.which("evo_ape")
    assert evo, "evo (requirements-dev.txt) provides evo_ape"
    run = subprocess.run(
        [str(evo), "tum", str(truth), str(tmp_path / "loc" / "trajectory.tum"),
         "--project_to_plane", "xy", "--no_warnings"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    rmse = float(next(line.split()[1] for line in run.stdout.splitlines() if "rmse" in line))
    metrics = json.loads((tmp_path / "loc" / "metrics.json").read_text())
    # evo pairs stamps within 10 ms; metrics interpolates the truth: millimetres apart.
    assert rmse == pytest.approx(metrics["ate_m"]["rmse"], abs=0.005)
    r = rascal("localize", sim_log, "--out", tmp_path / "again", "--truth-tum", sim_log)
    assert r.returncode != 0 and "the log itself" in r.stderr


def test_localize_without_gps_dead_reckons_in_an_odom_frame(sim_log, tmp_path):
    r = rascal("localize", sim_log, "--fuse", "imu,wheels", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["frame"] == "odom" and metrics["gps"]["gps_fused"] == 0
    first = (tmp_path / "trajectory.tum").read_text().splitlines()[0].split()
    assert abs(float(first[1])) < 1e-3 and abs(float(first[2])) < 1e-3
    r = rascal("localize", sim_log, "--fuse", "gps", "--out", tmp_path)
    assert r.returncode != 0 and "one of" in r.stderr and "Traceback" not in r.stderr
    r = rascal("localize", sim_log, "--fuse", "imu,wheels,imu-yaw", "--out", tmp_path)
    assert r.returncode != 0 and "magnetometer" in r.stderr and "Traceback" not in r.stderr


def test_a_magnetometer_gives_an_enu_heading_without_gps(tmp_path):
    scenario = tmp_path / "magnetic.toml"
    scenario.write_text('[world]\nkind = "rockyard"\nrocks = 0\n[imu]\nmagnetometer = true\n')
    log = tmp_path / "sim"
    r = rascal(
        "sim", "--scenario", scenario, "--duration", "60", "--drive", "figure-eight",
        "--out", log, "--quiet",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = tmp_path / "loc"
    r = rascal("localize", log / "log.mcap", "--fuse", "imu,wheels,imu-yaw", "--out", out)
    assert r.returncode == 0, r.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["frame"].startswith("odom (ENU axes") and metrics["started_at_s"] <= 1.1
    assert metrics["heading_rmse_deg"] < 2.0, metrics
    # With GPS too the filter starts at the first fix, no calibration drive needed.
    r = rascal(
        "localize", log / "log.mcap", "--fuse", "imu,wheels,gps,imu-yaw", "--out", out, "--force"
    )
    assert r.returncode == 0, r.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["frame"] == "enu" and metrics["started_at_s"] <= 1.3
    assert metrics["heading_rmse_deg"] < 2.0 and metrics["ate_m"]["rmse"] < 1.0, metrics


def test_a_corrupt_message_is_skipped_counted_and_the_rest_kept(sim_log, tmp_path):
    bad = tmp_path / "bad.mcap"
    with foxglove.open_mcap(str(bad), allow_overwrite=True) as writer:
        writer.write_metadata("datum", {"lat": "29.5", "lon": "-95.0", "alt": "0"})
        imu = foxglove.Channel("/imu", message_encoding="json")
        imu.log({"t": 0.0, "gyro": [0, 0, 0], "accel": [0, 0, 9.8], "mag": None}, log_time=1)
        imu.log({"t": 0.01, "gyro": "garbage"}, log_time=2)
        imu.log({"t": 0.02, "gyro": [0, 0, 0], "accel": [0, 0, 9.8], "mag": None}, log_time=3)
    log = read_sim_mcap(bad)
    assert log.imu.shape == (2, 10) and log.skipped == {"/imu": 1}
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap")
    with pytest.raises(BadFile, match="junk.mcap"):
        read_sim_mcap(tmp_path / "junk.mcap")
