import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import data_dir

from rascal_nav import movingai
from rascal_nav.errors import BadFile

MAPS = ["arena2", "8room_000", "maze512-1-0", "random512-10-0", "Boston_0_1024"]
PER_MAP = 110  # 5 maps x 110 = 550 scenarios, spread over each file's buckets


@pytest.mark.parametrize("name", MAPS)
def test_published_optimal_lengths_are_reproduced(name):
    folder = data_dir("movingai")
    grid = movingai.read_map(folder / f"{name}.map")
    scenarios = movingai.read_scen(folder / f"{name}.map.scen")
    picked = [scenarios[i] for i in np.linspace(0, len(scenarios) - 1, PER_MAP).astype(int)]
    result = movingai.bench(grid, picked)
    assert result.scenarios == PER_MAP
    assert result.optimal == PER_MAP, result
    assert result.max_abs_error <= movingai.LENGTH_TOLERANCE


def test_reader_follows_the_benchmark_rules(tmp_path):
    path = tmp_path / "tiny.map"
    # CRLF line endings, every terrain letter.
    path.write_bytes(b"type octile\r\nheight 2\r\nwidth 6\r\nmap\r\n.GS@OT\r\nW.....\r\n")
    grid = movingai.read_map(path)
    assert grid.passable.tolist() == [
        [True, True, True, False, False, False],
        [False, True, True, True, True, True],
    ]
    assert grid.costmap.cells[0].tolist() == [0, 0, 0, 254, 254, 254]


@pytest.mark.parametrize(
    "content, message",
    [
        (b"type octile\nheight 2\nwidth 3\nmap\n...\n..\n", r"tiny.map:6: row has 2 cells"),
        (b"type octile\nheight 3\nwidth 3\nmap\n...\n...\n", r"header says 3 rows"),
        (b"type octile\nheight 1\nwidth 3\nmap\n.X.\n", r"unknown terrain 'X'"),
        (b"hello\n", r"no 'map' line"),
        (b"type octile\nheight two\nwidth 3\nmap\n", r"integer 'height'"),
    ],
)
def test_bad_maps_name_file_and_line(tmp_path, content, message):
    path = tmp_path / "tiny.map"
    path.write_bytes(content)
    with pytest.raises(BadFile, match=message):
        movingai.read_map(path)


def test_bad_scenarios_name_file_and_line(tmp_path):
    path = tmp_path / "a.scen"
    path.write_text("version 1\n0\ta.map\t3\t3\t0\t0\t2\t2\t2.8\n0\ta.map\t3\t3\tx\t0\t2\t2\t2.8\n")
    with pytest.raises(BadFile, match=r"a.scen:3"):
        movingai.read_scen(path)
    with pytest.raises(BadFile, match="no such file"):
        movingai.read_scen(tmp_path / "missing.scen")


def test_cli_bench_prints_exactly_one_json_object():
    folder = data_dir("movingai")
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rascal_nav.cli",
            "bench",
            "movingai",
            str(folder / "arena2.map"),
            str(folder / "arena2.map.scen"),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    result = json.loads(out.stdout)
    assert set(result) == {"scenarios", "optimal", "max_abs_error", "mean_ms", "median_ms"}
    assert result["scenarios"] == 910 and result["optimal"] == 910
    assert out.stdout.count("\n") == 1
