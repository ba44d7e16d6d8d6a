"""Exact A* planning on costmaps (Rust core, GIL released while searching)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rascal_nav import _core
from rascal_nav._core import Costmap

__all__ = ["Costmap", "Plan", "Planner", "plan", "as_costmap"]


@dataclass(frozen=True)
class Plan:
    """A least-cost path.

    cells: (N, 2) int64 ``(row, col)`` from start to goal inclusive.
    waypoints: (N, 2) float64 world ``(x, y)`` of those cells' centres [m].
    cost: sum of edge costs ``L * resolution * (1 + cost_weight * c / 252)`` [m].
    expansions: nodes the search expanded.
    shortened_cells / shortened_waypoints / shortened_cost: the line-of-sight
    shortened path when asked for (``shorten=True``), else None; its cost is
    measured by the straight-segment model (length in each cell times its cost).
    """

    cells: np.ndarray
    waypoints: np.ndarray
    cost: float
    expansions: int
    shortened_cells: np.ndarray | None = None
    shortened_waypoints: np.ndarray | None = None
    shortened_cost: float | None = None

    @property
    def length_m(self) -> float:
        """Euclidean length of the waypoint polyline [m]."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    @classmethod
    def _from_core(cls, d: dict) -> Plan:
        return cls(
            cells=d["cells"],
            waypoints=d["waypoints"],
            cost=d["cost"],
            expansions=d["expansions"],
            shortened_cells=d.get("shortened_cells"),
            shortened_waypoints=d.get("shortened_waypoints"),
            shortened_cost=d.get("shortened_cost"),
        )


def as_costmap(costs, resolution: float | None = None, origin=(0.0, 0.0)) -> Costmap:
    """A Costmap from a Costmap (returned as is) or a 2-D uint8 array (shared, not copied).

    Raises TypeError for an array that is not 2-D uint8, ValueError when a
    resolution is given together with a Costmap that has another one.
    """
    if isinstance(costs, Costmap):
        if resolution is not None and resolution != costs.resolution:
            raise ValueError(
                f"resolution={resolution} conflicts with the Costmap's own {costs.resolution}"
            )
        return costs
    array = np.asarray(costs)
    if array.ndim != 2 or array.dtype != np.uint8:
        raise TypeError(
            "costs must be a 2-D uint8 array or a Costmap, "
            f"got a {array.ndim}-D {array.dtype} array"
        )
    return Costmap(array, 1.0 if resolution is None else float(resolution), tuple(origin))


def plan(
    costs,
    start,
    goal,
    *,
    resolution: float | None = None,
    cost_weight: float = 1.0,
    lethal: int = 253,
    unknown_cost: int | None = 128,
    diagonal: bool = True,
    corner_cutting: bool = False,
    bidirectional: bool | None = None,
    threads: int = 1,
    shorten: bool = False,
) -> Plan:
    """The least-cost path from ``start`` to ``goal``, both ``(row, col)``.

    Moving into neighbour cell b costs ``L * resolution * (1 + cost_weight * c_b / 252)``
    with L = 1 (side) or sqrt(2) (diagonal). Cells with cost >= ``lethal`` are blocked;
    unknown cells (255) cost ``unknown_cost``, or are blocked when it is None. Without
    ``corner_cutting`` a diagonal move needs both side neighbours traversable.
    ``bidirectional``: True searches from both ends at once, False is the paper's
    one-directional A*, None (default) searches both ways where costs vary (the
    heuristic is then weak) or start and goal are at least 200 cells apart, else
    one way. All three return a least-cost path. ``threads=2`` runs a long bidirectional
    search's two directions on two threads, in rounds that wait for each other: faster
    on an idle machine (1.5x), slower when another process holds a core (it stalls at
    each round), so one thread is the default; the result is the same, bit for bit.
    ``shorten`` adds a line-of-sight shortened path that crosses no blocked cell and
    costs no more.

    >>> import numpy as np, rascal_nav
    >>> p = rascal_nav.plan(np.zeros((3, 4), np.uint8), (0, 0), (2, 3))
    >>> p.cells.tolist(), round(p.cost, 6)
    ([[0, 0], [1, 1], [1, 2], [2, 3]], 3.828427)

    Raises (rascal_nav.errors): StartOutOfBounds, GoalOutOfBounds, StartOccupied,
    GoalOccupied, NoPath, InvalidConfig, InvalidCostmap.
    """
    costmap = as_costmap(costs, resolution)
    d = _core.plan(
        costmap,
        tuple(int(v) for v in start),
        tuple(int(v) for v in goal),
        cost_weight=float(cost_weight),
        lethal=int(lethal),
        unknown_cost=None if unknown_cost is None else int(unknown_cost),
        diagonal=bool(diagonal),
        corner_cutting=bool(corner_cutting),
        bidirectional=None if bidirectional is None else bool(bidirectional),
        threads=int(threads),
        shorten=bool(shorten),
    )
    return Plan._from_core(d)


class Planner:
    """A* that keeps its buffers between calls: use it for many plans on maps of one size.

    >>> import numpy as np, rascal_nav
    >>> planner = rascal_nav.Planner(cost_weight=0.0)
    >>> planner.plan(np.zeros((5, 5), np.uint8), (0, 0), (4, 0)).cost
    4.0
    """

    def __init__(
        self,
        *,
        cost_weight: float = 1.0,
        lethal: int = 253,
        unknown_cost: int | None = 128,
        diagonal: bool = True,
        corner_cutting: bool = False,
        bidirectional: bool | None = None,
        threads: int = 1,
    ):
        self._core = _core.Planner(
            cost_weight, lethal, unknown_cost, diagonal, corner_cutting, bidirectional, threads
        )

    def plan(self, costs, start, goal, *, resolution=None, shorten: bool = False) -> Plan:
        """As :func:`plan`, with this planner's parameters."""
        costmap = as_costmap(costs, resolution)
        d = self._core.plan(
            costmap, tuple(int(v) for v in start), tuple(int(v) for v in goal), shorten
        )
        return Plan._from_core(d)
