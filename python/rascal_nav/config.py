"""One configuration for a run: the scenario's simulator keys (`world.*`, `rover.*`,
the sensors), the mapping's (`mapping.*`) and the navigator's (`mission.*`), from the
built-in defaults, a scenario file's tables and `--set KEY=VALUE` overrides, in that
order. Every key is declared once in Rust with its unit, meaning and range, and is
checked there; a bad one is an `InvalidConfig` that names it.

    >>> from rascal_nav import config
    >>> c = config.load("rockyard", {"rover.width_m": 1.2})
    >>> c.robot.width_m, c["mapping.resolution_m"], c["mission.control_padding_m"]
    (1.2, 0.1, 0.15)

The rover's size and clearance are the robot model's alone (`rover.*`): the mapping's
footprint keys are derived from it, never set apart from it.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from rascal_nav import _core
from rascal_nav.errors import InvalidConfig

#: Key groups that belong to the navigator, not the simulator.
NAVIGATOR_GROUPS = ("mapping", "mission")
#: Mapping keys that are the robot model's: what they are derived from.
DERIVED = {
    "mapping.clearance_m": "rover.clearance_m",
    "mapping.inscribed_radius_m": (
        "rover.width_m (the navigator adds its padding, mission.control_padding_*)"
    ),
}


def is_navigator_key(key: str) -> bool:
    return key.split(".", 1)[0] in NAVIGATOR_GROUPS


def parse_set(text: str) -> tuple[str, object]:
    """`KEY=VALUE` with VALUE as in a TOML file (a number, true/false, a quoted string;
    a bare word is a string)."""
    key, sep, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if not sep or not key or not value:
        raise InvalidConfig(f"--set {text!r}: expected KEY=VALUE, e.g. rover.width_m=1.2")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    if isinstance(parsed, float) and not math.isfinite(parsed):
        raise InvalidConfig(f"{key} = {value}: must be a finite number")
    if isinstance(parsed, dict | list):
        raise InvalidConfig(f"{key} = {value}: expected a single value")
    return key, parsed


def parse_sets(texts) -> dict:
    return dict(parse_set(t) for t in texts or ())


@dataclass(frozen=True)
class Config:
    """Every key of a run with its value, and the robot model built from `rover.*`."""

    scenario: str | Path
    #: What the scenario file and the overrides set (key -> value).
    overrides: dict
    #: Every key's row: key, unit, doc, default, value, min, max.
    rows: list = field(repr=False)

    def __getitem__(self, key: str):
        return self.values[key]

    @functools.cached_property
    def values(self) -> dict:
        return {r["key"]: r["value"] for r in self.rows}

    @property
    def sim_overrides(self) -> dict:
        """What the simulator is built with."""
        return {k: v for k, v in self.overrides.items() if not is_navigator_key(k)}

    def group(self, name: str) -> dict:
        """One group's values, keys without the group's name."""
        prefix = f"{name}."
        return {k[len(prefix) :]: v for k, v in self.values.items() if k.startswith(prefix)}

    @functools.cached_property
    def robot(self):
        return _core.RobotModel(self.values)


def load(scenario: str | Path = "rockyard", overrides: dict | None = None, *, scenario_file=True):
    """The scenario's keys (with `scenario_file`, its file's tables), then `overrides`."""
    from rascal_nav import sim

    flat = {**(sim.load_scenario(scenario) if scenario_file else {}), **(overrides or {})}
    for key, source in DERIVED.items():
        if key in flat:
            raise InvalidConfig(f"{key}: the robot model's; set {source} instead")
    sim_keys = {k: v for k, v in flat.items() if not is_navigator_key(k)}
    nav_keys = {k: v for k, v in flat.items() if is_navigator_key(k)}
    rows = list(_core.scenario_params(sim_keys))
    rows += list(_core.mapping_params(nav_keys))
    rows += list(_core.navigator_params(nav_keys))
    known = {r["key"] for r in rows}
    for key in nav_keys:
        if key not in known:  # a bare `mission = ...` (each group checks its own keys)
            raise InvalidConfig(f"unknown key '{key}'")
    # The mapping's footprint keys are the robot model's, set before the config is made.
    robot = _core.RobotModel({r["key"]: r["value"] for r in rows})
    default = _core.RobotModel()
    derived = {
        "mapping.clearance_m": robot.clearance_m,
        "mapping.inscribed_radius_m": robot.inscribed_radius_m,
    }
    for r in rows:
        if r["key"] in derived:
            r["value"] = derived[r["key"]]
            r["doc"] = f"{r['doc']} (from {DERIVED[r['key']]})"
        elif r["key"] == "mapping.inflation_radius_m" and r["key"] not in flat:
            # Unless set, it reaches as far past this rover's corners as the default
            # does past the default rover's.
            grown = robot.circumscribed_radius_m - default.circumscribed_radius_m
            r["value"] = r["default"] + grown
    return Config(scenario, flat, rows)
