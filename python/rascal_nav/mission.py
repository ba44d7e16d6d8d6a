"""The main job: a full autonomous mission on the simulated rover.

Every 0.1 s of mission clock the simulator advances; its IMU, encoder and GPS messages
feed the streaming localizer; camera frames (twice a second) feed the colour classifier
and its tracker; the paper's state machine (rascal-mission) takes the events and says
what to do, and this loop does it: the calibration drive (Initial), turning to face a
goal and standing still through a tilt sweep into the global map (Scan), A* on the
inflated map, the rollout controller along the plan (Follow), backing up (recovery).
Goals come from the tracker (the most valuable rock per metre away) or, with none in
sight, from exploration waypoints; operator goals come from the scenario's timed list.
A rock within reach of the rover's centre when its goal is reached is collected (the
simulator removes it and scores it).

The mission keeps its map, plans and pose in a frame of its own (REP-105's odom: it
moves with the wheel odometry and the gyro, never with a GPS fix), which follows the
filter's pose by a few centimetres at each sweep (MapAnchor). The filter's pose wanders
by 0.1-0.3 m in ten seconds with the GPS; a map placed with it and a rover steered by
it disagree by as much next to a rock.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from rascal_nav import _core
from rascal_nav.classifier import CLASS_RGB, Camera, Tracker, detect
from rascal_nav.localization import magnetic_field_enu
from rascal_nav.mapping import Mapper, grid_around, sweep_bounds
from rascal_nav.planning import Costmap, plan
from rascal_nav.rotations import Rigid2

TICK_S = 0.1
#: The mission's sensors differ from a scenario's defaults only here: the camera takes
#: the classifier's two frames a second (rendering the scenario's five cost a quarter
#: of the mission's time), and the IMU has its magnetometer (one of the paper's
#: improvements): GPS course alone let the heading drift 6-9 degrees between straight
#: drives, and the map's rocks with it.
SENSOR_OVERRIDES = {"camera.rate_hz": 2.0, "imu.magnetometer": True}
#: The magnetometer's heading: its standard deviation [rad] and how often it is fused [s].
HEADING_SIGMA_RAD, HEADING_INTERVAL_S = 0.05, 1.0
#: How far the map reaches past the world's edge [m].
MAP_MARGIN_M = 4.0
#: Reach of the collecting arm from the rover's centre [m].
REACH_M = 0.9
#: Exploration: waypoints on rings around the start [m].
EXPLORE_RINGS_M = (7.0, 13.0, 19.0)
#: A Scan's sweep is one pass of the tilt servo, bottom to top or top to bottom (every
#: tilt once), not a full cycle: half the time standing still.
HALF_SWEEPS = True
#: The controller keeps this much more than the footprint on every side [m]: rocks sit
#: in the map where the pose put them at their sweep (and older sweeps, by their own
#: anchoring), and the odometry drifts from there with the wheels' slip (2-5% of the
#: distance). The guard and the audit keep the real footprint.
CONTROL_PADDING_M = 0.15
#: The padded footprint's inscribed radius [m]: the costmap's inscribed cells (253).
INSCRIBED_RADIUS_M = 0.3 + CONTROL_PADDING_M
#: Clearance the plan keeps from obstacles where it can: the inscribed radius plus a
#: margin for the localization error. Where no path keeps it (a gap narrower than
#: 1 m, a goal among rocks), the plan keeps the inscribed radius only.
SAFE_RADIUS_M = INSCRIBED_RADIUS_M + 0.2
#: Nav2's inflation: cost 252 exp(-k (d - inscribed)) out to the inflation radius.
COST_SCALING_PER_M = 3.0
INFLATION_RADIUS_M = 1.2
#: The cost at SAFE_RADIUS_M: the safe plan's lethal threshold.
SAFE_COST = int(round(252 * math.exp(-COST_SCALING_PER_M * (SAFE_RADIUS_M - INSCRIBED_RADIUS_M))))
#: How near a goal the plan may end when the goal itself cannot be entered [m]: a rock
#: within the arm's reach, an exploration waypoint anywhere near.
GOAL_SLACK_M = {"rock": 0.8, "operator": 1.0, "waypoint": 2.0}
#: Following, the goal is reached this near it, wherever the plan ends [m]: a rock
#: well inside the arm's reach (its track may be 0.3 m off the rock), an operator's goal
#: or a waypoint within its slack.
ARRIVED_M = {"rock": REACH_M - 0.3, "operator": 1.0, "waypoint": 2.0}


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
    mapper: Mapper
    world: dict
    collected: list = field(default_factory=list)


def _explore_waypoints(start_xy, half_size: float):
    out = []
    for ring in EXPLORE_RINGS_M:
        for k in range(8):
            a = k * math.pi / 4 + ring * 0.1
            x, y = start_xy[0] + ring * math.cos(a), start_xy[1] + ring * math.sin(a)
            if abs(x) < half_size - 2 and abs(y) < half_size - 2:
                out.append((x, y))
    return out


def run(
    scenario: str = "rockyard",
    seed: int = 1,
    duration_s: float = 600.0,
    *,
    realtime: bool = False,
    recorder=None,
    progress=None,
    operator_goals=(),
) -> MissionResult:
    """Runs one mission for `duration_s` of mission clock. `operator_goals`: (t, x, y)."""
    from rascal_nav import sim

    s = sim.Simulator(scenario, seed=seed, overrides=SENSOR_OVERRIDES)
    world = s.world()
    params = {p["key"]: p["value"] for p in sim.params(scenario, SENSOR_OVERRIDES)}
    camera = Camera.from_params(params)
    wheel_radius = float(params["rover.wheel_radius_m"])
    half = float(params["world.size_m"]) / 2
    start = (float(params["world.start_x_m"]), float(params["world.start_y_m"]))
    points = {c: int(params[f"world.points_{c}"]) for c in CLASS_RGB}
    tracker = Tracker(points=points)
    # The map frame drifts from the world's by up to a few metres (see MapAnchor): the
    # map reaches that far past the world's edge.
    rows, cols, origin = grid_around(np.array([[-half, -half], [half, half]]), MAP_MARGIN_M, 0.1)
    mapper = Mapper(
        rows, cols, 0.1, origin, mount=world["lidar_mount"],
        inscribed_radius_m=INSCRIBED_RADIUS_M, inflation_radius_m=INFLATION_RADIUS_M,
        cost_scaling_factor=COST_SCALING_PER_M,
    )  # fmt: skip
    # The map's arrays, copied out of Rust once per sweep (the map changes only then),
    # not on every tick that reads them.
    view = {}

    def refresh_view():
        view["base"], view["costmap"], view["ground"] = (
            mapper.base, mapper.costmap, mapper.ground_z,
        )  # fmt: skip
        view["controller_map"] = Costmap(view["costmap"], resolution=0.1, origin=origin)

    refresh_view()
    field = None
    if params["imu.magnetometer"]:
        strength = (
            params[f"imu.mag_{k}"] for k in ("field_ut", "inclination_deg", "declination_deg")
        )
        field = (*magnetic_field_enu(*strength), HEADING_SIGMA_RAD, HEADING_INTERVAL_S)
    localizer = _core.Localizer(
        world["datum"], wheel_radius, int(params["encoders.ticks_per_rev"]), magnetometer=field
    )
    machine = _core.MissionMachine()
    controller = _core.Controller({"footprint_padding_m": CONTROL_PADDING_M})
    waypoints = _explore_waypoints(start, half)
    pending_operator = sorted([*sim.operator_goals(scenario), *operator_goals])
    t, v, omega = 0.0, 0.0, 0.0
    filtered = None  # the pose filter's latest estimate (t, x, y, heading, roll, pitch)
    anchor = None  # the odometry frame's pose in the map frame (see MapAnchor)
    est = None  # the pose in the map frame, as the filter's tuple: what the mission uses
    poses = []  # map-frame (t, x, y, 0, roll, pitch, heading) for sweeps
    scans = {"t": [], "tilt": [], "ranges": []}
    sweep_from = None
    motion = None  # (kind, target) for face / back_up / forward / turn
    path = None
    goal_xy = None
    goal_ids = {}  # mission goal id -> (kind, track id or None)
    goals = {}  # mission goal id -> its record: where, when, from where, how it ended
    next_id = 1
    trajectory, events = [], []
    collected, abandoned = [], []
    timings = {"plan_ms": [], "control_ms": [], "map_ms": []}
    last_detect = -1.0
    wall0 = time.perf_counter()
    response = Response.of(params)
    travelled = 0.0  # true distance driven (the summary's)
    odometer = 0.0  # distance driven by the odometry (what the rover knows)
    turn_odometer = 0.0  # and the angle turned [rad]
    anchored_at = (0.0, 0.0)  # both at the last anchoring
    last_odom = None
    last_true = None
    entered_lethal = 0
    lethal_states = {}
    lethal_moves = []  # when, in which state, under which command
    guard_stops = {}
    margins = {"safe": 0, "footprint": 0}  # plans by the margin they keep
    last_move = None  # (state, estimated pose, true pose, map, cells covered) at the command

    def give_goal(kind: str, x: float, y: float, source: str, track=None):
        """A goal in the map frame (a rock's track) or, for operator goals and waypoints,
        in the world: then placed where the filter says it is from the rover."""
        nonlocal next_id
        goal_ids[next_id] = (kind, track)
        rover = s.rover()
        if kind == "rock":
            wx, wy = _carried((x, y), est, filtered)
        else:
            (wx, wy), (x, y) = (x, y), _carried((x, y), filtered, est)
        goals[next_id] = {
            "id": next_id, "kind": kind, "source": source, "x": wx, "y": wy, "t_given": t,
            "slack_m": GOAL_SLACK_M[kind], "rover_true_xy": (rover["x"], rover["y"]),
            "outcome": "active",
        }  # fmt: skip
        handle({"kind": "goal", "id": next_id, "x": x, "y": y, "source": source})
        next_id += 1

    def handle(event: dict):
        nonlocal motion, path, goal_xy, sweep_from, v, omega
        before = machine.transitions
        actions = machine.handle(event)
        if recorder is not None:
            for tr in machine.log_since(before):
                recorder.log_state(t, tr)
            if event["kind"] == "goal":
                recorder.log_goal(t, {k: event[k] for k in ("id", "x", "y", "source")} | {"t": t})
        for a in actions:
            kind = a["kind"]
            if kind == "stop":
                v, omega, motion = 0.0, 0.0, None
            elif kind == "face_goal":
                goal_xy = (a["x"], a["y"])
                motion = ("face", goal_xy)
            elif kind == "sweep":
                v, omega, motion = 0.0, 0.0, None
                sweep_from = len(scans["t"])
                reanchor()
            elif kind == "plan":
                do_plan(current_goal((a["x"], a["y"])))
            elif kind == "follow":
                motion = ("follow", None)
            elif kind in ("back_up", "forward"):
                sign = -1.0 if kind == "back_up" else 1.0
                motion = ("straight", (sign, a["distance_m"], odometer))
            elif kind == "turn":
                motion = ("turn", a["angle_rad"])
            elif kind == "goal_done":
                finish_goal(a["id"], reached=True)
            elif kind == "goal_abandoned":
                finish_goal(a["id"], reached=False, reason=a["reason"])

    def reanchor():
        """Before a sweep (the rover stands still) the map frame moves towards the
        filter's pose, by at most a few centimetres (see ANCHOR_STEP_PER_M): between sweeps
        the mission's pose moves with the odometry only, so what the sweeps mapped stays
        where it is relative to the rover while the filter's pose moves with each GPS
        fix (by 0.1 m in 10 s, and 0.3 m at times); the map frame follows the filter
        slowly, so that goals given in the world stay where they are."""
        nonlocal anchor, est, anchored_at
        odom, mine = localizer.odometry, (filtered[1], filtered[2], filtered[3])
        if anchor is None or machine.state == "Initial":
            anchor = MapAnchor.between(mine, odom)
        else:
            moved, turned = odometer - anchored_at[0], turn_odometer - anchored_at[1]
            anchor = anchor.towards(
                mine, odom, ANCHOR_STEP_PER_M * moved + ANCHOR_STEP_PER_RAD * turned,
                ANCHOR_TURN_PER_M * moved + ANCHOR_TURN_PER_RAD * turned,
            )  # fmt: skip
        anchored_at = (odometer, turn_odometer)
        est = (filtered[0], *anchor.pose(odom), filtered[4], filtered[5])
        # The sweep's scans all come after this: poses from the new anchor only.
        poses[:] = [(est[0], est[1], est[2], 0.0, est[4], est[5], est[3])]

    def current_goal(fallback):
        """A rock's goal moves with its track: nearer sightings place it better."""
        goal = machine.goal
        if goal is not None and goal_ids.get(goal[0], ("", None))[0] == "rock":
            track = tracker.tracks[goal_ids[goal[0]][1]]
            return (track.x, track.y)
        return fallback

    def finish_goal(goal_id: int, reached: bool, reason: str = ""):
        what = goal_ids.get(goal_id)
        if what is None:
            return
        record = goals[goal_id]
        record["t_end"] = t
        if reached:
            record["outcome"] = "reached"
        else:
            record["outcome"] = "replaced" if reason.startswith("replaced") else "abandoned"
            record["reason"] = reason
        kind, ref = what
        if kind == "rock":
            track = tracker.tracks[ref]
            rover = s.rover()
            rock = _nearest_target(s.world(), track, (rover["x"], rover["y"]))
            if reached and rock is not None and rock[1] <= REACH_M:
                got = s.collect(rock[0])
                if got is not None:
                    track.state = "collected"
                    record = {"t": t, "rock": int(rock[0]), "colour": track.colour, "points": got}
                    collected.append(record)
                    return
            track.state = "abandoned" if not reached else "missed"
            near = "none" if rock is None else f"{rock[1]:.2f} m"
            why = reason or f"no {track.colour} rock within reach (nearest {near})"
            abandoned.append({"t": t, "track": ref, "reason": why})

    def do_plan(goal):
        nonlocal path
        t0 = time.perf_counter()
        cells = view["costmap"]
        to_cell = lambda x, y: (int((y - origin[1]) // 0.1), int((x - origin[0]) // 0.1))  # noqa: E731
        active = goals.get(machine.goal[0]) if machine.goal is not None else None
        slack = int(round((active["slack_m"] if active else 1.0) / 0.1))
        try:
            # The safe margin first; the footprint's own where the safe one finds nothing.
            for k, lethal in enumerate((SAFE_COST, 253)):
                target = _nearest_free(cells, to_cell(*goal), slack, lethal)
                # Inside the margin already: plan from the nearest free cell (the
                # controller checks the real footprint against lethal cells).
                here = _nearest_free(cells, to_cell(est[1], est[2]), 10, lethal)
                try:
                    p = plan(cells, here, target, resolution=0.1, lethal=lethal)
                    break
                except Exception:  # noqa: BLE001 - tried again with the narrower margin
                    if k == 1:
                        raise
            margins[("safe", "footprint")[k]] += 1
            timings["plan_ms"].append(1e3 * (time.perf_counter() - t0))
            xy = np.column_stack(
                [origin[0] + (p.cells[:, 1] + 0.5) * 0.1, origin[1] + (p.cells[:, 0] + 0.5) * 0.1]
            )
            path = xy
            controller.reset()  # a new plan: the oscillation critic starts afresh
            if recorder is not None:
                recorder.log_path(t, xy)
            handle({"kind": "planned", "length_m": float(p.length_m)})
        except Exception as e:  # noqa: BLE001 - every planning error is the same event
            timings["plan_ms"].append(1e3 * (time.perf_counter() - t0))
            handle({"kind": "plan_failed", "reason": str(e)})

    steps = int(round(duration_s / TICK_S))
    for step in range(steps):
        t = round((step + 1) * TICK_S, 9)
        s.command(v, omega)
        response.step(v, omega, TICK_S)  # the velocity the rover will have at t
        batch = s.run(t)
        if recorder is not None:
            recorder.write(batch)
        rover = s.rover()
        if last_true is not None:
            travelled += math.dist(last_true, (rover["x"], rover["y"]))
        last_true = (rover["x"], rover["y"])
        # The rule, measured: the rover's true motion over the tick, from where it thought
        # it was, on the map it had then; did that take it onto a lethal cell?
        if last_move is not None:
            was_state, was_est, was_true, was_map, was_covered = last_move
            moved = _moved_by(was_est, was_true, rover)
            _, onto = _footprint_cells(was_map, origin, moved)
            if np.setdiff1d(onto, was_covered, assume_unique=True).size:
                entered_lethal += 1
                lethal_states[was_state] = lethal_states.get(was_state, 0) + 1
                lethal_moves.append({"t": t, "state": was_state, "cmd": (v, omega)})
        for e in batch["events"]:
            events.append({**e, "state": machine.state})
        scans["t"].extend(batch["scan_t"].tolist())
        scans["tilt"].extend(batch["scan_tilt"].tolist())
        scans["ranges"].extend(list(batch["scan_ranges"]))
        estimate = localizer.feed(batch["imu"], batch["wheels"], batch["gps"])
        odom = localizer.odometry
        if last_odom is not None:
            odometer += math.dist(last_odom[:2], odom[:2])
            turn_odometer += abs(_wrap(odom[2] - last_odom[2]))
        last_odom = odom
        if estimate is not None:
            filtered = estimate
            if anchor is None or machine.state == "Initial":
                reanchor()  # no map yet: the map frame follows the filter
            else:
                est = (filtered[0], *anchor.pose(odom), filtered[4], filtered[5])
                poses.append((est[0], est[1], est[2], 0.0, est[4], est[5], est[3]))
        # The truth every tick (the audit checks all of it), the estimates once there are.
        nan3 = (math.nan,) * 3
        mine = (filtered[1], filtered[2], filtered[3]) if filtered is not None else nan3
        in_map = (est[1], est[2], est[3]) if est is not None else nan3
        trajectory.append(
            (t, rover["x"], rover["y"], rover["yaw"], *mine, rover["roll"], rover["pitch"], *in_map)
        )  # fmt: skip
        state = machine.state
        if est is not None:
            handle({"kind": "tick", "t": t, "x": est[1], "y": est[2], "heading": est[3]})
        # Initial: the calibration drive, straight ahead until the pose is good.
        if state == "Initial":
            if localizer.started and est is not None:
                handle({"kind": "pose_ready"})
            else:
                v, omega = 0.4, 0.0
            continue
        # Operator goals at their times.
        while pending_operator and pending_operator[0][0] <= t:
            _, gx, gy = pending_operator.pop(0)
            give_goal("operator", gx, gy, "operator")
        # The classifier, twice a second.
        if batch["images"] and t - last_detect >= 0.45 and est is not None:
            last_detect = t
            _, image = batch["images"][-1]
            pose5 = (est[1], est[2], est[3], est[4], est[5])
            heights = view["ground"]

            def ground(x, y, heights=heights):
                r, c = int((y - origin[1]) // 0.1), int((x - origin[0]) // 0.1)
                inside = 0 <= r < heights.shape[0] and 0 <= c < heights.shape[1]
                return float(heights[r, c]) if inside else math.nan

            under = ground(est[1], est[2])
            rover_z = under + wheel_radius if math.isfinite(under) else 0.0
            for d in detect(image):
                xy = camera.ground_point(d.u, d.v, pose5, ground, rover_z)
                if xy is not None:
                    tracker.add(d.colour, xy, d.confidence, (est[1], est[2]))
        state = machine.state
        if state == "Wait":
            best = tracker.best((est[1], est[2]), min_sightings=3)
            if best is not None:
                best.state = "goal"
                give_goal("rock", best.x, best.y, "classifier", track=best.id)
            elif waypoints:
                wx, wy = waypoints.pop(0)
                give_goal("waypoint", wx, wy, "classifier")
        # Cells under the footprint now (the estimate does not change before the guard).
        covered = _footprint_cells(view["base"], origin, est)[0] if est is not None else None
        covered_for = (est, view["base"])
        # Do what the state asks.
        state = machine.state
        if motion and motion[0] == "face":
            err = _wrap(math.atan2(motion[1][1] - est[2], motion[1][0] - est[1]) - est[3])
            # Turning in place sweeps the footprint's corners round a circle: with an
            # obstacle inside it, scan where it stands (the LIDAR sees 270 degrees).
            if abs(err) < 0.08 or _obstacle_within(view["base"], origin, est, SWEPT_RADIUS_M):
                v, omega, motion = 0.0, 0.0, None
                handle({"kind": "faced"})
            else:
                v, omega = 0.0, max(-0.6, min(0.6, 1.5 * err))
        elif state == "Scan/sweeping" and sweep_from is not None:
            tilts = np.array(scans["tilt"][sweep_from:])
            bounds = sweep_bounds(tilts, half=HALF_SWEEPS)
            if bounds:
                a, b = bounds[0]
                a, b = a + sweep_from, b + sweep_from
                t0 = time.perf_counter()
                mapper.integrate(
                    np.array(scans["t"][a:b]),
                    np.array(scans["ranges"][a:b]),
                    world["lidar_angles"],
                    np.column_stack([scans["t"], scans["tilt"]]),
                    np.array(poses),
                )
                timings["map_ms"].append(1e3 * (time.perf_counter() - t0))
                refresh_view()
                if recorder is not None:
                    recorder.log_costmap(t, view["costmap"], 0.1, origin)
                sweep_from = None
                handle({"kind": "sweep_done"})
        elif motion and motion[0] == "follow" and path is not None:
            t0 = time.perf_counter()
            cm = view["controller_map"]
            # To the plan's end: the goal itself may be a rock, or inside its margin.
            pose = (est[1], est[2], est[3])
            end = (float(path[-1, 0]), float(path[-1, 1]), None)
            out = controller.compute(pose, (v, omega), path, end, cm)
            timings["control_ms"].append(1e3 * (time.perf_counter() - t0))
            # The goal is reached within ARRIVED_M of the goal itself, wherever the plan
            # ends: the plan's end is only the nearest cell it could enter, and among
            # rocks the padded footprint may never get there.
            gid, gx, gy, _ = machine.goal
            gx, gy = current_goal((gx, gy))
            if math.dist((est[1], est[2]), (gx, gy)) <= ARRIVED_M[goals[gid]["kind"]]:
                out = {"kind": "reached"}
            if out["kind"] == "drive":
                v, omega = out["v"], out["omega"]
            elif out["kind"] == "reached":
                v, omega, motion = 0.0, 0.0, None
                handle({"kind": "goal_reached"})
            else:
                v, omega, motion = 0.0, 0.0, None
                handle({"kind": "blocked", "reason": out["reason"]})
        elif motion and motion[0] == "straight":
            sign, distance, from_travelled = motion[1]
            # Blind behind (the LIDAR sees 270 degrees ahead), but not to the map: stop
            # short of a cell it holds lethal.
            _, ahead = _footprint_cells(view["base"], origin, est, back_m=-0.15 * sign)
            if odometer - from_travelled >= distance or np.setdiff1d(ahead, covered).size:
                v, omega, motion = 0.0, 0.0, None
                handle({"kind": "motion_done"})
            else:
                v, omega = 0.2 * sign, 0.0
        elif motion and motion[0] == "turn":
            v, omega, motion = 0.0, 0.0, None
            handle({"kind": "motion_done"})
        # The guard (Nav2's collision monitor, on the rover's own map): no command that
        # would take the footprint onto a lethal cell it is not on already.
        if est is not None and (v != 0.0 or omega != 0.0):
            guarded = _footprint_cells(view["base"], origin, est, pad_m=GUARD_MARGIN_M)[0]
            if _command_enters_lethal(
                view["base"], origin, est, response, v, omega, covered, guarded
            ):
                what = machine.state
                guard_stops[what] = guard_stops.get(what, 0) + 1
                v, omega, was = 0.0, 0.0, motion
                motion = None
                if was and was[0] == "follow":
                    handle(
                        {"kind": "blocked", "reason": "the guard: the command enters a lethal cell"}
                    )
                elif was and was[0] == "face":
                    handle({"kind": "faced"})
                elif was and was[0] == "straight":
                    handle({"kind": "motion_done"})
        # Measured whatever the command (a rover told to stop still coasts).
        # (From the pose and map the tick ends with: an anchoring moves the pose, and a
        # sweep the map, under a rover that has not moved.)
        if est is not None and (est is not covered_for[0] or view["base"] is not covered_for[1]):
            covered = _footprint_cells(view["base"], origin, est)[0]
        last_move = None if est is None else (machine.state, est, rover, view["base"], covered)
        # Drop scans no sweep will need (keep a full cycle).
        if sweep_from is None and len(scans["t"]) > 400:
            for k in scans:
                del scans[k][:-200]
        if recorder is not None:
            recorder.log_cmd(t, v, omega)
            if filtered is not None:
                recorder.log_estimate(t, filtered[1], filtered[2], filtered[3])
                # Where the mission's frame is in the world, by the filter's pose.
                odom_in_map = Rigid2.between(filtered[1:4], est[1:4])
                recorder.log_odom(t, odom_in_map.x, odom_in_map.y, odom_in_map.heading)
        if progress:
            progress(step + 1, steps)
        if realtime:
            ahead = t - (time.perf_counter() - wall0)
            if ahead > 0:
                time.sleep(ahead)
    wall = time.perf_counter() - wall0
    traj = np.array(trajectory).reshape(-1, 12)
    err = np.hypot(traj[:, 1] - traj[:, 4], traj[:, 2] - traj[:, 5])
    err = err[np.isfinite(err)]
    map_err = np.hypot(traj[:, 1] - traj[:, 9], traj[:, 2] - traj[:, 10])
    map_err = map_err[np.isfinite(map_err)]
    collisions = sum(1 for e in events if e.get("kind") == "collision")
    tipovers = sum(1 for e in events if e.get("kind") == "tip_over")
    summary = {
        "scenario": scenario,
        "seed": seed,
        "mission_clock_s": duration_s,
        "wall_clock_s": wall,
        "rocks_seen": sum(1 for tr in tracker.tracks if tr.sightings >= 2),
        "rocks_collected": len(collected),
        "points": int(sum(c["points"] for c in collected)),
        "collected_per_10_min": len(collected) * 600.0 / duration_s,
        "distance_driven_m": travelled,
        "collisions": collisions,
        "tip_overs": tipovers,
        "moves_into_own_lethal_cells": entered_lethal,
        "moves_into_own_lethal_cells_by_state": lethal_states,
        "moves_into_own_lethal_cells_at": lethal_moves,
        "guard_stops_by_state": guard_stops,
        "plans_by_margin": margins,
        "time_in_states_s": dict(machine.time_in_states),
        "localization_error_m": {
            "rmse": float(np.sqrt((err**2).mean())) if len(err) else None,
            "max": float(err.max()) if len(err) else None,
        },
        "map_frame_error_m": {
            "rmse": float(np.sqrt((map_err**2).mean())) if len(map_err) else None,
            "max": float(map_err.max()) if len(map_err) else None,
        },
        "timings_ms": {
            k: {"median": float(np.median(v_)), "max": float(np.max(v_)), "count": len(v_)}
            for k, v_ in timings.items()
            if v_
        },
        "goals_abandoned": abandoned,
        "goals": list(goals.values()),
        "events": events,
    }
    return MissionResult(
        scenario,
        seed,
        duration_s,
        summary,
        traj,
        list(machine.log),
        tracker.tracks,
        mapper,
        world,
        collected,
    )


def _nearest_free(cells: np.ndarray, cell, slack: int, lethal: int):
    """`cell`, or the nearest cell within `slack` cells that the planner may enter
    (cost under `lethal`, or unknown)."""
    r, c = cell
    if not (0 <= r < cells.shape[0] and 0 <= c < cells.shape[1]) or cells[r, c] < lethal:
        return cell
    r0, c0 = max(r - slack, 0), max(c - slack, 0)
    window = cells[r0 : r + slack + 1, c0 : c + slack + 1]
    free = np.argwhere((window < lethal) | (window == 255))
    if len(free) == 0:
        return cell
    k = np.argmin(((free - (r - r0, c - c0)) ** 2).sum(axis=1))
    return int(free[k][0] + r0), int(free[k][1] + c0)


#: The circle the footprint's corners sweep turning in place, plus the margin [m].
SWEPT_RADIUS_M = 0.54 + 0.25


@functools.cache
def _footprint_points(pad_m: float = 0.0) -> np.ndarray:
    """Sample points of the 0.9 x 0.6 m footprint grown by `pad_m` a side, in the body
    frame, every 0.05 m (half a cell) and on its edges."""
    hl, hw = 0.45 + pad_m, 0.3 + pad_m
    xs = np.linspace(-hl, hl, int(math.ceil(2 * hl / 0.05)) + 1)
    ys = np.linspace(-hw, hw, int(math.ceil(2 * hw / 0.05)) + 1)
    return np.array([(x, y) for x in xs for y in ys])


def _footprint_cells(base: np.ndarray, origin, est, back_m: float = 0.0, pad_m: float = 0.0):
    """Cells under the footprint (grown by `pad_m` a side) at the estimated pose (moved
    `back_m` backwards), and those of them the map holds lethal, as sorted flat indices
    into `base`. The pose's x, y, heading (est[1:4]) may be arrays of poses: then the
    cells under any of them."""
    points = _footprint_points(pad_m)
    x0, y0, h0 = (np.asarray(est[k], float).reshape(-1, 1) for k in (1, 2, 3))
    c, s_ = np.cos(h0), np.sin(h0)
    bx = points[:, 0] - back_m
    x = (x0 + c * bx - s_ * points[:, 1]).ravel()
    y = (y0 + s_ * bx + c * points[:, 1]).ravel()
    cols = ((x - origin[0]) // 0.1).astype(int)
    rows = ((y - origin[1]) // 0.1).astype(int)
    ok = (rows >= 0) & (rows < base.shape[0]) & (cols >= 0) & (cols < base.shape[1])
    cells = np.unique(rows[ok] * base.shape[1] + cols[ok])
    return cells, cells[base.ravel()[cells] == 254]


#: How far the map frame may move towards the filter's pose at an anchoring, in parts
#: of the distance driven [m/m] and the angle turned [m/rad] since the last one; and
#: how far it may turn [rad/m, rad/rad]. It keeps up with the odometry's drift (wheel
#: slip, 2-5% of the distance) and keeps successive sweeps within a few centimetres of
#: each other where they overlap; a rover standing still keeps its map where it is.
ANCHOR_STEP_PER_M, ANCHOR_STEP_PER_RAD = 0.04, 0.02
ANCHOR_TURN_PER_M, ANCHOR_TURN_PER_RAD = 0.003, 0.01


@dataclass(frozen=True)
class MapAnchor(Rigid2):
    """Where the odometry frame sits in the mission's map frame, as ROS's map -> odom:
    the mission's pose is the odometry's, carried by it (`pose(odom)`). Set from the
    filter's pose at each sweep, so it jumps only then (with the rover still), never
    with a GPS fix between sweeps."""

    def towards(self, pose, odom, step_m: float, step_rad: float) -> MapAnchor:
        """The anchor moved so that the rover's map pose goes towards `pose` by at most
        `step_m` and `step_rad` (turning about the rover, not the odometry's origin)."""
        x, y, h = self.pose(odom)
        dx, dy = pose[0] - x, pose[1] - y
        k = min(1.0, step_m / max(math.hypot(dx, dy), 1e-12))
        dh = max(-step_rad, min(step_rad, _wrap(pose[2] - h)))
        return MapAnchor.between((x + k * dx, y + k * dy, h + dh), odom)


@dataclass
class Response:
    """The rover's response to commands, as the simulator models it: first order with
    a time constant, then the acceleration limits. It tracks the velocity the rover
    has (not the one commanded) for the guard."""

    tau_s: float
    max_accel: float
    max_yaw_accel: float
    v: float = 0.0
    omega: float = 0.0

    @classmethod
    def of(cls, params: dict) -> Response:
        return cls(
            float(params["rover.response_tau_s"]), float(params["rover.max_accel_mps2"]),
            float(params["rover.max_yaw_accel_radps2"]),
        )  # fmt: skip

    @property
    def moving(self) -> bool:
        return abs(self.v) > 1e-3 or abs(self.omega) > 1e-3

    def step(self, v_cmd: float, omega_cmd: float, dt: float, substep: float = 0.01) -> None:
        for _ in range(max(1, int(round(dt / substep)))):
            k = substep / (self.tau_s + substep)
            a, b = self.max_accel * substep, self.max_yaw_accel * substep
            self.v += min(max((v_cmd - self.v) * k, -a), a)
            self.omega += min(max((omega_cmd - self.omega) * k, -b), b)


#: The guard's margin round the footprint [m]: the pose moves against the map with the
#: odometry's drift and at each anchoring, so a braking path found clear from one pose
#: is still clear from the next.
GUARD_MARGIN_M = 0.05
#: How long the guard follows a command before braking [s], and the step of its path.
GUARD_COMMAND_S = 0.1
GUARD_STEP_S = 0.05


def _braking_path(est, response: Response, v: float, omega: float):
    """Poses (x, y, heading arrays) the rover passes holding (v, omega) for one tick and
    then braking to a stop, from its present velocity (its response to commands)."""
    r = Response(
        response.tau_s, response.max_accel, response.max_yaw_accel, response.v, response.omega
    )
    x, y, h = est[1], est[2], est[3]
    xs, ys, hs = [], [], []
    t = 0.0
    while t < 3.0:
        commanded = t < GUARD_COMMAND_S
        r.step(v if commanded else 0.0, omega if commanded else 0.0, GUARD_STEP_S, substep=0.025)
        h_mid = h + r.omega * GUARD_STEP_S / 2
        x, y = x + r.v * GUARD_STEP_S * math.cos(h_mid), y + r.v * GUARD_STEP_S * math.sin(h_mid)
        h += r.omega * GUARD_STEP_S
        xs.append(x), ys.append(y), hs.append(h)
        t += GUARD_STEP_S
        if not commanded and not r.moving:
            break
    return np.array(xs), np.array(ys), np.array(hs)


def _command_enters_lethal(base, origin, est, response, v, omega, covered, guarded) -> bool:
    """Holding (v, omega) for one tick, then braking, puts the footprint on a lethal cell
    it is not on now (`covered`, flat indices), or the footprint grown by the guard's
    margin on one that grown footprint is not on now (`guarded`). Checked every tick,
    this keeps a safe way to stop always open: the command is refused while braking is
    still safe."""
    x, y, heading = _braking_path(est, response, v, omega)
    path = (None, x, y, heading)
    _, near = _footprint_cells(base, origin, path, pad_m=GUARD_MARGIN_M)
    if np.setdiff1d(near, guarded, assume_unique=True).size:
        return True
    _, onto = _footprint_cells(base, origin, path)
    return bool(np.setdiff1d(onto, covered, assume_unique=True).size)


def _moved_by(est, true_before: dict, true_after: dict):
    """The estimated pose moved by the rover's true motion between two instants (in
    its body frame), as an estimate tuple (only x, y, heading are filled)."""
    true = Rigid2.between(est[1:4], [true_before[k] for k in ("x", "y", "yaw")])
    return (None, *true.pose([true_after[k] for k in ("x", "y", "yaw")]))


def _carried(xy, frame_from, frame_to):
    """A point where `frame_to` (a pose tuple, x, y, heading at [1:4]) has it, given
    where `frame_from` has it: the rover's pose in two frames (the map's and the
    filter's) carries a point between them."""
    return Rigid2(*frame_to[1:4]).point(*Rigid2(*frame_from[1:4]).local(*xy))


def _obstacle_within(base: np.ndarray, origin, est, radius: float) -> bool:
    r0 = int((est[2] - radius - origin[1]) // 0.1)
    c0 = int((est[1] - radius - origin[0]) // 0.1)
    n = int(math.ceil(2 * radius / 0.1)) + 1
    window = base[max(r0, 0) : r0 + n, max(c0, 0) : c0 + n]
    rr, cc = np.mgrid[0 : window.shape[0], 0 : window.shape[1]]
    x = origin[0] + (max(c0, 0) + cc + 0.5) * 0.1
    y = origin[1] + (max(r0, 0) + rr + 0.5) * 0.1
    near = np.hypot(x - est[1], y - est[2]) <= radius
    return bool((window[near] == 254).any())


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _nearest_target(world: dict, track, rover_xy):
    """The present target rock of the track's colour nearest the rover: (id, distance)."""
    names = list(world["rock_columns"])
    ix, iy, ip = names.index("x"), names.index("y"), names.index("present")
    best = None
    for k, (row, colour) in enumerate(zip(world["rocks"], world["rock_colours"], strict=True)):
        if colour != track.colour or row[ip] < 0.5:
            continue
        d = math.dist((row[ix], row[iy]), rover_xy)
        if best is None or d < best[1]:
            best = (k, d)
    return best
