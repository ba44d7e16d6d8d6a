//! The ground: a heightmap built procedurally from the scenario and a seed.

/// A heightmap over a square, row-major (rows along +y), heights at cell centres.
#[derive(Debug, Clone, PartialEq)]
pub struct Heightmap {
    /// World (x, y) of cell (0, 0)'s corner [m].
    pub origin: (f64, f64),
    /// Cell size [m].
    pub resolution_m: f64,
    pub rows: usize,
    pub cols: usize,
    /// Heights [m].
    pub z: Vec<f32>,
    /// Highest cell [m].
    pub max_z: f64,
    /// Steepest slope between neighbouring cells (rise over run) [-]: bounds ray steps.
    pub max_slope: f64,
    /// Per block of BLOCK x BLOCK cells: the highest height and steepest slope that
    /// bilinear interpolation can produce inside it (ray casting skips and strides by them).
    pub blocks: Vec<Block>,
    pub block_cols: usize,
    pub block_rows: usize,
}

/// Cells per side of a ray-casting block.
pub const BLOCK: usize = 8;

/// Bounds of the ground inside one block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    pub max_z: f32,
    pub max_slope: f32,
}

impl Heightmap {
    pub fn from_fn(
        origin: (f64, f64),
        resolution_m: f64,
        rows: usize,
        cols: usize,
        f: impl Fn(f64, f64) -> f64,
    ) -> Self {
        let mut z = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            let y = origin.1 + (r as f64 + 0.5) * resolution_m;
            for c in 0..cols {
                z.push(f(origin.0 + (c as f64 + 0.5) * resolution_m, y) as f32);
            }
        }
        let mut map = Self {
            origin,
            resolution_m,
            rows,
            cols,
            z,
            max_z: 0.0,
            max_slope: 0.0,
            blocks: Vec::new(),
            block_cols: 0,
            block_rows: 0,
        };
        map.update_bounds();
        map
    }

    /// Recomputes `max_z` and `max_slope` after `z` changed.
    pub fn update_bounds(&mut self) {
        self.max_z = self.z.iter().copied().fold(f32::MIN, f32::max) as f64;
        let mut steepest = 0.0f32;
        for r in 0..self.rows {
            for c in 0..self.cols {
                let h = self.z[r * self.cols + c];
                if c + 1 < self.cols {
                    steepest = steepest.max((self.z[r * self.cols + c + 1] - h).abs());
                }
                if r + 1 < self.rows {
                    steepest = steepest.max((self.z[(r + 1) * self.cols + c] - h).abs());
                }
            }
        }
        self.max_slope = steepest as f64 / self.resolution_m;
        // Blocks, each with a one-cell border: interpolation inside a block reads it.
        self.block_cols = self.cols.div_ceil(BLOCK);
        self.block_rows = self.rows.div_ceil(BLOCK);
        self.blocks = Vec::with_capacity(self.block_cols * self.block_rows);
        for br in 0..self.block_rows {
            for bc in 0..self.block_cols {
                let (r0, r1) = ((br * BLOCK).saturating_sub(1), ((br + 1) * BLOCK + 1).min(self.rows));
                let (c0, c1) = ((bc * BLOCK).saturating_sub(1), ((bc + 1) * BLOCK + 1).min(self.cols));
                let (mut max_z, mut rise) = (f32::MIN, 0.0f32);
                for r in r0..r1 {
                    for c in c0..c1 {
                        let h = self.z[r * self.cols + c];
                        max_z = max_z.max(h);
                        if c + 1 < c1 {
                            rise = rise.max((self.z[r * self.cols + c + 1] - h).abs());
                        }
                        if r + 1 < r1 {
                            rise = rise.max((self.z[(r + 1) * self.cols + c] - h).abs());
                        }
                    }
                }
                // Bilinear slope along a diagonal can reach the sum of both axes' rises.
                self.blocks.push(Block { max_z, max_slope: 2.0 * rise / self.resolution_m as f32 });
            }
        }
    }

    /// The block holding world (x, y), clamped to the map.
    #[inline]
    pub fn block_at(&self, x: f64, y: f64) -> (usize, usize) {
        let size = BLOCK as f64 * self.resolution_m;
        let bc = ((x - self.origin.0) / size).clamp(0.0, (self.block_cols - 1) as f64) as usize;
        let br = ((y - self.origin.1) / size).clamp(0.0, (self.block_rows - 1) as f64) as usize;
        (bc, br)
    }

    /// Height at world (x, y) by bilinear interpolation, clamped at the edges [m].
    #[inline(always)]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let fx = ((x - self.origin.0) / self.resolution_m - 0.5).clamp(0.0, (self.cols - 1) as f64);
        let fy = ((y - self.origin.1) / self.resolution_m - 0.5).clamp(0.0, (self.rows - 1) as f64);
        let (c0, r0) = (fx as usize, fy as usize);
        let (c1, r1) = ((c0 + 1).min(self.cols - 1), (r0 + 1).min(self.rows - 1));
        let (tx, ty) = (fx - c0 as f64, fy - r0 as f64);
        let at = |r: usize, c: usize| self.z[r * self.cols + c] as f64;
        let bottom = at(r0, c0) * (1.0 - tx) + at(r0, c1) * tx;
        let top = at(r1, c0) * (1.0 - tx) + at(r1, c1) * tx;
        bottom * (1.0 - ty) + top * ty
    }

    /// Upward unit normal at (x, y), from central differences.
    pub fn normal(&self, x: f64, y: f64) -> [f64; 3] {
        let e = self.resolution_m;
        let dzdx = (self.height(x + e, y) - self.height(x - e, y)) / (2.0 * e);
        let dzdy = (self.height(x, y + e) - self.height(x, y - e)) / (2.0 * e);
        let n = (1.0 + dzdx * dzdx + dzdy * dzdy).sqrt();
        [-dzdx / n, -dzdy / n, 1.0 / n]
    }

    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (w, h) = (self.cols as f64 * self.resolution_m, self.rows as f64 * self.resolution_m);
        x >= self.origin.0 && y >= self.origin.1 && x < self.origin.0 + w && y < self.origin.1 + h
    }
}

