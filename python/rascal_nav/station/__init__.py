"""The ground station: a live mission over Foxglove's WebSocket protocol (docs/station.md).

`OperatorLink` is foxglove-sdk's WebSocket server with what an operator sends: a goal
(geometry_msgs/PoseStamped on /goal_pose, as Foxglove's 3D panel publishes it), teleop
(geometry_msgs/Twist on /cmd_vel/teleop, as its Teleop panel does), the services
takeover, release, stop (a latched e-stop), resume and cancel_goal, and live
parameters (the speed limit). Every channel the recording holds streams through it
too: the recorder's channels log to every sink of the SDK's context, the MCAP file and
this server alike. Callbacks come on the SDK's threads; inputs are queued and the
mission loop takes them once per tick (`take`).

Safety lives here and in the navigator: a teleop dead-man (no teleop message for
`deadman_s` stops the rover), the last client lost while in teleop stops it and returns
to Wait, the e-stop holds until resume, binding beyond loopback needs `allow_remote`.
Bad input (malformed JSON, an unknown channel or schema, a goal outside the site, NaN,
a flood) is refused with an error status naming the client, and changes nothing.

`StationView` is what the web page (station/web/, served by `serve_page`) draws: JSON
channels of the rover, the plan, the map as a PNG, rocks, the state with its reason,
speed, uncertainty, and the camera.
"""

from rascal_nav.station.link import OperatorLink, StationView, serve_page

__all__ = ["OperatorLink", "StationView", "serve_page"]
