"""Localization speed: one simulated hour at the paper's rates (IMU 100 Hz, encoders
40 Hz, GPS 5 Hz: about 520,000 messages) through rascal-nav's pipeline (attitude UKF +
pose UKF), and filterpy running the same pose UKF on the same inputs, side by side.

    .venv/bin/python benches/localization.py [--minutes 60] [--filterpy-seconds 60]

filterpy is timed on the first `--filterpy-seconds` of the log (it is some 100x
slower) and compared per message; our figure is for the whole log.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rascal_nav import sim
from rascal_nav.geodesy import enu_from_geodetic
from rascal_nav.localization import AttitudeUkf, PoseUkf, localize_batch
from rascal_nav.peers import FilterpyPoseUkf


def record(minutes: float):
    s = sim.Simulator(
        "rockyard",
        seed=1,
        overrides={"camera.enabled": False, "lidar.enabled": False, "world.rocks": 0},
    )
    parts = []
    for k in range(int(minutes * 600)):
        s.command(*sim.lawnmower(k / 10))
        parts.append(s.run((k + 1) / 10))
    batch = {k: np.concatenate([p[k] for p in parts]) for k in ("imu", "wheels", "gps")}
    batch["ticks_per_rev"] = parts[0]["ticks_per_rev"]
    return batch, s.world()


def pose_inputs(batch, world, seconds):
    """The pose UKF's inputs over the first `seconds`, in time order: yaw rates from our
    attitude filter, encoder travel, GPS fixes in ENU."""
    imu = batch["imu"][batch["imu"][:, 0] <= seconds]
    att = AttitudeUkf(imu[0, 4:7]).run(imu[:, 0], imu[:, 1:4], imu[:, 4:7])
    events = [
        (t, 0, (att[i, 3], t - imu[i - 1, 0], att[i, 0], att[i, 1]))
        for i, t in enumerate(imu[:, 0])
        if i > 0
    ]
    wheels = batch["wheels"][batch["wheels"][:, 0] <= seconds]
    per_tick = 2 * np.pi * 0.15 / batch["ticks_per_rev"]
    for k in range(1, len(wheels)):
        i = min(np.searchsorted(imu[:, 0], wheels[k, 0]), len(att) - 1)
        d = (wheels[k, 1:3] - wheels[k - 1, 1:3]) * per_tick
        events.append((wheels[k, 0], 1, (d[0], d[1], att[i, 0], att[i, 1])))
    gps = batch["gps"][batch["gps"][:, 0] <= seconds]
    enu = enu_from_geodetic(gps[:, 2], gps[:, 3], gps[:, 4], *world["datum"])
    for k in range(len(gps)):
        events.append((gps[k, 0], 2, (enu[k, 0], enu[k, 1], gps[k, 5])))
    events.sort(key=lambda e: (e[0], e[1]))
    return events


def run_pose(filter_, events):
    for _t, kind, args in events:
        if kind == 0:
            filter_.predict_yaw_rate(args[0], args[1])
        elif kind == 1:
            filter_.predict_encoders(*args)
        else:
            filter_.update_gps(*args)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--filterpy-seconds", type=float, default=60.0)
    args = ap.parse_args()
    batch, world = record(args.minutes)
    messages = sum(len(batch[k]) for k in ("imu", "wheels", "gps"))
    t0 = time.perf_counter()
    localize_batch(batch, world, 0.15)
    ours_s = time.perf_counter() - t0

    events = pose_inputs(batch, world, args.filterpy_seconds)
    ours_pose = PoseUkf()
    peer = FilterpyPoseUkf.like_rascal(ours_pose.x, ours_pose.covariance)
    t0 = time.perf_counter()
    run_pose(ours_pose, events)
    ours_pose_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_pose(peer, events)
    peer_s = time.perf_counter() - t0
    print(
        f"| pipeline (attitude + pose UKF), {args.minutes:g} min log | {messages} messages | "
        f"{ours_s:.2f} s | {messages / ours_s / 1e3:.0f} k msg/s |"
    )
    print(
        f"| pose UKF alone, first {args.filterpy_seconds:g} s, {len(events)} steps | "
        f"rascal-nav from Python {ours_pose_s * 1e6 / len(events):.1f} us/step | filterpy "
        f"{peer_s * 1e6 / len(events):.0f} us/step | {peer_s / ours_pose_s:.0f}x |"
    )
    print(
        f"| per message, pipeline vs filterpy pose UKF | "
        f"{ours_s * 1e6 / messages:.2f} us | {peer_s * 1e6 / len(events):.0f} us | "
        f"{(peer_s / len(events)) / (ours_s / messages):.0f}x |"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
