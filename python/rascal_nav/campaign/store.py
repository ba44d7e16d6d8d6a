"""A campaign's results as they finish: one SQLite file (`campaign.sqlite`, the standard
library's embedded database) in the campaign's folder, one row per mission keyed by
scenario, seed, variant and fault (and the duration, the keys it ran with and the code
that ran it, so that a changed campaign or a rebuilt navigator runs again). Each row is
committed when its mission ends, so an interruption at any point loses only the
missions that were running; `results.json` and `table.md` are written from it.

    sqlite3 runs/evaluation/campaign.sqlite \\
      "select scenario, fault, avg(rocks_collected) from missions group by 1, 2"
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from pathlib import Path

from rascal_nav.errors import BadFile

FILE = "campaign.sqlite"
#: Figures with a column of their own (for queries); every figure is in `result`.
FIGURES = (
    ("rocks_collected", "integer"), ("points", "integer"), ("contacts", "integer"),
    ("collisions", "integer"), ("tip_overs", "integer"), ("goals_reached", "integer"),
    ("goals_reachable", "integer"), ("distance_driven_m", "real"), ("wall_clock_s", "real"),
)  # fmt: skip
SCHEMA = f"""
create table if not exists missions (
    scenario text not null, seed integer not null, variant text not null,
    fault text not null, duration_s real not null, overrides text not null,
    code text not null, status text not null check (status in ('done', 'failed')),
    error text, finished_at real not null, run integer not null,
    {", ".join(f"{name} {kind}" for name, kind in FIGURES)},
    result text not null,
    primary key (scenario, seed, variant, fault, duration_s, overrides, code)
);
create table if not exists runs (
    id integer primary key, started_at real not null, finished_at real, pid integer,
    missions integer, todo integer, engine text, ended text
);
"""


class Store:
    def __init__(self, folder: Path):
        self.path = Path(folder) / FILE
        try:
            self.db = sqlite3.connect(self.path, timeout=30)
            self.db.execute("pragma journal_mode = wal")
            self.db.execute("pragma synchronous = normal")
            self.db.executescript(SCHEMA)
        except sqlite3.DatabaseError as e:
            raise BadFile(
                f"{self.path}: not a campaign store ({e}); choose another --out"
            ) from None
        self.run_id = None

    def begin(self, missions: int, todo: int, engine: str) -> int:
        with self.db:
            cur = self.db.execute(
                "insert into runs (started_at, pid, missions, todo, engine) values (?, ?, ?, ?, ?)",
                (time.time(), os.getpid(), missions, todo, engine),
            )
        self.run_id = cur.lastrowid
        return self.run_id

    def end(self, how: str) -> None:
        if self.run_id is not None:
            with self.db:
                self.db.execute(
                    "update runs set finished_at = ?, ended = ? where id = ?",
                    (time.time(), how, self.run_id),
                )

    def finished(self, code: str) -> dict:
        """(scenario, seed, variant, fault, duration_s, overrides) -> row, of this code."""
        rows = self.db.execute(
            "select scenario, seed, variant, fault, duration_s, overrides, result "
            "from missions where code = ?",
            (code,),
        )
        out = {}
        for sc, seed, variant, fault, duration, overrides, result in rows:
            try:
                record = json.loads(result)
            except ValueError:
                continue  # unreadable: not done, it runs again
            out[(sc, seed, variant, fault, duration, overrides)] = record
        return out

    def add(self, mission, code: str, record: dict) -> None:
        """One finished (or failed) mission, committed at once."""
        audit = record.get("audit") or {}
        figures = {
            "rocks_collected": record.get("rocks_collected"),
            "points": record.get("points"),
            "contacts": audit.get("contacts"),
            "collisions": record.get("collisions"),
            "tip_overs": audit.get("tip_overs"),
            "goals_reached": audit.get("goals_reached"),
            "goals_reachable": audit.get("goals_reachable"),
            "distance_driven_m": record.get("distance_driven_m"),
            "wall_clock_s": record.get("wall_clock_s"),
        }
        names = [name for name, _ in FIGURES]
        columns = (
            "scenario, seed, variant, fault, duration_s, overrides, code, status, error, "
            f"finished_at, run, {', '.join(names)}, result"
        )
        values = (
            mission.scenario, mission.seed, mission.variant, mission.fault, mission.duration_s,
            mission.overrides_json(), code, record["status"], record.get("error"), time.time(),
            self.run_id or 0, *(figures[n] for n in names), json.dumps(record),
        )  # fmt: skip
        with self.db:
            self.db.execute(
                f"insert or replace into missions ({columns}) values "
                f"({', '.join('?' * len(values))})",
                values,
            )

    def runs(self) -> list[dict]:
        rows = self.db.execute(
            "select id, started_at, finished_at, missions, todo, engine, ended "
            "from runs order by id"
        )
        keys = ("id", "started_at", "finished_at", "missions", "todo", "engine", "ended")
        return [dict(zip(keys, r, strict=True)) for r in rows]

    def mission_runs(self) -> dict:
        """(scenario, seed, variant, fault) -> the campaign run that produced its row."""
        rows = self.db.execute("select scenario, seed, variant, fault, run from missions")
        return {tuple(r[:4]): r[4] for r in rows}

    def close(self) -> None:
        self.db.close()
