"""Campaigns (issue 16): the campaign file, the store and resume, crashes recorded,
Ray against the process pool, the comparison's statistics, and every fault visible in
the sensor streams it claims to affect."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rascal_nav import campaign, sim
from rascal_nav.campaign import compare, faults, spec
from rascal_nav.campaign import on_ray as on_ray_engine
from rascal_nav.errors import InvalidConfig

RASCAL = [sys.executable, "-m", "rascal_nav.cli"]


# The campaign file.


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "campaign.toml"
    path.write_text(text)
    return path


def test_a_campaign_file_is_scenarios_seeds_variants_and_faults(tmp_path):
    c = spec.load(
        write(
            tmp_path,
            """
[campaign]
scenarios = ["moon", "mars"]
seeds = [3, 5]
duration_s = 30
faults = ["none", "gps-dropout", "storm"]
keep = ["summary"]

[set]
"mission.rescan_distance_m" = 2.5

[variants.baseline]
[variants.fast]
rover.max_speed_mps = 0.7

[faults.storm]
"gps.multipath_per_min" = 6.0
""",
        )
    )
    missions = c.missions()
    assert len(missions) == 2 * 2 * 2 * 3
    assert len({m.key for m in missions}) == len(missions)
    fast_storm = [m for m in missions if m.variant == "fast" and m.fault == "storm"][0]
    assert fast_storm.overrides == {
        "mission.rescan_distance_m": 2.5,
        "rover.max_speed_mps": 0.7,
        "gps.multipath_per_min": 6.0,
    }
    dropout = [m for m in missions if m.fault == "gps-dropout"][0]
    assert dropout.overrides["gps.dropout_per_min"] == 1.0
    c.check()


@pytest.mark.parametrize(
    "text, named",
    [
        ("[campaign]\nscenaros = ['moon']\n", "campaign.scenaros"),
        ("[campaign]\nseeds = 0\n", "campaign.seeds"),
        ("[campaign]\nseeds = [1, 1]\n", "campaign.seeds"),
        ("[campaign]\nduration_s = -1\n", "campaign.duration_s"),
        ("[campaign]\nfaults = ['gps-meltdown']\n", "gps-meltdown"),
        ("[campaign]\nkeep = ['everything']\n", "campaign.keep"),
        ("[campain]\n", "campain"),
        ("[variants.fast]\n'rover.max_sped_mps' = 1.0\n", "rover.max_sped_mps"),
        ("[variants.fast]\n'rover.max_speed_mps' = 99.0\n", "rover.max_speed_mps"),
        ("[set]\n'mission.no_such_key' = 1\n", "mission.no_such_key"),
        ("[faults.mine]\n'gps.dropout_per_min' = 'often'\n", "gps.dropout_per_min"),
        ("[campaign\n", "not TOML"),
    ],
)
def test_a_bad_campaign_file_gets_an_error_naming_the_key(tmp_path, text, named):
    path = write(tmp_path, text)
    with pytest.raises(InvalidConfig) as e:
        spec.load(path).check()
    assert named in str(e.value) and str(path) in str(e.value)
    # And from the command line: one line, before any mission ran.
    r = subprocess.run(
        [*RASCAL, "evaluate", str(path), "--out", str(tmp_path / "out")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and named in lines[0], r.stderr
    assert not (tmp_path / "out").exists()


def test_flags_override_the_file(tmp_path):
    path = write(tmp_path, "[campaign]\nscenarios = ['mars']\nseeds = 4\nduration_s = 30\n")
    r = subprocess.run(
        [*RASCAL, "evaluate", str(path), "--scenarios", "moon", "--seeds", "1",
         "--duration", "8", "--fault", "camera-blind", "--out", str(tmp_path / "o"), "--quiet"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = json.loads((tmp_path / "o" / "results.json").read_text())
    assert [(x["scenario"], x["seed"], x["fault"], x["duration_s"]) for x in rows] == [
        ("moon", 1, "camera-blind", 8.0)
    ]
    assert rows[0]["overrides"]["camera.blind_for_s"] == 4.0  # half the mission
    assert "| moon | 1 |" in (tmp_path / "o" / "table.md").read_text()


# The store, crashes and resume.


def rows(folder: Path) -> list[tuple]:
    if not (folder / "campaign.sqlite").exists():
        return []
    with sqlite3.connect(folder / "campaign.sqlite") as db:
        try:
            return db.execute(
                "select scenario, seed, variant, fault, status, run from missions"
            ).fetchall()
        except sqlite3.OperationalError:
            return []


def test_a_failing_mission_is_recorded_and_the_campaign_finishes(tmp_path, monkeypatch):
    from rascal_nav import mission

    real = mission.run

    def flaky(scenario, seed, *a, **k):
        if seed == 2:
            raise FloatingPointError("a mission that breaks")
        return real(scenario, seed, *a, **k)

    monkeypatch.setattr(mission, "run", flaky)
    c = spec.Campaign(scenarios=["moon"], seeds=[1, 2, 3], duration_s=8.0)
    results = campaign.run_campaign(c, tmp_path, jobs=1, progress=False)
    assert [r["status"] for r in results] == ["done", "failed", "done"]
    assert "FloatingPointError: a mission that breaks" in results[1]["error"]
    assert results[1]["seed"] == 2
    stored = {(r[1], r[4]) for r in rows(tmp_path)}
    assert stored == {(1, "done"), (2, "failed"), (3, "done")}
    table = (tmp_path / "table.md").read_text()
    assert "| moon | 2 |" in table and "failed: moon seed 2" in table
    # Run again: the failure is kept, not retried (unless asked).
    again = campaign.run_campaign(c, tmp_path, jobs=1, progress=False)
    assert [r["status"] for r in again] == ["done", "failed", "done"]
    monkeypatch.setattr(mission, "run", real)
    retried = campaign.run_campaign(c, tmp_path, jobs=1, progress=False, retry_failed=True)
    assert [r["status"] for r in retried] == ["done"] * 3


def test_a_mission_that_kills_its_worker_is_recorded_and_the_others_finish(tmp_path, monkeypatch):
    from rascal_nav import mission

    real = mission.run

    def deadly(scenario, seed, *a, **k):
        if seed == 2:
            os._exit(3)  # what a segfault in native code looks like from the pool
        return real(scenario, seed, *a, **k)

    monkeypatch.setattr(mission, "run", deadly)  # the pool's workers fork with it
    c = spec.Campaign(scenarios=["moon"], seeds=[1, 2, 3, 4], duration_s=8.0)
    results = campaign.run_campaign(c, tmp_path, jobs=2, progress=False)
    assert [r["status"] for r in results] == ["done", "failed", "done", "done"]
    assert "worker process died" in results[1]["error"]


def test_a_campaign_killed_halfway_resumes_with_nothing_lost_or_run_twice(tmp_path):
    out = tmp_path / "e"
    argv = [*RASCAL, "evaluate", "--scenarios", "moon", "--seeds", "6", "--duration", "30"]
    argv += ["--jobs", "2", "--out", str(out)]
    proc = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.perf_counter() + 180
    while len(rows(out)) < 2 and time.perf_counter() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # no handler runs: the hardest stop there is
    proc.communicate(timeout=30)
    first = rows(out)
    assert 2 <= len(first) < 6, first
    r = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"resuming {out}: {len(first)} of 6 missions done" in r.stderr
    assert r.stderr.count("] moon seed") == 6 - len(first)  # k/N lines, the rest only
    final = rows(out)
    assert sorted(x[1] for x in final) == [1, 2, 3, 4, 5, 6]  # one row each, none lost
    assert set(first) <= set(final)  # the first run's rows untouched
    with sqlite3.connect(out / "campaign.sqlite") as db:
        runs = db.execute("select todo, ended from runs order by id").fetchall()
    assert runs == [(6, None), (6 - len(first), "complete")]
    results = json.loads((out / "results.json").read_text())
    assert [x["seed"] for x in results] == [1, 2, 3, 4, 5, 6]


def test_progress_is_a_bar_on_a_terminal_and_lines_elsewhere():
    import io

    from rascal_nav.progress import CampaignProgress

    m = spec.Mission("moon", 1, "baseline", "none", 60.0, {})
    record = {
        "status": "done", "rocks_collected": 1, "moves_into_own_lethal_cells": 0,
        "wall_clock_s": 2.0,
        "audit": {"goals_reached": 1, "goals_reachable": 1, "contacts": 0},
    }  # fmt: skip

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    tty = Terminal()
    bar = CampaignProgress(4, already=1, stream=tty)
    bar.finished(m, record)
    bar.finished(m, {"status": "failed", "error": "boom"})
    bar.close()
    text = tty.getvalue()
    assert "3/4" in text and "/min" in text and "ETA" in text and "failures 1" in text
    assert "moon seed 1: failed: boom" in text
    plain = io.StringIO()
    lines = CampaignProgress(2, stream=plain)
    lines.finished(m, record)
    assert plain.getvalue().startswith("1/2 [") and "moon seed 1: 1 rocks" in plain.getvalue()


# Ray, against the process pool.

COMPARED = ("rocks_collected", "points", "distance_driven_m", "collisions", "audit")


def _netns_works() -> bool:
    if shutil.which("unshare") is None:
        return False
    r = subprocess.run(["unshare", "-n", "true"], capture_output=True)
    return r.returncode == 0


@pytest.mark.skipif(not _netns_works(), reason="needs a network namespace (unshare -n, as root)")
def test_a_campaign_gives_the_same_missions_on_ray_as_on_the_pool(tmp_path):
    pytest.importorskip("ray")
    pool, on_ray = tmp_path / "pool", tmp_path / "ray"
    common = ["evaluate", "--scenarios", "moon", "rockyard", "--seeds", "2", "--duration", "20"]
    r = subprocess.run([*RASCAL, *common, "--out", str(pool), "--quiet"], capture_output=True,
                       text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    # A local Ray head of 2 CPUs, started here, in a network namespace of its own.
    r = on_ray_engine.with_private_head(
        [sys.executable, "-m", "rascal_nav.cli", *common, "--ray", "auto", "--out", str(on_ray)]
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stderr.count("] ") >= 4  # a line per mission from the Ray run too
    a = json.loads((pool / "results.json").read_text())
    b = json.loads((on_ray / "results.json").read_text())
    assert [(x["scenario"], x["seed"]) for x in a] == [(x["scenario"], x["seed"]) for x in b]
    for x, y in zip(a, b, strict=True):
        assert x["summary"]["true_trajectory_sha256"] == y["summary"]["true_trajectory_sha256"]
        assert {k: x[k] for k in COMPARED} == {k: y[k] for k in COMPARED}
    with sqlite3.connect(on_ray / "campaign.sqlite") as db:
        assert db.execute("select engine from runs").fetchone()[0] == "ray auto"


def test_ray_auto_never_starts_a_cluster(tmp_path):
    pytest.importorskip("ray")
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    env["RAY_ADDRESS"] = "127.0.0.1:9"  # nothing listens there
    r = subprocess.run(
        [*RASCAL, "evaluate", "--scenarios", "moon", "--seeds", "1", "--duration", "5",
         "--ray", "auto", "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert r.returncode == 1, r.stderr
    assert "--ray auto" in r.stderr and "Traceback" not in r.stderr


def test_nothing_but_the_ray_engine_imports_ray():
    code = (
        "import sys; import rascal_nav.cli, rascal_nav.campaign, rascal_nav.campaign.compare; "
        "print('ray' in sys.modules)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "False", r.stderr


# The comparison.


def test_wilson_and_bootstrap_intervals_match_scipy():
    from scipy import stats

    for k, n in [(0, 10), (3, 10), (10, 10), (97, 100), (0, 1)]:
        ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        p, lo, hi = compare.wilson(k, n)
        assert p == k / n and lo == pytest.approx(ci.low, abs=1e-12)
        assert hi == pytest.approx(ci.high, abs=1e-12)
    x = np.random.default_rng(3).poisson(4.0, size=20).astype(float)
    mean, lo, hi = compare.bootstrap_mean(x)
    ref = stats.bootstrap((x,), np.mean, method="percentile", n_resamples=4000, random_state=1)
    assert mean == pytest.approx(x.mean())
    assert lo == pytest.approx(ref.confidence_interval.low, abs=0.15)
    assert hi == pytest.approx(ref.confidence_interval.high, abs=0.15)
    assert compare.bootstrap_mean(x) == (mean, lo, hi)  # seeded: the same table twice


def test_compare_writes_the_table_the_plot_and_the_changed_seeds(tmp_path):
    base = ["evaluate", "--scenarios", "moon", "--seeds", "2", "--duration", "40", "--quiet"]
    for name, extra in (("a", []), ("b", ["--set", "rover.max_speed_mps=0.3"])):
        r = subprocess.run([*RASCAL, *base, *extra, "--out", str(tmp_path / name)],
                           capture_output=True, text=True, timeout=300)  # fmt: skip
        assert r.returncode == 0, r.stderr
    r = subprocess.run(
        [*RASCAL, "evaluate", "--compare", str(tmp_path / "a"), str(tmp_path / "b"),
         "--out", str(tmp_path / "c")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "c" / "compare.md").read_text()
    assert "| moon | A | 2 |" in text and "|  | B | 2 |" in text
    assert "Wilson" in text and "bootstrap" in text
    a = json.loads((tmp_path / "a" / "results.json").read_text())
    b = json.loads((tmp_path / "b" / "results.json").read_text())
    moved = [
        x["seed"]
        for x, y in zip(a, b, strict=True)
        if x["distance_driven_m"] != y["distance_driven_m"]
    ]

    def outcome_of(x):
        a = x["audit"]
        return (a["contacts"], a["tip_overs"], a["goals_reached"], x["rocks_collected"])

    outcome = [x["seed"] for x, y in zip(a, b, strict=True) if outcome_of(x) != outcome_of(y)]
    assert moved  # the slower rover drove less
    for seed in outcome:
        assert f"| moon | {seed} |" in text
    from PIL import Image

    with Image.open(tmp_path / "c" / "compare.png") as im:
        assert im.format == "PNG" and im.size[0] > 600


# Each fault is visible in the sensor streams it claims to affect.

FLAT = {"world.rocks": 0, "world.craters": 0, "world.targets": 0, "camera.rate_hz": 2.0}
DURATION = 60.0  # a windowed fault: from 15 s for 30 s


def drive(fault: str, seed: int = 4) -> dict:
    s = sim.Simulator("rockyard", seed, {**FLAT, **faults.fault_keys(fault, DURATION)})
    out = {}
    for k in range(1, int(DURATION) + 1):
        s.command(0.3 if k > 2 else 0.0, 0.05)  # stands for 2 s, then a wide circle
        batch = s.run(float(k))
        for key, value in batch.items():
            if isinstance(value, np.ndarray):
                if len(value):  # (a batch without scans has no columns either)
                    out.setdefault(key, []).append(value)
            elif isinstance(value, list):
                out.setdefault(key, []).extend(value)
    return {
        k: np.concatenate(v) if v and isinstance(v[0], np.ndarray) else v for k, v in out.items()
    }


@pytest.fixture(scope="module")
def clean():
    return drive("none")


def window(t):
    return (t >= 15.0) & (t < 45.0)


def test_every_fault_is_named_and_tested():
    tested = {name.removeprefix("test_fault_").replace("_", "-") for name in globals()}
    assert set(faults.FAULTS) - {"none"} <= tested


def test_fault_gps_degraded(clean):
    d = drive("gps-degraded")
    gps = d["gps"]
    inside = window(gps[:, 0])
    assert np.all(gps[inside, 6] > 4.9) and np.all(gps[~inside, 6] < 2.0)  # h_acc says so
    error = gps_error(gps, d["truth"])
    assert np.sqrt(np.mean(error[inside] ** 2)) > 2.5 * np.sqrt(np.mean(error[~inside] ** 2))


def gps_error(gps, truth):
    """Horizontal error of each fix against the true position [m]."""
    enu = np.array([np.ravel(sim_enu(row)) for row in gps])
    at = np.searchsorted(truth[:, 0], gps[:, 0])
    return np.hypot(*(enu[:, :2] - truth[at, 1:3]).T)


def sim_enu(row):
    from rascal_nav.geodesy import enu_from_geodetic

    return enu_from_geodetic(row[2], row[3], row[4], 29.5648, -95.0813, 10.0)


def test_fault_gps_dropout():
    gps = drive("gps-dropout", seed=2)["gps"]
    lost = gps[:, 1] == 0
    assert lost.sum() >= 50 and np.all(np.isnan(gps[lost, 2]))  # 10 s or more without a fix


def test_fault_gps_multipath(clean):
    d = drive("gps-multipath", seed=2)
    # 5 m jumps: fixes that far off are rare without them (the noise is ~1.5 m).
    assert (gps_error(d["gps"], d["truth"]) > 5.0).sum() >= 10
    assert (gps_error(clean["gps"], clean["truth"]) > 5.0).sum() <= 3


def test_fault_lidar_dropout(clean):
    t = drive("lidar-dropout", seed=2)["scan_t"]
    assert np.diff(t).max() >= 2.9 and len(t) < len(clean["scan_t"])
    assert np.diff(clean["scan_t"]).max() < 0.03


def test_fault_lidar_spurious(clean):
    ranges = drive("lidar-spurious")["scan_ranges"]
    changed = ranges != clean["scan_ranges"]
    share = changed.mean()
    assert 0.005 < share < 0.015
    assert np.all(ranges[changed] <= 5.0) and np.all(
        ranges[changed] < clean["scan_ranges"][changed]
    )


def test_fault_tilt_stuck(clean):
    d = drive("tilt-stuck")
    inside = window(d["scan_t"])
    assert np.ptp(d["scan_tilt"][inside]) == 0.0 and np.ptp(d["scan_tilt"][~inside]) > 0.5
    np.testing.assert_array_equal(d["scan_tilt"][~inside], clean["scan_tilt"][~inside])


def wheel_distance(wheels, ticks_per_rev=4096, radius=0.15):
    return np.diff(wheels[:, 1:3], axis=0) / ticks_per_rev * 2 * np.pi * radius


def test_fault_wheel_slip(clean):
    d = drive("wheel-slip")

    def ratio(run, a, b):
        w, truth = run["wheels"], run["truth"]
        sel = (w[:, 0] >= a) & (w[:, 0] < b)
        wheel = wheel_distance(w[sel]).mean(axis=1).sum()
        ts = (truth[:, 0] >= a) & (truth[:, 0] < b)
        true = np.hypot(*np.diff(truth[ts, 1:3], axis=0).T).sum()
        return true / wheel

    assert ratio(d, 20, 40) < 0.8 * ratio(clean, 20, 40)  # the body lags the wheels
    assert ratio(d, 50, 60) == pytest.approx(ratio(clean, 50, 60), rel=0.05)


def test_fault_encoder_dead(clean):
    w = drive("encoder-dead")["wheels"]
    inside = window(w[:, 0])
    assert np.ptp(w[inside, 1]) == 0 and np.ptp(w[inside, 2]) > 1000  # left frozen, right turns
    after = w[:, 0] >= 45
    assert np.ptp(w[after, 1]) > 1000


def test_fault_imu_bias_jump(clean):
    imu = drive("imu-bias-jump")["imu"]
    # The same draws: the gyro differs from the clean run's by the step alone, from 15 s.
    diff = imu[:, 1:4] - clean["imu"][:, 1:4]
    later = imu[:, 0] >= 15.0
    np.testing.assert_allclose(diff[later], 0.01, atol=1e-12)
    np.testing.assert_allclose(diff[~later], 0.0, atol=1e-12)


def test_fault_camera_blind(clean):
    images = drive("camera-blind")["images"]
    blind = [t for t, im in images if im.min() == 255]
    assert blind and min(blind) >= 15.0 and max(blind) < 45.0
    assert len(blind) == sum(15.0 <= t < 45.0 for t, _ in images)


def test_a_store_run_under_two_builds_is_compared_by_its_last(tmp_path):
    """Rerun into the same folder after the code changed, a campaign runs again (its
    missions are keyed by the code's fingerprint) and keeps both builds' rows; what is
    compared is the build that ran last, and the page says what it left out."""
    from rascal_nav.campaign import load_results
    from rascal_nav.campaign.store import Store

    out = tmp_path / "a"
    base = ["evaluate", "--scenarios", "moon", "--seeds", "1", "--duration", "20", "--quiet"]
    r = subprocess.run([*RASCAL, *base, "--out", str(out)], capture_output=True, text=True,
                       timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    # An earlier build's row of the same mission, as a store that outlived a change holds.
    store = Store(out)
    try:
        row = store.db.execute("select * from missions").fetchone()
        names = [d[0] for d in store.db.execute("select * from missions").description]
        old = dict(zip(names, row, strict=True)) | {"code": "an-earlier-build"}
        marks = ", ".join("?" for _ in old)
        insert = f"insert into missions ({', '.join(old)}) values ({marks})"
        store.db.execute(insert, list(old.values()))
        store.db.execute("update missions set rowid = rowid + 100 where code != 'an-earlier-build'")
        store.db.commit()
    finally:
        store.close()
    notes = []
    got = load_results(out, notes=notes)
    assert len(got) == 1 and got[0]["code"] != "an-earlier-build"
    assert notes and "1 missions of earlier builds" in notes[0]
    argv = [*RASCAL, "evaluate", "--compare", str(out), str(out), "--out", str(tmp_path / "c")]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    page = (tmp_path / "c" / "compare.md").read_text()
    assert "earlier builds of the code left out" in page


def test_the_table_of_faults_has_a_row_per_fault_from_the_missions():
    from rascal_nav.campaign import fault_table

    def record(scenario, fault, reached, reachable, contacts, tips, rocks, raised):
        return {
            "scenario": scenario, "fault": fault, "duration_s": 300.0, "rocks_collected": rocks,
            "audit": {"goals_reached": reached, "goals_reachable": reachable,
                      "contacts": contacts, "tip_overs": tips},
            "summary": {"degraded": [{"condition": c} for c in raised]},
        }  # fmt: skip

    rows = [
        record("mars", "none", 4, 4, 0, 0, 1, []),
        record("moon", "none", 1, 2, 0, 0, 0, []),
        record("mars", "gps-dropout", 3, 4, 1, 0, 2, ["gps.no_fix", "gps.no_fix"]),
        record("moon", "gps-dropout", 0, 0, 0, 1, 0, ["gps.no_fix", "wheels.slip"]),
        {"scenario": "moon", "fault": "gps-dropout", "status": "failed"},  # a crash: left out
    ]
    lines = fault_table(rows).splitlines()
    assert lines[0].startswith("| fault | mars: goals reached | moon: goals reached |")
    assert lines[2] == "| none | 4/4 (100%) | 1/2 (50%) | 0 | 0 | 1.0 | nothing |"
    # Rocks per 10 minutes from 5-minute missions; a condition counted once per mission.
    assert lines[3] == (
        "| gps-dropout | 3/4 (75%) | - | 1 | 1 | 2.0 | gps.no_fix (2), wheels.slip (1) |"
    )
    assert len(lines) == 4
