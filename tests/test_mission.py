"""The mission end to end (rascal run), and the bindings of the state machine and the
controller."""

import json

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
    # Reported, not yet held at zero (see the closing note of issue 6): moves whose
    # footprint, at the estimated pose, newly covers a cell the map holds lethal.
    assert "moves_into_own_lethal_cells" in summary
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

    with (tmp_path / "log.mcap").open("rb") as f:
        reader = make_reader(f)
        topics = {c.topic for c in reader.get_summary().channels.values()}
    expected = {"/imu", "/wheels", "/gps", "/lidar/scan", "/lidar/tilt", "/camera/image"}
    expected |= {"/ground_truth/pose", "/estimate/pose", "/map/costmap", "/plan/path"}
    expected |= {"/mission/state", "/mission/goal", "/cmd_vel"}
    assert expected <= topics, expected - topics


def test_the_state_machine_binding_rejects_impossible_events():
    m = _core.MissionMachine()
    assert m.state == "Initial"
    with pytest.raises(errors.MissionTransitionError, match="not possible in Initial"):
        m.handle({"kind": "faced"})
    assert m.handle({"kind": "pose_ready"}) == [{"kind": "stop"}]
    actions = m.handle({"kind": "goal", "id": 1, "x": 2.0, "y": 0.0, "source": "operator"})
    assert actions == [{"kind": "face_goal", "x": 2.0, "y": 0.0}] and m.state == "Scan/facing"
    assert [t["to"] for t in m.log] == ["Wait", "Scan/facing"]
    with pytest.raises(ValueError, match="unknown event kind"):
        m.handle({"kind": "dance"})


def test_the_controller_binding_drives_and_stops_at_a_wall():
    cells = np.zeros((100, 100), np.uint8)
    cm = Costmap(cells, resolution=0.1, origin=(-5.0, -5.0))
    c = _core.Controller()
    path = np.column_stack([np.linspace(0, 4, 41), np.zeros(41)])
    out = c.compute((0.0, 0.0, 0.0), (0.3, 0.0), path, (4.0, 0.0, None), cm)
    assert out["kind"] == "drive" and out["v"] > 0.2 and out["trajectory"].shape[1] == 3
    cells[:, 55:57] = 254
    out = c.compute((4.75, 0.0, 0.0), (0.3, 0.0), path + [1.0, 0], (6.0, 0.0, None), cm)
    assert out["kind"] == "blocked" and "no valid trajectory" in out["reason"]
    with pytest.raises(errors.InvalidConfig, match="horizon_s"):
        _core.Controller({"horizon_s": -1.0})
