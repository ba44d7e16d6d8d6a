//! Tilting 2D LIDAR. The servo sweeps the scan plane between `tilt_min_deg` and
//! `tilt_max_deg` at `tilt_rate_dps` (a triangle wave); every scan is taken at one
//! instant and carries the tilt at that instant. Geometry: the tilt axis is the body's
//! y axis moved to (mount_x, 0, mount_z); the optical centre sits `offset_z` above it,
//! tilted with it. Ranges get Gaussian noise; no return within range is +inf.
//!
//! Faults, drawn from their own stream: dropouts (no scan published), spurious short
//! returns on a share of the rays, and a servo stuck at the tilt it had.

use super::raycast::cast;
use super::{FAULT_STREAM_LIDAR, fault_active, normal, stream};
use crate::config::LidarConfig;
use crate::rover::Rover;
use crate::world::World;
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use rascal_core::LaserScan;
use rascal_core::rotation::{Mat3, mul, mul_vec, rot_y, rpy_to_matrix};

pub struct LidarModel {
    config: LidarConfig,
    rng: Pcg64Mcg,
    /// (cos, sin) of each ray's angle in the scan plane.
    rays: Vec<(f64, f64)>,
    angle_min: f64,
    angle_increment: f64,
    /// Rays cast so far (for the benchmark's rays per second).
    pub rays_cast: u64,
    fault_rng: Pcg64Mcg,
    dropout_until: f64,
    last_scan_t: Option<f64>,
}

impl LidarModel {
    pub fn new(config: &LidarConfig, seed: u64) -> Self {
        let increment = config.step_deg.to_radians();
        let count = (config.fov_deg / config.step_deg).round() as usize + 1;
        let angle_min = -config.fov_deg.to_radians() / 2.0;
        let rays = (0..count).map(|i| (angle_min + i as f64 * increment).sin_cos()).map(|(s, c)| (c, s)).collect();
        Self {
            config: config.clone(),
            rng: stream(seed, 4),
            rays,
            angle_min,
            angle_increment: increment,
            rays_cast: 0,
            fault_rng: stream(seed, FAULT_STREAM_LIDAR),
            dropout_until: f64::NEG_INFINITY,
            last_scan_t: None,
        }
    }

    /// Servo tilt at time `t_s` [rad] (positive: scan plane tipped down).
    pub fn tilt_at(&self, t_s: f64) -> f64 {
        let c = &self.config;
        if fault_active(t_s, c.tilt_stuck_from_s, c.tilt_stuck_for_s) {
            return self.servo_at(c.tilt_stuck_from_s);
        }
        self.servo_at(t_s)
    }

    /// Where the working servo is at `t_s` [rad].
    fn servo_at(&self, t_s: f64) -> f64 {
        let (lo, hi) = (self.config.tilt_min_deg, self.config.tilt_max_deg);
        let span = hi - lo;
        if span <= 0.0 || self.config.tilt_rate_dps <= 0.0 {
            return lo.to_radians();
        }
        let phase = (t_s * self.config.tilt_rate_dps).rem_euclid(2.0 * span);
        (lo + if phase < span { phase } else { 2.0 * span - phase }).to_radians()
    }

    /// World position of the optical centre and the rotation from LIDAR to world.
    pub fn pose(&self, rover: &Rover, tilt: f64) -> ([f64; 3], Mat3) {
        let body = rpy_to_matrix(rover.roll, rover.pitch, rover.yaw);
        let tilted = rot_y(tilt);
        let c = &self.config;
        let centre = mul_vec(&tilted, [0.0, 0.0, c.offset_z_m]);
        let in_body = [c.mount_x_m + centre[0], centre[1], c.mount_z_m + centre[2]];
        let offset = mul_vec(&body, in_body);
        ([rover.x + offset[0], rover.y + offset[1], rover.z + offset[2]], mul(&body, &tilted))
    }

    /// Whether the scan due at `t_s` is lost to a dropout (Poisson arrivals, as the
    /// GPS's).
    pub fn dropped(&mut self, t_s: f64) -> bool {
        let c = &self.config;
        let dt = self.last_scan_t.map_or(0.0, |last| t_s - last);
        self.last_scan_t = Some(t_s);
        if c.dropout_per_min <= 0.0 {
            return false;
        }
        if self.fault_rng.random::<f64>() < c.dropout_per_min / 60.0 * dt {
            self.dropout_until = t_s + c.dropout_s;
        }
        t_s < self.dropout_until
    }

    pub fn scan(&mut self, t_s: f64, rover: &Rover, world: &World) -> LaserScan {
        let c = &self.config;
        let tilt = self.tilt_at(t_s);
        let (origin, r) = self.pose(rover, tilt);
        // The rays are cast on `threads` threads (pure: the same hits for any number),
        // then the noise is drawn in ray order from the one stream, as ever.
        let cast_all = |rays: &[(f64, f64)]| -> Vec<Option<f64>> {
            rays.iter()
                .map(|&(ca, sa)| cast(world, origin, mul_vec(&r, [ca, sa, 0.0]), c.range_max_m).map(|h| h.0))
                .collect()
        };
        let threads = (c.threads.max(1) as usize).min(self.rays.len().max(1));
        let hits: Vec<Option<f64>> = if threads == 1 {
            cast_all(&self.rays)
        } else {
            let chunk = self.rays.len().div_ceil(threads);
            std::thread::scope(|scope| {
                let parts: Vec<_> = self.rays.chunks(chunk).map(|part| scope.spawn(move || cast_all(part))).collect();
                parts.into_iter().flat_map(|h| h.join().expect("a ray caster panicked")).collect()
            })
        };
        let mut ranges = Vec::with_capacity(self.rays.len());
        for hit in hits {
            let mut range = match hit {
                Some(t) => t + c.range_noise_m * normal(&mut self.rng),
                None => f64::INFINITY,
            };
            if c.spurious_fraction > 0.0 && self.fault_rng.random::<f64>() < c.spurious_fraction {
                let far = c.spurious_max_m.max(c.range_min_m);
                range = range.min(self.fault_rng.random_range(c.range_min_m..=far));
            }
            let valid = range >= c.range_min_m && range <= c.range_max_m;
            ranges.push(if valid { range as f32 } else { f32::INFINITY });
        }
        self.rays_cast += self.rays.len() as u64;
        LaserScan {
            t_s,
            angle_min: self.angle_min,
            angle_increment: self.angle_increment,
            range_min: c.range_min_m,
            range_max: c.range_max_m,
            ranges,
            tilt_rad: tilt,
        }
    }
}
