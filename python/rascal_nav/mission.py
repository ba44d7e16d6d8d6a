"""The harness of a simulated mission: the Navigator (rascal_nav.navigator) driving the
built-in simulator through the Robot seam (rascal_nav.robot.SimRobot), with what only a
simulation has kept here, apart from the navigator: the true trajectory, contacts and
tip-overs, the own-lethal rule measured from the true motion, the goals' true start
points for the audit, pacing to the wall clock and its latency, and the recording.

Every tick (mission.tick_s of mission clock) the robot is sent the last command and
advanced; its sensor frame goes to the navigator, whose command goes back next tick.
Operator goals come from the scenario's timed list and the command line.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, field

import numpy as np

from rascal_nav import _core
from rascal_nav import config as configuration
from rascal_nav._core import Pose2
from rascal_nav.errors import InvalidConfig
from rascal_nav.navigator import Goal, MapAnchor, Navigator
from rascal_nav.robot import SENSOR_OVERRIDES, SimRobot
from rascal_nav.rotations import Rigid2

__all__ = ["MapAnchor", "MissionResult", "SENSOR_OVERRIDES", "mission_config", "run"]


@dataclass
class MissionResult:
    scenario: str
    seed: int
    duration_s: float
    summary: dict
    #: (N, 12): t, true x, y, yaw, estimated x, y, heading (the pose filter), true roll,
    #: pitch, then x, y, heading in the map frame (what the mission drove by)
    trajectory: np.ndarray
    transitions: list
    tracks: list
    mapper: object
    world: dict
    collected: list = field(default_factory=list)
    config: object = None


def mission_config(scenario="rockyard", overrides: dict | None = None):
    """The configuration a simulated mission runs with: the scenario, the mission's
    sensors (SENSOR_OVERRIDES), then `overrides` (`--set`)."""
    return configuration.load(scenario, {**SENSOR_OVERRIDES, **(overrides or {})})


def run(
    scenario: str = "rockyard",
    seed: int = 1,
    duration_s: float = 600.0,
    *,
    realtime: bool = False,
    recorder=None,
    progress=None,
    operator_goals=(),
    overrides: dict | None = None,
    config=None,
    robot: SimRobot | None = None,
    rate: float | None = None,
    link=None,
    allow_unsafe_teleop: bool = False,
) -> MissionResult:
    """Runs one mission for `duration_s` of mission clock. `operator_goals`: (t, x, y) in
    the world frame; `overrides`: keys as `--set` gives them (or a whole `config`);
    `robot`: the SimRobot of that config to drive (built here when not given); `rate`:
    mission seconds per wall second when paced (`realtime` is 1); `link`: a live
    operator link (rascal_nav.station.OperatorLink) whose inputs are taken every tick."""
    from rascal_nav import sim

    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InvalidConfig(f"duration {duration_s}: must be a positive number of s")
    config = config or mission_config(scenario, overrides)
    robot = robot or SimRobot(config, seed)
    world = robot.world()
    nav = Navigator(config, robot.describe())
    nav.allow_unsafe_teleop = allow_unsafe_teleop
    tick = nav.tick_s
    pace = rate if rate is not None else (1.0 if realtime else None)
    view = None
    if link is not None:
        from rascal_nav.station import StationView

        view = StationView(link)
        if recorder is not None:
            static = recorder.static_transforms
            link.remember("/tf_static", lambda: recorder.tf_static.log(static))
    # Truth and its measures: the harness's, never the navigator's.
    checker = _core.Guard(config.robot)
    pending_operator = sorted([*sim.operator_goals(scenario), *operator_goals])
    trajectory, events = [], []
    travelled = 0.0
    last_true = None
    last_move = None  # (state, map pose, true pose, map, cells covered) at the command
    entered_lethal, lethal_states, lethal_moves = 0, {}, []
    goal_truth = {}  # goal id -> the rover's true position when it was given
    latencies, missed = [], 0
    v, omega = 0.0, 0.0
    wall0 = time.perf_counter()
    steps = int(round(duration_s / tick))
    for step in range(steps):
        t = round((step + 1) * tick, 9)
        robot.command(v, omega)
        frame = robot.sense(t)
        sensed = time.perf_counter()
        if recorder is not None:
            recorder.write(robot.last_batch)
        rover = robot.truth()
        if last_true is not None:
            travelled += math.dist(last_true, (rover["x"], rover["y"]))
        last_true = (rover["x"], rover["y"])
        # The rule, measured: the rover's true motion over the tick, from where it thought
        # it was, on the map it had then; did that take it onto a lethal cell?
        if last_move is not None:
            was_state, was_pose, was_true, was_map, was_covered = last_move
            moved = Pose2(*_moved_by(was_pose, was_true, rover))
            if checker.enters_lethal_at(moved, was_map, was_covered):
                entered_lethal += 1
                lethal_states[was_state] = lethal_states.get(was_state, 0) + 1
                lethal_moves.append({"t": t, "state": was_state, "cmd": (v, omega)})
        for e in robot.last_batch["events"]:
            events.append({**e, "state": nav.state})
        while pending_operator and pending_operator[0][0] <= t:
            _, gx, gy = pending_operator.pop(0)
            nav.operator(Goal(gx, gy))
        if link is not None:
            _operate(nav, link)
        out = nav.step(frame)
        for request in out.requests:
            nav.collected_result(robot.collect(request))
        for tilt in out.tilt:
            robot.hold_tilt(tilt)
        v, omega = out.cmd
        latencies.append(time.perf_counter() - sensed)
        for g in out.goals:
            goal_truth[g["id"]] = (rover["x"], rover["y"])
        # The truth every tick (the audit checks all of it), the estimates once there are.
        nan3 = (math.nan,) * 3
        mine = tuple(out.pose[1:4]) if out.pose is not None else nan3
        in_map = out.map_pose if out.map_pose is not None else nan3
        trajectory.append(
            (t, rover["x"], rover["y"], rover["yaw"], *mine, rover["roll"], rover["pitch"], *in_map)
        )  # fmt: skip
        last_move = None
        if out.footprint_cells is not None:
            last_move = (out.state, nav.est[1:4], rover, nav.base_map, out.footprint_cells)
        if recorder is not None:
            _record(recorder, t, out, nav, link)
        if link is not None:
            link.report(out)
            view.update(t, out, nav, sensed_wall=time.time() - (time.perf_counter() - sensed))
            if frame.images:
                view.image(t, frame.images[-1][1])
        if progress:
            progress(step + 1, steps)
        if pace:
            ahead = t / pace - (time.perf_counter() - wall0)
            if ahead > 0:
                time.sleep(ahead)
            elif -ahead > tick / pace:
                missed += 1  # the command for this tick went out a tick or more late
    wall = time.perf_counter() - wall0
    traj = np.array(trajectory).reshape(-1, 12)
    mine = nav.summary()
    for g in mine["goals"]:
        g["rover_true_xy"] = goal_truth.get(g["id"])
    summary = {
        "scenario": str(scenario),
        "seed": seed,
        "mission_clock_s": duration_s,
        "wall_clock_s": wall,
        "robot": config.robot.as_dict(),
        "overrides": {k: v_ for k, v_ in config.overrides.items() if k not in SENSOR_OVERRIDES},
        **{k: mine[k] for k in ("rocks_seen", "rocks_collected", "points")},
        "collected_per_10_min": mine["rocks_collected"] * 600.0 / duration_s,
        "distance_driven_m": travelled,
        "collisions": sum(1 for e in events if e.get("kind") == "collision"),
        "tip_overs": sum(1 for e in events if e.get("kind") == "tip_over"),
        "moves_into_own_lethal_cells": entered_lethal,
        "moves_into_own_lethal_cells_by_state": lethal_states,
        "moves_into_own_lethal_cells_at": lethal_moves,
        **{
            k: mine[k]
            for k in (
                "guard_stops_by_state",
                "plans_by_margin",
                "time_in_states_s",
                "sweeps_skipped",
                "look_ahead",
                "escapes",
            )
        },
        "localization_error_m": _error_stats(traj[:, 1:3], traj[:, 4:6]),
        "map_frame_error_m": _error_stats(traj[:, 1:3], traj[:, 9:11]),
        "timings_ms": mine["timings_ms"],
        "latency_ms": _latency(latencies, missed, bool(pace)),
        "true_trajectory_sha256": hashlib.sha256(
            np.ascontiguousarray(traj[:, :4]).tobytes()
        ).hexdigest(),
        "localizer_rejected": mine["localizer_rejected"],
        "operator_inputs_refused": mine["operator_inputs_refused"],
        "goals_abandoned": mine["goals_abandoned"],
        "degraded": mine["degraded"],
        "goals": mine["goals"],
        "events": events,
    }
    return MissionResult(
        str(scenario), seed, duration_s, summary, traj, list(nav.machine.log),
        nav.tracker.tracks, nav.mapper, world, nav.collected, config,
    )  # fmt: skip


def _operate(nav, link) -> None:
    """The live operator's inputs since the last tick, and the speed limit."""
    limit = link.speed_limit_changed()
    if limit is not None:
        nav.set_speed_limit(limit)
    for command in link.take():
        nav.operator(command)


