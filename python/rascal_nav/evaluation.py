"""Scoring trajectories: ATE and RPE against ground truth (unaligned, in the ENU frame,
as a GPS-referenced run should be scored), NIS statistics, the paper's dead-reckoning
baseline and TUM files (the figure is rascal_nav.plots.plot_trajectories)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rascal_nav.rotations import quaternion_from_rpy

#: Two-sided 95% bounds of a chi-square variable with 2 degrees of freedom (REFERENCES.md).
NIS_95_2DOF = (0.051, 7.38)


def at_times(t_query: np.ndarray, t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Linear interpolation of the columns of `values` (angles are not unwrapped)."""
    return np.stack([np.interp(t_query, t, v) for v in np.atleast_2d(values.T)], axis=1)


def ate(estimate: np.ndarray, truth: np.ndarray) -> dict:
    """Absolute trajectory error of (t, x, y, ...) against truth (t, x, y, ...) [m]."""
    ref = at_times(estimate[:, 0], truth[:, 0], truth[:, 1:3])
    err = np.linalg.norm(estimate[:, 1:3] - ref, axis=1)
    return {
        "rmse": float(np.sqrt((err**2).mean())),
        "mean": float(err.mean()),
        "max": float(err.max()),
    }


def rpe(estimate: np.ndarray, truth: np.ndarray, delta_s: float = 10.0) -> dict:
    """Relative position error over `delta_s` windows [m]."""
    t = estimate[:, 0]
    later = np.searchsorted(t, t + delta_s)
    ok = later < len(t)
    i, j = np.nonzero(ok)[0], later[ok]
    ref = at_times(t, truth[:, 0], truth[:, 1:3])
    d_est = estimate[j, 1:3] - estimate[i, 1:3]
    d_ref = ref[j] - ref[i]
    err = np.linalg.norm(d_est - d_ref, axis=1)
    if len(err) == 0:
        return {"delta_s": delta_s, "rmse": math.nan, "mean": math.nan}
    return {"delta_s": delta_s, "rmse": float(np.sqrt((err**2).mean())), "mean": float(err.mean())}


def heading_rmse_deg(estimate: np.ndarray, truth: np.ndarray) -> float:
    yaw = np.interp(estimate[:, 0], truth[:, 0], np.unwrap(truth[:, 6]))
    e = (estimate[:, 3] - yaw + np.pi) % (2 * np.pi) - np.pi
    return float(np.degrees(np.sqrt((e**2).mean())))


