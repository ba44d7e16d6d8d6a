//! Line-of-sight shortening of a grid path.
//!
//! Cost model for straight segments: a segment pays, in every cell it crosses,
//! its length inside that cell times the cell's unit-step cost (the continuous
//! counterpart of [`crate::model`]). A grid edge between two cell centres pays half
//! its length in each end cell under this model, so both paths are measured alike.
//! A segment may only pass through traversable cells, including the cells it
//! merely touches at a corner (unless the planner's model allows corner cutting).

use crate::CostModel;
use rascal_core::{Cell, CostmapView};

/// A shortened path: waypoints (a subset of the grid path's cells, joined by straight
/// segments) and its cost under the straight-segment model.
#[derive(Debug, Clone, PartialEq)]
pub struct ShortenedPath {
    pub waypoints: Vec<Cell>,
    /// Cost of the shortened path [m-equivalent].
    pub cost: f64,
    /// Cost of the input path under the same straight-segment model [m-equivalent].
    pub original_cost: f64,
}

/// Cost of the straight segment between two cell centres, or `None` if it crosses
/// or touches a blocked cell. Walks the cells by Amanatides-Woo voxel traversal.
pub fn segment_cost(map: &CostmapView<'_>, model: &CostModel, a: Cell, b: Cell) -> Option<f64> {
    let (dx, dy) = (b.col as f64 - a.col as f64, b.row as f64 - a.row as f64);
    let length = (dx * dx + dy * dy).sqrt();
    let (mut col, mut row) = (a.col as i64, a.row as i64);
    let (step_c, step_r) = (dx.signum() as i64, dy.signum() as i64);
    // Parameter t in [0, 1] along the segment at which the next column / row boundary is crossed.
    let t_delta_c = if dx != 0.0 { 1.0 / dx.abs() } else { f64::INFINITY };
    let t_delta_r = if dy != 0.0 { 1.0 / dy.abs() } else { f64::INFINITY };
    let mut t_max_c = if dx != 0.0 { 0.5 * t_delta_c } else { f64::INFINITY };
    let mut t_max_r = if dy != 0.0 { 0.5 * t_delta_r } else { f64::INFINITY };
    let value_at = |row: i64, col: i64| map.get(Cell::new(row as usize, col as usize));
    let mut t = 0.0;
    let mut total = 0.0;
    loop {
        let here = model.unit_cost(value_at(row, col));
        if here == f64::INFINITY {
            return None;
        }
        let t_next = t_max_c.min(t_max_r).min(1.0);
        total += (t_next - t) * length * here;
        if t_next >= 1.0 {
            break;
        }
        t = t_next;
        // Exactly through a corner: the two side cells are touched and must be free,
        // unless the planner itself may cut corners.
        if (t_max_c - t_max_r).abs() < 1e-12 {
            let sides_free =
                model.traversable(value_at(row, col + step_c)) && model.traversable(value_at(row + step_r, col));
            if !model.corner_cutting && !sides_free {
                return None;
            }
            col += step_c;
            row += step_r;
            t_max_c += t_delta_c;
            t_max_r += t_delta_r;
        } else if t_max_c < t_max_r {
            col += step_c;
            t_max_c += t_delta_c;
        } else {
            row += step_r;
            t_max_r += t_delta_r;
        }
    }
    debug_assert_eq!((row as usize, col as usize), (b.row, b.col));
    Some(total)
}

/// Greedy string pulling: from each kept waypoint, jump to the farthest later path cell
/// whose straight segment is clear and no costlier than the path it replaces.
pub fn shorten_path(map: &CostmapView<'_>, model: &CostModel, path: &[Cell]) -> ShortenedPath {
    if path.len() < 2 {
        return ShortenedPath { waypoints: path.to_vec(), cost: 0.0, original_cost: 0.0 };
    }
    // prefix[i]: straight-segment cost of the grid path from path[0] to path[i].
    let mut prefix = vec![0.0; path.len()];
    for i in 1..path.len() {
        let edge = segment_cost(map, model, path[i - 1], path[i]).unwrap_or(f64::INFINITY);
        prefix[i] = prefix[i - 1] + edge;
    }
    let mut waypoints = vec![path[0]];
    let mut cost = 0.0;
    let mut anchor = 0;
    while anchor + 1 < path.len() {
        let mut best = anchor + 1;
        let mut best_cost = prefix[anchor + 1] - prefix[anchor];
        for j in anchor + 2..path.len() {
            match segment_cost(map, model, path[anchor], path[j]) {
                Some(c) if c <= (prefix[j] - prefix[anchor]) * (1.0 + 1e-12) => {
                    best = j;
                    best_cost = c;
                }
                _ => break,
            }
        }
        waypoints.push(path[best]);
        cost += best_cost;
        anchor = best;
    }
    ShortenedPath { waypoints, cost, original_cost: prefix[path.len() - 1] }
}
