"""The navigator as a component: one configuration, one robot model that every stage
sizes itself by, the Robot seam (SimRobot, the arm as a capability), operator inputs,
and the same mission from the API and the CLI."""

import json
import math

import numpy as np
import pytest
from conftest import rascal

from rascal_nav import _core, config, errors, mission
from rascal_nav.navigator import (
    Cancel,
    Goal,
    Navigator,
    Release,
    Resume,
    Stop,
    Takeover,
    Teleop,
)
from rascal_nav.robot import CollectRequest, SimRobot

BIG = {"rover.length_m": 1.3, "rover.width_m": 1.2}
BIG_SETS = ["--set", "rover.length_m=1.3", "--set", "rover.width_m=1.2"]


def test_set_values_are_read_as_toml_and_checked_like_the_file():
    assert config.parse_set("rover.width_m=1.2") == ("rover.width_m", 1.2)
    assert config.parse_set("mission.half_sweeps=false") == ("mission.half_sweeps", False)
    assert config.parse_set("world.kind=moon") == ("world.kind", "moon")
    assert config.parse_set("mission.explore_rings = 2") == ("mission.explore_rings", 2)
    for bad in ("rover.width_m", "=3", "rover.width_m=", "rover.width_m=nan"):
        with pytest.raises(errors.InvalidConfig):
            config.parse_set(bad)
    with pytest.raises(errors.InvalidConfig, match="unknown key 'mission.nope'"):
        config.load("rockyard", {"mission.nope": 1})
    with pytest.raises(errors.InvalidConfig, match=r"mission.tick_s = -1: must be in"):
        config.load("rockyard", {"mission.tick_s": -1})
    with pytest.raises(errors.InvalidConfig, match="mapping.max_range_m: expected a number"):
        config.load("rockyard", {"mapping.max_range_m": "far"})
    with pytest.raises(errors.InvalidConfig, match="the robot model's; set rover.width_m"):
        config.load("rockyard", {"mapping.inscribed_radius_m": 0.5})


def test_a_scenario_file_sets_mission_and_mapping_keys(tmp_path):
    path = tmp_path / "yard.toml"
    path.write_text(
        '[world]\nkind = "rockyard"\n[mission]\nsafe_margin_m = 0.3\n[mapping]\nmax_range_m = 9.0\n'
    )
    c = config.load(path)
    assert c["mission.safe_margin_m"] == 0.3 and c["mapping.max_range_m"] == 9.0
    assert c.sim_overrides == {"world.kind": "rockyard"}
    path.write_text("[mission]\nsafe_margn_m = 0.3\n")
    r = rascal("run", "--scenario", path, "--duration", "1", "--out", tmp_path / "r", "--quiet")
    assert r.returncode != 0 and "mission.safe_margn_m" in r.stderr and "Traceback" not in r.stderr


def test_rascal_config_lists_every_group_with_set_overrides():
    r = rascal("config", "--json", *BIG_SETS, "--set", "mission.control_padding_m=0.2")
    assert r.returncode == 0, r.stderr
    rows = {row["key"]: row for row in json.loads(r.stdout)}
    assert rows["mission.control_padding_m"]["value"] == 0.2
    assert rows["mission.control_padding_m"]["default"] == 0.15
    assert {"mission.scan_timeout_s", "mission.tick_s", "mapping.resolution_m"} <= set(rows)
    # The mapping's footprint is the robot's.
    assert rows["mapping.inscribed_radius_m"]["value"] == 0.6
    r = rascal("config", "--set", "rover.width_m=9")
    assert r.returncode != 0 and "rover.width_m = 9: must be in" in r.stderr


def test_no_key_keeps_the_old_rovers_size():
    """The keys that size the footprint outside rover.* follow the rover, and no key's
    meaning quotes the old rover's size."""
    old, new = config.load("rockyard"), config.load("rockyard", BIG)
    assert new["mapping.inscribed_radius_m"] == 0.6 != old["mapping.inscribed_radius_m"]
    grown = (
        _core.RobotModel(new.values).circumscribed_radius_m
        - _core.RobotModel().circumscribed_radius_m
    )
    assert new["mapping.inflation_radius_m"] == pytest.approx(
        old["mapping.inflation_radius_m"] + grown
    )
    assert new["mapping.clearance_m"] == new["rover.clearance_m"]
    taller = config.load("rockyard", {"rover.clearance_m": 0.25})
    assert taller["mapping.clearance_m"] == 0.25
    for row in old.rows:
        if not row["key"].startswith("rover."):
            assert not any(m in row["doc"] for m in ("0.6 m", "0.9 m", "0.54 m", "0.3 m")), row