def heading_errors_deg(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """|heading error| at each estimate [deg]."""
    yaw = np.interp(estimate[:, 0], truth[:, 0], np.unwrap(truth[:, 6]))
    return np.degrees(np.abs((estimate[:, 3] - yaw + np.pi) % (2 * np.pi) - np.pi))


def distance_driven(truth: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Distance along the true path [m] at times `t`."""
    d = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(truth[:, 1:3], axis=0).T))])
    return np.interp(t, truth[:, 0], d)


def converged_after_m(
    estimate: np.ndarray, truth: np.ndarray, limit_deg: float = 5.0, hold_m: float = 10.0
) -> float:
    """The distance along the true path [m] at which the heading first came within
    `limit_deg` of the truth and stayed there for the next `hold_m` (inf: never). Later
    excursions are the filter's error, not its convergence: the RMSE has them."""
    d = distance_driven(truth, estimate[:, 0])
    good = heading_errors_deg(estimate, truth) <= limit_deg
    # Rows k..end_k cover [d_k, d_k + hold_m]: the first k whose window is all good.
    end = np.searchsorted(d, d + hold_m, side="right")
    bad_before = np.concatenate([[0], np.cumsum(~good)])
    held = good & (bad_before[end] - bad_before[np.arange(len(d))] == 0)
    held &= d + hold_m <= d[-1]
    return float(d[np.argmax(held)]) if held.any() else math.inf


def nees(estimate: np.ndarray, covariance: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Normalized estimation error squared of [x, y, heading] at each estimate, from the
    (L, 6) covariance rows (xx, xy, xh, yy, yh, hh) the pipeline reports; truth rows are
    (t, x, y, z, roll, pitch, yaw, ...)."""
    ref = at_times(estimate[:, 0], truth[:, 0], truth[:, 1:3])
    yaw = np.interp(estimate[:, 0], truth[:, 0], np.unwrap(truth[:, 6]))
    e = np.column_stack(
        [estimate[:, 1:3] - ref, (estimate[:, 3] - yaw + np.pi) % (2 * np.pi) - np.pi]
    )
    p = np.empty((len(e), 3, 3))
    for k, (i, j) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        p[:, i, j] = p[:, j, i] = covariance[:, k]
    return np.einsum("ni,ni->n", e, np.linalg.solve(p, e[..., None])[..., 0])


def average_band(runs: int, dof: int, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided band of a chi-square variable with `dof` degrees of freedom averaged over
    `runs` independent Monte Carlo runs (Bar-Shalom's ANEES / ANIS test). The quantiles
    are Wilson-Hilferty's, within 0.5% of the exact ones from 10 degrees of freedom.

    >>> [round(b, 2) for b in average_band(10, 3)]  # scipy: 1.68, 4.70
    [1.68, 4.7]
    """
    from statistics import NormalDist

    k = runs * dof
    z = NormalDist().inv_cdf(1 - (1 - confidence) / 2)

    def quantile(zz: float) -> float:
        return k * (1 - 2 / (9 * k) + zz * math.sqrt(2 / (9 * k))) ** 3 / runs

    return quantile(-z), quantile(z)


def nis_stats(nis: np.ndarray, dof: int = 2, bounds=NIS_95_2DOF) -> dict:
    """Mean NIS, the share of samples inside the per-sample 95% interval, and the 95% band
    of the mean. Successive NIS values of a real receiver are correlated (its errors wander
    slowly), so the band uses the effective number of independent samples, N over the
    integrated autocorrelation time (summed until the autocorrelation first turns
    negative)."""
    nis = np.asarray(nis, float)
    if len(nis) == 0:
        return {"count": 0}
    inside = (nis >= bounds[0]) & (nis <= bounds[1])
    d = nis - nis.mean()
    acf = np.correlate(d, d, "full")[len(d) - 1 :] / max(float(d @ d), 1e-300)
    negative = np.nonzero(acf < 0)[0]
    tau = 1 + 2 * acf[1 : negative[0] if len(negative) else len(acf)].sum()
    effective = max(1, int(len(nis) / tau))
    low, high = average_band(effective, dof)
    return {
        "count": int(len(nis)),
        "mean": float(nis.mean()),
        "inside_95": float(inside.mean()),
        "effective_samples": effective,
        "band_95": [low, high],
        "in_band": bool(low <= nis.mean() <= high),
    }


def dead_reckoning(
    wheels: np.ndarray,
    gps_enu: np.ndarray,
    gps: np.ndarray,
    metres_per_tick: float,
    min_speed: float = 0.3,
) -> np.ndarray:
    """The paper's green baseline: encoder travel along the latest GPS course, from the first
    good fix. Returns (N, 4): t, x, y, heading."""
    moving = gps[:, 7] >= min_speed
    if not moving.any():
        return np.zeros((0, 4))
    first = np.argmax(moving)
    x, y = gps_enu[first, :2]
    courses = np.pi / 2 - np.radians(gps[:, 8])
    out = []
    fix = first
    for k in range(1, len(wheels)):
        t = wheels[k, 0]
        if t < gps[first, 0]:
            continue
        while fix + 1 < len(gps) and gps[fix + 1, 0] <= t:
            fix += 1
        heading = courses[fix] if moving[fix] else (out[-1][3] if out else courses[first])
        d = (
            (wheels[k, 1] - wheels[k - 1, 1] + wheels[k, 2] - wheels[k - 1, 2])
            / 2
            * metres_per_tick
        )
        x, y = x + d * math.cos(heading), y + d * math.sin(heading)
        out.append((t, x, y, heading))
    return np.array(out).reshape(-1, 4)


def write_tum(path: str | Path, estimate: np.ndarray, epoch_s: float = 0.0) -> None:
    """timestamp x y z qx qy qz qw, one pose a line (z = 0; the orientation from roll,
    pitch and heading). Stamps are the log's clock, `epoch_s` + t: seconds since the
    Unix epoch, as the TUM format has them, so that evo associates the file with a
    ground truth taken from the same log."""
    with Path(path).open("w") as f:
        for t, x, y, heading, roll, pitch in estimate[:, :6]:
            qx, qy, qz, qw = quaternion_from_rpy(roll, pitch, heading)
            f.write(
                f"{epoch_s + t:.6f} {x:.6f} {y:.6f} 0.000000 {qx:.9f} {qy:.9f} {qz:.9f} {qw:.9f}\n"
            )


def write_truth_tum(path: str | Path, truth: np.ndarray, epoch_s: float = 0.0) -> None:
    """The log's ground truth (t, x, y, z, roll, pitch, yaw) in TUM, at its own rate,
    with its height."""
    with Path(path).open("w") as f:
        for t, x, y, z, roll, pitch, yaw in truth[:, :7]:
            qx, qy, qz, qw = quaternion_from_rpy(roll, pitch, yaw)
            f.write(
                f"{epoch_s + t:.6f} {x:.6f} {y:.6f} {z:.6f} {qx:.9f} {qy:.9f} {qz:.9f} {qw:.9f}\n"
            )
