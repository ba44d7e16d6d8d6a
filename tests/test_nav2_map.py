"""Nav2 map_server's YAML + PGM, read and written as nav2_map_server's map_io does, on
the format's documented examples (the Map Server docs' YAML; trinary, scale and raw;
negate; the thresholds), round trips exact, and `rascal plan` / `rascal map` on them."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import rascal
from PIL import Image

from rascal_nav import nav2_map
from rascal_nav.costmap_io import load_costmap
from rascal_nav.errors import BadFile

#: The Map Server documentation's example, with the free threshold that puts map_saver's
#: unknown grey (205: occupancy 50/255 = 0.196) exactly on it.
DOC_YAML = """image: {image}
mode: {mode}
resolution: 0.1
origin: [2.0, 3.0, 1.0]
negate: {negate}
occupied_thresh: 0.65
free_thresh: 0.196
"""


def write_map(tmp_path, pixels, mode="trinary", negate=0, image="map.pgm"):
    Image.fromarray(np.asarray(pixels, np.uint8), mode="L").save(tmp_path / image)
    yaml = tmp_path / "map.yaml"
    yaml.write_text(DOC_YAML.format(image=image, mode=mode, negate=negate))
    return yaml


# One row, top of the image = north: black, map_saver's unknown grey, white, mid grey.
SHADES = [[0, 205, 254, 128, 100]]


def test_trinary_as_map_server_reads_it(tmp_path):
    m = nav2_map.read(write_map(tmp_path, SHADES))
    # occupancy 1.0 > 0.65 -> 100; 0.196 is not < 0.196 -> unknown; 0.004 -> free;
    # 0.498 between -> unknown; 0.608 between -> unknown
    assert m.occupancy.tolist() == [[100, -1, 0, -1, -1]]
    assert (m.resolution, m.origin) == (0.1, (2.0, 3.0, 1.0))
    assert m.costs().tolist() == [[254, 255, 0, 255, 255]]


def test_scale_and_raw_and_negate(tmp_path):
    m = nav2_map.read(write_map(tmp_path, SHADES, mode="scale"))
    between = lambda shade: int(np.rint((1 - shade / 255 - 0.196) / (0.65 - 0.196) * 100))  # noqa: E731
    assert m.occupancy.tolist() == [[100, between(205), 0, between(128), between(100)]]
    assert m.costs()[0, 0] == 254 and m.costs()[0, 2] == 0
    raw = nav2_map.read(write_map(tmp_path, [[0, 50, 100, 101, 255]], mode="raw"))
    assert raw.occupancy.tolist() == [[0, 50, 100, -1, -1]]
    neg = nav2_map.read(write_map(tmp_path, SHADES, negate=1))
    # white is occupied: 205 is 0.80, 128 0.50, 100 0.39
    assert neg.occupancy.tolist() == [[0, 100, 100, -1, -1]]


def test_rows_flip_the_bottom_image_row_is_row_0(tmp_path):
    m = nav2_map.read(write_map(tmp_path, [[0, 0], [254, 254]]))  # top row black
    assert m.occupancy.tolist() == [[0, 0], [100, 100]]


def test_write_then_read_is_exact_and_matches_map_saver(tmp_path):
    rng = np.random.default_rng(3)
    costs = rng.choice(np.array([0, 0, 0, 254, 255, 90, 253], np.uint8), size=(40, 60))
    yaml, pgm = nav2_map.write(costs, 0.05, (-1.5, 2.0), tmp_path / "saved.yaml")
    assert pgm.read_bytes()[:2] == b"P5"
    info = nav2_map._parse_yaml(yaml)
    assert info["image"] == "saved.pgm" and info["mode"] == "trinary"
    assert info["free_thresh"] == 0.196  # map_saver's grey 205 must read back unknown
    pixels = np.asarray(Image.open(pgm))
    assert set(np.unique(pixels).tolist()) <= {0, 205, 254}
    back = nav2_map.read(yaml)
    # map_saver's trinary: occupancy <= 25 free, >= 65 occupied, the rest unknown.
    occ = nav2_map.occupancy_from_costs(costs).astype(int)
    expected = np.where(occ < 0, -1, np.where(occ <= 25, 0, np.where(occ >= 65, 100, -1)))
    assert np.array_equal(back.occupancy, expected)
    # and again: an exact fixed point, bytes included
    nav2_map.write(back.costs(), back.resolution, back.origin, tmp_path / "again.yaml")
    assert (tmp_path / "again.pgm").read_bytes() == pgm.read_bytes()
    for mode in ("scale", "raw"):
        y, _ = nav2_map.write(costs, 0.05, (0, 0), tmp_path / f"{mode}.yaml", mode=mode)
        m = nav2_map.read(y)
        assert np.array_equal(m.occupancy < 0, occ < 0)


def test_plan_reads_a_map_server_yaml(tmp_path):
    pixels = np.full((30, 40), 254, np.uint8)
    pixels[:, 20] = 0  # a wall ...
    pixels[25:, 20] = 254  # ... with a gap at the bottom of the image: rows 0-4 of the grid
    yaml = write_map(tmp_path, pixels)
    c = load_costmap(yaml)
    assert c.resolution == 0.1 and tuple(c.origin) == (2.0, 3.0)
    assert c.cells[0, 20] == 0 and c.cells[29, 20] == 254
    r = rascal("plan", yaml, "--start", "15,5", "--goal", "15,35", "--out", tmp_path / "p")
    assert r.returncode == 0, r.stderr
    plan = json.loads((tmp_path / "p" / "plan.json").read_text())
    assert min(row for row, _col in plan["cells"]) <= 4  # through the gap


def test_a_map_saver_png_is_not_read_as_costs(tmp_path):
    Image.fromarray(np.array([[0, 205, 254]], np.uint8), mode="L").save(tmp_path / "m.png")
    with pytest.raises(BadFile, match="map_saver"):
        load_costmap(tmp_path / "m.png")


def test_bad_yaml_names_the_problem(tmp_path):
    yaml = tmp_path / "bad.yaml"
    yaml.write_text("image: none.pgm\nresolution: -1\norigin: [0, 0, 0]\n")
    with pytest.raises(BadFile, match="resolution"):
        nav2_map.read(yaml)
    yaml.write_text("resolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(BadFile, match="'image'"):
        nav2_map.read(yaml)
    yaml.write_text("image: none.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(BadFile, match="no such file"):
        nav2_map.read(yaml)
