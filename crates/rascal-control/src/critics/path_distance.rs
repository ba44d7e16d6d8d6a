//! PathDist: how far the trajectory's end lies from the path [m] (keeps the robot on
//! the plan). Distance to the nearest segment of the path polyline.

use super::{Context, Critic};
use crate::trajectory::Trajectory;

pub struct PathDistance;

/// Distance from (x, y) to the polyline.
pub fn to_polyline(path: &[(f64, f64)], x: f64, y: f64) -> f64 {
    if path.len() == 1 {
        return (path[0].0 - x).hypot(path[0].1 - y);
    }
    path.windows(2)
        .map(|w| {
            let ((ax, ay), (bx, by)) = (w[0], w[1]);
            let (dx, dy) = (bx - ax, by - ay);
            let len2 = dx * dx + dy * dy;
            let f = if len2 > 0.0 { (((x - ax) * dx + (y - ay) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            (ax + f * dx - x).hypot(ay + f * dy - y)
        })
        .fold(f64::INFINITY, f64::min)
}

impl Critic for PathDistance {
    fn name(&self) -> &'static str {
        "path_distance"
    }
    fn score(&self, t: &Trajectory, ctx: &Context<'_>) -> Option<f64> {
        let end = t.poses.last()?;
        Some(to_polyline(ctx.path, end.x, end.y))
    }
}
