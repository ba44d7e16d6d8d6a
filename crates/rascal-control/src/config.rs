//! Controller parameters, declared once with unit, meaning and range. Critic weights
//! follow Nav2 DWB's defaults where a critic has a counterpart there.

use rascal_core::params;

params! {
    /// Trajectory rollout: samples, horizon, limits, footprint, critic weights, goal tolerance.
    pub struct RolloutConfig {
        /// Forward-speed samples.
        v_samples: u32 = 20, "-", 1, 200;
        /// Yaw-rate samples.
        omega_samples: u32 = 20, "-", 1, 200;
        /// How far ahead each sample is simulated (base_local_planner's sim_time).
        horizon_s: f64 = 1.7, "s", 0.1, 10.0;
        /// Step of the simulation along a trajectory.
        step_s: f64 = 0.1, "s", 0.01, 1.0;
        /// Control period: the dynamic window is what the limits reach in it.
        period_s: f64 = 0.1, "s", 0.01, 1.0;
        /// Fastest forward speed.
        max_speed_mps: f64 = 0.5, "m/s", 0.0, 10.0;
        /// Slowest forward speed (0: no reversing; backing up is the BackUp state's).
        min_speed_mps: f64 = 0.0, "m/s", -10.0, 10.0;
        /// Fastest yaw rate.
        max_yaw_rate_radps: f64 = 1.0, "rad/s", 0.0, 20.0;
        /// Forward acceleration limit.
        max_accel_mps2: f64 = 0.5, "m/s^2", 0.01, 50.0;
        /// Yaw acceleration limit.
        max_yaw_accel_radps2: f64 = 2.0, "rad/s^2", 0.01, 100.0;
        /// Footprint length along x, centred on the body origin.
        footprint_length_m: f64 = 0.9, "m", 0.01, 10.0;
        /// Footprint width along y.
        footprint_width_m: f64 = 0.6, "m", 0.01, 10.0;
        /// Margin kept clear around the footprint on every side (the map's obstacles
        /// are where the pose was at their sweep; it has moved since).
        footprint_padding_m: f64 = 0.0, "m", 0.0, 5.0;
        /// Weight of the distance from a trajectory's end to the path (DWB PathDist: 32).
        path_distance_weight: f64 = 32.0, "-", 0.0, 1e6;
        /// Weight of the distance from its end to the local goal (DWB GoalDist: 24).
        goal_distance_weight: f64 = 24.0, "-", 0.0, 1e6;
        /// Weight of the costmap cost under it (DWB BaseObstacle: 0.02 per cost unit).
        obstacle_weight: f64 = 0.02, "-", 0.0, 1e6;
        /// Cells the map has never seen stop a trajectory as lethal ones do (those under
        /// the footprint now excepted): the ground past a ledge in the sensor's blind
        /// zone is never seen, and the rover does not drive where it has not looked.
        unknown_is_obstacle: bool = false, "-", 0, 1;
        /// Weight of the heading difference from the path at its end (DWB PathAlign: 32).
        heading_weight: f64 = 8.0, "-", 0.0, 1e6;
        /// Weight of reversing the last command's turn (DWB Oscillation).
        oscillation_weight: f64 = 1.0, "-", 0.0, 1e6;
        /// Weight of going slower than the fastest speed.
        speed_weight: f64 = 4.0, "-", 0.0, 1e6;
        /// The local goal: the path point this far along from the nearest one.
        lookahead_m: f64 = 1.5, "m", 0.1, 50.0;
        /// Goal reached within this distance.
        xy_goal_tolerance_m: f64 = 0.25, "m", 0.0, 10.0;
        /// ... and, when the goal has a heading, within this of it.
        yaw_goal_tolerance_rad: f64 = 0.25, "rad", 0.0, 3.2;
    }
}

params! {
    /// Regulated pure pursuit (Macenski et al. 2023): a lookahead point on the path, the
    /// arc to it, the speed regulated down in tight turns and near obstacles.
    pub struct PursuitConfig {
        /// Distance to the lookahead point.
        lookahead_m: f64 = 0.8, "m", 0.05, 20.0;
        /// Cruise speed.
        speed_mps: f64 = 0.4, "m/s", 0.0, 10.0;
        /// Fastest yaw rate.
        max_yaw_rate_radps: f64 = 1.0, "rad/s", 0.0, 20.0;
        /// Turns tighter than this radius slow down in proportion.
        min_radius_m: f64 = 0.9, "m", 0.01, 100.0;
        /// Costs above this under the robot slow it (down to a third at 252).
        cost_slowdown_from: u32 = 100, "-", 0, 253;
        /// Goal reached within this distance.
        xy_goal_tolerance_m: f64 = 0.25, "m", 0.0, 10.0;
        /// Footprint length (checked along the arc to the lookahead point).
        footprint_length_m: f64 = 0.9, "m", 0.01, 10.0;
        /// Footprint width.
        footprint_width_m: f64 = 0.6, "m", 0.01, 10.0;
    }
}
