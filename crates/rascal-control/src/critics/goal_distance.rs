//! GoalDist: how far the trajectory's end lies from the local goal [m] (makes progress
//! along the plan).

use super::{Context, Critic};
use crate::trajectory::Trajectory;

pub struct GoalDistance;

impl Critic for GoalDistance {
    fn name(&self) -> &'static str {
        "goal_distance"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        let end = t.poses.last()?;
        Some((end.x - ctx.local_goal.0).hypot(end.y - ctx.local_goal.1))
    }
}
