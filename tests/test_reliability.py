"""Bad input and faults (issue 19's probes, each a regression test with a small fixture):
outputs never destroy anything, every CLI number is checked, work is bounded, damaged
recordings give back every complete message and say what was lost."""

import json
import math
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import rascal

from rascal_nav import _core, errors, outputs
from rascal_nav.costmap_io import load_costmap
from rascal_nav.logs import read_sim_mcap


def one_line_error(r, fragment: str, code=None) -> None:
    assert r.returncode != 0 and (code is None or r.returncode == code), r
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], r.stderr


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    """A 20 s simulator log without camera frames (8 chunks)."""
    out = tmp_path_factory.mktemp("sim")
    r = rascal(
        "sim", "--duration", "20", "--set", "camera.enabled=false", "--out", out / "s", "--quiet"
    )
    assert r.returncode == 0, r.stderr
    return out / "s" / "log.mcap"


# Outputs are never destructive.


def test_map_into_the_logs_own_folder_never_truncates_the_log(sim_log, tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    log = folder / "log.mcap"
    log.write_bytes(sim_log.read_bytes())
    size = log.stat().st_size
    # Without --force the folder is taken: a numbered sibling gets the outputs.
    r = rascal("map", log, "--out", folder, "--quiet")
    assert r.returncode == 0, r.stderr
    assert log.stat().st_size == size and (tmp_path / "run-2" / "log.mcap").exists()
    # With --force it would write over the input: refused, nothing touched.
    r = rascal("map", log, "--out", folder, "--quiet", "--force")
    one_line_error(r, "would replace the input")
    assert log.stat().st_size == size


def test_an_existing_output_folder_gets_a_numbered_sibling_unless_forced(tmp_path):
    args = ["sim", "--duration", "1", "--set", "camera.enabled=false", "--quiet"]
    for _ in range(2):
        assert rascal(*args, "--out", tmp_path / "o").returncode == 0
    assert (tmp_path / "o" / "log.mcap").exists() and (tmp_path / "o-2" / "log.mcap").exists()
    before = (tmp_path / "o" / "log.mcap").stat().st_mtime_ns
    time.sleep(0.01)
    assert rascal(*args, "--out", tmp_path / "o", "--force").returncode == 0
    assert (tmp_path / "o" / "log.mcap").stat().st_mtime_ns != before
    assert not (tmp_path / "o-3").exists()
    # No temporary file is left beside the outputs.
    assert not [p for p in (tmp_path / "o").iterdir() if p.name.startswith(".")]


def test_symlinks_in_an_output_folder_are_an_error_never_followed(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").symlink_to(target)
    r = rascal("sim", "--duration", "1", "--quiet", "--out", out, "--force")
    one_line_error(r, "symlink")
    assert target.read_text() == "keep me"
    linked = tmp_path / "linked"
    linked.symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    (tmp_path / "elsewhere").mkdir()
    one_line_error(rascal("sim", "--duration", "1", "--quiet", "--out", linked), "symlink")
    with pytest.raises(outputs.OutputError, match="symlink"):
        with outputs.atomic(out / "summary.json"):
            pass


def test_a_failed_write_leaves_the_old_file_whole(tmp_path):
    path = tmp_path / "a.json"
    outputs.write_text(path, "old")
    with pytest.raises(RuntimeError):
        with outputs.atomic(path) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk gone")
    assert path.read_text() == "old" and len(list(tmp_path.iterdir())) == 1
    assert path.stat().st_mode & 0o777 == 0o666 & ~outputs._umask()  # not private


def test_run_names_stay_inside_runs(tmp_path):
    for name in ("../escape", "/tmp/x", "a/b", ".."):
        one_line_error(rascal("run", "--name", name, "--duration", "1", "--quiet"), "--name")
    assert outputs.check_name("rockyard-seed1") == "rockyard-seed1"


def test_evaluate_checks_its_folder_first_and_resumes(tmp_path):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    t0 = time.perf_counter()
    r = rascal(
        "evaluate", "--scenarios", "moon", "--seeds", "1", "--duration", "600", "--out", blocked
    )
    one_line_error(r, "not a folder")
    assert time.perf_counter() - t0 < 20  # before any mission ran
    args = ["evaluate", "--scenarios", "moon", "--seeds", "1", "--duration", "20", "--jobs", "1"]
    assert rascal(*args, "--out", tmp_path / "e", "--quiet").returncode == 0
    first = json.loads((tmp_path / "e" / "results.json").read_text())
    r = rascal(*args[:4], "2", *args[5:], "--out", tmp_path / "e")
    assert r.returncode == 0, r.stderr
    assert "resuming" in r.stderr and r.stderr.count("] moon seed") == 1  # only seed 2 ran
    results = json.loads((tmp_path / "e" / "results.json").read_text())
    assert [x["seed"] for x in results] == [1, 2] and results[0] == first[0]


# Every CLI number is checked like the TOML keys.


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["run", "--duration", "-5"], "--duration"),
        (["run", "--duration", "0"], "--duration"),
        (["run", "--duration", "nan"], "--duration"),
        (["run", "--goal", "nan,1,2"], "--goal"),
        (["run", "--goal", "-1,1,2"], "--goal"),
        (["run", "--seed", "-1"], "--seed"),
        (["sim", "--out", "x", "--duration", "inf"], "--duration"),
        (["localize", "x", "--out", "y", "--gps-noise-scale", "0"], "--gps-noise-scale"),
        (["localize", "x", "--out", "y", "--heading-sigma", "nan"], "--heading-sigma"),
        (["evaluate", "--seeds", "0"], "--seeds"),
        (
            ["plan", "m", "--start", "1,2", "--goal", "3,4", "--out", "o", "--lethal", "300"],
            "--lethal",
        ),
        (
            ["plan", "m", "--start", "1,2", "--goal", "3,4", "--out", "o", "--resolution", "-1"],
            "--resolution",
        ),
        (["map", "m", "--out", "o", "--goal", "inf,2"], "--goal"),
        (["run", "--set", "rover.width_m=nan"], "rover.width_m"),
        (["run", "--set", "rover.width_m"], "KEY=VALUE"),
    ],
)
def test_cli_numbers_are_checked_with_one_line_errors(argv, fragment):
    one_line_error(rascal(*argv), fragment)


