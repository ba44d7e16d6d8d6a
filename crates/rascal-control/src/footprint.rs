//! The rectangular footprint against a costmap: it touches an obstacle when any cell
//! under its outline is lethal (DWB's footprint critic checks the outline the same way;
//! an obstacle inside the footprint entered through the outline earlier along the
//! trajectory). Points along the outline are spaced at half a cell.

use crate::trajectory::Pose2;
use rascal_core::CostmapView;
use rascal_core::costmap::cost;

/// Outline points in the body frame.
#[derive(Debug, Clone)]
pub struct Footprint {
    outline: Vec<(f64, f64)>,
}

impl Footprint {
    pub fn rectangle(length_m: f64, width_m: f64, resolution_m: f64) -> Self {
        let (hl, hw) = (length_m / 2.0, width_m / 2.0);
        let corners = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)];
        let mut outline = Vec::new();
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let n = (((b.0 - a.0).hypot(b.1 - a.1)) / (resolution_m / 2.0)).ceil().max(1.0) as usize;
            for i in 0..n {
                let f = i as f64 / n as f64;
                outline.push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
            }
        }
        outline.push((0.0, 0.0));
        Self { outline }
    }

    /// The highest cost under the outline at `pose`: `None` when a point is off the map.
    pub fn max_cost(&self, pose: &Pose2, map: &CostmapView<'_>) -> Option<u8> {
        let (s, c) = pose.heading.sin_cos();
        let g = &map.geometry;
        let inv = 1.0 / g.resolution_m;
        let mut worst = 0u8;
        for &(bx, by) in &self.outline {
            let (x, y) = (pose.x + c * bx - s * by, pose.y + s * bx + c * by);
            let (col, row) = ((x - g.origin.0) * inv, (y - g.origin.1) * inv);
            if !(col >= 0.0 && row >= 0.0 && col < g.cols as f64 && row < g.rows as f64) {
                return None;
            }
            let v = map.cells[row as usize * g.cols + col as usize];
            // Unknown ground is not an obstacle to the footprint (the planner's business).
            if v != cost::UNKNOWN {
                worst = worst.max(v);
            }
        }
        Some(worst)
    }

    /// The footprint at `pose` touches a lethal cell (or leaves the map).
    pub fn collides(&self, pose: &Pose2, map: &CostmapView<'_>) -> bool {
        self.max_cost(pose, map).is_none_or(|c| c >= cost::LETHAL)
    }

    /// Indices of the lethal cells under the whole rectangle (the outline's points and
    /// the inside, sampled every half cell) at `pose`.
    pub fn lethal_cells_under(
        &self,
        length_m: f64,
        width_m: f64,
        pose: &Pose2,
        map: &CostmapView<'_>,
    ) -> Vec<usize> {
        let g = &map.geometry;
        let step = g.resolution_m / 2.0;
        let (nx, ny) = ((length_m / step).ceil() as usize, (width_m / step).ceil() as usize);
        let (s, c) = pose.heading.sin_cos();
        let inside = (0..=nx).flat_map(|i| {
            (0..=ny).map(move |j| {
                (-length_m / 2.0 + length_m * i as f64 / nx as f64, -width_m / 2.0 + width_m * j as f64 / ny as f64)
            })
        });
        let mut out = Vec::new();
        for (bx, by) in inside.chain(self.outline.iter().copied()) {
            {
                let (x, y) = (pose.x + c * bx - s * by, pose.y + s * bx + c * by);
                let (col, row) = ((x - g.origin.0) / g.resolution_m, (y - g.origin.1) / g.resolution_m);
                if col >= 0.0 && row >= 0.0 && col < g.cols as f64 && row < g.rows as f64 {
                    let k = row as usize * g.cols + col as usize;
                    if map.cells[k] >= cost::LETHAL && map.cells[k] != cost::UNKNOWN {
                        out.push(k);
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}
