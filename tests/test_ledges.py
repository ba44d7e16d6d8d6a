"""A ledge seen from its top and from its foot by different sweeps (ground to each of
them, lethal in the fused heights), in the missions that met one: mars seed 6 has a
ramp whose top ends in a 0.6 m drop. Under the IMU bias jump the rover drove off that
edge and tipped over at 464 s (as under a degraded fix at 478 s and LIDAR dropouts at
598 s, all in `make faults` at c9322eb). With the ledge mapped, the rover without a
fault drove up onto the ramp's top and stood trapped from 296 s to the end, the ledge
ahead, a wall behind its straight back and no room to turn: its recovery now backs out
along its trail."""

from __future__ import annotations

import math

from rascal_nav import mission
from rascal_nav.campaign.faults import fault_keys


def test_the_rover_does_not_drive_off_the_ramps_edge():
    result = mission.run("mars", 6, 480.0, overrides=fault_keys("imu-bias-jump", 600.0))
    s = result.summary
    assert s["tip_overs"] == 0 and s["collisions"] == 0, s["events"]


def test_on_the_ramps_top_the_rover_backs_out_and_goes_on():
    result = mission.run("mars", 6, 420.0)
    traj = result.trajectory
    later = traj[traj[:, 0] >= 300.0]
    driven = sum(math.dist(a, b) for a, b in zip(later[:-1, 1:3], later[1:, 1:3], strict=True))
    assert driven > 5.0, f"{driven:.1f} m driven from 300 s"
    assert result.summary["tip_overs"] == 0 and result.summary["collisions"] == 0
