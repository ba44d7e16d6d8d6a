//! The paper's pose UKF over `[x, y, heading]` (Algorithm 1): "The yaw rate from the IMU
//! is used for the process update for the yaw. Encoder measurements are used as the
//! process update for the X and Y position. These updates depend on the current heading
//! and pitch and roll of the robot. The X and Y positions and the Heading from the GPS
//! are used as measurement updates."
//!
//! Process noise is added after propagation (the standard additive UKF); for the
//! heading update, which is linear, that equals the paper's sigma points of
//! `const * R + GyroProcessNoise`.
//!
//! One state beyond the paper's: the gyro's yaw-rate bias, a random walk. The attitude
//! filter cannot see it (gravity says nothing about yaw), and unestimated it turns every
//! turn into a heading error that only GPS course, fused when driving straight, undoes;
//! the GPS heading makes it observable here. With `initial_gyro_bias_sigma_radps` and
//! `gyro_bias_walk` at 0 the filter is the paper's three-state one.

use crate::FilterError;
use crate::ukf::{Matrix, StateSpace, Ukf, Vector};
use nalgebra::{SMatrix, SVector};
use rascal_core::params;
use rascal_core::rotation::{mul_vec, rpy_to_matrix, wrap_angle};

/// State indices (robot_localization names them too).
pub const X: usize = 0;
pub const Y: usize = 1;
pub const HEADING: usize = 2;
/// The gyro yaw-rate bias [rad/s] (subtracted from the IMU yaw rate).
pub const GYRO_BIAS: usize = 3;
/// State size.
pub const N: usize = 4;

params! {
    /// Pose UKF noises, sigma-point parameters and GPS checks.
    pub struct PoseUkfConfig {
        /// Sigma-point spread (robot_localization's default).
        alpha: f64 = 0.001, "-", 1e-6, 1.0;
        /// Prior knowledge of the distribution (2 for Gaussian).
        beta: f64 = 2.0, "-", 0.0, 10.0;
        /// Secondary scaling.
        kappa: f64 = 0.0, "-", -3.0, 10.0;
        /// Gyro yaw-rate noise density: heading variance grows by this squared times dt.
        gyro_noise: f64 = 0.01, "rad/sqrt(s)", 0.0, 10.0;
        /// Encoder distance noise: position variance grows by this squared per metre driven
        /// (it also covers slip and the wheel radii's error).
        encoder_noise: f64 = 0.12, "m/sqrt(m)", 0.0, 10.0;
        /// Floor on the position process noise per encoder step.
        encoder_floor_m: f64 = 0.001, "m", 0.0, 1.0;
        /// Track width of the differential drive.
        track_m: f64 = 0.55, "m", 0.01, 10.0;
        /// GPS course noise at 1 m/s (it scales as 1 / speed).
        gps_heading_sigma_rad: f64 = 0.05, "rad", 0.0, 3.2;
        /// GPS heading is fused only above this ground speed.
        gps_heading_min_speed_mps: f64 = 0.3, "m/s", 0.0, 100.0;
        /// ... and only below this yaw rate.
        gps_heading_max_yaw_rate_radps: f64 = 0.1, "rad/s", 0.0, 100.0;
        /// GPS position noise over the receiver's reported accuracy. Receiver errors are
        /// correlated over tens of seconds; fusing every fix as independent overweights them
        /// (1.7 puts both NEES and NIS inside their 95% bands on the simulator, whose bias
        /// wanders over 60 s).
        gps_noise_scale: f64 = 1.7, "-", 0.01, 100.0;
        /// Chi-square gate on the GPS position innovation: a Mahalanobis distance of 5, the
        /// rejection threshold robot_localization users typically set. Tighter gates reject
        /// a real receiver's slow multipath shifts for seconds and then reset with a jump.
        gps_gate: f64 = 25.0, "-", 0.0, 1e9;
        /// Fixes reporting a worse horizontal accuracy are not fused (counted).
        gps_max_accuracy_m: f64 = 10.0, "m", 0.0, 1e6;
        /// Consecutive gated fixes after which the filter resets to GPS.
        gps_reset_after: u32 = 25, "fixes", 1, 100000;
        /// Initial position standard deviation.
        initial_position_sigma_m: f64 = 1.0, "m", 0.0, 1e6;
        /// Initial heading standard deviation.
        initial_heading_sigma_rad: f64 = 0.5, "rad", 0.0, 10.0;
        /// Initial gyro yaw-rate bias standard deviation (0: bias not estimated).
        initial_gyro_bias_sigma_radps: f64 = 0.005, "rad/s", 0.0, 1.0;
        /// Gyro bias random walk: its variance grows by this squared times dt.
        gyro_bias_walk: f64 = 0.0001, "rad/s/sqrt(s)", 0.0, 1.0;
    }
}

