//! Forward pinhole camera rendering shaded terrain and the rocks in their colours.
//!
//! Rocks are drawn exactly: each sphere projects through the pinhole model
//! ([`CameraModel::project`]) with a depth test per pixel. The ground is drawn column
//! by column, marching outwards along the column's centre ray and projecting each
//! ground sample exactly (the classic height-field renderer): exact for the centre
//! column, a small skew towards the edges when the camera is pitched, and the rover's
//! roll is ignored for the ground. Light comes from a fixed sun; pixels get a little
//! uniform noise from the camera's own random stream. Blinded (fault `blind_*`), a frame
//! is saturated white.

use super::stream;
use crate::config::CameraConfig;
use crate::rover::Rover;
use crate::terrain::fractal_noise;
use crate::world::World;
use rand::RngCore;
use rand_pcg::Pcg64Mcg;
use rascal_core::Image;
use rascal_core::rotation::{Mat3, mul, mul_transpose_vec, mul_vec, rot_y, rpy_to_matrix};

/// Camera optical frame (x right, y down, z forward) to body frame (x forward, y left, z up).
const OPTICAL_TO_BODY: Mat3 = [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];
/// Unit vector towards the sun: 40 degrees up, from the south-east.
const SUN: [f64; 3] = [0.541_675, -0.541_675, 0.642_788];

pub struct CameraModel {
    config: CameraConfig,
    rng: Pcg64Mcg,
    focal_px: f64,
    ground_rgb: [f64; 3],
    sky_rgb: [u8; 3],
    /// Per heightmap cell: ground brightness from the sun and a texture [0, 1].
    shade: Vec<f32>,
    /// Pixel noise, -2..=2 levels: a frame adds a stretch of it from a random start.
    noise: Vec<i8>,
}

/// Length of the noise table (more than one frame's bytes at the default size).
const NOISE_LEN: usize = 1 << 18;

impl CameraModel {
    pub fn new(config: &CameraConfig, world: &World, kind: &str, seed: u64) -> Self {
        let focal_px = config.width as f64 / 2.0 / (config.fov_deg.to_radians() / 2.0).tan();
        let (ground_rgb, sky_rgb) = match kind {
            "mars" => ([0.62, 0.36, 0.22], [214, 170, 120]),
            "moon" => ([0.52, 0.52, 0.50], [6, 6, 10]),
            _ => ([0.58, 0.52, 0.44], [170, 195, 225]),
        };
        let map = &world.terrain;
        let mut shade = Vec::with_capacity(map.z.len());
        for r in 0..map.rows {
            let y = map.origin.1 + (r as f64 + 0.5) * map.resolution_m;
            for c in 0..map.cols {
                let x = map.origin.0 + (c as f64 + 0.5) * map.resolution_m;
                let n = map.normal(x, y);
                let lit = (n[0] * SUN[0] + n[1] * SUN[1] + n[2] * SUN[2]).max(0.0);
                let texture = 0.9 + 0.1 * fractal_noise(seed ^ 0xCA, x, y, 0.8, 3);
                shade.push(((0.3 + 0.7 * lit) * texture) as f32);
            }
        }
        let mut rng = stream(seed, 5);
        let noise = (0..NOISE_LEN).map(|_| (rng.next_u32() % 5) as i8 - 2).collect();
        Self { config: config.clone(), rng, focal_px, ground_rgb, sky_rgb, shade, noise }
    }

    /// Camera centre in the world and camera-to-world rotation.
    pub fn pose(&self, rover: &Rover) -> ([f64; 3], Mat3) {
        let body = rpy_to_matrix(rover.roll, rover.pitch, rover.yaw);
        let r = mul(&mul(&body, &rot_y(self.config.pitch_deg.to_radians())), &OPTICAL_TO_BODY);
        let offset = mul_vec(&body, [self.config.mount_x_m, 0.0, self.config.mount_z_m]);
        ([rover.x + offset[0], rover.y + offset[1], rover.z + offset[2]], r)
    }

