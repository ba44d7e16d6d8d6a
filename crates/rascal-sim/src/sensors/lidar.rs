//! Tilting 2D LIDAR. The servo sweeps the scan plane between `tilt_min_deg` and
//! `tilt_max_deg` at `tilt_rate_dps` (a triangle wave); every scan is taken at one
//! instant and carries the tilt at that instant. Geometry: the tilt axis is the body's
//! y axis moved to (mount_x, 0, mount_z); the optical centre sits `offset_z` above it,
//! tilted with it. Ranges get Gaussian noise; no return within range is +inf.
//!
//! The servo can be told to hold a tilt (`hold_tilt`: the paper's "online obstacle
//! detection ... by fixing the LIDAR at a particular angle"): it turns there at its rate
//! and stays; released, it sweeps on from where it is, in the direction it was going.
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
    /// What the servo was told, in time order: from each time on, sweep (with the
    /// phase's time offset [s]) or turn to and hold a tilt [deg]. Kept whole so the
    /// tilt at any earlier time (where a stuck servo stopped) is known.
    servo: Vec<(f64, Servo)>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Servo {
    Sweep { offset_s: f64 },
    Hold { target_deg: f64, from_deg: f64 },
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
            servo: vec![(f64::NEG_INFINITY, Servo::Sweep { offset_s: 0.0 })],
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

    /// From `t_s` on, hold the tilt `deg` (clamped to the servo's range), turning there
    /// at the servo's rate; `None`: sweep again, on from the tilt it has. A servo that
    /// does not tilt (no span or no rate) ignores it.
    pub fn hold_tilt(&mut self, t_s: f64, deg: Option<f64>) {
        let (lo, hi) = (self.config.tilt_min_deg, self.config.tilt_max_deg);
        if hi - lo <= 0.0 || self.config.tilt_rate_dps <= 0.0 {
            return;
        }
        let t_s = t_s.max(self.servo.last().map_or(f64::NEG_INFINITY, |s| s.0));
        let (now_deg, rising) = self.servo_deg(t_s);
        let next = match (deg, self.servo.last().map(|s| s.1)) {
            (Some(d), Some(Servo::Hold { target_deg, .. })) if d.clamp(lo, hi) == target_deg => return,
            (None, Some(Servo::Sweep { .. })) => return,
            (Some(d), _) => Servo::Hold { target_deg: d.clamp(lo, hi), from_deg: now_deg },
            (None, _) => {
                // The triangle's phase that puts it at `now_deg`, going the way it went.
                let span = hi - lo;
                let phase = if rising { now_deg - lo } else { 2.0 * span - (now_deg - lo) };
                Servo::Sweep { offset_s: phase / self.config.tilt_rate_dps - t_s }
            }
        };
        self.servo.push((t_s, next));
    }

    /// Where the working servo is at `t_s` [rad].
    fn servo_at(&self, t_s: f64) -> f64 {
        let (lo, hi) = (self.config.tilt_min_deg, self.config.tilt_max_deg);
        if hi - lo <= 0.0 || self.config.tilt_rate_dps <= 0.0 {
            return lo.to_radians();
        }
        self.servo_deg(t_s).0.to_radians()
    }

    /// The servo's tilt at `t_s` [deg], and whether it is rising (a holding servo: towards
    /// its target, else as it was).
    fn servo_deg(&self, t_s: f64) -> (f64, bool) {
        let (lo, hi, rate) = (self.config.tilt_min_deg, self.config.tilt_max_deg, self.config.tilt_rate_dps);
        let span = hi - lo;
        let k = self.servo.partition_point(|s| s.0 <= t_s).max(1) - 1;
        let (since, mode) = self.servo[k];
        match mode {
            Servo::Sweep { offset_s } => {
                let phase = ((t_s + offset_s) * rate).rem_euclid(2.0 * span);
                if phase < span { (lo + phase, true) } else { (lo + 2.0 * span - phase, false) }
            }
            Servo::Hold { target_deg, from_deg } => {
                let step = rate * (t_s - since);
                let deg = from_deg + (target_deg - from_deg).clamp(-step, step);
                (deg, target_deg >= from_deg)
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn servo() -> LidarModel {
        // The default servo: -10 to 35 degrees at 30 degrees a second.
        LidarModel::new(&LidarConfig::default(), 1)
    }

    #[test]
    fn a_held_tilt_is_reached_at_the_servo_rate_and_kept() {
        let mut l = servo();
        let at = |l: &LidarModel, t: f64| l.tilt_at(t).to_degrees();
        assert!((at(&l, 0.5) - 5.0).abs() < 1e-9); // sweeping: -10 + 30 * 0.5
        l.hold_tilt(0.5, Some(20.0));
        assert!((at(&l, 0.6) - 8.0).abs() < 1e-9); // turning there at 30 deg/s
        assert!((at(&l, 1.0) - 20.0).abs() < 1e-9);
        assert!((at(&l, 9.0) - 20.0).abs() < 1e-9); // and held
        assert!((at(&l, 0.25) - -2.5).abs() < 1e-9); // the past is as it was
        l.hold_tilt(9.0, Some(99.0)); // clamped to the servo's top
        assert!((at(&l, 20.0) - 35.0).abs() < 1e-9);
    }

    #[test]
    fn released_it_sweeps_on_from_where_it_was_the_way_it_went() {
        let mut l = servo();
        l.hold_tilt(0.0, Some(20.0));
        l.hold_tilt(2.0, None);
        let at = |t: f64| l.tilt_at(t).to_degrees();
        assert!((at(2.0) - 20.0).abs() < 1e-9);
        assert!((at(2.1) - 23.0).abs() < 1e-9); // on up, at its rate
        assert!((at(2.5) - 35.0).abs() < 1e-9 && (at(3.0) - 20.0).abs() < 1e-9); // and back
        // Held on the way down, it goes on down.
        let mut l = servo();
        l.hold_tilt(2.0, Some(15.0)); // at 2 s it was at 35 - 15 = 20, going down
        l.hold_tilt(3.0, None);
        assert!((l.tilt_at(3.1).to_degrees() - 12.0).abs() < 1e-9);
    }

    #[test]
    fn a_servo_that_does_not_tilt_ignores_a_hold() {
        let config = LidarConfig { tilt_rate_dps: 0.0, ..LidarConfig::default() };
        let mut l = LidarModel::new(&config, 1);
        l.hold_tilt(0.0, Some(20.0));
        assert!((l.tilt_at(5.0).to_degrees() - -10.0).abs() < 1e-9);
    }

    #[test]
    fn a_stuck_servo_stays_where_it_was_whatever_it_is_told() {
        let config = LidarConfig { tilt_stuck_from_s: 1.0, tilt_stuck_for_s: 10.0, ..LidarConfig::default() };
        let mut l = LidarModel::new(&config, 1);
        l.hold_tilt(0.5, Some(-10.0)); // from 5 deg down to -10 at 30 deg/s: at 1 s, -10
        l.hold_tilt(2.0, Some(30.0));
        assert!((l.tilt_at(3.0).to_degrees() - -10.0).abs() < 1e-9);
    }
}