# Bad input data.


def test_a_jpeg_named_png_is_refused_as_a_costmap(tmp_path):
    from PIL import Image

    cells = np.zeros((40, 40), np.uint8)
    cells[:, 20] = 254
    Image.fromarray(cells).save(tmp_path / "map.png", format="JPEG", quality=90)
    with pytest.raises(errors.BadFile, match="a JPEG by its content"):
        load_costmap(tmp_path / "map.png")
    r = rascal(
        "plan", tmp_path / "map.png", "--start", "5,5", "--goal", "5,35", "--out", tmp_path / "o"
    )
    one_line_error(r, "lossless")


def test_non_finite_scan_geometry_is_an_error():
    from rascal_nav.mapping import Mapper

    m = Mapper(50, 50, 0.1, (-2.5, -2.5))
    poses = np.array([[0.0, 0, 0, 0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0, 0]])
    ranges = np.full((2, 10), 2.0, np.float32)
    for angles in ((math.nan, 0.1, 0.1, 30.0), (0.0, 0.1, 0.1, math.nan), (0.0, 0.0, 0.1, 30.0)):
        with pytest.raises(errors.MappingInputError, match="scan geometry"):
            m.integrate(np.array([0.2, 0.4]), ranges, angles, np.array([[0.0, 0.1]]), poses)


# Bounded work.


def test_world_generation_gives_up_with_a_clear_error(tmp_path):
    scenario = tmp_path / "tight.toml"
    scenario.write_text("[world]\nsize_m = 10\nstart_clear_m = 100\n")
    t0 = time.perf_counter()
    r = rascal("sim", "--scenario", scenario, "--duration", "1", "--out", tmp_path / "o", "--quiet")
    one_line_error(r, "world.start_clear_m")
    assert time.perf_counter() - t0 < 30


