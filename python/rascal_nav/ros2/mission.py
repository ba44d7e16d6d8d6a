"""A whole mission across two processes over DDS, audited against the simulator's truth:
`rascal sim --serve ros2` (the robot) and `rascal drive --robot ros2 --use-sim-time`
(the navigator), on their own DDS domain, as `rascal ros2-mission` and
`make ros2-mission` run them.

The audit is the in-process mission's (rascal_nav.audit): the footprint at every true
pose against the true rocks, the true tilt, and each goal's reachability from where
the rover truly was when it got the goal.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from rascal_nav import audit, outputs
from rascal_nav.logs import read_world


def run(
    scenario: str,
    seed: int,
    duration_s: float,
    out: Path,
    *,
    rate: float = 4.0,
    domain_id: int | None = None,
    sets=(),
    quiet: bool = False,
    lockstep: bool = False,
) -> dict:
    """Starts both processes, waits for the simulator's end, stops the navigator, audits."""
    domain = domain_id if domain_id is not None else 100 + os.getpid() % 100
    sim_dir, drive_dir = out / "robot", out / "navigator"
    rascal = [sys.executable, "-m", "rascal_nav.cli"]
    common = ["--domain-id", str(domain), "--force"] + [a for s in sets for a in ("--set", s)]
    sim_cmd = rascal + [
        "sim",
        "--serve",
        "ros2",
        "--scenario",
        str(scenario),
        "--seed",
        str(seed),
        "--duration",
        str(duration_s),
        "--rate",
        str(rate),
        "--out",
        str(sim_dir),
        "--quiet",
        "--wait-for-navigator",
        *(["--lockstep"] if lockstep else []),
        *common,
    ]
    drive_cmd = rascal + [
        "drive",
        "--robot",
        "ros2",
        "--use-sim-time",
        "--robot-config",
        str(sim_dir / "robot.toml"),
        "--out",
        str(drive_dir),
        "--give-up-after",
        "5",
        *common,
    ]
    sim_dir.mkdir(parents=True, exist_ok=True)
    (sim_dir / "robot.toml").unlink(missing_ok=True)  # the navigator waits for this run's
    logs = {"robot": open(out / "robot.log", "w"), "navigator": open(out / "navigator.log", "w")}  # noqa: SIM115
    t0 = time.monotonic()
    sim = subprocess.Popen(sim_cmd, stdout=logs["robot"], stderr=subprocess.STDOUT)
    try:
        # The navigator reads the robot.toml the simulator writes before it publishes.
        while not (sim_dir / "robot.toml").exists():
            if sim.poll() is not None:
                raise RuntimeError(
                    f"the simulator ended ({sim.returncode}); see {out / 'robot.log'}"
                )
            time.sleep(0.05)
        drive = subprocess.Popen(drive_cmd, stdout=logs["navigator"], stderr=subprocess.STDOUT)
        try:
            sim_code = sim.wait(timeout=duration_s / rate * 4 + 120)
            if sim_code != 0:
                drive.terminate()
            try:
                # It gives up 5 s after the robot falls silent, and says so.
                drive_code = drive.wait(timeout=60)
            except subprocess.TimeoutExpired:
                drive_code = "still running after the robot ended"
        finally:
            for p in (drive, sim):
                if p.poll() is None:
                    p.terminate()
                    p.wait(timeout=30)
    finally:
        for f in logs.values():
            f.close()
    wall = time.monotonic() - t0
    if sim_code != 0 or drive_code not in (0,):
        raise RuntimeError(
            f"robot exited {sim_code}, navigator {drive_code}; see {out}/robot.log, "
            f"{out}/navigator.log"
        )
    return audit_pair(sim_dir, drive_dir, out, wall_s=wall)


def audit_pair(sim_dir: Path, drive_dir: Path, out: Path, *, wall_s: float | None = None) -> dict:
    """The navigator's goals (drive_dir/summary.json) and the simulator's truth
    (sim_dir/truth.npy, the world in sim_dir/log.mcap) checked together."""
    from rascal_nav import mission

    robot = json.loads((sim_dir / "summary.json").read_text())
    nav = json.loads((drive_dir / "summary.json").read_text())
    truth = np.load(sim_dir / "truth.npy")  # t, x, y, yaw, roll, pitch
    world = read_world(sim_dir / "log.mcap")
    config = mission.mission_config(robot["scenario"], _sets(sim_dir))
    origin = float(nav["clock_origin_s"])
    goals = []
    for g in nav["goals"]:
        k = min(np.searchsorted(truth[:, 0], origin + g["t_given"]), len(truth) - 1)
        goals.append({**g, "rover_true_xy": (float(truth[k, 1]), float(truth[k, 2]))})
    trajectory = np.zeros((len(truth), 12))
    trajectory[:, [0, 1, 2, 3, 7, 8]] = truth
    checked = audit.audit(
        world, config.values, trajectory, goals, sim_tip_overs=robot.get("tip_overs", 0)
    )
    result = {
        "lockstep": robot["lockstep"],
        "scenario": robot["scenario"],
        "seed": robot["seed"],
        "rate": robot["rate"],
        "mission_clock_s": robot["mission_clock_s"],
        "wall_clock_s": wall_s,
        "collisions": robot["collisions"],
        "tip_overs": robot["tip_overs"],
        "distance_driven_m": robot["distance_driven_m"],
        "rocks_collected": sum(1 for c in robot["collected"] if c["collected"]),
        "watchdog_stops": robot["watchdog_stops"],
        "navigator_ticks": nav["ticks"],
        "sensor_to_command_ms": robot["sensor_to_command_ms"],
        "tick_latency_ms": nav["tick_latency_ms"],
        "rejected_messages": nav["rejected_messages"],
        "goals": [{k: g.get(k) for k in ("id", "kind", "outcome", "x", "y")} for g in goals],
        "audit": checked,
    }
    outputs.write_json(out / "summary.json", result)
    return result


def _sets(sim_dir: Path) -> dict:
    from rascal_nav.ros2 import robot_config

    return dict(robot_config.load(sim_dir / "robot.toml").set)