    /// Pixel coordinates (u right, v down; pixel (i, j) spans [i, i+1) x [j, j+1)) of a world
    /// point, if in front of the camera.
    pub fn project(&self, rover: &Rover, point: [f64; 3]) -> Option<(f64, f64)> {
        let (c, r) = self.pose(rover);
        let p = mul_transpose_vec(&r, [point[0] - c[0], point[1] - c[1], point[2] - c[2]]);
        (p[2] > 1e-6).then(|| {
            (
                self.config.width as f64 / 2.0 + self.focal_px * p[0] / p[2],
                self.config.height as f64 / 2.0 + self.focal_px * p[1] / p[2],
            )
        })
    }

    pub fn render(&mut self, t_s: f64, rover: &Rover, world: &World) -> Image {
        let (w, h) = (self.config.width as usize, self.config.height as usize);
        if super::fault_active(t_s, self.config.blind_from_s, self.config.blind_for_s) {
            // Blinded (sun glare on the lens): a saturated frame, nothing to see in it.
            return Image { t_s, width: w as u32, height: h as u32, rgb: vec![255; w * h * 3] };
        }
        let (centre, r) = self.pose(rover);
        let f = self.focal_px;
        let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
        let mut rgb = vec![0u8; w * h * 3];
        let mut depth = vec![f32::INFINITY; w * h];
        let map = &world.terrain;
        let to_u8 = |v: f64| (v * 255.0).clamp(0.0, 255.0) as u8;
        let near_step = 0.5 * map.resolution_m;
        for u in 0..w {
            // The column's centre ray, and its direction over the ground.
            let ray = mul_vec(&r, [(u as f64 + 0.5 - cx) / f, 0.0, 1.0]);
            let horizontal = (ray[0] * ray[0] + ray[1] * ray[1]).sqrt();
            if horizontal < 1e-9 {
                continue;
            }
            let (hx, hy) = (ray[0] / horizontal, ray[1] / horizontal);
            // A ground sample s along (hx, hy) at height z sits at s * a + (z - centre_z) * b in
            // the optical frame (rows y and z only are needed).
            let a = mul_transpose_vec(&r, [hx, hy, 0.0]);
            let b = mul_transpose_vec(&r, [0.0, 0.0, 1.0]);
            let mut top = h; // rows [top, h) are drawn
            let mut s = 0.2;
            // Farther ground can only appear above `top` if the highest ground could:
            // check now and then whether a point at the map's highest height, from here to
            // the horizon, would still project below `top`.
            let rise = map.max_z - centre[2];
            let horizon_v = if a[2] > 1e-9 { cy + f * a[1] / a[2] } else { f64::NEG_INFINITY };
            let mut steps = 0u32;
            while s < self.config.range_max_m && top > 0 {
                steps += 1;
                if steps.is_multiple_of(8) && horizon_v >= top as f64 {
                    let (py, pz) = (s * a[1] + rise * b[1], s * a[2] + rise * b[2]);
                    if pz > 1e-3 && cy + f * py / pz >= top as f64 {
                        break;
                    }
                }
                let (x, y) = (centre[0] + hx * s, centre[1] + hy * s);
                if !map.contains(x, y) {
                    break;
                }
                let dz = map.height(x, y) - centre[2];
                let (py, pz) = (s * a[1] + dz * b[1], s * a[2] + dz * b[2]);
                if pz > 1e-3 {
                    let v = (cy + f * py / pz).floor();
                    if v < top as f64 {
                        let row = v.max(0.0) as usize;
                        let col = ((x - map.origin.0) / map.resolution_m) as usize;
                        let rr = ((y - map.origin.1) / map.resolution_m) as usize;
                        let shade = self.shade[rr.min(map.rows - 1) * map.cols + col.min(map.cols - 1)] as f64;
                        // Distance haze makes far ground fade towards the sky.
                        let haze = (s / self.config.range_max_m).powi(2) * 0.5;
                        let colour: [u8; 3] = std::array::from_fn(|k| {
                            to_u8(self.ground_rgb[k] * shade * (1.0 - haze) + haze * self.sky_rgb[k] as f64 / 255.0)
                        });
                        for row_i in row..top {
                            let i = row_i * w + u;
                            rgb[3 * i..3 * i + 3].copy_from_slice(&colour);
                            depth[i] = s as f32;
                        }
                        top = row;
                    }
                }
                // About one image row per step: a row covers s^2 / f of ground (camera ~1 m
                // up), but never finer than half a terrain cell.
                s += (s * s / f).max(near_step);
            }
            for row_i in 0..top {
                let i = row_i * w + u;
                rgb[3 * i..3 * i + 3].copy_from_slice(&self.sky_rgb);
            }
        }
        self.draw_rocks(world, centre, &r, &mut rgb, &mut depth);
        // Sensor noise: +-2 levels, uniform, from the table at a random start per frame.
        let start = self.rng.next_u32() as usize;
        for (i, px) in rgb.iter_mut().enumerate() {
            let n = self.noise[(start + i) & (NOISE_LEN - 1)];
            *px = px.saturating_add_signed(n);
        }
        Image { t_s, width: w as u32, height: h as u32, rgb }
    }

