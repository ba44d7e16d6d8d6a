"""Campaigns: seeded missions in bulk, each audited against the true world
(rascal_nav.audit), over scenarios x seeds x variants x faults (campaign.spec). They run
in a local process pool over every core, or as Ray tasks on a cluster (`--ray`, the
optional `ray` extra); each finished mission goes into the folder's store at once
(campaign.store), so an interrupted campaign run again skips what is done.

    rascal evaluate --scenarios rockyard mars moon --seeds 20 --duration 600
    rascal evaluate campaign.toml --out runs/faults --ray auto
"""

from __future__ import annotations

import functools
import json
import os
import signal
import statistics
import sys
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from rascal_nav.campaign.spec import Campaign, Mission
from rascal_nav.outputs import write_json, write_text

__all__ = ["Campaign", "Mission", "one", "run", "run_campaign", "table", "write"]

#: summary.json's figures a campaign row keeps at its top level (all are in "summary").
KEEP_FIGURES = (
    "rocks_seen", "rocks_collected", "points", "distance_driven_m", "collisions",
    "tip_overs", "moves_into_own_lethal_cells", "moves_into_own_lethal_cells_by_state",
    "map_frame_error_m", "moves_into_own_lethal_cells_at", "plans_by_margin",
    "guard_stops_by_state", "time_in_states_s", "localization_error_m", "timings_ms",
    "wall_clock_s", "robot", "latency_ms", "degraded",
)  # fmt: skip


def one(m: Mission, keep: tuple = ()) -> dict:
    """One mission and its audit, as plain data (it crosses a process boundary)."""
    from rascal_nav import audit, mission

    config = mission.mission_config(m.scenario, m.overrides)
    r = mission.run(m.scenario, m.seed, m.duration_s, config=config)
    s = r.summary
    # r.world is the world as the mission found it, every rock in place.
    checked = audit.audit(
        r.world, config.values, r.trajectory, s["goals"], sim_tip_overs=s["tip_overs"]
    )
    failed = [
        {k: g.get(k) for k in ("id", "kind", "x", "y", "t_given", "t_end", "reason")}
        for g in s["goals"]
        if g.get("reachable") and g["outcome"] != "reached"
    ]
    record = (
        _identity(m)
        | {"status": "done", "code": code_fingerprint()}
        | {k: s.get(k) for k in KEEP_FIGURES}
        | {"audit": checked, "reachable_goals_missed": failed, "summary": s}
    )
    if "trajectory" in keep:
        record["trajectory"] = r.trajectory  # written by the campaign's process
    return record


def _identity(m: Mission) -> dict:
    return {
        "scenario": m.scenario, "seed": m.seed, "variant": m.variant, "fault": m.fault,
        "duration_s": m.duration_s, "overrides": dict(m.overrides),
    }  # fmt: skip


def one_recorded(m: Mission, keep: tuple = ()) -> dict:
    """`one`, with a crash recorded (its error and where) rather than raised: the
    campaign goes on."""
    try:
        return one(m, keep)
    except Exception as e:  # noqa: BLE001 - any mission's failure is data for the campaign
        where = traceback.extract_tb(e.__traceback__)[-1]
        return _identity(m) | {
            "status": "failed",
            "code": code_fingerprint(),
            "error": f"{type(e).__name__}: {e} (at {Path(where.filename).name}:{where.lineno})",
        }


