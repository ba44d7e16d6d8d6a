"""The ground station's link, driven by a scripted Foxglove client as an operator would:
every channel decodes, a goal is driven to, takeover and teleop drive, the dead-man
stops the rover, the e-stop latches until resume, a client lost in teleop stops it,
and every bad input gets an error while the mission carries on."""

from __future__ import annotations

import math
import signal
import socket
import subprocess
import sys
import time

import pytest

pytest.importorskip("websockets")

from foxglove_client import FoxgloveClient, pose_stamped, twist  # noqa: E402

RATE = 2.0  # mission seconds per wall second


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return port if port < 65000 else _free_port()


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    out = tmp_path_factory.mktemp("live")
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "rascal_nav.cli", "run", "--live", f"127.0.0.1:{port}",
         "--rate", str(RATE), "--duration", "400", "--out", str(out / "run"), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    client = FoxgloveClient(f"ws://127.0.0.1:{port}")
    client.wait_for(lambda: "/station/rover" in client.topics(), 30, "the station's channels")
    client.subscribe()
    client.wait_for(lambda: (client.latest("/station/rover") or {}).get("state") not in
                    (None, "Initial"), 60, "the calibration")  # fmt: skip
    yield {"client": client, "port": port, "proc": proc, "out": out}
    client.close()
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)


def rover(c):
    return c.latest("/station/rover")


def true_xy(c):
    pose = c.latest("/ground_truth/pose").pose.position
    return pose.x, pose.y


def test_every_channel_streams_and_decodes(live):
    c = live["client"]
    # Every topic the recording holds is advertised, and each delivers within a few s.
    for topic in ("/imu", "/wheels", "/gps", "/lidar/scan", "/camera/image", "/tf",
                  "/estimate/pose", "/map/costmap", "/plan/path", "/mission/state",
                  "/cmd_vel", "/ground_truth/pose"):  # fmt: skip
        assert topic in c.topics()

    def missing():
        return sorted(t for t in c.topics() if t != "/sim/events" and not c.messages.get(t))

    try:
        c.wait_for(lambda: not missing(), 30, "a message on every channel")
    except TimeoutError:
        raise AssertionError(f"nothing on {missing()} in 30 s") from None
    assert c.undecodable == {}
    grid = c.latest("/map/costmap")
    assert grid.column_count > 100 and len(grid.data) % grid.row_stride == 0


def test_a_late_client_gets_the_map_plan_and_state_at_once(live):
    late = FoxgloveClient(f"ws://127.0.0.1:{live['port']}")
    try:
        late.wait_for(lambda: "/map/costmap" in late.topics(), 10, "channels")
        late.subscribe(["/map/costmap", "/plan/path", "/mission/state", "/station/map"])
        late.wait_for(lambda: all(late.messages.get(t) for t in
                                  ("/map/costmap", "/mission/state", "/station/map")), 2.0,
                      "the latest map and state within 2 s")  # fmt: skip
    finally:
        late.close()


def test_an_operator_goal_is_driven_to(live):
    c = live["client"]
    goal = c.advertise("/goal_pose", "geometry_msgs/PoseStamped")  # the ROS 1 spelling
    time.sleep(0.3)
    x0, y0 = true_xy(c)
    target = (x0 + 3.0, y0 - 2.0)
    message = pose_stamped(*target, frame="map", ros2=False)
    c.publish(goal, message)
    c.wait_for(lambda: (rover(c)["goal"] or {}).get("source") == "operator", 5, "the goal taken")
    c.wait_for(lambda: math.dist(true_xy(c), target) < 1.5, 90, "the rover at the goal")


def test_takeover_drives_and_the_dead_man_stops_it(live):
    c = live["client"]
    assert c.call("takeover") is not None
    teleop = c.advertise("/cmd_vel/teleop", "geometry_msgs/msg/Twist")
    time.sleep(0.3)
    start = true_xy(c)
    for _ in range(40):  # 2 s of wall clock at 20 Hz
        c.publish(teleop, twist(0.3, 0.0))
        time.sleep(0.05)
    assert rover(c)["mode"] == "teleop" and rover(c)["v"] == pytest.approx(0.3)
    assert math.dist(true_xy(c), start) > 0.3
    stopped_sending = time.time()
    c.wait_for(lambda: c.messages["/station/rover"][-1][1]["v"] == 0.0, 0.6 + 0.2,
               "a zero command within 0.6 s")  # fmt: skip
    zero_at = next(
        t for t, m in c.messages["/station/rover"] if t > stopped_sending and m["v"] == 0
    )
    assert zero_at - stopped_sending < 0.6 + 0.1
    time.sleep(1.0 / RATE + 0.5)  # braking from 0.3 m/s at 0.5 m/s^2, in wall seconds
    here = true_xy(c)
    time.sleep(0.5)
    assert math.dist(true_xy(c), here) < 0.01, "at rest once braked"
    c.call("release")
    c.wait_for(lambda: rover(c)["mode"] == "auto", 5, "autonomy again")


