"""The operator's link: foxglove-sdk's WebSocket server, its inputs, the station's view
(see the package's docstring)."""

from __future__ import annotations

import base64
import collections
import functools
import http.server
import io
import ipaddress
import json
import math
import socket
import sys
import threading
import time
from pathlib import Path

import numpy as np

from rascal_nav.navigator import Cancel, Goal, Release, Resume, Stop, Takeover, Teleop

GOAL_TOPIC, TELEOP_TOPIC = "/goal_pose", "/cmd_vel/teleop"
#: The schema names a client may publish them with: ROS 1's and ROS 2's spellings.
GOAL_SCHEMAS = {"geometry_msgs/PoseStamped", "geometry_msgs/msg/PoseStamped"}
TELEOP_SCHEMAS = {"geometry_msgs/Twist", "geometry_msgs/msg/Twist"}
SERVICES = {
    "takeover": Takeover,
    "release": Release,
    "stop": Stop,
    "resume": Resume,
    "cancel_goal": Cancel,
}
#: A client's messages per second beyond which they are dropped (a stuck key at 100 Hz
#: and a panel at 20 Hz both fit).
FLOOD_PER_S = 200
#: The frames a goal may be in: the world's (ENU of the datum) or the navigator's map.
GOAL_FRAMES = {"map": "world", "world": "world", "odom": "map"}


def is_loopback(host: str) -> bool:
    """Only this machine can reach `host` ("" binds every interface)."""
    if host == "":
        return False
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        try:
            return all(ipaddress.ip_address(a[4][0]).is_loopback
                       for a in socket.getaddrinfo(host, None))  # fmt: skip
        except OSError:
            return False


def parse_address(text: str, default_port: int = 8765) -> tuple[str, int]:
    """`HOST:PORT`, `HOST` or `:PORT`."""
    host, sep, port = text.rpartition(":") if ":" in text else (text, "", "")
    host = host or "127.0.0.1"
    try:
        number = int(port) if sep else default_port
    except ValueError:
        raise ValueError(f"--live {text!r}: expected HOST:PORT") from None
    if not 1 <= number <= 65534:
        raise ValueError(f"--live {text!r}: port {number} out of 1..65534 (the page takes +1)")
    return host, number


