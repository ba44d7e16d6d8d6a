//! One sweep's points -> a terrain costmap over a window of cells.
//!
//! 1. Per-cell elevation statistics (count, lowest, highest, mean).
//! 2. Ground: a progressive morphological filter (Zhang et al. 2003) opens the surface of
//!    lowest points with growing windows, up to `ground_window_m`; a cell whose lowest
//!    point stands above the opened surface by more than the tolerance (plus what the
//!    slope limit allows across the window) holds no ground.
//! 3. Local planes: least squares over the ground cells of a `plane_window_m` window (from
//!    summed-area tables, O(1) per cell) give each cell a ground height, a slope and a
//!    roughness (RMS residual), in the manner of the traversability filters of ANYbotics'
//!    elevation mapping; under a wide obstacle the window grows to `ground_window_m`.
//! 4. Classes: a step above the ground (the plane, or the widest window's plane where
//!    that is lower, as under a flat rock top) higher than the clearance, less
//!    `step_margin_m`, is lethal, a slope over the limit is lethal (the paper's "ramp"
//!    detector, graded below it), a lowest point deeper than `negative_depth_m` under
//!    the ground (or under the ground next to it, less what the slope limit allows) is
//!    a hole or a ledge; drop-offs
//!    are found along each ray's profile across the tilt: ground returns that stop, and
//!    resume farther out and lower than a traversable slope allows (`dropoff.rs`).
//!    Returns stacked higher than the clearance within a cell are a face (lethal), and
//!    cells standing that high above an obstacle's foot next to it are its top.
//!    Other observed cells cost `1 + 251 r^2`, r the largest of slope / limit,
//!    roughness / critical roughness and step / clearance. Never-seen cells are 255.
//! 5. Rays traced over their last stretch, where they pass within the lethal step of the
//!    ground they land on, clear the cells they cross (used by the global map to forget
//!    obstacles that are no longer there).
//! 6. A cell no return reached, passed over by a ray well below the ground seen next to
//!    it, is past a ledge (`mark_shadows`): a drop-off where no ray profile crosses it.

use crate::config::MappingConfig;
use crate::morphology;
use crate::sweep::Sweep;
use rascal_core::GridGeometry;
use rascal_core::costmap::cost;

/// World (x, y) -> cell index of a window, without the general `GridGeometry` checks in
/// the inner loops over every point.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellIndex {
    x0: f64,
    y0: f64,
    inv: f64,
    rows: usize,
    cols: usize,
}

impl CellIndex {
    pub(crate) fn new(g: &GridGeometry) -> Self {
        Self { x0: g.origin.0, y0: g.origin.1, inv: 1.0 / g.resolution_m, rows: g.rows, cols: g.cols }
    }

    #[inline]
    pub(crate) fn of(&self, x: f64, y: f64) -> Option<usize> {
        let (c, r) = ((x - self.x0) * self.inv, (y - self.y0) * self.inv);
        // Also false for NaN.
        if c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64 {
            Some(r as usize * self.cols + c as usize)
        } else {
            None
        }
    }
}

/// Ground cells a plane needs before its slope alone makes a cell lethal (fewer, far
/// out, and a slope is as likely the foot of a rock); they must also spread in both
/// directions (`Fit::conditioned`).
const MIN_SLOPE_CELLS: f64 = 12.0;

/// What a cell was found to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum CellClass {
    Unknown = 0,
    Ground = 1,
    /// A step taller than the clearance (a rock).
    Obstacle = 2,
    /// Steeper than the slope limit.
    Slope = 3,
    /// A hole or the edge of a drop-off.
    Negative = 4,
}

impl CellClass {
    pub fn is_lethal(self) -> bool {
        matches!(self, Self::Obstacle | Self::Slope | Self::Negative)
    }
}

