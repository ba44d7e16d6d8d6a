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
    args = ap.parse_args()
    reference = outcome_in_process(args.duration)
    print(f"ROS 2 over loopback DDS, rockyard seed 1, {args.duration:g} s missions")
    print(f"in-process outcome: {reference}")
    print("| rate | wall [s] | sensor -> command p50 / p99 [ms] | outcome as in-process | goals |")
    print("|---|---|---|---|---|")
    fastest = None
    for rate in args.rates:
        with tempfile.TemporaryDirectory() as tmp:
            s = ros2_mission.run("rockyard", 1, args.duration, Path(tmp), rate=rate)
        got = {
            "goals": [(g["kind"], g["outcome"]) for g in s["goals"]],
            "rocks": s["rocks_collected"],
            "collisions": s["collisions"],
        }
        same = got == reference
        if same:
            fastest = rate
        lat = s["sensor_to_command_ms"]
        print(f"| {rate:g} | {s['wall_clock_s']:.0f} | {lat['p50']:.1f} / {lat['p99']:.1f} | "
              f"{'yes' if same else 'no'} | {got['goals']} |")  # fmt: skip
    print(f"fastest rate with the in-process outcome: {fastest if fastest else 'none of these'}")


if __name__ == "__main__":
    main()
