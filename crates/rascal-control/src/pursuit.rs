//! Regulated pure pursuit (Macenski, Singh, Martin and Gines 2023), the second follower:
//! steer along the arc to the path point `lookahead_m` ahead; slow down in proportion
//! in turns tighter than `min_radius_m` and where the costmap under the robot is high;
//! stop (Blocked) if the footprint along the arc would touch a lethal cell.

use crate::config::PursuitConfig;
use crate::footprint::Footprint;
use crate::rollout::{ControlError, Decision, Goal, check_inputs, local_goal};
use crate::trajectory::{Pose2, Trajectory, Velocity, roll_out};
use rascal_core::CostmapView;
use rascal_core::costmap::cost;

pub struct PursuitController {
    pub config: PursuitConfig,
}

impl PursuitController {
    pub fn new(config: PursuitConfig) -> Self {
        Self { config }
    }

    /// One control cycle.
    ///
    /// # Errors
    /// [`ControlError::EmptyPath`], [`ControlError::NonFinite`].
    pub fn compute(
        &self,
        pose: Pose2,
        path: &[(f64, f64)],
        goal: Goal,
        costmap: &CostmapView<'_>,
    ) -> Result<Decision, ControlError> {
        check_inputs(path, pose)?;
        let c = &self.config;
        let to_goal = (goal.x - pose.x).hypot(goal.y - pose.y);
        if to_goal <= c.xy_goal_tolerance_m {
            return Ok(Decision::Reached);
        }
        let ((lx, ly), _) = local_goal(path, pose, c.lookahead_m);
        // The lookahead point in the body frame; curvature of the arc through it.
        let (s, co) = pose.heading.sin_cos();
        let (dx, dy) = (lx - pose.x, ly - pose.y);
        let (bx, by) = (co * dx + s * dy, -s * dx + co * dy);
        let l2 = (bx * bx + by * by).max(1e-9);
        let curvature = 2.0 * by / l2;
        // Behind the robot: turn in place towards it.
        if bx < 0.0 {
            let omega = by.signum() * c.max_yaw_rate_radps;
            return Ok(Decision::Drive {
                command: Velocity { v: 0.0, omega },
                trajectory: Trajectory::default(),
                score: 0.0,
                valid: 1,
            });
        }
        let mut v = c.speed_mps;
        let radius = 1.0 / curvature.abs().max(1e-9);
        if radius < c.min_radius_m {
            v *= radius / c.min_radius_m;
        }
        let footprint = Footprint::rectangle(c.footprint_length_m, c.footprint_width_m, costmap.geometry.resolution_m);
        let here = footprint.max_cost(&pose, costmap).unwrap_or(cost::LETHAL);
        if u32::from(here) > c.cost_slowdown_from && here < cost::LETHAL {
            let span = f64::from(cost::MAX_NON_OBSTACLE) - f64::from(c.cost_slowdown_from);
            let excess = (f64::from(here) - f64::from(c.cost_slowdown_from)) / span.max(1.0);
            v *= 1.0 - excess.min(1.0) * 2.0 / 3.0;
        }
        // Approaching the goal: no faster than reaches it in a second.
        v = v.min(to_goal.max(0.05));
        let omega = (v * curvature).clamp(-c.max_yaw_rate_radps, c.max_yaw_rate_radps);
        let command = Velocity { v, omega };
        let mut trajectory = Trajectory { velocity: command, poses: Vec::new() };
        let steps = ((l2.sqrt() / v.max(0.05)) / 0.1).ceil().max(1.0) as usize;
        roll_out(pose, command, 0.1, steps, &mut trajectory.poses);
        if trajectory.poses.iter().any(|p| footprint.collides(p, costmap)) {
            return Ok(Decision::Blocked { reason: "the arc to the lookahead point touches a lethal cell".into() });
        }
        Ok(Decision::Drive { command, trajectory, score: 0.0, valid: 1 })
    }
}
