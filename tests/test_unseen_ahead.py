"""Following where the map cannot help: ground ahead no sweep sees (closed to the planner
once the rover has stood before it), the site's edge (closed for good), a plan leaving
at a wide angle (turned to in place first), the map frame held still beside a rock, and
the arm's second try after a miss."""

import math

import numpy as np
import pytest
from test_escape import _Map
from test_navigator import _drive

from rascal_nav import mission
from rascal_nav._core import Decision
from rascal_nav.errors import PlanningError
from rascal_nav.mapping import GROUND, OBSTACLE, inflate
from rascal_nav.navigator import (
    ANCHOR_CLEAR_M,
    BACK_OUT_MAX_M,
    LEAD_LOOKS,
    LETHAL,
    LOOK_DETOUR,
    LOOK_DETOUR_M,
    LOOK_STANDOFF_M,
    NUDGE_TRACK_AHEAD_M,
    SITE_EDGE_SLACK_M,
    STALL_S,
    UNKNOWN,
    UNSEEN_CLOSED_M,
    VIEW_RECOVERIES,
    Navigator,
)
from rascal_nav.robot import CollectRequest, CollectResult, SimRobot


def _navigator(seconds=40.0):
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    _drive(nav, robot, seconds)
    nav._test_robot = robot
    return nav


def _lay(nav, base, classes=None):
    """The mapper's map replaced by `base` (its costmap inflated as the mapper's)."""
    classes = np.full(base.shape, GROUND, np.uint8) if classes is None else classes
    costmap = inflate(np.where(base == 255, 0, base).astype(np.uint8), **nav._inflation())
    costmap[base == 255] = 255
    nav.mapper = _Map(base, costmap, classes, nav.ground)
    nav._refresh_view()


def _ahead(nav, metres, step=0.1):
    x, y, h = nav.est[1:4]
    k = np.arange(0.0, metres + 1e-9, step)
    return np.column_stack([x + k * math.cos(h), y + k * math.sin(h)])


def _offsets(nav):
    rows, cols = nav.base.shape
    rr, cc = np.mgrid[0:rows, 0:cols]
    x, y, h = nav.est[1:4]
    dx = nav.origin[0] + (cc + 0.5) * nav.res - x
    dy = nav.origin[1] + (rr + 0.5) * nav.res - y
    return dx * math.cos(h) + dy * math.sin(h), -dx * math.sin(h) + dy * math.cos(h)


def test_the_sites_edge_is_closed_to_the_planner():
    nav = _navigator()
    rows, cols = nav.base.shape
    _lay(nav, np.full((rows, cols), 10, np.uint8))  # ground seen everywhere
    xs = nav.origin[0] + (np.arange(cols) + 0.5) * nav.res
    beyond = nav.site_half_m + SITE_EDGE_SLACK_M
    row = rows // 2
    assert (nav.costmap[row, xs > beyond + nav.res] == LETHAL).all()
    # Inflated inwards as a rock's cells are, and untouched well inside.
    assert nav.costmap[row, np.searchsorted(xs, beyond) - 2] > 10
    assert (nav.costmap[row, np.abs(xs) < nav.site_half_m - 2] == 10).all()
    with pytest.raises(PlanningError):
        nav._plan_to((beyond + 1.0, 0.0), 0, nav.safe_cost)
    nav._plan_to((nav.site_half_m - 2.0, 0.0), 0, nav.safe_cost)  # inside: a plan


