"""Moves the rover makes on its map alone: backing up (the LIDAR sees nothing behind)
and turning in place (the corners sweep a circle, half of it out of sight). The map
moves against the rover as it drives, by the map frame following the filter and by
the odometry's drift, so a rock seen a while ago is not quite where the map holds it;
behind the rover there may be rocks the map never saw. These are the fault missions
that touched a rock in those moves in a build of this work: backing into one the map
held 0.15-0.3 m off (rockyard seed 6, LIDAR dropouts, at 362 s, and at the build
before), backing into one never seen (moon seed 5, the camera blind, at 516 s: the
rover's path no longer takes it there; no rule keeps it off unseen ground behind it),
turning in place into one the map held 0.3 m off (mars seed 6, GPS multipath, at
531 s). Each runs a little past that moment; spurious returns must not trap it."""

from __future__ import annotations

import pytest

from rascal_nav import mission
from rascal_nav.campaign.faults import fault_keys


@pytest.mark.parametrize(
    ("scenario", "seed", "fault", "until_s", "goals"),
    [
        ("rockyard", 6, "lidar-dropout", 380.0, 4),
        ("moon", 5, "camera-blind", 530.0, 4),
        ("mars", 6, "gps-multipath", 560.0, 4),
        # (Refusing unseen cells behind, it reached none: it could not back off.)
        ("rockyard", 5, "lidar-spurious", 200.0, 2),
    ],
)
def test_fault_missions_that_touched_a_rock_moving_blind_keep_clear(
    scenario, seed, fault, until_s, goals
):
    # The fault as the campaign injects it into a 10-minute mission.
    s = mission.run(scenario, seed, until_s, overrides=fault_keys(fault, 600.0)).summary
    assert s["collisions"] == 0 and s["tip_overs"] == 0, s["events"]
    reached = [g for g in s["goals"] if g["outcome"] == "reached"]
    assert len(reached) >= goals, [(g["kind"], g["outcome"], g.get("reason")) for g in s["goals"]]
