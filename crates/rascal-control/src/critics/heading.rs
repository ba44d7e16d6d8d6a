//! PathAlign: the angle between the trajectory's final heading and the path's direction
//! at the local goal [rad] (arrives pointing along the plan, not crabbing onto it).

use super::{Context, Critic};
use crate::trajectory::Trajectory;
use rascal_core::rotation::wrap_angle;

pub struct Heading;

impl Critic for Heading {
    fn name(&self) -> &'static str {
        "heading"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        let end = t.poses.last()?;
        Some(wrap_angle(end.heading - ctx.path_heading).abs())
    }
}