def test_every_stage_is_sized_by_the_one_robot_model():
    cfg = mission.mission_config("rockyard", BIG)
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    model = nav.model
    assert (model.length_m, model.width_m) == (1.3, 1.2)
    pad = max(cfg["mission.control_padding_m"], cfg["mission.control_padding_per_width"] * 1.2)
    assert (
        nav.padding_m == pytest.approx(0.3) and nav.controller_config["footprint_padding_m"] == pad
    )
    assert nav.controller_config["footprint_length_m"] == 1.3
    assert nav.controller_config["footprint_width_m"] == 1.2
    assert nav.mapper_config["inscribed_radius_m"] == pytest.approx(0.6 + pad)
    assert nav.mapper_config["clearance_m"] == cfg["rover.clearance_m"]
    assert nav.arrived_m["rock"] == pytest.approx(0.65 + 0.45 - 0.3)
    # The guard's footprint is the big one: more cells under it than the small rover's.
    small = _core.Guard(_core.RobotModel())
    pose = _core.Pose2(0.0, 0.0, 0.0)
    assert len(nav.guard.cells_under(pose, nav.base_map)) > 2.5 * len(
        small.cells_under(pose, nav.base_map)
    )
    # The model's limits and response are the rover keys' (the simulator moves by them).
    for key in ("max_speed_mps", "max_yaw_rate_radps", "max_accel_mps2", "response_tau_s"):
        assert getattr(model, key) == cfg[f"rover.{key}"], key


def test_a_robot_without_an_arm_answers_no_arm_and_the_mission_goes_on(tmp_path):
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1, arm=False)
    result = robot.collect(CollectRequest(1, 0, "red"))
    assert not result.collected and result.reason == "no arm"
    r = mission.run("rockyard", 1, 300.0, config=cfg, robot=robot)
    assert r.summary["rocks_collected"] == 0
    reasons = [g["reason"] for g in r.summary["goals_abandoned"]]
    assert "no arm" in reasons, reasons
    first = min(g["t"] for g in r.summary["goals_abandoned"] if g["reason"] == "no arm")
    assert any(g["t_given"] > first for g in r.summary["goals"])  # the mission went on


def _drive(nav, robot, until_s, t0=0.0, inputs=()):
    """Steps the navigator on the robot from t0 to until_s; inputs: (t, operator input)."""
    pending = sorted(inputs, key=lambda p: p[0])
    outs = []
    t, v, omega = t0, 0.0, 0.0
    while t < until_s - 1e-9:
        t = round(t + nav.tick_s, 9)
        robot.command(v, omega)
        frame = robot.sense(t)
        while pending and pending[0][0] <= t:
            nav.operator(pending.pop(0)[1])
        out = nav.step(frame)
        for request in out.requests:
            nav.collected_result(robot.collect(request))
        for tilt in out.tilt:
            robot.hold_tilt(tilt)
        v, omega = out.cmd
        outs.append(out)
    return outs


