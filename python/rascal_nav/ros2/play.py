"""A recorded bag published live, as `ros2 bag play --clock` does: every message of the
chosen topics on its own topic with its own type (converted to this package's DDS
types), /clock at each message's record time, paced to `rate` times the wall clock. It
feeds `rascal drive` a real robot's recording as if the robot were there."""

from __future__ import annotations

import time
from pathlib import Path

from rascal_nav.ros2 import messages as M
from rascal_nav.ros2.dds import Node


def play_bag(path: str | Path, node: Node, *, rate: float = 1.0, topics=None,
             clock_topic: str = "/clock", start_delay_s: float = 1.0) -> int:  # fmt: skip
    """Publishes the bag; returns how many messages were published."""
    from rosbags.highlevel import AnyReader

    path = Path(path)
    publishers, sent = {}, 0
    clock = node.publisher(clock_topic, "rosgraph_msgs/msg/Clock", "sensor")
    with AnyReader([path]) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for c in connections:
            if c.topic not in publishers:
                publishers[c.topic] = node.publisher(c.topic, c.msgtype, "sensor")
        time.sleep(start_delay_s)  # discovery
        wall0, t0 = time.perf_counter(), None
        for connection, t_ns, raw in reader.messages(connections=connections):
            t = t_ns * 1e-9
            t0 = t if t0 is None else t0
            ahead = wall0 + (t - t0) / rate - time.perf_counter()
            if ahead > 0:
                time.sleep(ahead)
            message = reader.deserialize(raw, connection.msgtype)
            publishers[connection.topic].publish(M.from_rosbags(message, connection.msgtype))
            clock.publish(M.idl("rosgraph_msgs/msg/Clock")(clock=M.stamp(t)))
            sent += 1
    return sent