def test_a_rover_standing_before_unseen_ground_closes_it_and_plans_round():
    nav = _navigator()
    rows, cols = nav.base.shape
    along, across = _offsets(nav)
    base = np.full((rows, cols), 10, np.uint8)
    unseen = (along > 1.0) & (along < 6.0) & (np.abs(across) < 1.0)  # a crest ahead
    base[unseen] = 255
    _lay(nav, base)
    nav.path = _ahead(nav, 5.0)
    t0 = nav.t
    # Standing before it: not yet (a moving sweep may still see it), then closed.
    assert not nav._stalled_before_unseen(0.0)
    nav.t = t0 + STALL_S / 2
    assert not nav._stalled_before_unseen(0.0)
    nav.t = t0 + STALL_S + 0.1
    assert nav._stalled_before_unseen(0.0)
    near = unseen & (np.hypot(along, across) <= UNSEEN_CLOSED_M - nav.res)
    assert (nav.costmap[near] == LETHAL).all()
    far = unseen & (np.hypot(along, across) > UNSEEN_CLOSED_M + 1.0)
    assert (nav.costmap[far] == UNKNOWN).all()  # farther: unseen as before
    # It stays closed over the next sweeps while unseen ...
    nav._refresh_view()
    assert (nav.costmap[near] == LETHAL).all()
    # ... and the plan goes round it.
    goal = _ahead(nav, 4.0)[-1]
    p = nav._plan_to(tuple(goal), 0, nav.safe_cost)
    cells = nav.costmap[p.cells[:, 0], p.cells[:, 1]]
    assert (cells != LETHAL).all() and p.length_m > 4.5
    # Seen since (the cells are ground now), it is open again.
    _lay(nav, np.full((rows, cols), 10, np.uint8))
    assert (nav.costmap[near] == 10).all()
    # Driving, or standing before seen ground, never closes anything.
    nav.stalled_since = None
    assert not nav._stalled_before_unseen(0.3)
    nav.t += 10.0
    assert not nav._stalled_before_unseen(0.0)


def test_a_plan_leaving_at_a_wide_angle_is_turned_to_in_place_first():
    nav = _navigator()
    rows, cols = nav.base.shape
    _lay(nav, np.full((rows, cols), 10, np.uint8))
    x, y, h = nav.est[1:4]
    left = h + math.pi / 2
    k = np.arange(0.0, 3.0, 0.1)
    path = np.column_stack([x + k * math.cos(left), y + k * math.sin(left)])
    nav.v, nav.shimming = 0.0, False
    omega = nav._rotation_shim(path)
    assert omega is not None and omega > 0  # to the left, in place
    # Turned nearly to it: the controller drives.
    nav.est = (*nav.est[:3], left - 0.05, *nav.est[4:])
    assert nav._rotation_shim(path) is None
    # Not while driving, nor with a rock inside the corners' circle.
    nav.est = (*nav.est[:3], h, *nav.est[4:])
    nav.v, nav.shimming = 0.3, False
    assert nav._rotation_shim(path) is None
    along, across = _offsets(nav)
    base = np.full((rows, cols), 10, np.uint8)
    base[(np.abs(along + 0.55) < 0.1) & (np.abs(across) < 0.1)] = LETHAL  # just behind
    classes = np.where(base == LETHAL, OBSTACLE, GROUND).astype(np.uint8)
    _lay(nav, base, classes)
    nav.v, nav.shimming = 0.0, False
    assert nav._rotation_shim(path) is None


def test_the_map_frame_holds_still_beside_a_rock():
    nav = _navigator()
    rows, cols = nav.base.shape
    along, across = _offsets(nav)
    reach = math.hypot(nav.model.length_m / 2, nav.model.width_m / 2) + ANCHOR_CLEAR_M
    base = np.full((rows, cols), 10, np.uint8)
    rock = (np.abs(np.hypot(along, across) - (reach - 0.3)) < 0.1) & (np.abs(across) < 0.1)
    base[rock & (along < 0)] = LETHAL  # a rock behind, within the clear reach
    classes = np.where(base == LETHAL, OBSTACLE, GROUND).astype(np.uint8)
    _lay(nav, base, classes)
    # The filter has it 1 m east of where the map frame does, with 20 m driven since.
    nav.filtered = (nav.filtered[0], nav.filtered[1] + 1.0, *nav.filtered[2:])
    nav.anchored_at = (nav.odometer - 20.0, nav.turn_odometer)
    before = nav.est[1:4]
    nav._reanchor()
    assert nav.est[1:4] == before  # held: the rock beside it stays where it was mapped
    _lay(nav, np.full((rows, cols), 10, np.uint8))
    nav._reanchor()
    assert nav.est[1] > before[0] + 0.1  # clear round it: the frame moves