/// A sweep's terrain over a window.
#[derive(Clone)]
pub struct Terrain {
    pub geometry: GridGeometry,
    pub class: Vec<CellClass>,
    /// Uninflated cost: 1..252 graded, 254 lethal, 255 unknown.
    pub cost: Vec<u8>,
    /// Returns per cell.
    pub hits: Vec<u32>,
    /// Ground height under the cell [m] (NaN where none could be fitted).
    pub ground_z: Vec<f32>,
    /// Slope of the local ground plane [rad] (NaN where none).
    pub slope_rad: Vec<f32>,
    /// RMS residual of the local ground plane [m] (NaN where none).
    pub roughness_m: Vec<f32>,
    /// Crossed by a ray within the lethal step (clearance less its margin) of the ground.
    pub cleared: Vec<bool>,
    /// Lowest landing height of the rays that cleared the cell [m] (+inf if none).
    pub cleared_floor_z: Vec<f32>,
    /// What a cell no return reached costs when it lies in the sensor's blind zone, in
    /// front of the robot up to the nearest ground a ray reached there, that ground being
    /// level with the robot's own (`bridge_blind_zone`); `cost::UNKNOWN` elsewhere. Not an
    /// observation: the global map takes it only where it has seen nothing.
    pub assumed: Vec<u8>,
}

/// What classification hands to the gap filling: the planes, the ground mask and the
/// small window's half-width.
struct Fitted {
    planes: Planes,
    ground: Vec<bool>,
    half: usize,
}

/// Ground plane fits from one summed-area table of the ten sums a least-squares plane
/// needs (count, x, y, z, xx, xy, yy, xz, yz, zz over ground cells; x, y in cells), with a
/// row and column of zeros in front.
#[derive(Clone)]
struct Planes {
    cols: usize,
    sums: Vec<[f64; 10]>,
}

/// Plane at a cell: height at its centre, slope [rad], roughness [m].
struct Fit {
    z: f64,
    slope: f64,
    roughness: f64,
    /// Ground cells the plane was fitted to.
    cells: f64,
    /// The cells spread in both directions (a line of cells tilts its plane at will).
    conditioned: bool,
}

impl Planes {
    fn new(ground: &[bool], mean_z: &[f32], rows: usize, cols: usize) -> Self {
        let w = cols + 1;
        let mut sums = vec![[0.0f64; 10]; (rows + 1) * w];
        for r in 0..rows {
            let mut row_sum = [0.0f64; 10];
            for c in 0..cols {
                let i = r * cols + c;
                if ground[i] {
                    let (x, y, z) = (c as f64, r as f64, f64::from(mean_z[i]));
                    let v = [1.0, x, y, z, x * x, x * y, y * y, x * z, y * z, z * z];
                    for k in 0..10 {
                        row_sum[k] += v[k];
                    }
                }
                let above = sums[r * w + c + 1];
                let cell = &mut sums[(r + 1) * w + c + 1];
                for k in 0..10 {
                    cell[k] = above[k] + row_sum[k];
                }
            }
        }
        Self { cols, sums }
    }

