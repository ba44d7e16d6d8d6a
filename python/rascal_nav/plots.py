"""Pictures people look at: costmaps with paths (PNG, matplotlib's Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from rascal_nav.classifier import CLASS_RGB  # noqa: E402
from rascal_nav.outputs import atomic  # noqa: E402
from rascal_nav.rotations import Rigid2  # noqa: E402


def _save(fig, out) -> None:
    """The figure to `out`, whole or not at all (rascal_nav.outputs.atomic)."""
    with atomic(out) as tmp:
        fig.savefig(tmp)


def costmap_colors() -> ListedColormap:
    """Nav2-style palette: free blue-white, graded to orange, inscribed red, lethal black,
    unknown grey."""
    graded = plt.get_cmap("YlOrBr")(np.linspace(0.0, 0.85, 253))
    graded[0] = (0.85, 0.92, 1.0, 1.0)  # free
    extra = np.array([[0.85, 0.1, 0.1, 1.0], [0.05, 0.05, 0.05, 1.0], [0.6, 0.6, 0.6, 1.0]])
    return ListedColormap(np.vstack([graded, extra]))


def cost_key(fig, ax, image) -> None:
    """A colour key for Nav2's cost values beside a costmap image."""
    bar = fig.colorbar(image, ax=ax, fraction=0.035, pad=0.02, boundaries=np.arange(0, 253))
    bar.set_ticks([0, 64, 128, 192, 252])
    bar.set_ticklabels(["0 free", "64", "128", "192", "252"], fontsize=7)
    bar.set_label("cost (graded)", fontsize=8)
    # The three special values, too thin to read on the bar, as legend keys.
    colours = costmap_colors()
    for value, name in ((253, "253 inscribed"), (254, "254 lethal"), (255, "255 unknown")):
        ax.fill([], [], color=colours(value), label=name)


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
        image = ax.imshow(cells, cmap=costmap_colors(), vmin=0, vmax=255, interpolation="nearest")
        ax.set_xlabel("column")
        ax.set_ylabel("row")
    else:
        x0, y0 = origin
        extent = (x0, x0 + cols * resolution, y0, y0 + rows * resolution)

        def to_xy(rc):
            return (x0 + (rc[..., 1] + 0.5) * resolution, y0 + (rc[..., 0] + 0.5) * resolution)

        image = ax.imshow(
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
    cost_key(fig, ax, image)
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
    _save(fig, out)
    plt.close(fig)
    return out


ROCK_RGB = {"grey": (0.42, 0.40, 0.38)} | CLASS_RGB


def plot_world(out, world: dict, *, path_xy=None, gps_xy=None, title: str = "") -> Path:
    """Top-down PNG of a simulated world: shaded heightmap, rocks in their colours, crater
    rims, the driven path (black) and the GPS track (red dots)."""
    out = Path(out)
    z = world["heightmap"]
    res = world["heightmap_resolution"]
    x0, y0 = world["heightmap_origin"]
    extent = (x0, x0 + z.shape[1] * res, y0, y0 + z.shape[0] * res)
    gy, gx = np.gradient(z.astype(float), res)
    shade = np.clip(
        0.55 + 0.45 * (-gx * 0.54 + gy * 0.54 + 0.64) / np.sqrt(1 + gx**2 + gy**2), 0, 1
    )
    fig, ax = plt.subplots(figsize=(8, 8), dpi=110)
    ax.imshow(
        z, origin="lower", extent=extent, cmap="gist_earth", alpha=0.85, interpolation="bilinear"
    )
    ax.imshow(
        shade, origin="lower", extent=extent, cmap="gray", alpha=0.35, interpolation="bilinear"
    )
    for cx, cy, radius, *_rest in world["craters"]:
        ax.add_patch(plt.Circle((cx, cy), radius, fill=False, color="saddlebrown", linewidth=1.0))
    columns = world["rock_columns"]
    for row, colour in zip(world["rocks"], world["rock_colours"], strict=True):
        rock = dict(zip(columns, row, strict=True))
        if rock["present"]:
            size = max(rock["radius"], 0.08)
            ax.add_patch(plt.Circle((rock["x"], rock["y"]), size, color=ROCK_RGB[colour], zorder=3))
    if gps_xy is not None and len(gps_xy):
        ax.plot(gps_xy[:, 0], gps_xy[:, 1], ".", color="red", markersize=2, label="GPS", zorder=4)
    if path_xy is not None and len(path_xy):
        ax.plot(
            path_xy[:, 0],
            path_xy[:, 1],
            color="black",
            linewidth=1.4,
            label="driven (truth)",
            zorder=5,
        )
        ax.plot(*path_xy[0], "o", color="lime", markeredgecolor="black", zorder=6, label="start")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(title)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    _save(fig, out)
    plt.close(fig)
    return out


def save_rgb(out, image: np.ndarray) -> Path:
    from PIL import Image

    out = Path(out)
    with atomic(out) as tmp:
        Image.fromarray(np.ascontiguousarray(image), mode="RGB").save(tmp)
    return out


def plot_trajectories(
    out: str | Path,
    *,
    ukf,
    gps_enu=None,
    dead_reckoning=None,
    truth=None,
    title: str = "",
    ate_m: float | None = None,
    calibration_xy=None,
) -> Path:
    """Like the paper's figures: raw GPS red, UKF blue, dead reckoning green, truth black;
    the calibration drive (`calibration_xy`, before the filter started) orange, the
    filter's start marked, the ATE written on it where there is truth."""
    fig, ax = plt.subplots(figsize=(8, 8), dpi=110)
    if gps_enu is not None and len(gps_enu):
        ax.plot(gps_enu[:, 0], gps_enu[:, 1], ".", color="red", markersize=2, label="raw GPS")
    if dead_reckoning is not None and len(dead_reckoning):
        ax.plot(
            dead_reckoning[:, 1],
            dead_reckoning[:, 2],
            color="green",
            linewidth=1.0,
            label="encoders + GPS heading",
        )
    if truth is not None:
        ax.plot(truth[:, 1], truth[:, 2], color="black", linewidth=1.2, label="ground truth")
    if calibration_xy is not None and len(calibration_xy) > 1:
        ax.plot(calibration_xy[:, 0], calibration_xy[:, 1], color="orange", linewidth=4,
                alpha=0.6, label="calibration drive", zorder=1)  # fmt: skip
    ax.plot(ukf[:, 1], ukf[:, 2], color="tab:blue", linewidth=1.4, label="UKF")
    if len(ukf):
        ax.plot(ukf[0, 1], ukf[0, 2], "D", color="tab:blue", markeredgecolor="k",
                label=f"filter started (t = {ukf[0, 0]:.1f} s)")  # fmt: skip
    if ate_m is not None:
        box = {"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"}
        ax.text(0.02, 0.98, f"ATE RMSE {ate_m:.2f} m", transform=ax.transAxes, va="top",
                fontsize=9, bbox=box)  # fmt: skip
    # Equal scales, the axes fitted to the tracks (no empty canvas round a long one).
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.05)
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    _save(fig, out)
    plt.close(fig)
    return Path(out)


