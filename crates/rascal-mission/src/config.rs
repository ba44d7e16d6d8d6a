//! The navigator's one configuration (keys `mission.*`): the state machine's timeouts
//! and recovery, and every tuning constant of the loop that drives it (the Navigator in
//! `rascal_nav.navigator`). The rover's size, clearance and limits are not here: they
//! are the robot model's (`rover.*`), and every margin below is kept beyond them.

use rascal_core::params;

params! {
    /// The state machine, and the navigator around it.
    pub struct NavigatorConfig {
        /// Longest time in Scan before giving up the goal.
        scan_timeout_s: f64 = 60.0, "s", 1.0, 1e6;
        /// Longest time in Follow (since the last Scan) before giving up the goal.
        follow_timeout_s: f64 = 180.0, "s", 1.0, 1e6;
        /// Travel in Follow after which the robot scans again (the paper's 2 m; not
        /// with map_while_following, which sweeps all the while).
        rescan_distance_m: f64 = 2.0, "m", 0.1, 1000.0;
        /// Distance BackUp reverses when recovering.
        backup_distance_m: f64 = 0.6, "m", 0.05, 10.0;
        /// Stuck: less progress than this ...
        stuck_progress_m: f64 = 0.15, "m", 0.0, 100.0;
        /// ... over this long in Follow.
        stuck_window_s: f64 = 8.0, "s", 0.5, 1000.0;
        /// Recoveries (back up, rescan, replan) for one goal before waiting.
        max_recoveries: u32 = 3, "-", 0, 100;
        /// The navigator's step: one command per tick.
        tick_s: f64 = 0.1, "s", 0.01, 1.0;
        /// Speed of the calibration drive (Initial: straight ahead until the pose is good).
        calibration_speed_mps: f64 = 0.4, "m/s", 0.05, 5.0;
        /// Speed of the simple Forward and BackUp states.
        straight_speed_mps: f64 = 0.2, "m/s", 0.01, 5.0;
        /// Backing up (blind behind), the footprint is checked this far behind where it is.
        blind_margin_m: f64 = 0.15, "m", 0.0, 2.0;
        /// ... and, round a lethal cell the map last saw a while ago, this much more per
        /// metre driven since (the map frame moves against what it mapped, by up to
        /// anchor_step_per_m, and the odometry drifts besides); turning in place where
        /// the corners' circle widened so comes near one, the rover sweeps first ...
        blind_drift_per_m: f64 = 0.05, "m/m", 0.0, 1.0;
        /// ... and per radian turned since (anchor_step_per_rad, and the heading's drift
        /// at a metre) ...
        blind_drift_per_rad: f64 = 0.03, "m/rad", 0.0, 1.0;
        /// ... up to this much (the map frame is held to the filter's pose).
        blind_drift_max_m: f64 = 0.4, "m", 0.0, 5.0;
        /// Facing a goal: done within this of its bearing.
        face_tolerance_rad: f64 = 0.08, "rad", 0.001, 1.0;
        /// Facing a goal: yaw rate per radian of bearing error ...
        face_gain_per_s: f64 = 1.5, "1/s", 0.01, 20.0;
        /// ... up to this.
        face_max_rate_radps: f64 = 0.6, "rad/s", 0.01, 10.0;
        /// Turning in place only with no obstacle within this of the circle its corners sweep.
        turn_margin_m: f64 = 0.25, "m", 0.0, 5.0;
        /// The controller's trajectories stay off cells the map has never seen (cells the
        /// footprint has covered, and the sensor's blind zone where the ground beyond it
        /// is level with the rover's, count as seen): past a crest or a ledge the ground
        /// is never seen, and driving there tipped the rover over.
        unknown_is_obstacle: bool = true, "-", 0, 1;
        /// A Scan's sweep is one pass of the tilt servo (every tilt once), not a full cycle.
        half_sweeps: bool = true, "-", 0, 1;
        /// Follow keeps mapping: each sweep the tilting LIDAR completes on the move goes
        /// into the map (every scan with its own pose) and the plan is found again from
        /// there, so an obstacle ahead repairs the plan without a stop; Scan stands to
        /// sweep only where the way ahead is not mapped, and Follow does not rescan by
        /// distance (issue 17, item 1). Off: the paper's stop-and-scan loop.
        map_while_following: bool = true, "-", 0, 1;
        /// The paper's "online obstacle detection ... by fixing the LIDAR at a particular
        /// angle": following over mapped ground, the tilt servo holds the scan plane where
        /// it meets the ground look_ahead_m ahead, and every scan is checked against the
        /// map at the controller's rate; what stands clear of the mapped ground in the
        /// corridor ahead is lethal at once and the plan is repaired on the move. After
        /// look_ahead_hold_m of driving the servo sweeps again (the map grows only from
        /// sweeps). Needs a robot whose servo takes a tilt (Robot.hold_tilt).
        look_ahead: bool = false, "-", 0, 1;
        /// Where the held scan plane meets level ground ahead of the LIDAR.
        look_ahead_m: f64 = 4.0, "m", 1.0, 20.0;
        /// Driving between sweeps while the tilt is held.
        look_ahead_hold_m: f64 = 2.0, "m", 0.1, 100.0;
        /// Zero-rate updates while the rover stands (rascal_estimation::standstill) in the
        /// mission's pose filter. Off until missions are measured with it: on, at ac4206e,
        /// make evaluate gave 3 contacts in 60 and mars 91.7% of its reachable goals.
        zero_rate_updates: bool = false, "-", 0, 1;
        /// The pose filter: "ukf" (the paper's, after its calibration drive) or "upf" (its
        /// unscented particle filter: no calibration, the heading found from any motion).
        pose_filter: String = "ukf".to_string(), "-", 0, 0;
        /// With the particle filter, Initial ends once the heading is this sure (its
        /// standard deviation), the pose ready.
        ready_heading_sigma_rad: f64 = 0.1, "rad", 0.001, 3.2;
        /// The classifier runs at most this often (rendering frames costs).
        camera_period_s: f64 = 0.45, "s", 0.0, 60.0;
        /// A rock's track is a goal once seen this many times.
        rock_min_sightings: u32 = 3, "-", 1, 100;
        /// The magnetometer's heading: its standard deviation.
        heading_sigma_rad: f64 = 0.05, "rad", 0.001, 3.0;
        /// ... and how often it is fused.
        heading_interval_s: f64 = 1.0, "s", 0.01, 60.0;
        /// How far the map reaches past the world's edge (the map frame drifts from the world's).
        map_margin_m: f64 = 4.0, "m", 0.0, 1000.0;
        /// The controller keeps this much more than the footprint on every side (rocks sit
        /// where the pose was at their sweep; the odometry drifts 2-5% of the distance since).
        control_padding_m: f64 = 0.15, "m", 0.0, 2.0;
        /// ... and at least this part of the rover's width: the errors that grow with its
        /// size (a heading error moves the footprint's edges by their distance from the
        /// centre, and the LIDAR on the centreline sees beside a wider rover from farther).
        control_padding_per_width: f64 = 0.25, "m/m", 0.0, 2.0;
        /// The plan keeps this much beyond the padded footprint's inscribed radius where it
        /// can (the localization's error); where no path keeps it, the inscribed radius only.
        safe_margin_m: f64 = 0.2, "m", 0.0, 5.0;
        /// Nav2's inflation of the navigator's map: its exponential decay ...
        cost_scaling_per_m: f64 = 3.0, "1/m", 0.0, 1000.0;
        /// ... out to this far beyond the padded inscribed radius.
        inflation_extent_m: f64 = 0.75, "m", 0.0, 50.0;
        /// The plan starts from the nearest enterable cell within this (inside the margin already).
        start_slack_m: f64 = 1.0, "m", 0.0, 10.0;
        /// A rock's plan may end this far inside the arm's reach from the rover's centre.
        rock_slack_inside_reach_m: f64 = 0.1, "m", 0.0, 5.0;
        /// An operator goal's plan may end this near it.
        operator_slack_m: f64 = 1.0, "m", 0.0, 50.0;
        /// An exploration waypoint's plan may end this near it.
        waypoint_slack_m: f64 = 2.0, "m", 0.0, 50.0;
        /// A rock is reached this far inside the arm's reach (its track may be off the rock).
        rock_arrival_inside_reach_m: f64 = 0.3, "m", 0.0, 5.0;
        /// An operator goal is reached this near it.
        operator_arrival_m: f64 = 1.0, "m", 0.05, 50.0;
        /// A waypoint is reached this near it.
        waypoint_arrival_m: f64 = 2.0, "m", 0.05, 50.0;
        /// Exploration: the first ring of waypoints around the start ...
        explore_first_ring_m: f64 = 7.0, "m", 0.5, 1000.0;
        /// ... the rings' spacing ...
        explore_ring_spacing_m: f64 = 6.0, "m", 0.5, 1000.0;
        /// ... how many rings ...
        explore_rings: u32 = 3, "-", 0, 100;
        /// ... and waypoints per ring.
        explore_per_ring: u32 = 8, "-", 1, 360;
        /// The map frame moves towards the filter's pose at a sweep by at most this part
        /// of the distance driven since the last one ...
        anchor_step_per_m: f64 = 0.04, "m/m", 0.0, 1.0;
        /// ... and this per radian turned ...
        anchor_step_per_rad: f64 = 0.02, "m/rad", 0.0, 1.0;
        /// ... and turns by at most this per metre driven ...
        anchor_turn_per_m: f64 = 0.003, "rad/m", 0.0, 1.0;
        /// ... and this per radian turned.
        anchor_turn_per_rad: f64 = 0.01, "rad/rad", 0.0, 1.0;
        /// The guard's margin round the footprint (the pose moves against the map).
        guard_margin_m: f64 = 0.05, "m", 0.0, 2.0;
        /// The guard follows a command this long before braking (one tick).
        guard_command_s: f64 = 0.1, "s", 0.01, 5.0;
        /// Step of the guard's braking path.
        guard_step_s: f64 = 0.05, "s", 0.005, 1.0;
    }
}