    /// The ten sums over rows r0..r1, columns c0..c1 (exclusive ends).
    #[inline]
    fn sum(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> [f64; 10] {
        let w = self.cols + 1;
        let (a, b, c, d) =
            (&self.sums[r1 * w + c1], &self.sums[r0 * w + c1], &self.sums[r1 * w + c0], &self.sums[r0 * w + c0]);
        std::array::from_fn(|k| a[k] - b[k] - c[k] + d[k])
    }

    /// Least-squares plane over the ground cells within `half` cells of (r, c).
    fn fit(&self, r: usize, c: usize, half: usize, rows: usize, cols: usize, resolution: f64) -> Option<Fit> {
        let (r0, r1) = (r.saturating_sub(half), (r + half + 1).min(rows));
        let (c0, c1) = (c.saturating_sub(half), (c + half + 1).min(cols));
        let [n, x, y, z, xx, xy, yy, xz, yz, zz] = self.sum(r0, r1, c0, c1);
        if n < 3.0 {
            return None;
        }
        let (mx, my, mz) = (x / n, y / n, z / n);
        let sxx = xx - n * mx * mx;
        let sxy = xy - n * mx * my;
        let syy = yy - n * my * my;
        let sxz = xz - n * mx * mz;
        let syz = yz - n * my * mz;
        let szz = zz - n * mz * mz;
        let det = sxx * syy - sxy * sxy;
        // Cells all on one line give no plane; fall back to a level one through their mean.
        let (a, b) = if det > 1e-6 * (sxx + syy).powi(2).max(1e-12) {
            ((sxz * syy - syz * sxy) / det, (syz * sxx - sxz * sxy) / det)
        } else {
            (0.0, 0.0)
        };
        let residual = (szz - a * sxz - b * syz).max(0.0);
        Some(Fit {
            z: mz + a * (c as f64 - mx) + b * (r as f64 - my),
            slope: (a.hypot(b) / resolution).atan(),
            roughness: (residual / n).sqrt(),
            cells: n,
            conditioned: {
                let (trace, gap) = (sxx + syy, ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt());
                (trace - gap) >= 0.1 * (trace + gap)
            },
        })
    }
}

/// Builds the terrain of `sweep` over `geometry` (a window of the world grid). The ray
/// clearing, which needs nothing else, runs on a second thread meanwhile.
pub fn build(sweep: &Sweep, geometry: GridGeometry, config: &MappingConfig) -> Terrain {
    std::thread::scope(|scope| {
        let clearing = scope.spawn(|| crate::raytrace::clear(sweep, &geometry, config));
        let (mut terrain, fitted) = classify(sweep, geometry, config);
        let rays = clearing.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
        terrain.cleared = rays.cleared;
        terrain.cleared_floor_z = rays.floor_z;
        fill_sampling_gaps(&mut terrain, &fitted.planes, &fitted.ground, fitted.half, config);
        mark_shadows(&mut terrain, &rays.ray_z, config);
        bridge_blind_zone(sweep, &mut terrain, config);
        terrain
    })
}

fn classify(sweep: &Sweep, geometry: GridGeometry, config: &MappingConfig) -> (Terrain, Fitted) {
    let (rows, cols, res) = (geometry.rows, geometry.cols, geometry.resolution_m);
    let len = rows * cols;
    // 1. Elevation statistics.
    let mut hits = vec![0u32; len];
    let mut z_min = vec![f32::NAN; len];
    let mut z_max = vec![f32::NAN; len];
    let mut z_sum = vec![0f64; len];
    let mut cell_of = Vec::with_capacity(sweep.points.len());
    let index = CellIndex::new(&geometry);
    for p in &sweep.points {
        let cell = index.of(f64::from(p[0]), f64::from(p[1]));
        cell_of.push(cell.map_or(u32::MAX, |i| i as u32));
        if let Some(i) = cell {
            hits[i] += 1;
            z_min[i] = if hits[i] == 1 { p[2] } else { z_min[i].min(p[2]) };
            z_max[i] = if hits[i] == 1 { p[2] } else { z_max[i].max(p[2]) };
            z_sum[i] += f64::from(p[2]);
        }
    }
    let mean_z: Vec<f32> =
        (0..len).map(|i| if hits[i] > 0 { (z_sum[i] / f64::from(hits[i])) as f32 } else { f32::NAN }).collect();

    // 2. Progressive morphological filter on the lowest points.
    let slope_tan = config.max_slope_deg.to_radians().tan();
    let mut ground: Vec<bool> = hits.iter().map(|&n| n > 0).collect();
    let largest = ((config.ground_window_m / res / 2.0).round() as usize).max(1);
    let mut surface = z_min.clone();
    let mut half = 1usize;
    loop {
        let opened = morphology::open(&surface, rows, cols, half);
        let tolerance = (config.ground_tolerance_m + slope_tan * half as f64 * res) as f32;
        for i in 0..len {
            if ground[i] && z_min[i] - opened[i] > tolerance {
                ground[i] = false;
            }
        }
        surface = opened;
        if half >= largest {
            break;
        }
        half = (half * 2).min(largest);
    }

    // 3. Local planes over ground cells, once more without the cells standing above
    // their own plane (the feet of rocks, which the coarse filter let through); 4.
    // classes and costs.
    let small = ((config.plane_window_m / res / 2.0).round() as usize).max(1);
    let first = Planes::new(&ground, &mean_z, rows, cols);
    let raised: Vec<usize> = (0..len)
        .filter(|&i| ground[i])
        .filter(|&i| {
            let (r, c) = (i / cols, i % cols);
            first
                .fit(r, c, small, rows, cols, res)
                .is_some_and(|f| f64::from(mean_z[i]) - f.z > config.ground_tolerance_m)
        })
        .collect();
    for &i in &raised {
        ground[i] = false;
    }
    let planes = if raised.is_empty() { first } else { Planes::new(&ground, &mean_z, rows, cols) };
    let mut terrain = Terrain {
        geometry,
        class: vec![CellClass::Unknown; len],
        cost: vec![cost::UNKNOWN; len],
        hits,
        ground_z: vec![f32::NAN; len],
        slope_rad: vec![f32::NAN; len],
        roughness_m: vec![f32::NAN; len],
        cleared: Vec::new(),
        cleared_floor_z: Vec::new(),
        assumed: vec![cost::UNKNOWN; len],
    };
    let max_slope = config.max_slope_deg.to_radians();
    // The highest ground next to each cell: a cell whose lowest point lies well below it
    // is a step down (a pit's wall, a ledge), even when its own plane followed it down.
    let ground_mean: Vec<f32> = (0..len).map(|i| if ground[i] { mean_z[i] } else { f32::NAN }).collect();
    let beside = morphology::filter(&ground_mean, rows, cols, 1, true);
    let slope_across_cell = slope_tan * res * std::f64::consts::SQRT_2;
    for r in 0..rows {
        for c in 0..cols {
            let i = r * cols + c;
            if terrain.hits[i] == 0 {
                continue;
            }
            let Some(fit) =
                planes.fit(r, c, small, rows, cols, res).or_else(|| planes.fit(r, c, largest, rows, cols, res))
            else {
                // No ground anywhere near: the cell is all obstacle if it stands tall.
                let tall = f64::from(z_max[i] - surface[i]) > config.clearance_m;
                terrain.class[i] = if tall { CellClass::Obstacle } else { CellClass::Ground };
                terrain.cost[i] = if tall { cost::LETHAL } else { cost::MAX_NON_OBSTACLE };
                continue;
            };
            // The ground under the cell: its plane, unless the plane of the widest window
            // lies lower (a flat rock top, whose own plane is the rock; a convex crest
            // sinks that plane by only a fraction of its curvature).
            let wide = planes.fit(r, c, largest, rows, cols, res).map_or(fit.z, |f| f.z);
            let under = fit.z.min(wide);
            terrain.ground_z[i] = under as f32;
            terrain.slope_rad[i] = fit.slope as f32;
            terrain.roughness_m[i] = fit.roughness as f32;
            let step = f64::from(z_max[i]) - under;
            let reference =
                if beside[i].is_nan() { fit.z } else { fit.z.max(f64::from(beside[i]) - slope_across_cell) };
            let depth = reference - f64::from(z_min[i]);
            // Below the ground around it and not above it: the wall of a hole, however
            // low the widest opening sinks into it.
            let below = depth > config.negative_depth_m && f64::from(z_max[i]) <= reference + config.clearance_m;
            // Returns stacked higher than the clearance within one cell: a face.
            let face = f64::from(z_max[i] - z_min[i]) > config.clearance_m;
            let class = if below {
                CellClass::Negative
            } else if step > config.clearance_m - config.step_margin_m || face {
                CellClass::Obstacle
            } else if depth > config.negative_depth_m {
                CellClass::Negative
            } else if fit.slope > max_slope && fit.cells >= MIN_SLOPE_CELLS && fit.conditioned {
                CellClass::Slope
            } else {
                CellClass::Ground
            };
            terrain.class[i] = class;
            terrain.cost[i] = if class.is_lethal() {
                cost::LETHAL
            } else {
                let ratio = (fit.slope / max_slope)
                    .min(1.0)
                    .max(fit.roughness / config.roughness_crit_m)
                    .max(step.max(0.0) / config.clearance_m)
                    .min(1.0);
                (1.0 + 251.0 * ratio * ratio).round() as u8
            };
        }
    }
    climb_faces(&mut terrain, &z_min, config);
    crate::dropoff::mark(sweep, &cell_of, &mut terrain, config);
    (terrain, Fitted { planes, ground, half: small })
}

/// Far out, a rock's top can be all the ground its windows hold, and pass for ground.
/// From every obstacle cell standing on the ground, cells whose lowest return stands
/// higher than the clearance above that ground, next to it or next to such cells (within
/// `CLIMB_M`), are on top of it: obstacle too.
fn climb_faces(t: &mut Terrain, z_min: &[f32], config: &MappingConfig) {
    const CLIMB_M: f64 = 1.5;
    let (rows, cols) = (t.geometry.rows, t.geometry.cols);
    let reach = (CLIMB_M / t.geometry.resolution_m).ceil() as i64;
    let clearance = config.clearance_m as f32;
    // Seeds stand on the ground (a rock's face), not in a hole (a wall going down).
    let tolerance = config.ground_tolerance_m as f32;
    let on_ground = |i: usize| t.ground_z[i].is_finite() && z_min[i] >= t.ground_z[i] - tolerance;
    let mut queue: std::collections::VecDeque<(usize, f32, usize)> = (0..rows * cols)
        .filter(|&i| t.class[i] == CellClass::Obstacle && on_ground(i))
        .map(|i| (i, t.ground_z[i], i))
        .collect();
    while let Some((i, foot, seed)) = queue.pop_front() {
        let (r, c) = ((i / cols) as i64, (i % cols) as i64);
        let (sr, sc) = ((seed / cols) as i64, (seed % cols) as i64);
        for (dr, dc) in [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)] {
            let (nr, nc) = (r + dr, c + dc);
            if nr < 0
                || nc < 0
                || nr >= rows as i64
                || nc >= cols as i64
                || (nr - sr).abs().max((nc - sc).abs()) > reach
            {
                continue;
            }
            let n = nr as usize * cols + nc as usize;
            if t.class[n] == CellClass::Ground && t.hits[n] > 0 && z_min[n] > foot + clearance {
                t.class[n] = CellClass::Obstacle;
                t.cost[n] = cost::LETHAL;
                queue.push_back((n, foot, seed));
            }
        }
    }
}

