"""An independent least-cost oracle: scipy.sparse.csgraph.dijkstra on a graph built
from the planner's edge rule, written from the rule, not from the planner's code."""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

SQRT2 = np.sqrt(2.0)


def unit_costs(cells, *, resolution=1.0, cost_weight=1.0, lethal=253, unknown_cost=128):
    """Cost of a one-cell step into each cell; NaN where blocked."""
    c = cells.astype(float)
    unit = resolution * (1.0 + cost_weight * c / 252.0)
    blocked = cells >= lethal
    unknown = cells == 255
    if unknown_cost is not None:
        unit[unknown] = resolution * (1.0 + cost_weight * unknown_cost / 252.0)
        blocked &= ~unknown
    unit[blocked] = np.nan
    return unit


def least_cost(cells, start, goal, *, diagonal=True, corner_cutting=False, **model):
    unit = unit_costs(cells, **model)
    rows, cols = cells.shape
    free = ~np.isnan(unit)
    index = np.arange(rows * cols).reshape(rows, cols)
    src, dst, weight = [], [], []
    moves = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    if diagonal:
        moves += [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    for dr, dc in moves:
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = index[r0:r1, c0:c1]
        b = index[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        ok = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        length = 1.0
        if dr and dc:
            length = SQRT2
            if not corner_cutting:
                ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        src.append(a[ok])
        dst.append(b[ok])
        weight.append(length * unit[r0 + dr : r1 + dr, c0 + dc : c1 + dc][ok])
    graph = coo_matrix(
        (np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
        shape=(rows * cols, rows * cols),
    ).tocsr()
    d = dijkstra(graph, directed=True, indices=index[start])
    return float(d[index[goal]])
