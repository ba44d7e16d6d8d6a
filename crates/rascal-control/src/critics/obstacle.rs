//! BaseObstacle: the costmap cost under the footprint along the trajectory, its mean
//! over the poses (0..252: graded terrain and the inflation around obstacles); a pose
//! whose footprint touches a lethal cell or leaves the map rejects the trajectory.
//! Standing on lethal cells (see the rollout), the unpadded footprint is held to them
//! too: no lethal cell under it that is not under it now.

use super::{Context, Critic};
use crate::footprint::Footprint;
use crate::trajectory::Trajectory;
use rascal_core::CostmapView;
use rascal_core::costmap::cost;

pub struct Obstacle<'a> {
    pub footprint: Footprint,
    /// Lethal cells under the (padded) footprint now, sorted: not obstacles to leaving.
    pub forgiven: Vec<usize>,
    /// The unpadded footprint, the costmap as it is, and the lethal cells
    /// under that footprint now.
    pub unpadded: Option<(Footprint, &'a CostmapView<'a>, Vec<usize>)>,
}

impl Critic for Obstacle<'_> {
    fn name(&self) -> &'static str {
        "obstacle"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        let mut sum = 0.0;
        for pose in &t.poses {
            let worst = self.footprint.max_cost_forgiving(pose, ctx.costmap, &self.forgiven)?;
            if worst >= cost::LETHAL {
                return None;
            }
            if let Some((real, map, under)) = &self.unpadded
                && real.touches_lethal_outside(pose, map, under)
            {
                return None;
            }
            sum += f64::from(worst.min(cost::MAX_NON_OBSTACLE));
        }
        Some(sum / t.poses.len().max(1) as f64)
    }
}