/// Smooth value noise in [-1, 1] with the given wavelength, deterministic in `seed`.
pub fn value_noise(seed: u64, x: f64, y: f64, wavelength: f64) -> f64 {
    let (u, v) = (x / wavelength, y / wavelength);
    let (i, j) = (u.floor(), v.floor());
    let (fu, fv) = (u - i, v - j);
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let (su, sv) = (smooth(fu), smooth(fv));
    let corner = |di: i64, dj: i64| lattice(seed, i as i64 + di, j as i64 + dj);
    let bottom = corner(0, 0) * (1.0 - su) + corner(1, 0) * su;
    let top = corner(0, 1) * (1.0 - su) + corner(1, 1) * su;
    bottom * (1.0 - sv) + top * sv
}

/// Fractal (octave) noise: wavelengths halve and amplitudes halve per octave; about [-1, 1].
pub fn fractal_noise(seed: u64, x: f64, y: f64, wavelength: f64, octaves: u32) -> f64 {
    let (mut total, mut amplitude, mut norm, mut w) = (0.0, 1.0, 0.0, wavelength);
    for o in 0..octaves {
        total += amplitude * value_noise(seed.wrapping_add(o as u64 * 7919), x, y, w);
        norm += amplitude;
        amplitude *= 0.5;
        w *= 0.5;
    }
    total / norm
}

fn lattice(seed: u64, i: i64, j: i64) -> f64 {
    let mut h = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h = splitmix(h);
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// SplitMix64: decorrelates seeds (also used to derive one seed per sensor stream).
pub fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_height_matches_a_plane_and_its_normal() {
        let map = Heightmap::from_fn((-5.0, -5.0), 0.1, 100, 100, |x, y| 0.2 * x - 0.1 * y + 1.0);
        for &(x, y) in &[(0.0, 0.0), (1.234, -2.5), (-4.0, 3.3)] {
            assert!((map.height(x, y) - (0.2 * x - 0.1 * y + 1.0)).abs() < 1e-5);
        }
        let n = map.normal(0.0, 0.0);
        let k = (1.0f64 + 0.04 + 0.01).sqrt();
        assert!((n[0] + 0.2 / k).abs() < 1e-4 && (n[1] - 0.1 / k).abs() < 1e-4 && (n[2] - 1.0 / k).abs() < 1e-4);
        assert!((map.max_slope - 0.2).abs() < 1e-4);
    }

    #[test]
    fn noise_is_deterministic_and_bounded() {
        for i in 0..1000 {
            let (x, y) = (i as f64 * 0.37, i as f64 * -0.21);
            let a = fractal_noise(7, x, y, 10.0, 4);
            assert_eq!(a, fractal_noise(7, x, y, 10.0, 4));
            assert!((-1.0..=1.0).contains(&a));
        }
        assert_ne!(value_noise(1, 3.3, 4.4, 2.0), value_noise(2, 3.3, 4.4, 2.0));
    }
}