class OperatorLink:
    """foxglove-sdk's WebSocket server with the operator's inputs (the package's docstring).

    `take(now)` returns the inputs since the last call, the dead-man's and a lost
    client's stops included; `report(out)` tells the clients what the navigator did with
    them (a guard veto of a teleop command)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765, *, allow_remote: bool = False,
                 deadman_s: float = 0.5, site_half_size_m: float = 1e4,
                 speed_limit_mps: float = 1.0, name: str = "rascal-nav"):  # fmt: skip
        import foxglove
        from foxglove import Capability, Service, ServiceSchema

        if not is_loopback(host) and not allow_remote:
            raise ValueError(
                f"--live {host}:{port}: not a loopback address; binding there lets anyone who "
                "reaches it drive the rover: add --allow-remote (docs/station.md)"
            )
        if not (math.isfinite(deadman_s) and deadman_s > 0):
            raise ValueError(f"--deadman {deadman_s}: must be a positive number of s")
        self.host, self.deadman_s, self.half = host, float(deadman_s), float(site_half_size_m)
        self._lock = threading.Lock()
        self._inputs: list = []
        self._channels: dict = {}  # (client, channel id) -> topic
        self._clients: dict = {}  # client id -> number of subscriptions and channels
        self._flood: dict = {}  # client id -> (second, count, warned)
        self.speed_limit = float(speed_limit_mps)
        self.speed_limit_max = float(speed_limit_mps)
        self._speed_changed = False
        self.last_teleop = None  # monotonic time of the latest teleop message
        self.teleop = False  # the navigator is in teleop (as last reported)
        self.refused: collections.Counter = collections.Counter()
        self.latest: dict = {}  # topic -> a function that logs its latest message again
        self._ever_connected = False
        self._lost = False
        self._driver = None  # the client that took over or sent teleop last
        services = [
            Service(
                name=name_, schema=ServiceSchema(name="std_srvs/srv/Trigger"), handler=self._service
            )  # fmt: skip
            for name_ in SERVICES
        ]
        try:
            self.server = foxglove.start_server(
                name=name, host=host, port=port, server_listener=self,
                capabilities=[Capability.ClientPublish, Capability.Services, Capability.Parameters],
                supported_encodings=["json"], services=services,
            )  # fmt: skip
        except Exception as e:  # noqa: BLE001 - the SDK's bind error, as one line
            raise OSError(f"--live {host}:{port}: cannot listen there: {e}") from None
        self.port = self.server.port
        if not is_loopback(host):
            print(f"rascal: WARNING: the live link listens on {host}:{self.port}: anyone who "
                  "can reach that address can send goals, take over and drive the rover",
                  file=sys.stderr)  # fmt: skip

    # What the loop takes.

    def take(self, now: float | None = None) -> list:
        now = time.monotonic() if now is None else now
        with self._lock:
            inputs, self._inputs = self._inputs, []
            if (
                self.teleop
                and self.last_teleop is not None
                and now - self.last_teleop > self.deadman_s
            ):
                inputs.append(Teleop(0.0, 0.0))  # the dead-man: no teleop, no motion
                self.last_teleop = None
            if self._lost:
                self._lost = False
                if self.teleop:
                    inputs += [Teleop(0.0, 0.0), Cancel(), Release()]
                    self._status("the driving client left during teleop: rover stopped, "
                                 "back to Wait")  # fmt: skip
        return inputs

    def speed_limit_changed(self) -> float | None:
        with self._lock:
            changed, self._speed_changed = self._speed_changed, False
        return self.speed_limit if changed else None

    def report(self, out) -> None:
        """After a navigator step: its mode, and a guard veto of the operator's command."""
        self.teleop = out.mode == "teleop"
        if self.teleop and out.guard:
            self._status(f"teleop refused: {out.guard}", level="warning")

    def remember(self, topic: str, relog) -> None:
        """`relog()` logs `topic`'s latest message again: a client that subscribes late
        gets it at once (the costmap, the plan, the state, the goal)."""
        self.latest[topic] = relog

    def close(self) -> None:
        self.server.stop()

    # The SDK's callbacks (its threads).

    def _status(self, message: str, level: str = "error") -> None:
        from foxglove import StatusLevel

        levels = {"info": StatusLevel.Info, "warning": StatusLevel.Warning,
                  "error": StatusLevel.Error}  # fmt: skip
        try:
            self.server.publish_status(message, levels[level])
        except Exception:  # noqa: BLE001 - a status that cannot go out is not an error
            pass

    def _refuse(self, client_id: int, why: str) -> None:
        self.refused[why.split(":")[0]] += 1
        self._status(f"client {client_id}: refused: {why}")

    def _joined(self, client_id: int, delta: int) -> None:
        with self._lock:
            n = self._clients.get(client_id, 0) + delta
            if n <= 0:
                self._clients.pop(client_id, None)
                if client_id == self._driver:  # the client driving the rover is gone
                    self._lost, self._driver = True, None
            else:
                self._clients[client_id] = n
                self._ever_connected = True
            if not self._clients and self._ever_connected and delta < 0:
                self._lost = True

    def on_subscribe(self, client, channel) -> None:
        self._joined(client.id, +1)
        relog = self.latest.get(channel.topic)
        if relog is not None:
            try:
                relog()
            except Exception:  # noqa: BLE001 - a late joiner waits for the next one
                pass

    def on_unsubscribe(self, client, channel) -> None:
        self._joined(client.id, -1)

    def on_client_advertise(self, client, channel) -> None:
        self._joined(client.id, +1)
        topic, schema = channel.topic, channel.schema_name
        expected = {GOAL_TOPIC: GOAL_SCHEMAS, TELEOP_TOPIC: TELEOP_SCHEMAS}.get(topic)
        if expected is None:
            self._refuse(
                client.id, f"unknown channel: {topic} (takes {GOAL_TOPIC}, {TELEOP_TOPIC})"
            )
            return
        if schema not in expected or channel.encoding != "json":
            self._refuse(client.id, f"bad schema: {topic} as {schema!r} in {channel.encoding!r} "
                                    f"(takes {' or '.join(sorted(expected))} in json)")  # fmt: skip
            return
        with self._lock:
            self._channels[(client.id, channel.id)] = topic

    def on_client_unadvertise(self, client, client_channel_id: int) -> None:
        with self._lock:
            self._channels.pop((client.id, client_channel_id), None)
        self._joined(client.id, -1)

    def on_message_data(self, client, client_channel_id: int, data: bytes) -> None:
        with self._lock:
            topic = self._channels.get((client.id, client_channel_id))
            second = int(time.monotonic())
            window, count, warned = self._flood.get(client.id, (second, 0, False))
            if window != second:
                window, count, warned = second, 0, False
            count += 1
            self._flood[client.id] = (window, count, warned or count > FLOOD_PER_S)
        if count > FLOOD_PER_S:
            if not warned:
                self._refuse(client.id, f"flood: over {FLOOD_PER_S} messages/s, dropped")
            else:
                self.refused["flood"] += 1
            return
        if topic is None:
            self._refuse(client.id, f"unknown channel: id {client_channel_id} not advertised")
            return
        try:
            message = json.loads(bytes(data))
            command = self._goal(message) if topic == GOAL_TOPIC else self._teleop(message)
        except (ValueError, KeyError, TypeError, AttributeError) as e:
            self._refuse(client.id, f"bad message: {topic}: {e}")
            return
        with self._lock:
            self._inputs.append(command)
            if isinstance(command, Teleop):
                self.last_teleop, self._driver = time.monotonic(), client.id

    def _goal(self, message: dict) -> Goal:
        header = message.get("header") or {}
        stamp = header.get("stamp") or {}
        if stamp and not {"nsec", "nanosec"} & stamp.keys():
            raise ValueError("header.stamp needs sec and nsec (ROS 1) or nanosec (ROS 2)")
        frame = header.get("frame_id", "map") or "map"
        if frame not in GOAL_FRAMES:
            raise ValueError(f"frame {frame!r}: a goal is in map (the world) or odom")
        p = message["pose"]["position"]
        x, y = float(p["x"]), float(p["y"])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"goal ({x}, {y}) is not finite")
        margin = self.half + 5.0
        if abs(x) > margin or abs(y) > margin:
            raise ValueError(f"goal ({x:.1f}, {y:.1f}) is outside the map (+-{margin:.0f} m)")
        return Goal(x, y, GOAL_FRAMES[frame])

    def _teleop(self, message: dict) -> Teleop:
        v = float(message["linear"]["x"])
        omega = float(message["angular"]["z"])
        if not (math.isfinite(v) and math.isfinite(omega)):
            raise ValueError(f"teleop ({v}, {omega}) is not finite")
        return Teleop(v, omega)

    def _service(self, request) -> bytes:
        command = SERVICES[request.service_name]()
        with self._lock:
            self._inputs.append(command)
            if isinstance(command, Takeover):
                self.last_teleop = time.monotonic()
                self._driver = getattr(request, "client_id", self._driver)
        return json.dumps({"success": True, "message": request.service_name}).encode()

    def on_get_parameters(self, client, param_names, request_id=None):
        from foxglove import Parameter

        return [Parameter("max_speed_mps", value=float(self.speed_limit))]

    def on_set_parameters(self, client, parameters, request_id=None):
        from foxglove import Parameter

        for p in parameters:
            if p.name != "max_speed_mps":
                self._refuse(client.id, f"unknown parameter: {p.name} (max_speed_mps)")
                continue
            try:
                value = float(p.get_value())
            except (TypeError, ValueError):
                value = math.nan
            if not (math.isfinite(value) and 0 < value <= self.speed_limit_max):
                self._refuse(client.id, f"bad parameter: max_speed_mps = {p.get_value()!r} "
                                        f"(0 < it <= {self.speed_limit_max:g})")  # fmt: skip
                continue
            with self._lock:
                self.speed_limit, self._speed_changed = value, True
        return [Parameter("max_speed_mps", value=float(self.speed_limit))]