def _record(recorder, t: float, out, nav, link=None) -> None:
    import functools

    for tr in out.transitions:
        recorder.log_state(t, tr)
    for g in out.goals:
        recorder.log_goal(t, g)
    if out.costmap is not None:
        recorder.log_costmap(t, out.costmap, nav.res, nav.origin)
    if out.plan is not None:
        recorder.log_path(t, out.plan)
    if link is not None:
        # A client that subscribes late gets the latest of these at once (logged again,
        # so the recording holds them once more at that moment).
        if out.costmap is not None:
            relog = functools.partial(recorder.log_costmap, t, out.costmap, nav.res, nav.origin)
            link.remember("/map/costmap", relog)
        if out.plan is not None:
            link.remember("/plan/path", functools.partial(recorder.log_path, t, out.plan))
        if out.transitions:
            link.remember(
                "/mission/state", functools.partial(recorder.log_state, t, out.transitions[-1])
            )
        if out.goals:
            link.remember("/mission/goal", functools.partial(recorder.log_goal, t, out.goals[-1]))
    recorder.log_cmd(t, *out.cmd)
    if out.map_pose is not None:
        roll, pitch = (out.pose[4], out.pose[5]) if out.pose is not None else (0.0, 0.0)
        recorder.log_base(t, *out.map_pose, roll, pitch)
    if out.goals or out.transitions or out.detections or out.requests:
        goals = _map_goals(nav)
        rocks = [{"x": tr.x, "y": tr.y, "colour": tr.colour, "state": tr.state}
                 for tr in nav.tracker.tracks if tr.sightings >= 2]  # fmt: skip
        recorder.log_markers(t, goals, rocks)
        if link is not None:
            link.remember(
                "/mission/markers", functools.partial(recorder.log_markers, t, goals, rocks)
            )
    if out.pose is not None:
        recorder.log_estimate(t, out.pose[1], out.pose[2], out.pose[3])
    if out.map_in_world is not None:
        recorder.log_odom(t, *out.map_in_world)


