import json

import numpy as np
import pymap3d
import pytest
from conftest import rascal
from mcap.reader import make_reader

from rascal_nav import sim
from rascal_nav.errors import BadFile, InvalidConfig
from rascal_nav.geodesy import enu_from_geodetic

QUICK = {"camera.enabled": False, "world.size_m": 30.0}


def test_same_seed_same_streams_and_other_seeds_differ():
    def drive(seed):
        s = sim.Simulator("rockyard", seed=seed, overrides={"world.size_m": 30.0})
        s.command(0.4, 0.3)
        return s.run(2.0)

    a, b, c = drive(4), drive(4), drive(5)
    for key in ("truth", "imu", "wheels", "gps", "scan_ranges"):
        np.testing.assert_array_equal(a[key], b[key])
    assert [t for t, _ in a["images"]] == [t for t, _ in b["images"]]
    np.testing.assert_array_equal(a["images"][3][1], b["images"][3][1])
    assert not np.array_equal(a["gps"], c["gps"])


def test_rates_and_shapes():
    s = sim.Simulator("rockyard", seed=1, overrides=QUICK)
    batch = s.run(1.0)
    assert batch["imu"].shape == (101, 10)
    assert batch["wheels"].shape == (41, 3)
    assert batch["gps"].shape == (6, 10)
    assert batch["scan_ranges"].shape == (41, 1081) and batch["scan_ranges"].dtype == np.float32
    np.testing.assert_allclose(np.diff(batch["imu"][:, 0]), 0.01, atol=1e-12)
    assert batch["images"] == []


@pytest.mark.parametrize("name", ["rockyard", "mars", "moon"])
def test_built_in_scenarios_build_their_worlds(name):
    s = sim.Simulator(name, seed=3, overrides={"camera.enabled": False})
    world = s.world()
    config = sim.load_scenario(name)
    assert world["kind"] == name
    colours = world["rock_colours"]
    assert colours.count("grey") == config["world.rocks"]
    assert len(colours) - colours.count("grey") == config["world.targets"]
    assert len(world["craters"]) == config["world.craters"]
    assert np.isfinite(world["heightmap"]).all()


def test_gps_positions_convert_like_pymap3d_and_err_by_about_the_configured_sigma():
    s = sim.Simulator("rockyard", seed=2, overrides=QUICK | {"lidar.enabled": False})
    batch = s.run(600.0)
    gps, truth = batch["gps"], batch["truth"]
    lat0, lon0, alt0 = s.world()["datum"]
    ours = enu_from_geodetic(gps[:, 2], gps[:, 3], gps[:, 4], lat0, lon0, alt0)
    e, n, u = pymap3d.geodetic2enu(gps[:, 2], gps[:, 3], gps[:, 4], lat0, lon0, alt0)
    np.testing.assert_allclose(ours, np.stack([e, n, u], axis=1), atol=1e-6)
    at_fix = np.searchsorted(truth[:, 0], gps[:, 0])
    error = ours[:, :2] - truth[at_fix, 1:3]
    sigma = gps[0, 5]  # the reported h_acc
    assert 0.5 * sigma < error.std(axis=0).mean() < 1.5 * sigma


def test_course_error_grows_as_speed_falls():
    def course_spread(v):
        clear = {"lidar.enabled": False, "world.rocks": 0, "world.craters": 0}
        s = sim.Simulator("rockyard", seed=9, overrides=QUICK | clear)
        errors = []
        for k in range(300):
            s.command(v, 0.0)
            batch = s.run(0.1 * (k + 1))
            for row in batch["gps"]:
                if k > 30:
                    truth_course = 90.0 - np.degrees(s.rover()["yaw"])
                    errors.append((row[8] - truth_course + 180) % 360 - 180)
        return np.std(errors)

    fast, slow = course_spread(0.5), course_spread(0.05)
    assert fast < 15.0 and slow > 2 * fast


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"imu.rat_hz": 10.0}, "unknown key 'imu.rat_hz'"),
        ({"gps.rate_hz": "fast"}, "gps.rate_hz: expected a number"),
        ({"gps.rate_hz": -5.0}, "gps.rate_hz = -5: must be in"),
        ({"world.kind": "venus"}, "world.kind"),
        ({"world.rock_min_m": 2.0, "world.rock_max_m": 1.0}, "world.rock_min_m"),
    ],
)
def test_bad_scenarios_name_the_key(overrides, message):
    with pytest.raises(InvalidConfig, match=message):
        sim.Simulator("rockyard", seed=1, overrides=overrides)


