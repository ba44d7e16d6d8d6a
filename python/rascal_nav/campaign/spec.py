"""A campaign: scenarios x seeds x variants x faults, its duration and the outputs it
keeps, from a TOML file, from flags, or from both (flags win). Every mission's keys are
checked before the first one runs; a bad file gets an error naming the key.

    # campaign.toml
    [campaign]
    scenarios = ["rockyard", "mars"]
    seeds = 10              # seeds 1..10 (first_seed = 1), or a list: [3, 7, 11]
    duration_s = 600
    faults = ["none", "gps-dropout", "my-storm"]   # built in (faults.FAULTS) or below
    keep = ["trajectory"]   # besides the store: "summary", "trajectory" per mission

    [set]                   # every mission (as --set)
    "mission.rescan_distance_m" = 2.0

    [variants.baseline]     # none given: one variant, "baseline", with no keys
    [variants.fast]
    "rover.max_speed_mps" = 0.7

    [faults.my-storm]       # a fault of one's own: simulator keys
    "gps.multipath_per_min" = 6.0
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from rascal_nav.campaign import faults as fault_catalogue
from rascal_nav.errors import InvalidConfig

SCENARIOS = ("rockyard", "mars", "moon")
#: What a mission may keep besides its row in the store.
KEEP = ("summary", "trajectory")
CAMPAIGN_KEYS = {
    "scenarios", "seeds", "first_seed", "duration_s", "faults", "variants", "keep", "jobs",
}  # fmt: skip
TABLES = {"campaign", "set", "variants", "faults"}


@dataclass(frozen=True)
class Mission:
    """One mission of a campaign. `overrides` are every key it runs with: the
    campaign's, its variant's, then its fault's."""

    scenario: str
    seed: int
    variant: str
    fault: str
    duration_s: float
    overrides: dict = field(hash=False, compare=False)

    @property
    def key(self) -> tuple:
        return (self.scenario, self.seed, self.variant, self.fault)

    @property
    def label(self) -> str:
        extra = "".join(
            f" {w}" for w in (self.variant, self.fault) if w not in ("baseline", "none")
        )
        return f"{self.scenario} seed {self.seed}{extra}"

    def overrides_json(self) -> str:
        return json.dumps(self.overrides, sort_keys=True)


@dataclass
class Campaign:
    scenarios: list = field(default_factory=lambda: list(SCENARIOS))
    seeds: list = field(default_factory=lambda: list(range(1, 21)))
    duration_s: float = 600.0
    sets: dict = field(default_factory=dict)
    variants: dict = field(default_factory=lambda: {"baseline": {}})
    faults: list = field(default_factory=lambda: ["none"])
    custom_faults: dict = field(default_factory=dict)
    keep: tuple = ()
    jobs: int | None = None
    source: str = "flags"

    def missions(self) -> list[Mission]:
        out = []
        for scenario in self.scenarios:
            for variant, variant_keys in self.variants.items():
                for fault in self.faults:
                    keys = fault_catalogue.fault_keys(fault, self.duration_s, self.custom_faults)
                    overrides = {**self.sets, **variant_keys, **keys}
                    for seed in self.seeds:
                        out.append(
                            Mission(scenario, seed, variant, fault, self.duration_s, overrides)
                        )
        return out

    def check(self) -> None:
        """Every mission's configuration loaded once per (scenario, variant, fault): a
        bad key is found before any mission runs, named with where it came from."""
        from rascal_nav import mission

        if not math.isfinite(self.duration_s) or self.duration_s <= 0:
            raise InvalidConfig(f"{self.source}: duration_s = {self.duration_s}: must be > 0")
        seen = set()
        for m in self.missions():
            what = (m.scenario, m.variant, m.fault)
            if what in seen:
                continue
            seen.add(what)
            try:
                mission.mission_config(m.scenario, m.overrides)
            except InvalidConfig as e:
                where = f"variant {m.variant!r}, fault {m.fault!r}, scenario {m.scenario!r}"
                raise InvalidConfig(f"{self.source}: {where}: {e}") from None


def _fail(source: str, key: str, why: str):
    raise InvalidConfig(f"{source}: {key}: {why}")