/// `[x, y, heading, gyro bias]` with the heading wrapped to (-pi, pi].
#[derive(Debug, Clone, Copy)]
pub struct PoseSpace;

impl StateSpace<N> for PoseSpace {
    fn add(x: &Vector<N>, dx: &Vector<N>) -> Vector<N> {
        let mut s = x + dx;
        s[HEADING] = wrap_angle(s[HEADING]);
        s
    }
    fn sub(a: &Vector<N>, b: &Vector<N>) -> Vector<N> {
        let mut d = a - b;
        d[HEADING] = wrap_angle(d[HEADING]);
        d
    }
}

/// What happened to a GPS fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GpsOutcome {
    /// Fused; the NIS of the position (and heading, when fused) innovation.
    Fused { nis: f64, with_heading: bool },
    /// Failed the gate (counted towards a reset).
    Gated { nis: f64 },
    /// Too many fixes in a row disagreed: the position was reset to the GPS.
    Reset,
    /// The receiver reported an accuracy worse than `gps_max_accuracy_m`: not fused.
    Poor,
}

/// Counts the checks' verdicts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PoseCounters {
    pub gps_fused: u64,
    pub gps_heading_fused: u64,
    pub gps_gated: u64,
    pub gps_resets: u64,
    pub gps_poor: u64,
    pub rejected_non_finite: u64,
}

/// The pose filter.
#[derive(Clone)]
pub struct PoseUkf {
    pub config: PoseUkfConfig,
    pub ukf: Ukf<PoseSpace, N>,
    pub counters: PoseCounters,
    gated_in_a_row: u32,
}

impl PoseUkf {
    pub fn new(config: PoseUkfConfig, x: f64, y: f64, heading: f64) -> Self {
        let (sp, sh, sb) =
            (config.initial_position_sigma_m, config.initial_heading_sigma_rad, config.initial_gyro_bias_sigma_radps);
        let p = Matrix::<N>::from_diagonal(&Vector::<N>::new(sp * sp, sp * sp, sh * sh, sb * sb));
        let state = Vector::<N>::new(x, y, wrap_angle(heading), 0.0);
        let ukf = Ukf::new(state, p, config.alpha, config.beta, config.kappa);
        Self { config, ukf, counters: PoseCounters::default(), gated_in_a_row: 0 }
    }

    pub fn state(&self) -> [f64; 3] {
        [self.ukf.x[X], self.ukf.x[Y], self.ukf.x[HEADING]]
    }

    /// Covariance of (x, y, heading), upper triangle row by row: xx, xy, xh, yy, yh, hh.
    pub fn covariance(&self) -> [f64; 6] {
        let p = &self.ukf.p;
        [p[(0, 0)], p[(0, 1)], p[(0, 2)], p[(1, 1)], p[(1, 2)], p[(2, 2)]]
    }

    /// The estimated gyro yaw-rate bias [rad/s].
    pub fn gyro_bias(&self) -> f64 {
        self.ukf.x[GYRO_BIAS]
    }

