"""Pictures people look at: costmaps with paths (PNG, matplotlib's Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402


def costmap_colors() -> ListedColormap:
    """Nav2-style palette: free blue-white, graded to orange, inscribed red, lethal black,
    unknown grey."""
    graded = plt.get_cmap("YlOrBr")(np.linspace(0.0, 0.85, 253))
    graded[0] = (0.85, 0.92, 1.0, 1.0)  # free
    extra = np.array([[0.85, 0.1, 0.1, 1.0], [0.05, 0.05, 0.05, 1.0], [0.6, 0.6, 0.6, 1.0]])
    return ListedColormap(np.vstack([graded, extra]))


def plot_costmap_path(
    out: str | Path,
    cells: np.ndarray,
    *,
    path_cells: np.ndarray | None = None,
    shortened_cells: np.ndarray | None = None,
    start=None,
    goal=None,
    title: str = "",
    rows_down: bool = False,
    resolution: float = 1.0,
    origin=(0.0, 0.0),
) -> Path:
    """Saves a PNG of a costmap with an optional path (red) and its shortened form (blue).

    World axes in metres (x east, y north) unless ``rows_down`` (MovingAI maps, whose
    row 0 is at the top), which draws cell indices with row 0 at the top.
    """
    out = Path(out)
    rows, cols = cells.shape
    fig, ax = plt.subplots(figsize=(8, 8 * rows / max(cols, 1) + 0.6), dpi=110)
    if rows_down:
        extent, to_xy = None, lambda rc: (rc[..., 1], rc[..., 0])
        ax.imshow(cells, cmap=costmap_colors(), vmin=0, vmax=255, interpolation="nearest")
        ax.set_xlabel("column")
        ax.set_ylabel("row")
    else:
        x0, y0 = origin
        extent = (x0, x0 + cols * resolution, y0, y0 + rows * resolution)

        def to_xy(rc):
            return (x0 + (rc[..., 1] + 0.5) * resolution, y0 + (rc[..., 0] + 0.5) * resolution)

        ax.imshow(
            cells,
            cmap=costmap_colors(),
            vmin=0,
            vmax=255,
            origin="lower",
            extent=extent,
            interpolation="nearest",
        )
        ax.set_xlabel("x east [m]")
        ax.set_ylabel("y north [m]")
    if path_cells is not None and len(path_cells):
        x, y = to_xy(np.asarray(path_cells, dtype=float))
        ax.plot(x, y, color="red", linewidth=1.6, label="A* path")
    if shortened_cells is not None and len(shortened_cells):
        x, y = to_xy(np.asarray(shortened_cells, dtype=float))
        ax.plot(
            x, y, color="tab:blue", linewidth=1.2, linestyle="--", marker=".", label="shortened"
        )
    for point, marker, label in ((start, "o", "start"), (goal, "*", "goal")):
        if point is not None:
            x, y = to_xy(np.asarray(point, dtype=float))
            ax.plot(
                x,
                y,
                marker=marker,
                markersize=11,
                color="lime",
                markeredgecolor="black",
                linestyle="none",
                label=label,
            )
    if title:
        ax.set_title(title)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8, framealpha=0.8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
