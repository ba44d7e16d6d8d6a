//! Ray casting against the world: the heightmap by conservative stepping (a step never
//! passes the ground: the gap to the ground divided by how fast the ray can close it,
//! given the steepest slope), refined by bisection; rocks by walking the rock grid's
//! cells under the ray and intersecting spheres.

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
pub fn cast_terrain(world: &World, o: [f64; 3], d: [f64; 3], max_range: f64) -> Option<f64> {
    let map = &world.terrain;
    let horizontal = d[0].hypot(d[1]);
    // How fast the gap between ray and ground can shrink per metre of ray, with margin.
    let closing = 1.1 * map.max_slope * horizontal + (-d[2]).max(0.0) + 1e-6;
    let min_step = 0.25 * map.resolution_m;
    let mut t = 0.0;
    let mut gap = o[2] - map.height(o[0], o[1]);
    if gap <= 0.0 {
        return Some(0.0);
    }
    while t < max_range {
        if d[2] >= 0.0 && o[2] + t * d[2] > map.max_z {
            return None; // above everything and climbing
        }
        let step = (gap / closing).max(min_step);
        let next = (t + step).min(max_range);
        let p = [o[0] + next * d[0], o[1] + next * d[1], o[2] + next * d[2]];
        if !map.contains(p[0], p[1]) {
            return None;
        }
        let next_gap = p[2] - map.height(p[0], p[1]);
        if next_gap <= 0.0 {
            // Crossed between t and next: bisect.
            let (mut lo, mut hi) = (t, next);
            for _ in 0..12 {
                let mid = 0.5 * (lo + hi);
                let m = [o[0] + mid * d[0], o[1] + mid * d[1], o[2] + mid * d[2]];
                if m[2] - map.height(m[0], m[1]) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        t = next;
        gap = next_gap;
        if next >= max_range {
            break;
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
    let horizontal = d[0].hypot(d[1]);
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
        if t_cell > limit {
            break;
        }
    }
    best
}