    fn reject<T>(&mut self, e: FilterError) -> Result<T, FilterError> {
        if matches!(e, FilterError::NonFinite { .. }) {
            self.counters.rejected_non_finite += 1;
        }
        Err(e)
    }

    /// Heading process update from the IMU yaw rate [rad/s] over `dt_s`.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`], [`FilterError::NegativeTimeStep`] (counted, state unchanged).
    pub fn predict_yaw_rate(&mut self, yaw_rate: f64, dt_s: f64) -> Result<(), FilterError> {
        if !(yaw_rate.is_finite() && dt_s.is_finite()) {
            return self.reject(FilterError::NonFinite { what: "yaw rate or dt", value: yaw_rate + dt_s });
        }
        if dt_s < 0.0 {
            return Err(FilterError::NegativeTimeStep { dt_s });
        }
        // The process is linear (heading += (rate - bias) dt), so the unscented transform is
        // exact and equals the closed form F P F' + Q. (At 100 Hz this is most of the
        // filter's steps.)
        let x = &mut self.ukf.x;
        x[HEADING] = wrap_angle(x[HEADING] + (yaw_rate - x[GYRO_BIAS]) * dt_s);
        let mut f = Matrix::<N>::identity();
        f[(HEADING, GYRO_BIAS)] = -dt_s;
        let p = f * self.ukf.p * f.transpose();
        self.ukf.p = (p + p.transpose()) * 0.5;
        self.ukf.p[(HEADING, HEADING)] += self.config.gyro_noise.powi(2) * dt_s;
        self.ukf.p[(GYRO_BIAS, GYRO_BIAS)] += self.config.gyro_bias_walk.powi(2) * dt_s;
        Ok(())
    }

    /// Position process update from wheel travel (left, right) [m] since the last one, the
    /// body rotated to the world by roll and pitch [rad] and the (sigma point's) heading.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] (counted, state unchanged).
    pub fn predict_encoders(&mut self, left_m: f64, right_m: f64, roll: f64, pitch: f64) -> Result<(), FilterError> {
        if ![left_m, right_m, roll, pitch].iter().all(|v| v.is_finite()) {
            return self
                .reject(FilterError::NonFinite { what: "encoder step", value: left_m + right_m + roll + pitch });
        }
        let distance = (left_m + right_m) / 2.0;
        let body = encoder_step(left_m, right_m, self.config.track_m);
        let var = (self.config.encoder_noise.powi(2) * distance.abs()).max(self.config.encoder_floor_m.powi(2));
        let q = Matrix::<N>::from_diagonal(&Vector::<N>::new(var, var, 0.0, 0.0));
        self.ukf.predict(
            |s| {
                let d = mul_vec(&rpy_to_matrix(roll, pitch, s[HEADING]), body);
                Vector::<N>::new(s[X] + d[0], s[Y] + d[1], s[HEADING], s[GYRO_BIAS])
            },
            &q,
        )
    }

    /// Absolute heading measurement [rad] (an IMU's own orientation, a magnetometer) with its
    /// standard deviation [rad]; returns the NIS.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] (counted, state unchanged), [`FilterError::SingularInnovation`].
    pub fn update_heading(&mut self, heading: f64, sigma_rad: f64) -> Result<f64, FilterError> {
        if !(heading.is_finite() && sigma_rad.is_finite()) || sigma_rad <= 0.0 {
            return self.reject(FilterError::NonFinite { what: "heading", value: heading + sigma_rad });
        }
        let z = SVector::<f64, 1>::new(heading);
        let r = SMatrix::<f64, 1, 1>::new(sigma_rad * sigma_rad);
        let innovation = self.ukf.update(
            &z,
            |s| SVector::<f64, 1>::new(s[HEADING]),
            &r,
            |a, b| SVector::<f64, 1>::new(wrap_angle(a[0] - b[0])),
            None,
        )?;
        Ok(innovation.nis)
    }

