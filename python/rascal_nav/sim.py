"""The simulated rock yard, from Python: build a world from a scenario, command the
rover, read its sensors.

    >>> from rascal_nav import sim
    >>> s = sim.Simulator("rockyard", seed=1, overrides={"camera.enabled": False})
    >>> s.command(0.4, 0.0)
    >>> batch = s.run(1.0)
    >>> batch["imu"].shape, batch["gps"].shape
    ((101, 10), (6, 10))

Columns: truth (t, x, y, z, roll, pitch, yaw, vx, vy, vz, p, q, r), imu (t, gyro xyz,
accel xyz, mag xyz or NaN), wheels (t, left ticks, right ticks), gps (t, status 0/2/3,
lat, lon, alt, h_acc, v_acc, ground speed, course clockwise from north [deg], sats);
scan_t, scan_tilt and scan_ranges (one row per scan); images: (t, H x W x 3) pairs.
"""

from __future__ import annotations

import csv
import math
import tomllib
from pathlib import Path

import numpy as np

from rascal_nav import _core
from rascal_nav.errors import BadFile, InvalidConfig

#: The built-in scenarios ship inside the package (an installed wheel finds them).
SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"


def scenario_names() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _scenario_path(scenario: str | Path) -> Path:
    path = Path(scenario)
    if path.suffix != ".toml":
        path = SCENARIO_DIR / f"{scenario}.toml"
        if not path.exists():
            raise BadFile(
                f"unknown scenario {str(scenario)!r}; built-in ones: {', '.join(scenario_names())}"
            )
    return path