@functools.cache
def code_fingerprint() -> str:
    """A hash of the package's Python files and its Rust extension: a campaign resumed
    after the code changed runs its missions again rather than mix old results in."""
    import hashlib

    import rascal_nav

    package = Path(rascal_nav.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")) + sorted(package.glob("_core*.so")):
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _quiet_worker() -> None:
    # Ctrl-C is the parent's to handle: it stops the queue and ends the workers, whose
    # SIGTERM ends them at once (not the CLI's handler, inherited by the fork).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _done_key(m: Mission) -> tuple:
    return (m.scenario, m.seed, m.variant, m.fault, m.duration_s, m.overrides_json())


def run_campaign(
    campaign: Campaign,
    folder: Path | None = None,
    *,
    jobs: int | None = None,
    ray: str | None = None,
    progress: bool = True,
    retry_failed: bool = False,
) -> list[dict]:
    """Every mission of `campaign`, in parallel; records in the campaign's order. With
    `folder`, each finished mission is committed to its store and the missions it holds
    (same key, keys and code; failed ones too unless `retry_failed`) are not run
    again. Ctrl-C stops the queue, ends the running missions and keeps the finished."""
    from rascal_nav.campaign.store import Store
    from rascal_nav.progress import CampaignProgress

    missions = campaign.missions()
    code = code_fingerprint()
    store = Store(folder) if folder is not None else None
    done = store.finished(code) if store else {}
    if retry_failed:
        done = {k: r for k, r in done.items() if r.get("status") == "done"}
    out = {m.key: done[_done_key(m)] for m in missions if _done_key(m) in done}
    todo = [m for m in missions if m.key not in out]
    jobs = jobs or campaign.jobs
    engine = f"ray {ray}" if ray else f"pool of {_pool_size(jobs, len(todo))}"
    if store:
        store.begin(len(missions), len(todo), engine)
    bar = CampaignProgress(len(missions), already=len(out), enabled=progress)
    if out and progress:
        print(f"resuming {folder}: {len(out)} of {len(missions)} missions done", file=sys.stderr)

    def finished(m: Mission, record: dict) -> None:
        trajectory = record.pop("trajectory", None)
        if folder is not None:
            _keep(folder, m, record, trajectory, campaign.keep)
            store.add(m, code, record)
        out[m.key] = record
        bar.finished(m, record)

    how = "interrupted"
    try:
        if todo and ray:
            from rascal_nav.campaign import on_ray  # (the optional extra: imported only here)

            on_ray.run(todo, campaign.keep, ray, finished)
        elif todo and _pool_size(jobs, len(todo)) == 1:
            for m in todo:  # in this process: no pool to start, and a debugger works
                finished(m, one_recorded(m, campaign.keep))
        elif todo:
            _run_in_pool(todo, campaign.keep, _pool_size(jobs, len(todo)), finished)
        how = "complete"
    finally:
        bar.close()
        if store:
            store.end(how)
            store.close()
        if folder is not None and out:
            write(list(out.values()), folder, order=missions)
    return [out[m.key] for m in missions if m.key in out]


def _pool_size(jobs: int | None, todo: int) -> int:
    return max(1, min(jobs or os.cpu_count() or 1, todo or 1))


def _run_in_pool(todo: list, keep: tuple, jobs: int, finished) -> None:
    """`todo` over `jobs` worker processes. A worker that dies (killed, out of memory,
    a crash in native code) breaks the pool and every mission running in it: those are
    run again one at a time, each in a pool of its own, so that the one that kills its
    worker is recorded as failed and the others finish."""
    queue, suspects = list(todo), []
    pool = ProcessPoolExecutor(jobs, initializer=_quiet_worker)
    running = {}
    try:
        while queue or running or suspects:
            if suspects and not running:
                m = suspects.pop(0)
                finished(m, _alone(m, keep))
                continue
            while queue and not suspects and len(running) < 2 * jobs:
                m = queue.pop(0)
                running[pool.submit(one_recorded, m, keep)] = m
            if not running:
                continue
            ready, _ = wait(running, return_when=FIRST_COMPLETED)
            broken = False
            for f in ready:
                try:
                    record = f.result()
                except BrokenProcessPool:
                    broken = True
                    continue
                finished(running.pop(f), record)
            if broken:
                suspects += list(running.values())
                running.clear()
                pool.shutdown(wait=False, cancel_futures=True)
                pool = ProcessPoolExecutor(jobs, initializer=_quiet_worker)
    except BaseException:
        # Interrupted: nothing queued starts, the running missions end now.
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        raise
    pool.shutdown()


def _alone(m: Mission, keep: tuple) -> dict:
    """One mission in a worker of its own: its record, or its worker's death recorded."""
    with ProcessPoolExecutor(1, initializer=_quiet_worker) as pool:
        try:
            return pool.submit(one_recorded, m, keep).result()
        except BrokenProcessPool:
            return _identity(m) | {
                "status": "failed", "code": code_fingerprint(),
                "error": "the worker process died running this mission (killed, out of "
                "memory, or a crash in native code)",
            }  # fmt: skip


def run(
    scenarios,
    seeds,
    duration_s: float,
    jobs: int | None = None,
    progress=True,
    overrides=None,
    folder: Path | None = None,
) -> list[dict]:
    """Every (scenario, seed) mission with `overrides`: a campaign of one variant and
    no fault (see run_campaign)."""
    campaign = Campaign(
        scenarios=list(scenarios), seeds=list(seeds), duration_s=float(duration_s),
        sets=dict(overrides or {}),
    )  # fmt: skip
    return run_campaign(campaign, folder, jobs=jobs, progress=progress)


def _keep(folder: Path, m: Mission, record: dict, trajectory, keep: tuple) -> None:
    """A mission's own files (campaign.keep), under missions/<scenario>-seed<N>-..."""
    if not keep or record.get("status") != "done":
        return
    import numpy as np

    from rascal_nav.outputs import atomic

    where = folder / "missions" / f"{m.scenario}-seed{m.seed}-{m.variant}-{m.fault}"
    where.mkdir(parents=True, exist_ok=True)
    if "summary" in keep:
        write_json(where / "summary.json", record["summary"])
    if "trajectory" in keep and trajectory is not None:
        with atomic(where / "trajectory.npy") as tmp, open(tmp, "wb") as f:
            np.save(f, trajectory)


COLUMNS = (
    "| scenario | missions | collisions (truth / reported) | tip-overs | into own lethal cells "
    "| reachable goals reached | rocks / 10 min | points / 10 min | wall s per 10 min "
    "| plan ms (median / max) | control ms (median) |"
)


def _cells(results: list[dict]) -> dict:
    """Rows grouped by what varies: scenario, with variant and fault when they vary."""
    variants = {r.get("variant", "baseline") for r in results}
    faults = {r.get("fault", "none") for r in results}
    cells = {}
    for r in results:
        name = r["scenario"]
        if len(variants) > 1:
            name += f" / {r.get('variant', 'baseline')}"
        if len(faults) > 1:
            name += f" / {r.get('fault', 'none')}"
        cells.setdefault(name, []).append(r)
    return cells


def table(results: list[dict]) -> str:
    """The markdown table of docs/benchmarks.md, a row per scenario (and variant and
    fault, where the campaign has several); failed missions listed below it."""
    lines = [COLUMNS, "|" + "---|" * (COLUMNS.count("|") - 1)]
    crashed = [r for r in results if r.get("status", "done") != "done"]
    for name, rows in _cells(results).items():
        rows = [r for r in rows if r.get("status", "done") == "done"]
        if not rows:
            lines.append(f"| {name} | 0 |" + " - |" * 9)
            continue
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
            f"| {name} | {len(rows)} | {contacts} / {reported} | {tips} | {lethal} | {share} "
            f"| {rocks:.1f} | {points:.1f} | {wall:.1f} | {plan} | {control:.2f} |"
        )
    for r in crashed:
        lines.append(
            f"\nfailed: {r['scenario']} seed {r['seed']} ({r.get('variant')}, "
            f"{r.get('fault')}): {r.get('error')}"
        )
    return "\n".join(lines)


