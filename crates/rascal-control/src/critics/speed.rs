//! Speed: the fraction of the top speed not used, 0 at full speed (prefers getting
//! there; the obstacle critic slows it where the terrain is costly).

use super::{Context, Critic};
use crate::trajectory::Trajectory;

pub struct Speed;

impl Critic for Speed {
    fn name(&self) -> &'static str {
        "speed"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        Some(1.0 - (t.velocity.v / ctx.max_speed_mps.max(1e-9)).clamp(0.0, 1.0))
    }
}