class StationView:
    """JSON channels the web page draws, for the live link only (the recording leaves
    /station/* out: it holds the same under its own topics): `/station/rover` every
    tick, `/station/map` (a PNG of the costmap) and `/station/plan` when they change,
    `/station/rocks`, `/station/camera` (JPEG) at the camera's rate. Nothing is encoded
    for a channel no client subscribes to; a client that subscribes late gets the
    latest at once."""

    def __init__(self, link: OperatorLink | None = None):
        import foxglove

        self.link = link
        self.channels = {
            topic: foxglove.Channel(topic, message_encoding="json")
            for topic in (
                "/station/rover",
                "/station/map",
                "/station/plan",
                "/station/rocks",
                "/station/camera",
            )  # fmt: skip
        }
        self._latest: dict = {}  # topic -> a function that makes its latest message
        self._reason = ""
        if link is not None:
            for topic in self.channels:
                link.remember(topic, functools.partial(self._relog, topic))

    def _offer(self, topic: str, make) -> None:
        """`make()` is the topic's latest message: logged now if anyone listens."""
        self._latest[topic] = make
        if self.channels[topic].has_sinks():
            self.channels[topic].log(make())

    def _relog(self, topic: str) -> None:
        if topic in self._latest:
            self.channels[topic].log(self._latest[topic]())

    def update(self, t: float, out, nav, *, sensed_wall: float | None = None) -> None:
        """One tick of the navigator: `out` (Published), `nav` (the Navigator)."""
        pose = out.map_pose
        goal = nav.machine.goal
        if out.transitions:
            self._reason = out.transitions[-1]["reason"]
        rover = {
            "t": t, "x": pose[0] if pose else None, "y": pose[1] if pose else None,
            "heading": pose[2] if pose else None, "v": out.cmd[0], "omega": out.cmd[1],
            "state": out.state, "mode": out.mode, "reason": self._reason, "guard": out.guard,
            "sigma_m": _sigma(getattr(nav.localizer, "covariance", None)),
            "goal": None if goal is None else {"id": goal.id, "x": goal.x, "y": goal.y,
                                               "source": goal.source},
            "sent_wall": time.time(), "sensed_wall": sensed_wall,
            "collected": len(nav.collected),
            "health": list(out.health), "holding": nav.health.holding,
        }  # fmt: skip
        self._offer("/station/rover", lambda: rover)
        if out.costmap is not None:
            costmap, res, origin = out.costmap, nav.res, [float(v) for v in nav.origin]

            @functools.cache
            def map_message():
                return {
                    "t": t, "resolution": res, "origin": origin,
                    "width": int(costmap.shape[1]), "height": int(costmap.shape[0]),
                    "png": base64.b64encode(_costmap_png(costmap)).decode(),
                }  # fmt: skip

            self._offer("/station/map", map_message)
        if out.plan is not None:
            plan = {"t": t, "xy": np.round(out.plan, 2).tolist()}
            self._offer("/station/plan", lambda: plan)
        if out.detections or out.requests:
            rocks = [{"x": tr.x, "y": tr.y, "colour": tr.colour, "state": tr.state}
                     for tr in nav.tracker.tracks if tr.sightings >= 2]  # fmt: skip
            message = {"t": t, "rocks": rocks}
            self._offer("/station/rocks", lambda: message)

    def image(self, t: float, rgb) -> None:
        if not self.channels["/station/camera"].has_sinks():
            return
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(np.ascontiguousarray(rgb, np.uint8)).save(buf, format="JPEG", quality=70)
        self.channels["/station/camera"].log(
            {"t": t, "jpeg": base64.b64encode(buf.getvalue()).decode()}
        )