/// The sensor cannot see the ground just in front of the robot (a tilting LIDAR looks
/// down at most so far): every sweep leaves a strip there that no return reached, and a
/// robot that drives only where it has looked could never start, nor leave a turn. Along
/// each ray, from the robot's body to the nearest ground that ray reached, the ground is
/// assumed continuous when that ground is level with the robot's own (no lower than
/// `negative_depth_m`, no higher than the clearance and the slope limit allow over the
/// distance): a ledge or a steep slope down inside the strip shows as nearest ground lower
/// than that, and the strip then stays unknown. Only cells no return reached are
/// assumed, and only as `Terrain::assumed`.
fn bridge_blind_zone(sweep: &Sweep, t: &mut Terrain, config: &MappingConfig) {
    if sweep.bases.len() != sweep.origins.len() {
        return; // (a sweep assembled elsewhere, without its bases)
    }
    let g = t.geometry;
    let index = CellIndex::new(&g);
    let rays = sweep.ray_of.iter().copied().max().map_or(0, |m| m as usize + 1);
    // The nearest return of each ray from its scan's body origin.
    let mut nearest: Vec<Option<(f64, usize)>> = vec![None; rays];
    for (i, p) in sweep.points.iter().enumerate() {
        let b = sweep.bases[sweep.scan_of[i] as usize];
        let d = (f64::from(p[0]) - b[0]).hypot(f64::from(p[1]) - b[1]);
        let k = sweep.ray_of[i] as usize;
        if nearest[k].is_none_or(|(best, _)| d < best) {
            nearest[k] = Some((d, i));
        }
    }
    let slope_tan = config.max_slope_deg.to_radians().tan();
    let step = 0.5 * g.resolution_m;
    for (d, i) in nearest.into_iter().flatten() {
        let p = sweep.points[i];
        let Some(landing) = index.of(f64::from(p[0]), f64::from(p[1])) else { continue };
        let z = f64::from(t.ground_z[landing]);
        if !z.is_finite() || d < step {
            continue;
        }
        let b = sweep.bases[sweep.scan_of[i] as usize];
        let rise = z - (b[2] - config.base_height_m);
        if rise < -config.negative_depth_m || rise > config.clearance_m + slope_tan * d {
            continue;
        }
        let ratio = ((rise.abs() / d) / slope_tan).min(1.0);
        let cost = (1.0 + 251.0 * ratio * ratio).round() as u8;
        let (ux, uy) = ((f64::from(p[0]) - b[0]) / d, (f64::from(p[1]) - b[1]) / d);
        let steps = (d / step).floor() as usize;
        for s in 0..steps {
            let (x, y) = (b[0] + ux * step * s as f64, b[1] + uy * step * s as f64);
            if let Some(c) = index.of(x, y)
                && c != landing
                && t.class[c] == CellClass::Unknown
            {
                t.assumed[c] = t.assumed[c].min(cost);
            }
        }
    }
}

