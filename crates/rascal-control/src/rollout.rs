//! Trajectory rollout. Each control cycle: the dynamic window (what the acceleration
//! limits reach within one period from the current velocity, clipped to the speed
//! limits) is sampled `v_samples x omega_samples` times; each sample is held over the
//! horizon with the motion model; a trajectory whose footprint touches a lethal cell is
//! rejected; the rest are scored by the critics, each times its weight, and the lowest
//! total wins. Near the goal (within the position tolerance) the robot turns in place
//! to the goal's heading if it has one, then reports `Reached`. When every sample is
//! rejected it stops and says why.
//!
//! Lethal cells under the rover where it stands are not obstacles to leaving them: the
//! rover is there, so they are an error of the map or of the pose (a sweep placed with
//! an estimate that has since moved). DWB rejects every trajectory then and the robot
//! is stuck for good; here the lethal cells under the whole footprint now cost as much
//! as an inscribed one, and a trajectory is still rejected for any other lethal cell
//! its outline crosses: the rover can leave, never go deeper.

use crate::config::RolloutConfig;
use crate::critics::{self, Context, Critic};
use crate::footprint::Footprint;
use crate::trajectory::{Pose2, Trajectory, Velocity, roll_out};
use rascal_core::CostmapView;
use rascal_core::rotation::wrap_angle;
use thiserror::Error;

/// Where to stop: a position [m] and optionally a heading [rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub x: f64,
    pub y: f64,
    pub heading: Option<f64>,
}

/// What to do this cycle.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Command this velocity; the trajectory it is expected to follow, its score and how
    /// many samples were found valid (samples that could not beat the best are not
    /// checked against obstacles).
    Drive { command: Velocity, trajectory: Trajectory, score: f64, valid: usize },
    /// Within the goal tolerances: stop.
    Reached,
    /// No valid trajectory: stop (the mission backs up, rescans, replans).
    Blocked { reason: String },
}

/// Inputs the controller cannot work with.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    #[error("the path is empty")]
    EmptyPath,
    #[error("{what} is not finite")]
    NonFinite { what: &'static str },
}

pub struct RolloutController {
    pub config: RolloutConfig,
    previous: Velocity,
    /// The padded and the real footprint for the costmap resolution they were built for.
    footprint: Option<(f64, Footprint, Footprint)>,
}

impl RolloutController {
    pub fn new(config: RolloutConfig) -> Self {
        Self { config, previous: Velocity::default(), footprint: None }
    }

    /// Forgets the previous command (a new plan: the oscillation critic starts afresh).
    pub fn reset(&mut self) {
        self.previous = Velocity::default();
    }

    /// The velocity window reachable within one period from `current`.
    fn window(&self, current: Velocity) -> ((f64, f64), (f64, f64)) {
        let c = &self.config;
        let dv = c.max_accel_mps2 * c.period_s;
        let dw = c.max_yaw_accel_radps2 * c.period_s;
        let v = ((current.v - dv).max(c.min_speed_mps), (current.v + dv).min(c.max_speed_mps));
        let w = ((current.omega - dw).max(-c.max_yaw_rate_radps), (current.omega + dw).min(c.max_yaw_rate_radps));
        // Out of the window already (a command from elsewhere): start from its nearest edge.
        let fix = |(lo, hi): (f64, f64)| if lo <= hi { (lo, hi) } else { (hi, hi) };
        (fix(v), fix(w))
    }