def test_a_place_to_explore_from_is_worth_one_recovery_a_rock_the_configs():
    nav = _navigator()
    nav._explore()
    view = max(nav.views)  # the goal just given
    assert nav.goal_recoveries[view] == VIEW_RECOVERIES
    x, y = nav.est[1:3]
    nav._give_goal("rock", x + 3.0, y, "classifier", track=0, frame="map")
    assert nav.goal_recoveries[nav.next_id - 1] is None  # the config's
    # ... and the state machine holds the goal to it (rascal-mission's tests: it gives
    # a goal worth one recovery up at the second block).


@pytest.mark.parametrize("ahead_m", [0.2, 0.85])
def test_the_arm_missed_so_the_rover_moves_on_past_its_track_and_tries_once_more(ahead_m):
    """The rover moves on until the track is NUDGE_TRACK_AHEAD_M ahead of its centre, at
    least its arrival margin (a track 0.85 m ahead: the plan ended short of it)."""
    nav = _navigator()
    rows, cols = nav.base.shape
    _lay(nav, np.full((rows, cols), 10, np.uint8))  # nothing ahead
    track = nav.tracker.tracks[0]
    x, y, h = nav.est[1:4]
    track.x, track.y = x + ahead_m * math.cos(h), y + ahead_m * math.sin(h)
    request = CollectRequest(99, track.id, track.colour)
    nav.collected_result(CollectResult(request, False, reason="no rock within reach"))
    assert track.state == "missed"
    start, outs = nav.odometer, []
    for _ in range(400):  # (the straight move at mission.straight_speed_mps)
        frame = nav._test_robot.sense(round(nav.t + nav.tick_s, 9))
        out = nav.step(frame)
        nav._test_robot.command(*out.cmd)
        outs.append(out)
        if out.requests:
            break
    moved = nav.odometer - start
    wanted = max(nav.m["rock_arrival_inside_reach_m"], ahead_m - NUDGE_TRACK_AHEAD_M)
    assert any("the arm missed" in e["reason"] for e in nav.machine.log)
    # (The odometer counts the stop from where the test took it over too.)
    assert out.requests == [request] and wanted - 0.02 <= moved <= wanted + 0.2
    # Missed again: given up, no third try.
    nav.collected_result(CollectResult(request, False, reason="no rock within reach"))
    assert nav.nudge is None and track.id in nav.nudged
    log = len(nav.machine.log)
    nav.step(nav._test_robot.sense(round(nav.t + nav.tick_s, 9)))
    assert not any("the arm missed" in e["reason"] for e in nav.machine.log[log:])


def _boxed_in_view(plans, monkeypatch):
    """The view `_explore` gives, trying `plans` plans, where the ground the camera has
    not looked at is all inside a walled box 10 m east of the rover."""
    monkeypatch.setattr("rascal_nav.navigator.EXPLORE_PLANS", plans)
    nav = _navigator()
    rows, cols = nav.base.shape
    x, y = nav.est[1:3]
    xs = nav.origin[0] + (np.arange(cols) + 0.5) * nav.res
    ys = nav.origin[1] + (np.arange(rows) + 0.5) * nav.res
    box = np.maximum(np.abs(xs[None, :] - (x + 10.0)), np.abs(ys[:, None] - y))
    base = np.full((rows, cols), 10, np.uint8)
    base[(box >= 6.0) & (box < 6.6)] = LETHAL
    classes = np.where(base == LETHAL, OBSTACLE, GROUND).astype(np.uint8)
    _lay(nav, base, classes)
    cov = nav.coverage
    cx = -cov.half + (np.arange(cov.n) + 0.5)
    cov.seen[:] = np.maximum(np.abs(cx[None, :] - (x + 10.0)), np.abs(cx[:, None] - y)) >= 6.0
    before = set(nav.views.values())
    nav._explore()
    (view,) = set(nav.views.values()) - before
    return max(abs(view[0] - (x + 10.0)), abs(view[1] - y)) < 6.0  # inside the box