    /// Zero-angular-rate update: the rover stands, so its true yaw rate is zero and the
    /// yaw rate the IMU reads is the gyro's bias (plus noise of `sigma_radps`). Returns
    /// the NIS.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] (counted, state unchanged), [`FilterError::SingularInnovation`].
    pub fn update_zero_rate(&mut self, yaw_rate: f64, sigma_radps: f64) -> Result<f64, FilterError> {
        if !(yaw_rate.is_finite() && sigma_radps.is_finite()) || sigma_radps <= 0.0 {
            return self.reject(FilterError::NonFinite { what: "yaw rate", value: yaw_rate + sigma_radps });
        }
        // The measurement is linear (it reads one state), so the Kalman update is the
        // unscented one in closed form: at 100 Hz while standing, and once per particle in
        // the particle filter, the sigma points would be most of the cost.
        let p = &mut self.ukf.p;
        let s = p[(GYRO_BIAS, GYRO_BIAS)] + sigma_radps * sigma_radps;
        if s.is_nan() || s <= 0.0 {
            return Err(FilterError::SingularInnovation);
        }
        let residual = yaw_rate - self.ukf.x[GYRO_BIAS];
        let k = p.column(GYRO_BIAS) / s;
        self.ukf.x += k * residual;
        self.ukf.x[HEADING] = wrap_angle(self.ukf.x[HEADING]);
        let updated = *p - k * k.transpose() * s;
        *p = (updated + updated.transpose()) * 0.5;
        Ok(residual * residual / s)
    }

    /// The GPS course as a heading measurement: its standard deviation [rad] when speed
    /// and yaw rate allow fusing it (the course's noise shrinks as 1 / speed), else None.
    pub fn course_sigma(&self, heading: Option<f64>, speed_mps: f64, yaw_rate: f64) -> Option<f64> {
        let c = &self.config;
        let usable = heading.is_some_and(f64::is_finite)
            && speed_mps >= c.gps_heading_min_speed_mps
            && yaw_rate.abs() <= c.gps_heading_max_yaw_rate_radps;
        usable.then(|| c.gps_heading_sigma_rad / speed_mps.max(1e-3))
    }

    /// The GPS position's variance [m^2] for a fix reporting `sigma_m`.
    pub fn gps_variance(&self, sigma_m: f64) -> f64 {
        (self.config.gps_noise_scale * sigma_m).powi(2)
    }

