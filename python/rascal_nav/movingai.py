"""MovingAI grid benchmark files (Sturtevant, movingai.com): ``.map`` and ``.scen``.

Passability follows the benchmark's own rules: ``.`` and ``G`` are passable
terrain, ``S`` (swamp) is passable from terrain, ``@``, ``O`` and ``T`` are
blocked. ``W`` (water) is "traversable, but not passable from terrain": no path
between two terrain cells can use it, so for the benchmark's scenarios (which
start and end on terrain) it is exactly equivalent to a blocked cell.
Scenario lengths are for 8-connected moves of cost 1 and sqrt(2) with no corner
cutting; x is the column and y the row, origin at the top left.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile
from rascal_nav.planning import Costmap, Planner

PASSABLE = frozenset(".GS")
BLOCKED = frozenset("@OTW")
#: Absolute tolerance on published lengths: they are rounded about 1.5e-7 below exact.
LENGTH_TOLERANCE = 1e-5


@dataclass(frozen=True)
class GridMap:
    """A MovingAI map: ``passable[row, col]`` and its costmap (0 free, 254 lethal)."""

    name: str
    passable: np.ndarray

    @property
    def costmap(self) -> Costmap:
        cells = np.where(self.passable, 0, 254).astype(np.uint8)
        return Costmap(cells, 1.0, (0.0, 0.0))


@dataclass(frozen=True)
class Scenario:
    bucket: int
    map_name: str
    start: tuple[int, int]  # (row, col)
    goal: tuple[int, int]  # (row, col)
    optimal_length: float


def _lines(path: Path) -> list[str]:
    try:
        text = Path(path).read_text(encoding="ascii", errors="strict")
    except FileNotFoundError:
        raise BadFile(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BadFile(f"{path}: cannot read: {e}") from None
    # Some published maps have CRLF line endings.
    return text.replace("\r", "").split("\n")


def read_map(path: str | Path) -> GridMap:
    """Reads a ``.map`` file. Raises BadFile naming the file and line on malformed input."""
    path = Path(path)
    lines = _lines(path)
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip() != "map":
        line = lines[i].strip()
        if line:
            key, _, value = line.partition(" ")
            header[key] = value.strip()
        i += 1
        if i > 10:
            raise BadFile(f"{path}: no 'map' line in the header (is this a MovingAI .map file?)")
    if i >= len(lines):
        raise BadFile(f"{path}: no 'map' line in the header (is this a MovingAI .map file?)")
    try:
        height, width = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise BadFile(f"{path}: header needs integer 'height' and 'width', got {header}") from None
    if header.get("type", "octile") != "octile":
        raise BadFile(f"{path}: map type {header['type']!r} is not 'octile'")
    body = lines[i + 1 :]
    while body and not body[-1]:
        body.pop()  # the file's final newline
    rows = body[:height]
    if len(rows) < height:
        raise BadFile(f"{path}: header says {height} rows, file has {len(rows)}")
    passable = np.zeros((height, width), dtype=bool)
    for r, row in enumerate(rows):
        if len(row) != width:
            raise BadFile(f"{path}:{i + 2 + r}: row has {len(row)} cells, header says {width}")
        unknown = set(row) - PASSABLE - BLOCKED
        if unknown:
            raise BadFile(f"{path}:{i + 2 + r}: unknown terrain {''.join(sorted(unknown))!r}")
        passable[r] = np.frombuffer(row.encode(), dtype=np.uint8) == ord(".")
        for letter in "GS":
            if letter in row:
                passable[r] |= np.frombuffer(row.encode(), dtype=np.uint8) == ord(letter)
    return GridMap(path.name, passable)


def read_scen(path: str | Path) -> list[Scenario]:
    """Reads a ``.scen`` file (version 1). Raises BadFile naming the file and line."""
    path = Path(path)
    lines = _lines(path)
    if not lines or not lines[0].startswith("version"):
        raise BadFile(f"{path}:1: expected 'version 1', got {lines[0][:40]!r}")
    scenarios = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) != 9:
            raise BadFile(f"{path}:{n}: expected 9 tab-separated fields, got {len(fields)}")
        try:
            bucket = int(fields[0])
            sx, sy, gx, gy = (int(v) for v in fields[4:8])
            length = float(fields[8])
        except ValueError as e:
            raise BadFile(f"{path}:{n}: {e}") from None
        scenarios.append(Scenario(bucket, fields[1], (sy, sx), (gy, gx), length))
    return scenarios


@dataclass(frozen=True)
class BenchResult:
    scenarios: int
    optimal: int
    max_abs_error: float
    mean_ms: float
    median_ms: float

    def as_dict(self) -> dict:
        return {
            "scenarios": self.scenarios,
            "optimal": self.optimal,
            "max_abs_error": self.max_abs_error,
            "mean_ms": self.mean_ms,
            "median_ms": self.median_ms,
        }


def bench(grid: GridMap, scenarios: list[Scenario], progress=None) -> BenchResult:
    """Plans every scenario (8-connected, no corner cutting, cost = length) and compares
    each cost with the published optimal length. ``progress(done, total)`` is called as
    it goes."""
    costmap = grid.costmap
    planner = Planner(cost_weight=0.0, lethal=253, unknown_cost=None)
    errors, times = [], []
    for i, s in enumerate(scenarios):
        t0 = time.perf_counter()
        plan = planner.plan(costmap, s.start, s.goal)
        times.append(time.perf_counter() - t0)
        errors.append(abs(plan.cost - s.optimal_length))
        if progress is not None:
            progress(i + 1, len(scenarios))
    errors_a = np.asarray(errors)
    times_ms = np.asarray(times) * 1e3
    return BenchResult(
        scenarios=len(scenarios),
        optimal=int((errors_a <= LENGTH_TOLERANCE).sum()),
        max_abs_error=float(errors_a.max()) if len(errors_a) else 0.0,
        mean_ms=float(times_ms.mean()) if len(times_ms) else 0.0,
        median_ms=float(np.median(times_ms)) if len(times_ms) else 0.0,
    )
