//! The guard: Nav2's collision monitor on the rover's own map. Every command, whoever
//! sent it (the controller, a recovery, an operator), is followed for one control tick
//! and then braking, through the one robot model's response, from the velocity the
//! rover has now; it is refused when that puts the footprint on a lethal cell it is not
//! on already. Checked every tick, a safe way to stop always stays open.
//!
//! The footprint grown by a margin is held to the same rule: the pose moves against the
//! map with the odometry's drift and at each anchoring, so a braking path found clear
//! from one pose is still clear from the next.

use crate::footprint::Footprint;
use crate::trajectory::{Pose2, Velocity};
use rascal_core::costmap::cost;
use rascal_core::{CostmapView, RobotModel};

/// How the guard follows a command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardConfig {
    /// Margin round the footprint held like the footprint [m].
    pub margin_m: f64,
    /// How long the command is held before braking [s] (one control tick).
    pub command_s: f64,
    /// Step of the braking path [s].
    pub step_s: f64,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self { margin_m: 0.05, command_s: 0.1, step_s: 0.05 }
    }
}

/// A footprint comes nearer a cell when its distance to the cell's centre falls by more
/// than this [m] (far less than a tick's motion at a crawl, far more than the jitter of a
/// straight motion's heading).
const NEARER_M: f64 = 1e-3;

/// The distance [m] from `point` to the rectangle of half-extents `half` (along, across)
/// at `pose`: negative inside, by the depth to its nearest edge.
fn signed_distance(pose: &Pose2, half: (f64, f64), point: (f64, f64)) -> f64 {
    let (s, c) = pose.heading.sin_cos();
    let (dx, dy) = (point.0 - pose.x, point.1 - pose.y);
    let (along, across) = ((c * dx + s * dy).abs() - half.0, (-s * dx + c * dy).abs() - half.1);
    if along <= 0.0 && across <= 0.0 { along.max(across) } else { along.max(0.0).hypot(across.max(0.0)) }
}

/// Longest braking path followed [s] (a rover at full speed stops in about 1 s).
const BRAKING_HORIZON_S: f64 = 3.0;
/// Step of the response model inside a braking step, and of the velocity tracking [s].
const BRAKING_SUBSTEP_S: f64 = 0.025;
const TRACKING_SUBSTEP_S: f64 = 0.01;

/// The guard over one robot model.
#[derive(Debug, Clone)]
pub struct Guard {
    pub model: RobotModel,
    pub config: GuardConfig,
    /// The velocity the rover has, by its response to the commands it was sent.
    velocity: Velocity,
    /// The footprint and the footprint grown by the margin, for the resolution they were
    /// built for.
    footprints: Option<(f64, Footprint, Footprint)>,
}

impl Guard {
    pub fn new(model: RobotModel, config: GuardConfig) -> Self {
        Self { model, config, velocity: Velocity::default(), footprints: None }
    }

    /// The velocity the rover has now, as its response to the commands says.
    pub fn velocity(&self) -> Velocity {
        self.velocity
    }

    /// The rover was sent `(v, omega)` for `dt_s`: its velocity follows the response.
    pub fn commanded(&mut self, v: f64, omega: f64, dt_s: f64) {
        self.velocity = respond_for(&self.model, self.velocity, Velocity { v, omega }, dt_s, TRACKING_SUBSTEP_S);
    }

    fn footprints(&mut self, resolution_m: f64) -> &(f64, Footprint, Footprint) {
        if self.footprints.as_ref().is_none_or(|(r, _, _)| *r != resolution_m) {
            let (l, w, m) = (self.model.length_m, self.model.width_m, self.config.margin_m);
            let real = Footprint::rectangle(l, w, resolution_m);
            let grown = Footprint::rectangle(l + 2.0 * m, w + 2.0 * m, resolution_m);
            self.footprints = Some((resolution_m, real, grown));
        }
        self.footprints.as_ref().expect("just built")
    }

    /// Every cell under the footprint at `pose`, sorted.
    pub fn cells_under(&mut self, pose: &Pose2, map: &CostmapView<'_>) -> Vec<usize> {
        let (_, real, _) = self.footprints(map.geometry.resolution_m);
        real.cells_under(pose, map)
    }

    /// The lethal cells under the footprint at `pose`, sorted.
    pub fn lethal_under(&mut self, pose: &Pose2, map: &CostmapView<'_>) -> Vec<usize> {
        let (_, real, _) = self.footprints(map.geometry.resolution_m);
        real.lethal_cells_under(pose, map)
    }

