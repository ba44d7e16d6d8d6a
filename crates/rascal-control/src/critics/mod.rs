//! The critics: each scores one trajectory (lower is better) and is weighted by its
//! `*_weight` in `RolloutConfig`. One per file, as in Nav2 DWB.

pub mod goal_distance;
pub mod heading;
pub mod obstacle;
pub mod oscillation;
pub mod path_distance;
pub mod speed;

use crate::trajectory::{Pose2, Trajectory, Velocity};
use rascal_core::CostmapView;

/// What every critic may look at.
pub struct Context<'a> {
    pub path: &'a [(f64, f64)],
    /// The path point `lookahead_m` beyond the one nearest the robot.
    pub local_goal: (f64, f64),
    /// Direction of the path at the local goal [rad].
    pub path_heading: f64,
    pub costmap: &'a CostmapView<'a>,
    pub previous: Velocity,
    pub max_speed_mps: f64,
    pub start: Pose2,
}

/// A trajectory's scorer.
pub trait Critic {
    /// Its name in reports.
    fn name(&self) -> &'static str;
    /// The score of `t` (lower is better), `None` to reject it outright.
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64>;
}
