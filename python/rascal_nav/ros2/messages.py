"""ROS 2 messages as Cyclone DDS types, built from the official definitions.

The definitions are rosbags' copy of ROS 2 Humble's .msg files (its typestore), never
restated here: `idl("sensor_msgs/msg/Imu")` builds the IdlStruct of that definition,
named as ROS 2 names it on the wire (`sensor_msgs::msg::dds_::Imu_`), field for field
in the definition's order, so that its CDR is the CDR every ROS 2 node sends (the tests
compare the bytes with rosbags' serialisation). Field names are the .msg's, so a decoded
DDS sample reads as a rosbags message does (`m.header.stamp.sec`).
"""

from __future__ import annotations

import array
import functools
import math

from cyclonedds.idl import IdlStruct, make_idl_struct
from cyclonedds.idl import types as T

#: The ROS 2 distribution whose definitions are used (its messages are wire-compatible
#: with Iron and Jazzy for every type here).
DISTRIBUTION = "ROS2_HUMBLE"

_BASE = {
    "bool": bool,
    "byte": T.uint8,
    "char": T.uint8,
    "int8": T.int8,
    "uint8": T.uint8,
    "int16": T.int16,
    "uint16": T.uint16,
    "int32": T.int32,
    "uint32": T.uint32,
    "int64": T.int64,
    "uint64": T.uint64,
    "float32": T.float32,
    "float64": T.float64,
}


@functools.cache
def typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(getattr(Stores, DISTRIBUTION))


def dds_type_name(name: str) -> str:
    """`sensor_msgs/msg/Imu` -> `sensor_msgs::msg::dds_::Imu_` (ROS 2's DDS name)."""
    pkg, kind, short = name.split("/")
    return f"{pkg}::{kind}::dds_::{short}_"


@functools.cache
def idl(name: str) -> type[IdlStruct]:
    """The IdlStruct of a ROS 2 message type (`pkg/msg/Name`), from its definition."""
    try:
        _constants, fields = typestore().fielddefs[name]
    except KeyError:
        raise KeyError(f"{name}: not a ROS 2 message type rosbags knows") from None
    members = {field: _annotation(node) for field, node in fields}
    if not members:  # an empty .msg: rosidl gives its struct one placeholder byte
        members = {"structure_needs_at_least_one_member": T.uint8}
    return make_idl_struct(name.split("/")[-1] + "_", dds_type_name(name), members)


def _annotation(node):
    kind, arg = node
    kind = kind.name
    if kind == "BASE":
        base, bound = arg
        if base in ("string", "wstring"):
            return T.bounded_str[bound] if bound else str
        return _BASE[base]
    if kind == "NAME":
        return idl(arg)
    if kind == "ARRAY":
        return T.array[_annotation(arg[0]), arg[1]]
    if kind == "SEQUENCE":
        return (
            T.sequence[_annotation(arg[0]), arg[1]] if arg[1] else T.sequence[_annotation(arg[0])]
        )
    raise ValueError(f"unsupported field kind {kind}")


def constants(name: str) -> dict:
    """The constants a definition declares (NavSatStatus.STATUS_FIX, ...)."""
    return {c[0]: c[2] for c in typestore().fielddefs[name][0]}


def from_rosbags(message, name: str):
    """A rosbags message object as this module's IdlStruct (for tests and bridges)."""
    _constants, fields = typestore().fielddefs[name]
    values = {}
    for field, (kind, arg) in fields:
        value = getattr(message, field)
        if kind.name == "NAME":
            value = from_rosbags(value, arg)
        elif kind.name in ("ARRAY", "SEQUENCE"):
            inner_kind, inner = arg[0]
            if inner_kind.name == "NAME":
                value = [from_rosbags(v, inner) for v in value]
            else:
                value = value.tolist() if hasattr(value, "tolist") else list(value)
        values[field] = value
    return idl(name)(**values)


def to_rosbags(sample, name: str):
    """This module's IdlStruct as a rosbags message object (to serialise with rosbags)."""
    import numpy as np

    store = typestore()
    _constants, fields = store.fielddefs[name]
    values = {}
    for field, (kind, arg) in fields:
        value = getattr(sample, field)
        if kind.name == "NAME":
            value = to_rosbags(value, arg)
        elif kind.name in ("ARRAY", "SEQUENCE"):
            inner_kind, inner = arg[0]
            if inner_kind.name == "NAME":
                value = [to_rosbags(v, inner) for v in value]
            elif inner[0] not in ("string", "wstring", "bool"):
                value = np.array(value, dtype=_NUMPY[inner[0]])
            else:
                value = list(value)
        values[field] = value
    return store.types[name](**values)