    /// GPS measurement update: position (ENU) [m] with its standard deviation [m], and the
    /// course as an ENU heading [rad] when speed and yaw rate allow it.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] (counted); a gated fix returns `Ok(GpsOutcome::Gated)`.
    pub fn update_gps(
        &mut self,
        east: f64,
        north: f64,
        sigma_m: f64,
        heading: Option<f64>,
        speed_mps: f64,
        yaw_rate: f64,
    ) -> Result<GpsOutcome, FilterError> {
        if ![east, north, sigma_m].iter().all(|v| v.is_finite()) || sigma_m <= 0.0 {
            return self.reject(FilterError::NonFinite { what: "GPS position", value: east + north + sigma_m });
        }
        let c = &self.config;
        if sigma_m > c.gps_max_accuracy_m {
            self.counters.gps_poor += 1;
            return Ok(GpsOutcome::Poor);
        }
        let course_sigma = self.course_sigma(heading, speed_mps, yaw_rate);
        let c = &self.config;
        let pos_var = self.gps_variance(sigma_m);
        // The position gate decides; the heading rides along when allowed.
        let z2 = SVector::<f64, 2>::new(east, north);
        let r2 = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::<f64, 2>::new(pos_var, pos_var));
        let h2 = |s: &Vector<N>| SVector::<f64, 2>::new(s[X], s[Y]);
        let mut probe = self.ukf.clone();
        let outcome = probe.update(&z2, h2, &r2, |a, b| a - b, Some(c.gps_gate));
        match outcome {
            Err(FilterError::Gated { nis, .. }) => {
                self.counters.gps_gated += 1;
                self.gated_in_a_row += 1;
                if self.gated_in_a_row >= c.gps_reset_after {
                    // Filter and GPS have disagreed for too long: trust the GPS position (and
                    // forget how the old one correlated with heading and bias).
                    self.ukf.x[X] = east;
                    self.ukf.x[Y] = north;
                    for i in [X, Y] {
                        self.ukf.p.row_mut(i).fill(0.0);
                        self.ukf.p.column_mut(i).fill(0.0);
                        self.ukf.p[(i, i)] = pos_var;
                    }
                    self.gated_in_a_row = 0;
                    self.counters.gps_resets += 1;
                    return Ok(GpsOutcome::Reset);
                }
                return Ok(GpsOutcome::Gated { nis });
            }
            Err(e) => return self.reject(e),
            Ok(_) => {}
        }
        self.gated_in_a_row = 0;
        self.counters.gps_fused += 1;
        if let Some(sh) = course_sigma {
            let z = SVector::<f64, 3>::new(east, north, heading.unwrap_or(0.0));
            let r = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::<f64, 3>::new(pos_var, pos_var, sh * sh));
            let innovation = self.ukf.update(
                &z,
                |s| SVector::<f64, 3>::new(s[X], s[Y], s[HEADING]),
                &r,
                |a, b| {
                    let mut d = a - b;
                    d[HEADING] = wrap_angle(d[HEADING]);
                    d
                },
                None,
            )?;
            self.counters.gps_heading_fused += 1;
            Ok(GpsOutcome::Fused { nis: innovation.nis, with_heading: true })
        } else {
            self.ukf = probe;
            let nis = outcome.map(|i| i.nis).unwrap_or(f64::NAN);
            Ok(GpsOutcome::Fused { nis, with_heading: false })
        }
    }
}

