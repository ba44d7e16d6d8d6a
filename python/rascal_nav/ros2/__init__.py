"""ROS 2 over DDS, without ROS 2 installed (docs/ros2.md).

- `messages`: the official ROS 2 message definitions (rosbags' typestore) as Cyclone DDS
  types, byte for byte ROS 2's CDR; builders for the ones rascal-nav sends.
- `dds`: a participant as a ROS 2 node sees one (rt/ topics, QoS profiles, loopback
  discovery by default).
- `sensors`: rascal-core's sensor layout as driver messages, and back.
- `robot_config`: robot.toml (topics, frames, joints, timeouts, the rover).
- `live`: `rascal drive --robot ros2`, the navigator on a ROS 2 robot.
- `serve`: `rascal sim --serve ros2`, the simulator as a ROS 2 robot.
- `mission`: the two over DDS for one mission, audited against the truth.
"""
