"""The unscented particle filter against the pose UKF (issue 15, item 2): docs/benchmarks.md's
table and docs/figures/upf_unknown_heading.png. The same simulated logs for each filter
(rockyard, lawnmower drives of 300 s from random start headings; clean, and with GPS
multipath of 8 m jumps twice a minute): ATE, heading RMSE once 10 m are driven, NEES,
the distance driven before the heading held within 5 deg, and speed (one core).

    .venv/bin/python benches/upf.py [--seeds 5] [--duration 300] [--multipath-m 8]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
FILTERS = [  # label, localize_batch keywords
    ("UKF, calibration drive", {}),
    ("UKF, heading unknown", {"initial_heading": "zero"}),
    ("UPF, 64 particles", {"filter": "upf"}),
    ("UPF, 256 particles", {"filter": "upf", "upf": {"particles": 256}}),
]
MULTIPATH = {"gps.multipath_per_min": 2.0, "gps.multipath_m": 8.0}


def score(out, batch, duration):
    from rascal_nav import evaluation as ev

    est, truth = out["estimates"], batch["truth"]
    later = ev.distance_driven(truth, est[:, 0]) >= 10.0
    return {
        "ate": ev.ate(est, truth)["rmse"],
        "heading": ev.heading_rmse_deg(est[later], truth),
        "nees": float(ev.nees(est[later], out["covariance"][later], truth).mean()),
        "converged": ev.converged_after_m(est, truth),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--multipath-m", type=float, default=8.0, help="size of the jumps [m]")
    args = parser.parse_args()
    jumps = MULTIPATH | {"gps.multipath_m": args.multipath_m}
    sys.path.insert(0, str(ROOT / "tests"))
    from test_upf import drive

    from rascal_nav.localization import localize_batch

    rng = np.random.default_rng(2026)
    logs = {"clean": [], "multipath": []}
    for seed in range(1, args.seeds + 1):
        yaw = float(rng.uniform(-math.pi, math.pi))
        logs["clean"].append(drive(seed, args.duration, yaw))
        logs["multipath"].append(drive(seed, args.duration, yaw, jumps))
        print(f"simulated seed {seed}", file=sys.stderr, flush=True)
    print(f"{args.seeds} drives of {args.duration:.0f} s per row (means; converged: the worst)\n")
    print("| GPS | filter | ATE [m] | heading RMSE past 10 m [deg] | NEES (3 dof) | "
          "within 5 deg (for 10 m) after | x real time (one core) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    speed = {}
    for kind, batches in logs.items():
        for label, kw in FILTERS:
            rows, wall = [], 0.0
            for batch, world in batches:
                t0 = time.perf_counter()
                out = localize_batch(batch, world, wheel_radius=0.15, **kw)
                wall += time.perf_counter() - t0
                rows.append(score(out, batch, args.duration))
            mean = {k: np.mean([r[k] for r in rows]) for k in ("ate", "heading", "nees")}
            worst = max(r["converged"] for r in rows)
            speed[label] = args.duration * len(batches) / wall
            print(f"| {kind} | {label} | {mean['ate']:.2f} | {mean['heading']:.2f} | "
                  f"{mean['nees']:.2f} | {worst:.1f} m | {speed[label]:.0f} |")  # fmt: skip
    print(f"\nUPF speed: 64 particles {speed['UPF, 64 particles']:.0f}x real time (asked: real "
          f"time), 256 particles {speed['UPF, 256 particles']:.0f}x (asked: 20x); the UKF "
          f"{speed['UKF, calibration drive']:.0f}x")  # fmt: skip
    figure(logs["clean"][0], localize_batch)
    return 0


def figure(log, localize_batch) -> None:
    """The first minute of a drive from an unknown heading: the paths, and the heading's
    error against the distance driven."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rascal_nav import evaluation as ev

    batch, world = log
    truth = batch["truth"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.6))
    on = ev.distance_driven(truth, truth[:, 0]) <= 40.0
    ax.plot(truth[on, 1], truth[on, 2], "k-", lw=2.5, alpha=0.35, label="truth")
    colours = ("tab:blue", "tab:orange", "tab:green")
    for (label, kw), colour in zip(FILTERS[:3], colours, strict=True):
        est = localize_batch(batch, world, wheel_radius=0.15, **kw)["estimates"]
        d = ev.distance_driven(truth, est[:, 0])
        first = d <= 40.0
        ax.plot(est[first, 1], est[first, 2], "-", color=colour, lw=1.2, label=label)
        bx.plot(d[first], ev.heading_errors_deg(est[first], truth), color=colour, label=label)
    ax.set(xlabel="east [m]", ylabel="north [m]", title="the first 40 m")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    bx.axhline(5.0, color="grey", ls=":", lw=1)
    bx.set(xlabel="distance driven [m]", ylabel="|heading error| [deg]", yscale="log",
           title="heading error from an unknown start", ylim=(0.05, 200))  # fmt: skip
    bx.legend(fontsize=8)
    fig.tight_layout()
    out = ROOT / "docs" / "figures" / "upf_unknown_heading.png"
    fig.savefig(out, dpi=110)
    print(f"\nfigure -> {out.relative_to(ROOT)}")


if __name__ == "__main__":
    raise SystemExit(main())