/// The body-frame displacement of one encoder step of a differential drive: the arc's
/// chord, which leaves at half the turn.
pub fn encoder_step(left_m: f64, right_m: f64, track_m: f64) -> [f64; 3] {
    let distance = (left_m + right_m) / 2.0;
    let turn = (right_m - left_m) / track_m;
    let chord = if turn.abs() > 1e-9 { 2.0 * distance / turn * (turn / 2.0).sin() } else { distance };
    [chord * (turn / 2.0).cos(), chord * (turn / 2.0).sin(), 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A certain start: with heading uncertainty the expected position after a drive is
    /// shorter than the drive (E[cos] < 1), which the UKF rightly reproduces.
    fn certain() -> PoseUkfConfig {
        PoseUkfConfig {
            initial_heading_sigma_rad: 1e-6,
            initial_position_sigma_m: 1e-6,
            gyro_noise: 0.0,
            // The paper's three states: a bias known to be zero.
            initial_gyro_bias_sigma_radps: 0.0,
            gyro_bias_walk: 0.0,
            ..Default::default()
        }
    }

    #[test]
    fn dead_reckons_a_square_with_encoders_and_gyro() {
        let mut f = PoseUkf::new(certain(), 0.0, 0.0, 0.0);
        for side in 0..4 {
            for _ in 0..100 {
                f.predict_encoders(0.01, 0.01, 0.0, 0.0).unwrap();
            }
            for _ in 0..100 {
                f.predict_yaw_rate(std::f64::consts::FRAC_PI_2, 0.01).unwrap();
            }
            let expected_heading = wrap_angle((side + 1) as f64 * std::f64::consts::FRAC_PI_2);
            assert!((wrap_angle(f.state()[2] - expected_heading)).abs() < 1e-6);
        }
        let [x, y, _] = f.state();
        assert!(x.abs() < 1e-6 && y.abs() < 1e-6, "{x} {y}");
        // Uncertainty grew with the distance driven; the covariance stays symmetric positive definite.
        let p = f.ukf.p;
        assert!(p[(0, 0)] > 0.004 && (p - p.transpose()).norm() < 1e-12, "{p}");
        assert!(nalgebra::Cholesky::new(p).is_some());
    }

    #[test]
    fn pitch_shortens_the_ground_track() {
        let mut f = PoseUkf::new(certain(), 0.0, 0.0, 0.0);
        f.predict_encoders(1.0, 1.0, 0.0, 0.5).unwrap();
        assert!((f.state()[0] - 0.5f64.cos()).abs() < 1e-9);
    }

    #[test]
    fn gps_pulls_the_state_and_a_jump_is_gated_then_reset() {
        let config = PoseUkfConfig { gps_reset_after: 3, ..Default::default() };
        let mut f = PoseUkf::new(config, 0.0, 0.0, 0.0);
        let out = f.update_gps(0.5, -0.3, 1.0, None, 0.0, 0.0).unwrap();
        assert!(matches!(out, GpsOutcome::Fused { with_heading: false, .. }));
        assert!(f.state()[0] > 0.1 && f.state()[1] < -0.05);
        for _ in 0..2 {
            assert!(matches!(f.update_gps(60.0, 0.0, 1.0, None, 0.0, 0.0).unwrap(), GpsOutcome::Gated { .. }));
        }
        assert_eq!(f.update_gps(60.0, 0.0, 1.0, None, 0.0, 0.0).unwrap(), GpsOutcome::Reset);
        assert_eq!(f.state()[0], 60.0);
        assert_eq!(f.counters.gps_resets, 1);
        assert!(f.update_gps(f64::NAN, 0.0, 1.0, None, 0.0, 0.0).is_err());
        assert_eq!(f.counters.rejected_non_finite, 1);
    }

    #[test]
    fn gps_heading_only_when_moving_straight() {
        let mut f = PoseUkf::new(PoseUkfConfig::default(), 0.0, 0.0, 0.0);
        let slow = f.update_gps(0.0, 0.0, 1.0, Some(1.0), 0.1, 0.0).unwrap();
        assert!(matches!(slow, GpsOutcome::Fused { with_heading: false, .. }));
        let spinning = f.update_gps(0.0, 0.0, 1.0, Some(1.0), 1.0, 0.5).unwrap();
        assert!(matches!(spinning, GpsOutcome::Fused { with_heading: false, .. }));
        for _ in 0..20 {
            f.update_gps(0.0, 0.0, 1.0, Some(1.0), 1.0, 0.0).unwrap();
        }
        assert!((f.state()[2] - 1.0).abs() < 0.05, "heading {}", f.state()[2]);
    }

    #[test]
    fn a_constant_gyro_bias_is_learned_from_gps_heading() {
        // Driving straight east at 1 m/s with a gyro that reads 0.003 rad/s too much.
        let mut f = PoseUkf::new(PoseUkfConfig::default(), 0.0, 0.0, 0.0);
        for k in 1..=3000 {
            f.predict_yaw_rate(0.003, 0.01).unwrap();
            if k % 4 == 0 {
                f.predict_encoders(0.04, 0.04, 0.0, 0.0).unwrap();
            }
            if k % 20 == 0 {
                let x = k as f64 * 0.01;
                f.update_gps(x, 0.0, 1.0, Some(0.0), 1.0, 0.0).unwrap();
            }
        }
        assert!((f.gyro_bias() - 0.003).abs() < 0.0005, "bias {}", f.gyro_bias());
        assert!(f.state()[2].abs() < 0.02, "heading {}", f.state()[2]);
    }

    #[test]
    fn a_fix_reporting_poor_accuracy_is_not_fused() {
        let mut f = PoseUkf::new(PoseUkfConfig::default(), 0.0, 0.0, 0.0);
        assert_eq!(f.update_gps(5.0, 5.0, 25.0, None, 0.0, 0.0).unwrap(), GpsOutcome::Poor);
        assert_eq!(f.state(), [0.0, 0.0, 0.0]);
        assert_eq!(f.counters.gps_poor, 1);
    }
}
