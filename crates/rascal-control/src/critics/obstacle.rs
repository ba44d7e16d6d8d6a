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
    pub footprint: &'a Footprint,
    /// Lethal cells under the (padded) footprint now, sorted: not obstacles to leaving.
    pub forgiven: Vec<usize>,
    /// Unknown cells not forgiven reject a trajectory.
    pub unknown_blocks: bool,
    /// The unpadded footprint, the costmap as it is, and the lethal cells
    /// under that footprint now.
    pub unpadded: Option<(&'a Footprint, &'a CostmapView<'a>, Vec<usize>)>,
}

impl Obstacle<'_> {
    /// The score, or `None` for a rejected trajectory or as soon as its mean can no
    /// longer stay under `limit` (a sample that cannot win is not walked to its end).
    pub fn score_under(&self, t: &Trajectory, ctx: &Context<'_>, limit: f64) -> Option<f64> {
        let n = t.poses.len().max(1) as f64;
        let budget = limit * n;
        let mut sum = 0.0;
        for pose in &t.poses {
            let worst = self.footprint.max_cost_forgiving(pose, ctx.costmap, &self.forgiven, self.unknown_blocks)?;
            if worst >= cost::LETHAL {
                return None;
            }
            if let Some((real, map, under)) = &self.unpadded
                && real.touches_lethal_outside(pose, map, under)
            {
                return None;
            }
            sum += f64::from(worst.min(cost::MAX_NON_OBSTACLE));
            if sum >= budget {
                return None;
            }
        }
        Some(sum / n)
    }
}

impl Critic for Obstacle<'_> {
    fn name(&self) -> &'static str {
        "obstacle"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        self.score_under(t, ctx, f64::INFINITY)
    }
}
