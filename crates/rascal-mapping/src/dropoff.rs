//! Drop-offs from missing returns. Following one ray (one scan angle) across the tilt,
//! its returns walk over the ground towards or away from the robot. Where the ground
//! falls away (a crater's edge, a ledge), the returns stop at the edge and resume
//! farther out, lower than a traversable slope would put them: the edge, and the stretch
//! behind it that no return reached, are negative obstacles.
//!
//! Lower than a traversable slope would put them: either by more than the slope limit
//! allows over the whole gap, or because the ground went out of sight under a ray that
//! itself descends more steeply than the slope limit (the ground beyond the edge falls
//! below that ray somewhere in the gap, so it falls faster than the limit there). The
//! second sees a ledge near the rover that the first, allowing the whole gap a
//! traversable slope, would let through.

use crate::config::MappingConfig;
use crate::sweep::Sweep;
use crate::terrain::{CellClass, Terrain};
use rascal_core::costmap::cost;

/// Scans apart beyond which two returns of a ray are not compared (the tilt turned, or
/// the robot moved).
const MAX_SCANS_APART: u32 = 8;
/// How far behind the edge the unseen stretch is marked [m].
const MARK_BEHIND_M: f64 = 0.6;

pub fn mark(sweep: &Sweep, cell_of: &[u32], terrain: &mut Terrain, config: &MappingConfig) {
    let n = sweep.points.len();
    if n == 0 {
        return;
    }
    // Counting sort of the points by ray, keeping scan order within each ray.
    let rays = sweep.ray_of.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut start = vec![0usize; rays + 1];
    for &k in &sweep.ray_of {
        start[k as usize + 1] += 1;
    }
    for k in 0..rays {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut order = vec![0usize; n];
    for (i, &k) in sweep.ray_of.iter().enumerate() {
        order[fill[k as usize]] = i;
        fill[k as usize] += 1;
    }
    let slope_tan = config.max_slope_deg.to_radians().tan();
    let g = terrain.geometry;
    let is_ground =
        |i: usize, terrain: &Terrain| cell_of[i] != u32::MAX && terrain.class[cell_of[i] as usize] == CellClass::Ground;
    // Horizontal distance of each return from its scan's optical centre.
    let dist: Vec<f64> = (0..n)
        .map(|i| {
            let (p, o) = (sweep.points[i], sweep.origins[sweep.scan_of[i] as usize]);
            (f64::from(p[0]) - o[0]).hypot(f64::from(p[1]) - o[1])
        })
        .collect();
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for k in 0..rays {
        let list = &order[start[k]..start[k + 1]];
        for pair in list.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if sweep.scan_of[b].abs_diff(sweep.scan_of[a]) > MAX_SCANS_APART {
                continue;
            }
            let (near, far) = if dist[a] <= dist[b] { (a, b) } else { (b, a) };
            let gap = dist[far] - dist[near];
            if gap < config.dropoff_gap_m || !is_ground(near, terrain) {
                continue;
            }
            let drop = f64::from(sweep.points[near][2]) - f64::from(sweep.points[far][2]);
            let origin = sweep.origins[sweep.scan_of[near] as usize];
            let ray_tan = (origin[2] - f64::from(sweep.points[near][2])) / dist[near].max(1e-9);
            let hidden_steeply = ray_tan >= slope_tan && drop > config.negative_depth_m;
            if hidden_steeply || drop > config.negative_depth_m + slope_tan * gap {
                edges.push((near, far));
            }
        }
    }
    for (near, far) in edges {
        let (p, q) = (sweep.points[near], sweep.points[far]);
        let (dx, dy) = (f64::from(q[0] - p[0]), f64::from(q[1] - p[1]));
        let length = dx.hypot(dy);
        let reach = length.min(MARK_BEHIND_M);
        let steps = (reach / (g.resolution_m / 2.0)).ceil() as usize;
        for s in 0..=steps {
            let f = s as f64 / steps.max(1) as f64 * reach / length.max(1e-9);
            let (x, y) = (f64::from(p[0]) + f * dx, f64::from(p[1]) + f * dy);
            if let Some(cell) = g.world_to_cell(x, y) {
                let i = g.index(cell);
                if s == 0 || terrain.class[i] == CellClass::Unknown {
                    terrain.class[i] = CellClass::Negative;
                    terrain.cost[i] = cost::LETHAL;
                }
            }
        }
    }
}