    fn draw_rocks(&self, world: &World, centre: [f64; 3], r: &Mat3, rgb: &mut [u8], depth: &mut [f32]) {
        let (w, h) = (self.config.width as i64, self.config.height as i64);
        let f = self.focal_px;
        let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
        for rock in world.rocks.iter().filter(|r| r.present) {
            let rel = [rock.centre[0] - centre[0], rock.centre[1] - centre[1], rock.centre[2] - centre[2]];
            let dist = (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]).sqrt();
            if dist > self.config.range_max_m || dist < rock.radius_m {
                continue;
            }
            let p = mul_transpose_vec(r, rel);
            if p[2] < rock.radius_m {
                continue;
            }
            let (u0, v0) = (cx + f * p[0] / p[2], cy + f * p[1] / p[2]);
            let radius_px = f * rock.radius_m / p[2];
            if u0 + radius_px < 0.0 || u0 - radius_px > w as f64 || v0 + radius_px < 0.0 || v0 - radius_px > h as f64 {
                continue;
            }
            let albedo = rock.colour.rgb();
            let (lo_u, hi_u) =
                ((u0 - radius_px).floor().max(0.0) as i64, (u0 + radius_px).ceil().min(w as f64 - 1.0) as i64);
            let (lo_v, hi_v) =
                ((v0 - radius_px).floor().max(0.0) as i64, (v0 + radius_px).ceil().min(h as f64 - 1.0) as i64);
            for v in lo_v..=hi_v {
                for u in lo_u..=hi_u {
                    let (du, dv) = ((u as f64 + 0.5 - u0) / radius_px, (v as f64 + 0.5 - v0) / radius_px);
                    let rho2 = du * du + dv * dv;
                    if rho2 > 1.0 {
                        continue;
                    }
                    let nz = (1.0 - rho2).sqrt();
                    let d = (dist - rock.radius_m * nz) as f32;
                    let i = (v * w + u) as usize;
                    if d >= depth[i] {
                        continue;
                    }
                    depth[i] = d;
                    // Sphere normal in the optical frame (towards the camera is -z), then world.
                    let n = mul_vec(r, [du, dv, -nz]);
                    let lit = (n[0] * SUN[0] + n[1] * SUN[1] + n[2] * SUN[2]).max(0.0);
                    for k in 0..3 {
                        rgb[3 * i + k] = ((albedo[k] * (0.35 + 0.65 * lit)) * 255.0).clamp(0.0, 255.0) as u8;
                    }
                }
            }
        }
    }
}
