//! Clearing: a ray that passes within the lethal step (the clearance less its margin) of
//! the ground it lands on shows that nothing lethal stands in the cells it crossed
//! there. Only that last stretch of each ray is traced (a ray higher up says nothing
//! about low obstacles), and only every `clear_ray_stride`-th ray: neighbours cross the
//! same cells. Each cleared cell keeps
//! the lowest landing height of the rays that cleared it.
//!
//! Farther back (up to `SHADOW_REACH_M`), each traced ray also bounds the ground of every
//! cell it passes over from above: the ground there is lower than the ray. A cell that
//! no return reached, with a ray over it well below the ground seen beside it, is past a
//! ledge (`terrain::mark_shadows`).

use crate::config::MappingConfig;
use crate::sweep::Sweep;
use crate::terrain::CellIndex;
use rascal_core::GridGeometry;

/// Longest stretch of a ray traced back from where it landed [m].
const MAX_REACH_M: f64 = 1.2;
/// Longest stretch of a ray traced back for the heights it passes cells at [m]: a
/// ledge's shadow, seen from the rover a few metres off, is a metre or two long.
const SHADOW_REACH_M: f64 = 3.0;

/// What the traced rays show over a window.
pub struct Cleared {
    /// Cells a ray crossed within the lethal step of the ground it landed on.
    pub cleared: Vec<bool>,
    /// The lowest landing height of the rays that cleared each cell (+inf where none).
    pub floor_z: Vec<f32>,
    /// The lowest height at which a ray passed over each cell (+inf where none).
    pub ray_z: Vec<f32>,
}

/// The cells the rays of `sweep` cleared over `geometry`, and the heights they passed at.
pub fn clear(sweep: &Sweep, geometry: &GridGeometry, config: &MappingConfig) -> Cleared {
    let g = *geometry;
    let mut cleared = vec![false; g.len()];
    let mut floor = vec![f32::INFINITY; g.len()];
    let mut ray_z = vec![f32::INFINITY; g.len()];
    let index = CellIndex::new(&g);
    let stride = config.clear_ray_stride.max(1);
    let res = g.resolution_m;
    // Steps shorter than a cell, so that a ray crossing a cell's corner mostly marks it.
    let step = 0.7 * res;
    for (i, p) in sweep.points.iter().enumerate() {
        if !sweep.ray_of[i].is_multiple_of(stride) {
            continue;
        }
        let o = sweep.origins[sweep.scan_of[i] as usize];
        let (px, py, pz) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        let (dx, dy, dz) = (px - o[0], py - o[1], pz - o[2]);
        let horizontal = dx.hypot(dy);
        if horizontal < res || dz >= 0.0 {
            continue;
        }
        // The ray is within the lethal step (the clearance less its margin) of the landing
        // height over the last `reach` (capped: a grazing ray far out says little about
        // cells metres before it lands). Passing higher, over a rock's flank, it does not
        // show that a rock the sweeps found lethal is gone.
        let lethal_step = (config.clearance_m - config.step_margin_m).max(0.0);
        let reach = (lethal_step * horizontal / -dz).min(horizontal).min(MAX_REACH_M);
        let steps = (reach / step).floor() as usize;
        let shadow_steps = (horizontal.min(SHADOW_REACH_M) / step).floor() as usize;
        let (ux, uy) = (dx / horizontal * step, dy / horizontal * step);
        let rise = -dz / horizontal * step;
        // Walk back from the landing point, not counting its own cell.
        let mut last = index.of(px, py);
        for s in 1..=steps.max(shadow_steps) {
            let cell = index.of(px - ux * s as f64, py - uy * s as f64);
            if cell != last
                && let Some(c) = cell
            {
                if s <= steps {
                    cleared[c] = true;
                    floor[c] = floor[c].min(p[2]);
                }
                ray_z[c] = ray_z[c].min((pz + rise * s as f64) as f32);
            }
            last = cell;
        }
    }
    Cleared { cleared, floor_z: floor, ray_z }
}