def test_huge_requests_are_memory_errors_not_aborts():
    from rascal_nav import sim
    from rascal_nav.mapping import inflate

    s = sim.Simulator("rockyard", seed=1, overrides={"camera.enabled": False})
    with pytest.raises(ValueError, match="finite"):
        s.run(math.inf)
    with pytest.raises(MemoryError, match="sensor messages"):
        s.run(1e9)
    with pytest.raises(MemoryError, match="map of"):
        _core.Mapper(10**6, 10**6, 0.1, (0.0, 0.0), (0.35, 0.45, 0.05), {})
    # An inflation radius past the map's diagonal is the same as the diagonal.
    cells = np.zeros((30, 30), np.uint8)
    cells[15, 15] = 254
    far = inflate(cells, 0.1, 0.3, 1e3, 0.0)
    assert (far == inflate(cells, 0.1, 0.3, 5.0, 0.0)).all()


def test_sigterm_finalizes_the_recording(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "rascal_nav.cli", "run", "--duration", "600"]
        + ["--out", tmp_path, "--quiet"],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(6)
    proc.send_signal(signal.SIGTERM)
    t0 = time.perf_counter()
    _, err = proc.communicate(timeout=30)
    assert time.perf_counter() - t0 < 5, "did not stop within 5 s"
    assert proc.returncode == 143 and "terminated" in err
    log = read_sim_mcap(tmp_path / "log.mcap")
    assert len(log.imu) > 100 and not log.recovery["damaged"]


# Damaged recordings.


def test_a_truncated_mcap_gives_back_every_complete_message(sim_log, tmp_path):
    good = read_sim_mcap(sim_log)
    data = sim_log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.7)])
    log = read_sim_mcap(cut)
    assert log.recovery["damaged"] and log.recovery["truncated_at_byte"] is not None
    assert 0.3 * len(good.imu) < len(log.imu) < len(good.imu)
    # What it holds is the good log's beginning, message for message.
    assert np.array_equal(log.imu, good.imu[: len(log.imu)], equal_nan=True)


def test_an_unfinalized_recording_is_read_and_said_to_be(sim_log, tmp_path):
    from mcap.reader import make_reader

    data = sim_log.read_bytes()
    with sim_log.open("rb") as f:
        summary_start = make_reader(f).get_summary().chunk_indexes[-1]
    end = summary_start.chunk_start_offset + summary_start.chunk_length
    part = tmp_path / "part.mcap"
    part.write_bytes(data[:end])  # every chunk, no summary, no footer
    log = read_sim_mcap(part)
    good = read_sim_mcap(sim_log)
    assert log.recovery["unfinalized"] and len(log.imu) == len(good.imu)


def test_a_chunk_with_a_bad_crc_is_skipped_and_counted(sim_log, tmp_path):
    from mcap.reader import make_reader

    data = bytearray(sim_log.read_bytes())
    with sim_log.open("rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    c = chunks[len(chunks) // 2]
    data[c.chunk_start_offset + c.chunk_length - 40] ^= 0xFF  # inside its compressed data
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    log = read_sim_mcap(bad)
    good = read_sim_mcap(sim_log)
    assert log.recovery["bad_chunks"] == 1
    assert 0.6 * len(good.imu) < len(log.imu) < len(good.imu)


def test_a_full_disk_stops_the_run_with_one_message(tmp_path, monkeypatch):
    import shutil

    from rascal_nav import recording

    real = shutil.disk_usage
    monkeypatch.setattr(recording.shutil, "disk_usage", lambda p: real(p)._replace(free=1024))
    from rascal_nav.cli import main

    code = main(["run", "--duration", "60", "--out", str(tmp_path), "--quiet"])
    assert code != 0
    # What was written before is kept, finalized.
    assert (tmp_path / "log.mcap").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]
    assert len(read_sim_mcap(tmp_path / "log.mcap").imu) > 0


# One bad sample never ruins a run, and is rejected and counted by reason.


