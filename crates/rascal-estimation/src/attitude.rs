//! Attitude UKF after Kraft (2003), "A quaternion-based unscented Kalman filter for
//! orientation tracking": the orientation is a unit quaternion and the filter works on
//! its 3-dimensional tangent space (rotation vectors), so sigma points stay unit
//! quaternions; the gyro bias is estimated beside it (6-dimensional error state).
//!
//! Process: each sigma point turns by the bias-corrected gyro over dt. Means of
//! quaternions are taken as the rotation-vector mean of offsets from the first sigma
//! point (one step of Kraft's iterative mean; sigma points lie close together).
//! Measurement: the accelerometer reads gravity in the body frame, `R(q)^T (0, 0, g)`,
//! with its noise inflated while the rover accelerates (|a| far from g); optionally a
//! magnetometer reads `R(q)^T m_world`.

use crate::FilterError;
use crate::ukf::{MerweWeights, cholesky_guarded};
use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};
use rascal_core::params;

type V6 = SVector<f64, 6>;
type M6 = SMatrix<f64, 6, 6>;

params! {
    /// Attitude UKF noises.
    pub struct AttitudeConfig {
        /// Sigma-point spread.
        alpha: f64 = 0.1, "-", 1e-6, 1.0;
        /// Prior knowledge of the distribution (2 for Gaussian).
        beta: f64 = 2.0, "-", 0.0, 10.0;
        /// Secondary scaling.
        kappa: f64 = 0.0, "-", -5.0, 10.0;
        /// Gyro noise density (angle random walk; 0.03 fits the UPenn board, whose gyro
        /// scale is only known from its datasheet).
        gyro_noise: f64 = 0.03, "rad/sqrt(s)", 0.0, 10.0;
        /// Gyro bias random walk.
        gyro_bias_walk: f64 = 0.0005, "rad/s/sqrt(s)", 0.0, 1.0;
        /// Accelerometer noise as a gravity measurement.
        accel_noise_mps2: f64 = 0.3, "m/s^2", 1e-6, 100.0;
        /// Extra accelerometer noise per m/s^2 that |a| differs from g.
        accel_dynamic_gain: f64 = 1.0, "-", 0.0, 1000.0;
        /// Magnetometer noise per axis.
        mag_noise_ut: f64 = 2.0, "uT", 1e-6, 1000.0;
        /// Initial attitude standard deviation.
        initial_sigma_rad: f64 = 0.5, "rad", 1e-6, 10.0;
        /// Initial gyro bias standard deviation.
        initial_bias_sigma_radps: f64 = 0.05, "rad/s", 1e-9, 10.0;
    }
}

const GRAVITY: f64 = 9.806_65;

/// Orientation (body to world) and gyro bias with their 6 x 6 error covariance.
pub struct AttitudeUkf {
    pub config: AttitudeConfig,
    pub q: UnitQuaternion<f64>,
    pub bias: Vector3<f64>,
    pub p: M6,
    weights: MerweWeights,
    /// Last bias-corrected body rate [rad/s].
    pub rate: Vector3<f64>,
    /// A magnetometer has been fused (the z gyro bias is then observable).
    pub heading_observed: bool,
    pub cholesky_repairs: u64,
}

impl AttitudeUkf {
    /// Starts level-agnostic at `q` (for example from the first accelerometer reading).
    pub fn new(config: AttitudeConfig, q: UnitQuaternion<f64>) -> Self {
        let (a, b) = (config.initial_sigma_rad.powi(2), config.initial_bias_sigma_radps.powi(2));
        let p = M6::from_diagonal(&V6::new(a, a, a, b, b, b));
        let weights = MerweWeights::new(6, config.alpha, config.beta, config.kappa);
        Self {
            config,
            q,
            bias: Vector3::zeros(),
            p,
            weights,
            rate: Vector3::zeros(),
            heading_observed: false,
            cholesky_repairs: 0,
        }
    }

    /// The orientation that makes gravity read as `accel` (yaw 0).
    pub fn level_from(accel: [f64; 3]) -> UnitQuaternion<f64> {
        let roll = accel[1].atan2(accel[2]);
        let pitch = (-accel[0]).atan2(accel[1].hypot(accel[2]));
        UnitQuaternion::from_euler_angles(roll, pitch, 0.0)
    }