    /// The footprint at `pose` is on a lethal cell that is not in `covered` (sorted).
    pub fn enters_lethal_at(&mut self, pose: &Pose2, map: &CostmapView<'_>, covered: &[usize]) -> bool {
        self.lethal_under(pose, map).iter().any(|k| covered.binary_search(k).is_err())
    }

    /// The poses the rover passes holding `cmd` for one tick from the velocity it has,
    /// then braking to a stop.
    pub fn braking_path(&self, pose: Pose2, cmd: Velocity) -> Vec<Pose2> {
        let step = self.config.step_s;
        let mut vel = self.velocity;
        let (mut x, mut y, mut h) = (pose.x, pose.y, pose.heading);
        let mut out = Vec::new();
        let mut t = 0.0;
        while t < BRAKING_HORIZON_S {
            let commanded = t < self.config.command_s;
            let target = if commanded { cmd } else { Velocity::default() };
            vel = respond_for(&self.model, vel, target, step, BRAKING_SUBSTEP_S);
            let h_mid = h + vel.omega * step / 2.0;
            x += vel.v * step * h_mid.cos();
            y += vel.v * step * h_mid.sin();
            h += vel.omega * step;
            out.push(Pose2 { x, y, heading: h });
            t += step;
            if !commanded && vel.v.abs() <= 1e-3 && vel.omega.abs() <= 1e-3 {
                break;
            }
        }
        out
    }

    /// Holding `cmd` for one tick and then braking puts the footprint on a lethal cell it
    /// is not on at `pose`, or the footprint grown by the margin on one that the grown
    /// footprint is not on there (cells already under it are forgiven for leaving them),
    /// coming nearer that cell than it is at `pose`. Which cells a footprint is on is
    /// sampled every half cell, so a cell along its side comes and goes with a fraction
    /// of a millimetre of motion: backing straight out along a lethal line at its side,
    /// the rover was refused every time (moon seed 10 stood 400 s so).
    pub fn command_enters_lethal(&mut self, pose: Pose2, cmd: Velocity, map: &CostmapView<'_>) -> bool {
        let path = self.braking_path(pose, cmd);
        let margin = self.config.margin_m;
        let (hl, hw) = (self.model.length_m / 2.0, self.model.width_m / 2.0);
        let (_, real, grown) = self.footprints(map.geometry.resolution_m);
        let g = map.geometry;
        let centre = |k: usize| {
            (
                g.origin.0 + ((k % g.cols) as f64 + 0.5) * g.resolution_m,
                g.origin.1 + ((k / g.cols) as f64 + 0.5) * g.resolution_m,
            )
        };
        let new_cell = |footprint: &Footprint, half: (f64, f64)| {
            let allowed = footprint.cells_under(&pose, map);
            path.iter().any(|p| {
                footprint.lethal_cells_under(p, map).iter().any(|&k| {
                    allowed.binary_search(&k).is_err()
                        && signed_distance(p, half, centre(k)) < signed_distance(&pose, half, centre(k)) - NEARER_M
                })
            })
        };
        new_cell(grown, (hl + margin, hw + margin)) || new_cell(real, (hl, hw))
    }

    /// A lethal cell with its centre within `margin_m` of the circle the footprint's
    /// corners sweep turning in place at `pose`.
    pub fn obstacle_in_turning_circle(&self, pose: &Pose2, map: &CostmapView<'_>, margin_m: f64) -> bool {
        let g = map.geometry;
        let radius = self.model.circumscribed_radius_m() + margin_m;
        let res = g.resolution_m;
        let r0 = ((pose.y - radius - g.origin.1) / res).floor() as i64;
        let c0 = ((pose.x - radius - g.origin.0) / res).floor() as i64;
        let n = (2.0 * radius / res).ceil() as i64 + 1;
        for r in r0.max(0)..(r0 + n).min(g.rows as i64) {
            for c in c0.max(0)..(c0 + n).min(g.cols as i64) {
                let (x, y) = (g.origin.0 + (c as f64 + 0.5) * res, g.origin.1 + (r as f64 + 0.5) * res);
                let k = r as usize * g.cols + c as usize;
                if (x - pose.x).hypot(y - pose.y) <= radius && map.cells[k] == cost::LETHAL {
                    return true;
                }
            }
        }
        false
    }
}

/// `model`'s response to `cmd` over `dt_s`, in steps of at most `substep_s`.
fn respond_for(model: &RobotModel, from: Velocity, cmd: Velocity, dt_s: f64, substep_s: f64) -> Velocity {
    let n = ((dt_s / substep_s).round() as usize).max(1);
    let h = dt_s / n as f64;
    let (mut v, mut w) = (from.v, from.omega);
    for _ in 0..n {
        (v, w) = model.respond(v, w, cmd.v, cmd.omega, h);
    }
    Velocity { v, omega: w }
}