def test_a_place_to_explore_from_is_one_a_plan_reaches(monkeypatch):
    # By the camera's coverage alone the best place is in the box; no plan gets there.
    assert _boxed_in_view(0, monkeypatch)
    assert not _boxed_in_view(10_000, monkeypatch)


def _following_a_view():
    """A navigator following the way to a place to look from: it, its robot, the goal's
    id and the place."""
    nav = _navigator(seconds=2.0)
    robot = nav._test_robot
    while not (nav.state == "Follow" and nav.machine.goal.id in nav.views):
        assert nav.t < 120.0, "no view followed"
        _drive(nav, robot, nav.t + 0.5, t0=nav.t)
    return nav, robot, nav.machine.goal.id, nav.views[nav.machine.goal.id]


def test_a_rock_confirmed_on_the_way_to_a_view_is_taken_there_and_then():
    nav, robot, view, place = _following_a_view()
    sightings = nav.m["rock_min_sightings"]
    live = [tr for tr in nav.tracker.tracks if tr.state in ("seen", "looked")]
    assert not any(tr.confirmed(sightings) for tr in live)
    x, y, h = nav.est[1:4]
    rock = (x + 3.0 * math.cos(h + 0.4), y + 3.0 * math.sin(h + 0.4))
    for _ in range(sightings):
        track = nav.tracker.add("blue", rock, 0.99, (x, y), on_map=True)
    _drive(nav, robot, nav.t + 0.5, t0=nav.t)
    assert nav.goals[view]["outcome"] == "replaced"
    assert "confirmed on the way" in nav.goals[view]["reason"]
    assert place not in nav.coverage.failed  # not a place it could not reach
    assert nav.goal_ids[nav.machine.goal.id] == ("rock", track.id)


def test_a_view_whose_plan_grows_round_a_wall_is_given_up_for_another():
    """On the way to a place to look from, the map shows it walled in but for its far
    side: the plan round the wall makes it worth under VIEW_KEPT_SHARE of what it was
    when chosen, and it is given up as replaced, not proposed again, and another chosen.
    On open ground the same plan keeps it."""
    nav, robot, view, place = _following_a_view()
    rows, cols = nav.base.shape
    _lay(nav, np.full((rows, cols), 10, np.uint8))
    # Planned again as a moving sweep plans (Navigator._map_on_the_move).
    _, length_m = nav._find_path(place)
    assert not nav._withdraw_a_detour(length_m)
    # A box round the view, 3 m from it, open on its far side.
    x, y = nav.est[1:3]
    d = math.dist((x, y), place)
    ux, uy = (place[0] - x) / d, (place[1] - y) / d
    xs = nav.origin[0] + (np.arange(cols) + 0.5) * nav.res - place[0]
    ys = nav.origin[1] + (np.arange(rows) + 0.5) * nav.res - place[1]
    along = xs[None, :] * ux + ys[:, None] * uy
    across = -xs[None, :] * uy + ys[:, None] * ux
    ring = np.maximum(np.abs(along), np.abs(across))
    base = np.full((rows, cols), 10, np.uint8)
    base[(ring >= 3.0) & (ring < 3.6) & ~((along > 2.0) & (np.abs(across) < 1.5))] = LETHAL
    _lay(nav, base, np.where(base == LETHAL, OBSTACLE, GROUND).astype(np.uint8))
    _, longer_m = nav._find_path(place)
    assert longer_m > length_m + 6.0
    assert nav._withdraw_a_detour(longer_m)
    nav._drain()
    assert nav.goals[view]["outcome"] == "replaced"
    assert "the view is worth" in nav.goals[view]["reason"]
    assert place in nav.coverage.failed
    _drive(nav, robot, nav.t + 0.5, t0=nav.t)
    assert nav.machine.goal is not None and nav.machine.goal.id != view
    assert math.dist(nav.views[nav.machine.goal.id], place) > 3.0


