import json

import numpy as np
import pytest
from conftest import rascal
from PIL import Image

import rascal_nav
from rascal_nav.costmap_io import load_costmap, save_costmap


def assert_one_line_error(result, fragment):
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], result.stderr


def test_plan_npy_writes_png_and_json(tmp_path):
    cells = np.zeros((40, 60), np.uint8)
    cells[10:30, 30] = 254
    save_costmap(rascal_nav.Costmap(cells, 0.1, (5.0, 5.0)), tmp_path / "map.npy")
    out = tmp_path / "out"
    r = rascal(
        "plan",
        tmp_path / "map.npy",
        "--start",
        "20,5",
        "--goal",
        "20,55",
        "--out",
        out,
        "--shorten",
    )
    assert r.returncode == 0, r.stderr
    result = json.loads((out / "plan.json").read_text())
    expected = rascal_nav.plan(cells, (20, 5), (20, 55), resolution=0.1)
    assert result["cost"] == pytest.approx(expected.cost)
    assert result["resolution"] == 0.1 and result["origin"] == [5.0, 5.0]
    # Given geometry wins over the sidecar.
    assert load_costmap(tmp_path / "map.npy", resolution=0.5).resolution == 0.5
    assert load_costmap(tmp_path / "map.npy").origin == (5.0, 5.0)
    assert result["cells"][0] == [20, 5] and result["cells"][-1] == [20, 55]
    assert result["shortened"]["cost"] <= expected.cost
    with Image.open(out / "plan.png") as image:
        assert image.size[0] > 300


def test_plan_png_is_north_up(tmp_path):
    image = np.zeros((20, 30), np.uint8)
    image[0, :] = 254  # the top image row is the costmap's last (northern) row
    Image.fromarray(image).save(tmp_path / "map.png")
    costmap = load_costmap(tmp_path / "map.png")
    assert (costmap.cells[-1] == 254).all() and (costmap.cells[0] == 0).all()
    r = rascal(
        "plan", tmp_path / "map.png", "--start", "0,0", "--goal", "18,29", "--out", tmp_path / "o"
    )
    assert r.returncode == 0, r.stderr
    r = rascal(
        "plan", tmp_path / "map.png", "--start", "0,0", "--goal", "19,29", "--out", tmp_path / "o"
    )
    assert_one_line_error(r, "goal (19, 29) is not traversable")


def test_shipped_demo_costmap_plans(tmp_path):
    r = rascal(
        "plan",
        "python/rascal_nav/data/rockyard_costmap.png",
        "--start",
        "30,30",
        "--goal",
        "370,370",
        "--out",
        tmp_path,
    )
    assert r.returncode == 0, r.stderr
    result = json.loads((tmp_path / "plan.json").read_text())
    assert result["resolution"] == 0.05
    assert 20 < result["length_m"] < 40


def test_bad_input_gets_one_line_and_nonzero_exit(tmp_path):
    assert_one_line_error(
        rascal("plan", tmp_path / "none.npy", "--start", "0,0", "--goal", "1,1", "--out", tmp_path),
        "no such file",
    )
    (tmp_path / "junk.png").write_bytes(b"not a png at all")
    assert_one_line_error(
        rascal("plan", tmp_path / "junk.png", "--start", "0,0", "--goal", "1,1", "--out", tmp_path),
        "not a readable PNG",
    )
    np.save(tmp_path / "f.npy", np.zeros((4, 4)))
    assert_one_line_error(
        rascal("plan", tmp_path / "f.npy", "--start", "0,0", "--goal", "1,1", "--out", tmp_path),
        "2-D uint8",
    )
    cells = np.zeros((4, 4), np.uint8)
    cells[1, 1] = 254
    np.save(tmp_path / "m.npy", cells)
    assert_one_line_error(
        rascal("plan", tmp_path / "m.npy", "--start", "1,1", "--goal", "2,2", "--out", tmp_path),
        "start (1, 1) is not traversable",
    )
    assert_one_line_error(
        rascal("plan", tmp_path / "m.npy", "--start", "9,9", "--goal", "2,2", "--out", tmp_path),
        "outside the 4 x 4 costmap",
    )
    r = rascal("plan", tmp_path / "m.npy", "--start", "one,two", "--goal", "2,2", "--out", tmp_path)
    assert r.returncode == 2 and "expected ROW,COL" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "bad.map").write_text("type octile\nheight 2\nwidth 2\nmap\n..\n.\n")
    assert_one_line_error(
        rascal("plan", tmp_path / "bad.map", "--start", "0,0", "--goal", "1,1", "--out", tmp_path),
        "bad.map:6",
    )