def test_scenario_files_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[world\nkind = 1\n")
    with pytest.raises(BadFile, match="bad.toml"):
        sim.load_scenario(bad)
    with pytest.raises(BadFile, match="unknown scenario 'venus'"):
        sim.load_scenario("venus")
    typo = tmp_path / "typo.toml"
    typo.write_text("[imu]\nrate_hz = 50.0\n[gps]\nrat_hz = 2\n")
    with pytest.raises(InvalidConfig, match=r"typo.toml.*gps.rat_hz"):
        sim.Simulator(typo)


def test_cli_sim_records_an_mcap_that_carries_every_topic_and_the_truth(tmp_path):
    r = rascal(
        "sim",
        "--scenario",
        "rockyard",
        "--duration",
        "4",
        "--seed",
        "1",
        "--drive",
        "figure-eight",
        "--out",
        tmp_path,
    )
    assert r.returncode == 0, r.stderr
    assert "sim rockyard" in r.stderr  # progress
    with open(tmp_path / "log.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        counts = {
            summary.channels[k].topic: v
            for k, v in summary.statistics.channel_message_counts.items()
        }
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    assert topics["/gps"] == "foxglove.LocationFix"
    assert topics["/lidar/scan"] == "foxglove.LaserScan"
    assert topics["/camera/image"] == "foxglove.CompressedImage"  # JPEG (--raw-images: raw)
    assert topics["/ground_truth/pose"] == "foxglove.PoseInFrame"
    assert topics["/imu"] == "rascal.Imu" and topics["/wheels"] == "rascal.WheelEncoders"
    assert counts["/imu"] == 401 and counts["/lidar/scan"] == 161 and counts["/gps"] == 21
    assert counts["/camera/image"] == 21 and counts["/ground_truth/pose"] == 201
    assert counts["/ground_truth/velocity"] == 201
    assert float(metadata["datum"]["lat"]) == pytest.approx(29.5648)
    world = json.loads(attachments["world.json"])
    assert len(world["rocks"]) == 132 and world["heightmap"]["resolution"] == 0.1
    assert (tmp_path / "world.png").stat().st_size > 10_000
    assert (tmp_path / "camera.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "summary.json").read_text())["distance_m"] > 1.0


def test_cli_sim_and_config_errors_are_one_line(tmp_path):
    r = rascal("sim", "--scenario", "venus", "--out", tmp_path)
    assert (
        r.returncode != 0 and "Traceback" not in r.stderr and "unknown scenario 'venus'" in r.stderr
    )
    r = rascal("sim", "--drive", "zigzag", "--out", tmp_path)
    assert r.returncode != 0 and "unknown drive pattern" in r.stderr
    r = rascal("config")
    assert r.returncode == 0 and "gps.bias_sigma_m" in r.stdout and "Hz" in r.stdout
    r = rascal("config", "--scenario", "moon")
    assert "(default rockyard)" in r.stdout


def test_a_held_tilt_must_be_a_number_of_degrees():
    s = sim.Simulator("rockyard", seed=1)
    with pytest.raises(ValueError, match="hold_tilt"):
        s.hold_tilt(float("nan"))
    s.hold_tilt(12.0)
    batch = s.run(3.0)
    assert np.allclose(np.degrees(batch["scan_tilt"][-10:]), 12.0)
    s.hold_tilt(None)
    batch = s.run(3.5)
    assert np.ptp(batch["scan_tilt"]) > np.radians(5.0)  # sweeping again