    /// One control cycle.
    ///
    /// # Errors
    /// [`ControlError::EmptyPath`], [`ControlError::NonFinite`] for a NaN pose or velocity.
    pub fn compute(
        &mut self,
        pose: Pose2,
        current: Velocity,
        path: &[(f64, f64)],
        goal: Goal,
        costmap: &CostmapView<'_>,
    ) -> Result<Decision, ControlError> {
        check_inputs(path, pose)?;
        if !(current.v.is_finite() && current.omega.is_finite()) {
            return Err(ControlError::NonFinite { what: "current velocity" });
        }
        let c = self.config.clone();
        if (pose.x - goal.x).hypot(pose.y - goal.y) <= c.xy_goal_tolerance_m {
            let error = goal.heading.map_or(0.0, |h| wrap_angle(h - pose.heading));
            if error.abs() <= c.yaw_goal_tolerance_rad {
                self.previous = Velocity::default();
                return Ok(Decision::Reached);
            }
            // Turn in place towards the goal's heading, as fast as the limits allow.
            let omega = (2.0 * error).clamp(-c.max_yaw_rate_radps, c.max_yaw_rate_radps);
            let command = Velocity { v: 0.0, omega };
            self.previous = command;
            return Ok(Decision::Drive { command, trajectory: Trajectory::default(), score: 0.0, valid: 1 });
        }
        let resolution = costmap.geometry.resolution_m;
        if self.footprint.as_ref().is_none_or(|(r, _, _)| *r != resolution) {
            let pad = 2.0 * c.footprint_padding_m;
            let real = Footprint::rectangle(c.footprint_length_m, c.footprint_width_m, resolution);
            // The padded outline every cell, not every half: a cell it could miss lies
            // within 0.04 cells of it, still well outside the footprint it pads.
            let padded = if pad > 0.0 {
                let (l, w) = (c.footprint_length_m + pad, c.footprint_width_m + pad);
                Footprint::rectangle_spaced(l, w, resolution.min(pad / 2.0).max(resolution / 2.0), resolution / 2.0)
            } else {
                real.clone()
            };
            self.footprint = Some((resolution, padded, real));
        }
        let (_, padded, real) = self.footprint.as_ref().expect("just built");
        let mut under = padded.lethal_cells_under(&pose, costmap);
        let unpadded = (!under.is_empty() && c.footprint_padding_m > 0.0)
            .then(|| (real, costmap, real.lethal_cells_under(&pose, costmap)));
        if c.unknown_is_obstacle {
            // Standing on cells it has not seen, it may leave them.
            under.extend(padded.unknown_cells_under(&pose, costmap));
            under.sort_unstable();
            under.dedup();
        }
        let (local_goal, path_heading) = local_goal(path, pose, c.lookahead_m);
        let ctx = Context {
            path,
            local_goal,
            path_heading,
            costmap,
            previous: self.previous,
            max_speed_mps: c.max_speed_mps,
            start: pose,
        };
        // The cheap critics (at the trajectory's end) first; the obstacle critic walks the
        // footprint along all of it, so it runs only for a sample that can still win:
        // every score is >= 0, so a partial total above the best cannot become the best.
        let cheap: [(&dyn Critic, f64); 5] = [
            (&critics::path_distance::PathDistance, c.path_distance_weight),
            (&critics::goal_distance::GoalDistance, c.goal_distance_weight),
            (&critics::heading::Heading, c.heading_weight),
            (&critics::oscillation::Oscillation, c.oscillation_weight),
            (&critics::speed::Speed, c.speed_weight),
        ];
        let obstacle = critics::obstacle::Obstacle {
            footprint: padded,
            forgiven: under,
            unknown_blocks: c.unknown_is_obstacle,
            unpadded,
        };
        let ((v0, v1), (w0, w1)) = self.window(current);
        let steps = (c.horizon_s / c.step_s).round().max(1.0) as usize;
        let (nv, nw) = (c.v_samples.max(1) as usize, c.omega_samples.max(1) as usize);
        let spread = |lo: f64, hi: f64, n: usize, i: usize| {
            if n == 1 { (lo + hi) / 2.0 } else { lo + (hi - lo) * i as f64 / (n - 1) as f64 }
        };
        // Every sample's cheap score first, then the obstacle walk in order of that score:
        // once a sample's cheap score alone reaches the best total, so do all after it.
        let mut candidate = Trajectory::default();
        let mut ranked = Vec::with_capacity(nv * nw);
        for i in 0..nv {
            for j in 0..nw {
                candidate.velocity = Velocity { v: spread(v0, v1, nv, i), omega: spread(w0, w1, nw, j) };
                roll_out(pose, candidate.velocity, c.step_s, steps, &mut candidate.poses);
                let partial: f64 = cheap.iter().filter_map(|(k, w)| k.score(&candidate, &ctx).map(|s| w * s)).sum();
                ranked.push((partial, candidate.velocity));
            }
        }
        ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best: Option<(f64, Trajectory)> = None;
        let mut valid = 0;
        for (partial, velocity) in ranked {
            if best.as_ref().is_some_and(|(b, _)| partial >= *b) {
                break;
            }
            candidate.velocity = velocity;
            roll_out(pose, velocity, c.step_s, steps, &mut candidate.poses);
            let limit = match &best {
                Some((b, _)) if c.obstacle_weight > 0.0 => (b - partial) / c.obstacle_weight,
                _ => f64::INFINITY,
            };
            let Some(near_obstacles) = obstacle.score_under(&candidate, &ctx, limit) else {
                continue;
            };
            valid += 1;
            let total = partial + c.obstacle_weight * near_obstacles;
            if best.as_ref().is_none_or(|(b, _)| total < *b) {
                best = Some((total, candidate.clone()));
            }
        }
        match best {
            Some((score, trajectory)) => {
                self.previous = trajectory.velocity;
                Ok(Decision::Drive { command: trajectory.velocity, trajectory, score, valid })
            }
            None => {
                self.previous = Velocity::default();
                Ok(Decision::Blocked {
                    reason: format!(
                        "no valid trajectory: all {} samples of v in [{v0:.2}, {v1:.2}] m/s, omega in [{w0:.2}, {w1:.2}] rad/s \
                         touch a lethal cell or leave the costmap within {:.1} s",
                        nv * nw,
                        c.horizon_s
                    ),
                })
            }
        }
    }
}

/// A path to follow and a finite pose, or the error that says which is missing.
pub(crate) fn check_inputs(path: &[(f64, f64)], pose: Pose2) -> Result<(), ControlError> {
    if path.is_empty() {
        return Err(ControlError::EmptyPath);
    }
    if ![pose.x, pose.y, pose.heading].iter().all(|v| v.is_finite()) {
        return Err(ControlError::NonFinite { what: "pose" });
    }
    Ok(())
}

/// The path point `lookahead` metres along from the one nearest `pose`, and the path's
/// direction there.
pub fn local_goal(path: &[(f64, f64)], pose: Pose2, lookahead: f64) -> ((f64, f64), f64) {
    let nearest = (0..path.len())
        .min_by(|&a, &b| {
            let d = |k: usize| (path[k].0 - pose.x).powi(2) + (path[k].1 - pose.y).powi(2);
            d(a).total_cmp(&d(b))
        })
        .unwrap_or(0);
    let mut k = nearest;
    let mut along = 0.0;
    while k + 1 < path.len() && along < lookahead {
        along += (path[k + 1].0 - path[k].0).hypot(path[k + 1].1 - path[k].1);
        k += 1;
    }
    let heading = if path.len() < 2 {
        (path[k].1 - pose.y).atan2(path[k].0 - pose.x)
    } else {
        let (a, b) = if k == 0 { (0, 1) } else { (k - 1, k) };
        (path[b].1 - path[a].1).atan2(path[b].0 - path[a].0)
    };
    (path[k], heading)
}
