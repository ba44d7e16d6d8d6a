"""The mission report: `runs/<name>/report.html`, one page a crew reads after a run.

Built from the run's summary.json and its PNGs alone (`rascal report RUN_DIR` builds it
again): the map with the path, goals and rocks; the states timeline; the localization's
error over time (against the truth where the robot is simulated); rocks found against
rocks collected; each goal and how it ended; the timings. The pictures are inlined as
data URIs and the page has no script, font or style from elsewhere: it opens offline,
and it can be mailed as one file.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

from rascal_nav import outputs
from rascal_nav.errors import InvalidConfig

#: The pictures the page shows, in its order, with their captions.
FIGURES = (
    ("map.png", "The map in the mission's frame: the rover's path (blue), the truth (black), "
     "target rocks in their colours (collected ones ringed), goals by outcome."),
    ("states.png", "The state machine over the mission clock."),
    ("localization.png", "Localization error over time: the pose filter's position and "
     "heading against the simulator's truth (grey: Scan)."),
)  # fmt: skip

STYLE = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1000px;
       color: #1d2327; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { margin-top: 1.6em; font-size: 1.2em; }
.sub { color: #5b6770; } img { max-width: 100%; border: 1px solid #d0d7de; }
table { border-collapse: collapse; margin: 0.6em 0; } td, th { padding: 3px 10px;
        border-bottom: 1px solid #e5e9ec; text-align: left; }
th { background: #f3f5f7; } .num { text-align: right; font-variant-numeric: tabular-nums; }
.tiles { display: flex; flex-wrap: wrap; gap: 10px; }
.tile { border: 1px solid #d0d7de; border-radius: 6px; padding: 8px 14px; min-width: 120px; }
.tile b { display: block; font-size: 1.4em; } .bad { color: #b42318; } .good { color: #067647; }
figcaption { color: #5b6770; font-size: 0.9em; }
"""


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def _num(value, digits: int = 1, unit: str = "") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}{unit}" if isinstance(value, float) else f"{value}{unit}"


