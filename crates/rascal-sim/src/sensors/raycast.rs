//! Ray casting against the world: the heightmap by conservative stepping (a step never
//! passes the ground: the gap to the ground divided by how fast the ray can close it,
//! given the steepest slope), refined by secant steps; rocks by walking the rock grid's
//! cells under the ray and intersecting spheres.

use crate::terrain::BLOCK;
use crate::world::{Rock, World};

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hit {
    Ground,
    Rock(usize),
}

/// Distance along unit ray `dir` from `origin` to the first hit within `max_range`.
pub fn cast(world: &World, origin: [f64; 3], dir: [f64; 3], max_range: f64) -> Option<(f64, Hit)> {
    let ground = cast_terrain(world, origin, dir, max_range);
    let limit = ground.unwrap_or(max_range);
    match cast_rocks(world, origin, dir, limit) {
        Some((t, id)) => Some((t, Hit::Rock(id))),
        None => ground.map(|t| (t, Hit::Ground)),
    }
}

/// Distance to the ground, if within `max_range` and over the heightmap.
///
/// Walks the heightmap's blocks under the ray (2D DDA). A block whose highest ground
/// lies below the ray's lowest point over it is skipped whole; inside the others the ray
/// strides by the gap to the ground over the block's steepest slope, which can never
/// step past the surface, and the crossing is refined by secant steps.
pub fn cast_terrain(world: &World, o: [f64; 3], d: [f64; 3], max_range: f64) -> Option<f64> {
    let map = &world.terrain;
    if o[2] - map.height(o[0], o[1]) <= 0.0 {
        return Some(0.0);
    }
    let size = BLOCK as f64 * map.resolution_m;
    let (gx, gy) = ((o[0] - map.origin.0) / size, (o[1] - map.origin.1) / size);
    let (mut bx, mut by) = (gx.floor() as i64, gy.floor() as i64);
    let (step_x, step_y) = (if d[0] >= 0.0 { 1 } else { -1 }, if d[1] >= 0.0 { 1 } else { -1 });
    let t_delta_x = if d[0] != 0.0 { size / d[0].abs() } else { f64::INFINITY };
    let t_delta_y = if d[1] != 0.0 { size / d[1].abs() } else { f64::INFINITY };
    let frac = |g: f64, dir: f64| if dir >= 0.0 { g.floor() + 1.0 - g } else { g - g.floor() };
    let mut t_max_x = if d[0] != 0.0 { frac(gx, d[0]) * t_delta_x } else { f64::INFINITY };
    let mut t_max_y = if d[1] != 0.0 { frac(gy, d[1]) * t_delta_y } else { f64::INFINITY };
    let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let min_step = 0.25 * map.resolution_m;
    let mut t = 0.0;
    while t < max_range {
        if bx < 0 || by < 0 || bx as usize >= map.block_cols || by as usize >= map.block_rows {
            return None;
        }
        if d[2] >= 0.0 && o[2] + t * d[2] > map.max_z {
            return None; // above everything and climbing
        }
        let block = map.blocks[by as usize * map.block_cols + bx as usize];
        let t_exit = t_max_x.min(t_max_y).min(max_range);
        let lowest = o[2] + d[2] * if d[2] < 0.0 { t_exit } else { t };
        if lowest > block.max_z as f64 {
            t = t_exit;
        } else {
            let closing = 1.1 * block.max_slope as f64 * horizontal + (-d[2]).max(0.0) + 1e-9;
            let height_at = |t: f64| {
                let (x, y) = (o[0] + t * d[0], o[1] + t * d[1]);
                o[2] + t * d[2] - map.height(x, y)
            };
            let mut gap = height_at(t);
            while t < t_exit {
                let next = (t + (gap / closing).max(min_step)).min(t_exit);
                let next_gap = height_at(next);
                if next_gap <= 0.0 {
                    // Crossed between t and next (at most a few cm apart near the ground): two
                    // secant steps on the gap, which is nearly linear over so short a span.
                    let (mut lo, mut hi, mut g_lo, mut g_hi) = (t, next, gap, next_gap);
                    for _ in 0..2 {
                        let mid = lo + (hi - lo) * g_lo / (g_lo - g_hi);
                        let g = height_at(mid);
                        if g > 0.0 {
                            (lo, g_lo) = (mid, g);
                        } else {
                            (hi, g_hi) = (mid, g);
                        }
                        if g.abs() < 1e-6 {
                            return Some(mid);
                        }
                    }
                    return Some(lo + (hi - lo) * g_lo / (g_lo - g_hi));
                }
                t = next;
                gap = next_gap;
            }
        }
        if t_max_x < t_max_y {
            t_max_x += t_delta_x;
            bx += step_x;
        } else {
            t_max_y += t_delta_y;
            by += step_y;
        }
        if horizontal < 1e-12 {
            // Straight down or up: the ground below the origin, or nothing.
            return if d[2] < 0.0 { Some(o[2] - map.height(o[0], o[1])) } else { None };
        }
    }
    None
}

