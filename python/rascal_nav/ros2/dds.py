"""A DDS participant as a ROS 2 node sees one: topics `rt/<name>`, ROS 2's type names
and CDR (rascal_nav.ros2.messages), the QoS profiles ROS 2 drivers and Nav2 use, and
discovery on loopback unless told otherwise.

Discovery. Without CYCLONEDDS_URI, the node writes one for this machine only: the `lo`
interface, multicast off, the peer 127.0.0.1 (a ROS 2 node on the same machine with the
same setting sees it; see docs/ros2.md for a robot's network). A CYCLONEDDS_URI that is
set is used as it is.

A sample that does not decode is skipped and counted per topic (`Subscription.bad`);
the rest of its batch is kept.
"""

from __future__ import annotations

import os
import sys

#: Cyclone DDS on this machine only (see the module's docstring).
LOOPBACK_URI = (
    "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface name='lo'/>"
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers>"
    "<Peer address='127.0.0.1'/></Peers><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>"
)


def ensure_discovery() -> str:
    """The CYCLONEDDS_URI in force (the loopback one unless one is set)."""
    if not os.environ.get("CYCLONEDDS_URI"):
        os.environ["CYCLONEDDS_URI"] = LOOPBACK_URI
    return os.environ["CYCLONEDDS_URI"]


#: A reader's queue for sensor streams: everything between two navigator ticks and more
#: (100 Hz IMU over a slow tick); the drivers' writers keep 5, as SensorDataQoS does. A
#: reader of depth 5 polled at 10 Hz would drop half the IMU.
READER_DEPTH = 500


def qos(profile: str, depth: int | None = None):
    """ROS 2's profiles: "sensor" (rclcpp's SensorDataQoS: best effort, keep last 5),
    "default" (reliable, keep last 10), "latched" (reliable, transient local, keep last
    1: /map, /tf_static, as Nav2's map_server and robot_state_publisher offer them),
    "events" (reliable, keep last 100: transitions, goals)."""
    from cyclonedds.core import Policy, Qos

    if profile == "sensor":
        return Qos(
            Policy.Reliability.BestEffort,
            Policy.History.KeepLast(depth or 5),
            Policy.Durability.Volatile,
        )
    if profile == "default":
        return Qos(
            Policy.Reliability.Reliable(0), Policy.History.KeepLast(10), Policy.Durability.Volatile
        )
    if profile == "latched":
        return Qos(
            Policy.Reliability.Reliable(0),
            Policy.History.KeepLast(1),
            Policy.Durability.TransientLocal,
        )
    if profile == "events":
        return Qos(
            Policy.Reliability.Reliable(0), Policy.History.KeepLast(100), Policy.Durability.Volatile
        )
    raise ValueError(f"unknown QoS profile {profile!r}")


class Node:
    """One DDS participant on `domain_id` (ROS_DOMAIN_ID's meaning)."""

    def __init__(self, domain_id: int = 0):
        ensure_discovery()
        from cyclonedds.domain import DomainParticipant

        if not 0 <= int(domain_id) <= 232:
            raise ValueError(f"--domain-id {domain_id}: ROS 2 domains are 0..232")
        self.domain_id = int(domain_id)
        self.participant = DomainParticipant(self.domain_id)
        self._topics = {}

    def _topic(self, name: str, msgtype: str):
        from cyclonedds.topic import Topic

        from rascal_nav.ros2.messages import idl

        if not name.startswith("/"):
            raise ValueError(f"topic {name!r}: a ROS 2 topic name starts with '/'")
        key = (name, msgtype)
        if key not in self._topics:
            self._topics[key] = Topic(self.participant, "rt" + name, idl(msgtype))
        return self._topics[key]

    def publisher(self, name: str, msgtype: str, profile: str = "default") -> Publisher:
        from cyclonedds.pub import DataWriter

        return Publisher(
            name, DataWriter(self.participant, self._topic(name, msgtype), qos=qos(profile))
        )

    def subscription(self, name: str, msgtype: str, profile: str = "default") -> Subscription:
        from cyclonedds.sub import DataReader

        topic = self._topic(name, msgtype)
        depth = READER_DEPTH if profile == "sensor" else None
        reader = DataReader(self.participant, topic, qos=qos(profile, depth))
        return Subscription(name, msgtype, reader)

    def close(self) -> None:
        # The participant goes with its entities; Python's GC closes it otherwise.
        self._topics.clear()
        self.participant = None


class Publisher:
    def __init__(self, name: str, writer):
        self.name, self.writer = name, writer

    def publish(self, sample) -> None:
        self.writer.write(sample)

    def matched(self) -> int:
        """How many subscriptions are matched to this publisher now."""
        return int(self.writer.get_publication_matched_status().current_count)


class Subscription:
    """Takes what has arrived; a sample that does not decode is counted in `bad`."""

    def __init__(self, name: str, msgtype: str, reader):
        self.name, self.msgtype, self.reader = name, msgtype, reader
        self.bad = 0
        self.received = 0

    def take(self, limit: int = 1000) -> list:
        from cyclonedds._clayer import ddspy_take
        from cyclonedds.core import InstanceState, SampleState, ViewState

        ret = ddspy_take(
            self.reader._ref, SampleState.Any | ViewState.Any | InstanceState.Any, limit
        )
        if isinstance(ret, int):
            return []  # a reader's error status: nothing taken this time
        data_type = self.reader.topic.data_type
        out = []
        for data, info in ret:
            if not info.valid_data:
                continue  # an instance's state change (a writer gone), not a message
            try:
                sample = data_type.deserialize(data)
                sample.sample_info = info  # source_timestamp: when it was written [ns]
                out.append(sample)
            except Exception:  # noqa: BLE001 - a sample that does not decode is counted
                self.bad += 1
                if self.bad == 1:
                    print(
                        f"rascal: warning: {self.name}: a {self.msgtype} that does not "
                        "decode (skipped and counted)",
                        file=sys.stderr,
                    )
        self.received += len(out)
        return out

    def writers(self) -> int:
        """How many publishers are matched to this subscription now."""
        return int(self.reader.get_subscription_matched_status().current_count)