def test_operator_stop_takeover_teleop_and_release():
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    outs = _drive(nav, robot, 40.0)
    assert nav.state != "Initial"
    # The e-stop holds whatever the state machine wants, until resume.
    outs = _drive(nav, robot, 45.0, 40.0, [(40.1, Stop()), (41.0, Goal(5.0, 5.0))])
    assert all(o.cmd == (0.0, 0.0) and o.mode == "stopped" for o in outs)
    at_rest = robot.truth()
    outs = _drive(nav, robot, 50.0, 45.0)
    assert all(o.cmd == (0.0, 0.0) for o in outs)
    assert math.dist((at_rest["x"], at_rest["y"]), (robot.truth()["x"], robot.truth()["y"])) < 1e-3
    outs = _drive(nav, robot, 60.0, 50.0, [(50.1, Resume())])
    assert outs[-1].mode == "auto" and any(o.cmd != (0.0, 0.0) for o in outs)
    # Taken over, the operator drives (guarded), autonomy waits.
    outs = _drive(nav, robot, 66.0, 60.0, [(60.1, Takeover()), (60.2, Teleop(0.0, 0.4))])
    assert outs[-1].mode == "teleop"
    assert all(o.cmd in ((0.0, 0.4), (0.0, 0.0)) for o in outs)
    assert sum(o.cmd == (0.0, 0.4) for o in outs) > 30 or any(o.guard for o in outs)
    outs = _drive(nav, robot, 75.0, 66.0, [(66.1, Release())])
    assert outs[-1].mode == "auto"
    # Cancel gives the goal up; a cancel with nothing to cancel is refused, not a crash.
    _drive(nav, robot, 76.0, 75.0, [(75.1, Goal(3.0, 3.0))])
    outs = _drive(nav, robot, 77.0, 76.0, [(76.1, Cancel())])
    assert any("cancelled by the operator" in tr["reason"] for o in outs for tr in o.transitions)
    with pytest.raises(ValueError, match="not finite"):
        nav.operator(Teleop(math.nan, 0.0))
    with pytest.raises(TypeError):
        nav.operator("stop")