_NUMPY = {
    "byte": "uint8",
    "char": "uint8",
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "int64": "int64",
    "uint64": "uint64",
    "float32": "float32",
    "float64": "float64",
}


# Building messages.


def stamp(t: float):
    """builtin_interfaces/Time of `t` [s] (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    return idl("builtin_interfaces/msg/Time")(sec=ns // 10**9, nanosec=ns % 10**9)


def seconds(time_msg) -> float:
    """A Time in seconds, as the simulator computes its own (whole nanoseconds x 1e-9):
    a stamp that went out as `stamp(t)` comes back as the same float."""
    return (time_msg.sec * 1_000_000_000 + time_msg.nanosec) * 1e-9


def stamp_ns(time_msg) -> int:
    return time_msg.sec * 1_000_000_000 + time_msg.nanosec


def header(t: float, frame_id: str):
    return idl("std_msgs/msg/Header")(stamp=stamp(t), frame_id=frame_id)


def vector3(x=0.0, y=0.0, z=0.0):
    return idl("geometry_msgs/msg/Vector3")(x=float(x), y=float(y), z=float(z))


def quaternion_yaw(yaw: float, roll: float = 0.0, pitch: float = 0.0):
    """geometry_msgs/Quaternion of a ZYX (yaw, pitch, roll) rotation."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return idl("geometry_msgs/msg/Quaternion")(
        x=sr * cp * cy - cr * sp * sy,
        y=cr * sp * cy + sr * cp * sy,
        z=cr * cp * sy - sr * sp * cy,
        w=cr * cp * cy + sr * sp * sy,
    )


def yaw_of(q) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def twist(v: float, omega: float):
    return idl("geometry_msgs/msg/Twist")(linear=vector3(v), angular=vector3(0.0, 0.0, omega))


def pose(x: float, y: float, yaw: float, z: float = 0.0):
    point = idl("geometry_msgs/msg/Point")(x=float(x), y=float(y), z=float(z))
    return idl("geometry_msgs/msg/Pose")(position=point, orientation=quaternion_yaw(yaw))


def transform(t: float, parent: str, child: str, x, y, z, yaw, roll=0.0, pitch=0.0):
    """geometry_msgs/TransformStamped: `child` in `parent`."""
    return idl("geometry_msgs/msg/TransformStamped")(
        header=header(t, parent),
        child_frame_id=child,
        transform=idl("geometry_msgs/msg/Transform")(
            translation=vector3(x, y, z), rotation=quaternion_yaw(yaw, roll, pitch)
        ),
    )


def string(text: str):
    return idl("std_msgs/msg/String")(data=text)


#: Nav2's translation of costmap_2d costs into OccupancyGrid values
#: (nav2_costmap_2d::CostTranslationTable): free 0 -> 0, 1..252 -> 1..98, inscribed
#: 253 -> 99, lethal 254 -> 100, unknown 255 -> -1.
def nav2_occupancy(costs):
    import numpy as np

    table = np.empty(256, np.int8)
    table[0] = 0
    table[1:253] = 1 + (97 * (np.arange(1, 253) - 1)) // 251
    table[253], table[254], table[255] = 99, 100, -1
    return table[np.asarray(costs, np.uint8)]


def occupancy_grid(t: float, frame: str, costs, resolution: float, origin):
    """nav_msgs/OccupancyGrid of a costmap (row 0 at `origin`'s y, as both store it)."""
    import numpy as np

    rows, cols = costs.shape
    info = idl("nav_msgs/msg/MapMetaData")(
        map_load_time=stamp(t),
        resolution=float(resolution),
        width=int(cols),
        height=int(rows),
        origin=pose(origin[0], origin[1], 0.0),
    )
    # An int8 array.array serialises four times faster than a list of ints.
    data = array.array("b", np.ascontiguousarray(nav2_occupancy(costs)).tobytes())
    return idl("nav_msgs/msg/OccupancyGrid")(header=header(t, frame), info=info, data=data)


def path(t: float, frame: str, xy):
    poses = []
    for k, (x, y) in enumerate(xy):
        nx, ny = xy[min(k + 1, len(xy) - 1)]
        yaw = math.atan2(ny - y, nx - x) if k + 1 < len(xy) else (poses[-1][2] if poses else 0.0)
        poses.append((float(x), float(y), yaw))
    stamped = [
        idl("geometry_msgs/msg/PoseStamped")(header=header(t, frame), pose=pose(x, y, h))
        for x, y, h in poses
    ]
    return idl("nav_msgs/msg/Path")(header=header(t, frame), poses=stamped)
