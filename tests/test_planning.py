import sys
import threading

import numpy as np
import pytest
from oracle import least_cost, unit_costs

import rascal_nav
from rascal_nav import errors


def random_costmap(rng, shape, *, blobs=6, unknown=0.05):
    """Obstacle blobs, graded costs and unknown cells."""
    rows, cols = shape
    cells = rng.integers(0, 253, shape).astype(np.uint8)
    yy, xx = np.mgrid[0:rows, 0:cols]
    for _ in range(blobs):
        r, c = rng.integers(0, rows), rng.integers(0, cols)
        radius = rng.uniform(1, max(rows, cols) / 6)
        cells[(yy - r) ** 2 + (xx - c) ** 2 < radius**2] = 254
    cells[rng.random(shape) < unknown] = 255
    cells[rng.random(shape) < 0.03] = 253
    return cells


def free_cell(rng, cells, unit):
    ok = np.argwhere(~np.isnan(unit))
    return tuple(int(v) for v in ok[rng.integers(len(ok))])


CONFIGS = [
    dict(),
    dict(cost_weight=3.0),
    dict(cost_weight=0.0, unknown_cost=None),
    dict(diagonal=False),
    dict(corner_cutting=True, unknown_cost=40),
    dict(resolution=0.05, lethal=200),
]


@pytest.mark.parametrize("config", CONFIGS, ids=[str(c) or "defaults" for c in CONFIGS])
@pytest.mark.parametrize("search", [None, False, True], ids=["auto", "one-way", "bidirectional"])
def test_cost_equals_scipy_dijkstra(rng, config, search):
    model = {
        k: v
        for k, v in config.items()
        if k in ("resolution", "cost_weight", "lethal", "unknown_cost")
    }
    graph = {k: v for k, v in config.items() if k in ("diagonal", "corner_cutting")}
    checked = 0
    for _ in range(12):
        cells = random_costmap(rng, (int(rng.integers(8, 60)), int(rng.integers(8, 60))))
        unit = unit_costs(cells, **model)
        start, goal = free_cell(rng, cells, unit), free_cell(rng, cells, unit)
        best = least_cost(cells, start, goal, **graph, **model)
        if not np.isfinite(best):
            with pytest.raises(errors.NoPath):
                rascal_nav.plan(cells, start, goal, bidirectional=search, **config)
            continue
        plan = rascal_nav.plan(cells, start, goal, bidirectional=search, **config)
        assert plan.cost == pytest.approx(best, rel=1e-9, abs=1e-12)
        # The path itself: starts and ends exactly, steps between neighbours, never blocked,
        # and its edge costs add up to the reported cost.
        assert tuple(plan.cells[0]) == start and tuple(plan.cells[-1]) == goal
        steps = np.diff(plan.cells, axis=0)
        assert np.abs(steps).max() <= 1 and (np.abs(steps).sum(axis=1) > 0).all()
        if not graph.get("diagonal", True):
            assert (np.abs(steps).sum(axis=1) == 1).all()
        along = unit[plan.cells[1:, 0], plan.cells[1:, 1]]
        assert not np.isnan(unit[plan.cells[:, 0], plan.cells[:, 1]]).any()
        lengths = np.where(np.abs(steps).sum(axis=1) == 2, np.sqrt(2), 1.0)
        assert (lengths * along).sum() == pytest.approx(plan.cost, rel=1e-12)
        checked += 1
    assert checked >= 4


def test_plan_fields_and_world_waypoints():
    cells = np.zeros((4, 6), np.uint8)
    costmap = rascal_nav.Costmap(cells, 0.5, (10.0, -2.0))
    plan = rascal_nav.plan(costmap, (0, 0), (0, 5))
    assert plan.cells.dtype == np.int64 and plan.cells.shape == (6, 2)
    assert plan.cost == pytest.approx(2.5)
    assert plan.waypoints[0].tolist() == [10.25, -1.75]
    assert plan.waypoints[-1].tolist() == [12.75, -1.75]
    assert plan.length_m == pytest.approx(2.5)
    assert plan.expansions >= 1
    assert plan.shortened_cells is None


def test_costmap_shares_the_numpy_buffer_and_converts_coordinates():
    cells = np.zeros((30, 40), np.uint8)
    costmap = rascal_nav.Costmap(cells, 0.1, (-1.0, 2.0))
    assert np.shares_memory(costmap.cells, cells)
    assert costmap.shape == (30, 40) and costmap.resolution == 0.1 and costmap.origin == (-1.0, 2.0)
    assert costmap.world_to_cell(-1.0, 2.0) == (0, 0)
    assert costmap.world_to_cell(-0.95, 2.25) == (2, 0)
    assert costmap.world_to_cell(-1.01, 2.0) is None
    x, y = costmap.cell_to_world(3, 7)
    assert (x, y) == pytest.approx((-0.25, 2.35))
    assert costmap.world_to_cell(x, y) == (3, 7)
    # A non-contiguous view is copied once, not rejected.
    strided = np.zeros((30, 80), np.uint8)[:, ::2]
    assert rascal_nav.Costmap(strided).shape == (30, 40)