def test_stop_latches_until_resume(live):
    c = live["client"]
    c.call("stop")
    c.wait_for(lambda: rover(c)["mode"] == "stopped", 5, "the e-stop")
    here = true_xy(c)
    teleop = c.advertise("/cmd_vel/teleop", "geometry_msgs/msg/Twist")
    goal = c.advertise("/goal_pose", "geometry_msgs/msg/PoseStamped")
    time.sleep(0.3)
    c.call("takeover")
    c.publish(goal, pose_stamped(here[0] - 4, here[1]))
    for _ in range(40):
        c.publish(teleop, twist(0.4, 0.2))
        time.sleep(0.05)
    assert rover(c)["mode"] == "stopped" and rover(c)["v"] == 0.0
    assert math.dist(true_xy(c), here) < 0.2  # braking only
    c.call("resume")
    c.wait_for(lambda: rover(c)["mode"] == "auto", 5, "resumed")
    c.wait_for(lambda: math.dist(true_xy(c), here) > 0.3, 60, "moving again (the goal)")


def test_a_client_lost_in_teleop_stops_the_rover(live):
    operator = FoxgloveClient(f"ws://127.0.0.1:{live['port']}")
    watcher = live["client"]
    try:
        operator.wait_for(lambda: operator.services, 10, "services")
        operator.call("takeover")
        teleop = operator.advertise("/cmd_vel/teleop", "geometry_msgs/msg/Twist")
        time.sleep(0.3)
        for _ in range(20):
            operator.publish(teleop, twist(0.3, 0.0))
            time.sleep(0.05)
        assert rover(watcher)["mode"] == "teleop"
    finally:
        operator.close()
    # The watcher is a client too: the link counts the operator's channels gone.
    watcher.wait_for(lambda: rover(watcher)["v"] == 0.0, 1.0, "stopped")
    watcher.wait_for(lambda: rover(watcher)["mode"] == "auto", 5, "out of teleop")


def test_bad_input_gets_an_error_and_changes_nothing(live):
    c = live["client"]
    before = len(c.status)
    t0 = rover(c)["t"]
    goal = c.advertise("/goal_pose", "geometry_msgs/msg/PoseStamped")
    teleop = c.advertise("/cmd_vel/teleop", "geometry_msgs/msg/Twist")
    unknown = c.advertise("/launch_missiles", "std_msgs/msg/Empty")
    c.advertise("/cmd_vel/teleop", "geometry_msgs/msg/Pose")  # a wrong schema
    time.sleep(0.3)
    goal_before = rover(c)["goal"]
    c.publish(goal, b"{not json")
    c.publish(goal, pose_stamped(1e6, 0.0))  # outside the map
    c.publish(goal, pose_stamped(float("nan"), 0.0))
    c.publish(goal, {"header": {"frame_id": "moon"}, "pose": {"position": {"x": 1, "y": 1}}})
    c.publish(unknown, {})
    c.publish(123456, {})  # a channel never advertised
    for _ in range(400):  # a flood
        c.publish(teleop, twist(0.0, 0.0))
    c.wait_for(lambda: len(c.status) - before >= 7, 5, "an error for each")
    text = " | ".join(s["message"] for s in c.status[before:])
    for why in ("bad message", "outside the map", "not finite", "frame 'moon'",
                "unknown channel", "bad schema", "flood"):  # fmt: skip
        assert why in text, text
    time.sleep(1.0)
    assert rover(c)["goal"] == goal_before
    assert rover(c)["t"] > t0 + 1.0, "the mission carries on"
    assert live["proc"].poll() is None


def test_the_speed_limit_is_a_live_parameter(live):
    c = live["client"]
    before = len(c.status)
    c.set_parameter("max_speed_mps", 99.0)  # beyond the rover's own: refused
    c.set_parameter("max_speed_mps", 0.2)
    c.wait_for(lambda: c.parameters and c.parameters[-1][0]["value"] == 0.2, 5, "the new value")
    assert any("max_speed_mps" in s["message"] for s in c.status[before:])
    c.call("release")  # (in case a test left it taken over)
    goal = c.advertise("/goal_pose", "geometry_msgs/msg/PoseStamped")
    time.sleep(0.3)
    x, y = true_xy(c)
    c.publish(goal, pose_stamped(x - 4.0, y + 1.0))
    c.wait_for(lambda: rover(c)["v"] > 0.05, 60, "driving")
    start = len(c.messages["/station/rover"])
    time.sleep(3.0)
    speeds = [m["v"] for _, m in c.messages["/station/rover"][start:]]
    assert max(speeds) <= 0.2 + 1e-9 and max(speeds) > 0.05
    c.set_parameter("max_speed_mps", 0.5)


def test_a_remote_address_needs_allow_remote(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "rascal_nav.cli", "run", "--live", "0.0.0.0:18999", "--duration",
         "1", "--out", str(tmp_path / "r"), "--quiet"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode != 0 and "--allow-remote" in r.stderr and "Traceback" not in r.stderr


def test_a_guard_veto_of_teleop_is_said_to_the_client():
    from types import SimpleNamespace

    from rascal_nav.station import OperatorLink

    port = _free_port()
    link = OperatorLink("127.0.0.1", port)
    client = FoxgloveClient(f"ws://127.0.0.1:{port}")
    try:
        client.wait_for(lambda: client.services, 10, "services")
        link.report(
            SimpleNamespace(mode="teleop", guard="the guard: the command enters a lethal cell")
        )
        client.wait_for(lambda: any("teleop refused" in s["message"] for s in client.status), 5,
                        "the veto's status")  # fmt: skip
        assert "lethal" in client.status[-1]["message"]
    finally:
        client.close()
        link.close()