@pytest.mark.parametrize("unsafe", [False, True])
def test_the_guard_vetoes_teleop_into_a_lethal_cell(unsafe):
    """Unless --allow-unsafe-teleop: then the operator's command goes through."""
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    _drive(nav, robot, 40.0)
    # A wall of lethal cells just ahead of the rover, in its own map.
    x, y, h = nav.est[1], nav.est[2], nav.est[3]
    base = nav.base.copy()
    for d in np.linspace(0.55, 0.9, 8):
        for s in np.linspace(-0.6, 0.6, 13):
            px, py = x + d * math.cos(h) - s * math.sin(h), y + d * math.sin(h) + s * math.cos(h)
            r, c = int((py - nav.origin[1]) // nav.res), int((px - nav.origin[0]) // nav.res)
            base[r, c] = 254
    nav.base = base
    nav.base_map = _core.Costmap(base, resolution=nav.res, origin=nav.origin)
    frame = robot.sense(40.1)
    nav.operator(Takeover())
    nav.step(frame)
    nav.allow_unsafe_teleop = unsafe
    nav.operator(Teleop(0.5, 0.0))
    out = nav.step(robot.sense(40.2))
    if unsafe:
        assert out.cmd == (0.5, 0.0) and out.guard is None
        return
    assert out.cmd == (0.0, 0.0) and out.guard and "lethal" in out.guard
    assert nav.guard_stops.get("Teleop") == 1
    assert [tr["to"] for tr in nav.mode_log] == ["teleop"]  # the mode change, with its reason


def _cell_at(nav, x, y):
    return int((y - nav.origin[1]) // nav.res), int((x - nav.origin[0]) // nav.res)


def _use_base(nav, base):
    nav.base = base
    nav.base_map = _core.Costmap(base, resolution=nav.res, origin=nav.origin)


def test_blind_moves_keep_further_from_what_the_map_saw_long_ago():
    """The map moves against the rover as it drives (the map frame follows the filter,
    the odometry drifts): backing up, a lethal cell behind it is kept the blind margin
    off when the last sweep saw it, and more, up to blind_drift_max_m, the farther the
    rover has driven since the map last saw it; turning in place, round the circle the
    corners sweep."""
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    _drive(nav, robot, 40.0)
    m, (x, y, h) = nav.m, nav.est[1:4]
    rear, cols = nav.model.length_m / 2, nav.base.shape[1]
    base = np.where(nav.base == 255, 0, nav.base).astype(np.uint8)
    behind = rear + m["blind_margin_m"] + 0.5 * m["blind_drift_max_m"]  # beyond the margin
    r0, c0 = _cell_at(nav, x - behind * math.cos(h), y - behind * math.sin(h))
    base[max(r0 - 40, 0) : r0 + 41, max(c0 - 40, 0) : c0 + 41] = 0  # nothing else near it
    base[r0, c0] = 254
    _use_base(nav, base)
    assert not nav.guard.enters_lethal_at(
        nav._pose3(), nav.base_map, nav.covered, back_m=m["blind_margin_m"]
    )
    nav.seen_drift[r0 * cols + c0] = nav._drift_allowance()  # seen just now: the margin only
    assert not nav._blind_blocked(-1.0)
    nav.seen_drift[r0 * cols + c0] = nav._drift_allowance() - 10.0  # hundreds of metres ago
    assert nav._blind_blocked(-1.0)
    assert not nav._blind_blocked(1.0)  # it is behind, not ahead
    # Beside the rover, not behind it: backing does not close on it.
    base[r0, c0] = 0
    side = nav.model.width_m / 2 + 0.5 * m["blind_drift_max_m"]
    bx, by = x - 0.2 * rear * math.cos(h), y - 0.2 * rear * math.sin(h)
    r, c = _cell_at(nav, bx - side * math.sin(h), by + side * math.cos(h))
    base[r, c] = 254
    nav.seen_drift[r * cols + c] = nav._drift_allowance() - 10.0
    assert not nav._blind_blocked(-1.0)
    base[r, c] = 0
    # Turning in place: the corners' circle, widened likewise (see "look before turning").
    corner = math.hypot(rear, nav.model.width_m / 2) + m["turn_margin_m"]
    r, c = _cell_at(nav, x + (corner + 0.1) * math.cos(h), y + (corner + 0.1) * math.sin(h))
    base[r, c] = 254
    nav.seen_drift[r * cols + c] = nav._drift_allowance()
    # On the moving sweeps' map (it has driven since it last stood to sweep), a cell
    # within MOVING_SWEEP_ERROR_M of the margin sends it to look; swept standing here, not.
    nav.stood_at_odometer = nav.odometer - 1.0
    assert nav._turn_on_stale_map()
    nav.stood_at_odometer = nav.odometer
    assert not nav._turn_on_stale_map()
    nav.seen_drift[r * cols + c] = nav._drift_allowance() - 10.0
    assert nav._turn_on_stale_map()
    base[r, c] = 0
    # A cell never seen just behind it does not stop it (behind is where it never
    # looks: refusing those, it could not back off a phantom obstacle in front).
    unseen = rear + 0.5 * m["blind_margin_m"]
    r, c = _cell_at(nav, x - unseen * math.cos(h), y - unseen * math.sin(h))
    base[r, c] = 255
    assert not nav._blind_blocked(-1.0)


def test_a_recovery_backs_out_the_way_it_came():
    """A recovery's back up follows the trail of the rover's forward travel (the ground
    its footprint covered), the rear first, round the trail's bends; an operator's backs
    up straight."""
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    _drive(nav, robot, 40.0)
    ox, oy, oh = nav.localizer.odometry
    # (The pose where the odometry is now: driving, the estimate may be a tick behind.)
    nav.est = (nav.est[0], *nav.anchor.pose((ox, oy, oh)), *nav.est[4:])
    back = (-math.cos(oh), -math.sin(oh))
    left = (-math.sin(oh), math.cos(oh))
    # The way it came (odometry frame): 1 m straight to where it is, before that from the
    # left of that line.
    older = [(ox + back[0] + (1 - k / 10) * left[0], oy + back[1] + (1 - k / 10) * left[1], oh)
             for k in range(10)]  # fmt: skip
    # (Half a step off the 0.1 m grid: no point at exactly TRAIL_LEAD_M.)
    newer = [(ox + (1.05 - k / 10) * back[0], oy + (1.05 - k / 10) * back[1], oh)
             for k in range(11)]  # fmt: skip
    nav.trail.clear()
    nav.trail.extend([*older, *newer])
    tx, ty = nav._trail_target()
    x, y, h = nav.est[1:4]
    # The newest points under the rover are passed: the target is behind, 0.3 m back.
    assert math.hypot(tx - x, ty - y) == pytest.approx(0.3, abs=0.06)
    assert (tx - x) * math.cos(h) + (ty - y) * math.sin(h) < -0.25
    out = nav._out
    nav.sweep_from, nav.motion = None, ("retrace", (5.0, nav.odometer))
    nav._act(out)
    assert nav.v < 0 and abs(nav.omega) < 0.05  # straight back along the newer stretch
    # Further back the trail bends to the rover's left: reversing, the rear turns that
    # way (the rover turns clockwise, its rear swinging left).
    nav.trail.clear()
    nav.trail.extend(older)
    nav.motion = ("retrace", (5.0, nav.odometer))
    nav._act(out)
    assert nav.v <= 0 and nav.omega < -0.05
    # The trail spent: done.
    nav.trail.clear()
    nav._act(out)
    assert nav.motion is None and (nav.v, nav.omega) == (0.0, 0.0)


def test_the_api_and_the_cli_give_the_same_mission(tmp_path):
    a = mission.run("mars", 2, 60.0).summary
    b = mission.run("mars", 2, 60.0).summary
    r = rascal(
        "run", "--scenario", "mars", "--seed", "2", "--duration", "60", "--out", tmp_path, "--quiet"
    )
    assert r.returncode == 0, r.stderr
    c = json.loads((tmp_path / "summary.json").read_text())
    assert a["true_trajectory_sha256"] == b["true_trajectory_sha256"] == c["true_trajectory_sha256"]
    assert c["latency_ms"]["p50"] > 0 and c["latency_ms"]["p99"] >= c["latency_ms"]["p50"]


def test_a_big_rover_keeps_its_own_clearance_from_rocks(tmp_path):
    """A 1.3 x 1.2 m rover set from the command line: the log and the summary state it,
    and on 3 seeds per scenario it keeps 0.3 m from every rock it cannot drive over."""
    from mcap.reader import make_reader

    r = rascal(
        "run", "--scenario", "rockyard", "--duration", "30", *BIG_SETS, "--out", tmp_path, "--quiet"
    )
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["robot"]["length_m"] == 1.3 and summary["robot"]["width_m"] == 1.2
    with open(tmp_path / "log.mcap", "rb") as f:
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert float(metadata["robot"]["width_m"]) == 1.2
    assert float(metadata["scenario"]["mapping.inscribed_radius_m"]) == 0.6

    from rascal_nav import campaign

    results = campaign.run(
        ["rockyard", "mars", "moon"], range(1, 4), 240.0, jobs=2, progress=False, overrides=BIG
    )
    for res in results:
        a = res["audit"]
        where = f"{res['scenario']} seed {res['seed']}"
        assert a["contacts"] == 0 and a["tip_overs"] == 0, where
        assert a["min_clearance_m"] is None or a["min_clearance_m"] >= 0.3, (where, a)
        assert res["robot"]["width_m"] == 1.2


def test_mapping_while_following_adds_sweeps_and_repairs_the_plan_on_the_move():
    """`mission.map_while_following`: the sweeps the LIDAR completes in Follow go into the
    map and the plan is found again from there; Scan stands to sweep only where the way
    ahead is not mapped (issue 17, item 1), and never rescans by distance."""
    from rascal_nav import mission

    on = mission.run("rockyard", 1, 120.0)  # (the default)
    off = mission.run("rockyard", 1, 120.0, overrides={"mission.map_while_following": False})
    for result in (on, off):
        swept = sum(t["reason"] == "sweep in the map" for t in result.transitions)
        planned = sum(t["to"] == "Follow" for t in result.transitions)
        timings = result.summary["timings_ms"]
        standing = swept - result.summary["sweeps_skipped"]
        extra_maps = timings["map_ms"]["count"] - standing
        extra_plans = timings["plan_ms"]["count"] - planned
        if result is on:
            assert extra_maps >= 10 and extra_plans >= 5, (extra_maps, extra_plans)
            assert result.summary["sweeps_skipped"] >= 3
            assert not any(t["reason"].startswith("travelled") for t in result.transitions)
        else:
            assert result.summary["sweeps_skipped"] == 0
            assert any(t["reason"].startswith("travelled") for t in result.transitions)
    scan_on, scan_off = (r.summary["time_in_states_s"]["Scan"] for r in (on, off))
    assert scan_on < 0.6 * scan_off, (scan_on, scan_off)
    assert on.summary["collisions"] == 0


def test_the_way_the_rover_came_stays_a_way_back():
    """Cells the footprint covered stay passable where the map now holds them too steep
    or too near a hazard (a crater's wall seen from its floor reads steeper than on the
    way in: moon seed 6 stood trapped inside for 250 s), but not where it holds a rock or
    a drop."""
    from rascal_nav.mapping import GROUND, NEGATIVE, OBSTACLE, SLOPE
    from rascal_nav.planning import plan

    cfg = mission.mission_config("moon")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    rows, cols = nav.costmap.shape
    # A pocket walled by steep ground, its gap the way the rover came in: a corridor of
    # its footprint's width, every cell of it within a footprint of the walls.
    classes = np.full((rows, cols), GROUND, np.uint8)
    base = np.full((rows, cols), 1, np.uint8)
    inflated = np.full((rows, cols), 1, np.uint8)
    r0, c0 = rows // 2, cols // 2
    wall = np.zeros((rows, cols), bool)
    wall[r0 - 30 : r0 + 31, c0 - 30 : c0 + 31] = True
    wall[r0 - 25 : r0 + 26, c0 - 25 : c0 + 26] = False
    corridor = np.zeros((rows, cols), bool)
    corridor[r0 - 3 : r0 + 4, c0 : c0 + 40] = True
    classes[wall] = SLOPE
    base[wall] = 254
    inflated[wall] = 254
    inflated[corridor] = 253
    classes[r0 - 3 : r0 + 4, c0 + 28] = SLOPE  # the wall under the gap: driven over
    nav.driven = np.zeros(rows * cols, bool)
    nav.driven[np.flatnonzero(corridor)] = True

    class Map:  # the mapper's layers (copies, as the mapper hands out)
        base = property(lambda self: base.copy())
        costmap = property(lambda self: inflated.copy())
        classes = property(lambda self: classes.copy())
        ground_z = np.zeros((rows, cols), np.float32)

    nav.mapper = Map()
    nav._refresh_view()
    assert (nav.costmap[corridor] <= 252).all()
    assert (nav.base[r0 - 3 : r0 + 4, c0 + 28] == 1).all()  # ground to the guard
    assert (nav.costmap[wall & ~corridor] == 254).all()
    # Out of the pocket along the trail (on the map alone, there is no way out).
    with pytest.raises(errors.PlanningError):
        plan(inflated, (r0, c0 + 5), (r0, c0 + 38), resolution=nav.res, lethal=253)
    out = plan(nav.costmap, (r0, c0 + 5), (r0, c0 + 38), resolution=nav.res, lethal=253)
    through_wall = wall[out.cells[:, 0], out.cells[:, 1]]
    assert through_wall.any() and corridor[out.cells[:, 0], out.cells[:, 1]][through_wall].all()
    # A rock or a drop on the trail stays what it is.
    classes[r0, c0 + 28] = OBSTACLE
    classes[r0 + 1, c0 + 28] = NEGATIVE
    inflated[corridor] = 253
    nav._refresh_view()
    assert nav.costmap[r0, c0 + 28] > 252 and nav.costmap[r0 + 1, c0 + 28] > 252


def test_a_turn_the_state_machine_asks_for_turns_the_rover_in_place_by_its_angle():
    """Action.Turn (the operator's Turn state) was taken as done at once; it turns now."""
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    cmd = (0.0, 0.0)

    def tick():
        nonlocal cmd
        robot.command(*cmd)
        cmd = nav.step(robot.sense(round(nav.t + nav.tick_s, 9))).cmd

    tick()
    while nav.state != "Scan/sweeping":  # (standing still)
        tick()
        assert nav.t < 120.0, "never stood to sweep"
    stood = nav.t
    while nav.t < stood + 1.0:  # (come to rest)
        tick()
    before = robot.truth()
    nav._post(_core.Event.Turn(1.0), operator=True)
    nav._drain()
    assert nav.state == "Turn"
    while nav.state == "Turn":
        tick()
        assert nav.t < 120.0, "the turn never ended"
    after = robot.truth()
    turned = (after["yaw"] - before["yaw"] + math.pi) % (2 * math.pi) - math.pi
    assert abs(turned - 1.0) < 0.15
    assert math.dist((before["x"], before["y"]), (after["x"], after["y"])) < 0.1  # in place
    assert nav.state == "Scan/facing"  # and on to its goal again