def _timings(rows: list[dict], key: str, what: str) -> list[float]:
    """One timing statistic of every mission that has it ([0] when none does)."""
    return [r["timings_ms"][key][what] for r in rows if key in r["timings_ms"]] or [0.0]


def fault_table(results: list[dict]) -> str:
    """A row per fault (docs/benchmarks.md's table of faults): reachable goals reached
    per scenario, collisions and tip-overs from the truth, rocks per 10 minutes, and the
    conditions the navigator raised (in how many missions)."""
    done = [r for r in results if r.get("status", "done") == "done"]
    scenarios = list(dict.fromkeys(r["scenario"] for r in done))
    head = [f"{name}: goals reached" for name in scenarios]
    head += ["collisions (truth)", "tip-overs", "rocks / 10 min", "raised (missions)"]
    lines = ["| fault | " + " | ".join(head) + " |", "|---|" + "---|" * len(head)]
    for fault in dict.fromkeys(r.get("fault", "none") for r in done):
        rows = [r for r in done if r.get("fault", "none") == fault]
        cells = []
        for name in scenarios:
            here = [r for r in rows if r["scenario"] == name]
            reached = sum(r["audit"]["goals_reached"] for r in here)
            reachable = sum(r["audit"]["goals_reachable"] for r in here)
            cells.append(
                f"{reached}/{reachable} ({100 * reached / reachable:.0f}%)" if reachable else "-"
            )
        raised = {}
        for r in rows:
            for condition in {d["condition"] for d in r.get("summary", {}).get("degraded", [])}:
                raised[condition] = raised.get(condition, 0) + 1
        by_count = sorted(raised.items(), key=lambda kv: (-kv[1], kv[0]))
        cells += [
            str(sum(r["audit"]["contacts"] for r in rows)),
            str(sum(r["audit"]["tip_overs"] for r in rows)),
            f"{statistics.mean(r['rocks_collected'] * 600.0 / r['duration_s'] for r in rows):.1f}",
            ", ".join(f"{c} ({n})" for c, n in by_count) or "nothing",
        ]
        lines.append(f"| {fault} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write(results: list[dict], folder: Path, order: list | None = None) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    if order is not None:
        rank = {m.key: k for k, m in enumerate(order)}
        results = sorted(results, key=lambda r: rank.get(_record_key(r), len(rank)))
    write_json(folder / "results.json", results)
    text = table(results) + "\n"
    if len({r.get("fault", "none") for r in results}) > 1:
        text += "\nBy fault:\n\n" + fault_table(results) + "\n"
    write_text(folder / "table.md", text)


def _record_key(r: dict) -> tuple:
    return (r["scenario"], r["seed"], r.get("variant", "baseline"), r.get("fault", "none"))


def load_results(folder: Path, *, notes=None) -> list[dict]:
    """A campaign folder's missions: from its store, else its results.json. A store that
    ran under several builds of the code keeps each build's missions: the ones of the
    build that ran last are returned (mixed, a comparison would judge two builds as one),
    and `notes` (a list) is told how many of the others were left out."""
    from rascal_nav.campaign.store import FILE, Store
    from rascal_nav.errors import BadFile

    folder = Path(folder)
    if (folder / FILE).exists():
        store = Store(folder)
        try:
            db = store.db
            last = db.execute("select code from missions order by rowid desc limit 1").fetchone()
            if last is None:
                return []
            rows = db.execute(
                "select result from missions where code = ? order by rowid", last
            ).fetchall()
            others = db.execute("select count(*) from missions where code != ?", last).fetchone()
        finally:
            store.close()
        if others[0] and notes is not None:
            notes.append(
                f"{folder}: {others[0]} missions of earlier builds of the code left out "
                f"(comparing the {len(rows)} of the build that ran last)"
            )
        return [json.loads(r[0]) for r in rows]
    if (folder / "results.json").exists():
        try:
            return json.loads((folder / "results.json").read_text())
        except ValueError as e:
            raise BadFile(f"{folder / 'results.json'}: not a campaign's results ({e})") from None
    raise BadFile(f"{folder}: no campaign here (no {FILE} or results.json)")