def _map_goals(nav) -> list:
    """The navigator's goals in its map frame (odom), with their outcomes."""
    from rascal_nav.navigator import _carried

    active = nav.machine.goal
    out = []
    for record in nav.goals.values():
        gx, gy = record["x"], record["y"]  # in the world, by the filter
        if nav.est is not None and nav.filtered is not None:
            gx, gy = _carried((gx, gy), nav.filtered, nav.est)
        if active is not None and active.id == record["id"]:
            gx, gy = active.x, active.y
        out.append({"id": record["id"], "x": gx, "y": gy, "source": record["source"],
                    "outcome": record["outcome"]})  # fmt: skip
    return out


def _error_stats(truth_xy: np.ndarray, xy: np.ndarray) -> dict:
    err = np.hypot(truth_xy[:, 0] - xy[:, 0], truth_xy[:, 1] - xy[:, 1])
    err = err[np.isfinite(err)]
    return {
        "rmse": float(np.sqrt((err**2).mean())) if len(err) else None,
        "max": float(err.max()) if len(err) else None,
    }


def _latency(latencies: list, missed: int, realtime: bool) -> dict:
    """Sensor frame in to command out, per tick [ms]; deadlines missed when paced."""
    ms = 1e3 * np.asarray(latencies)
    if not len(ms):
        return {"p50": None, "p99": None, "max": None, "missed_deadlines": missed}
    return {
        "p50": float(np.percentile(ms, 50)),
        "p99": float(np.percentile(ms, 99)),
        "max": float(ms.max()),
        "missed_deadlines": missed if realtime else None,
    }


def _moved_by(pose, true_before: dict, true_after: dict):
    """`pose` (x, y, heading) moved by the rover's true motion between two instants (in
    its body frame)."""
    true = Rigid2.between(pose, [true_before[k] for k in ("x", "y", "yaw")])
    return tuple(true.pose([true_after[k] for k in ("x", "y", "yaw")]))
