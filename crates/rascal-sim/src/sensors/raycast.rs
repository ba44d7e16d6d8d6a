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
    let mut walk = GridWalk::new(o, d, map.origin, BLOCK as f64 * map.resolution_m);
    let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let min_step = 0.25 * map.resolution_m;
    let mut t = 0.0;
    while t < max_range {
        let (bx, by) = walk.cell(map.block_cols, map.block_rows)?;
        if d[2] >= 0.0 && o[2] + t * d[2] > map.max_z {
            return None; // above everything and climbing
        }
        let block = map.blocks[by * map.block_cols + bx];
        let t_exit = walk.t_exit().min(max_range);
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
        walk.advance();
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
    let mut walk = GridWalk::new(o, d, world.terrain.origin, cell);
    let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let mut best: Option<(f64, usize)> = None;
    loop {
        if let Some((cx, cy)) = walk.cell(cols, rows) {
            for &i in world.rocks_in_cell(cx, cy) {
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
        let t_exit = walk.t_exit();
        if best.is_some_and(|(b, _)| b <= t_exit) || horizontal < 1e-9 {
            break;
        }
        walk.advance();
        if t_exit > limit || (d[2] >= 0.0 && o[2] + t_exit * d[2] > world.max_rock_top) {
            break;
        }
    }
    best
}

/// Amanatides-Woo walk over square cells of side `cell` (grid corner at `origin`) under
/// a ray's ground track.
struct GridWalk {
    cx: i64,
    cy: i64,
    step: (i64, i64),
    /// Ray distance per cell crossed in x and in y.
    t_delta: (f64, f64),
    /// Ray distance to the next x and y cell boundary.
    t_max: (f64, f64),
}

impl GridWalk {
    fn new(o: [f64; 3], d: [f64; 3], origin: (f64, f64), cell: f64) -> Self {
        let (gx, gy) = ((o[0] - origin.0) / cell, (o[1] - origin.1) / cell);
        let delta = |dir: f64| if dir != 0.0 { cell / dir.abs() } else { f64::INFINITY };
        let first = |g: f64, dir: f64, delta: f64| {
            if dir == 0.0 {
                f64::INFINITY
            } else if dir > 0.0 {
                (g.floor() + 1.0 - g) * delta
            } else {
                (g - g.floor()) * delta
            }
        };
        let t_delta = (delta(d[0]), delta(d[1]));
        Self {
            cx: gx.floor() as i64,
            cy: gy.floor() as i64,
            step: (if d[0] >= 0.0 { 1 } else { -1 }, if d[1] >= 0.0 { 1 } else { -1 }),
            t_delta,
            t_max: (first(gx, d[0], t_delta.0), first(gy, d[1], t_delta.1)),
        }
    }

    /// The current cell, if inside a `cols` x `rows` grid.
    #[inline]
    fn cell(&self, cols: usize, rows: usize) -> Option<(usize, usize)> {
        (self.cx >= 0 && self.cy >= 0 && (self.cx as usize) < cols && (self.cy as usize) < rows)
            .then_some((self.cx as usize, self.cy as usize))
    }

    /// Ray distance at which the walk leaves the current cell.
    #[inline]
    fn t_exit(&self) -> f64 {
        self.t_max.0.min(self.t_max.1)
    }

    #[inline]
    fn advance(&mut self) {
        if self.t_max.0 < self.t_max.1 {
            self.t_max.0 += self.t_delta.0;
            self.cx += self.step.0;
        } else {
            self.t_max.1 += self.t_delta.1;
            self.cy += self.step.1;
        }
    }
}
