"""The navigator and the simulator as two ROS 2 processes over loopback DDS (issue 13):
sensor message to command latency (the simulator publishes a navigator tick's sensor
messages and its /clock; the navigator's command is written: p50 / p99, target p99 at
most 20 ms), and, at each --rate, whether the mission's outcome is the in-process
mission's (the same goals given with the same outcomes, rocks collected, collisions).

    .venv/bin/python benches/ros2.py [--duration 45] [--rates 1 2 4 8]

Over DDS the robot does not wait for the navigator (it is a robot): a command takes
effect a few milliseconds of wall clock later, that is `rate` times as much robot time,
so the missions differ in detail from the in-process one at any rate. The table says
at which rates the outcome still matches.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from rascal_nav import mission
from rascal_nav.ros2 import mission as ros2_mission


def outcome_in_process(duration: float) -> dict:
    s = mission.run("rockyard", 1, duration).summary
    return {
        "goals": [(g["kind"], g["outcome"]) for g in s["goals"]],
        "rocks": s["rocks_collected"],
        "collisions": s["collisions"],
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=45.0)
    ap.add_argument("--rates", type=float, nargs="+", default=[1.0, 2.0, 4.0, 8.0])
    ap.add_argument("--lockstep-rates", type=float, nargs="+", default=[4.0, 1000.0])
    args = ap.parse_args()
    reference = outcome_in_process(args.duration)
    print(f"ROS 2 over loopback DDS, rockyard seed 1, {args.duration:g} s missions")
    print(f"in-process outcome: {reference}")
    print(
        "| rate | lockstep | wall [s] | sensor -> command p50 / p99 [ms] | as in-process | goals |"
    )
    print("|---|---|---|---|---|---|")
    fastest, paths = None, {}
    runs = [(r, False) for r in args.rates] + [(r, True) for r in args.lockstep_rates]
    for rate, lockstep in runs:
        with tempfile.TemporaryDirectory() as tmp:
            s = ros2_mission.run(
                "rockyard", 1, args.duration, Path(tmp), rate=rate, lockstep=lockstep
            )
            if lockstep:
                paths[rate] = np.load(Path(tmp) / "robot" / "truth.npy")
        got = {
            "goals": [(g["kind"], g["outcome"]) for g in s["goals"]],
            "rocks": s["rocks_collected"],
            "collisions": s["collisions"],
        }
        same = got == reference
        if same and not lockstep:
            fastest = rate
        lat = s["sensor_to_command_ms"]
        cells = [
            f"{rate:g}",
            "yes" if lockstep else "no",
            f"{s['wall_clock_s']:.0f}",
            f"{lat['p50']:.1f} / {lat['p99']:.1f}",
            "yes" if same else "no",
            str(got["goals"]),
        ]
        print("| " + " | ".join(cells) + " |")
    print(f"fastest free-running rate with the in-process outcome: {fastest or 'none of these'}")
    if len(paths) > 1:
        a, *rest = paths.values()
        same = all(p.shape == a.shape and np.array_equal(p, a) for p in rest)
        print(
            f"lockstep at {', '.join(f'{r:g}x' for r in paths)}: the same true path bit for bit: "
            f"{'yes' if same else 'no'}"
        )


if __name__ == "__main__":
    main()