def _table(header, rows, numeric=()) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    body = "".join(
        "<tr>"
        + "".join(
            f'<td class="num">{_e(c)}</td>' if k in numeric else f"<td>{_e(c)}</td>"
            for k, c in enumerate(row)
        )
        + "</tr>"
        for row in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _figure(folder: Path, name: str, caption: str) -> str:
    path = folder / name
    if not path.is_file():
        return f"<p class='sub'>({_e(name)} was not written for this run.)</p>"
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (
        f'<figure><img alt="{_e(name)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{_e(caption)}</figcaption></figure>"
    )


def _goal_rows(goals) -> list:
    rows = []
    for g in goals:
        took = g.get("t_end", None)
        took = took - g["t_given"] if isinstance(took, (int, float)) else None
        rows.append(
            (
                g.get("id", ""),
                g.get("kind", ""),
                g.get("source", ""),
                f"({g['x']:.1f}, {g['y']:.1f})",
                _num(g.get("t_given"), 1, " s"),
                g.get("outcome", ""),
                _num(took, 1, " s"),
                g.get("reason", "") or "",
            )
        )
    return rows


def render(summary: dict, folder: Path) -> str:
    """The page for `summary` (a mission's summary.json), its PNGs read from `folder`."""
    s = summary
    audit = s.get("audit") or {}
    contacts = audit.get("contacts", s.get("collisions", 0))
    tips = audit.get("tip_overs", s.get("tip_overs", 0))
    reached, reachable = audit.get("goals_reached"), audit.get("goals_reachable")
    loc = s.get("localization_error_m") or {}
    tiles = [
        ("rocks collected", f"{s.get('rocks_collected', 0)} of {s.get('rocks_seen', 0)} seen", ""),
        ("points", s.get("points", 0), ""),
        ("distance driven", _num(s.get("distance_driven_m"), 0, " m"), ""),
        ("contacts (truth)", contacts, "bad" if contacts else "good"),
        ("tip-overs (truth)", tips, "bad" if tips else "good"),
        (
            "reachable goals reached",
            f"{reached}/{reachable}" if reachable is not None else "-",
            "",
        ),
        ("localization RMSE", _num(loc.get("rmse"), 2, " m"), ""),
    ]
    tiles_html = "".join(
        f'<div class="tile {cls}"><b>{_e(v)}</b>{_e(k)}</div>' for k, v, cls in tiles
    )
    name = f"{s.get('scenario', 'mission')} seed {s.get('seed', '?')}"
    sub = (
        f"{_num(s.get('mission_clock_s'), 0, ' s')} of mission clock in "
        f"{_num(s.get('wall_clock_s'), 1, ' s')} of wall clock"
    )
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>rascal-nav report: {_e(name)}</title><style>{STYLE}</style></head><body>",
        f"<h1>Mission report: {_e(name)}</h1><p class='sub'>{_e(sub)}</p>",
        f"<div class='tiles'>{tiles_html}</div>",
    ]
    degraded = s.get("degraded") or []
    if degraded:
        rows = [(d.get("condition", ""), _num(d.get("from_s"), 1, " s"),
                 _num(d.get("to_s"), 1, " s") if d.get("to_s") is not None else "the end",
                 d.get("detail", "") or "") for d in degraded]  # fmt: skip
        header = ("condition", "from", "to", "detail")
        parts.append("<h2>What degraded</h2>" + _table(header, rows, numeric=(1, 2)))
    parts.append("<h2>Map</h2>" + _figure(folder, *FIGURES[0]))
    parts.append("<h2>States</h2>" + _figure(folder, *FIGURES[1]))
    in_states = s.get("time_in_states_s") or {}
    if in_states:
        rows = sorted(((k, f"{v:.1f} s") for k, v in in_states.items()), key=lambda r: r[0])
        parts.append(_table(("state", "time"), rows, numeric=(1,)))
    parts.append("<h2>Localization</h2>" + _figure(folder, *FIGURES[2]))
    frame = s.get("map_frame_error_m") or {}
    parts.append(
        _table(
            ("error against the truth", "RMSE", "max"),
            [
                ("pose filter", _num(loc.get("rmse"), 2, " m"), _num(loc.get("max"), 2, " m")),
                (
                    "map frame (what the mission drove by)",
                    _num(frame.get("rmse"), 2, " m"),
                    _num(frame.get("max"), 2, " m"),
                ),
            ],  # fmt: skip
            numeric=(1, 2),
        )
    )
    collected = s.get("collected") or []
    parts.append(
        f"<h2>Rocks</h2><p>{s.get('rocks_seen', 0)} target rocks seen, "
        f"{s.get('rocks_collected', 0)} collected ({s.get('points', 0)} points).</p>"
    )
    if collected:
        rows = [(c.get("rock", ""), c.get("colour", ""), _num(c.get("t"), 1, " s"),
                 c.get("points", "")) for c in collected]  # fmt: skip
        parts.append(_table(("rock", "colour", "collected at", "points"), rows, numeric=(2, 3)))
    goals = s.get("goals") or []
    parts.append(f"<h2>Goals ({len(goals)})</h2>")
    if goals:
        header = ("id", "kind", "source", "where", "given", "outcome", "took", "why")
        parts.append(_table(header, _goal_rows(goals), numeric=(4, 6)))
    missed = audit.get("reachable_goals_missed") or s.get("reachable_goals_missed") or []
    if missed:
        parts.append(f"<p class='bad'>Reachable and not reached: {_e(missed)}</p>")
    timings = s.get("timings_ms") or {}
    rows = [(k.replace("_ms", ""), _num(v.get("median"), 2, " ms"), _num(v.get("max"), 2, " ms"),
             v.get("count", "")) for k, v in timings.items()]  # fmt: skip
    latency = s.get("latency_ms") or {}
    if latency:
        rows.append(("sensor to command (p50 / p99)", _num(latency.get("p50"), 2, " ms"),
                     _num(latency.get("p99"), 2, " ms"), ""))  # fmt: skip
    parts.append("<h2>Timings</h2>" + _table(("what", "median", "max", "count"), rows, (1, 2, 3)))
    parts.append(
        "<p class='sub'>Built from summary.json and the run's PNGs by rascal-nav "
        "(<code>rascal report RUN_DIR</code>).</p></body></html>"
    )
    return "\n".join(parts)


def write_report(folder) -> Path:
    """Writes `folder`/report.html from `folder`/summary.json and its PNGs."""
    folder = Path(folder)
    path = folder / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except FileNotFoundError:
        raise InvalidConfig(f"{folder}: no summary.json (is it a `rascal run` folder?)") from None
    except json.JSONDecodeError as e:
        raise InvalidConfig(f"{path}: not JSON ({e})") from None
    if not isinstance(summary, dict) or "goals" not in summary:
        raise InvalidConfig(f"{path}: not a mission summary (no 'goals')")
    out = folder / "report.html"
    with outputs.atomic(out) as tmp:
        Path(tmp).write_text(render(summary, folder))
    return out