@pytest.fixture(scope="module")
def drive():
    from rascal_nav import sim

    s = sim.Simulator(
        "rockyard", seed=4, overrides={"camera.enabled": False, "lidar.enabled": False}
    )
    parts = []
    for k in range(120):  # 60 s straight ahead, commanded every half second
        s.command(0.4, 0.0)
        parts.append(s.run(0.5 * (k + 1)))
    batch = {key: np.concatenate([p[key] for p in parts]) for key in ("imu", "wheels", "gps")}
    batch["ticks_per_rev"] = parts[0]["ticks_per_rev"]
    return s.world(), batch


def _localize(world, batch):
    from rascal_nav.localization import localize_batch

    return localize_batch(batch, world, 0.15)


@pytest.mark.parametrize(
    "stream, row, column, value, reason",
    [
        ("imu", 3000, 1, 1e300, "gyro_out_of_range"),
        ("imu", 3000, 6, -5e3, "accel_out_of_range"),
        ("imu", 3000, 0, None, "future_stamp"),  # stamped ten years ahead
        ("gps", 100, 2, 214.0, "position_off_earth"),
        ("gps", 100, 0, None, "future_stamp"),
        ("wheels", 1200, 1, None, "encoder_jump"),  # a million ticks
    ],
)
def test_one_absurd_sample_is_rejected_and_the_run_holds(drive, stream, row, column, value, reason):
    world, batch = drive
    good = _localize(world, batch)
    bad = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in batch.items()}
    if column == 0:
        bad[stream][row, 0] += 3.2e8
    elif stream == "wheels":
        bad[stream][row, 1] += 1e6
    else:
        bad[stream][row, column] = value
    out = _localize(world, bad)
    assert out["rejected_by_reason"].get(reason) == 1, out["rejected_by_reason"]
    assert out["late"] == 0
    end_good, end_bad = good["estimates"][-1], out["estimates"][-1]
    assert np.isfinite(end_bad).all()
    assert math.dist(end_good[1:3], end_bad[1:3]) < 0.1, (end_good, end_bad)


def test_an_encoder_reset_is_followed_not_a_lost_stream(drive):
    world, batch = drive
    bad = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in batch.items()}
    bad["wheels"][1200:, 1:] -= 5e5  # the driver restarted its counters at 30 s
    out = _localize(world, bad)
    assert out["rejected_by_reason"].get("encoder_reset") == 1
    good = _localize(world, batch)
    assert math.dist(good["estimates"][-1][1:3], out["estimates"][-1][1:3]) < 0.5


def test_an_nmea_gga_before_the_first_rmc_is_dated_by_it(tmp_path):
    import datetime

    from pynmeagps import NMEAMessage

    from rascal_nav import gnss

    lines = []
    for k in range(5):
        time = f"12{k:02d}00.00"
        lines.append(
            NMEAMessage(
                "GP",
                "GGA",
                0,
                time=time,
                lat=47.0 + k * 1e-5,
                NS="N",
                lon=8.0,
                EW="E",
                quality=1,
                numSV=9,
                HDOP=0.9,
                alt=400.0,
            ).serialize()
        )
        lines.append(
            NMEAMessage(
                "GP",
                "RMC",
                0,
                time=time,
                status="A",
                lat=47.0 + k * 1e-5,
                NS="N",
                lon=8.0,
                EW="E",
                spd=1.0,
                cog=0.0,
                date=datetime.date(2026, 12, 15),
            ).serialize()
        )
    path = tmp_path / "r.nmea"
    path.write_bytes(b"".join(lines))
    fixes = gnss.read_gnss_log(path).fixes
    assert len(fixes) == 5
    assert all(f[0] > 1.7e9 for f in fixes), fixes[:, 0]  # 2026, not 1970


def stored_missions(folder) -> int:
    """Missions committed to a campaign's store so far."""
    import sqlite3

    if not (folder / "campaign.sqlite").exists():
        return 0
    with sqlite3.connect(folder / "campaign.sqlite") as db:
        try:
            return db.execute("select count(*) from missions").fetchone()[0]
        except sqlite3.OperationalError:  # the table not made yet
            return 0