def test_typed_errors_name_the_problem():
    cells = np.zeros((5, 5), np.uint8)
    cells[2, 2] = 254
    cells[4, 4] = 253
    with pytest.raises(errors.StartOutOfBounds, match=r"start \(-1, 0\).*5 x 5"):
        rascal_nav.plan(cells, (-1, 0), (0, 0))
    with pytest.raises(errors.GoalOutOfBounds):
        rascal_nav.plan(cells, (0, 0), (0, 5))
    with pytest.raises(errors.StartOccupied, match="cost 254"):
        rascal_nav.plan(cells, (2, 2), (0, 0))
    with pytest.raises(errors.GoalOccupied, match="cost 253"):
        rascal_nav.plan(cells, (0, 0), (4, 4))
    walled = np.zeros((5, 5), np.uint8)
    walled[:, 2] = 254
    with pytest.raises(errors.NoPath):
        rascal_nav.plan(walled, (0, 0), (0, 4))
    with pytest.raises(errors.InvalidConfig, match="cost_weight"):
        rascal_nav.plan(cells, (0, 0), (1, 1), cost_weight=-1)
    with pytest.raises(errors.InvalidConfig, match="lethal"):
        rascal_nav.plan(cells, (0, 0), (1, 1), lethal=300)
    with pytest.raises(errors.InvalidConfig, match="unknown_cost"):
        rascal_nav.plan(cells, (0, 0), (1, 1), unknown_cost=253)
    with pytest.raises(errors.InvalidCostmap, match="resolution"):
        rascal_nav.Costmap(cells, 0.0)
    with pytest.raises(TypeError, match="uint8"):
        rascal_nav.plan(cells.astype(float), (0, 0), (1, 1))
    # Every error is a RascalError; planning failures are PlanningErrors.
    assert issubclass(errors.NoPath, errors.PlanningError)
    assert issubclass(errors.StartOccupied, errors.Occupied)
    assert issubclass(errors.InvalidConfig, errors.RascalError)


def test_unknown_cells_cost_medium_or_block():
    cells = np.full((1, 3), 0, np.uint8)
    cells[0, 1] = 255
    assert rascal_nav.plan(cells, (0, 0), (0, 2)).cost == pytest.approx(2 + 128 / 252)
    with pytest.raises(errors.NoPath):
        rascal_nav.plan(cells, (0, 0), (0, 2), unknown_cost=None)


def test_shortened_path_crosses_nothing_blocked_and_costs_no_more(rng):
    for _ in range(20):
        cells = random_costmap(rng, (50, 50), blobs=8, unknown=0.0)
        unit = unit_costs(cells)
        start, goal = free_cell(rng, cells, unit), free_cell(rng, cells, unit)
        try:
            plan = rascal_nav.plan(cells, start, goal, shorten=True)
        except errors.NoPath:
            continue
        pts = plan.shortened_cells.astype(float) + 0.5
        assert tuple(plan.shortened_cells[0]) == start and tuple(plan.shortened_cells[-1]) == goal
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            t = np.linspace(0, 1, 400)[:, None]
            samples = np.floor(a + t * (b - a)).astype(int)
            assert (cells[samples[:, 0], samples[:, 1]] < 253).all()
        # Straight-segment cost never exceeds the grid path's (each edge pays half in each cell).
        half = 0.5 * (
            unit[plan.cells[:-1, 0], plan.cells[:-1, 1]]
            + unit[plan.cells[1:, 0], plan.cells[1:, 1]]
        )
        lengths = np.linalg.norm(np.diff(plan.cells, axis=0), axis=1)
        assert plan.shortened_cost <= (half * lengths).sum() * (1 + 1e-9)
        assert len(plan.shortened_cells) <= len(plan.cells)


def test_planner_object_reuses_buffers_with_the_same_answers(rng):
    planner = rascal_nav.Planner(cost_weight=2.0)
    for _ in range(5):
        cells = random_costmap(rng, (40, 40), blobs=3)
        cells[0, 0] = cells[39, 39] = 0
        try:
            expected = rascal_nav.plan(cells, (0, 0), (39, 39), cost_weight=2.0)
        except errors.NoPath:
            continue
        got = planner.plan(cells, (0, 0), (39, 39))
        assert got.cost == expected.cost
        np.testing.assert_array_equal(got.cells, expected.cells)


def test_search_releases_the_gil():
    """While one thread plans on a large map, another keeps running Python.

    A long switch interval means the planning thread is never forced off the GIL while
    it runs Python; the main thread can only tick during the search if the search
    itself lets go of the GIL.
    """
    rng = np.random.default_rng(1)
    cells = rng.integers(0, 253, (1000, 1000), dtype=np.uint8)
    costmap = rascal_nav.Costmap(cells)
    planning = threading.Event()
    done = threading.Event()

    def work():
        planning.set()
        rascal_nav.plan(costmap, (0, 0), (999, 999))
        done.set()

    previous = sys.getswitchinterval()
    sys.setswitchinterval(0.25)
    try:
        thread = threading.Thread(target=work)
        thread.start()
        planning.wait()
        ticks = 0
        while not done.is_set():
            ticks += 1
        thread.join()
    finally:
        sys.setswitchinterval(previous)
    assert ticks > 10_000


def test_two_threads_return_the_one_thread_plan_and_it_is_least(rng):
    """Long bidirectional searches run their two directions on two threads; the plan
    must not depend on it, and must still be least (scipy oracle)."""
    for _ in range(2):
        cells = random_costmap(rng, (400, 420), blobs=10, unknown=0.02)
        cells[:3, :3] = cells[-3:, -3:] = 0
        start, goal = (1, 1), (398, 418)
        one = rascal_nav.plan(cells, start, goal, bidirectional=True, threads=1)
        two = rascal_nav.plan(cells, start, goal, bidirectional=True, threads=2)
        np.testing.assert_array_equal(one.cells, two.cells)
        assert one.cost == two.cost and one.expansions == two.expansions
        assert one.cost == pytest.approx(least_cost(cells, start, goal), rel=1e-9)
    with pytest.raises(errors.InvalidConfig, match="threads"):
        rascal_nav.plan(cells, start, goal, threads=0)
