"""The mission end to end (rascal run), and the bindings of the state machine and the
controller."""

import json
import math

import numpy as np
import pytest
from conftest import rascal

from rascal_nav import _core, errors
from rascal_nav.planning import Costmap


def test_rascal_run_hunts_rocks_without_collisions_and_records_everything(tmp_path):
    r = rascal(
        "run", "--duration", "150", "--seed", "1", "--out", tmp_path, "--quiet",
        "--goal", "60,-3,2",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    print("\n", {k: summary[k] for k in ("rocks_collected", "points", "distance_driven_m")})
    assert summary["collisions"] == 0 and summary["tip_overs"] == 0
    # The same from the true trajectory against the true world.
    audit = summary["audit"]
    assert audit["contacts"] == 0 and audit["tip_overs"] == 0 and audit["min_clearance_m"] > 0.003
    # The rover's true motion, from where it thought it was, never onto a cell its own
    # map held lethal then.
    assert summary["moves_into_own_lethal_cells"] == 0
    assert audit["goals_reachable"] >= 2 and audit["goals_reached"] >= audit["goals_reachable"] - 1
    assert summary["distance_driven_m"] > 10 and summary["rocks_seen"] >= 1
    assert summary["localization_error_m"]["rmse"] < 1.0
    states = {t["to"].split("/")[0] for t in summary["transitions"]}
    assert {"Wait", "Scan", "Follow"} <= states
    assert summary["transitions"][0]["from"] == "Initial"
    # The operator's goal at 60 s pre-empts whatever the rover was doing.
    operator = [t for t in summary["transitions"] if t["reason"].startswith("operator goal")]
    assert operator and 60.0 <= operator[0]["t"] < 61.0
    for name in ("map.png", "states.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    frames, odom_parents = {}, set()
    with (tmp_path / "log.mcap").open("rb") as f:
        reader = make_reader(f)
        topics = {c.topic for c in reader.get_summary().channels.values()}
        decode = DecoderFactory()
        wanted = ("/map/costmap", "/plan/path", "/tf")
        for schema, channel, message in reader.iter_messages(topics=wanted):
            m = decode.decoder_for(channel.message_encoding, schema)(message.data)
            if channel.topic == "/tf":
                odom_parents |= {
                    x.parent_frame_id for x in m.transforms if x.child_frame_id == "odom"
                }
            else:
                frames.setdefault(channel.topic, set()).add(m.frame_id)
    # The mission's map and plans are in its own frame, placed in the world on /tf.
    assert frames == {"/map/costmap": {"odom"}, "/plan/path": {"odom"}} and odom_parents == {"map"}
    expected = {"/imu", "/wheels", "/gps", "/lidar/scan", "/lidar/tilt", "/camera/image"}
    expected |= {"/ground_truth/pose", "/estimate/pose", "/map/costmap", "/plan/path"}
    expected |= {"/mission/state", "/mission/goal", "/cmd_vel"}
    assert expected <= topics, expected - topics


def test_the_state_machine_binding_rejects_impossible_events():
    m = _core.MissionMachine()
    assert m.state == "Initial"
    with pytest.raises(errors.MissionTransitionError, match="not possible in Initial"):
        m.handle(_core.Event.Faced())
    assert m.handle(_core.Event.PoseReady()) == [_core.Action.Stop()]
    actions = m.handle(_core.Event.Goal(1, 2.0, 0.0, "operator"))
    assert actions == [_core.Action.FaceGoal(2.0, 0.0)] and m.state == "Scan/facing"
    assert isinstance(actions[0], _core.Action.FaceGoal) and actions[0].x == 2.0
    assert (m.goal.id, m.goal.x, m.goal.source) == (1, 2.0, "operator")
    assert [t["to"] for t in m.log] == ["Wait", "Scan/facing"]
    with pytest.raises(ValueError, match="goal source"):
        m.handle(_core.Event.Goal(2, 0.0, 0.0, "dance"))
    with pytest.raises(TypeError):
        m.handle({"kind": "faced"})  # events are typed, not dicts


def test_the_controller_binding_drives_and_stops_at_a_wall():
    cells = np.zeros((100, 100), np.uint8)
    cm = Costmap(cells, resolution=0.1, origin=(-5.0, -5.0))
    c = _core.Controller()
    path = np.column_stack([np.linspace(0, 4, 41), np.zeros(41)])
    pose = _core.Pose2(0.0, 0.0, 0.0)
    out = c.compute(pose, (0.3, 0.0), path, (4.0, 0.0, None), cm)
    assert isinstance(out, _core.Decision.Drive) and out.v > 0.2 and out.valid > 0
    cells[:, 55:57] = 254
    out = c.compute(_core.Pose2(4.75, 0.0, 0.0), (0.3, 0.0), path + [1.0, 0], (6.0, 0.0, None), cm)
    assert isinstance(out, _core.Decision.Blocked) and "no valid trajectory" in out.reason
    with pytest.raises(errors.InvalidConfig, match="horizon_s"):
        _core.Controller({"horizon_s": -1.0})
    # Inputs it cannot use are its own error, not a ValueError.
    with pytest.raises(errors.ControlError, match="not finite"):
        c.compute(_core.Pose2(math.nan, 0.0, 0.0), (0.0, 0.0), path, (4.0, 0.0, None), cm)
    with pytest.raises(errors.ControlError, match="empty"):
        c.compute(pose, (0.0, 0.0), np.zeros((0, 2)), (4.0, 0.0, None), cm)


def test_timed_operator_goals_come_from_the_scenario_file(tmp_path):
    from rascal_nav import mission, sim

    scenario = tmp_path / "yard.toml"
    base = (sim.SCENARIO_DIR / "moon.toml").read_text()
    scenario.write_text(base + "\n[[operator_goals]]\nt_s = 20.0\nx_m = 4.0\ny_m = -3.0\n")
    assert sim.operator_goals(scenario) == [(20.0, 4.0, -3.0)]
    r = mission.run(scenario, 3, 30.0)
    operator = [g for g in r.summary["goals"] if g["source"] == "operator"]
    assert len(operator) == 1 and operator[0]["t_given"] == pytest.approx(20.0, abs=0.05)
    assert any(t["reason"].startswith("operator goal") for t in r.transitions)


@pytest.mark.parametrize(
    "table, message",
    [
        (
            "[[operator_goals]]\nt_s = 1.0\nx_m = 2.0\n",
            r"operator_goals\[0\]\.y_m: expected a finite number",
        ),
        ("[[operator_goals]]\nt_s = 1.0\nx_m = 2.0\ny_m = 1\nz_m = 3\n", "unknown key 'z_m'"),
        (
            "[[operator_goals]]\nt_s = -1.0\nx_m = 2.0\ny_m = 1\n",
            "t_s: the mission clock starts at 0",
        ),
        ("operator_goals = 3\n", "must be an array of tables"),
    ],
)
def test_a_bad_operator_goal_names_the_entry_and_key(tmp_path, table, message):
    from rascal_nav import sim

    scenario = tmp_path / "bad.toml"
    scenario.write_text(table)
    with pytest.raises(errors.InvalidConfig, match=message):
        sim.operator_goals(scenario)
    r = rascal("run", "--scenario", scenario, "--duration", "1", "--out", tmp_path / "r", "--quiet")
    assert r.returncode != 0 and "Traceback" not in r.stderr and "operator_goals" in r.stderr


def test_realtime_paces_the_mission_to_the_wall_clock(tmp_path):
    import time

    t0 = time.perf_counter()
    r = rascal(
        "run", "--scenario", "moon", "--duration", "3", "--realtime", "--out", tmp_path, "--quiet"
    )
    assert r.returncode == 0, r.stderr
    # A lower bound only (the mission may not run faster than the clock it keeps).
    assert time.perf_counter() - t0 >= 3.0
    latency = json.loads((tmp_path / "summary.json").read_text())["latency_ms"]
    assert 0 < latency["p50"] <= latency["p99"] <= latency["max"]
    assert isinstance(latency["missed_deadlines"], int)


def test_rascal_evaluate_audits_each_mission_and_writes_the_table(tmp_path):
    r = rascal(
        "evaluate", "--scenarios", "moon", "--seeds", "2", "--duration", "40", "--jobs", "2",
        "--out", tmp_path, "--quiet",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    results = json.loads((tmp_path / "results.json").read_text())
    assert [(x["scenario"], x["seed"]) for x in results] == [("moon", 1), ("moon", 2)]
    for x in results:
        assert {"contacts", "tip_overs", "goals_reachable", "goals_reached"} <= set(x["audit"])
        assert x["audit"]["contacts"] == x["collisions"] == 0
    table = (tmp_path / "table.md").read_text().splitlines()
    assert table[0].startswith("| scenario |") and table[2].startswith("| moon | 2 | 0 / 0 |")


def test_the_map_anchor_follows_the_filter_by_bounded_steps_about_the_rover():
    import math

    from rascal_nav.navigator import MapAnchor, _carried

    odom = (3.0, -2.0, 0.7)
    anchor = MapAnchor.between((10.0, 5.0, -0.4), odom)
    assert anchor.pose(odom) == pytest.approx((10.0, 5.0, -0.4))
    # The filter 1 m east and 0.1 rad round: the map pose moves 0.05 m and 0.01 rad
    # towards it, turning about the rover (not about the odometry's origin, 3.6 m away).
    moved = anchor.towards((11.0, 5.0, -0.3), odom, 0.05, 0.01)
    assert moved.pose(odom) == pytest.approx((10.05, 5.0, -0.39))
    near = anchor.towards((10.01, 5.0, -0.395), odom, 0.05, 0.01)
    assert near.pose(odom) == pytest.approx((10.01, 5.0, -0.395))
    # Driving on, the map pose moves with the odometry only.
    ahead = (odom[0] + 2 * math.cos(odom[2]), odom[1] + 2 * math.sin(odom[2]), odom[2])
    x, y, h = anchor.pose(ahead)
    assert math.hypot(x - 10.0, y - 5.0) == pytest.approx(2.0) and h == pytest.approx(-0.4)
    # A point 2 m ahead of the rover in one frame is 2 m ahead of it in the other.
    here_map, here_world = (0.0, 1.0, 2.0, math.pi / 2), (0.0, -4.0, 0.5, 0.0)
    assert _carried((1.0, 4.0), here_map, here_world) == pytest.approx((-2.0, 0.5))
    assert _carried((-2.0, 0.5), here_world, here_map) == pytest.approx((1.0, 4.0))


def test_every_frame_in_a_mission_log_resolves_on_tf(tmp_path):
    """REP-105 from belief, truth apart: map -> odom -> base_link from the navigator,
    the truth as truth/base_link, the sensors' mounts on /tf_static, the laser through
    its tilt joint; every frame_id a message names reaches map through /tf and
    /tf_static."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    r = rascal("run", "--duration", 20, "--out", tmp_path / "run", "--quiet")
    assert r.returncode == 0, r.stderr
    parents, used = {}, {}
    with open(tmp_path / "run" / "log.mcap", "rb") as f:
        reader = make_reader(f)
        decode = {}
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding != "protobuf":
                continue
            if channel.id not in decode:
                decode[channel.id] = DecoderFactory().decoder_for("protobuf", schema)
            decoded = decode[channel.id](message.data)
            for tr in getattr(decoded, "transforms", []):
                parents[tr.child_frame_id] = tr.parent_frame_id
            frames = [getattr(decoded, "frame_id", "")]
            frames += [e.frame_id for e in getattr(decoded, "entities", [])]
            for frame in frames:
                if frame:
                    used.setdefault(frame, channel.topic)

    def root(frame):
        seen = set()
        while frame in parents and frame not in seen:
            seen.add(frame)
            frame = parents[frame]
        return frame

    assert parents["base_link"] == "odom" and parents["odom"] == "map"
    assert parents["truth/base_link"] == "map" and parents["lidar_link"] == "lidar_tilt_link"
    for child in ("imu_link", "gps_link", "lidar_tilt_link", "camera"):
        assert parents[child] == "base_link"
    assert {"camera_optical", "lidar_link", "odom", "base_link", "map"} <= set(used)
    unresolved = {f: topic for f, topic in used.items() if root(f) != "map"}
    assert unresolved == {}