def _flat_table(source: str, name: str, table) -> dict:
    """A table of `--set`-style keys ("group.key" = value, or nested group tables)."""
    if not isinstance(table, dict):
        _fail(source, name, 'expected a table of keys, e.g. "rover.width_m" = 1.2')
    out = {}
    for key, value in table.items():
        if isinstance(value, dict):  # [variants.fast.rover] width_m = 1.2
            for inner, v in _flat_table(source, f"{name}.{key}", value).items():
                out[f"{key}.{inner}"] = v
        elif isinstance(value, list):
            _fail(source, f"{name}.{key}", "expected a single value")
        else:
            out[key] = value
    return out


def load(path: str | Path) -> Campaign:
    """A campaign file. Errors name the file and the key."""
    path = Path(path)
    source = str(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InvalidConfig(f"{source}: no such campaign file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise InvalidConfig(f"{source}: not TOML ({e})") from None
    for table in data:
        if table not in TABLES:
            _fail(source, table, f"unknown table (expected {', '.join(sorted(TABLES))})")
    head = data.get("campaign", {})
    if not isinstance(head, dict):
        _fail(source, "campaign", "expected a table")
    for key in head:
        if key not in CAMPAIGN_KEYS:
            _fail(
                source,
                f"campaign.{key}",
                f"unknown key (expected {', '.join(sorted(CAMPAIGN_KEYS))})",
            )
    c = Campaign(source=source)
    if "scenarios" in head:
        c.scenarios = _strings(source, "campaign.scenarios", head["scenarios"])
    first = head.get("first_seed", 1)
    if not isinstance(first, int) or isinstance(first, bool) or first < 0:
        _fail(source, "campaign.first_seed", f"{first!r}: expected a whole number >= 0")
    if "seeds" in head:
        c.seeds = _seeds(source, head["seeds"], first)
    elif "first_seed" in head:
        c.seeds = list(range(first, first + 20))
    if "duration_s" in head:
        d = head["duration_s"]
        if (
            isinstance(d, bool)
            or not isinstance(d, int | float)
            or not (d > 0 and math.isfinite(d))
        ):
            _fail(source, "campaign.duration_s", f"{d!r}: expected a positive number of seconds")
        c.duration_s = float(d)
    if "jobs" in head:
        j = head["jobs"]
        if isinstance(j, bool) or not isinstance(j, int) or j < 1:
            _fail(source, "campaign.jobs", f"{j!r}: expected a whole number >= 1")
        c.jobs = j
    if "keep" in head:
        c.keep = tuple(_strings(source, "campaign.keep", head["keep"]))
        for k in c.keep:
            if k not in KEEP:
                _fail(source, "campaign.keep", f"{k!r}: expected any of {', '.join(KEEP)}")
    c.sets = _flat_table(source, "set", data.get("set", {}))
    if "variants" in data:
        if not isinstance(data["variants"], dict) or not data["variants"]:
            _fail(source, "variants", "expected [variants.NAME] tables")
        c.variants = {
            str(name): _flat_table(source, f"variants.{name}", keys)
            for name, keys in data["variants"].items()
        }
    if "faults" in data:
        if not isinstance(data["faults"], dict):
            _fail(source, "faults", "expected [faults.NAME] tables")
        c.custom_faults = {
            str(name): _flat_table(source, f"faults.{name}", keys)
            for name, keys in data["faults"].items()
        }
    if "faults" in head:
        c.faults = _strings(source, "campaign.faults", head["faults"])
    elif c.custom_faults:
        c.faults = ["none", *c.custom_faults]
    for name in c.faults:
        if name not in fault_catalogue.FAULTS and name not in c.custom_faults:
            known = ", ".join([*fault_catalogue.FAULTS, *c.custom_faults])
            _fail(source, "campaign.faults", f"{name!r}: not a fault ({known})")
    return c


def _strings(source: str, key: str, value) -> list[str]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        _fail(source, key, f"{value!r}: expected a list of names")
    if len(set(value)) != len(value):
        _fail(source, key, f"{value!r}: a name given twice")
    return list(value)


def _seeds(source: str, value, first: int) -> list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            _fail(source, "campaign.seeds", f"{value}: expected at least 1 mission per cell")
        return list(range(first, first + value))
    if (
        isinstance(value, list)
        and value
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value)
        and len(set(value)) == len(value)
    ):
        return list(value)
    _fail(source, "campaign.seeds", f"{value!r}: expected a count or a list of distinct seeds >= 0")