def plot_sweep_points(out, points: np.ndarray, point_class: np.ndarray, sensor_xy, title=""):
    """The paper's figure 5: a sweep's 3D points from the side (distance ahead against
    height) and from above, ground blue, lethal red, the rest grey."""
    out = Path(out)
    colours = np.where(
        point_class == 1, "tab:blue", np.where(np.isin(point_class, (2, 3, 4)), "red", "0.6")
    )
    fig, (side, top) = plt.subplots(2, 1, figsize=(9, 9), dpi=110, height_ratios=(1, 2))
    dx, dy = points[:, 0] - sensor_xy[0], points[:, 1] - sensor_xy[1]
    side.scatter(np.hypot(dx, dy), points[:, 2], s=0.3, c=colours, linewidths=0)
    side.set_xlabel("distance from the robot [m]")
    side.set_ylabel("z [m]")
    side.set_title(title or "3D points of one tilt sweep (side)")
    top.scatter(points[:, 0], points[:, 1], s=0.3, c=colours, linewidths=0)
    top.plot(*sensor_xy, marker="^", color="lime", markeredgecolor="black", markersize=10,
             linestyle="none", label="the robot")  # fmt: skip
    for colour, name in (("tab:blue", "ground"), ("red", "lethal (rock, step, slope, hole)"),
                         ("0.6", "unclassified (outside the sweep's cells)")):  # fmt: skip
        top.plot([], [], "o", color=colour, markersize=5, label=name)
    top.legend(loc="upper right", fontsize=8, framealpha=0.8)
    top.set_aspect("equal")
    top.set_xlabel("x east [m]")
    top.set_ylabel("y north [m]")
    top.set_title("from above: ground blue, lethal red")
    fig.tight_layout()
    _save(fig, out)
    plt.close(fig)
    return out


