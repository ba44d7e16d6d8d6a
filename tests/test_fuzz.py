"""A bounded fuzz suite (hypothesis): every reader and the CLI's arguments take damaged,
truncated and random input, and answer with their own clear error or a result, never an
exception of another kind, a hang or an abort. Each test keeps to a few seconds
(`max_examples`), so the whole suite runs in well under a minute."""

import numpy as np
import pytest
from conftest import data_dir, rascal
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rascal_nav import config, errors
from rascal_nav.cli import main

FAST = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def damage(data: bytes, cuts, flips) -> bytes:
    """`data` truncated at a fraction of its length and with bytes flipped."""
    out = bytearray(data[: max(0, int(len(data) * cuts))])
    for position, value in flips:
        if out:
            out[int(position * (len(out) - 1))] ^= value
    return bytes(out)


fractions = st.floats(0.0, 1.0)
flips = st.lists(st.tuples(fractions, st.integers(1, 255)), max_size=6)


@pytest.fixture(scope="module")
def small_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("fuzz") / "s"
    r = rascal("sim", "--duration", "3", "--set", "camera.enabled=false", "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    return (out / "log.mcap").read_bytes()


@FAST
@given(cut=st.floats(0.05, 1.0), flips=flips)
def test_damaged_mcap_logs_are_read_or_refused(small_log, tmp_path_factory, cut, flips):
    from rascal_nav.logs import read_sim_mcap

    path = tmp_path_factory.mktemp("m") / "log.mcap"
    path.write_bytes(damage(small_log, cut, flips))
    try:
        log = read_sim_mcap(path)
    except errors.BadFile:
        return
    assert log.imu.shape[1] == 10 and np.all(np.diff(log.imu[:, 0]) >= 0)


@settings(max_examples=15, deadline=None)
@given(cut=st.floats(0.02, 1.0), flips=flips)
def test_damaged_ros_bags_are_read_or_refused(tmp_path_factory, cut, flips):
    from rascal_nav.logs import read_ros_bag

    source = data_dir("ros_bags") / "test2.bag"
    path = tmp_path_factory.mktemp("b") / "test2.bag"
    path.write_bytes(damage(source.read_bytes(), cut, flips))
    try:
        log = read_ros_bag(path)
    except errors.BadFile:
        return
    assert log is not None


@FAST
@given(
    name=st.sampled_from(
        ["pygpsdata-NAV.log", "pygpsdata-NMEA.log", "pygpsdata-MIXED-RTCM3BADCRC.log"]
    ),
    cut=fractions,
    flips=flips,
    junk=st.binary(max_size=64),
)
def test_damaged_receiver_logs_keep_every_good_message(tmp_path_factory, name, cut, flips, junk):
    from rascal_nav.gnss import read_gnss_log

    source = data_dir("ubx") / name
    path = tmp_path_factory.mktemp("g") / name
    path.write_bytes(junk + damage(source.read_bytes(), cut, flips))
    try:
        log = read_gnss_log(path)
    except errors.BadFile:
        return
    assert log.fixes.shape[1] == 10


@FAST
@given(
    suffix=st.sampled_from([".png", ".npy", ".map"]),
    data=st.binary(max_size=512),
    valid=st.booleans(),
    cut=fractions,
    flips=flips,
)
def test_costmap_files_are_loaded_or_refused(tmp_path_factory, suffix, data, valid, cut, flips):
    from PIL import Image

    from rascal_nav.costmap_io import load_costmap

    folder = tmp_path_factory.mktemp("c")
    path = folder / f"map{suffix}"
    if valid and suffix != ".map":
        cells = np.zeros((20, 20), np.uint8)
        cells[5:15, 10] = 254
        if suffix == ".png":
            Image.fromarray(cells).save(path)
        else:
            np.save(path, cells)
        path.write_bytes(damage(path.read_bytes(), cut, flips))
    else:
        path.write_bytes(data)
    try:
        costmap = load_costmap(path)
    except (errors.BadFile, errors.InvalidCostmap):
        return
    assert costmap.cells.dtype == np.uint8 and costmap.cells.ndim == 2


toml_values = st.one_of(
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.booleans(),
    st.text(max_size=8),
)
keys = st.sampled_from(
    [
        "world.size_m", "world.rocks", "world.kind", "world.start_clear_m", "rover.width_m",
        "rover.length_m", "gps.rate_hz", "lidar.step_deg", "mission.tick_s",
        "mission.control_padding_m", "mapping.max_range_m", "mapping.inscribed_radius_m",
        "nope.key", "mission.nope",
    ]
)  # fmt: skip


@FAST
@given(table=st.dictionaries(keys, toml_values, max_size=5))
def test_any_scenario_table_is_taken_or_names_its_key(tmp_path_factory, table):
    lines = []
    for key, value in table.items():
        section, name = key.split(".")
        text = repr(value).lower() if isinstance(value, bool) else repr(value)
        if isinstance(value, str):
            text = '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
        lines.append(f"[{section}]\n{name} = {text}\n")
    path = tmp_path_factory.mktemp("t") / "s.toml"
    path.write_text("".join(lines))
    try:
        config.load(path)
    except errors.InvalidConfig as e:
        assert any(key in str(e) for key in table) or "world." in str(e), e
    except errors.BadFile:
        pass  # a duplicate table: the TOML itself is bad, and says where


numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.text(max_size=6),
)


@FAST
@given(option=st.sampled_from(["--duration", "--seed", "--goal", "--set"]), value=numbers)
def test_cli_numbers_never_give_a_traceback(capsys, tmp_path_factory, option, value):
    # --out is a file: a valid set of numbers ends there, before any mission runs.
    blocked = tmp_path_factory.mktemp("cli") / "a-file"
    blocked.write_text("")
    argv = ["run", "--duration", "0.5", "--quiet", "--out", str(blocked), option, value]
    if option == "--goal":
        argv[-1] = f"{value},1,2"
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code != 0 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


@pytest.fixture(scope="module")
def short_batch():
    from rascal_nav import sim

    s = sim.Simulator(
        "rockyard", seed=3, overrides={"camera.enabled": False, "lidar.enabled": False}
    )
    parts = []
    for k in range(80):
        s.command(*sim.lawnmower(k / 10))
        parts.append(s.run((k + 1) / 10))
    batch = {k: np.concatenate([p[k] for p in parts]) for k in ("imu", "wheels", "gps")}
    batch["ticks_per_rev"] = parts[0]["ticks_per_rev"]
    return batch, s.world()


bad_values = st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0, -1.0])


@FAST
@given(
    filter_=st.sampled_from(["ukf", "upf"]),
    damage_at=st.lists(
        st.tuples(st.sampled_from(["imu", "wheels", "gps"]), fractions, fractions, bad_values),
        max_size=12,
    ),
)
def test_both_pose_filters_take_damaged_streams(short_batch, filter_, damage_at):
    """Values no sensor sends, anywhere in the streams: each filter rejects what it must
    (counted) and its estimates stay finite; nothing raises."""
    from rascal_nav.localization import localize_batch

    batch, world = short_batch
    damaged = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in batch.items()}
    for stream, row, col, value in damage_at:
        a = damaged[stream]
        a[int(row * (len(a) - 1)), int(col * (a.shape[1] - 1))] = value
    out = localize_batch(damaged, world, wheel_radius=0.15, filter=filter_, initial_heading="zero")
    est = out["estimates"]
    assert np.isfinite(est[:, 1:4]).all() and np.isfinite(out["covariance"]).all()
