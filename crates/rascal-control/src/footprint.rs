//! The rectangular footprint against a costmap: it touches an obstacle when any cell
//! under its outline is lethal (DWB's footprint critic checks the outline the same way;
//! an obstacle inside the footprint entered through the outline earlier along the
//! trajectory). Points along the outline are spaced at half a cell.

use crate::trajectory::Pose2;
use rascal_core::CostmapView;
use rascal_core::costmap::cost;

/// Points in the body frame: the outline's, and the whole rectangle's.
#[derive(Debug, Clone)]
pub struct Footprint {
    /// The points checked against the costmap.
    outline: Vec<(f64, f64)>,
    /// Every half cell over the rectangle, edges included.
    area: Vec<(f64, f64)>,
}

impl Footprint {
    /// Outline and area points every half cell.
    pub fn rectangle(length_m: f64, width_m: f64, resolution_m: f64) -> Self {
        Self::rectangle_spaced(length_m, width_m, resolution_m / 2.0, resolution_m / 2.0)
    }

    /// Outline points every `outline_step_m`, area points every `area_step_m`.
    pub fn rectangle_spaced(length_m: f64, width_m: f64, outline_step_m: f64, area_step_m: f64) -> Self {
        let (hl, hw) = (length_m / 2.0, width_m / 2.0);
        let corners = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)];
        let mut outline = Vec::new();
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let n = (((b.0 - a.0).hypot(b.1 - a.1)) / outline_step_m).ceil().max(1.0) as usize;
            for i in 0..n {
                let f = i as f64 / n as f64;
                outline.push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
            }
        }
        outline.push((0.0, 0.0));
        let step = area_step_m;
        let (nx, ny) = ((length_m / step).ceil() as usize, (width_m / step).ceil() as usize);
        let area = (0..=nx)
            .flat_map(|i| {
                (0..=ny).map(move |j| (-hl + length_m * i as f64 / nx as f64, -hw + width_m * j as f64 / ny as f64))
            })
            .collect();
        Self { outline, area }
    }

    /// The costmap cell under each of `points` (body frame) at `pose`: its index, or
    /// `None` off the map.
    fn cells<'m>(
        points: &'m [(f64, f64)],
        pose: &Pose2,
        map: &'m CostmapView<'_>,
    ) -> impl Iterator<Item = Option<usize>> + 'm {
        let g = map.geometry;
        let (s, c) = pose.heading.sin_cos();
        let (px, py) = (pose.x, pose.y);
        let inv = 1.0 / g.resolution_m;
        points.iter().map(move |&(bx, by)| {
            let (x, y) = (px + c * bx - s * by, py + s * bx + c * by);
            let (col, row) = ((x - g.origin.0) * inv, (y - g.origin.1) * inv);
            (col >= 0.0 && row >= 0.0 && col < g.cols as f64 && row < g.rows as f64)
                .then(|| row as usize * g.cols + col as usize)
        })
    }

    /// The highest cost under the outline at `pose`: `None` when a point is off the map.
    /// Unknown cells do not count (the planner's business).
    pub fn max_cost(&self, pose: &Pose2, map: &CostmapView<'_>) -> Option<u8> {
        self.max_cost_forgiving(pose, map, &[], false)
    }

    /// As [`Self::max_cost`], with the lethal cells in `forgiven` (sorted indices)
    /// costing as much as an inscribed cell; with `unknown_blocks`, an unknown cell not
    /// forgiven costs as much as a lethal one (a forgiven one nothing).
    pub fn max_cost_forgiving(
        &self,
        pose: &Pose2,
        map: &CostmapView<'_>,
        forgiven: &[usize],
        unknown_blocks: bool,
    ) -> Option<u8> {
        let mut worst = 0u8;
        for k in Self::cells(&self.outline, pose, map) {
            let k = k?;
            let mut v = map.cells[k];
            let is_forgiven = || !forgiven.is_empty() && forgiven.binary_search(&k).is_ok();
            if v == cost::UNKNOWN {
                // Unknown cells cost nothing, as they always have; a forgiven one may be
                // left (it is under the rover), one not forgiven blocks when asked.
                if !unknown_blocks || is_forgiven() {
                    continue;
                }
                v = cost::LETHAL;
            } else if v >= cost::LETHAL && is_forgiven() {
                v = cost::INSCRIBED;
            }
            worst = worst.max(v);
        }
        Some(worst)
    }

    /// The footprint at `pose` touches a lethal cell (or leaves the map).
    pub fn collides(&self, pose: &Pose2, map: &CostmapView<'_>) -> bool {
        self.max_cost(pose, map).is_none_or(|c| c >= cost::LETHAL)
    }

    /// A lethal cell under the outline at `pose` that is not in `allowed` (sorted
    /// indices), or the outline off the map.
    pub fn touches_lethal_outside(&self, pose: &Pose2, map: &CostmapView<'_>, allowed: &[usize]) -> bool {
        Self::cells(&self.outline, pose, map)
            .any(|k| k.is_none_or(|k| is_lethal(map.cells[k]) && allowed.binary_search(&k).is_err()))
    }

    /// Indices of every cell under the whole rectangle at `pose` (on the map), sorted.
    pub fn cells_under(&self, pose: &Pose2, map: &CostmapView<'_>) -> Vec<usize> {
        let mut out: Vec<usize> = Self::cells(&self.area, pose, map).flatten().collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Indices of the unknown cells under the whole rectangle at `pose`, sorted.
    pub fn unknown_cells_under(&self, pose: &Pose2, map: &CostmapView<'_>) -> Vec<usize> {
        let mut out: Vec<usize> =
            Self::cells(&self.area, pose, map).flatten().filter(|&k| map.cells[k] == cost::UNKNOWN).collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Indices of the lethal cells under the whole rectangle at `pose`, sorted.
    pub fn lethal_cells_under(&self, pose: &Pose2, map: &CostmapView<'_>) -> Vec<usize> {
        let mut out: Vec<usize> =
            Self::cells(&self.area, pose, map).flatten().filter(|&k| is_lethal(map.cells[k])).collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// An obstacle to the footprint: lethal, and not unknown.
fn is_lethal(v: u8) -> bool {
    v >= cost::LETHAL && v != cost::UNKNOWN
}