def plot_mission(out, costmap, resolution, origin, trajectory, world, collected, title="",
                 goals=()):  # fmt: skip
    """The mission's map in its own frame (MissionResult.trajectory's last columns), with
    the rover's path in it (blue) and, carried into it by the last true pose, the true
    path (black), the target rocks (their colours; collected ones ringed). The true path
    parts from the blue one where the odometry drifted from the truth between
    anchorings of the map frame."""
    out = Path(out)
    rows, cols = costmap.shape
    fig, ax = plt.subplots(figsize=(9, 9 * rows / max(cols, 1) + 0.5), dpi=110)
    extent = (origin[0], origin[0] + cols * resolution, origin[1], origin[1] + rows * resolution)
    image = ax.imshow(
        costmap, cmap=costmap_colors(), vmin=0, vmax=255, origin="lower", extent=extent,
        interpolation="nearest",
    )  # fmt: skip
    cost_key(fig, ax, image)
    known = trajectory[np.isfinite(trajectory[:, 9])] if len(trajectory) else trajectory
    # The world into the mission's frame by the last true and map-frame poses.
    identity = Rigid2(0.0, 0.0, 0.0)
    to_map = (Rigid2.between(known[-1, 9:12], known[-1, 1:4]) if len(known) else identity).point
    if len(known):
        ax.plot(*to_map(known[:, 1], known[:, 2]), color="black", linewidth=1.2, label="truth")
        ax.plot(known[:, 9], known[:, 10], color="tab:blue", linewidth=0.9, label="mission pose")
    names = list(world["rock_columns"])
    ix, iy = names.index("x"), names.index("y")
    got = {c["rock"] for c in collected}
    for k, (row, colour) in enumerate(zip(world["rocks"], world["rock_colours"], strict=True)):
        if colour == "grey":
            continue
        x, y = to_map(row[ix], row[iy])
        ax.plot(x, y, "o", color=ROCK_RGB[colour], markersize=7, markeredgecolor="k")
        if k in got:
            ax.plot(x, y, "o", markersize=14, fillstyle="none", color="lime")
    # Goals (given in the world, carried into the map as the rocks are): reached, still
    # active, or given up (abandoned or replaced).
    marks = {"reached": ("P", "lime"), "active": ("X", "white"), "given up": ("X", "magenta")}
    kinds = set()
    for g in goals:
        kind = g.get("outcome") if g.get("outcome") in ("reached", "active") else "given up"
        kinds.add(kind)
        marker, colour = marks[kind]
        ax.plot(*to_map(g["x"], g["y"]), marker, color=colour, markeredgecolor="k", markersize=8)
    for kind, (marker, colour) in marks.items():
        if kind in kinds:
            ax.plot([], [], marker, color=colour, markeredgecolor="k", label=f"goal {kind}")
    # The legend's keys for the rocks (one marker per kind, not per rock).
    ax.plot(
        [], [], "o", color=ROCK_RGB["red"], markeredgecolor="k", label="target rock (its colour)"
    )
    ax.plot([], [], "o", markersize=14, fillstyle="none", color="lime", label="collected")
    ax.set_xlabel("x [m], the mission's map frame")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    _save(fig, out)
    plt.close(fig)
    return out


def plot_state_timeline(out, transitions, duration_s: float, title=""):
    """The state machine over the mission clock, one band per state."""
    out = Path(out)
    order = ["Initial", "Wait", "Scan", "Follow", "Forward", "Turn", "BackUp"]
    colours = dict(zip(order, plt.get_cmap("tab10").colors, strict=False))
    fig, ax = plt.subplots(figsize=(11, 2.8), dpi=110)
    spans = []
    state, since = "Initial", 0.0
    for tr in transitions:
        spans.append((state, since, tr["t"]))
        state, since = tr["to"].split("/")[0], tr["t"]
    spans.append((state, since, duration_s))
    for name, a, b in spans:
        ax.barh(order.index(name), b - a, left=a, color=colours[name], height=0.7)
    ax.set_yticks(range(len(order)), order)
    ax.set_xlim(0, duration_s)
    ax.set_xlabel("mission clock [s]")
    ax.set_title(title or "state machine")
    ax.invert_yaxis()
    fig.tight_layout()
    _save(fig, out)
    plt.close(fig)
    return out


def plot_localization_error(out, trajectory, transitions=(), title=""):
    """The pose filter's position and heading error over the mission clock against the
    simulator's truth (`trajectory`: MissionResult.trajectory). Scan spans are shaded.
    (The map frame drifts from the world's by design, MapAnchor: summary.json has its
    error, not this plot.)"""
    out = Path(out)
    t = trajectory[:, 0]
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(11, 4.6), dpi=110, sharex=True)
    filt = np.hypot(trajectory[:, 4] - trajectory[:, 1], trajectory[:, 5] - trajectory[:, 2])
    ax.plot(t, filt, color="tab:blue", lw=1, label="pose filter, position")
    wrapped = (trajectory[:, 6] - trajectory[:, 3] + np.pi) % (2 * np.pi) - np.pi
    heading = np.degrees(np.abs(wrapped))
    bx.plot(t, heading, color="tab:orange", lw=1, label="pose filter, heading")
    state, since = "Initial", 0.0
    for tr in list(transitions) + [{"t": float(t[-1]) if len(t) else 0.0, "to": "end"}]:
        if state == "Scan":
            for axis in (ax, bx):
                axis.axvspan(since, tr["t"], color="grey", alpha=0.12, lw=0)
        state, since = tr["to"].split("/")[0], tr["t"]
    ax.set_ylabel("position error [m]")
    bx.set_ylabel("heading error [deg]")
    bx.set_xlabel("mission clock [s] (grey: Scan)")
    ax.set_title(title or "localization error against the truth")
    for axis in (ax, bx):
        axis.legend(loc="upper right", fontsize=8)
        axis.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, out)
    plt.close(fig)
    return out
