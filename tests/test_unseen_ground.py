"""Ground the rover has never seen: it does not drive there (mission.unknown_is_obstacle).

The tilting LIDAR cannot see the ground just in front of the rover, nor past a crest or a
ledge from above it. Each sweep assumes the blind strip in front only where the nearest
ground beyond it is level with the rover's (rascal_mapping's bridge_blind_zone), the
footprint's own cells count as seen once covered, and the controller keeps its
trajectories off every other cell no sweep has seen. These are the missions that tipped
the rover over before (a moon crest at seed 5; a mars ramp's edge in the blind zone
under GPS dropouts at seed 6), and the first drive after a sweep that left its front
unseen.
"""

from __future__ import annotations

import pytest

from rascal_nav import mission
from rascal_nav.campaign.faults import fault_keys


@pytest.mark.parametrize(
    ("scenario", "seed", "fault"), [("moon", 5, "none"), ("mars", 6, "gps-dropout")]
)
def test_missions_that_drove_onto_unseen_ground_now_keep_upright(scenario, seed, fault):
    overrides = fault_keys(fault, 600.0) if fault != "none" else {}
    r = mission.run(scenario, seed, 600.0, overrides=overrides)
    s = r.summary
    assert s["tip_overs"] == 0 and s["collisions"] == 0, s["events"]
    reached = [g for g in s["goals"] if g["outcome"] == "reached"]
    assert len(reached) >= 5, [(g["kind"], g["outcome"], g.get("reason")) for g in s["goals"]]


def test_the_rover_starts_although_its_first_sweep_leaves_its_front_unseen():
    # Before its first sweep the map is empty, and the first leaves a strip in front
    # unseen: the footprint's cells and the assumed strip let it start, and it is under
    # way within seconds of the sweep.
    r = mission.run("rockyard", 1, 30.0)
    first_follow = next(t for t in r.transitions if t["to"] == "Follow")
    drove = [t for t in r.transitions if t["from"] == "Follow"]
    # (It drove on: to the goal, or 2 m to its next scan without mapping on the move.)
    assert drove and drove[0]["reason"].startswith(("travelled", "goal")), drove[:1]
    assert r.summary["distance_driven_m"] > 2.0
    assert first_follow["t"] < 10.0