/// Cells within this of the ground beside them are held to it by `mark_shadows`.
const SHADOW_NEAR_CELLS: i64 = 3;

/// Past a ledge, beside the rover or ahead of it, the ground that fell away is never seen
/// from above it (no ray profile crosses it when the ledge runs along the rays, so
/// `dropoff` cannot see it). The rays that flew over it on their way down bound it: a
/// cell no return reached, passed over by a ray lower than the ground seen within
/// `SHADOW_NEAR_CELLS` of it by more than `negative_depth_m` (and the slope limit across
/// the distance), lies that far below that ground at least: a drop-off. Sampling gaps on
/// open ground are passed over above the ground, and behind a rock the rays pass above
/// it, so neither is marked.
fn mark_shadows(t: &mut Terrain, ray_z: &[f32], config: &MappingConfig) {
    let (rows, cols, res) = (t.geometry.rows as i64, t.geometry.cols as i64, t.geometry.resolution_m);
    let slope_tan = config.max_slope_deg.to_radians().tan();
    let mut marked = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let i = (r * cols + c) as usize;
            if t.class[i] != CellClass::Unknown || !ray_z[i].is_finite() {
                continue;
            }
            let under = f64::from(ray_z[i]);
            let near = SHADOW_NEAR_CELLS;
            let drop = (-near..=near).any(|dr| {
                (-near..=near).any(|dc| {
                    let (rr, cc) = (r + dr, c + dc);
                    if rr < 0 || cc < 0 || rr >= rows || cc >= cols {
                        return false;
                    }
                    let j = (rr * cols + cc) as usize;
                    let z = f64::from(t.ground_z[j]);
                    let d = res * ((dr * dr + dc * dc) as f64).sqrt();
                    t.class[j] == CellClass::Ground
                        && z.is_finite()
                        && z - under > config.negative_depth_m + slope_tan * d
                })
            });
            if drop {
                marked.push(i);
            }
        }
    }
    for i in marked {
        t.class[i] = CellClass::Negative;
        t.cost[i] = cost::LETHAL;
    }
}