def _scenario_table(scenario: str | Path) -> tuple[Path, dict]:
    path = _scenario_path(scenario)
    try:
        return path, tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise BadFile(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise BadFile(f"{path}: {e}") from None


#: The scenario table of timed operator goals (not simulator parameters).
OPERATOR_GOALS = "operator_goals"


def load_scenario(scenario: str | Path) -> dict:
    """Flattened `section.key -> value` overrides from a scenario name or a TOML path."""
    _, data = _scenario_table(scenario)
    data = {k: v for k, v in data.items() if k != OPERATOR_GOALS}
    flat: dict = {}

    def walk(prefix: str, table: dict) -> None:
        for key, value in table.items():
            name = f"{prefix}.{key}" if prefix else key
            if isinstance(value, dict):
                walk(name, value)
            else:
                flat[name] = value

    walk("", data)
    return flat


def operator_goals(scenario: str | Path) -> list[tuple[float, float, float]]:
    """The scenario's timed operator goals, `[[operator_goals]]` tables of `t_s` (mission
    clock), `x_m`, `y_m` (world frame), as (t, x, y) in time order."""
    path, data = _scenario_table(scenario)
    goals = data.get(OPERATOR_GOALS, [])
    if not isinstance(goals, list):
        raise InvalidConfig(f"{path}: {OPERATOR_GOALS} must be an array of tables [[...]]")
    out = []
    for k, goal in enumerate(goals):
        where = f"{path}: {OPERATOR_GOALS}[{k}]"
        if not isinstance(goal, dict):
            raise InvalidConfig(f"{where}: expected a table of t_s, x_m, y_m, got {goal!r}")
        unknown = sorted(set(goal) - {"t_s", "x_m", "y_m"})
        if unknown:
            raise InvalidConfig(f"{where}: unknown key '{unknown[0]}' (keys: t_s, x_m, y_m)")
        row = []
        for key in ("t_s", "x_m", "y_m"):
            value = goal.get(key)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise InvalidConfig(f"{where}.{key}: expected a finite number, got {value!r}")
            row.append(float(value))
        if row[0] < 0:
            raise InvalidConfig(f"{where}.t_s: the mission clock starts at 0, got {row[0]}")
        out.append(tuple(row))
    return sorted(out)


def simulator_keys(flat: dict) -> dict:
    """The simulator's keys of a flattened table (not the navigator's `mapping.*` and
    `mission.*`, which `rascal_nav.config` checks)."""
    from rascal_nav.config import is_navigator_key

    return {k: v for k, v in flat.items() if not is_navigator_key(k)}


def params(scenario: str | Path | None = None, overrides: dict | None = None) -> list[dict]:
    """Every simulator parameter (key, unit, doc, default, value, min, max) for a scenario."""
    merged = {**(load_scenario(scenario) if scenario else {}), **(overrides or {})}
    return _core.scenario_params(simulator_keys(merged))


class Simulator:
    """A seeded world and rover. Same scenario and seed: the same streams, bit for bit."""

    def __init__(
        self, scenario: str | Path = "rockyard", seed: int = 0, overrides: dict | None = None
    ):
        self.scenario = scenario
        self.seed = int(seed)
        self.overrides = simulator_keys({**load_scenario(scenario), **(overrides or {})})
        try:
            self._core = _core.Simulator(self.overrides, self.seed)
        except InvalidConfig as e:
            raise InvalidConfig(f"scenario {str(scenario)!r}: {e}") from None

    @property
    def time(self) -> float:
        return self._core.time

    @property
    def odometer(self) -> float:
        return self._core.odometer

    def command(self, v: float, omega: float) -> None:
        """Drive at v [m/s] and omega [rad/s] until the next command (or the timeout)."""
        self._core.command(float(v), float(omega))

    def hold_tilt(self, deg: float | None) -> None:
        """From now on the LIDAR's servo holds the tilt `deg` [deg] (None: sweeps again)."""
        self._core.hold_tilt(None if deg is None else float(deg))

    def run(self, t_end: float) -> dict:
        """Advances to t_end [s]; returns every message since the last call, per topic."""
        return self._core.run(float(t_end))

    def world(self) -> dict:
        return self._core.world()

    def rover(self) -> dict:
        return self._core.rover()

    def project(self, x: float, y: float, z: float):
        return self._core.project(x, y, z)

    def collect(self, rock_id: int):
        return self._core.collect(int(rock_id))


# Drive patterns: t [s] -> (v [m/s], omega [rad/s]).


def straight(t: float) -> tuple[float, float]:
    return 0.4, 0.0


def figure_eight(t: float) -> tuple[float, float]:
    # Two 3 m circles, one each way (a lap is 2 pi r / v = 47 s).
    lap = 2 * math.pi * 3.0 / 0.4
    return 0.4, (0.4 / 3.0) * (1 if (t % (2 * lap)) < lap else -1)


def lawnmower(t: float) -> tuple[float, float]:
    # 15 m legs joined by half turns of 2 m radius.
    leg, turn = 15.0 / 0.4, math.pi * 2.0 / 0.4
    k, phase = divmod(t, leg + turn)
    if phase < leg:
        return 0.4, 0.0
    return 0.4, (0.4 / 2.0) * (1 if int(k) % 2 == 0 else -1)


PATTERNS = {"straight": straight, "figure-eight": figure_eight, "lawnmower": lawnmower}


def command_file(path: str | Path):
    """A CSV of `t, v, omega` rows (header optional): each command holds until the next."""
    path = Path(path)
    rows = []
    try:
        with path.open() as f:
            for n, row in enumerate(csv.reader(f), start=1):
                if not row or row[0].strip().startswith("#"):
                    continue
                try:
                    rows.append(tuple(float(v) for v in row[:3]))
                except ValueError:
                    if n == 1:
                        continue  # header
                    raise BadFile(f"{path}:{n}: expected t, v, omega numbers, got {row}") from None
    except FileNotFoundError:
        raise BadFile(f"{path}: no such file") from None
    if not rows:
        raise BadFile(f"{path}: no commands")
    times = np.array([r[0] for r in rows])

    def pattern(t: float) -> tuple[float, float]:
        i = int(np.searchsorted(times, t, side="right")) - 1
        return (0.0, 0.0) if i < 0 else rows[i][1:3]

    return pattern


def drive_pattern(name: str):
    if name in PATTERNS:
        return PATTERNS[name]
    if Path(name).exists() or name.endswith(".csv"):
        return command_file(name)
    raise BadFile(f"unknown drive pattern {name!r}: use {', '.join(PATTERNS)} or a CSV file")