def test_asked_to_turn_in_place_beside_a_rock_the_rover_backs_out_first():
    nav = _navigator()
    rows, cols = nav.base.shape
    turn = Decision.Drive(0.0, 0.5, 0.0, 1)
    _lay(nav, np.full((rows, cols), 10, np.uint8))
    assert nav._back_out_first(turn) is None  # nothing in the corners' circle: it turns
    along, across = _offsets(nav)
    base = np.full((rows, cols), 10, np.uint8)
    # A rock beside the front corner, inside the circle it sweeps (rockyard seed 10).
    base[(np.abs(along - 0.45) < 0.1) & (np.abs(across + 0.58) < 0.1)] = LETHAL
    _lay(nav, base, np.where(base == LETHAL, OBSTACLE, GROUND).astype(np.uint8))
    # The way it came: straight behind it.
    ox, oy, oh = nav.localizer.odometry
    nav.trail.clear()
    nav.trail.extend((ox - k * math.cos(oh), oy - k * math.sin(oh), oh) for k in (2.0, 1.5, 1.0))
    nav.backed_out_m = 0.0
    back = nav._back_out_first(turn)
    assert back is not None and back[0] < 0.0  # backing, along the trail
    # Not when driving on, nor when turning slowly, nor once BACK_OUT_MAX_M is spent.
    assert nav._back_out_first(Decision.Drive(0.3, 0.5, 0.0, 1)) is None
    assert nav._back_out_first(Decision.Drive(0.0, 0.05, 0.0, 1)) is None
    nav.backed_out_m = BACK_OUT_MAX_M
    assert nav._back_out_first(turn) is None
    # Without a trail to back along, it is the controller's turn, as before.
    nav.backed_out_m = 0.0
    nav.trail.clear()
    assert nav._back_out_first(turn) is None


def test_a_lead_not_confirmed_from_its_standoff_is_looked_at_again_at_itself():
    """A lead (here a phantom: no rock is there) looked at from its standoff and not
    confirmed is looked at once more, the second time at the lead itself, and then no
    more."""
    nav = _navigator(seconds=2.0)
    robot = nav._test_robot
    x, y, h = nav.est[1:4]
    spot = (x + 8.0 * math.cos(h), y + 8.0 * math.sin(h))
    for _ in range(nav.m["rock_min_sightings"]):
        lead = nav.tracker.add("purple", spot, 0.99, (x, y), on_map=False)
    looks, at = [], {}  # the looks' goal ids, and where each is in the map frame
    while len(looks) < 2 or nav.goals[looks[-1]]["outcome"] == "active":
        assert nav.t < 150.0, f"looks {looks}, lead {lead.state}"
        _drive(nav, robot, nav.t + 0.5, t0=nav.t)
        looks = [g for g, (kind, ref) in nav.goal_ids.items() if ref == lead.id]
        assert all(nav.goal_ids[g][0] == "waypoint" for g in looks)
        goal = nav.machine.goal
        if goal is not None and goal.id in looks:
            at.setdefault(goal.id, (goal.x, goal.y))
    first, second = looks
    assert nav.goals[first]["outcome"] != "active"
    assert abs(math.dist(spot, at[first]) - LOOK_STANDOFF_M) < 0.5
    assert math.dist(spot, at[second]) < 0.5
    assert lead.state == "looked" and lead.looks == LEAD_LOOKS
    assert nav.tracker.lead((nav.est[1], nav.est[2]), nav.m["rock_min_sightings"]) is not lead


