//! BaseObstacle: the costmap cost under the footprint along the trajectory, its mean
//! over the poses (0..252: graded terrain and the inflation around obstacles); a pose
//! whose footprint touches a lethal cell or leaves the map rejects the trajectory.

use super::{Context, Critic};
use crate::footprint::Footprint;
use crate::trajectory::Trajectory;
use rascal_core::costmap::cost;

pub struct Obstacle {
    pub footprint: Footprint,
}

impl Critic for Obstacle {
    fn name(&self) -> &'static str {
        "obstacle"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        let mut sum = 0.0;
        for pose in &t.poses {
            let worst = self.footprint.max_cost(pose, ctx.costmap)?;
            if worst >= cost::LETHAL {
                return None;
            }
            sum += f64::from(worst.min(cost::MAX_NON_OBSTACLE));
        }
        Some(sum / t.poses.len().max(1) as f64)
    }
}
