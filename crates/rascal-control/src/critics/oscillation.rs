//! Oscillation: 1 for a command that reverses the previous one's turn (or its direction
//! of travel) by more than a small dead band, else 0 (stops the left-right dither).

use super::{Context, Critic};
use crate::trajectory::Trajectory;

pub struct Oscillation;

const DEAD_BAND_RADPS: f64 = 0.05;

impl Critic for Oscillation {
    fn name(&self) -> &'static str {
        "oscillation"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        let (now, before) = (t.velocity, ctx.previous);
        let turn_flip = now.omega * before.omega < 0.0 && (now.omega - before.omega).abs() > DEAD_BAND_RADPS;
        let travel_flip = now.v * before.v < 0.0;
        Some(if turn_flip || travel_flip { 1.0 } else { 0.0 })
    }
}