/// Cells the tilt steps skipped: far out, successive scans land cells apart. A cell
/// without returns is ground when a ray crossed it within the lethal step of the ground
/// and ground cells bracket it within `GAP` cells on both sides along a row, a column or
/// a diagonal, the rays that crossed it landed at its ground's level, and nothing lethal
/// lies within `GAP` cells (a sampling gap, not a pit: rays over a pit land lower, on
/// its far wall, which is lethal).
fn fill_sampling_gaps(t: &mut Terrain, planes: &Planes, ground: &[bool], half: usize, config: &MappingConfig) {
    const GAP: i64 = 2;
    let (rows, cols, res) = (t.geometry.rows, t.geometry.cols, t.geometry.resolution_m);
    let max_slope = config.max_slope_deg.to_radians();
    let is_ground = |r: i64, c: i64| {
        r >= 0 && c >= 0 && (r as usize) < rows && (c as usize) < cols && ground[r as usize * cols + c as usize]
    };
    let side =
        |r: usize, c: usize, dr: i64, dc: i64| (1..=GAP).any(|k| is_ground(r as i64 + k * dr, c as i64 + k * dc));
    let mut filled = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let i = r * cols + c;
            if t.class[i] != CellClass::Unknown || !t.cleared[i] {
                continue;
            }
            let near_lethal = (-GAP..=GAP).any(|dr| {
                (-GAP..=GAP).any(|dc| {
                    let (rr, cc) = (r as i64 + dr, c as i64 + dc);
                    rr >= 0
                        && cc >= 0
                        && (rr as usize) < rows
                        && (cc as usize) < cols
                        && t.class[rr as usize * cols + cc as usize].is_lethal()
                })
            });
            if near_lethal {
                continue;
            }
            let bracketed =
                [(0, 1), (1, 0), (1, 1), (1, -1)].iter().any(|&(dr, dc)| side(r, c, dr, dc) && side(r, c, -dr, -dc));
            if !bracketed {
                continue;
            }
            // The rays that crossed it landed on ground at its level, not down in a hole.
            if let Some(fit) = planes.fit(r, c, half, rows, cols, res)
                && fit.slope <= max_slope
                && f64::from(t.cleared_floor_z[i]) >= fit.z - config.negative_depth_m
            {
                let ratio = (fit.slope / max_slope).max(fit.roughness / config.roughness_crit_m).min(1.0);
                filled.push((
                    i,
                    fit.z as f32,
                    fit.slope as f32,
                    fit.roughness as f32,
                    (1.0 + 251.0 * ratio * ratio).round() as u8,
                ));
            }
        }
    }
    for (i, z, slope, roughness, cost) in filled {
        t.class[i] = CellClass::Ground;
        t.ground_z[i] = z;
        t.slope_rad[i] = slope;
        t.roughness_m[i] = roughness;
        t.cost[i] = cost;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 9 x 9 window: ground at 0.3 m in columns 0-3, unknown beyond, with rays over the
    /// unknown cells at the heights given per column.
    fn shelf(ray_over: [f32; 5]) -> (Terrain, Vec<f32>) {
        let g = GridGeometry::new(9, 9, 0.1, (0.0, 0.0)).unwrap();
        let n = g.len();
        let mut t = Terrain {
            geometry: g,
            class: vec![CellClass::Unknown; n],
            cost: vec![cost::UNKNOWN; n],
            hits: vec![0; n],
            ground_z: vec![f32::NAN; n],
            slope_rad: vec![f32::NAN; n],
            roughness_m: vec![f32::NAN; n],
            cleared: vec![false; n],
            cleared_floor_z: vec![f32::INFINITY; n],
            assumed: vec![cost::UNKNOWN; n],
        };
        let mut ray_z = vec![f32::INFINITY; g.len()];
        for r in 0..9 {
            for c in 0..9 {
                let i = r * 9 + c;
                if c < 4 {
                    t.class[i] = CellClass::Ground;
                    t.cost[i] = 1;
                    t.ground_z[i] = 0.3;
                } else {
                    ray_z[i] = ray_over[c - 4];
                }
            }
        }
        (t, ray_z)
    }

    #[test]
    fn a_cell_passed_over_below_the_ground_beside_it_is_a_drop_off() {
        let config = MappingConfig::default();
        // Rays over the unknown cells low down (a ledge's shadow) in the first two columns
        // past the edge, at the shelf's height in the next (a sampling gap), none beyond.
        let (mut t, ray_z) = shelf([0.05, 0.0, 0.31, 0.35, f32::INFINITY]);
        mark_shadows(&mut t, &ray_z, &config);
        for r in 0..9 {
            let row: Vec<CellClass> = (4..9).map(|c| t.class[r * 9 + c]).collect();
            assert_eq!(row[..2], [CellClass::Negative; 2], "row {r}: {row:?}");
            assert!(row[2..].iter().all(|&c| c == CellClass::Unknown), "row {r}: {row:?}");
            assert_eq!(t.cost[r * 9 + 4], cost::LETHAL);
        }
        // A ray only a little below the ground (what a traversable slope allows over the
        // distance, and the negative depth) leaves the cell unknown.
        let (mut t, ray_z) = shelf([0.3 - 0.15 - 0.03, 0.3 - 0.1, 0.3, 0.3, 0.3]);
        mark_shadows(&mut t, &ray_z, &config);
        assert!(t.class.iter().all(|&c| c != CellClass::Negative), "{:?}", t.class);
    }
}
