//! Clearing: a ray that passes within the clearance of the ground it lands on shows that
//! nothing taller stands in the cells it crossed there. Only that last stretch of each
//! ray is traced (a ray higher up says nothing about low obstacles), and only every
//! `clear_ray_stride`-th ray: neighbours cross the same cells. Each cleared cell keeps
//! the lowest landing height of the rays that cleared it.

use crate::config::MappingConfig;
use crate::sweep::Sweep;
use crate::terrain::Terrain;

pub fn clear(sweep: &Sweep, terrain: &mut Terrain, config: &MappingConfig) {
    let g = terrain.geometry;
    let stride = config.clear_ray_stride.max(1);
    let res = g.resolution_m;
    for (i, p) in sweep.points.iter().enumerate() {
        if sweep.ray_of[i] % stride != 0 {
            continue;
        }
        let o = sweep.origins[sweep.scan_of[i] as usize];
        let (px, py, pz) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        let (dx, dy, dz) = (px - o[0], py - o[1], pz - o[2]);
        let horizontal = dx.hypot(dy);
        if horizontal < res || dz >= 0.0 {
            continue;
        }
        // The ray is within the clearance of the landing height over the last `reach`.
        let reach = (config.clearance_m * horizontal / -dz).min(horizontal);
        // Walk back from the landing point in half-cell steps, not counting its own cell.
        let steps = (reach / (res / 2.0)).floor() as usize;
        let (ux, uy) = (dx / horizontal, dy / horizontal);
        let end_cell = g.world_to_cell(px, py);
        for s in 1..=steps {
            let back = s as f64 * res / 2.0;
            if let Some(cell) = g.world_to_cell(px - ux * back, py - uy * back)
                && Some(cell) != end_cell
            {
                let c = g.index(cell);
                terrain.cleared[c] = true;
                terrain.cleared_floor_z[c] = terrain.cleared_floor_z[c].min(p[2]);
            }
        }
    }
}
