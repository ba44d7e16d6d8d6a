"""A package that installs: the wheel, built as a user builds it, in a fresh venv with
nothing but its declared dependencies (and the ros2 extra), runs each command once from
outside the repository (the scenarios and data ship inside it)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run(args, cwd, **kw):
    r = subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True, **kw)
    assert r.returncode == 0, f"{args}:\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
    return r


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    work = tmp_path_factory.mktemp("package")
    maturin = Path(sys.executable).with_name("maturin")
    if not maturin.exists():
        pytest.skip("maturin is not installed beside this interpreter (make build installs it)")
    env = {**os.environ, "VIRTUAL_ENV": str(Path(sys.executable).parents[1])}
    run(
        [maturin, "build", "--release", "--quiet", "--out", work / "dist"],
        ROOT,
        env=env,
        timeout=1800,
    )
    wheel = next((work / "dist").glob("rascal_nav-*.whl"))
    run([sys.executable, "-m", "venv", work / "venv"], work, timeout=300)
    pip = work / "venv" / "bin" / "pip"
    run([pip, "install", "--quiet", f"{wheel}[ros2]"], work, timeout=1800)
    return work


def test_every_command_runs_from_the_installed_wheel(installed):
    w = installed
    rascal = w / "venv" / "bin" / "rascal"
    python = w / "venv" / "bin" / "python"
    where = run(
        [
            python,
            "-c",
            "import rascal_nav, pathlib; print(pathlib.Path(rascal_nav.__file__).parent)",
        ],
        w,
    )
    package = Path(where.stdout.strip())
    assert ROOT not in package.parents, "imported the checkout, not the wheel"
    run([rascal, "config", "--scenario", "moon"], w)
    run([rascal, "plan", package / "data" / "rockyard_costmap.png", "--start", "30,30",
         "--goal", "350,340", "--out", w / "plan"], w)  # fmt: skip
    run([rascal, "sim", "--scenario", "mars", "--duration", "8", "--out", w / "sim", "--quiet"], w)
    run([rascal, "localize", w / "sim" / "log.mcap", "--out", w / "loc"], w)
    run([rascal, "map", w / "sim" / "log.mcap", "--out", w / "map", "--quiet"], w)
    run([rascal, "run", "--duration", "15", "--out", w / "run", "--quiet"], w)
    run([rascal, "export", "ros2", w / "run" / "log.mcap", "--out", w / "bag"], w)
    run([rascal, "localize", w / "bag", "--out", w / "bagloc"], w)
    run([rascal, "evaluate", "--scenarios", "moon", "--seeds", "1", "--duration", "10",
         "--jobs", "1", "--out", w / "eval", "--quiet"], w)  # fmt: skip
    for command in ("drive", "ros2-mission", "bench"):
        run([rascal, command, "--help"], w)
    for f in ("map/map.yaml", "run/summary.json", "loc/trajectory.tum", "eval/table.md"):
        assert (w / f).stat().st_size > 0, f
