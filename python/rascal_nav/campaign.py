"""Seeded missions in bulk, each audited against the true world (rascal_nav.audit):
what issue 6 is checked by. Missions run in parallel processes, one per core; each
finished mission is reported on stderr.

    rascal evaluate --scenarios rockyard mars moon --seeds 20 --duration 600
"""

from __future__ import annotations

import functools
import json
import os
import signal
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from rascal_nav.errors import BadFile
from rascal_nav.outputs import write_json, write_text


def one(scenario: str, seed: int, duration_s: float, overrides: dict | None = None) -> dict:
    """One mission and its audit, as plain data (it crosses a process boundary)."""
    from rascal_nav import audit, mission

    config = mission.mission_config(scenario, overrides)
    r = mission.run(scenario, seed, duration_s, config=config)
    params = config.values
    s = r.summary
    # r.world is the world as the mission found it, every rock in place.
    checked = audit.audit(r.world, params, r.trajectory, s["goals"])
    keep = (
        "rocks_seen", "rocks_collected", "points", "distance_driven_m", "collisions",
        "tip_overs", "moves_into_own_lethal_cells", "moves_into_own_lethal_cells_by_state",
        "map_frame_error_m",
        "moves_into_own_lethal_cells_at", "plans_by_margin",
        "guard_stops_by_state", "time_in_states_s", "localization_error_m", "timings_ms",
        "wall_clock_s", "robot", "latency_ms",
    )  # fmt: skip
    failed = [
        {k: g.get(k) for k in ("id", "kind", "x", "y", "t_given", "t_end", "reason")}
        for g in s["goals"]
        if g.get("reachable") and g["outcome"] != "reached"
    ]
    return (
        {"scenario": scenario, "seed": seed, "duration_s": duration_s}
        | {"overrides": dict(overrides or {}), "code": code_fingerprint()}
        | {k: s[k] for k in keep}
        | {"audit": checked, "reachable_goals_missed": failed}
    )


def _key(r: dict) -> tuple:
    """What makes two missions the same one: the same scenario, seed, duration and
    overrides, run by the same code."""
    return (
        r["scenario"],
        r["seed"],
        r["duration_s"],
        json.dumps(r.get("overrides") or {}, sort_keys=True),
        r.get("code"),
    )


@functools.cache
def code_fingerprint() -> str:
    """A hash of the package's Python files and its Rust extension: a campaign resumed
    after the code changed runs its missions again rather than mix old results in."""
    import hashlib

    import rascal_nav

    package = Path(rascal_nav.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(package.glob("*.py")) + sorted(package.glob("_core*.so")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _quiet_worker() -> None:
    # Ctrl-C is the parent's to handle: it stops the queue and ends the workers, whose
    # SIGTERM ends them at once (not the CLI's handler, inherited by the fork).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def run(
    scenarios,
    seeds,
    duration_s: float,
    jobs: int | None = None,
    progress=True,
    overrides=None,
    folder: Path | None = None,
) -> list[dict]:
    """Every (scenario, seed) mission, in parallel; results in (scenario, seed) order.
    With `folder`, results.json there is kept up to date as each mission ends, and the
    missions it already holds (same scenario, seed, duration and overrides) are not run
    again: an interrupted campaign resumes. Ctrl-C stops the queue, ends the running
    missions and keeps the finished ones."""  # fmt: skip
    overrides = dict(overrides or {})
    work = [(sc, seed) for sc in scenarios for seed in seeds]
    wanted = {
        _key(
            {
                "scenario": sc,
                "seed": seed,
                "duration_s": duration_s,
                "overrides": overrides,
                "code": code_fingerprint(),
            }
        ): (
            sc,
            seed,
        )
        for sc, seed in work
    }
    done = {}
    if folder is not None and (folder / "results.json").exists():
        try:
            for r in json.loads((folder / "results.json").read_text()):
                done[_key(r)] = r
        except (ValueError, KeyError, TypeError) as e:
            raise BadFile(
                f"{folder / 'results.json'}: not a campaign's results ({e}); choose another --out"
            ) from None
    out = [r for k, r in done.items() if k in wanted]
    todo = [(sc, seed) for k, (sc, seed) in wanted.items() if k not in done]
    if out and progress:
        print(f"resuming {folder}: {len(out)} of {len(work)} missions done", file=sys.stderr)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))
    t0 = time.perf_counter()
    pool = ProcessPoolExecutor(jobs, initializer=_quiet_worker)
    try:
        futures = {
            pool.submit(one, sc, seed, duration_s, overrides): (sc, seed) for sc, seed in todo
        }
        for k, f in enumerate(as_completed(futures), len(out) + 1):
            r = f.result()
            out.append(r)
            if folder is not None:
                write_results(out, folder)
            if progress:
                a = r["audit"]
                print(
                    f"[{k}/{len(work)} {time.perf_counter() - t0:5.0f} s] {r['scenario']} seed "
                    f"{r['seed']}: {r['rocks_collected']} rocks, goals {a['goals_reached']}/"
                    f"{a['goals_reachable']}, contacts {a['contacts']}, own-lethal "
                    f"{r['moves_into_own_lethal_cells']}, {r['wall_clock_s']:.1f} s",
                    file=sys.stderr,
                    flush=True,
                )
    except BaseException:
        # Interrupted: nothing queued starts, the running missions end now.
        running = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in running:
            process.terminate()
        raise
    pool.shutdown()
    order = {key: k for k, key in enumerate(work)}
    return sorted(out, key=lambda r: order[(r["scenario"], r["seed"])])