def _sigma(covariance) -> float | None:
    """The larger horizontal standard deviation [m] of (xx, xy, xh, yy, yh, hh)."""
    if covariance is None:
        return None
    return float(math.sqrt(max(covariance[0], covariance[3], 0.0)))


def _costmap_png(costs: np.ndarray) -> bytes:
    """The costmap's own values (Nav2's: 0 free .. 254 lethal, 255 unknown) as an 8-bit
    grey PNG, north up; the page colours them (an RGB PNG took twelve times as long)."""
    from PIL import Image

    buf = io.BytesIO()
    # Row 0 is the map's south edge: the image's top row is its north.
    Image.fromarray(np.ascontiguousarray(costs[::-1], np.uint8)).save(
        buf, format="PNG", compress_level=1
    )
    return buf.getvalue()


WEB = Path(__file__).with_name("web")


def serve_page(host: str, port: int, ws_port: int) -> http.server.ThreadingHTTPServer:
    """The web ground station (station/web) on http://HOST:PORT/, talking to the live
    link on ws_port; a thread serves it until the process ends."""

    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, directory=str(WEB), **kwargs)

        def log_message(self, format, *args):  # noqa: A002 - the base class's name
            pass

        def do_GET(self):  # noqa: N802 - http.server's name
            if self.path.split("?")[0] == "/config.json":
                body = json.dumps({"ws_port": ws_port}).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)
                return
            super().do_GET()

    try:
        httpd = http.server.ThreadingHTTPServer((host, port), Handler)
    except OSError as e:
        raise OSError(f"the ground station's page on {host}:{port}: {e}") from None
    threading.Thread(target=httpd.serve_forever, daemon=True, name="station-page").start()
    return httpd
