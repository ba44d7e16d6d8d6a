"""The ``rascal`` command line.

    rascal plan MAP --start ROW,COL --goal ROW,COL --out DIR   plan on a costmap file
    rascal bench movingai MAP SCEN [--json]                    MovingAI optimality and speed

Bad input gets one line naming the problem and a non-zero exit, never a traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import threading
from pathlib import Path

import numpy as np

from rascal_nav import outputs
from rascal_nav.campaign.faults import FAULTS
from rascal_nav.errors import BadFile, RascalError

FAULT_NAMES = tuple(FAULTS)

EXIT_USAGE = 2
EXIT_FAILED = 1


class CliError(Exception):
    """A problem with the command's input, reported as one line."""


def _two(convert, what: str):
    """An argparse type for two comma-separated finite numbers."""

    def parse(text: str):
        try:
            a, b = (convert(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not (math.isfinite(a) and math.isfinite(b)):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return a, b

    return parse


def _numbers(count: int, what: str):
    """An argparse type for `count` comma-separated finite numbers."""

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return values

    return parse


def _number(kind, low=None, high=None, *, open_low=False, what="a number"):
    """An argparse type: a finite `kind` (int or float) within [low, high] (or (low, ...
    with `open_low`), checked the way the TOML keys are."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        bad = not math.isfinite(value)
        bad |= low is not None and (value <= low if open_low else value < low)
        bad |= high is not None and value > high
        if bad:
            lo = "" if low is None else f"{'>' if open_low else '>='} {low}"
            hi = "" if high is None else f"<= {high}"
            limits = " and ".join(x for x in (lo, hi) if x) or "finite"
            raise argparse.ArgumentTypeError(f"{text!r} must be {what} {limits}")
        return value

    return parse


_positive = _number(float, 0.0, open_low=True, what="a positive number")
_non_negative = _number(float, 0.0, what="a number")
_seed = _number(int, 0, 2**63 - 1, what="a seed (an integer)")
_count = _number(int, 1, what="an integer")
_limit = _number(int, 0, what="an integer")


_three = _numbers(3, "YAW,PITCH,ROLL (three numbers)")
_goal_numbers = _numbers(3, "T,X,Y (three finite numbers)")


def _goal(text: str) -> tuple[float, ...]:
    goal = _goal_numbers(text)
    if goal[0] < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: the mission clock T starts at 0")
    return goal


_cell = _two(int, "ROW,COL (two integers)")
_pair = _two(float, "X,Y (two numbers)")


def _unknown_cost(text: str) -> int | None:
    if text.lower() == "none":
        return None
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 0..252 or 'none', got {text!r}") from None


def cmd_plan(args: argparse.Namespace) -> int:
    import rascal_nav
    from rascal_nav.costmap_io import load_costmap
    from rascal_nav.plots import plot_costmap_path

    out = _output(args, args.map, Path(args.map).with_suffix(".json"))
    costmap = load_costmap(args.map, resolution=args.resolution, origin=args.origin)
    plan = rascal_nav.plan(
        costmap,
        args.start,
        args.goal,
        cost_weight=args.cost_weight,
        lethal=args.lethal,
        unknown_cost=args.unknown_cost,
        diagonal=not args.four_connected,
        corner_cutting=args.corner_cutting,
        bidirectional=args.search == "both" if args.search != "auto" else None,
        shorten=args.shorten,
    )
    result = {
        "map": str(args.map),
        "shape": list(costmap.shape),
        "resolution": costmap.resolution,
        "origin": list(costmap.origin),
        "start": list(args.start),
        "goal": list(args.goal),
        "cost": plan.cost,
        "length_m": plan.length_m,
        "expansions": plan.expansions,
        "cells": plan.cells.tolist(),
        "waypoints": plan.waypoints.tolist(),
    }
    if plan.shortened_cells is not None:
        result["shortened"] = {
            "cells": plan.shortened_cells.tolist(),
            "waypoints": plan.shortened_waypoints.tolist(),
            "cost": plan.shortened_cost,
        }
    outputs.write_json(out / "plan.json", result)
    rows_down = Path(args.map).suffix.lower() == ".map"
    plot_costmap_path(
        out / "plan.png",
        costmap.cells,
        path_cells=plan.cells,
        shortened_cells=plan.shortened_cells,
        start=np.array(args.start),
        goal=np.array(args.goal),
        title=f"{Path(args.map).name}: cost {plan.cost:.2f}, {plan.expansions} expansions",
        rows_down=rows_down,
        resolution=costmap.resolution,
        origin=costmap.origin,
    )
    print(
        f"planned {len(plan.cells)} cells, cost {plan.cost:.3f}, length {plan.length_m:.2f} m, "
        f"{plan.expansions} expansions -> {out / 'plan.png'}, {out / 'plan.json'}"
    )
    return 0


def cmd_bench_movingai(args: argparse.Namespace) -> int:
    from rascal_nav import movingai
    from rascal_nav.progress import Progress

    grid = movingai.read_map(args.map)
    scenarios = movingai.read_scen(args.scen)
    if args.limit:
        scenarios = scenarios[: args.limit]
    if not scenarios:
        raise CliError(f"{args.scen}: no scenarios")
    for s in scenarios[:1]:
        if s.map_name != grid.name:
            print(
                f"rascal: warning: scenarios are for {s.map_name}, map is {grid.name}",
                file=sys.stderr,
            )
    progress = Progress(f"movingai {grid.name}", len(scenarios), enabled=not args.quiet)
    result = movingai.bench(grid, scenarios, progress=progress)
    if args.json:
        print(outputs.json_text(result.as_dict(), indent=None), end="")
    else:
        print(
            f"{grid.name}: {result.optimal}/{result.scenarios} optimal, "
            f"max |error| {result.max_abs_error:.2e}, mean {result.mean_ms:.3f} ms, "
            f"median {result.median_ms:.3f} ms"
        )
    return 0 if result.optimal == result.scenarios else EXIT_FAILED


def cmd_sim(args: argparse.Namespace) -> int:
    from rascal_nav import config as configuration
    from rascal_nav import sim
    from rascal_nav.geodesy import enu_from_geodetic
    from rascal_nav.plots import plot_world, save_rgb
    from rascal_nav.progress import Progress
    from rascal_nav.recording import Recorder

    _check_duration(args.duration)
    if args.serve:
        return serve_ros2(args)
    pattern = sim.drive_pattern(args.drive)
    cfg = configuration.load(args.scenario, configuration.parse_sets(args.set))
    out = _output(args, *_files(args.scenario, args.drive))
    simulator = sim.Simulator(args.scenario, seed=args.seed, overrides=cfg.sim_overrides)
    world = simulator.world()
    recorder = Recorder(
        out / "log.mcap", world, cfg.rows, robot=cfg.robot.as_dict(), raw_images=args.raw_images
    ).in_background()
    progress = Progress(
        f"sim {args.scenario}", int(round(args.duration * 10)), enabled=not args.quiet
    )
    path, gps, events, frame = [], [], [], None
    steps = int(round(args.duration * 10))
    try:
        for k in range(steps):
            t = k / 10.0
            simulator.command(*pattern(t))
            batch = simulator.run((k + 1) / 10.0)
            recorder.write(batch)
            path.append(batch["truth"][:, 1:3])
            gps.append(batch["gps"])
            events += batch["events"]
            if frame is None and batch["images"] and t >= min(2.0, args.duration / 2):
                frame = batch["images"][0][1]
            progress(k + 1, steps)
        # Drawn while the recorder's thread writes the last batches.
        path_xy = np.concatenate(path)
        fixes = np.concatenate(gps)
        good = fixes[fixes[:, 1] > 0]
        gps_xy = enu_from_geodetic(good[:, 2], good[:, 3], good[:, 4], *world["datum"])[:, :2]
        plot_world(
            out / "world.png",
            world,
            path_xy=path_xy,
            gps_xy=gps_xy,
            title=f"{args.scenario}, seed {args.seed}: "
            f"{simulator.odometer:.1f} m in {args.duration:g} s",
        )
        if frame is not None:
            save_rgb(out / "camera.png", frame)
    finally:
        recorder.close()
    summary = {
        "scenario": str(args.scenario),
        "seed": args.seed,
        "duration_s": args.duration,
        "drive": args.drive,
        "distance_m": simulator.odometer,
        "events": events,
        "messages": {"gps": int(len(fixes))},
        "log": str(out / "log.mcap"),
    }
    outputs.write_json(out / "summary.json", summary)
    print(
        f"simulated {args.duration:g} s, drove {simulator.odometer:.1f} m, {len(events)} events "
        f"-> {out / 'log.mcap'}, {out / 'world.png'}"
    )
    return 0


def serve_ros2(args: argparse.Namespace) -> int:
    """`rascal sim --serve ros2`: the simulator as a ROS 2 robot (rascal_nav.ros2.serve)."""
    from rascal_nav import config, mission
    from rascal_nav.progress import Progress
    from rascal_nav.ros2 import robot_config
    from rascal_nav.ros2.serve import STEP_S, SimServer

    cfg = mission.mission_config(args.scenario, config.parse_sets(args.set))
    args.command = "serve"
    out = _output(args, *_files(args.scenario))
    rc = robot_config.load(args.robot_config)
    server = SimServer(
        cfg,
        args.seed,
        out,
        rate=args.rate,
        domain_id=args.domain_id,
        robot=rc,
        compressed_images=args.compressed_images,
        raw_log_images=args.raw_images,
        lockstep=args.lockstep,
    )
    steps = int(round(args.duration / STEP_S))
    print(
        f"rascal sim: serving {args.scenario} seed {args.seed} on ROS 2 domain "
        f"{args.domain_id} at {args.rate:g}x; robot description -> {out / 'robot.toml'}",
        file=sys.stderr,
    )
    progress = Progress(f"robot {args.scenario}", steps, enabled=not args.quiet)
    s = server.run(args.duration, progress=progress, wait_for_navigator=args.wait_for_navigator)
    print(
        f"served {s['mission_clock_s']:.1f} s: {s['commands_received']} commands, drove "
        f"{s['distance_driven_m']:.1f} m, {s['collisions']} collisions, "
        f"{s['watchdog_stops']} watchdog stops -> {out}/log.mcap, summary.json"
    )
    return 0


def cmd_drive(args: argparse.Namespace) -> int:
    """`rascal drive --robot ros2`: the navigator live on a ROS 2 robot."""
    from rascal_nav import config, mission
    from rascal_nav.ros2 import robot_config
    from rascal_nav.ros2.live import drive

    rc = robot_config.load(args.robot_config)
    sets = {**rc.set, **config.parse_sets(args.set)}
    cfg = mission.mission_config(rc.scenario, sets)
    fuse = tuple(sorted(s.strip() for s in args.fuse.split(",") if s.strip()))
    # Wheels as /odom fuse as a bag's odometry does (imu-yaw: the IMU's orientation).
    sets = BAG_FUSE_SETS if rc.wheels == "odom" else FUSE_SETS
    if fuse not in sets:
        choices = "; ".join(",".join(f) for f in sorted(sets))
        raise CliError(f"--fuse {args.fuse}: with [drive] wheels = {rc.wheels!r}, one of {choices}")
    out = _output(args, *_files(args.robot_config))
    print(
        f"rascal drive: ROS 2 domain {args.domain_id}, robot {args.robot_config or 'defaults'}"
        f"{', sim time from ' + rc.topics['clock'] if args.use_sim_time else ''}",
        file=sys.stderr,
    )
    link = _live_link(args, cfg, rc.half_size_m) if args.live else None
    s = drive(
        rc,
        cfg,
        out,
        use_sim_time=args.use_sim_time,
        domain_id=args.domain_id,
        fuse=fuse,
        duration_s=args.duration,
        quiet=args.quiet,
        give_up_after_s=args.give_up_after,
        link=link,
        allow_unsafe_teleop=args.allow_unsafe_teleop,
    )
    if link is not None:
        link.close()
    lat = s["tick_latency_ms"] or {}
    print(
        f"drove {s['ticks']} ticks ({s['ended']}): {s.get('rocks_collected', 0)} rocks, tick p99 "
        f"{lat.get('p99', float('nan')):.1f} ms -> {out}/summary.json"
    )
    return 0


def cmd_ros2_mission(args: argparse.Namespace) -> int:
    """A mission across two processes over DDS, audited against the simulator's truth."""
    from rascal_nav.ros2 import mission

    _check_duration(args.duration)
    out = _output(args)
    s = mission.run(
        args.scenario,
        args.seed,
        args.duration,
        out,
        rate=args.rate,
        domain_id=args.domain_id,
        sets=args.set,
        quiet=args.quiet,
        lockstep=args.lockstep,
    )
    a = s["audit"]
    print(
        f"{s['mission_clock_s']:.0f} s at {s['rate']:g}x in {s['wall_clock_s']:.0f} s: "
        f"{s['rocks_collected']} rocks, {s['distance_driven_m']:.0f} m, {s['collisions']} "
        f"collisions (truth: {a['contacts']} contacts, {a['tip_overs']} tip-overs), reachable "
        f"goals reached {a['goals_reached']}/{a['goals_reachable']} -> {out}/summary.json"
    )
    return 0 if a["contacts"] == 0 and s["collisions"] == 0 else EXIT_FAILED


def cmd_map(args: argparse.Namespace) -> int:
    """Replays a simulator log's LIDAR into a global map: the paper's figures 5-7, the
    costmap as .npy + .json, and the log again with /map/costmap and /map/points."""
    from rascal_nav import mapping
    from rascal_nav.costmap_io import save_costmap
    from rascal_nav.logs import read_sim_mcap, read_world
    from rascal_nav.planning import Costmap, plan
    from rascal_nav.plots import plot_costmap_path, plot_sweep_points
    from rascal_nav.progress import Progress
    from rascal_nav.recording import copy_with_maps

    folder = _output(args, args.log)
    log = read_sim_mcap(args.log, lidar=True)
    progress = Progress("mapping", 1, enabled=not args.quiet)
    try:
        run = mapping.map_log(log, pose=args.pose, progress=progress)
    except ValueError as e:
        raise CliError(f"{args.log}: {e}") from None
    if not run.sweeps:
        raise CliError(f"{args.log}: no full tilt sweep while the pose was known")
    m = run.mapper
    res, origin = m.resolution, m.origin
    to_cell = lambda x, y: (int((y - origin[1]) // res), int((x - origin[0]) // res))  # noqa: E731
    last = run.sweeps[-1]
    # Each point's class: that of its cell in the sweep's window.
    r0, c0, rows, cols = last.window
    r = ((last.points[:, 1] - origin[1]) // res).astype(int) - r0
    c = ((last.points[:, 0] - origin[0]) // res).astype(int) - c0
    inside = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
    point_class = np.zeros(len(last.points), np.uint8)
    point_class[inside] = last.cls[r[inside], c[inside]]
    plot_sweep_points(folder / "points.png", last.points, point_class, last.sensor_xy)
    path = None
    start_xy = run.poses[-1, 1:3]
    summary = {
        "log": str(args.log),
        "pose": args.pose,
        "sweeps": len(run.sweeps),
        "points_last_sweep": int(len(last.points)),
        "ms_per_sweep": {
            "median": 1e3 * float(np.median(run.seconds)),
            "max": 1e3 * float(np.max(run.seconds)),
        },
        "grid": {"rows": m.costmap.shape[0], "cols": m.costmap.shape[1], "origin": origin},
        "skipped_messages": log.skipped,
    }
    if args.goal is not None:
        try:
            p = plan(
                m.costmap, to_cell(*start_xy), to_cell(*args.goal), resolution=res, shorten=True
            )
            path = p.cells
            summary["plan"] = {"length_m": p.length_m, "cost": p.cost, "cells": len(p.cells)}
        except RascalError as e:
            summary["plan"] = {"error": str(e)}
    for name, cells, what in (
        ("costmap.png", m.base, "costmap"),
        ("inflated.png", m.costmap, "inflated by the footprint"),
    ):
        plot_costmap_path(
            folder / name,
            cells,
            path_cells=path,
            start=to_cell(*start_xy),
            goal=None if args.goal is None else to_cell(*args.goal),
            resolution=res,
            origin=origin,
            title=f"{Path(args.log).name}: {what} ({len(run.sweeps)} sweeps)",
        )
    save_costmap(Costmap(m.costmap, resolution=res, origin=origin), folder / "costmap.npy")
    # The same map as Nav2's map_server reads it (map_saver's trinary PGM and YAML).
    from rascal_nav import nav2_map

    nav2_map.write(m.costmap, res, origin, folder / "map.yaml")
    world = read_world(args.log)
    if world is not None:
        truth = mapping.Truth.of(world)
        totals = dict.fromkeys(mapping.SCORE_COUNTS, 0)
        for sweep in run.sweeps:
            for k, v in mapping.score_sweep(sweep, truth, origin).items():
                totals[k] += v
        summary["per_sweep_vs_truth"] = mapping.rates(totals)
        summary["global_vs_truth"] = mapping.rates(
            mapping.score_map(m, truth, tuple(start_xy), radius_m=1e9)
        )
    # Every sweep's points at its time; the final global costmap once, at the last sweep
    # (a Grid per sweep would repeat the whole map).
    rows_out = [(s.t, None, res, origin, s.points) for s in run.sweeps]
    rows_out.append((run.sweeps[-1].t, m.costmap, res, origin, None))
    copy_with_maps(args.log, folder / "log.mcap", rows_out)
    outputs.write_json(folder / "summary.json", summary)
    print(
        f"{len(run.sweeps)} sweeps, {summary['ms_per_sweep']['median']:.1f} ms each -> "
        + ", ".join(str(folder / n) for n in ("points.png", "costmap.png", "inflated.png"))
    )
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """The main job: a full autonomous mission, recorded."""
    from rascal_nav import audit, config, mission
    from rascal_nav.plots import plot_localization_error, plot_mission, plot_state_timeline
    from rascal_nav.progress import Progress
    from rascal_nav.recording import Recorder
    from rascal_nav.report import write_report
    from rascal_nav.robot import SimRobot

    _check_duration(args.duration)
    cfg = mission.mission_config(args.scenario, config.parse_sets(args.set))
    name = outputs.check_name(args.name or f"{Path(str(args.scenario)).stem}-seed{args.seed}")
    if args.out is None:
        args.out = Path("runs") / name
    folder = _output(args, *_files(args.scenario))
    robot = SimRobot(cfg, args.seed)
    world = robot.world()
    recorder = Recorder(
        folder / "log.mcap", world, cfg.rows, robot=cfg.robot.as_dict(),
        raw_images=args.raw_images, belief=True,
    ).in_background()  # fmt: skip
    steps = int(round(args.duration / float(cfg["mission.tick_s"])))
    progress = Progress(f"mission {name}", steps, enabled=not args.quiet)
    link = _live_link(args, cfg) if args.live else None
    try:
        result = mission.run(
            args.scenario,
            args.seed,
            args.duration,
            realtime=args.realtime,
            recorder=recorder,
            progress=progress,
            operator_goals=args.goal,
            config=cfg,
            robot=robot,
            rate=args.rate if args.rate else (1.0 if link is not None else None),
            link=link,
            allow_unsafe_teleop=args.allow_unsafe_teleop,
        )
    finally:
        recorder.close()
        if link is not None:
            link.close()
    m = result.mapper
    plot_mission(
        folder / "map.png", m.costmap, m.resolution, m.origin, result.trajectory, result.world,
        result.collected, goals=result.summary["goals"],
        title=f"{name}: {result.summary['rocks_collected']} rocks, "
        f"{result.summary['points']} points in {args.duration:.0f} s",
    )  # fmt: skip
    plot_state_timeline(folder / "states.png", result.transitions, args.duration)
    # Checked against the true world, not only the rover's own report.
    checked = audit.audit(
        world, cfg.values, result.trajectory, result.summary["goals"],
        sim_tip_overs=result.summary["tip_overs"],
    )  # fmt: skip
    summary = result.summary | {
        "audit": checked, "collected": result.collected, "transitions": result.transitions,
    }  # fmt: skip
    outputs.write_json(folder / "summary.json", summary)
    if len(result.trajectory) and np.isfinite(result.trajectory[:, 1]).any():
        plot_localization_error(folder / "localization.png", result.trajectory, result.transitions)
    write_report(folder)
    s = result.summary
    print(
        f"{s['rocks_collected']} rocks ({s['points']} points), {s['distance_driven_m']:.0f} m, "
        f"{s['collisions']} collisions, {s['tip_overs']} tip-overs (truth: {checked['contacts']} "
        f"contacts, {checked['tip_overs']} tip-overs), reachable goals reached "
        f"{checked['goals_reached']}/{checked['goals_reachable']} in {s['wall_clock_s']:.1f} s "
        f"-> {folder}/log.mcap, summary.json, report.html, map.png, states.png"
    )
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """report.html again from a run's summary.json and PNGs."""
    from rascal_nav.report import write_report

    if not Path(args.folder).is_dir():
        raise CliError(f"{args.folder}: not a folder (a `rascal run` output folder)")
    print(f"-> {write_report(args.folder)}")
    return 0


def _live_link(args: argparse.Namespace, cfg, half_size_m: float | None = None):
    """`--live [HOST:PORT]`: the operator's link (Foxglove WebSocket) and the web page on
    PORT+1 (rascal_nav.station)."""
    from rascal_nav.station import OperatorLink, serve_page
    from rascal_nav.station.link import parse_address

    host, port = parse_address(args.live)
    link = OperatorLink(
        host, port, allow_remote=args.allow_remote, deadman_s=args.deadman,
        site_half_size_m=half_size_m or float(cfg["world.size_m"]) / 2,
        speed_limit_mps=cfg.robot.max_speed_mps,
    )  # fmt: skip
    serve_page(host, link.port + 1, link.port)
    print(f"rascal: live on ws://{host}:{link.port} (Foxglove: open a connection there), "
          f"ground station http://{host}:{link.port + 1}/", file=sys.stderr)  # fmt: skip
    return link


#: What each command writes into its output folder.
WRITES = {
    "plan": ("plan.json", "plan.png"),
    "sim": ("log.mcap", "world.png", "camera.png", "summary.json"),
    "map": (
        "log.mcap", "summary.json", "points.png", "costmap.png", "inflated.png",
        "costmap.npy", "costmap.json", "map.yaml", "map.pgm",
    ),
    "run": ("log.mcap", "summary.json", "map.png", "states.png"),
    "localize": ("trajectory.tum", "metrics.json", "trajectory.png"),
    "serve": ("log.mcap", "summary.json", "truth.npy", "robot.toml"),
    "drive": ("summary.json", "trajectory.npy", "log.mcap"),
    "ros2-mission": ("summary.json", "robot.log", "navigator.log"),
}  # fmt: skip


def _output(args: argparse.Namespace, *inputs) -> Path:
    """The command's output folder, checked before any work (rascal_nav.outputs)."""
    return outputs.prepare(
        args.out, inputs=[i for i in inputs if i], writes=WRITES[args.command], force=args.force
    )


def _files(*names) -> list:
    """Those of `names` that are files on disk (a scenario may be a built-in name)."""
    return [n for n in names if n and Path(str(n)).is_file()]


def _check_duration(duration: float) -> None:
    if not (math.isfinite(duration) and duration > 0):
        raise CliError(f"--duration must be a positive number of seconds, got {duration}")


def cmd_evaluate(args: argparse.Namespace) -> int:
    """A campaign of seeded missions, audited against the truth: from a campaign file,
    from flags, or both (flags win); or two campaigns compared (--compare)."""
    from rascal_nav import campaign, config
    from rascal_nav.campaign import spec

    if args.compare:
        return _compare(args)
    c = spec.load(args.campaign) if args.campaign else spec.Campaign()
    if args.scenarios:
        c.scenarios = list(dict.fromkeys(args.scenarios))
    if args.duration is not None:
        _check_duration(args.duration)
        c.duration_s = float(args.duration)
    if args.seeds is not None or args.first_seed is not None:
        count = args.seeds if args.seeds is not None else len(c.seeds)
        first = args.first_seed if args.first_seed is not None else (c.seeds[0] if c.seeds else 1)
        if count < 1:
            raise CliError(f"--seeds must be at least 1, got {count}")
        c.seeds = list(range(first, first + count))
    c.sets = {**c.sets, **config.parse_sets(args.set)}
    if args.fault:
        c.faults = list(dict.fromkeys(args.fault))
    c.check()  # every key of every mission, before any runs
    # The folder checked first (an unwritable one found after the missions loses them);
    # an existing one is resumed.
    folder = outputs.prepare(args.out or "runs/evaluation", resume=True)
    results = campaign.run_campaign(
        c, folder, jobs=args.jobs, ray=args.ray, progress=not args.quiet,
        retry_failed=args.retry_failed,
    )  # fmt: skip
    print(campaign.table(results))
    print(f"-> {folder}/campaign.sqlite, results.json, table.md")
    failed = sum(r.get("status") != "done" for r in results)
    return 1 if failed else 0


def _compare(args: argparse.Namespace) -> int:
    from rascal_nav.campaign import compare

    a, b = (Path(p) for p in args.compare)
    folder = outputs.prepare(args.out or f"runs/compare-{a.name}-{b.name}", force=True)
    text = compare.write(a, b, folder)
    print(text)
    print(f"-> {folder}/compare.md, compare.png")
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    from rascal_nav import config

    overrides = config.parse_sets(args.set)
    rows = config.load(
        args.scenario or "rockyard", overrides, scenario_file=bool(args.scenario)
    ).rows
    if args.json:
        print(outputs.json_text(rows), end="")
        return 0
    width = max(len(r["key"]) for r in rows)
    for r in rows:
        value = r["value"]
        changed = "" if value == r["default"] else f"  (default {r['default']})"
        print(f"{r['key']:<{width}}  {value!s:>10} {r['unit']:<14} {r['doc']}{changed}")
    return 0


FUSE_SETS = {
    ("gps", "imu", "wheels"),
    ("imu", "wheels"),
    ("gps", "imu", "imu-yaw", "wheels"),
    ("imu", "imu-yaw", "wheels"),
}
BAG_FUSE_SETS = {
    ("imu-yaw", "wheels"),
    ("imu", "wheels"),
    ("gps", "imu-yaw", "wheels"),
    ("gps", "imu", "wheels"),
    ("gps", "wheels"),
}


def _trajectory_folder(
    args: argparse.Namespace, est: np.ndarray, why: str, epoch_s: float = 0.0
) -> Path:
    """The output folder with trajectory.tum written (stamped in the log's clock), or
    the error of a filter that never started."""
    from rascal_nav import evaluation as ev

    if len(est) == 0:
        raise CliError(f"{args.log}: the filter never started ({why})")
    folder = args.folder
    with outputs.atomic(folder / "trajectory.tum") as tmp:
        ev.write_tum(tmp, est, epoch_s)
    return folder


def _bag_topics(text: str | None) -> dict:
    """`--topic imu=/imu/data,odom=/odom,fix=/fix` as a dict."""
    out = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        name, sep, topic = part.partition("=")
        name, topic = name.strip(), topic.strip()
        if not sep or name not in ("imu", "odom", "fix") or not topic.startswith("/"):
            raise CliError(
                f"--topic {text!r}: expected imu=/TOPIC,odom=/TOPIC,fix=/TOPIC (any of them)"
            )
        out[name] = topic
    return out


def localize_bag(args: argparse.Namespace, fuse: tuple) -> int:
    """A ROS bag: odometry twist (wheels), the IMU's yaw rate (imu) or absolute yaw
    (imu-yaw), NavSatFix (gps)."""
    from rascal_nav import _core
    from rascal_nav import evaluation as ev
    from rascal_nav.geodesy import enu_from_geodetic
    from rascal_nav.localization import odometry_settings
    from rascal_nav.logs import read_ros_bag
    from rascal_nav.plots import plot_trajectories

    if fuse not in BAG_FUSE_SETS:
        choices = "; ".join(",".join(f) for f in sorted(BAG_FUSE_SETS))
        raise CliError(f"--fuse {args.fuse}: on a bag, one of {choices}")
    mount = args.imu_mount  # None: from the bag's /tf_static when it has the IMU's frame
    topics = _bag_topics(args.topic)
    log = read_ros_bag(
        args.log, imu_mount_ypr=mount, imu_topic=topics.get("imu"),
        odom_topic=topics.get("odom"), gps_topic=topics.get("fix"),
    )  # fmt: skip
    none = np.zeros((0, 4))
    fixes, gps_enu, datum = log.good_fixes(), None, None
    if "gps" in fuse:
        if len(fixes) == 0:
            raise CliError(f"{args.log}: --fuse gps, but the bag has no NavSatFix with a fix")
        datum = tuple(float(v) for v in fixes[0, 1:4])
        gps_enu = enu_from_geodetic(fixes[:, 1], fixes[:, 2], fixes[:, 3], *datum)
    settings = odometry_settings(
        fuse, args.heading_sigma, args.heading_interval, args.odom_yaw_noise, args.gps_noise_scale
    )
    out = _core.localize_odometry(
        log.twist,
        log.yaw_rates if "imu" in fuse else none[:, :2],
        log.headings if "imu-yaw" in fuse else none[:, :2],
        np.column_stack([fixes[:, 0], gps_enu[:, :2], fixes[:, 5]]) if "gps" in fuse else none,
        settings["heading_sigma"],
        settings["pose"],
        heading_interval=settings["heading_interval"],
    )
    est = out["estimates"]
    folder = _trajectory_folder(args, est, "no straight stretch with GPS")
    steps = np.linalg.norm(np.diff(est[:, 1:3], axis=0), axis=1)
    metrics = {
        "log": str(args.log),
        "fuse": list(fuse),
        "filter": args.filter,
        "frame": "enu" if "gps" in fuse else "odom (axes of the IMU yaw)",
        "datum": datum,
        "imu_mount_ypr": list(log.imu_mount_ypr),
        "imu_mount_from": log.imu_mount_source,
        "estimates": int(len(est)),
        "started_at_s": out["started_at"],
        "final_xy": [float(est[-1, 1]), float(est[-1, 2])],
        "largest_step_m": float(steps.max()) if len(steps) else 0.0,
        "rejected": out["rejected_by_reason"],
        "late": out["late"],
        "skipped_messages": log.skipped,
    }
    if "gps" in fuse:
        after = fixes[:, 0] >= out["started_at"]
        at_fix = ev.at_times(fixes[after, 0], est[:, 0], est[:, 1:3])
        metrics["gps"] = {k: out[k] for k in ("gps_fused", "gps_gated", "gps_resets")}
        metrics["nis"] = {"gps": ev.nis_stats(out["gps_nis"])}
        metrics["gps_residual_rms_m"] = float(
            np.sqrt(((gps_enu[after, :2] - at_fix) ** 2).sum(1).mean())
        )
        if out["heading_offset"] is not None:
            metrics["imu_yaw_offset_deg"] = math.degrees(out["heading_offset"])
    outputs.write_json(folder / "metrics.json", metrics)
    plot_trajectories(
        folder / "trajectory.png",
        ukf=est,
        gps_enu=gps_enu,
        title=f"{Path(args.log).name}: fused {','.join(fuse)}",
    )
    print(f"final (x, y) = ({est[-1, 1]:.2f}, {est[-1, 2]:.2f}) m -> {folder}")
    return 0


GNSS_SUFFIXES = (".ubx", ".nmea", ".log")


def localize_gnss(args: argparse.Namespace, fuse: tuple) -> int:
    """A receiver log (UBX or NMEA): GNSS velocity (speed, course rate) as the motion
    model and the fixes as measurements."""
    from rascal_nav.gnss import read_gnss_log, smooth_fixes
    from rascal_nav.plots import plot_trajectories

    if fuse != ("gps",):
        raise CliError(f"--fuse {args.fuse}: a receiver log has only gps")
    log = read_gnss_log(args.log)
    print(log.report(), file=sys.stderr)
    fixes = log.fixes[(log.fixes[:, 1] >= 2) & np.isfinite(log.fixes[:, 5])]
    if len(fixes) < 3:
        raise CliError(f"{args.log}: fewer than 3 good fixes ({log.report()})")
    out, enu, datum = smooth_fixes(fixes)
    est = out["estimates"]
    folder = _trajectory_folder(args, est, "no straight stretch")
    from rascal_nav import evaluation as ev

    metrics = {
        "log": str(args.log),
        "fuse": list(fuse),
        "filter": args.filter,
        "frame": "enu",
        "datum": datum,
        "messages": dict(log.messages),
        "skipped_messages": dict(log.errors),
        "skipped_examples": log.error_examples,
        "fixes": int(len(log.fixes)),
        "estimates": int(len(est)),
        "gps": {k: out[k] for k in ("gps_fused", "gps_gated", "gps_resets")},
        "nis": {"gps": ev.nis_stats(out["gps_nis"])},
    }
    outputs.write_json(folder / "metrics.json", metrics)
    plot_trajectories(folder / "trajectory.png", ukf=est, gps_enu=enu, title=log.path.name)
    print(f"{len(est)} poses -> {folder}")
    return 0


def _calibration_xy(started_at, truth, fixes, fixes_enu):
    """Where the rover drove before the filter started (the paper's calibration drive):
    the true path there when the log has it, else the GPS fixes."""
    if started_at is None:
        return None
    if truth is not None:
        return truth[truth[:, 0] <= started_at, 1:3]
    return fixes_enu[fixes[:, 0] <= started_at, :2]


def _has(module: str) -> bool:
    """An optional dependency is installed (cyclonedds: the ros2 extra)."""
    import importlib.util

    return importlib.util.find_spec(module) is not None


def cmd_export(args: argparse.Namespace) -> int:
    """`rascal export ros2 LOG --out DIR`: a rascal log as a ROS 2 bag (MCAP storage)."""
    from rascal_nav.ros2.export import export

    out = Path(args.out)
    if out.exists() and not args.force:
        raise CliError(f"{out}: exists (a bag folder is written whole; --force replaces it)")
    if out.exists():
        import shutil

        shutil.rmtree(out)
    counts = export(args.log, out)
    print(f"{sum(counts.values())} messages on {len(counts)} topics -> {out}")
    return 0


def cmd_localize(args: argparse.Namespace) -> int:
    from rascal_nav import evaluation as ev
    from rascal_nav.geodesy import enu_from_geodetic
    from rascal_nav.localization import localize_batch, magnetic_field_enu
    from rascal_nav.logs import read_sim_mcap
    from rascal_nav.plots import plot_trajectories

    fuse = tuple(sorted(s.strip() for s in args.fuse.split(",") if s.strip()))
    args.folder = _output(args, args.log)
    from rascal_nav.logs import mcap_profile

    ros2_mcap = Path(args.log).suffix == ".mcap" and mcap_profile(args.log) == "ros2"
    log = None
    foreign = Path(args.log).suffix in (".bag", ".db3", *GNSS_SUFFIXES) or ros2_mcap
    if args.filter == "upf" and Path(args.log).suffix in GNSS_SUFFIXES:
        raise CliError(
            f"{args.log}: --filter upf needs IMU and wheel encoders, not a GNSS log alone"
        )
    if args.particles is not None and args.filter != "upf":
        raise CliError("--particles: only with --filter upf")
    if args.truth_tum and (foreign or Path(args.log).is_dir()):
        raise CliError(f"{args.log}: --truth-tum needs a simulator log (it has the truth)")
    if Path(args.log).suffix in (".bag", ".db3") or Path(args.log).is_dir() or ros2_mcap:
        from rascal_nav.ros2.export import read_encoder_bag

        # A bag `rascal export ros2` wrote carries the encoders and the rover: it is read
        # back into the simulator log's pipeline (the same result as on its source).
        log = read_encoder_bag(args.log) if _has("cyclonedds") else None
        if log is None:
            if args.filter == "upf":
                raise CliError(
                    f"{args.log}: --filter upf needs wheel encoders (this bag has odometry)"
                )
            return localize_bag(args, fuse)
    elif Path(args.log).suffix in GNSS_SUFFIXES:
        return localize_gnss(args, fuse)
    if fuse not in FUSE_SETS:
        choices = "; ".join(",".join(f) for f in sorted(FUSE_SETS))
        raise CliError(f"--fuse {args.fuse}: on a simulator log, one of {choices}")
    log = log or read_sim_mcap(args.log)
    batch = log.batch()
    if "gps" not in fuse:
        batch["gps"] = batch["gps"][:0]
    field = None
    if "imu-yaw" in fuse:
        if not np.isfinite(log.imu[:, 7]).any() or log.magnetic_field is None:
            raise CliError(
                f"{args.log}: --fuse imu-yaw needs a magnetometer in the log "
                "(a scenario with imu.magnetometer = true)"
            )
        field = magnetic_field_enu(*log.magnetic_field)
    out = localize_batch(
        batch,
        {"datum": log.datum},
        log.wheel_radius_m,
        pose={"track_m": log.track_m}
        | ({"gps_noise_scale": args.gps_noise_scale} if args.gps_noise_scale else {}),
        magnetic_field=field,
        heading_sigma=args.heading_sigma or 0.05,
        heading_interval=args.heading_interval or 1.0,
        initial_heading=args.initial_heading,
        zero_rate_updates=args.zero_rate_updates == "on",
        filter=args.filter,
        upf={"particles": args.particles} if args.particles else None,
    )
    est = out["estimates"]
    folder = _trajectory_folder(args, est, "no good GPS fix while driving straight", log.epoch_s)
    if args.truth_tum:
        if log.truth is None:
            raise CliError(f"{args.log}: --truth-tum: the log has no ground truth")
        if Path(args.truth_tum).resolve() == Path(args.log).resolve():
            raise CliError(f"--truth-tum {args.truth_tum}: that is the log itself")
        with outputs.atomic(Path(args.truth_tum)) as tmp:
            ev.write_truth_tum(tmp, log.truth, log.epoch_s)
    good = log.gps[(log.gps[:, 1] > 0) & np.isfinite(log.gps[:, 2])]
    gps_enu = enu_from_geodetic(good[:, 2], good[:, 3], good[:, 4], *log.datum)
    metres_per_tick = 2 * np.pi * log.wheel_radius_m / log.ticks_per_rev
    dr = ev.dead_reckoning(log.wheels, gps_enu, good, metres_per_tick)
    metrics = {
        "log": str(args.log),
        "fuse": list(fuse),
        "filter": args.filter,
        "frame": "enu"
        if "gps" in fuse
        else ("odom (ENU axes, from the magnetometer)" if field else "odom"),
        "estimates": int(len(est)),
        "started_at_s": out["started_at"],
        "late": out["late"],
        "gps": {
            k: out[k]
            for k in (
                "gps_fused",
                "gps_heading_fused",
                "gps_gated",
                "gps_resets",
                "gps_no_fix",
                "gps_standing",
            )
        },
        "rejected": out["rejected_by_reason"],
        "skipped_messages": log.skipped,
        "file_recovery": log.recovery,
        "nis": {"gps": ev.nis_stats(out["gps_nis"])},
        # Where the rover stood (zero-rate updates; the heading held): spans [s].
        "standing": {
            "spans": [[round(a, 3), round(b, 3)] for a, b in out.get("standing", [])],
            "stood_s": round(sum(b - a for a, b in out.get("standing", [])), 3),
        },
    }
    if log.truth is not None and "gps" in fuse:
        truth_at_fix = ev.at_times(good[:, 0], log.truth[:, 0], log.truth[:, 1:3])
        metrics["ate_m"] = ev.ate(est, log.truth)
        metrics["rpe_m"] = ev.rpe(est, log.truth)
        metrics["heading_rmse_deg"] = ev.heading_rmse_deg(est, log.truth)
        metrics["raw_gps_ate_m"] = ev.ate(np.column_stack([good[:, 0], gps_enu[:, :2]]), log.truth)
        metrics["gps_residual_rms_m"] = float(
            np.sqrt(((gps_enu[:, :2] - truth_at_fix) ** 2).sum(1).mean())
        )
        metrics["nees"] = {"mean": float(ev.nees(est, out["covariance"], log.truth).mean())}
        # How far the rover drove before the heading came within 5 deg and held for 10 m.
        after = ev.converged_after_m(est, log.truth)
        metrics["heading_converged_after_m"] = after if math.isfinite(after) else None
        if len(dr):
            metrics["dead_reckoning_ate_m"] = ev.ate(dr, log.truth)
    elif log.truth is not None and field is not None:
        metrics["heading_rmse_deg"] = ev.heading_rmse_deg(est, log.truth)
    outputs.write_json(folder / "metrics.json", metrics)
    plot_trajectories(
        folder / "trajectory.png",
        ukf=est,
        gps_enu=gps_enu if "gps" in fuse else None,
        dead_reckoning=dr if "gps" in fuse else None,
        truth=log.truth if "gps" in fuse else None,
        title=f"{Path(args.log).name}: fused {','.join(fuse)}",
        ate_m=metrics["ate_m"]["rmse"] if "ate_m" in metrics else None,
        calibration_xy=_calibration_xy(out["started_at"], log.truth, good, gps_enu)
        if "gps" in fuse
        else None,
    )
    summary = (
        f"ATE RMSE {metrics['ate_m']['rmse']:.2f} m" if "ate_m" in metrics else f"{len(est)} poses"
    )
    written = ", ".join(
        str(folder / n) for n in ("trajectory.tum", "metrics.json", "trajectory.png")
    )
    print(f"{summary} -> {written}")
    return 0


def _add_set(p) -> None:
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="override any parameter for this run (repeatable; see rascal config)",
    )  # fmt: skip


def _add_live(p, rate: bool = True) -> None:
    p.add_argument(
        "--live",
        nargs="?",
        const="127.0.0.1:8765",
        default=None,
        metavar="HOST:PORT",
        help="stream live over Foxglove's WebSocket and take operator input; the ground "
        "station's page on PORT+1 (default 127.0.0.1:8765; docs/station.md)",
    )
    if rate:
        p.add_argument(
            "--rate",
            type=_positive,
            default=None,
            help="with --live: mission seconds per wall second (default 1)",
        )
    p.add_argument(
        "--allow-remote",
        action="store_true",
        help="with --live: listen on an address beyond loopback",
    )
    p.add_argument(
        "--allow-unsafe-teleop",
        action="store_true",
        help="with --live: the guard lets teleop commands into lethal cells",
    )
    p.add_argument(
        "--deadman",
        type=_positive,
        default=0.5,
        help="with --live: no teleop message for this long stops the rover [s]",
    )


def _add_domain(p) -> None:
    p.add_argument(
        "--domain-id", type=_number(int, 0, 232, what="a ROS 2 domain"),
        default=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0),
        help="ROS 2 domain (default: ROS_DOMAIN_ID, else 0)",
    )  # fmt: skip


def _add_force(p) -> None:
    p.add_argument(
        "--force", action="store_true",
        help="write into an existing output folder (default: a new numbered one beside it)",
    )  # fmt: skip


def _add_raw_images(p) -> None:
    p.add_argument(
        "--raw-images", action="store_true",
        help="record camera frames raw (foxglove.RawImage) instead of JPEG (CompressedImage)",
    )  # fmt: skip


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (`rascal: error: ...`) and exit 2."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="rascal", description="rascal-nav: rover navigation")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    pl = sub.add_parser("plan", help="plan a least-cost path on a costmap file")
    pl.add_argument(
        "map", help="costmap: Nav2 map_server .yaml, MovingAI .map, uint8 .npy, or 8-bit .png"
    )
    pl.add_argument("--start", type=_cell, required=True, help="start cell ROW,COL")
    pl.add_argument("--goal", type=_cell, required=True, help="goal cell ROW,COL")
    pl.add_argument("--out", required=True, help="output folder (plan.png, plan.json)")
    pl.add_argument(
        "--resolution", type=_positive, help="metres per cell (default: sidecar .json, else 1)"
    )
    pl.add_argument("--origin", type=_pair, help="world X,Y of cell (0,0)'s corner [m]")
    pl.add_argument(
        "--cost-weight", type=_non_negative, default=1.0, help="weight of cell cost vs distance"
    )
    pl.add_argument(
        "--lethal",
        type=_number(int, 1, 255, what="a cost"),
        default=253,
        help="cells with cost >= this are blocked",
    )
    pl.add_argument(
        "--unknown-cost",
        type=_unknown_cost,
        default=128,
        help="cost of unknown (255) cells, or 'none' to block them",
    )
    pl.add_argument("--four-connected", action="store_true", help="no diagonal moves")
    pl.add_argument(
        "--corner-cutting", action="store_true", help="allow diagonals past blocked corners"
    )
    pl.add_argument(
        "--search",
        choices=("auto", "one-way", "both"),
        default="auto",
        help="one-directional, bidirectional, or chosen per map",
    )
    pl.add_argument(
        "--shorten", action="store_true", help="also write a line-of-sight shortened path"
    )
    _add_force(pl)
    pl.set_defaults(run=cmd_plan)

    bench = sub.add_parser("bench", help="benchmarks")
    bench_sub = bench.add_subparsers(dest="suite", required=True)
    mai = bench_sub.add_parser("movingai", help="plan every scenario of a MovingAI .scen file")
    mai.add_argument("map", help=".map file")
    mai.add_argument("scen", help=".map.scen file")
    mai.add_argument("--json", action="store_true", help="print one JSON object")
    mai.add_argument("--limit", type=_limit, default=0, help="only the first N scenarios")
    mai.add_argument("--quiet", action="store_true", help="no progress on stderr")
    mai.set_defaults(run=cmd_bench_movingai)

    sm = sub.add_parser("sim", help="drive the simulated rover and record its sensors (MCAP)")
    sm.add_argument("--scenario", default="rockyard", help="rockyard, mars, moon or a .toml file")
    sm.add_argument("--duration", type=_positive, default=120.0, help="simulated seconds")
    sm.add_argument("--seed", type=_seed, default=1)
    sm.add_argument(
        "--drive",
        default="lawnmower",
        help="straight, figure-eight, lawnmower, or a CSV file of t,v,omega",
    )
    sm.add_argument("--out", required=True, help="output folder (log.mcap, world.png, camera.png)")
    sm.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_set(sm)
    _add_force(sm)
    _add_raw_images(sm)
    sm.add_argument(
        "--serve", choices=("ros2",), default=None,
        help="be a ROS 2 robot over DDS: publish the sensors and /clock, obey /cmd_vel "
        "(docs/ros2.md); --drive is then the navigator's",
    )  # fmt: skip
    sm.add_argument(
        "--rate", type=_positive, default=1.0, help="with --serve: robot time per wall second"
    )
    sm.add_argument(
        "--robot-config", default=None, help="with --serve: robot.toml topic, frame and joint names"
    )
    sm.add_argument(
        "--compressed-images", action="store_true", help="with --serve: JPEG CompressedImage"
    )
    sm.add_argument(
        "--lockstep",
        action="store_true",
        help="with --serve: each navigator tick's clock waits for its command (synchronous "
        "mode: the in-process mission at any rate)",
    )
    sm.add_argument(
        "--wait-for-navigator",
        action="store_true",
        help="with --serve: hold the clock at 0 until a first command arrives",
    )
    _add_domain(sm)
    sm.set_defaults(run=cmd_sim)

    dr = sub.add_parser("drive", help="the navigator live on a robot (ROS 2 over DDS)")
    dr.add_argument("--robot", choices=("ros2",), required=True, help="the robot's link")
    dr.add_argument(
        "--robot-config", default=None, help="robot.toml (docs/ros2.md; default: ROS conventions)"
    )
    dr.add_argument(
        "--use-sim-time", action="store_true", help="the clock is /clock (rosgraph_msgs/Clock)"
    )
    dr.add_argument(
        "--fuse", default="imu,wheels,gps", help="sensors: imu,wheels,gps or imu,wheels"
    )
    dr.add_argument(
        "--duration", type=_positive, default=None, help="stop after this much robot time [s]"
    )
    dr.add_argument(
        "--give-up-after",
        type=_positive,
        default=None,
        help="end when the robot has been silent this long [s of wall time] (default: wait)",
    )
    dr.add_argument("--out", default="runs/drive", help="output folder (summary.json)")
    dr.add_argument("--quiet", action="store_true")
    _add_live(dr, rate=False)
    _add_domain(dr)
    _add_set(dr)
    _add_force(dr)
    dr.set_defaults(run=cmd_drive)

    rm = sub.add_parser("ros2-mission", help="a mission across two processes over DDS, audited")
    rm.add_argument("--scenario", default="rockyard")
    rm.add_argument("--seed", type=_seed, default=1)
    rm.add_argument("--duration", type=_positive, default=90.0, help="mission clock [s]")
    rm.add_argument("--rate", type=_positive, default=4.0, help="robot time per wall second")
    rm.add_argument("--out", default="runs/ros2-mission", help="output folder")
    rm.add_argument(
        "--domain-id",
        type=_number(int, 0, 232, what="a ROS 2 domain"),
        default=None,
        help="ROS 2 domain (default: one of 100-199 for this run)",
    )
    rm.add_argument(
        "--lockstep", action="store_true", help="the robot waits for each tick's command"
    )
    rm.add_argument("--quiet", action="store_true")
    _add_set(rm)
    _add_force(rm)
    rm.set_defaults(run=cmd_ros2_mission)

    lz = sub.add_parser("localize", help="run the UKFs over a log (rascal sim MCAP or a ROS bag)")
    lz.add_argument("log", help="log.mcap from rascal sim, or a ROS 1/2 bag")
    lz.add_argument(
        "--zero-rate-updates", choices=("on", "off"), default="on",
        help="while the rover stands, hold the heading and read the gyro's bias (simulator "
        "logs; default on)",
    )  # fmt: skip
    lz.add_argument(
        "--filter", choices=("ukf", "upf"), default="ukf",
        help="ukf: the paper's pose UKF after a calibration drive; upf: its unscented "
        "particle filter, started at the first fix with the heading unknown",
    )  # fmt: skip
    lz.add_argument(
        "--particles", type=int, default=None, metavar="N",
        help="the particle filter's particle count (default 64)",
    )  # fmt: skip
    lz.add_argument(
        "--truth-tum", default=None, metavar="FILE",
        help="write the log's ground truth in TUM (its own rate, with z, the log's clock) "
        "to FILE (simulator logs)",
    )  # fmt: skip
    lz.add_argument(
        "--fuse",
        default="imu,wheels,gps",
        help="sensors: imu,wheels,gps or imu,wheels (sim logs); on bags also imu-yaw "
        "(the IMU's orientation) and wheels alone with gps",
    )
    lz.add_argument(
        "--imu-mount",
        type=_three,
        default=None,
        help="base_link -> imu_link rotation YAW,PITCH,ROLL [rad] (bags; default: the "
        "bag's /tf_static, else none)",
    )
    lz.add_argument(
        "--heading-sigma",
        type=_positive,
        default=None,
        help="IMU yaw noise [rad] (bags; default 0.01, or 0.1 with gps)",
    )
    lz.add_argument(
        "--heading-interval",
        type=_non_negative,
        default=None,
        help="fuse the IMU yaw at most this often [s] (bags; default every sample, 1 with gps)",
    )
    lz.add_argument(
        "--odom-yaw-noise",
        type=_positive,
        default=0.05,
        help="odometry yaw-rate noise density [rad/sqrt(s)] (bags)",
    )
    lz.add_argument(
        "--initial-heading",
        choices=("calibrate", "zero"),
        default="calibrate",
        help="calibrate: drive straight and average GPS courses (the paper's); zero: start "
        "at 0 and converge (simulator logs)",
    )
    lz.add_argument(
        "--gps-noise-scale",
        type=_positive,
        default=None,
        help="GPS sigma over the receiver's reported accuracy (default: the pose UKF's "
        "1.7 on simulator logs, 1 on bags, whose NavSatFix covariance is used as it is)",
    )
    lz.add_argument(
        "--out", required=True, help="output folder (trajectory.tum/.png, metrics.json)"
    )
    lz.add_argument(
        "--topic", default=None, metavar="imu=/T,odom=/T,fix=/T",
        help="bags: which topics to read where several fit (default: the first, with a warning)",
    )  # fmt: skip
    _add_force(lz)
    lz.set_defaults(run=cmd_localize)

    ex = sub.add_parser("export", help="a rascal log in another format")
    ex.add_argument("format", choices=("ros2",), help="ros2: a rosbag2 folder, MCAP storage")
    ex.add_argument("log", help="log.mcap from rascal sim or rascal run")
    ex.add_argument("--out", required=True, help="the bag folder to write")
    ex.add_argument("--force", action="store_true", help="replace an existing folder")
    ex.set_defaults(run=cmd_export)

    rn = sub.add_parser("run", help="the main job: a full autonomous mission, recorded")
    rn.add_argument("--scenario", default="rockyard", help="rockyard, mars, moon or a .toml")
    rn.add_argument("--seed", type=_seed, default=1)
    rn.add_argument("--duration", type=_positive, default=600.0, help="mission clock [s]")
    rn.add_argument("--realtime", action="store_true", help="pace to the wall clock")
    _add_live(rn)
    rn.add_argument(
        "--goal",
        type=_goal,
        action="append",
        default=[],
        help="an operator goal T,X,Y: at mission time T [s], go to (X, Y) [m] (repeatable)",
    )
    rn.add_argument("--out", default=None, help="output folder (default runs/<name>)")
    rn.add_argument("--name", default=None, help="run name (default <scenario>-seed<N>)")
    rn.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_set(rn)
    _add_force(rn)
    _add_raw_images(rn)
    rn.set_defaults(run=cmd_run)

    rp = sub.add_parser("report", help="a run's report.html again, from its summary.json and PNGs")
    rp.add_argument("folder", metavar="RUN_DIR", help="a `rascal run` output folder (runs/<name>)")
    rp.set_defaults(run=cmd_report)

    ev = sub.add_parser(
        "evaluate",
        help="a campaign of seeded missions, audited against the truth (docs/campaigns.md)",
    )
    ev.add_argument("campaign", nargs="?", default=None, help="campaign file (TOML)")
    ev.add_argument("--scenarios", nargs="+", default=None, help="default rockyard mars moon")
    ev.add_argument("--seeds", type=_count, default=None, help="missions per cell (default 20)")
    ev.add_argument("--first-seed", type=_seed, default=None, help="default 1")
    ev.add_argument(
        "--duration", type=_positive, default=None, help="mission clock [s], default 600"
    )
    ev.add_argument(
        "--fault", action="append", default=None, metavar="NAME",
        help="a fault axis (repeatable; 'none' is the fault-free mission): "
        + ", ".join(FAULT_NAMES),
    )  # fmt: skip
    ev.add_argument("--jobs", type=_count, default=None, help="parallel missions (default: cores)")
    ev.add_argument(
        "--ray", default=None, metavar="auto|ADDRESS",
        help="run each mission as a Ray task (pip install 'rascal-nav[ray]'); auto: "
        "RAY_ADDRESS or the running local cluster (never starts one)",
    )  # fmt: skip
    ev.add_argument(
        "--retry-failed", action="store_true", help="run again the missions that failed"
    )
    ev.add_argument(
        "--compare", nargs=2, metavar=("DIR_A", "DIR_B"), default=None,
        help="compare two campaigns' folders into --out (compare.md, compare.png)",
    )  # fmt: skip
    ev.add_argument(
        "--out", default=None,
        help="folder for campaign.sqlite, results.json, table.md (default runs/evaluation)",
    )  # fmt: skip
    ev.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_set(ev)
    ev.set_defaults(run=cmd_evaluate)

    mp = sub.add_parser("map", help="replay a log's LIDAR into costmaps (figures 5-7)")
    mp.add_argument("log", help="log.mcap from rascal sim")
    mp.add_argument("--out", required=True, help="output folder")
    mp.add_argument("--goal", type=_two(float, "X,Y"), default=None, help="plan A* to X,Y [m]")
    mp.add_argument(
        "--pose",
        choices=("estimate", "truth"),
        default="estimate",
        help="place sweeps with the localization (default) or the recorded truth",
    )
    mp.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _add_force(mp)
    mp.set_defaults(run=cmd_map)

    cf = sub.add_parser("config", help="print every parameter with its value, unit and meaning")
    cf.add_argument(
        "--scenario", default=None, help="show a scenario's values (default: the defaults)"
    )
    cf.add_argument("--json", action="store_true")
    _add_set(cf)
    cf.set_defaults(run=cmd_config)
    return p


def _terminate(signum, frame):
    # SIGTERM ends a command as Ctrl-C does: its outputs finalized, its exit 143.
    raise Terminated


class Terminated(KeyboardInterrupt):
    """SIGTERM, taken as an interrupt."""


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.run(args)
    except (RascalError, BadFile, CliError) as e:
        print(f"rascal: error: {e}", file=sys.stderr)
        return EXIT_FAILED if not isinstance(e, (BadFile, CliError)) else EXIT_USAGE
    except BrokenPipeError:
        # The reader went away (`rascal config | head`): end quietly (before OSError,
        # of which it is one).
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (ValueError, TypeError, OSError) as e:
        print(f"rascal: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as e:
        what = "terminated" if isinstance(e, Terminated) else "interrupted"
        print(f"rascal: {what}; the outputs written so far are finalized", file=sys.stderr)
        return 143 if isinstance(e, Terminated) else 130


if __name__ == "__main__":
    sys.exit(main())