    fn sigma_points(&mut self) -> Vec<(UnitQuaternion<f64>, Vector3<f64>)> {
        let (l, repaired) = cholesky_guarded(self.p * (6.0 + self.weights.lambda));
        self.cholesky_repairs += u64::from(repaired);
        let mut points = vec![(self.q, self.bias)];
        for sign in [1.0, -1.0] {
            for k in 0..6 {
                let d = l.column(k) * sign;
                let turn = UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2]));
                points.push((self.q * turn, self.bias + Vector3::new(d[3], d[4], d[5])));
            }
        }
        points
    }

    /// Error-state mean of sigma points and their offsets from it.
    fn mean(&self, points: &[(UnitQuaternion<f64>, Vector3<f64>)]) -> (UnitQuaternion<f64>, Vector3<f64>, Vec<V6>) {
        let reference = points[0].0;
        let mut rot = Vector3::zeros();
        let mut bias = Vector3::zeros();
        for ((q, b), w) in points.iter().zip(&self.weights.mean) {
            rot += (reference.inverse() * q).scaled_axis() * *w;
            bias += b * *w;
        }
        let q_mean = reference * UnitQuaternion::from_scaled_axis(rot);
        let offsets = points
            .iter()
            .map(|(q, b)| {
                let r = (q_mean.inverse() * q).scaled_axis();
                let db = b - bias;
                V6::new(r[0], r[1], r[2], db[0], db[1], db[2])
            })
            .collect();
        (q_mean, bias, offsets)
    }

    /// Process update with a gyro reading [rad/s] over `dt_s`.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`], [`FilterError::NegativeTimeStep`] (state unchanged).
    pub fn predict(&mut self, gyro: [f64; 3], dt_s: f64) -> Result<(), FilterError> {
        if let Some(v) = gyro.iter().chain([&dt_s]).find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "gyro or dt", value: *v });
        }
        if dt_s < 0.0 {
            return Err(FilterError::NegativeTimeStep { dt_s });
        }
        let w = Vector3::from(gyro);
        let points: Vec<_> = self
            .sigma_points()
            .into_iter()
            .map(|(q, b)| (q * UnitQuaternion::from_scaled_axis((w - b) * dt_s), b))
            .collect();
        let (q, bias, offsets) = self.mean(&points);
        let (g, bw) = (self.config.gyro_noise.powi(2) * dt_s, self.config.gyro_bias_walk.powi(2) * dt_s);
        let mut p = M6::from_diagonal(&V6::new(g, g, g, bw, bw, bw));
        for (d, wc) in offsets.iter().zip(&self.weights.covariance) {
            p += d * d.transpose() * *wc;
        }
        self.q = q;
        self.bias = bias;
        self.p = (p + p.transpose()) * 0.5;
        self.rate = w - bias;
        Ok(())
    }

    /// Measurement update with a body-frame vector reading that should equal `R(q)^T reference`.
    fn update_vector(&mut self, z: Vector3<f64>, reference: Vector3<f64>, sigma: f64) -> Result<f64, FilterError> {
        let points = self.sigma_points();
        let (q_mean, b_mean, offsets) = self.mean(&points);
        let predicted: Vec<Vector3<f64>> = points.iter().map(|(q, _)| q.inverse() * reference).collect();
        let z_hat = predicted.iter().zip(&self.weights.mean).fold(Vector3::zeros(), |acc, (p, w)| acc + p * *w);
        let mut s = SMatrix::<f64, 3, 3>::identity() * sigma * sigma;
        let mut pxz = SMatrix::<f64, 6, 3>::zeros();
        for ((p, d), wc) in predicted.iter().zip(&offsets).zip(&self.weights.covariance) {
            let dz = p - z_hat;
            s += dz * dz.transpose() * *wc;
            pxz += d * dz.transpose() * *wc;
        }
        let s_inv = s.try_inverse().ok_or(FilterError::SingularInnovation)?;
        let nu = z - z_hat;
        let k = pxz * s_inv;
        let dx = k * nu;
        self.q = q_mean * UnitQuaternion::from_scaled_axis(Vector3::new(dx[0], dx[1], dx[2]));
        self.bias = b_mean + Vector3::new(dx[3], dx[4], dx[5]);
        let p = self.p - k * s * k.transpose();
        self.p = (p + p.transpose()) * 0.5;
        Ok((nu.transpose() * s_inv * nu)[(0, 0)])
    }

    /// Accelerometer update (gravity direction); returns the NIS.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`], [`FilterError::SingularInnovation`] (state unchanged).
    pub fn update_accel(&mut self, accel: [f64; 3]) -> Result<f64, FilterError> {
        if let Some(v) = accel.iter().find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "accelerometer", value: *v });
        }
        let z = Vector3::from(accel);
        let dynamic = (z.norm() - GRAVITY).abs();
        let sigma = self.config.accel_noise_mps2 + self.config.accel_dynamic_gain * dynamic;
        self.update_vector(z, Vector3::new(0.0, 0.0, GRAVITY), sigma)
    }

    /// Magnetometer update against the world field `field_world` [uT]; returns the NIS.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`], [`FilterError::SingularInnovation`] (state unchanged).
    pub fn update_mag(&mut self, mag: [f64; 3], field_world: [f64; 3]) -> Result<f64, FilterError> {
        if let Some(v) = mag.iter().chain(field_world.iter()).find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "magnetometer", value: *v });
        }
        self.heading_observed = true;
        self.update_vector(Vector3::from(mag), Vector3::from(field_world), self.config.mag_noise_ut)
    }

    /// Zero-angular-rate update: the body stands, so the gyro reads its bias (plus noise
    /// of `sigma_radps` per axis). The measurement is linear in the error state, so the
    /// Kalman update is the unscented one. Returns the NIS.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`], [`FilterError::SingularInnovation`] (state unchanged).
    pub fn update_zero_rate(&mut self, gyro: [f64; 3], sigma_radps: f64) -> Result<f64, FilterError> {
        if let Some(v) = gyro.iter().chain([&sigma_radps]).find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "gyro", value: *v });
        }
        let s = self.p.fixed_view::<3, 3>(3, 3) + SMatrix::<f64, 3, 3>::identity() * sigma_radps.powi(2);
        let s_inv = s.try_inverse().ok_or(FilterError::SingularInnovation)?;
        let k = self.p.fixed_view::<6, 3>(0, 3) * s_inv;
        let nu = Vector3::from(gyro) - self.bias;
        let dx = k * nu;
        self.q *= UnitQuaternion::from_scaled_axis(Vector3::new(dx[0], dx[1], dx[2]));
        self.bias += Vector3::new(dx[3], dx[4], dx[5]);
        let p = self.p - k * s * k.transpose();
        self.p = (p + p.transpose()) * 0.5;
        self.rate = Vector3::from(gyro) - self.bias;
        Ok((nu.transpose() * s_inv * nu)[(0, 0)])
    }

    /// Roll, pitch, yaw (ZYX) [rad].
    pub fn rpy(&self) -> [f64; 3] {
        let (r, p, y) = self.q.euler_angles();
        [r, p, y]
    }

    /// Yaw rate: the body rate's component about world z [rad/s]. Without a magnetometer
    /// only the x and y bias estimates are applied: the z bias is then unobservable from
    /// gravity and its estimate wanders with cross-correlations (0.004 rad/s in a 5 min
    /// drive), while the GPS course corrects the heading anyway.
    pub fn yaw_rate(&self) -> f64 {
        let z_bias = if self.heading_observed { 0.0 } else { self.bias[2] };
        let rate = Vector3::new(self.rate[0], self.rate[1], self.rate[2] + z_bias);
        (self.q * rate)[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_still_tilted_imu_converges_to_its_tilt_and_learns_the_gyro_bias() {
        let truth = UnitQuaternion::from_euler_angles(0.2, -0.3, 0.0);
        let gravity_body = truth.inverse() * Vector3::new(0.0, 0.0, GRAVITY);
        let bias = [0.01, -0.02, 0.005];
        let mut f = AttitudeUkf::new(AttitudeConfig::default(), UnitQuaternion::identity());
        for _ in 0..3000 {
            f.predict(bias, 0.01).unwrap();
            f.update_accel([gravity_body[0], gravity_body[1], gravity_body[2]]).unwrap();
        }
        let [r, p, _] = f.rpy();
        assert!((r - 0.2).abs() < 1e-3 && (p + 0.3).abs() < 1e-3, "{r} {p}");
        // Roll and pitch biases are observable through gravity; yaw's is not without a magnetometer.
        assert!((f.bias[0] - 0.01).abs() < 2e-3 && (f.bias[1] + 0.02).abs() < 2e-3, "{}", f.bias);
        assert!(nalgebra::Cholesky::new(f.p).is_some());
    }

    #[test]
    fn a_constant_turn_is_integrated() {
        let mut f = AttitudeUkf::new(
            AttitudeConfig { initial_bias_sigma_radps: 1e-9, ..Default::default() },
            UnitQuaternion::identity(),
        );
        for _ in 0..100 {
            f.predict([0.0, 0.0, 0.5], 0.01).unwrap();
            f.update_accel([0.0, 0.0, GRAVITY]).unwrap();
        }
        assert!((f.rpy()[2] - 0.5).abs() < 1e-3, "{:?}", f.rpy());
        assert!((f.yaw_rate() - 0.5).abs() < 1e-3);
        assert!(f.predict([f64::NAN, 0.0, 0.0], 0.01).is_err());
    }
}