/// Ray-sphere intersection: the nearest non-negative distance.
#[inline]
pub fn hit_sphere(o: [f64; 3], d: [f64; 3], rock: &Rock) -> Option<f64> {
    let oc = [o[0] - rock.centre[0], o[1] - rock.centre[1], o[2] - rock.centre[2]];
    let b = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
    let c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - rock.radius_m * rock.radius_m;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let t = -b - s;
    if t >= 0.0 {
        Some(t)
    } else if -b + s >= 0.0 {
        Some(0.0) // inside
    } else {
        None
    }
}

/// Nearest rock hit within `limit`: walks the rock grid cells the ray's ground track crosses.
pub fn cast_rocks(world: &World, o: [f64; 3], d: [f64; 3], limit: f64) -> Option<(f64, usize)> {
    let (cell, cols, rows) = world.rock_grid();
    let origin = world.terrain.origin;
    let (gx, gy) = ((o[0] - origin.0) / cell, (o[1] - origin.1) / cell);
    let (mut cx, mut cy) = (gx.floor() as i64, gy.floor() as i64);
    let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let (step_x, step_y) = (if d[0] >= 0.0 { 1 } else { -1 }, if d[1] >= 0.0 { 1 } else { -1 });
    // Ray distance per cell crossed in x and y, and to the first crossing.
    let t_delta_x = if d[0] != 0.0 { cell / d[0].abs() } else { f64::INFINITY };
    let t_delta_y = if d[1] != 0.0 { cell / d[1].abs() } else { f64::INFINITY };
    let frac = |g: f64, dir: f64| if dir >= 0.0 { g.floor() + 1.0 - g } else { g - g.floor() };
    let mut t_max_x = if d[0] != 0.0 { frac(gx, d[0]) * t_delta_x } else { f64::INFINITY };
    let mut t_max_y = if d[1] != 0.0 { frac(gy, d[1]) * t_delta_y } else { f64::INFINITY };
    let mut best: Option<(f64, usize)> = None;
    let mut t_cell = 0.0;
    loop {
        if cx >= 0 && cy >= 0 && (cx as usize) < cols && (cy as usize) < rows {
            for &i in world.rocks_in_cell(cx as usize, cy as usize) {
                let rock = &world.rocks[i as usize];
                if !rock.present {
                    continue;
                }
                if let Some(t) = hit_sphere(o, d, rock)
                    && t <= limit
                    && best.is_none_or(|(b, _)| t < b)
                {
                    best = Some((t, rock.id));
                }
            }
        }
        // A hit closer than where this cell ends cannot be beaten by later cells.
        let t_exit = t_max_x.min(t_max_y);
        if best.is_some_and(|(b, _)| b <= t_exit) || t_cell > limit || horizontal < 1e-9 && t_cell > 0.0 {
            break;
        }
        if horizontal < 1e-9 {
            break;
        }
        if t_max_x < t_max_y {
            t_cell = t_max_x;
            t_max_x += t_delta_x;
            cx += step_x;
        } else {
            t_cell = t_max_y;
            t_max_y += t_delta_y;
            cy += step_y;
        }
        if t_cell > limit || (d[2] >= 0.0 && o[2] + t_cell * d[2] > world.max_rock_top) {
            break;
        }
    }
    best
}
