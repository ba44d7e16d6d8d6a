"""Where the arm's rock stood against its track when the arm reached for it (issue 17):
at each collect request a mission's robot answers, the nearest present rock of the
request's colour in the rover's true frame beside the rock's track in the rover's own
(map) frame; "along" is how much farther ahead the rock stood than its track (+: the
track stands short), "across" how much farther left. Only rocks within 2.5 m of the
rover (farther ones are false tracks, not misplaced ones).

    .venv/bin/python benches/arm_misses.py [--scenario moon] [--seeds 1 2 3 4 5]
        [--duration 600]
"""

from __future__ import annotations

import argparse
import math
import statistics

from held import navigator_and_robot

from rascal_nav import mission, robot
from rascal_nav.rotations import Rigid2

NEAR_M = 2.5


def reaches(scenario: str, seeds, duration_s: float) -> list[dict]:
    """One row per collect request with a rock of its colour within NEAR_M."""
    rows = []
    collect = robot.SimRobot.collect

    def watched(self, request):
        nav, world, truth = held["nav"], self.sim.world(), self.truth()
        track = nav.tracker.tracks[request.track_id]
        names = list(world["rock_columns"])
        ix, iy, ip = (names.index(k) for k in ("x", "y", "present"))
        rocks = [
            (math.dist((r[ix], r[iy]), (truth["x"], truth["y"])), r[ix], r[iy])
            for r, colour in zip(world["rocks"], world["rock_colours"], strict=True)
            if colour == request.colour and r[ip] > 0.5
        ]
        est = nav.est
        seen = Rigid2(*est[1:4]).local(track.x, track.y)
        result = collect(self, request)
        if rocks and min(rocks)[0] <= NEAR_M:
            _, rx, ry = min(rocks)
            true = Rigid2(truth["x"], truth["y"], truth["yaw"]).local(rx, ry)
            rows.append(
                {
                    "seed": held["seed"], "t": nav.t, "collected": result.collected,
                    "track": seen, "along": true[0] - seen[0], "across": true[1] - seen[1],
                    "second_try": request.track_id in nav.nudged,
                }
            )  # fmt: skip
        return result

    robot.SimRobot.collect = watched
    try:
        for seed in seeds:
            with navigator_and_robot() as held:
                held["seed"] = seed
                mission.run(scenario, seed, duration_s)
    finally:
        robot.SimRobot.collect = collect
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="moon")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--duration", type=float, default=600.0)
    args = ap.parse_args()
    rows = reaches(args.scenario, args.seeds, args.duration)
    if not rows:
        print("no collect request with its rock within", NEAR_M, "m")
        return
    along = [r["along"] for r in rows]
    print(
        f"{args.scenario}, seeds {args.seeds}: {len(rows)} reaches, "
        f"{sum(not r['collected'] for r in rows)} missed; the rock beyond its track by a "
        f"median of {statistics.median(along):.2f} m (mean {statistics.mean(along):.2f})"
    )
    print("| seed | t s | try | collected | track ahead, left [m] | rock beyond, left of it [m] |")
    print("|---|---|---|---|---|---|")
    for r in sorted(rows, key=lambda r: (r["seed"], r["t"])):
        if r["collected"] and abs(r["along"]) < 0.25 and abs(r["across"]) < 0.25:
            continue  # (the ordinary reach: only the far and the missed are listed)
        print(
            f"| {r['seed']} | {r['t']:.0f} | {2 if r['second_try'] else 1} | {r['collected']} | "
            f"{r['track'][0]:.2f}, {r['track'][1]:.2f} | {r['along']:.2f}, {r['across']:.2f} |"
        )


if __name__ == "__main__":
    main()
