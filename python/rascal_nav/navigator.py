"""The navigator: one component with one way in and one way out (docs/architecture.md).

In: timestamped sensor frames (`robot.SensorFrame`: IMU, wheels, GNSS, tilting-LIDAR
scans, images) and operator inputs (goal, cancel, takeover, teleop, release, stop,
resume). Out, at each `step`: the command (v, omega), requests to the robot (collect a
rock), and what it publishes (its pose in the world and in its map frame, the costmap,
the plan, the state and why, goals, detections). It owns the localizer, the mapper,
the rock tracker, the paper's state machine, the planner, the controller and the guard;
it imports no simulator and reads no truth.

Every tick: the localizer takes the IMU, encoder and GPS messages; camera frames (twice
a second) feed the colour classifier and its tracker; the state machine (rascal-mission)
takes the events and says what to do, and the navigator does it: the calibration drive
(Initial), turning to face a goal and standing still through a tilt sweep into the
global map where the sweeps on the move have not mapped the way (Scan), A* on the
inflated map, the rollout controller along the plan, mapping as it goes (Follow),
backing up (recovery). Goals come from the tracker (the most valuable rock per metre of
plan; a rock seen only from afar is looked at from nearer) or, with none in sight, from
exploration (where the camera has not looked); operator goals pre-empt them. Events
are queued and drained once per tick, so the state machine is never re-entered from its
own actions.

The map, plans and pose are in a frame of their own (REP-105's odom: it moves with the
wheel odometry and the gyro, never with a GPS fix), which follows the filter's pose by
a few centimetres at each sweep (MapAnchor). The filter's pose wanders by 0.1-0.3 m in
ten seconds with the GPS; a map placed with it and a rover steered by it disagree by as
much next to a rock.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from rascal_nav import _core
from rascal_nav._core import Action, Decision, Event, Pose2
from rascal_nav.classifier import CONFIRM_RANGE_M, SEARCHED_RANGE_M, Tracker, detect
from rascal_nav.errors import InvalidConfig, MissionTransitionError, PlanningError
from rascal_nav.escape import relax
from rascal_nav.escape import target as escape_target
from rascal_nav.exploration import CameraCoverage, view_worth
from rascal_nav.health import Health, WheelRepair, despeckle
from rascal_nav.localization import OdometryFusion, magnetic_field_enu
from rascal_nav.look_ahead import held_tilt, scan_points, spot
from rascal_nav.mapping import NEGATIVE, OBSTACLE, SLOPE, Mapper, grid_around, inflate, sweep_bounds
from rascal_nav.planning import Costmap, plan
from rascal_nav.robot import CollectRequest, CollectResult, RobotDescription, SensorFrame
from rascal_nav.rotations import Rigid2

#: Scans kept for the next sweep while none is under way (a full tilt cycle and more).
SCANS_KEPT, SCANS_MAX = 200, 400
#: The trail a recovery backs out along: a pose every TRAIL_STEP_M of forward travel,
#: the last TRAIL_POINTS of them (20 m); backing out heads for the point TRAIL_LEAD_M
#: back (under half the rover's length: the rear edge stays on the ground it covered).
TRAIL_STEP_M, TRAIL_POINTS, TRAIL_LEAD_M = 0.1, 200, 0.3
#: ... restarted when the rover comes to drive forward this far from its end.
TRAIL_BREAK_M = 0.6
#: A lead (a rock seen from afar only) is looked at from this far short of it: half the
#: range within which sightings confirm a rock (classifier.CONFIRM_RANGE_M).
LOOK_STANDOFF_M = 0.5 * CONFIRM_RANGE_M
#: A lead looked at and not confirmed is looked at again, up to this many looks in all:
#: the second time at the lead itself (see _look_at). On 12 Moon missions 6 targets
#: stayed leads after one look: its standoff point had no plan (in a crater, past a
#: rim), another rock confirmed on the way replaced it, or from the standoff its
#: sightings met no mapped ground.
LEAD_LOOKS = 2
#: A look at a lead is given, and kept when planned again on the way, only while its plan
#: is at most LOOK_DETOUR times the straight line to it plus LOOK_DETOUR_M [m]: a lead
#: past a crater's rim otherwise took the rover 230 s round the crater (moon seed 11,
#: with leads seen out to 20 m). A look given up so is not tried again.
LOOK_DETOUR, LOOK_DETOUR_M = 1.5, 4.0
#: Within this distance of the site's edge [m] (the map frame drifts from the world's by
#: a metre or two), ground the sweeps have not mapped is taken for the site's end, not a
#: crest's shadow, when a sighting is placed (classifier._march).
SITE_ENDS_WITHIN_M = 1.5
#: Places to explore from lie this far inside the site's edge: the map frame drifts from
#: the world's by a few metres (MapAnchor), and a rock is rarely at the very edge.
EXPLORE_MARGIN_M = 6.0
#: With sweeps on the move, Scan stands to sweep only where the last sweep is more than
#: SKIP_SWEEP_AFTER_M of driving old, or more than SKIP_SWEEP_UNSEEN of the corridor of
#: the rover's width ahead up to SKIP_SWEEP_AHEAD_M is unseen (after turning to face a
#: goal, the LIDAR's blind sector may have been there).
SKIP_SWEEP_AFTER_M, SKIP_SWEEP_AHEAD_M, SKIP_SWEEP_UNSEEN = 2.0, 4.0, 0.2
#: ... and at least once in this long [s]: the health judges the gyro's bias while the
#: rover stands (an IMU bias jump went unnoticed for 80 s of driving on the move).
STAND_EVERY_S = 60.0
#: ... and such a stand lasts until the wheels have stood this long [s]: the health
#: judges the gyro standing once the wheels have stood 1 s, and raises a bias after 2 s
#: of that (a sweep right after stopping, the rover braking for the first second of it,
#: gave it no judgement: rockyard seed 3's bias jump went unreported at 04a076f).
STAND_HOLD_S = 3.5
#: Turning in place on a map the moving sweeps made since the rover last stood to sweep,
#: a lethal cell this much farther than the turning margin sends it to look first (a
#: 1.3 x 1.2 m rover turned its corner to 0.26 m of a rock, its padding 0.3 m) [m].
MOVING_SWEEP_ERROR_M = 0.2
#: A rover whose last TRAPPED_GOALS goals were all given up within TRAPPED_MOVED_M of
#: where it stood when the first was given is trapped on its own map: before another goal
#: it escapes (rascal_nav.escape) over the slope cells within ESCAPE_RADIUS_M, widened by
#: ESCAPE_RADIUS_STEP_M for each escape given up from the same place (ESCAPE_TRIES in
#: all), to a place at least ESCAPE_MIN_M off, arriving within ESCAPE_ARRIVAL_M of it.
#: (Moon seeds 5, 11, 14 and 16 at e3ad6e0 stood still from about 200 s to the end, and
#: gave up 23-64 goals in a row: benches/trapped.py.)
TRAPPED_GOALS, TRAPPED_MOVED_M = 2, 0.5
ESCAPE_RADIUS_M, ESCAPE_RADIUS_STEP_M, ESCAPE_TRIES = 3.0, 2.0, 3
ESCAPE_MIN_M, ESCAPE_ARRIVAL_M = 1.5, 0.3
#: Backing or driving straight on the map alone stops where the footprint's edge would
#: pass this far beyond the site's edge [m] (the map frame is near the world's, within
#: the map's margin): nothing is ever seen out there (moon seed 1 backed up, one recovery
#: after another, 4 m out of the site and off its map).
SITE_EDGE_SLACK_M = 1.0
#: Following, the controller's speed under STALL_SPEED_MPS for STALL_S (a tilting sweep's
#: whole cycle, the moving sweeps' chance to see it) with the plan within STALL_AHEAD_M
#: ahead on ground no sweep has seen: the LIDAR cannot see it from here (past a crest, a
#: crater's rim) and the controller keeps off unseen ground, so the rover would stand
#: there until the stuck watch gives up (moon seed 10 at c554345 stood 80 s so, its plan
#: 2 m into a crater past the rim, backing up and planning the same way three times).
#: The unseen cells within UNSEEN_CLOSED_M ahead are closed to the planner (lethal, and
#: inflated) while they stay unseen, and the plan is blocked.
STALL_SPEED_MPS, STALL_S, STALL_AHEAD_M, UNSEEN_CLOSED_M = 0.05, 3.0, 1.5, 2.5
#: The map frame moves (MapAnchor) only while no lethal cell lies within ANCHOR_CLEAR_M of
#: the circle the footprint's corners reach: a move of the frame moves the rover against
#: all it mapped, and what lies within about a metre of it (beside it, behind it, and
#: ahead nearer than the LIDAR's lowest tilt meets the ground) no sweep sees again to
#: put right; a cell is lethal where the latest sweep that saw it found it so, and
#: farther out the next sweep does. (Mars seed 16 at c554345 touched a rock 3 s after a
#: move of 0.23 m, the rock 0.9 m off; with the moves held to the driving since the last
#: sweep, rockyard seed 5 and moon seed 15 after moves of 0.3 m beside a rock.)
ANCHOR_CLEAR_M = 1.0
#: ... the last CLOSED_KEPT such patches.
CLOSED_KEPT = 20
#: Following from a standstill with the plan's heading (SHIM_AHEAD_M along it) at least
#: SHIM_ANGLE_RAD off the rover's, the rover first turns in place to it (to within
#: mission.face_tolerance_rad), as Nav2's RotationShimController does (its
#: angular_dist_threshold 0.785 rad, forward_sampling_distance 0.5 m): from a standstill
#: the rollout controller's window is a short arc, and among inflated cells it can score
#: any turn worse than standing. Not where the corners' circle is blocked or the map round
#: it stale, as facing a goal (moon seed 10 at 50-75 s stood so, facing its goal, its plan
#: leaving 80-100 degrees off round a slope, slope cells inside that circle: the shim
#: does not turn it there). With it, a goal within the angle is faced on the way.
SHIM_ANGLE_RAD, SHIM_AHEAD_M = 0.785, 0.5
#: Following, the controller asking to turn in place (under STALL_SPEED_MPS, at least
#: TURN_IN_PLACE_RADPS) with a lethal cell inside the circle the corners sweep and the
#: turning margin, the rover backs out along its trail first, up to BACK_OUT_MAX_M a plan
#: (issue 17, item 3): a rock beside the rover lies inside the LIDAR's blind ring, where no
#: sweep sees it again, and its cells thin as the map moves (rockyard seed 10, with
#: b355f8f's views on mapped ground but not yet its withdraw, turned its corner into a rock
#: 0.65 m from its centre, leaving the rock it had just collected beside it; the
#: controller's rollouts found the cells the corner swept free).
TURN_IN_PLACE_RADPS, BACK_OUT_MAX_M = 0.1, 1.0
#: A place to explore from is proposed only where a plan on the map as it is reaches it
#: (the footprint's margin, the waypoint's slack), trying the best EXPLORE_PLANS
#: candidates; past them the best left is taken as it is (moon at 69f9aad: 11 views a
#: plan could not reach when given, each given up at once).
EXPLORE_PLANS = 8
#: A place to explore from is one of many (exploration.CameraCoverage): blocked on the way
#: there, it is worth VIEW_RECOVERIES recovery (back up, sweep, plan again), not
#: mission.max_recoveries; the next view is chosen from where the rover then stands
#: (moon at c554345: 20-100 s went on each view given up after three).
VIEW_RECOVERIES = 1
#: ... and planned again on the way, a view worth less than this share of what it was
#: worth when chosen is given up as replaced (Navigator._withdraw_a_detour): on the Moon
#: a view 8 m off took 208 s at 9daddd4 (seed 1, goal 11, in its results.json's goals:
#: the rover drove round a crater to it, back over ground the camera had covered).
VIEW_KEPT_SHARE = 0.5
#: An operator's Turn (in place) is over once it has taken this much
#: more than twice its time at the facing rate [s].
TURN_LATE_S = 2.0
#: The arm missed, the rover moves straight on until the rock's track is this far ahead of
#: its centre [m] (at least mission.rock_arrival_inside_reach_m, at most the reach), and
#: tries once more: a track stands short of its rock along the way it was seen (by a
#: median of 0.11 m on mars and the Moon at 60ce978, 0.27-0.71 m where the arm missed the
#: rock beside it), and where the plan ended short of the track (its end the nearest cell
#: a plan could enter) the rover stood 0.8-1.05 m from it; a target rock is lower than
#: the rover's clearance.
NUDGE_TRACK_AHEAD_M = 0.1
#: The look-ahead (mission.look_ahead) holds the tilt only while the plan's next
#: LOOK_MAPPED_M runs over ground sweeps have seen (its centre line and the rover's
#: sides, at most LOOK_UNSEEN of them unseen): the held line maps nothing, and unseen
#: ground needs sweeps. It checks scans within LOOK_TILT_TOL_RAD of the hold, for returns
#: within the inscribed radius and LOOK_PAD_M of the plan's next LOOK_MAPPED_M.
LOOK_MAPPED_M, LOOK_UNSEEN, LOOK_TILT_TOL_RAD, LOOK_PAD_M = 6.0, 0.05, math.radians(0.5), 0.3
#: ... and lets it sweep for the plan's last LOOK_END_M: the next goal's Scan skips its
#: standing sweep only where a sweep is fresh (_map_fresh_ahead).
LOOK_END_M = 3.0
#: The held scans' rays within this of straight ahead are looked at (the corridor's
#: next LOOK_MAPPED_M lies within it unless the plan turns back on itself).
LOOK_SECTOR_RAD = math.radians(60.0)
#: Health conditions under which the held line is not to be trusted, or not held.
LOOK_AHEAD_OFF = {"lidar.tilt_stuck", "lidar.spurious", "lidar.no_scans"}
#: Never seen; and what a cell the footprint has covered costs instead (flat ground).
UNKNOWN, LETHAL, DRIVEN_COST = 255, 254, 1
#: The highest cost of a cell the footprint may cover (253 is the inscribed footprint
#: touching a lethal cell, Nav2's INSCRIBED_INFLATED_OBSTACLE).
FOOTPRINT_FREE = 252


# Operator inputs.


@dataclass(frozen=True)
class Goal:
    """Drive to (x, y) [m]: in the world frame (the GPS datum's ENU) or the map frame."""

    x: float
    y: float
    frame: str = "world"


@dataclass(frozen=True)
class Cancel:
    """Give up the current goal."""


@dataclass(frozen=True)
class Takeover:
    """The operator drives: autonomy waits, teleop commands go to the wheels (guarded)."""


@dataclass(frozen=True)
class Teleop:
    """A tele-operation command, used while taken over."""

    v: float
    omega: float


@dataclass(frozen=True)
class Release:
    """Autonomy again: back to the goal with a fresh scan and plan, or to Wait."""


@dataclass(frozen=True)
class Stop:
    """The e-stop: zero velocity until Resume, whatever else arrives."""


@dataclass(frozen=True)
class Resume:
    """Release the e-stop."""


OPERATOR_INPUTS = (Goal, Cancel, Takeover, Teleop, Release, Stop, Resume)


@dataclass
class Published:
    """What the navigator publishes at one step (None or empty: nothing new)."""

    t: float
    #: The command sent to the wheels.
    cmd: tuple[float, float]
    #: Requests to the robot (CollectRequest).
    requests: list
    #: The state machine's state now.
    state: str
    #: The pose filter's latest estimate (t, x, y, heading, roll, pitch), world frame.
    pose: tuple | None
    #: The pose in the map frame (x, y, heading) after localization this step.
    map_pose: tuple | None
    #: The odometry (map) frame in the world, by the filter's pose (x, y, heading).
    map_in_world: tuple | None
    #: A new costmap (after a sweep), in the map frame.
    costmap: np.ndarray | None = None
    #: A new plan (N, 2) in the map frame.
    plan: np.ndarray | None = None
    #: Transitions since the last step: dicts of t, from, to, reason.
    transitions: list = field(default_factory=list)
    #: Goals given this step: dicts of id, x, y (map frame), source, t.
    goals: list = field(default_factory=list)
    #: Rock detections this step: (colour, x, y) in the map frame.
    detections: list = field(default_factory=list)
    #: Why the guard refused this step's command, if it did.
    guard: str | None = None
    #: Operator mode: "auto", "teleop" or "stopped".
    mode: str = "auto"
    #: Every cell under the footprint at the pose the step ends with (None in Initial):
    #: the own-lethal rule is measured against them.
    footprint_cells: np.ndarray | None = None
    #: What is degraded now (rascal_nav.health): "gps.no_fix", "lidar.tilt_stuck", ...
    health: list = field(default_factory=list)
    #: Tilts the LIDAR's servo is told to hold this step [rad] (None: sweep again), for
    #: a robot that takes them (Robot.hold_tilt; see Navigator._look_ahead).
    tilt: list = field(default_factory=list)


@dataclass(frozen=True)
class MapAnchor(Rigid2):
    """Where the odometry frame sits in the mission's map frame, as ROS's map -> odom:
    the mission's pose is the odometry's, carried by it (`pose(odom)`). Set from the
    filter's pose at each sweep, so it jumps only then (with the rover still), never
    with a GPS fix between sweeps."""

    def towards(self, pose, odom, step_m: float, step_rad: float) -> MapAnchor:
        """The anchor moved so that the rover's map pose goes towards `pose` by at most
        `step_m` and `step_rad` (turning about the rover, not the odometry's origin)."""
        x, y, h = self.pose(odom)
        dx, dy = pose[0] - x, pose[1] - y
        k = min(1.0, step_m / max(math.hypot(dx, dy), 1e-12))
        dh = max(-step_rad, min(step_rad, _wrap(pose[2] - h)))
        return MapAnchor.between((x + k * dx, y + k * dy, h + dh), odom)


class Navigator:
    """The rover's navigator over one robot description and one configuration
    (`rascal_nav.config.Config`: its `mission.*` and `mapping.*` groups)."""

    def __init__(self, config, robot: RobotDescription, *, with_gps: bool = True, fuse=None):
        self.config = config
        self.robot = robot
        m = self.m = config.group("mission")
        self.model = robot.model
        self.res = float(config["mapping.resolution_m"])
        self.tick_s = float(m["tick_s"])
        # Margins beyond the one robot model: the controller's padded footprint is the
        # costmap's inscribed radius (its 253 cells), the plan keeps a margin more.
        self.padding_m = max(
            m["control_padding_m"], m["control_padding_per_width"] * self.model.width_m
        )
        self.inscribed_m = self.model.inscribed_radius_m + self.padding_m
        # Turning in place keeps mission.turn_margin_m more than the footprint, and as
        # much more again as a wide rover's padding grows past the base padding (a 1.3 x
        # 1.2 m rover turned its corner to 0.25-0.27 m of rocks with the margin alone,
        # inside the 0.3 m its padding keeps driving).
        self.turn_margin_m = m["turn_margin_m"] + self.padding_m - m["control_padding_m"]
        scaling = float(m["cost_scaling_per_m"])
        self.safe_cost = int(round(252 * math.exp(-scaling * m["safe_margin_m"])))
        reach = self.model.reach_from_centre_m
        self.slack_m = {
            "rock": reach - m["rock_slack_inside_reach_m"],
            "operator": m["operator_slack_m"],
            "waypoint": m["waypoint_slack_m"],
            "escape": 0.0,
        }
        self.arrived_m = {
            "rock": reach - m["rock_arrival_inside_reach_m"],
            "operator": m["operator_arrival_m"],
            "waypoint": m["waypoint_arrival_m"],
            "escape": ESCAPE_ARRIVAL_M,
        }
        half = self.site_half_m = robot.site_half_size_m
        # The map frame drifts from the world's by up to a few metres (see MapAnchor): the
        # map reaches that far past the site's edge.
        rows, cols, self.origin = grid_around(
            np.array([[-half, -half], [half, half]]), m["map_margin_m"], self.res
        )
        # What the mapper and the controller are built with (sized by the robot model).
        self.mapper_config = {
            k: v for k, v in config.group("mapping").items() if k not in ("resolution_m",)
        } | {
            "clearance_m": self.model.clearance_m,
            "base_height_m": robot.wheel_radius_m,
            "inscribed_radius_m": self.inscribed_m,
            "inflation_radius_m": self.inscribed_m + m["inflation_extent_m"],
            "cost_scaling_factor": scaling,
        }
        self.mapper = Mapper(
            rows, cols, self.res, self.origin, mount=robot.lidar_mount, **self.mapper_config
        )
        self._close_site_edge(rows, cols)
        self.look_tilt = held_tilt(robot.lidar_mount, robot.wheel_radius_m, m["look_ahead_m"])
        self.tracker = Tracker(points=dict(robot.points))
        magnetometer = None
        if robot.magnetic_field is not None:
            field_ = magnetic_field_enu(*robot.magnetic_field)
            magnetometer = (*field_, m["heading_sigma_rad"], m["heading_interval_s"])
        if m["pose_filter"] not in ("ukf", "upf"):
            raise InvalidConfig(f'mission.pose_filter = {m["pose_filter"]!r}: use "ukf" or "upf"')
        if robot.wheel_odometry and m["pose_filter"] == "upf":
            raise InvalidConfig(
                "mission.pose_filter = 'upf': the particle filter takes wheel encoders, and "
                'this robot gives odometry (use "ukf")'
            )
        if robot.wheel_odometry:
            # The robot's own odometry: the pose filter `rascal localize` runs on a bag.
            fuse = tuple(f for f in (fuse or ("gps", "imu", "wheels")) if f != "gps" or with_gps)
            self.localizer = OdometryFusion(fuse, robot.datum, robot.imu_mount_ypr)
        else:
            self.localizer = _core.Localizer(
                robot.datum, robot.wheel_radius_m, robot.ticks_per_rev, with_gps=with_gps,
                magnetometer=magnetometer, zero_rate_updates=bool(m["zero_rate_updates"]),
                filter=m["pose_filter"],
            )  # fmt: skip
        self.machine = _core.MissionMachine(m)
        self.controller_config = {
            "footprint_padding_m": self.padding_m,
            "footprint_length_m": self.model.length_m,
            "footprint_width_m": self.model.width_m,
            "max_speed_mps": self.model.max_speed_mps,
            "max_yaw_rate_radps": self.model.max_yaw_rate_radps,
            "max_accel_mps2": self.model.max_accel_mps2,
            "max_yaw_accel_radps2": self.model.max_yaw_accel_radps2,
            "period_s": self.tick_s,
            "unknown_is_obstacle": bool(m["unknown_is_obstacle"]),
        }
        self.controller = _core.Controller(self.controller_config)
        self.guard = _core.Guard(
            self.model, m["guard_margin_m"], m["guard_command_s"], m["guard_step_s"]
        )
        # Exploration: where the camera has not looked (a robot without one: rings of
        # waypoints round the start).
        camera = robot.camera
        self.coverage = (
            None if camera is None
            else CameraCoverage(half, camera.nearest_ground_m(), SEARCHED_RANGE_M,
                                math.radians(camera.fov_deg))
        )  # fmt: skip
        self.waypoints = [] if camera is not None else _explore_waypoints(robot.start_xy, half, m)
        self.views = {}  # goal id -> the place, in the map frame, it was to look from
        self.goal_recoveries = {}  # goal id -> the recoveries it is worth (None: the config's)
        self.nudged = set()  # tracks the arm missed and the rover moved on to try again
        self.nudge = None  # ... the collect request the move now given will repeat
        # Cells the footprint has covered (with mission.unknown_is_obstacle): ground it
        # stood on, whatever the sweeps saw of it.
        self.driven = np.zeros(rows * cols, dtype=bool) if m["unknown_is_obstacle"] else None
        # Moving on the map alone (backing up, turning in place), a lethal cell is kept
        # further off the longer since the map saw it (see _blind_blocked): the drift
        # allowance when each cell last changed or had a return, and the map as it was.
        self.seen_drift = np.zeros(rows * cols, dtype=np.float32)
        self.closed = deque(maxlen=CLOSED_KEPT)  # unseen cells closed (flat indices)
        self.spotted = []  # cells the look-ahead found lethal (flat indices)
        self.stalled_since = None  # when Follow came to stand before unseen ground
        self.shimming = False  # Follow turns in place to its plan first
        self.backed_out_m = 0.0  # ... and backs out first where turning is not safe
        self._seen_as = None
        self.escape = None  # escaping: {"goal", "at" (row, col), "radius_m", ...}
        self.escapes = []  # each escape's record (see _escape)
        self._refresh_view()
        metres_per_tick = 2 * math.pi * robot.wheel_radius_m / max(robot.ticks_per_rev, 1)
        self.health = Health(robot, track_m=robot.track_m, metres_per_tick=metres_per_tick)
        self.wheel_repair = WheelRepair(robot.track_m, metres_per_tick)
        self.t = 0.0
        self.v = self.omega = 0.0
        self.filtered = None  # the pose filter's latest estimate (t, x, y, heading, roll, pitch)
        self.anchor = None  # the odometry frame's pose in the map frame (see MapAnchor)
        self.est = None  # the pose in the map frame, as the filter's tuple: what drives
        self.poses = []  # map-frame (t, x, y, 0, roll, pitch, heading) for sweeps
        self.scans = {"t": [], "tilt": [], "ranges": []}
        self.sweep_from = None
        self.moving_from = None  # Follow: where the next sweep taken on the move starts
        self.motion = None  # (kind, target) for face / straight / turn / follow
        self.path = None
        self.goal_ids = {}  # goal id -> (kind, track id or None)
        self.goal_from = {}  # goal id -> where the rover was when it was given (map frame)
        self.goals = {}  # goal id -> its record: where, when, how it ended
        self.next_id = 1
        self.collected, self.abandoned = [], []
        self.timings = {"plan_ms": [], "control_ms": [], "map_ms": [], "rank_ms": []}
        self.last_detect = -1.0
        self.odometer = 0.0  # distance driven by the odometry [m]
        self.still_since = 0.0  # ... and when it last moved the rover
        self.swept_at_odometer = -math.inf  # ... when the last sweep went into the map
        self.backed_up = False  # a recovery or an operator's move since the last sweep
        self.sweeps_skipped = 0
        self.stood_at = 0.0  # when the last standing sweep ended ...
        self.stood_at_odometer = 0.0  # ... and the odometer then
        self.swept_on_the_move = False  # this Scan took the moving sweeps' map
        # The look-ahead (mission.look_ahead): the tilt held [rad] or None (sweeping), the
        # odometer and time when it was held, the scans looked at so far, and the sweeps
        # in the map when it was let go (the cells it found: self.spotted).
        self.tilt_hold = None
        self.held_at_odometer = -math.inf
        self.looked_to = 0
        self.held_since = 0.0
        self.sweeps_in_map, self.released_at_sweeps = 0, 0
        self.look_ahead = {"held_s": 0.0, "scans": 0, "spotted_cells": 0, "repairs": 0}
        self.turn_odometer = 0.0  # and the angle turned [rad]
        self.anchored_at = (0.0, 0.0)  # both at the last anchoring
        self.last_odom = None
        # The way the rover came: odometry poses every TRAIL_STEP_M of forward travel
        # (the ground its footprint covered), for a recovery to back out along.
        self.trail = deque(maxlen=TRAIL_POINTS)
        self.guard_stops = {}
        self.margins = {"safe": 0, "footprint": 0}  # plans by the margin they keep
        self.covered = None  # cells under the footprint at the pose the step ends with
        self._events = deque()
        self._operator = deque()
        self._out = None
        self.mode = "auto"
        self.mode_log = []  # the operator's mode changes (see _set_mode)
        self._mode_logged = 0
        self.speed_limit = self.model.max_speed_mps
        #: Teleop into lethal cells is let through (--allow-unsafe-teleop: the operator's call).
        self.allow_unsafe_teleop = False
        self.teleop_cmd = (0.0, 0.0)
        self._logged = 0
        self.refused = []  # operator inputs the state machine could not take, and why
        #: Goals are taken (its own and the operator's); a robot without a LIDAR or
        #: wheels has no map to plan on, and the navigator only localizes.
        self.accepts_goals = True

    # The map's arrays, copied out of Rust once per sweep (the map changes only then).

    def _refresh_view(self):
        self.base = self.mapper.base
        self.costmap = self.mapper.costmap
        self.classes = self.mapper.classes
        if self.escape is not None:
            relax(self.base, self.costmap, self.classes, self.escape["at"],
                  int(round(self.escape["radius_m"] / self.res)), self._inflation())  # fmt: skip
        if self.driven is not None:
            driven = np.flatnonzero(self.driven)
            self._mark_driven(driven)
            self._keep_way_back(driven)
        for cells in self.closed:
            _close_unseen(self.costmap, cells, self._inflation())
        for cells in self.spotted:
            self._close_spotted(cells)
        flat, band = self.costmap.reshape(-1), self.site_band
        here, cost = flat[band], self.site_band_cost
        flat[band] = np.where(
            cost >= LETHAL, LETHAL, np.where(here == UNKNOWN, here, np.maximum(here, cost))
        )
        self.ground = self.mapper.ground_z
        self.base_map = Costmap(self.base, resolution=self.res, origin=self.origin)
        self.controller_map = Costmap(self.costmap, resolution=self.res, origin=self.origin)

    def _close_site_edge(self, rows: int, cols: int) -> None:
        """The cells more than SITE_EDGE_SLACK_M beyond the site are closed to the planner
        and the controller (lethal, and inflated as the mapper inflates): past the site's
        edge no sweep sees ground (a simulated world ends there), and a plan along the
        edge through that unseen ground, with the controller keeping off it, stood the
        rover still (moon seed 1 at c554345 stood 8 s at a time, ten times, on a plan
        0.5 m inside the edge). Kept as flat indices and costs of the band the closing
        reaches (`_refresh_view` lays it over each new costmap)."""
        centres_x = self.origin[0] + (np.arange(cols) + 0.5) * self.res
        centres_y = self.origin[1] + (np.arange(rows) + 0.5) * self.res
        beyond = np.maximum(np.abs(centres_x)[None, :], np.abs(centres_y)[:, None])
        closed = np.where(beyond > self.site_half_m + SITE_EDGE_SLACK_M, LETHAL, 0)
        cost = inflate(closed.astype(np.uint8), **self._inflation()).reshape(-1)
        self.site_band = np.flatnonzero(cost > 0)
        self.site_band_cost = cost[self.site_band]

    def _inflation(self) -> dict:
        """The mapper's inflation, as rascal_nav.mapping.inflate's arguments."""
        c = self.mapper_config
        return {
            "resolution": self.res,
            "inscribed_radius": c["inscribed_radius_m"],
            "inflation_radius": c["inflation_radius_m"],
            "cost_scaling_factor": c["cost_scaling_factor"],
        }

    def _drive_over(self, cells) -> None:
        """The footprint covers `cells` (flat indices): those never seen are ground now."""
        if self.driven is None or cells is None or len(cells) == 0:
            return
        self.driven[cells] = True
        self._mark_driven(cells)

    def _mark_driven(self, cells: np.ndarray) -> None:
        """Of `cells` (flat indices the footprint has covered), those the map holds unknown
        are ground to the planner and the controller (in place: the arrays are copies)."""
        for grid in (self.base, self.costmap):
            flat = grid.reshape(-1)
            flat[cells[flat[cells] == UNKNOWN]] = DRIVEN_COST

    def _keep_way_back(self, driven: np.ndarray) -> None:
        """The way the rover came stays a way back: of the cells its footprint covered
        (flat indices), those the map now holds too steep (a crater's wall, seen from its
        floor, reads steeper than on the way in) or within a footprint of a hazard cost
        at most the footprint's margin (252), to the planner and the controller; steep
        ones are ground to the guard. Not where the map holds a rock or a drop (a ledge
        driven down is no way up). Moon seed 6 drove into a crater and stood in a pocket
        of 10 m2 for 250 s, the gap it came in by 407 trail cells too close to the walls."""
        cls = self.classes.reshape(-1)[driven]
        passable = driven[(cls != OBSTACLE) & (cls != NEGATIVE)]
        steep = driven[cls == SLOPE]
        flat = self.costmap.reshape(-1)
        flat[passable] = np.minimum(flat[passable], FOOTPRINT_FREE)
        self.base.reshape(-1)[steep] = DRIVEN_COST

    def _drift_allowance(self) -> float:
        """How far the map may have moved against the rover since the start [m] (the
        mission.blind_drift_* rates over the odometry's distance and turn)."""
        m = self.m
        return (
            m["blind_drift_per_m"] * self.odometer + m["blind_drift_per_rad"] * self.turn_odometer
        )

    def _note_seen(self) -> None:
        """After a sweep: the cells it changed, or put a return in, are as seen now."""
        seen_as = (self.mapper.observations.reshape(-1), self.mapper.base.reshape(-1))
        if self._seen_as is None:
            changed = (seen_as[0] > 0) | (seen_as[1] != UNKNOWN)
        else:
            changed = (seen_as[0] != self._seen_as[0]) | (seen_as[1] != self._seen_as[1])
        self.seen_drift[changed] = self._drift_allowance()
        self._seen_as = seen_as

    def _extend_trail(self, odom) -> None:
        """Driving forward, the rover's pose goes on its trail every TRAIL_STEP_M."""
        if not self.trail:
            self.trail.append(tuple(odom))
            return
        x, y, _ = self.trail[-1]
        dx, dy = odom[0] - x, odom[1] - y
        if math.hypot(dx, dy) > TRAIL_BREAK_M:
            # (Driven off elsewhere, by turns and reversing: not one way back any more.)
            self.trail.clear()
            self.trail.append(tuple(odom))
            return
        if (
            math.hypot(dx, dy) >= TRAIL_STEP_M
            and dx * math.cos(odom[2]) + dy * math.sin(odom[2]) > 0
        ):
            self.trail.append(tuple(odom))

    def _straight_blocked(self, sign: float) -> bool:
        """Moving straight back (sign -1) or forward (+1) on the map alone, blind behind
        (the LIDAR sees 270 degrees ahead), stops short of a cell it holds lethal: the
        guard's check of the footprint moved the blind margin, and the drift allowance."""
        return (
            self.guard.enters_lethal_at(
                self._pose3(), self.base_map, self.covered, back_m=-self.m["blind_margin_m"] * sign
            )
            or self._blind_blocked(sign)
            or self._leaves_site(sign)
        )

    def _leaves_site(self, sign: float) -> bool:
        """Moving straight back (sign -1) or forward (+1), the footprint's edge and the
        blind margin past it would be more than SITE_EDGE_SLACK_M beyond the site."""
        reach = self.model.length_m / 2 + self.m["blind_margin_m"]
        x = self.est[1] + sign * reach * math.cos(self.est[3])
        y = self.est[2] + sign * reach * math.sin(self.est[3])
        return max(abs(x), abs(y)) > self.site_half_m + SITE_EDGE_SLACK_M

    def _straight_back_blocked(self) -> bool:
        """Backing straight would stop where it starts (see the "straight" motion), and
        there is a trail to back out along instead."""
        if self.est is None or self.covered is None:
            return False
        return self._straight_blocked(-1.0) and self._trail_target() is not None

    def _trail_target(self):
        """Backing out along the trail: the newest trail point at least TRAIL_LEAD_M from
        the rover, in the map frame (those nearer are passed, and dropped); None when the
        trail is spent."""
        if self.anchor is None:
            return None
        while self.trail:
            x, y, _ = self.anchor.pose(self.trail[-1])
            if math.hypot(x - self.est[1], y - self.est[2]) >= TRAIL_LEAD_M:
                return x, y
            self.trail.pop()
        return None

    def _lethal_near(self, reach: float):
        """The lethal cells within `reach` of the rover: their centres in the body frame
        (ahead, left) [m] and how far the map may have moved since it saw each (at most
        mission.blind_drift_max_m; see _note_seen)."""
        est, res = self.est, self.res
        rows, cols = self.base.shape
        col, row = (est[1] - self.origin[0]) / res, (est[2] - self.origin[1]) / res
        c0, r0 = max(int(col - reach / res), 0), max(int(row - reach / res), 0)
        c1, r1 = min(int(col + reach / res) + 2, cols), min(int(row + reach / res) + 2, rows)
        window = self.base[r0:r1, c0:c1]
        rr, cc = np.nonzero((window >= LETHAL) & (window != UNKNOWN))
        rr, cc = rr + r0, cc + c0
        dx = self.origin[0] + (cc + 0.5) * res - est[1]
        dy = self.origin[1] + (rr + 0.5) * res - est[2]
        cos_h, sin_h = math.cos(est[3]), math.sin(est[3])
        ahead, left = dx * cos_h + dy * sin_h, -dx * sin_h + dy * cos_h
        drift = self._drift_allowance() - self.seen_drift[rr * cols + cc]
        return ahead, left, np.clip(drift, 0.0, self.m["blind_drift_max_m"])

    def _blind_blocked(self, sign: float) -> bool:
        """Backing up (sign -1; forward +1) blind, beyond the guard's check of the
        footprint moved the blind margin back: a lethal cell lies within that margin of
        the rear (front) edge, widened on every side by how far the map may have moved
        since it saw that cell. The map frame follows the filter and the odometry drifts,
        so a rock mapped many metres ago is not quite where the map holds it (rockyard
        seed 6 under LIDAR dropouts backed into one held 0.15-0.3 m off). Cells never
        seen do not stop it: behind the rover they are the rule, and a rover that may not
        back off a phantom obstacle in front is trapped (every LIDAR-spurious mission
        stood still so)."""
        m, res = self.m, self.res
        blind, most = m["blind_margin_m"], m["blind_drift_max_m"]
        half_l, half_w = self.model.length_m / 2, self.model.width_m / 2
        reach = math.hypot(half_l + blind + most, half_w + most) + res
        ahead, left, drift = self._lethal_near(reach)
        # A cell is res across: its nearest point is up to half of it nearer than its centre.
        ahead = sign * ahead
        near = (
            (ahead > half_l)
            & (ahead <= half_l + blind + drift + res / 2)
            & (np.abs(left) <= half_w + drift + res / 2)
        )
        return bool(near.any())

    def _turn_on_stale_map(self) -> bool:
        """A lethal cell within the turning margin of the circle the corners sweep turning
        in place, once that margin is widened by how far the map may have moved
        since it saw the cell: the turn would trust a map that may be off by more than
        its margin (mars seed 6 under GPS multipath turned into a rock held 0.3 m off,
        3 m of driving after the sweep that saw it)."""
        radius = math.hypot(self.model.length_m / 2, self.model.width_m / 2)
        radius += self.turn_margin_m
        reach = max(self.m["blind_drift_max_m"], MOVING_SWEEP_ERROR_M)
        ahead, left, drift = self._lethal_near(radius + reach)
        if self.odometer > self.stood_at_odometer:
            # Its map here is the moving sweeps' (they place a rock up to 0.2 m off).
            drift = np.maximum(drift, MOVING_SWEEP_ERROR_M)
        return bool((np.hypot(ahead, left) <= radius + drift).any())

    @property
    def state(self) -> str:
        return self.machine.state

    def operator(self, command) -> None:
        """An operator input (Goal, Cancel, Takeover, Teleop, Release, Stop, Resume),
        taken at the next step."""
        if not isinstance(command, OPERATOR_INPUTS):
            raise TypeError(f"not an operator input: {command!r}")
        if isinstance(command, Goal) and not (
            math.isfinite(command.x) and math.isfinite(command.y)
        ):
            raise ValueError(f"goal ({command.x}, {command.y}): not finite")
        if isinstance(command, Teleop) and not (
            math.isfinite(command.v) and math.isfinite(command.omega)
        ):
            raise ValueError(f"teleop ({command.v}, {command.omega}): not finite")
        if isinstance(command, Stop | Resume | Teleop):
            self._take_now(command)  # the e-stop and teleop never wait for Initial
        else:
            self._operator.append(command)

    def collected_result(self, result: CollectResult) -> None:
        """What the robot's arm did with a CollectRequest."""
        request = result.request
        track = self.tracker.tracks[request.track_id]
        if result.collected:
            track.state = "collected"
            self.collected.append(
                {
                    "t": self.t,
                    "rock": result.rock_id,
                    "colour": track.colour,
                    "points": result.points,
                }
            )
        else:
            track.state = "missed"
            self.abandoned.append({"t": self.t, "track": request.track_id, "reason": result.reason})
            if request.track_id not in self.nudged and not self._straight_blocked(1.0):
                # The rover stops its arm's margin inside the reach of the rock's track,
                # and a track seen from afar stands short of a small rock along the
                # bearing it was seen on (about as range^2: benches/sightings.py): of the
                # arm's misses on mars at 6ed1e2b, 20 of 57 had the rock 0.85-1.2 m off,
                # just past the 0.9 m reach. So it moves that margin on, and tries once
                # more (the straight move's own checks, and the guard, stop it short).
                # It moves on until the track is NUDGE_TRACK_AHEAD_M ahead of its centre:
                # the rock, missed, stands farther than the reach (see there).
                self.nudged.add(request.track_id)
                self.nudge = request
                margin = self.m["rock_arrival_inside_reach_m"]
                along, _ = Rigid2(*self.est[1:4]).local(track.x, track.y)
                reach = self.model.reach_from_centre_m
                distance = min(max(margin, along - NUDGE_TRACK_AHEAD_M), reach)
                self._post(Event.Nudge(distance, f"the arm missed {track.colour} rock {track.id}"))

    # One step.

    def step(self, frame: SensorFrame) -> Published:
        """One tick: the sensors up to `frame.t` in, the command out."""
        self.t = t = frame.t
        m = self.m
        out = self._out = Published(t, (0.0, 0.0), [], self.state, None, None, None)
        self.scans["t"].extend(frame.scan_t.tolist())
        self.scans["tilt"].extend(frame.scan_tilt.tolist())
        self.scans["ranges"].extend(list(frame.scan_ranges))
        self._localize(frame)
        position = None if self.filtered is None else self.filtered[1:3]
        self.health.feed(frame, self._position_sigma(), position)
        out.health = self.health.active
        out.pose = self.filtered
        out.map_pose = None if self.est is None else tuple(self.est[1:4])
        if self.est is not None:
            self._post(Event.Tick(t, self.est[1], self.est[2], self.est[3]))
            self._drain()
        if self.state == "Initial":
            # The calibration drive, straight ahead until the pose is good. The particle
            # filter needs no calibration (it starts at the first fix), only to have seen
            # the rover move: ready once its heading is sure, at once if it already is.
            if self.localizer.started and self.est is not None and self._heading_ready():
                self._post(Event.PoseReady())
                self._drain()
            else:
                self.v, self.omega = m["calibration_speed_mps"], 0.0
            if self.est is not None:
                self._drive_over(self.guard.cells_under(self._pose3(), self.base_map))
            return self._finish(out)
        while self._operator:
            self._take(self._operator.popleft())
        self._drain()
        if frame.images and t - self.last_detect >= m["camera_period_s"] and self.est is not None:
            self.last_detect = t
            self._classify(frame.images[-1][1], out)
            self._withdraw_for_a_rock()
        if self.state == "Wait" and self.mode == "auto" and self.accepts_goals:
            if not (self._trapped() and self._escape()):
                self._next_goal()
            self._drain()
        # Cells under the footprint now (the estimate does not change before the guard).
        self.covered = self.guard.cells_under(self._pose3(), self.base_map)
        covered_for = (self.est, self.base)
        if self.mode == "teleop":
            self.v, self.omega = self.teleop_cmd
        else:
            self._act(out)
        self._hold_tilt(self._look_ahead_tilt())
        self._drain()
        self._guard(out)
        # From the pose and map the step ends with: an anchoring moves the pose, and a
        # sweep the map, under a rover that has not moved.
        if self.est is not covered_for[0] or self.base is not covered_for[1]:
            self.covered = self.guard.cells_under(self._pose3(), self.base_map)
        if self.sweep_from is None and len(self.scans["t"]) > SCANS_MAX:
            dropped = len(self.scans["t"]) - SCANS_KEPT
            for k in self.scans:
                del self.scans[k][:-SCANS_KEPT]
            if self.moving_from is not None:  # (an index into the scans kept)
                self.moving_from = max(0, self.moving_from - dropped)
            self.looked_to = max(0, self.looked_to - dropped)
        out.footprint_cells = self.covered
        self._drive_over(self.covered)
        return self._finish(out)

    def _finish(self, out: Published) -> Published:
        if self.mode == "stopped":
            self.v, self.omega, self.motion = 0.0, 0.0, None
        elif self.mode == "auto" and self.health.holding:
            # It cannot localize or cannot see the ground: it stands rather than guess
            # (what it was doing goes on once the condition clears; teleop still drives).
            self.v, self.omega = 0.0, 0.0
        if abs(self.v) > self.speed_limit:
            self.v = math.copysign(self.speed_limit, self.v)
        out.cmd = (self.v, self.omega)
        out.state = self.state
        out.mode = self.mode
        if self.filtered is not None and self.est is not None:
            # Where the mission's frame is in the world, by the filter's pose.
            frame = Rigid2.between(self.filtered[1:4], self.est[1:4])
            out.map_in_world = (frame.x, frame.y, frame.heading)
        out.transitions = self.machine.log_since(self._logged)
        self._logged += len(out.transitions)
        if len(self.mode_log) > self._mode_logged:
            out.transitions = [*out.transitions, *self.mode_log[self._mode_logged :]]
            self._mode_logged = len(self.mode_log)
        self.guard.commanded(self.v, self.omega, self.tick_s)
        return out

    def _pose3(self) -> Pose2:
        return Pose2(self.est[1], self.est[2], self.est[3])

    def _heading_ready(self) -> bool:
        if self.m["pose_filter"] != "upf":
            return True
        cov = self.localizer.covariance
        return cov is not None and math.sqrt(max(cov[5], 0.0)) <= self.m["ready_heading_sigma_rad"]

    def _position_sigma(self) -> float | None:
        """The pose filter's position standard deviation now [m] (None before it starts)."""
        cov = getattr(self.localizer, "covariance", None)
        if cov is None:
            return None
        return math.sqrt(max(cov[0], cov[3], 0.0))

    def _localize(self, frame: SensorFrame) -> None:
        if isinstance(self.localizer, OdometryFusion):
            estimate = self.localizer.feed_frame(frame)
        else:
            wheels = self.wheel_repair(frame.wheels, frame.imu, self.health)
            estimate = self.localizer.feed(frame.imu, wheels, frame.gps)
        odom = self.localizer.odometry
        if self.last_odom is not None:
            moved = math.dist(self.last_odom[:2], odom[:2])
            self.odometer += moved
            if moved > 0.0:
                self.still_since = self.t
            self.turn_odometer += abs(_wrap(odom[2] - self.last_odom[2]))
        self.last_odom = odom
        self._extend_trail(odom)
        if estimate is not None:
            self.filtered = estimate
            if self.anchor is None or self.state == "Initial":
                self._reanchor()  # no map yet: the map frame follows the filter
            else:
                est = self.est = (estimate[0], *self.anchor.pose(odom), estimate[4], estimate[5])
                self.poses.append((est[0], est[1], est[2], 0.0, est[4], est[5], est[3]))

    def _classify(self, image, out: Published) -> None:
        camera = self.robot.camera
        if camera is None:
            return
        est, res, origin = self.est, self.res, self.origin
        pose5 = (est[1], est[2], est[3], est[4], est[5])
        heights = self.ground

        def ground(x, y):
            r, c = int((y - origin[1]) // res), int((x - origin[0]) // res)
            inside = 0 <= r < heights.shape[0] and 0 <= c < heights.shape[1]
            return float(heights[r, c]) if inside else math.nan

        ends_at = self.site_half_m - SITE_ENDS_WITHIN_M

        def site_ends(x, y):
            return max(abs(x), abs(y)) > ends_at

        under = ground(est[1], est[2])
        rover_z = under + self.robot.wheel_radius_m if math.isfinite(under) else 0.0
        for d in detect(image):
            placed = camera.ground_point(d.u, d.v, pose5, ground, rover_z, site_ends)
            if placed is not None:
                xy, on_map = placed
                self.tracker.add(d.colour, xy, d.confidence, (est[1], est[2]), on_map)
                out.detections.append((d.colour, float(xy[0]), float(xy[1])))
        if self.coverage is not None and "camera.blind" not in self.health.active:

            def heights_at(xs, ys):
                r = ((ys - origin[1]) // res).astype(int)
                c = ((xs - origin[0]) // res).astype(int)
                inside = (r >= 0) & (r < heights.shape[0]) & (c >= 0) & (c < heights.shape[1])
                z = np.full(xs.shape, np.nan)
                z[inside] = heights[r[inside], c[inside]]
                return z

            self.coverage.look(est[1], est[2], est[3], heights_at, rover_z + camera.mount_z)

    # Operator inputs.

    def _set_mode(self, mode: str, reason: str) -> None:
        """The operator's mode changes (auto, teleop, stopped), logged as a transition."""
        if mode != self.mode:
            self.mode_log.append({"t": self.t, "from": self.mode, "to": mode, "reason": reason,
                                  "kind": "mode"})  # fmt: skip
            self.mode = mode

    def set_speed_limit(self, limit_mps: float) -> None:
        """The operator's speed limit (a live parameter): the controller's rollouts and
        every command keep under it, the robot model's limit at most."""
        if not (math.isfinite(limit_mps) and limit_mps > 0):
            raise ValueError(f"speed limit {limit_mps}: must be a positive number of m/s")
        self.speed_limit = min(float(limit_mps), self.model.max_speed_mps)
        self.controller = _core.Controller(
            {**self.controller_config, "max_speed_mps": self.speed_limit}
        )

    def _take_now(self, command) -> None:
        if isinstance(command, Stop):
            self.motion = None
            self._set_mode("stopped", "operator e-stop")
        elif isinstance(command, Resume):
            if self.mode == "stopped":
                self._set_mode("auto", "operator resume")
                self._resume_goal()
        elif isinstance(command, Teleop):
            self.teleop_cmd = (float(command.v), float(command.omega))

    def _take(self, command) -> None:
        if isinstance(command, Goal) and not self.accepts_goals:
            self.refused.append(
                {"t": self.t, "input": repr(command), "reason": "no map: goals off"}
            )
        elif isinstance(command, Goal):
            self._give_goal("operator", command.x, command.y, "operator", frame=command.frame)
        elif isinstance(command, Cancel):
            self._post(Event.Cancel(), operator=True)
        elif isinstance(command, Takeover):
            if self.mode != "stopped":
                self.motion, self.teleop_cmd = None, (0.0, 0.0)
                self._set_mode("teleop", "operator takeover")
        elif isinstance(command, Release):
            if self.mode == "teleop":
                self._set_mode("auto", "operator release")
                self._resume_goal()

    def _resume_goal(self) -> None:
        """Back from teleop or the e-stop: the current goal again, with a fresh scan and
        plan from where the rover is now (the state machine takes a goal in any state)."""
        goal = self.machine.goal
        self.v, self.omega, self.motion = 0.0, 0.0, None
        if goal is not None:
            recoveries = self.goal_recoveries.get(goal.id)
            self._post(Event.Goal(goal.id, goal.x, goal.y, goal.source, recoveries))

    # The state machine's events and actions.

    def _post(self, event: Event, operator: bool = False) -> None:
        self._events.append((event, operator))

    def _drain(self) -> None:
        """Every queued event to the state machine, and its actions done, in order. An
        operator's event the state cannot take is refused and kept in `refused`; one of
        the navigator's own is a bug and raises."""
        while self._events:
            event, operator = self._events.popleft()
            try:
                actions = self.machine.handle(event)
            except MissionTransitionError as e:
                if not operator:
                    raise
                self.refused.append({"t": self.t, "input": repr(event), "reason": str(e)})
                continue
            for action in actions:
                self._do(action)

    def _do(self, a: Action) -> None:
        if isinstance(a, Action.Stop):
            self.v, self.omega, self.motion = 0.0, 0.0, None
        elif isinstance(a, Action.FaceGoal):
            self.motion = ("face", (a.x, a.y, False))  # (not yet looked: see _act)
            self.sweep_from = None
        elif isinstance(a, Action.Sweep):
            self.v, self.omega, self.motion = 0.0, 0.0, None
            self.swept_on_the_move = self._map_fresh_ahead()
            self._reanchor()
            if self.swept_on_the_move:
                # Sweeps on the move have mapped what lies ahead: no stop to sweep.
                self.sweeps_skipped += 1
                self._post(Event.SweepDone())
            else:
                self.sweep_from = len(self.scans["t"])
            self.backed_up = False
        elif isinstance(a, Action.Plan):
            self._plan(self._current_goal((a.x, a.y)))
        elif isinstance(a, Action.FollowPlan):
            self.motion = ("follow", None)
            self.shimming, self.backed_out_m = False, 0.0
            self.moving_from = len(self.scans["t"])
        elif isinstance(a, Action.BackUp | Action.Forward | Action.Turn):
            self.backed_up = True  # (a recovery or an operator's move: sweep after it)
            self._move(a)
        elif isinstance(a, Action.GoalDone):
            self._finish_goal(a.id, reached=True)
        elif isinstance(a, Action.GoalAbandoned):
            self._finish_goal(a.id, reached=False, reason=a.reason)

    def _move(self, a: Action) -> None:
        if isinstance(a, Action.BackUp) and a.retrace and self._straight_back_blocked():
            # Backing straight is blocked where it stands: back out the way it came.
            self.motion = ("retrace", (a.distance_m, self.odometer))
        elif isinstance(a, Action.BackUp | Action.Forward):
            sign = -1.0 if isinstance(a, Action.BackUp) else 1.0
            # (A nudge's collect request goes out when the move is done.)
            then = self.nudge if isinstance(a, Action.Forward) else None
            self.motion, self.nudge = ("straight", (sign, a.distance_m, self.odometer), then), None
        elif isinstance(a, Action.Turn):
            self.motion = ("turn", (a.angle_rad, self.turn_odometer, self.t))

    def _map_fresh_ahead(self) -> bool:
        """Whether Scan may skip its standing sweep (mission.map_while_following): not
        after a recovery or an operator's move, nor when the last standing sweep is
        more than STAND_EVERY_S old; only where a sweep, within SKIP_SWEEP_AFTER_M of
        driving, has mapped the corridor of the rover's width ahead of it up to
        SKIP_SWEEP_AHEAD_M (unseen in at most SKIP_SWEEP_UNSEEN of its cells)."""
        if not self.m["map_while_following"] or self.backed_up:
            return False
        if self.t - self.stood_at > STAND_EVERY_S:
            return False  # (the health judges the gyro's bias standing: see STAND_EVERY_S)
        if self.odometer - self.swept_at_odometer > SKIP_SWEEP_AFTER_M:
            return False
        _, x, y, heading = self.est[:4]
        along = np.arange(0.5, SKIP_SWEEP_AHEAD_M + 1e-9, self.res)
        across = np.linspace(-self.model.width_m / 2, self.model.width_m / 2, 5)
        a, c = np.meshgrid(along, across)
        cos, sin = math.cos(heading), math.sin(heading)
        rows = ((y + a * sin + c * cos - self.origin[1]) // self.res).astype(int).ravel()
        cols = ((x + a * cos - c * sin - self.origin[0]) // self.res).astype(int).ravel()
        n_rows, n_cols = self.costmap.shape
        inside = (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)
        if not inside.all():
            return False
        unseen = float((self.costmap[rows, cols] == UNKNOWN).mean())
        return unseen <= SKIP_SWEEP_UNSEEN

    def _give_goal(
        self, kind: str, x: float, y: float, source: str, track=None, frame="world",
        recoveries: int | None = None,
    ):  # fmt: skip
        """A goal in the map frame (a rock's track, an operator's in "map") or in the
        world (then placed where the filter says it is from the rover); `recoveries`: what
        it is worth (mission.max_recoveries when None)."""
        goal_id = self.next_id
        self.goal_recoveries[goal_id] = recoveries
        self.next_id += 1
        self.goal_ids[goal_id] = (kind, track)
        self.goal_from[goal_id] = (self.est[1], self.est[2])
        if kind == "rock" or frame == "map":
            wx, wy = _carried((x, y), self.est, self.filtered)
        else:
            (wx, wy), (x, y) = (x, y), _carried((x, y), self.filtered, self.est)
        self.goals[goal_id] = {
            "id": goal_id, "kind": kind, "source": source, "x": wx, "y": wy, "t_given": self.t,
            "slack_m": self.slack_m[kind], "outcome": "active",
        }  # fmt: skip
        self._post(Event.Goal(goal_id, x, y, source, recoveries))
        self._out.goals.append({"id": goal_id, "x": x, "y": y, "source": source, "t": self.t})

    def _next_goal(self) -> None:
        """The rover's own next goal: the best rock confirmed, else a lead to look at
        (one whose look is worth its way: _look_at), else the next place to explore from
        (the next ring waypoint without a camera)."""
        here, sightings = (self.est[1], self.est[2]), self.m["rock_min_sightings"]
        best = self.tracker.best(here, sightings, distance=self._way_to)
        if best is not None:
            best.state = "goal"
            self._give_goal("rock", best.x, best.y, "classifier", track=best.id)
            return
        lead = self.tracker.lead(here, min_sightings=sightings)
        while lead is not None and not self._look_at(lead):
            lead = self.tracker.lead(here, min_sightings=sightings)
        if lead is not None:
            return
        if self.coverage is not None:
            self._explore()
        elif self.waypoints:
            wx, wy = self.waypoints.pop(0)
            self._give_goal("waypoint", wx, wy, "classifier")

    def _withdraw_for_a_rock(self) -> None:
        """Following the way to a place to look from (or at a lead), a rock confirmed: the
        goal is withdrawn (given up as replaced) and the rock becomes the next goal where it
        was seen, rather than after the rest of the way there and back."""
        goal = self.machine.goal
        if goal is None or self.mode != "auto" or self.state != "Follow":
            return
        kind = self.goal_ids.get(goal.id, ("", None))[0]
        if kind != "waypoint" or self.goals[goal.id]["source"] != "classifier":
            return
        n = self.m["rock_min_sightings"]
        rock = next(
            (t for t in self.tracker.tracks if t.state in ("seen", "looked") and t.confirmed(n)),
            None,
        )
        if rock is not None:
            self.v, self.omega, self.motion = 0.0, 0.0, None
            self._post(Event.Withdraw(f"{rock.colour} rock {rock.id} confirmed on the way"))
            self._drain()

    def _withdraw_a_long_look(self, length_m: float) -> bool:
        """Planned again on the way to look at a lead, the plan has grown past what the
        straight line allows (LOOK_DETOUR): the look is withdrawn (given up as replaced)
        and the lead looked at no more. True when it is."""
        goal = self.machine.goal
        if goal is None or self.mode != "auto":
            return False
        kind, ref = self.goal_ids.get(goal.id, ("", None))
        straight = math.dist((self.est[1], self.est[2]), (goal.x, goal.y))
        if kind != "waypoint" or ref is None or _look_worth_its_way(length_m, straight):
            return False
        self.tracker.tracks[ref].looks = LEAD_LOOKS
        self._post(
            Event.Withdraw(f"the look's plan is {length_m:.0f} m for {straight:.0f} m straight")
        )
        return True

    def _withdraw_a_detour(self, length_m: float) -> bool:
        """Planned again on the way to a place to look from, the view is worth under
        VIEW_KEPT_SHARE of what it was when chosen (its ground never looked at per metre
        of the plan, exploration.view_worth): the way has grown round what the sweeps
        found since, or the camera has covered the ground on the way. It is withdrawn
        (given up as replaced) and the next view chosen from here. True when it is."""
        goal = self.machine.goal
        if goal is None or self.mode != "auto" or goal.id not in self.views:
            return False
        worth = view_worth(self.coverage.gain(*self.views[goal.id]), length_m)
        chosen = self.goals[goal.id]["view_worth"]
        if worth >= VIEW_KEPT_SHARE * chosen:
            return False
        # Not proposed again near there; the state machine stops the rover as it gives
        # the goal up.
        self.coverage.fail(*self.views[goal.id])
        self._post(
            Event.Withdraw(
                f"the view is worth {worth:.1f} m^2/m on a {length_m:.0f} m plan, "
                f"{chosen:.1f} when chosen"
            )
        )
        return True

    def _trapped(self) -> bool:
        """The last TRAPPED_GOALS goals (not counting those replaced) were all given up,
        and the rover is within TRAPPED_MOVED_M of where it was when each was given."""
        ended = [g for g in self.goals.values() if g["outcome"] != "replaced"]
        last = ended[-TRAPPED_GOALS:]
        if len(last) < TRAPPED_GOALS or any(g["outcome"] != "abandoned" for g in last):
            return False
        here = (self.est[1], self.est[2])
        return all(math.dist(self.goal_from[g["id"]], here) < TRAPPED_MOVED_M for g in last)

    def _escape(self) -> bool:
        """A goal out of the pocket the map has closed round the rover (rascal_nav.escape):
        the slope cells round it relaxed, the nearest place the map holds free that a
        plan over them reaches. False when there is none, or the escapes from here are
        spent (then the rover goes on taking goals)."""
        here = (self.est[1], self.est[2])
        before = [e for e in self.escapes if math.dist(e["from"], here) < TRAPPED_MOVED_M]
        if len(before) >= ESCAPE_TRIES:
            return False
        radius = ESCAPE_RADIUS_M + ESCAPE_RADIUS_STEP_M * len(before)
        normal = self.costmap
        self.escape = {"at": self._cell_of(*here), "radius_m": radius}
        self._refresh_view()
        start = _nearest_free(self.costmap, self.escape["at"], self._start_slack(), 253)
        cell = escape_target(
            normal, self.costmap, start, int(round(ESCAPE_MIN_M / self.res)),
            int(round(radius / self.res)), self.safe_cost, self.res,
        )  # fmt: skip
        record = {"t": self.t, "from": here, "radius_m": radius, "to": None}
        self.escapes.append(record)
        if cell is None:
            self.escape = None
            self._refresh_view()
            record["outcome"] = "no way out"
            return False
        x = self.origin[0] + (cell[1] + 0.5) * self.res
        y = self.origin[1] + (cell[0] + 0.5) * self.res
        record["to"], self.escape["goal"] = (x, y), self.next_id
        self._give_goal("escape", x, y, "classifier", frame="map")
        return True

    def _explore(self) -> None:
        """The next place to look from (exploration.CameraCoverage.next_view): a waypoint
        on ground the sweeps have mapped and found passable (only if none is worth a
        visit, on ground not yet seen), inside the site by the map frame's drift and more,
        that a plan on the map as it is reaches (EXPLORE_PLANS). Views on unseen ground
        lie past crater rims and crests: on the Moon at 7a044c6 those 12-16 m off were
        given up 26% of the time and 47% of those 16-20 m off, 8-9% at 4-12 m; on the
        rock yard 0-7% under 16 m (benches/views_by_distance.py)."""
        lethal = self.safe_cost
        slack = int(round(self.slack_m["waypoint"] / self.res))

        def usable(x, y, unseen_too):
            r, c = self._cell_of(x, y)
            inside = 0 <= r < self.costmap.shape[0] and 0 <= c < self.costmap.shape[1]
            if not inside:
                return False
            cost = self.costmap[r, c]
            return cost < lethal or (unseen_too and cost == UNKNOWN)

        planned = {}

        def way(x, y):
            # As the goal's plan will be found (_find_path): what it is worth is that.
            try:
                planned[(x, y)] = float(self._plan_either_margin((x, y), slack)[0].length_m)
            except PlanningError:
                planned[(x, y)] = None
            return planned[(x, y)]

        here = (self.est[1], self.est[2])
        for unseen_too in (False, True):
            view = self.coverage.next_view(
                here, EXPLORE_MARGIN_M, lambda x, y, u=unseen_too: usable(x, y, u), way,
                EXPLORE_PLANS,
            )  # fmt: skip
            if view is not None:
                break
        if view is not None:
            metres = planned.get(view) or math.dist(here, view)
            goal_id = self.next_id
            self.views[goal_id] = view
            self._give_goal(
                "waypoint", view[0], view[1], "classifier", frame="map",
                recoveries=VIEW_RECOVERIES,
            )  # fmt: skip
            # What it was worth when chosen, in its record (see _withdraw_a_detour).
            self.goals[goal_id]["view_worth"] = view_worth(self.coverage.gain(*view), metres)

    def _look_at(self, lead) -> bool:
        """A lead (a rock seen only from afar) is looked at from LOOK_STANDOFF_M short of
        it, on the way from here: a waypoint from which its sightings fall on the mapped
        ground and within the confirming range. Its far sightings' error runs along the
        bearing, so the rock, if there is one, lies ahead of that point too.

        Looked at again (LEAD_LOOKS), or first from within the standoff, the waypoint is
        the lead itself, reached by the plan's slack: Scan faces it from where the rover
        is and sweeps the ground round it, and the camera sees it from nearer as the
        rover drives on. Confirmed, the look gives way to the rock (_withdraw_for_a_rock).

        Its way is planned first: with no plan, or one longer than the straight line
        allows (LOOK_DETOUR), the lead is looked at no more. True when a look is given.
        """
        track = self.tracker.tracks[lead.id]
        track.state, track.looks = "looked", track.looks + 1
        x, y = self.est[1], self.est[2]
        d = math.dist((x, y), (lead.x, lead.y))
        wx, wy = lead.x, lead.y
        if track.looks == 1 and d > LOOK_STANDOFF_M + self.arrived_m["waypoint"]:
            f = (d - LOOK_STANDOFF_M) / d
            wx, wy = x + f * (lead.x - x), y + f * (lead.y - y)
        else:
            track.looks = LEAD_LOOKS
        try:
            slack = int(round(self.slack_m["waypoint"] / self.res))
            metres = float(self._plan_either_margin((wx, wy), slack)[0].length_m)
        except PlanningError:
            metres = math.inf
        if not _look_worth_its_way(metres, math.dist((x, y), (wx, wy))):
            track.looks = LEAD_LOOKS
            return False
        self._give_goal("waypoint", wx, wy, "classifier", track=lead.id, frame="map")
        return True

    def _reanchor(self) -> None:
        """Before a sweep (the rover stands still) the map frame moves towards the
        filter's pose, by at most a few centimetres (mission.anchor_*): between sweeps
        the mission's pose moves with the odometry only, so what the sweeps mapped stays
        where it is relative to the rover while the filter's pose moves with each GPS
        fix; the map frame follows the filter slowly, so that goals given in the world
        stay where they are. The step is earned by the driving and turning since the
        last anchoring, and waits (kept) while a lethal cell lies within ANCHOR_CLEAR_M
        of the corners' circle (see there)."""
        m, filtered = self.m, self.filtered
        odom, mine = self.localizer.odometry, (filtered[1], filtered[2], filtered[3])
        if self.anchor is None or self.state == "Initial":
            self.anchor = MapAnchor.between(mine, odom)
        else:
            reach = math.hypot(self.model.length_m / 2, self.model.width_m / 2) + ANCHOR_CLEAR_M
            ahead, left, _ = self._lethal_near(reach)
            if (np.hypot(ahead, left) <= reach).any():
                return
            moved = self.odometer - self.anchored_at[0]
            turned = self.turn_odometer - self.anchored_at[1]
            self.anchor = self.anchor.towards(
                mine, odom, m["anchor_step_per_m"] * moved + m["anchor_step_per_rad"] * turned,
                m["anchor_turn_per_m"] * moved + m["anchor_turn_per_rad"] * turned,
            )  # fmt: skip
        self.anchored_at = (self.odometer, self.turn_odometer)
        est = self.est = (filtered[0], *self.anchor.pose(odom), filtered[4], filtered[5])
        # The sweep's scans all come after this: poses from the new anchor only.
        self.poses[:] = [(est[0], est[1], est[2], 0.0, est[4], est[5], est[3])]

    def _current_goal(self, fallback):
        """A rock's goal moves with its track: nearer sightings place it better."""
        goal = self.machine.goal
        if goal is not None and self.goal_ids.get(goal.id, ("", None))[0] == "rock":
            track = self.tracker.tracks[self.goal_ids[goal.id][1]]
            return (track.x, track.y)
        return fallback

    def _finish_goal(self, goal_id: int, reached: bool, reason: str = "") -> None:
        what = self.goal_ids.get(goal_id)
        if what is None:
            return
        record = self.goals[goal_id]
        record["t_end"] = self.t
        if reached:
            record["outcome"] = "reached"
        else:
            record["outcome"] = "replaced" if reason.startswith("replaced") else "abandoned"
            record["reason"] = reason
        kind, ref = what
        if self.escape is not None and self.escape.get("goal") == goal_id:
            # Out (or not): the map as the sweeps have it again.
            self.escapes[-1]["outcome"] = "reached" if reached else reason
            self.escape = None
            self._refresh_view()
        view = self.views.pop(goal_id, None)
        if view is not None and not reached and not reason.startswith("replaced"):
            self.coverage.fail(*view)
        if kind == "waypoint" and ref is not None:
            # A look at a lead ended (reached, given up or replaced): not confirmed, the
            # lead may be looked at again.
            lead = self.tracker.tracks[ref]
            n = self.m["rock_min_sightings"]
            if lead.state == "looked" and not lead.confirmed(n) and lead.looks < LEAD_LOOKS:
                lead.state = "seen"
        if kind != "rock":
            return
        track = self.tracker.tracks[ref]
        if reached:
            # The arm is the robot's: the request goes out, its result comes back.
            self._out.requests.append(CollectRequest(goal_id, ref, track.colour))
            return
        track.state = "abandoned"
        self.abandoned.append({"t": self.t, "track": ref, "reason": reason})

    def _way_to(self, track) -> float | None:
        """Metres of the plan from the rover to `track` on the current map (the safe
        margin, a rock's slack), None where there is none: what ranks rocks to collect."""
        t0 = time.perf_counter()
        try:
            slack = int(round(self.slack_m["rock"] / self.res))
            return float(self._plan_to((track.x, track.y), slack, self.safe_cost).length_m)
        except PlanningError:
            return None
        finally:
            self.timings["rank_ms"].append(1e3 * (time.perf_counter() - t0))

    def _plan_to(self, goal_xy, slack: int, lethal: int):
        """A* on the current map from the rover to `goal_xy` through cells under
        `lethal`: from the nearest free cell within mission.start_slack_m of the rover
        (inside the margin already, the controller checks the real footprint against
        lethal cells), to the nearest within `slack` cells of the goal.

        Raises PlanningError."""
        cells, to_cell = self.costmap, self._cell_of
        target = _nearest_free(cells, to_cell(*goal_xy), slack, lethal)
        here = _nearest_free(cells, to_cell(self.est[1], self.est[2]), self._start_slack(), lethal)
        return plan(cells, here, target, resolution=self.res, lethal=lethal)

    def _plan_either_margin(self, goal_xy, slack: int):
        """The plan `_plan_to` finds with the safe margin, else with the footprint's own;
        and which ("safe" or "footprint"). Raises PlanningError when neither finds one."""
        try:
            return self._plan_to(goal_xy, slack, self.safe_cost), "safe"
        except PlanningError:
            return self._plan_to(goal_xy, slack, 253), "footprint"

    def _start_slack(self) -> int:
        """mission.start_slack_m in cells: how far a plan may start from the rover."""
        return int(round(self.m["start_slack_m"] / self.res))

    def _cell_of(self, x: float, y: float) -> tuple[int, int]:
        return int((y - self.origin[1]) // self.res), int((x - self.origin[0]) // self.res)

    def _find_path(self, goal) -> tuple[np.ndarray, float]:
        """A* from the rover to `goal` on the current map: the path's cell centres (N, 2)
        [m] and its length [m]. The safe margin first; the footprint's own where the safe
        one finds nothing.

        Raises PlanningError (every planning failure)."""
        t0 = time.perf_counter()
        res, origin = self.res, self.origin
        active = self.goals.get(self.machine.goal.id) if self.machine.goal is not None else None
        slack = int(round((active["slack_m"] if active else 1.0) / res))
        try:
            p, margin = self._plan_either_margin(goal, slack)
        finally:
            self.timings["plan_ms"].append(1e3 * (time.perf_counter() - t0))
        self.margins[margin] += 1
        self.controller.reset()  # a new plan: the oscillation critic starts afresh
        xy = np.column_stack(
            [origin[0] + (p.cells[:, 1] + 0.5) * res, origin[1] + (p.cells[:, 0] + 0.5) * res]
        )
        return xy, float(p.length_m)

    def _plan(self, goal) -> None:
        try:
            self.path, length_m = self._find_path(goal)
        except PlanningError as e:  # every planning failure is the same event
            if self.swept_on_the_move:
                # No plan on the map the moving sweeps made: the plan is blocked, and a
                # sweep standing still decides (see _map_fresh_ahead).
                self.swept_on_the_move = False
                self.v, self.omega, self.sweep_from = 0.0, 0.0, len(self.scans["t"])
                self.motion = ("resweep", goal)
                return
            self._post(Event.PlanFailed(str(e)))
            return
        self._out.plan = self.path
        self._post(Event.Planned(length_m))
        self._withdraw_a_detour(length_m)

    def _act(self, out: Published) -> None:
        """Do what the state asks."""
        m, est, motion = self.m, self.est, self.motion
        if motion and motion[0] == "face":
            target, looked = motion[1][:2], motion[1][2]
            err = _wrap(math.atan2(target[1] - est[2], target[0] - est[1]) - est[3])
            # Turning in place sweeps the footprint's corners round a circle: with an
            # obstacle inside it, scan where it stands (the LIDAR sees 270 degrees).
            near = self.guard.obstacle_in_turning_circle(
                self._pose3(), self.base_map, self.turn_margin_m
            )
            if abs(err) >= m["face_tolerance_rad"] and not near and not looked:
                if self._turn_on_stale_map():
                    # Look before turning: a sweep where it stands puts what it can see
                    # where it is now, and the turn is checked on that.
                    # (sweep_from: the scans are not trimmed under a sweep.)
                    self.v, self.omega, self.motion = 0.0, 0.0, ("look", target)
                    self.sweep_from = len(self.scans["t"])
                    return
            # Mapping on the move, a goal within the rotation shim's angle is faced on
            # the way: the controller turns onto the plan as it drives (facing took 1.6 s
            # a goal, 90 s a mission on the rock yard at 46ad569). Not after a recovery
            # or an operator's move, when the sweep stands (see _map_fresh_ahead).
            on_the_way = (
                m["map_while_following"] and not self.backed_up and abs(err) < SHIM_ANGLE_RAD
            )
            if abs(err) < m["face_tolerance_rad"] or near or on_the_way:
                self.v, self.omega, self.motion = 0.0, 0.0, None
                self._post(Event.Faced())
            else:
                self.v, self.omega = 0.0, self._facing_rate(err)
        elif motion and motion[0] == "resweep":
            if self._integrate_sweep(self.sweep_from, out) is not None:
                self.sweep_from, self.motion = None, None
                self._plan(motion[1])
        elif motion and motion[0] == "look":
            held = self._standing_for_health()
            if not held and self._integrate_sweep(self.sweep_from, out) is not None:
                self.stood_at, self.stood_at_odometer = self.t, self.odometer
                self.sweep_from, self.motion = None, ("face", (*motion[1], True))
        elif self.state == "Scan/sweeping" and self.sweep_from is not None:
            self._sweep(out)
        elif motion and motion[0] == "follow" and self.path is not None:
            if self.tilt_hold is not None:
                self._look_ahead(out)
            if not (m["map_while_following"] and self._map_on_the_move(out)):
                self._follow()
        elif motion and motion[0] == "straight":
            sign, distance, from_odometer = motion[1]
            blocked = self._straight_blocked(sign)
            if self.odometer - from_odometer >= distance or blocked:
                if motion[2] is not None:
                    self._out.requests.append(motion[2])  # the arm's second try
                self.v, self.omega, self.motion = 0.0, 0.0, None
                self._post(Event.MotionDone())
            else:
                self.v, self.omega = m["straight_speed_mps"] * sign, 0.0
        elif motion and motion[0] == "retrace":
            # A recovery whose straight back is blocked backs out the way it came: its
            # footprint covered that ground (on a ramp's top, ledges ahead and a wall
            # behind its straight back, the rover stood trapped). The guard still checks
            # every command against the map.
            distance, from_odometer = motion[1]
            target = self._trail_target()
            if self.odometer - from_odometer >= distance or target is None:
                self.v, self.omega, self.motion = 0.0, 0.0, None
                self._post(Event.MotionDone())
            else:
                self.v, self.omega = self._back_towards(*target)
        elif motion and motion[0] == "turn":
            # In place by the angle asked, at the facing rate, easing into its end; over
            # early where the corners' circle meets a lethal cell, or when the turn has
            # taken TURN_LATE_S more than twice its time (the wheels held).
            angle, from_turned, since = motion[1]
            left = abs(angle) - (self.turn_odometer - from_turned)
            late = self.t - since > 2.0 * abs(angle) / m["face_max_rate_radps"] + TURN_LATE_S
            near = self.guard.obstacle_in_turning_circle(
                self._pose3(), self.base_map, self.turn_margin_m
            )
            if left <= m["face_tolerance_rad"] or late or near:
                self.v, self.omega, self.motion = 0.0, 0.0, None
                self._post(Event.MotionDone())
            else:
                self.v, self.omega = 0.0, self._facing_rate(math.copysign(left, angle))

    def _facing_rate(self, err: float) -> float:
        """The yaw rate that turns in place through a heading error `err` [rad]: its
        share mission.face_gain_per_s, at most mission.face_max_rate_radps."""
        rate = self.m["face_max_rate_radps"]
        return max(-rate, min(rate, self.m["face_gain_per_s"] * err))

    def _standing_for_health(self) -> bool:
        """A standing sweep that is the first in STAND_EVERY_S waits until the wheels have
        stood STAND_HOLD_S (the health's judgement of the gyro's bias)."""
        return self.t - self.stood_at > STAND_EVERY_S and self.t - self.still_since < STAND_HOLD_S

    def _sweep(self, out: Published) -> None:
        if self._standing_for_health() or self._integrate_sweep(self.sweep_from, out) is None:
            return
        self.stood_at, self.stood_at_odometer = self.t, self.odometer
        self.sweep_from = None
        self._post(Event.SweepDone())

    def _map_on_the_move(self, out: Published) -> bool:
        """Follow: each sweep the tilting LIDAR completes on the move goes into the map,
        every scan placed with its own pose (the mapper interpolates the pose history),
        and the plan is found again from where the rover is: an obstacle the sweep shows
        ahead repairs the plan without a stop. Where no plan is found the old one stands
        and the controller's own checks decide. True when the new plan withdrew the goal
        (a view become a detour: _withdraw_a_detour)."""
        end = self._integrate_sweep(self.moving_from, out)
        if end is None:
            return False
        self.moving_from = end
        try:
            goal = self.machine.goal
            self.path, length_m = self._find_path(self._current_goal((goal.x, goal.y)))
        except PlanningError:
            return False
        self._out.plan = self.path
        return self._withdraw_a_detour(length_m) or self._withdraw_a_long_look(length_m)

    def _look_ahead_tilt(self) -> float | None:
        """The tilt the servo is to hold now [rad], or None to sweep (mission.look_ahead):
        following on its own, the health content with the LIDAR, the plan's next
        LOOK_MAPPED_M over ground sweeps have seen; held until mission.look_ahead_hold_m
        of driving, then swept until a sweep has gone into the map."""
        m = self.m
        if not (m["look_ahead"] and m["map_while_following"] and self.robot.holds_tilt):
            return None
        following = self.motion is not None and self.motion[0] == "follow"
        if self.mode != "auto" or not following or self.path is None or self.est is None:
            return None
        if self.health.holding or LOOK_AHEAD_OFF & set(self.health.active):
            return None
        if self.tilt_hold is not None:
            if self.odometer - self.held_at_odometer > m["look_ahead_hold_m"]:
                return None
        elif self.sweeps_in_map <= self.released_at_sweeps:
            return None
        if not self._corridor_seen(LOOK_MAPPED_M) or self._plan_left_m() < LOOK_END_M:
            return None
        return self.look_tilt

    def _hold_tilt(self, tilt: float | None) -> None:
        """Tell the servo to hold `tilt` [rad] (None: to sweep) if that is new."""
        if (tilt is None) == (self.tilt_hold is None):
            return
        self.tilt_hold = tilt
        self._out.tilt.append(tilt)
        self.health.hold_tilt(self.t, tilt)
        n = len(self.scans["t"])
        if tilt is None:
            self.look_ahead["held_s"] += self.t - self.held_since
            self.released_at_sweeps = self.sweeps_in_map
            self.moving_from = n  # the next sweep starts where the servo sweeps again
        else:
            self.held_at_odometer, self.held_since, self.looked_to = self.odometer, self.t, n

    def _plan_left_m(self) -> float:
        """The plan's length from the point nearest the rover to its end [m]."""
        rest = self._path_ahead(math.inf)
        return float(np.hypot(*np.diff(rest, axis=0).T).sum()) if len(rest) > 1 else 0.0

    def _path_ahead(self, ahead_m: float) -> np.ndarray:
        """The plan's points from the one nearest the rover to `ahead_m` along it."""
        path = self.path
        i = int(np.argmin(np.hypot(path[:, 0] - self.est[1], path[:, 1] - self.est[2])))
        rest = path[i:]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(rest, axis=0).T))])
        return rest[along <= ahead_m]

    def _corridor_seen(self, ahead_m: float) -> bool:
        """Whether the plan's next `ahead_m` (at least a metre of it) runs over ground the
        sweeps have seen: its centre line and the rover's sides, at most LOOK_UNSEEN of
        those cells unseen."""
        ahead = self._path_ahead(ahead_m)
        if len(ahead) < 2 or np.hypot(*(ahead[-1] - ahead[0])) < 1.0:
            return False
        step = np.gradient(ahead, axis=0)
        normal = np.column_stack([-step[:, 1], step[:, 0]])
        normal /= np.maximum(np.hypot(normal[:, 0], normal[:, 1]), 1e-9)[:, None]
        half = self.model.width_m / 2
        xy = np.concatenate([ahead + k * half * normal for k in (-1.0, 0.0, 1.0)])
        rows = ((xy[:, 1] - self.origin[1]) // self.res).astype(int)
        cols = ((xy[:, 0] - self.origin[0]) // self.res).astype(int)
        n_rows, n_cols = self.costmap.shape
        inside = (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)
        if not inside.all():
            return False
        return float((self.costmap[rows, cols] == UNKNOWN).mean()) <= LOOK_UNSEEN

    def _close_spotted(self, cells: np.ndarray) -> None:
        """Cells the look-ahead found (flat indices) lethal to the guard, the planner and
        the controller, inflated as the mapper inflates (in place)."""
        self.base.reshape(-1)[cells] = LETHAL
        _close_unseen(self.costmap, cells, self._inflation(), unseen_only=False)

    def _look_ahead(self, out: Published) -> None:
        """Following with the tilt held: the scans since the last step, at the held tilt,
        checked against the map (rascal_nav.look_ahead.spot); what stands clear of the
        mapped ground in the corridor ahead is lethal at once (laid over every map from
        now on), and the plan is found again from where the rover is, on the move."""
        scans = self.scans
        a, b = self.looked_to, len(scans["t"])
        self.looked_to = self.moving_from = b  # (held scans are no sweep's)
        if b <= a:
            return
        tilts = np.asarray(scans["tilt"][a:b])
        keep = np.abs(tilts - self.tilt_hold) <= LOOK_TILT_TOL_RAD
        if not keep.any():
            return  # (the servo still on its way to the hold)
        self.look_ahead["scans"] += int(keep.sum())
        est = self.est
        # Only the rays that can meet the corridor ahead (within LOOK_SECTOR_RAD of ahead).
        angle_min, step, *limits = self.robot.lidar_angles
        n = len(scans["ranges"][a])
        i0 = max(0, int(math.floor((-LOOK_SECTOR_RAD - angle_min) / step)))
        i1 = min(n, int(math.ceil((LOOK_SECTOR_RAD - angle_min) / step)) + 1)
        points, valid = scan_points(
            np.asarray(scans["ranges"][a:b])[keep][:, i0:i1], tilts[keep],
            (angle_min + i0 * step, step, *limits), self.robot.lidar_mount,
            (est[1], est[2], est[3], est[4], est[5]),
        )  # fmt: skip
        cells = spot(
            points, valid, self.ground, self.origin, self.res, self._path_ahead(LOOK_MAPPED_M),
            self.inscribed_m + LOOK_PAD_M, self.model.clearance_m, self.costmap >= LETHAL - 1,
            (est[1], est[2]),
        )  # fmt: skip
        if len(cells) == 0:
            return
        self.spotted.append(cells)
        self.look_ahead["spotted_cells"] += len(cells)
        self._close_spotted(cells)
        self.base_map = Costmap(self.base, resolution=self.res, origin=self.origin)
        self.controller_map = Costmap(self.costmap, resolution=self.res, origin=self.origin)
        out.costmap = self.costmap
        try:
            goal = self.machine.goal
            self.path, _ = self._find_path(self._current_goal((goal.x, goal.y)))
        except PlanningError:
            return  # (the old plan stands; the controller's and the guard's checks decide)
        self.look_ahead["repairs"] += 1
        out.plan = self.path

    def _integrate_sweep(self, since: int, out: Published) -> int | None:
        """The first whole sweep in the scans from `since` into the map; the index its
        scans end at, or None while it is not complete."""
        scans = self.scans
        tilts = np.array(scans["tilt"][since:])
        bounds = sweep_bounds(tilts, half=bool(self.m["half_sweeps"]))
        if not bounds:
            return None
        a, b = bounds[0]
        a, b = a + since, b + since
        t0 = time.perf_counter()
        ranges = np.array(scans["ranges"][a:b])
        spurious = "lidar.spurious" in self.health.active
        if spurious:
            ranges = despeckle(ranges)  # (clean scans keep every return)
        # Spurious returns that survive put ground where it is not, and the fused heights
        # show ledges that are not there (moon seed 4 stood among them): none looked for
        # while they come.
        self.mapper.ledge_reach_m = 0.0 if spurious else self.mapper_config["ledge_reach_m"]
        self.mapper.integrate(
            np.array(scans["t"][a:b]),
            ranges,
            self.robot.lidar_angles,
            np.column_stack([scans["t"], scans["tilt"]]),
            np.array(self.poses),
        )
        self.timings["map_ms"].append(1e3 * (time.perf_counter() - t0))
        self.sweeps_in_map += 1
        self.swept_at_odometer = self.odometer
        self._refresh_view()
        self._note_seen()
        out.costmap = self.costmap
        return b

    def _follow(self) -> None:
        t0 = time.perf_counter()
        est, path, goal = self.est, self.path, self.machine.goal
        escaping = self.escape is not None and self.escape.get("goal") == goal.id
        reverse = self._reverse_along(path) if escaping else None
        shim = self._rotation_shim(path) if reverse is None else None
        if reverse is not None:
            # The way out is behind the rover (the controller drives forward only).
            decision = Decision.Drive(*reverse, 0.0, 1)
        elif shim is not None:
            decision = Decision.Drive(0.0, shim, 0.0, 1)
        else:
            # To the plan's end: the goal itself may be a rock, or inside its margin.
            end = (float(path[-1, 0]), float(path[-1, 1]), None)
            decision = self.controller.compute(
                self._pose3(), (self.v, self.omega), path, end, self.controller_map
            )
            back = self._back_out_first(decision)
            if back is not None:
                decision = Decision.Drive(*back, 0.0, 1)
        self.timings["control_ms"].append(1e3 * (time.perf_counter() - t0))
        # The goal is reached within its arrival distance of the goal itself, wherever
        # the plan ends: the plan's end is only the nearest cell it could enter, and
        # among rocks the padded footprint may never get there.
        gx, gy = self._current_goal((goal.x, goal.y))
        if math.dist((est[1], est[2]), (gx, gy)) <= self.arrived_m[self.goals[goal.id]["kind"]]:
            decision = Decision.Reached()
        if escaping and isinstance(decision, Decision.Drive):
            # Over slope cells the map holds too steep the IMU judges the ground: tilted
            # past the slope limit, the escape stops.
            roll, pitch = est[4], est[5]
            tilt = math.degrees(math.atan(math.hypot(math.tan(roll), math.tan(pitch))))
            if tilt > self.mapper_config["max_slope_deg"]:
                decision = Decision.Blocked(f"escape: tilted {tilt:.0f} deg, over the slope limit")
        if (
            isinstance(decision, Decision.Drive)
            and shim is None
            and self._stalled_before_unseen(decision.v)
        ):
            decision = Decision.Blocked(
                f"the way ahead stays unseen: stood {STALL_S:.0f} s before ground no sweep "
                "has seen (closed to the planner)"
            )
        if isinstance(decision, Decision.Drive):
            self.v, self.omega = decision.v, decision.omega
        elif isinstance(decision, Decision.Reached):
            self.v, self.omega, self.motion = 0.0, 0.0, None
            self._post(Event.GoalReached())
        else:
            self.v, self.omega, self.motion = 0.0, 0.0, None
            self._post(Event.Blocked(decision.reason))

    def _back_out_first(self, decision) -> tuple[float, float] | None:
        """(v, omega) backing out along the trail, or None: the controller asks to turn in
        place (slower than STALL_SPEED_MPS, at least TURN_IN_PLACE_RADPS) with a lethal
        cell inside the circle the corners sweep and the turning margin (see
        BACK_OUT_MAX_M), and there is a trail to back along."""
        if not isinstance(decision, Decision.Drive) or self.backed_out_m >= BACK_OUT_MAX_M:
            return None
        if abs(decision.v) >= STALL_SPEED_MPS or abs(decision.omega) < TURN_IN_PLACE_RADPS:
            return None
        pose = self._pose3()
        if not self.guard.obstacle_in_turning_circle(pose, self.base_map, self.turn_margin_m):
            return None
        target = self._trail_target()
        if target is None:
            return None
        v, omega = self._back_towards(*target)
        if v == 0.0 or self.guard.command_enters_lethal(pose, (v, omega), self.base_map):
            return None
        self.backed_out_m += abs(v) * self.tick_s
        return v, omega

    def _rotation_shim(self, path) -> float | None:
        """The turn rate [rad/s] of the turn in place to the plan's heading before the
        controller takes over (see SHIM_ANGLE_RAD), or None: the controller drives."""
        est, m = self.est, self.m
        d = np.hypot(path[:, 0] - est[1], path[:, 1] - est[2])
        k = int(np.argmin(d))
        ahead = np.flatnonzero((np.arange(len(path)) > k) & (d >= SHIM_AHEAD_M))
        if len(ahead) == 0:
            self.shimming = False
            return None
        x, y = path[ahead[0]]
        err = _wrap(math.atan2(y - est[2], x - est[1]) - est[3])
        if self.shimming:
            self.shimming = abs(err) >= m["face_tolerance_rad"]
        elif abs(self.v) < STALL_SPEED_MPS and abs(err) >= SHIM_ANGLE_RAD:
            self.shimming = not (
                self.guard.obstacle_in_turning_circle(
                    self._pose3(), self.base_map, self.turn_margin_m
                )
                or self._turn_on_stale_map()
            )
        if not self.shimming:
            return None
        return self._facing_rate(err)

    def _stalled_before_unseen(self, v: float) -> bool:
        """Whether Follow has stood STALL_S before unseen ground on its plan (see
        STALL_SPEED_MPS); then the unseen cells ahead within UNSEEN_CLOSED_M are closed."""
        if abs(v) >= STALL_SPEED_MPS or self.driven is None:
            self.stalled_since = None
            return False
        est, path, res = self.est, self.path, self.res
        d = np.hypot(path[:, 0] - est[1], path[:, 1] - est[2])
        ahead = path[int(np.argmin(d)) :]
        ahead = ahead[np.hypot(ahead[:, 0] - est[1], ahead[:, 1] - est[2]) <= STALL_AHEAD_M]
        # The corridor the padded footprint covers along the plan ahead.
        half_w = self.model.width_m / 2 + self.padding_m
        n_rows, n_cols = self.costmap.shape
        r, c = self._cell_of(est[1], est[2])
        k = int(math.ceil((STALL_AHEAD_M + half_w) / res))
        r0, r1 = max(r - k, 0), min(r + k + 1, n_rows)
        c0, c1 = max(c - k, 0), min(c + k + 1, n_cols)
        rr, cc = np.mgrid[r0:r1, c0:c1]
        unseen = self.costmap[r0:r1, c0:c1] == UNKNOWN
        ux = self.origin[0] + (cc[unseen] + 0.5) * res
        uy = self.origin[1] + (rr[unseen] + 0.5) * res
        gap = np.hypot(ux[:, None] - ahead[None, :, 0], uy[:, None] - ahead[None, :, 1])
        if len(ahead) == 0 or not (gap.min(axis=1, initial=math.inf) <= half_w).any():
            self.stalled_since = None
            return False
        if self.stalled_since is None:
            self.stalled_since = self.t
        if self.t - self.stalled_since < STALL_S:
            return False
        self.stalled_since = None
        k = int(math.ceil(UNSEEN_CLOSED_M / self.res))
        r0, r1 = max(r - k, 0), min(r + k + 1, n_rows)
        c0, c1 = max(c - k, 0), min(c + k + 1, n_cols)
        rr, cc = np.mgrid[r0:r1, c0:c1]
        dx = self.origin[0] + (cc + 0.5) * self.res - est[1]
        dy = self.origin[1] + (rr + 0.5) * self.res - est[2]
        front = dx * math.cos(est[3]) + dy * math.sin(est[3]) > 0
        near = np.hypot(dx, dy) <= UNSEEN_CLOSED_M
        unseen = self.costmap[r0:r1, c0:c1] == UNKNOWN
        pick = front & near & unseen
        self.closed.append((rr[pick] * n_cols + cc[pick]).astype(np.int64))
        _close_unseen(self.costmap, self.closed[-1], self._inflation())
        self.base_map = Costmap(self.base, resolution=self.res, origin=self.origin)
        self.controller_map = Costmap(self.costmap, resolution=self.res, origin=self.origin)
        return True

    def _reverse_along(self, path):
        """(v, omega) backing along `path`, its point TRAIL_LEAD_M past the nearest one
        behind the rover (as a recovery backs along its trail); None when that point is
        not behind it (then the controller drives)."""
        est = self.est
        d = np.hypot(path[:, 0] - est[1], path[:, 1] - est[2])
        k = int(np.argmin(d))
        ahead = np.flatnonzero((np.arange(len(path)) > k) & (d >= TRAIL_LEAD_M))
        x, y = path[ahead[0]] if len(ahead) else path[-1]
        if abs(_wrap(math.atan2(y - est[2], x - est[1]) - est[3] - math.pi)) >= math.pi / 2:
            return None
        return self._back_towards(x, y)

    def _back_towards(self, x: float, y: float) -> tuple[float, float]:
        """(v, omega) reversing with the rear turned towards (x, y): slower the farther
        off the rear points, not at all once it points 90 degrees or more away."""
        est, m = self.est, self.m
        err = _wrap(math.atan2(y - est[2], x - est[1]) - est[3] - math.pi)
        omega = self._facing_rate(err)
        return -m["straight_speed_mps"] * max(0.0, math.cos(err)), omega

    def _guard(self, out: Published) -> None:
        """The guard (Nav2's collision monitor, on the rover's own map): no command, the
        controller's, a recovery's or the operator's, that would take the footprint onto
        a lethal cell it is not on already."""
        if self.est is None or (self.v == 0.0 and self.omega == 0.0):
            return
        if self.mode == "teleop" and self.allow_unsafe_teleop:
            return
        if not self.guard.command_enters_lethal(self._pose3(), (self.v, self.omega), self.base_map):
            return
        state = self.state if self.mode == "auto" else "Teleop"
        self.guard_stops[state] = self.guard_stops.get(state, 0) + 1
        out.guard = "the guard: the command enters a lethal cell"
        self.v, self.omega, was = 0.0, 0.0, self.motion
        self.motion = None
        if self.mode != "auto":
            return
        if was and was[0] == "follow":
            self._post(Event.Blocked(out.guard))
        elif was and was[0] == "face":
            self._post(Event.Faced())
        elif was and was[0] in ("straight", "retrace"):
            self._post(Event.MotionDone())
        self._drain()

    def summary(self) -> dict:
        """The navigator's own account of its mission (no truth in it)."""
        return {
            "rocks_seen": sum(
                1 for tr in self.tracker.tracks if tr.confirmed(self.m["rock_min_sightings"])
            ),
            "rocks_collected": len(self.collected),
            "points": int(sum(c["points"] for c in self.collected)),
            "guard_stops_by_state": self.guard_stops,
            "plans_by_margin": self.margins,
            "time_in_states_s": dict(self.machine.time_in_states),
            "sweeps_skipped": self.sweeps_skipped,
            "look_ahead": {
                **self.look_ahead,
                "held_s": self.look_ahead["held_s"]
                + (self.t - self.held_since if self.tilt_hold is not None else 0.0),
            },
            "escapes": self.escapes,
            "timings_ms": {
                k: {"median": float(np.median(v)), "max": float(np.max(v)), "count": len(v)}
                for k, v in self.timings.items()
                if v
            },
            "goals_abandoned": self.abandoned,
            "operator_inputs_refused": self.refused,
            "operator_modes": self.mode_log,
            "localizer_rejected": self.localizer.rejected,
            "goals": list(self.goals.values()),
            "degraded": self.health.intervals(),
        }


def _look_worth_its_way(plan_m: float, straight_m: float) -> bool:
    """Whether a look at a lead is worth a plan of `plan_m` [m] to a place `straight_m`
    away (LOOK_DETOUR)."""
    return plan_m <= LOOK_DETOUR * straight_m + LOOK_DETOUR_M


def _explore_waypoints(start_xy, half_size: float, m: dict):
    """Exploration waypoints on rings around the start, inside the site."""
    out = []
    rings = [
        m["explore_first_ring_m"] + k * m["explore_ring_spacing_m"]
        for k in range(m["explore_rings"])
    ]
    n = int(m["explore_per_ring"])
    for ring in rings:
        for k in range(n):
            a = k * 2 * math.pi / n + ring * 0.1
            x, y = start_xy[0] + ring * math.cos(a), start_xy[1] + ring * math.sin(a)
            if abs(x) < half_size - 2 and abs(y) < half_size - 2:
                out.append((x, y))
    return out


def _close_unseen(
    costmap: np.ndarray, cells: np.ndarray, inflation: dict, unseen_only: bool = True
) -> None:
    """Of `cells` (flat indices), those `costmap` still holds unseen (`unseen_only`, else
    all) are lethal, and inflated as the mapper inflates (in place; the cells seen
    since keep their cost, but for the inflation)."""
    flat = costmap.reshape(-1)
    if unseen_only:
        cells = cells[flat[cells] == UNKNOWN]
    if len(cells) == 0:
        return
    rows, cols = costmap.shape
    rr, cc = np.divmod(cells, cols)
    reach = int(math.ceil(inflation["inflation_radius"] / inflation["resolution"])) + 1
    r0, r1 = max(int(rr.min()) - reach, 0), min(int(rr.max()) + reach + 1, rows)
    c0, c1 = max(int(cc.min()) - reach, 0), min(int(cc.max()) + reach + 1, cols)
    lethal = np.zeros((r1 - r0, c1 - c0), dtype=np.uint8)
    lethal[rr - r0, cc - c0] = LETHAL
    inflated = inflate(lethal, **inflation)
    window = costmap[r0:r1, c0:c1]
    seen = window != UNKNOWN
    window[seen] = np.maximum(window[seen], inflated[seen])
    window[rr - r0, cc - c0] = LETHAL


def _nearest_free(cells: np.ndarray, cell, slack: int, lethal: int):
    """`cell`, or the nearest cell within `slack` cells that the planner may enter
    (cost under `lethal`, or unknown)."""
    r, c = cell
    if not (0 <= r < cells.shape[0] and 0 <= c < cells.shape[1]) or cells[r, c] < lethal:
        return cell
    r0, c0 = max(r - slack, 0), max(c - slack, 0)
    window = cells[r0 : r + slack + 1, c0 : c + slack + 1]
    free = np.argwhere((window < lethal) | (window == 255))
    if len(free) == 0:
        return cell
    k = np.argmin(((free - (r - r0, c - c0)) ** 2).sum(axis=1))
    return int(free[k][0] + r0), int(free[k][1] + c0)


def _carried(xy, frame_from, frame_to):
    """A point where `frame_to` (a pose tuple, x, y, heading at [1:4]) has it, given
    where `frame_from` has it: the rover's pose in two frames (the map's and the
    filter's) carries a point between them."""
    return Rigid2(*frame_to[1:4]).point(*Rigid2(*frame_from[1:4]).local(*xy))


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))
