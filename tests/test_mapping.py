"""Mapping: inflation against scipy, accuracy against the simulator's true world, the
`rascal map` command, and clear errors."""

import json

import numpy as np
import pytest
from conftest import rascal
from scipy import ndimage

from rascal_nav import errors
from rascal_nav.mapping import Mapper, evaluate, inflate


def scipy_inflation(cells, resolution, inscribed, radius, scaling):
    """Nav2's formula over scipy's exact Euclidean distance transform (an independent
    computation; radii compared with a nanometre of slack, as ours)."""
    d = ndimage.distance_transform_edt(cells != 254) * resolution
    factor = np.exp(-scaling * (d - inscribed))
    graded = np.where(d <= radius + 1e-9, (252 * factor).astype(np.uint8), 0)
    inflated = np.where(d == 0, 254, np.where(d <= inscribed + 1e-9, 253, graded)).astype(np.uint8)
    out = np.maximum(cells, inflated)
    unknown = cells == 255
    out[unknown] = np.where(inflated[unknown] >= 253, inflated[unknown], 255)
    return out


@pytest.mark.parametrize("seed", range(8))
def test_inflation_equals_scipy_cell_for_cell(seed):
    rng = np.random.default_rng(seed)
    rows, cols = rng.integers(20, 300, 2)
    cells = rng.integers(0, 253, (rows, cols)).astype(np.uint8)
    cells[rng.random((rows, cols)) < rng.uniform(0.001, 0.05)] = 254
    cells[rng.random((rows, cols)) < 0.1] = 255
    resolution = float(rng.choice([0.05, 0.1, 0.2]))
    inscribed, radius = sorted(rng.uniform(0.0, 1.2, 2))
    scaling = float(rng.uniform(1, 20))
    ours = inflate(cells, resolution, inscribed, radius, scaling)
    expected = scipy_inflation(cells, resolution, inscribed, radius, scaling)
    np.testing.assert_array_equal(ours, expected)


@pytest.mark.parametrize("scenario", ["rockyard", "mars", "moon"])
def test_maps_match_the_true_world(scenario):
    """The Scan state at three random spots per scenario (four headings, a still sweep at
    each, true poses): every sweep and the global map find the rocks taller than the
    clearance, what they call an obstacle is one, hardly any ground is taken for one,
    and crater walls and rims are flagged."""
    result = evaluate(scenario, locations=3)
    g, s = result["global"], result["per_sweep"]
    print(f"\n{scenario}: global {g}\nper sweep {s}")
    assert g["counts"]["ground_cells"] > 50_000
    for m in (g, s):
        if m["counts"]["rock_cells_seen"] >= 20:
            assert m["rock_recall"] >= 0.95
        if m["counts"]["obstacle_cells"] >= 20:
            assert m["precision"] >= 0.9
        assert m["lethal_precision"] >= 0.8
        assert m["ground_false_obstacle"] <= 0.02
        if m["counts"]["hazard_cells_seen"] >= 20:
            # Missed: dune faces just over 20 degrees that the planes put just under.
            assert m["hazard_recall"] >= 0.75


@pytest.mark.parametrize("scenario", ["rockyard", "mars", "moon"])
def test_maps_taken_on_the_move_match_the_true_world(scenario):
    """Sweeps taken while the rover drives a figure of eight (true poses, every scan at
    its own): they find the rocks and hardly take ground for obstacles; their lethal
    cells are less often a hazard than a standing sweep's far out (docs/benchmarks.md,
    issue 17's 0.9 not yet met on mars and moon)."""
    result = evaluate(scenario, locations=2, moving=True)
    g, s = result["global"], result["per_sweep"]
    print(f"\n{scenario} moving: global {g}\nper sweep {s}")
    assert result["moving"] and s["counts"]["seen_cells"] > 20_000
    for m in (g, s):
        if m["counts"]["rock_cells_seen"] >= 20:
            assert m["rock_recall"] >= 0.9
        assert m["lethal_precision"] >= 0.7
        assert m["ground_false_obstacle"] <= 0.02


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sim")
    r = rascal("sim", "--duration", "30", "--drive", "lawnmower", "--out", folder, "--quiet")
    assert r.returncode == 0, r.stderr
    return folder / "log.mcap"


def test_rascal_map_writes_figures_costmap_and_a_foxglove_grid(sim_log, tmp_path):
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    r = rascal("map", sim_log, "--out", tmp_path, "--goal", "6,3", "--pose", "truth", "--quiet")
    assert r.returncode == 0, r.stderr
    for name in ("points.png", "costmap.png", "inflated.png"):
        assert (tmp_path / name).stat().st_size > 20_000, name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["sweeps"] >= 8 and summary["plan"]["length_m"] > 3.0
    assert summary["per_sweep_vs_truth"]["ground_false_obstacle"] < 0.02
    cells = np.load(tmp_path / "costmap.npy")
    info = json.loads((tmp_path / "costmap.json").read_text())
    assert list(cells.shape) == info["shape"] and info["frame"] == "map"
    assert (cells == 254).any() and (cells == 253).any() and (cells < 253).mean() > 0.3
    topics, grid = {}, None
    with (tmp_path / "log.mcap").open("rb") as f:
        reader = make_reader(f)
        decode = DecoderFactory()
        for schema, channel, message in reader.iter_messages():
            topics[channel.topic] = schema.name if schema else None
            if channel.topic == "/map/costmap":
                grid = decode.decoder_for(channel.message_encoding, schema)(message.data)
        assert {a.name for a in reader.iter_attachments()} >= {"world.json", "world.npz"}
    assert topics["/map/costmap"] == "foxglove.Grid"
    assert topics["/map/points"] == "foxglove.PointCloud"
    assert {"/imu", "/lidar/scan", "/ground_truth/pose"} <= set(topics)
    assert grid.column_count == cells.shape[1] and grid.data == cells.tobytes()


def test_mapping_errors_are_clear(tmp_path, sim_log):
    m = Mapper(10, 10, 0.1, (0.0, 0.0))
    poses = np.array([[1.0, 0, 0, 0, 0, 0, 0], [0.0, 0, 0, 0, 0, 0, 0]])
    tilts = np.array([[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(errors.MappingInputError, match="pose stream"):
        m.integrate(np.array([0.5]), np.ones((1, 5)), (0, 0.1, 0.1, 30), tilts, poses)
    with pytest.raises(errors.InvalidConfig, match="clearance_m"):
        Mapper(10, 10, 0.1, (0.0, 0.0), clearance_m=-1.0)
    with pytest.raises(errors.InvalidConfig, match="inflation_radius"):
        inflate(np.zeros((3, 3), np.uint8), 0.1, 0.3, float("nan"))
    no_lidar = tmp_path / "nolidar.toml"
    no_lidar.write_text('[world]\nkind = "rockyard"\n[lidar]\nenabled = false\n')
    r = rascal("sim", "--scenario", no_lidar, "--duration", "5", "--out", tmp_path / "s", "--quiet")
    assert r.returncode == 0, r.stderr
    r = rascal("map", tmp_path / "s" / "log.mcap", "--out", tmp_path / "map")
    assert r.returncode != 0 and "lidar" in r.stderr.lower() and "Traceback" not in r.stderr
