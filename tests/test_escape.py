"""A rover its own map has closed in (rascal_nav.escape): the slope cells round it made
passable, not the rocks; the way out to the nearest free place; the navigator noticing
it is trapped, escaping, and putting the map back; and it never backs out of the site."""

import math

import numpy as np
import pytest
from test_navigator import _drive

from rascal_nav import escape, mission
from rascal_nav.errors import PlanningError
from rascal_nav.mapping import GROUND, OBSTACLE, SLOPE, inflate
from rascal_nav.navigator import ESCAPE_MIN_M, SITE_EDGE_SLACK_M, Navigator
from rascal_nav.planning import plan
from rascal_nav.robot import SimRobot

RES = 0.1
INFLATION = {
    "resolution": RES,
    "inscribed_radius": 0.5,
    "inflation_radius": 0.9,
    "cost_scaling_factor": 3.0,
}


def _pocket(n=120, ring=12, rock_cols=(75, 80)):
    """An n x n map: ground, a ring of slope cells `ring` cells round the centre (the
    pocket), and a wall of rock cells east of it."""
    rr, cc = np.mgrid[0:n, 0:n]
    d = np.hypot(rr - n // 2, cc - n // 2)
    classes = np.full((n, n), GROUND, np.uint8)
    classes[(d >= ring) & (d < ring + 3)] = SLOPE
    classes[:, rock_cols[0] : rock_cols[1]] = OBSTACLE
    base = np.where(classes == GROUND, 10, 254).astype(np.uint8)
    return base, inflate(base, **INFLATION), classes


def test_relax_opens_the_slopes_round_the_rover_and_not_the_rocks():
    base, costmap, classes = _pocket()
    before = costmap.copy()
    centre = (60, 60)
    escape.relax(base, costmap, classes, centre, 20, INFLATION)
    assert (base[classes == SLOPE] == escape.RELAXED_COST).all()  # all within 20 cells
    assert (base[classes == OBSTACLE] == 254).all()
    assert (costmap[classes == OBSTACLE] == 254).all()
    # Beside the relaxed ring, no inflation from it; beside the rocks, as before.
    assert before[60, 60 - 11] == 253 and costmap[60, 60 - 11] < 253
    assert (costmap[:, 72:75] == 253).all()
    # Inflated as the whole relaxed map would be.
    assert (costmap == inflate(base, **INFLATION)).all()
    # Outside the radius nothing changes.
    far_base, far_cost, _ = _pocket()
    escape.relax(far_base, far_cost, classes, (5, 5), 3, INFLATION)
    assert (far_cost == before).all()


def test_the_way_out_is_the_cheapest_to_a_free_place_and_not_through_rocks():
    base, costmap, classes = _pocket()
    normal = costmap.copy()
    here = (60, 60)
    with pytest.raises(PlanningError):  # closed in: no plan on the map as it is
        plan(normal, here, (60, 20), resolution=RES, lethal=200)
    escape.relax(base, costmap, classes, here, 30, INFLATION)
    cell = escape.target(normal, costmap, here, 15, 30, 200, RES)
    assert cell is not None
    assert normal[cell] < 200  # free on the map as the sweeps have it
    assert 15 <= math.dist(cell, here) <= 30
    assert cell[1] < 72  # not past the rocks to the east
    plan(costmap, here, cell, resolution=RES, lethal=253)  # and a plan gets there
    # Rocks all round: no way out.
    walled = np.full_like(base, 254)
    walled[55:66, 55:66] = 10
    walled_cost = inflate(walled, **INFLATION)
    rocks = np.where(walled == 254, OBSTACLE, GROUND).astype(np.uint8)
    escape.relax(walled, walled_cost, rocks, here, 30, INFLATION)
    assert escape.target(inflate(walled, **INFLATION), walled_cost, here, 15, 30, 200, RES) is None


class _Map:
    """The mapper's arrays, as the navigator reads them (copies, as the mapper gives)."""

    def __init__(self, base, costmap, classes, ground_z):
        self._arrays = {"base": base, "costmap": costmap, "classes": classes, "ground_z": ground_z}

    def __getattr__(self, name):
        return self._arrays[name].copy()


def _trapped_navigator():
    cfg = mission.mission_config("rockyard")
    robot = SimRobot(cfg, seed=1)
    nav = Navigator(cfg, robot.describe())
    _drive(nav, robot, 40.0)
    rows, cols = nav.base.shape
    r, c = nav._cell_of(nav.est[1], nav.est[2])
    rr, cc = np.mgrid[0:rows, 0:cols]
    d = np.hypot(rr - r, cc - c) * nav.res
    classes = np.full((rows, cols), GROUND, np.uint8)
    classes[(d >= 1.0) & (d < 1.3)] = SLOPE  # a ring of slope 1 m round the rover
    base = np.where(classes == GROUND, 10, 254).astype(np.uint8)
    nav.mapper = _Map(base, inflate(base, **nav._inflation()), classes, nav.ground)
    nav._refresh_view()
    return nav


def test_a_trapped_rover_escapes_over_the_slope_and_gets_its_map_back():
    nav = _trapped_navigator()
    here = (nav.est[1], nav.est[2])
    assert not nav._trapped()
    # Two goals given up where it stands: trapped.
    for k in range(2):
        nav.goals[100 + k] = {"id": 100 + k, "outcome": "abandoned", "kind": "waypoint"}
        nav.goal_from[100 + k] = here
    assert nav._trapped()
    # (Where the rover drove stays a way back: see test_the_way_the_rover_came_...)
    ring = (nav.mapper.classes == SLOPE) & ~nav.driven.reshape(nav.base.shape)
    assert (nav.costmap[ring] == 254).all()
    assert nav._escape()
    nav._drain()
    goal = nav.goals[nav.escape["goal"]]
    assert goal["kind"] == "escape"
    gx, gy = nav.machine.goal.x, nav.machine.goal.y  # (the map frame)
    assert math.dist((gx, gy), here) >= ESCAPE_MIN_M - nav.res
    r, c = nav._cell_of(gx, gy)
    assert nav.mapper.costmap[r, c] < nav.safe_cost  # free on the unrelaxed map
    assert (nav.costmap[ring] == escape.RELAXED_COST).all()  # passable while escaping
    nav._finish_goal(goal["id"], reached=True)
    assert nav.escape is None and (nav.costmap[ring] == 254).all()
    assert nav.escapes[-1]["outcome"] == "reached"
    # Escaped elsewhere, a new escape from here again widens its reach.
    assert nav._escape()
    assert nav.escape["radius_m"] > nav.escapes[0]["radius_m"]


def test_backing_the_way_out_and_never_out_of_the_site():
    nav = _trapped_navigator()
    x, y, h = nav.est[1:4]
    # A path behind the rover: it backs along it.
    behind = np.array([[x - k * 0.1 * math.cos(h), y - k * 0.1 * math.sin(h)] for k in range(20)])
    v, omega = nav._reverse_along(behind)
    assert v < 0 and abs(omega) < 0.05
    ahead = np.array([[x + k * 0.1 * math.cos(h), y + k * 0.1 * math.sin(h)] for k in range(20)])
    assert nav._reverse_along(ahead) is None  # ahead: the controller drives
    # At the site's edge, facing in: it may drive in, not back out.
    half = nav.site_half_m
    edge = half + SITE_EDGE_SLACK_M - nav.model.length_m / 2 - nav.m["blind_margin_m"] + 0.05
    nav.est = (nav.est[0], edge, 0.0, math.pi, *nav.est[4:])
    assert nav._leaves_site(-1.0) and not nav._leaves_site(1.0)
    nav.est = (nav.est[0], edge - 0.1, 0.0, math.pi, *nav.est[4:])
    assert not nav._leaves_site(-1.0)