COLUMNS = (
    "| scenario | missions | collisions (truth / reported) | tip-overs | into own lethal cells "
    "| reachable goals reached | rocks / 10 min | points / 10 min | wall s per 10 min "
    "| plan ms (median / max) | control ms (median) |"
)


def table(results: list[dict]) -> str:
    """The markdown table of docs/benchmarks.md, a row per scenario."""
    lines = [COLUMNS, "|" + "---|" * (COLUMNS.count("|") - 1)]
    for scenario in dict.fromkeys(r["scenario"] for r in results):
        rows = [r for r in results if r["scenario"] == scenario]
        per10 = [600.0 / r["duration_s"] for r in rows]
        contacts = sum(r["audit"]["contacts"] for r in rows)
        reported = sum(r["collisions"] for r in rows)
        tips = sum(r["audit"]["tip_overs"] for r in rows)
        lethal = sum(r["moves_into_own_lethal_cells"] for r in rows)
        reached = sum(r["audit"]["goals_reached"] for r in rows)
        reachable = sum(r["audit"]["goals_reachable"] for r in rows)
        share = f"{reached}/{reachable} ({100 * reached / reachable:.1f}%)" if reachable else "-"
        rocks = statistics.mean(r["rocks_collected"] * k for r, k in zip(rows, per10, strict=True))
        points = statistics.mean(r["points"] * k for r, k in zip(rows, per10, strict=True))
        wall = statistics.mean(r["wall_clock_s"] * k for r, k in zip(rows, per10, strict=True))
        plan_median = statistics.median(_timings(rows, "plan_ms", "median"))
        plan = f"{plan_median:.1f} / {max(_timings(rows, 'plan_ms', 'max')):.1f}"
        control = statistics.median(_timings(rows, "control_ms", "median"))
        lines.append(
            f"| {scenario} | {len(rows)} | {contacts} / {reported} | {tips} | {lethal} | {share} "
            f"| {rocks:.1f} | {points:.1f} | {wall:.1f} | {plan} | {control:.2f} |"
        )
    return "\n".join(lines)


def _timings(rows: list[dict], key: str, what: str) -> list[float]:
    """One timing statistic of every mission that has it ([0] when none does)."""
    return [r["timings_ms"][key][what] for r in rows if key in r["timings_ms"]] or [0.0]


def write_results(results: list[dict], folder: Path) -> None:
    write_json(folder / "results.json", results)


def write(results: list[dict], folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    write_results(results, folder)
    write_text(folder / "table.md", table(results) + "\n")
