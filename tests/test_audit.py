"""The mission audit against the true world: footprint clearance to rocks, contacts,
tip-overs, and which goals the true world lets the footprint reach."""

import math

import numpy as np
import pytest

from rascal_nav import audit


def flat_world(rocks=(), heightmap=None):
    h = np.zeros((100, 100)) if heightmap is None else heightmap
    columns = ["id", "x", "y", "z", "radius", "height", "points", "present"]
    # Centred 0.2 m up: taller than the clearance out to the full radius.
    rows = [[k, x, y, 0.2, r, height, 0, 1] for k, (x, y, r, height) in enumerate(rocks)]
    return {
        "rock_columns": columns,
        "rocks": np.array(rows, float).reshape(-1, len(columns)),
        "heightmap": h,
        "heightmap_origin": (0.0, 0.0),
        "heightmap_resolution": 0.1,
    }


PARAMS = {
    "rover.length_m": 0.9, "rover.width_m": 0.6, "rover.clearance_m": 0.15,
    "rover.tip_roll_rad": 0.6, "rover.tip_pitch_rad": 0.6,
}  # fmt: skip


def test_clearance_is_the_distance_from_the_rectangle_to_the_rock():
    world = flat_world([(5.0, 5.0, 0.3, 0.5), (8.0, 8.0, 0.4, 0.1)])  # the second is low
    poses = np.array([[3.0, 5.0, 0.0], [3.0, 5.0, math.pi / 2], [4.25, 5.0, 0.0], [4.4, 5.0, 0.0]])
    gap = audit.footprint_clearance(world, poses, 0.9, 0.6, 0.15)
    # Facing it: 5 - 3 - 0.45 - 0.3; side on: 5 - 3 - 0.3 - 0.3; touching; overlapping.
    assert gap == pytest.approx([1.25, 1.4, 0.0, 0.0])


def test_contacts_and_tip_overs_are_counted_once_per_episode():
    world = flat_world([(5.0, 5.0, 0.3, 0.5)])
    x = np.concatenate([np.linspace(2.0, 4.25, 10), np.full(5, 4.25), np.linspace(4.0, 2.0, 10)])
    t = np.arange(len(x)) * 0.1
    traj = np.column_stack([t, x, np.full_like(x, 5.0), np.zeros_like(x), x, np.full_like(x, 5.0),
                            np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)])  # fmt: skip
    traj[12:14, 8] = 0.7  # pitched past the limit for two samples
    checked = audit.audit(world, PARAMS, traj, [])
    assert checked["contacts"] == 1 and checked["tip_overs"] == 1
    assert checked["min_clearance_m"] == 0.0 and checked["max_tilt_deg"] == pytest.approx(
        40.1, abs=0.1
    )


def test_a_tip_over_between_ticks_is_counted_from_the_simulator():
    """The simulator checks the body's attitude at every physics step; a tilt past the
    limit shorter than a tick leaves no sample over it in the trajectory, and the
    simulator's own tip-over events count."""
    world = flat_world()
    x = np.linspace(2.0, 4.0, 20)
    traj = np.column_stack([np.arange(20) * 0.1, x, np.full_like(x, 5.0), *[np.zeros_like(x)] * 6])
    traj[10, 8] = 0.59  # the tick's sample just under the 0.6 rad limit
    assert audit.audit(world, PARAMS, traj, [])["tip_overs"] == 0
    assert audit.audit(world, PARAMS, traj, [], sim_tip_overs=1)["tip_overs"] == 1
    traj[12:14, 8] = 0.7  # and one the samples show: the same episode, counted once
    assert audit.audit(world, PARAMS, traj, [], sim_tip_overs=1)["tip_overs"] == 1


def test_a_goal_behind_a_cliff_is_unreachable_and_one_beside_it_reachable():
    h = np.zeros((100, 100))
    h[:, 50:] = 2.0  # a 2 m step across the whole world at x = 5 m
    world = flat_world(heightmap=h)
    reach = audit.Reachability(world)
    assert reach.reachable((2.0, 2.0), (3.0, 8.0), slack_m=1.0)
    assert not reach.reachable((2.0, 2.0), (8.0, 5.0), slack_m=1.0)
    # A goal on the cliff's edge is reachable with slack enough to stop short of it.
    assert reach.reachable((2.0, 2.0), (5.0, 5.0), slack_m=1.0)
    assert not reach.reachable((2.0, 2.0), (5.5, 5.0), slack_m=0.3)


def test_a_gap_between_rocks_narrower_than_the_rover_does_not_connect():
    # A row of touching rocks across y = 5, one missing: a 0.5 m gap, too narrow for 0.6 m.
    row = [(x, 5.0, 0.25, 0.5) for x in np.arange(0.25, 10.0, 0.5)]
    narrow = flat_world([r for r in row if abs(r[0] - 4.75) > 0.1])
    assert not audit.Reachability(narrow).reachable((5.0, 2.0), (5.0, 8.0), slack_m=0.5)
    wide = flat_world([r for r in row if abs(r[0] - 4.75) > 0.6])  # three missing: 1.5 m
    assert audit.Reachability(wide).reachable((5.0, 2.0), (5.0, 8.0), slack_m=0.5)


def test_ended_goals_are_judged_reachable_or_not_and_active_ones_left_out():
    world = flat_world()
    traj = np.zeros((3, 9))
    traj[:, 1:3] = 2.0
    goals = [
        {"x": 4.0, "y": 4.0, "slack_m": 1.0, "rover_true_xy": (2.0, 2.0), "outcome": "reached"},
        {"x": 20.0, "y": 4.0, "slack_m": 1.0, "rover_true_xy": (2.0, 2.0), "outcome": "abandoned"},
        {"x": 5.0, "y": 5.0, "slack_m": 1.0, "rover_true_xy": (2.0, 2.0), "outcome": "active"},
        {"x": 5.0, "y": 5.0, "slack_m": 1.0, "rover_true_xy": (2.0, 2.0), "outcome": "replaced"},
    ]
    checked = audit.audit(world, PARAMS, traj, goals)
    assert (checked["goals_ended"], checked["goals_reachable"], checked["goals_reached"]) == (
        2,
        1,
        1,
    )
