"""A scripted Foxglove WebSocket client (the `websockets` package, the subprotocol
foxglove-sdk's server accepts): subscribes, decodes JSON and protobuf channels from
their advertised schemas, publishes, calls services, sets parameters. The tests drive
the ground station's link with it as Foxglove would."""

from __future__ import annotations

import asyncio
import base64
import json
import struct
import threading
import time

SUBPROTOCOL = "foxglove.sdk.v1"


def _protobuf_class(schema_name: str, schema_b64: str):
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


class FoxgloveClient:
    def __init__(self, url: str, timeout: float = 20.0):
        self.url = url
        self.channels: dict[int, dict] = {}  # server channel id -> advertisement
        self.services: dict[str, int] = {}
        self.status: list[dict] = []
        self.messages: dict[str, list] = {}  # topic -> [(receive time, decoded)]
        self.undecodable: dict[str, int] = {}
        self.responses: dict[int, object] = {}
        self.parameters: list = []
        self._subs: dict[int, int] = {}  # subscription id -> channel id
        # What subscribe() asked for (None: nothing yet, True: every topic), kept so that
        # channels the server advertises later are subscribed to as they come: the
        # navigator's channels may be advertised after the first subscribe.
        self._wanted: set | bool | None = None
        self._lock = threading.Lock()
        self._decoders: dict[int, object] = {}
        self._next = 1
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._closed = False
        self.error = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout) or self.error and not hasattr(self, "ws"):
            self._thread.join(5)
            raise TimeoutError(f"no connection to {url}: {self.error}")

    # Connection.

    def _run(self):
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._main())
        except Exception as e:  # noqa: BLE001 - kept for the test to see
            self.error = e
        finally:
            self._loop.run_until_complete(self._loop.shutdown_asyncgens())
            self._loop.close()

    async def _main(self):
        import websockets

        for _ in range(100):
            try:
                self.ws = await websockets.connect(self.url, subprotocols=[SUBPROTOCOL],
                                                   max_size=None)  # fmt: skip
                break
            except OSError as e:
                self.error = e
                await asyncio.sleep(0.2)
        else:
            self._ready.set()
            return
        self._ready.set()
        try:
            async for m in self.ws:
                self._on(m)
        except Exception:  # noqa: BLE001 - the server went away
            pass

    def _on(self, m):
        if isinstance(m, str):
            d = json.loads(m)
            op = d.get("op")
            if op == "advertise":
                for c in d["channels"]:
                    self.channels[c["id"]] = c
                subs = self._subscriptions(d["channels"])
                if subs:  # (on the loop's own thread: sent, not waited for)
                    message = json.dumps({"op": "subscribe", "subscriptions": subs})
                    self._loop.create_task(self.ws.send(message))
            elif op == "advertiseServices":
                for s in d["services"]:
                    self.services[s["name"]] = s["id"]
            elif op == "status":
                self.status.append(d)
            elif op == "serviceCallFailure":
                self.responses[d["callId"]] = RuntimeError(d["message"])
            elif op == "parameterValues":
                self.parameters.append(d["parameters"])
            return
        opcode = m[0]
        if opcode == 1:
            sub, _log_time = struct.unpack_from("<IQ", m, 1)
            channel = self.channels.get(self._subs.get(sub))
            if channel is None:
                return
            payload = m[13:]
            topic = channel["topic"]
            try:
                value = self._decode(channel, payload)
            except Exception:  # noqa: BLE001 - counted: the test asserts none
                self.undecodable[topic] = self.undecodable.get(topic, 0) + 1
                return
            self.messages.setdefault(topic, []).append((time.time(), value))
        elif opcode == 3:
            _service, call, enc_len = struct.unpack_from("<III", m, 1)
            self.responses[call] = bytes(m[13 + enc_len :])

    def _decode(self, channel, payload):
        if channel["encoding"] == "json":
            return json.loads(payload)
        if channel["encoding"] == "protobuf":
            cls = self._decoders.get(channel["id"])
            if cls is None:
                cls = _protobuf_class(channel["schemaName"], channel["schema"])
                self._decoders[channel["id"]] = cls
            return cls.FromString(payload)
        return bytes(payload)

    def _send(self, data):
        asyncio.run_coroutine_threadsafe(self.ws.send(data), self._loop).result(5)

    def close(self):
        if not self._closed:
            self._closed = True
            try:
                asyncio.run_coroutine_threadsafe(self.ws.close(), self._loop).result(5)
            except Exception:  # noqa: BLE001 - already gone
                pass
            self._thread.join(10)

    # What a test does.

    def wait_for(self, predicate, timeout=30.0, what="condition"):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            time.sleep(0.02)
        raise TimeoutError(f"timed out waiting for {what}")

    def topics(self):
        return {c["topic"] for c in self.channels.values()}

    def subscribe(self, topics=None):
        """Subscribes to `topics` (every topic when None), and to those of them the server
        advertises from now on; a channel already subscribed to is not subscribed again."""
        with self._lock:
            self._wanted = True if topics is None else set(topics)
        subs = self._subscriptions(list(self.channels.values()))
        self._send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        return len(subs)

    def _subscriptions(self, channels) -> list[dict]:
        """New subscriptions to those of `channels` that subscribe() asked for."""
        subs = []
        with self._lock:
            if self._wanted is None:
                return subs
            subscribed = set(self._subs.values())
            for c in channels:
                wanted = self._wanted is True or c["topic"] in self._wanted
                if c["id"] in subscribed or not wanted:
                    continue
                sid = self._next
                self._next += 1
                self._subs[sid] = c["id"]
                subs.append({"id": sid, "channelId": c["id"]})
        return subs

    def advertise(self, topic, schema_name, encoding="json") -> int:
        with self._lock:
            cid = self._next
            self._next += 1
        self._send(
            json.dumps(
                {
                    "op": "advertise",
                    "channels": [
                        {"id": cid, "topic": topic, "encoding": encoding, "schemaName": schema_name}
                    ],
                }
            )
        )
        return cid

    def publish(self, channel_id: int, message) -> None:
        data = message if isinstance(message, bytes) else json.dumps(message).encode()
        self._send(struct.pack("<BI", 1, channel_id) + data)

    def call(self, service: str, timeout=10.0):
        with self._lock:
            call = self._next
            self._next += 1
        self._send(struct.pack("<BIII", 2, self.services[service], call, 4) + b"json{}")
        self.wait_for(lambda: call in self.responses, timeout, f"service {service}")
        return self.responses[call]

    def set_parameter(self, name, value):
        self._send(json.dumps({"op": "setParameters", "id": f"p{self._next}",
                               "parameters": [{"name": name, "value": value}]}))  # fmt: skip

    def latest(self, topic):
        got = self.messages.get(topic)
        return got[-1][1] if got else None


def pose_stamped(x, y, frame="map", ros2=True):
    stamp = {"sec": 0, "nanosec": 0} if ros2 else {"sec": 0, "nsec": 0}
    return {"header": {"stamp": stamp, "frame_id": frame},
            "pose": {"position": {"x": x, "y": y, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}  # fmt: skip


def twist(v, omega):
    return {"linear": {"x": v, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": omega}}
