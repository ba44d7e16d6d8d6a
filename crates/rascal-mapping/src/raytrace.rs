//! Clearing: a ray that passes within the clearance of the ground it lands on shows that
//! nothing taller stands in the cells it crossed there. Only that last stretch of each
//! ray is traced (a ray higher up says nothing about low obstacles), and only every
//! `clear_ray_stride`-th ray: neighbours cross the same cells. Each cleared cell keeps
//! the lowest landing height of the rays that cleared it.

use crate::config::MappingConfig;
use crate::sweep::Sweep;
use crate::terrain::CellIndex;
use rascal_core::GridGeometry;

/// Longest stretch of a ray traced back from where it landed [m].
const MAX_REACH_M: f64 = 1.2;

/// Cells cleared over `geometry`, and the lowest landing height of the rays that cleared
/// each (+inf where none).
pub fn clear(sweep: &Sweep, geometry: &GridGeometry, config: &MappingConfig) -> (Vec<bool>, Vec<f32>) {
    let g = *geometry;
    let mut cleared = vec![false; g.len()];
    let mut floor = vec![f32::INFINITY; g.len()];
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
        // The ray is within the clearance of the landing height over the last `reach`
        // (capped: a grazing ray far out says little about cells metres before it lands).
        let reach = (config.clearance_m * horizontal / -dz).min(horizontal).min(MAX_REACH_M);
        let steps = (reach / step).floor() as usize;
        let (ux, uy) = (dx / horizontal * step, dy / horizontal * step);
        // Walk back from the landing point, not counting its own cell.
        let mut last = index.of(px, py);
        for s in 1..=steps {
            let cell = index.of(px - ux * s as f64, py - uy * s as f64);
            if cell != last
                && let Some(c) = cell
            {
                cleared[c] = true;
                floor[c] = floor[c].min(p[2]);
            }
            last = cell;
        }
    }
    (cleared, floor)
}