def test_a_lead_past_a_long_wall_is_not_looked_at_and_the_rover_explores_instead():
    """A lead 8 m ahead behind a wall 30 m long: the plan to its standoff goes round the
    wall, far longer than the straight line allows (LOOK_DETOUR), so no look is given, the
    lead is looked at no more, and the next goal is a place to explore from. The same lead
    with no wall is looked at."""
    for walled in (False, True):
        nav = _navigator(seconds=2.0)
        rows, cols = nav.base.shape
        x, y, h = nav.est[1:4]
        xs = nav.origin[0] + (np.arange(cols) + 0.5) * nav.res
        ys = nav.origin[1] + (np.arange(rows) + 0.5) * nav.res
        along = (xs[None, :] - x) * math.cos(h) + (ys[:, None] - y) * math.sin(h)
        across = -(xs[None, :] - x) * math.sin(h) + (ys[:, None] - y) * math.cos(h)
        base = np.full((rows, cols), 10, np.uint8)
        if walled:
            base[(np.abs(along - 3.0) < 0.3) & (np.abs(across) < 15.0)] = LETHAL
        _lay(nav, base, np.where(base == LETHAL, OBSTACLE, GROUND).astype(np.uint8))
        spot = (x + 8.0 * math.cos(h), y + 8.0 * math.sin(h))
        for _ in range(nav.m["rock_min_sightings"]):
            lead = nav.tracker.add("purple", spot, 0.99, (x, y), on_map=False)
        given = nav.next_id
        nav._next_goal()
        looked = nav.goal_ids.get(given, ("", None))[1] == lead.id
        assert looked is not walled
        assert (lead.looks == LEAD_LOOKS) is walled and lead.state == "looked"
        assert walled is (given in nav.views)  # explored instead


def test_a_look_whose_plan_grows_round_a_wall_on_the_way_is_withdrawn():
    """Following the way to look at a lead, the map shows a wall across it: planned again
    (as a moving sweep plans), the way is longer than the straight line allows
    (LOOK_DETOUR), so the look is withdrawn, given up as replaced, and the lead looked at
    no more. On open ground the same plan keeps it."""
    nav = _navigator(seconds=2.0)
    robot = nav._test_robot
    x, y, h = nav.est[1:4]
    spot = (x + 9.0 * math.cos(h), y + 9.0 * math.sin(h))
    for _ in range(nav.m["rock_min_sightings"]):
        lead = nav.tracker.add("purple", spot, 0.99, (x, y), on_map=False)
    while not (nav.state == "Follow" and nav.goal_ids[nav.machine.goal.id][1] == lead.id):
        assert nav.t < 60.0, "no look followed"
        _drive(nav, robot, nav.t + 0.5, t0=nav.t)
    look, goal = nav.machine.goal.id, (nav.machine.goal.x, nav.machine.goal.y)
    rows, cols = nav.base.shape
    _lay(nav, np.full((rows, cols), 10, np.uint8))
    _, length_m = nav._find_path(goal)
    assert not nav._withdraw_a_long_look(length_m)
    # A wall 30 m long across the way, 1.5 m short of the look's place.
    x, y = nav.est[1:3]
    d = math.dist((x, y), goal)
    ux, uy = (goal[0] - x) / d, (goal[1] - y) / d
    xs = nav.origin[0] + (np.arange(cols) + 0.5) * nav.res - goal[0]
    ys = nav.origin[1] + (np.arange(rows) + 0.5) * nav.res - goal[1]
    along = xs[None, :] * ux + ys[:, None] * uy
    across = -xs[None, :] * uy + ys[:, None] * ux
    base = np.full((rows, cols), 10, np.uint8)
    base[(np.abs(along + 1.5) < 0.3) & (np.abs(across) < 15.0)] = LETHAL
    _lay(nav, base, np.where(base == LETHAL, OBSTACLE, GROUND).astype(np.uint8))
    _, longer_m = nav._find_path(goal)
    assert longer_m > LOOK_DETOUR * d + LOOK_DETOUR_M
    assert nav._withdraw_a_long_look(longer_m)
    nav._drain()
    assert nav.goals[look]["outcome"] == "replaced"
    assert "the look's plan" in nav.goals[look]["reason"]
    assert lead.looks == LEAD_LOOKS and lead.state == "looked"