def test_ctrl_c_on_evaluate_stops_the_queue_and_keeps_the_finished(tmp_path):
    out = tmp_path / "e"
    argv = [sys.executable, "-m", "rascal_nav.cli", "evaluate", "--scenarios", "moon"]
    argv += ["--seeds", "4", "--duration", "60", "--jobs", "1", "--out", str(out), "--quiet"]
    # Ctrl-C as at a terminal: a shell that started the tests in the background set
    # SIGINT ignored, and Python keeps an ignored SIGINT ignored in the child.
    proc = subprocess.Popen(
        argv,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    results = out / "results.json"
    deadline = time.perf_counter() + 120
    while not stored_missions(out) and time.perf_counter() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    t0 = time.perf_counter()
    _, err = proc.communicate(timeout=30)
    assert time.perf_counter() - t0 < 5 and proc.returncode == 130, err
    done = json.loads(results.read_text())  # written from the store as it stopped
    assert 1 <= len(done) < 4 and len(done) == stored_missions(out)
    # Run again: it resumes, nothing finished is run twice.
    r = subprocess.run(argv[:-1], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"resuming {out}: {len(done)} of 4" in r.stderr
    assert r.stderr.count("] moon seed") == 4 - len(done)
    assert sorted(x["seed"] for x in json.loads(results.read_text())) == [1, 2, 3, 4]


def test_one_receiver_epoch_dated_years_ahead_is_rejected(tmp_path):
    from conftest import data_dir

    from rascal_nav.gnss import read_gnss_log, smooth_fixes

    fixes = read_gnss_log(data_dir("ubx") / "pygpsdata-SF-calibration.log").fixes
    fixes = fixes[(fixes[:, 1] >= 2) & np.isfinite(fixes[:, 5])]
    good, _, _ = smooth_fixes(fixes)
    bad = fixes.copy()
    bad[len(bad) // 2, 0] += 8 * 365.25 * 86400  # one epoch dated eight years ahead
    out, _, _ = smooth_fixes(bad)
    assert out["rejected_by_reason"].get("future_stamp", 0) >= 1
    last_good, last_bad = good["estimates"][-1], out["estimates"][-1]
    assert abs(last_bad[0] - last_good[0]) < 1.0  # the track ends when the log does
    assert math.dist(last_good[1:3], last_bad[1:3]) < 1.0


def test_the_live_localizer_rejects_what_the_batch_one_does(drive):
    """The mission's streaming localizer: the same value checks, and the stamp check in
    its live form (a stamp far ahead held until the next message confirms it)."""
    world, batch = drive

    # Each 0.1 s batch by the good stamps' positions, so that a corrupted stamp arrives
    # in the batch it was sent in.
    cuts = {
        k: np.searchsorted(batch[k][:, 0], 0.1 * np.arange(601) + 1e-9, side="right")
        for k in ("imu", "wheels", "gps")
    }

    def stream(b):
        loc = _core.Localizer(world["datum"], 0.15, int(b["ticks_per_rev"]))
        last = None
        for j in range(600):
            part = [b[k][cuts[k][j] : cuts[k][j + 1]] for k in ("imu", "wheels", "gps")]
            last = loc.feed(*part) or last
        return loc, last

    good_loc, good = stream(batch)
    assert good_loc.rejected == {}
    bad = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in batch.items()}
    bad["imu"][3000, 1] = 1e300
    bad["gps"][100, 2] = 214.0
    bad["wheels"][1200, 1] += 1e6
    bad["imu"][3500, 0] += 3.2e8  # its batch: the 35 s one, stamped ten years ahead
    loc, end = stream(bad)
    assert loc.rejected == {
        "gyro_out_of_range": 1,
        "position_off_earth": 1,
        "encoder_jump": 1,
        "future_stamp": 1,
    }, loc.rejected
    assert math.dist(good[1:3], end[1:3]) < 0.1


def _strict(text: str):
    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


def test_every_json_the_cli_writes_is_strict(sim_log, tmp_path):
    """NaN, Infinity (a moon mission's clearance with no tall rock near) and sentinels are
    null; every file parses with a strict parser."""
    quiet = ["--quiet"]
    runs = [
        ["run", "--scenario", "moon", "--duration", "20", "--out", tmp_path / "run", *quiet],
        ["localize", sim_log, "--out", tmp_path / "loc"],
        ["map", sim_log, "--out", tmp_path / "map", "--goal", "3,0", *quiet],
        ["evaluate", "--scenarios", "moon", "--seeds", "1", "--duration", "20", *quiet]
        + ["--out", tmp_path / "ev"],
    ]  # fmt: skip
    for argv in runs:
        r = rascal(*argv)
        assert r.returncode == 0, (argv, r.stderr)
    files = list(tmp_path.rglob("*.json"))
    assert len(files) >= 5
    for path in files:
        _strict(path.read_text())
    summary = _strict((tmp_path / "run" / "summary.json").read_text())
    assert summary["audit"]["min_clearance_m"] is None or summary["audit"]["min_clearance_m"] >= 0
    _strict(rascal("config", "--json").stdout)


@pytest.mark.parametrize("args", [["config", "--json"], ["config", "--scenario", "moon"]])
def test_a_closed_pipe_ends_quietly(args):
    import fcntl

    proc = subprocess.Popen(
        [sys.executable, "-m", "rascal_nav.cli", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    # A pipe of one page, so that the output cannot all fit before the reader goes (with
    # Linux's 64 KiB the whole listing did, and the pipe never broke).
    fcntl.fcntl(proc.stdout.fileno(), 1031, 4096)  # F_SETPIPE_SZ
    proc.stdout.read(10)
    proc.stdout.close()
    _, err = proc.communicate(timeout=30)
    assert err == b"" and proc.returncode == 0, err


def test_camera_frames_are_jpeg_unless_raw_is_asked_for(tmp_path):
    from mcap.reader import make_reader
    from PIL import Image

    args = ["sim", "--duration", "2", "--quiet", "--set", "lidar.enabled=false"]
    assert rascal(*args, "--out", tmp_path / "j").returncode == 0
    assert rascal(*args, "--raw-images", "--out", tmp_path / "r").returncode == 0

    def frames(folder):
        with open(folder / "log.mcap", "rb") as f:
            reader = make_reader(f)
            return [(s.name, m.data) for s, c, m in reader.iter_messages(topics=["/camera/image"])]

    jpeg, raw = frames(tmp_path / "j"), frames(tmp_path / "r")
    assert len(jpeg) == len(raw) > 5
    assert jpeg[0][0] == "foxglove.CompressedImage" and raw[0][0] == "foxglove.RawImage"
    assert sum(len(d) for _, d in jpeg) < sum(len(d) for _, d in raw) / 10
    import io

    from mcap_protobuf.decoder import DecoderFactory

    with open(tmp_path / "j" / "log.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        _, _, _, first = next(reader.iter_decoded_messages(topics=["/camera/image"]))
    assert first.format == "jpeg"
    with Image.open(io.BytesIO(first.data)) as image:
        assert image.format == "JPEG" and image.size == (320, 240)


def test_a_resumed_campaign_runs_again_after_the_code_changed(tmp_path, monkeypatch):
    from rascal_nav import campaign

    campaign.code_fingerprint.cache_clear()
    first = campaign.run(["moon"], [1], 10.0, jobs=1, progress=False, folder=tmp_path)
    again = campaign.run(["moon"], [1], 10.0, jobs=1, progress=False, folder=tmp_path)
    assert again[0]["wall_clock_s"] == first[0]["wall_clock_s"]  # resumed: nothing ran
    monkeypatch.setattr(campaign, "code_fingerprint", lambda: "another-build")
    rerun = campaign.run(["moon"], [1], 10.0, jobs=1, progress=False, folder=tmp_path)
    assert rerun[0]["wall_clock_s"] != first[0]["wall_clock_s"]  # it ran again
