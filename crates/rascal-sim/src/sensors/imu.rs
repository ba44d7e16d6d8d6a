//! IMU: gyro and accelerometer with white noise and a bias random walk, and an
//! optional magnetometer. Noise model, per axis and sample:
//! `gyro = omega_body + b_g + n`, `n ~ N(0, gyro_noise)`, `b_g += gyro_bias_walk * sqrt(dt) * N(0, 1)`;
//! `accel = R^T (a_world - g) + b_a + n` (specific force: +9.81 up at rest);
//! `mag = R^T m_world + n`, `m_world` from the field's strength, dip and declination.
//! A bias jump (fault `gyro_bias_jump_*`) adds a step to every gyro axis's bias once.

use super::{normal, stream};
use crate::config::ImuConfig;
use crate::rover::Rover;
use rand_pcg::Pcg64Mcg;
use rascal_core::Imu;
use rascal_core::rotation::{mul_transpose_vec, rpy_to_matrix};

/// Standard gravity [m/s^2].
pub const GRAVITY: f64 = 9.806_65;

pub struct ImuModel {
    config: ImuConfig,
    rng: Pcg64Mcg,
    gyro_bias: [f64; 3],
    accel_bias: [f64; 3],
    last_t: Option<f64>,
    jumped: bool,
}

impl ImuModel {
    pub fn new(config: &ImuConfig, seed: u64) -> Self {
        let mut rng = stream(seed, 1);
        let gyro_bias = std::array::from_fn(|_| config.gyro_bias_radps * normal(&mut rng));
        let accel_bias = std::array::from_fn(|_| config.accel_bias_mps2 * normal(&mut rng));
        Self { config: config.clone(), rng, gyro_bias, accel_bias, last_t: None, jumped: false }
    }

    pub fn biases(&self) -> ([f64; 3], [f64; 3]) {
        (self.gyro_bias, self.accel_bias)
    }

    pub fn sample(&mut self, t_s: f64, rover: &Rover) -> Imu {
        let c = &self.config;
        let dt = self.last_t.map_or(0.0, |last| t_s - last);
        self.last_t = Some(t_s);
        for i in 0..3 {
            self.gyro_bias[i] += c.gyro_bias_walk * dt.sqrt() * normal(&mut self.rng);
            self.accel_bias[i] += c.accel_bias_walk * dt.sqrt() * normal(&mut self.rng);
        }
        if !self.jumped && c.gyro_bias_jump_radps != 0.0 && t_s >= c.gyro_bias_jump_at_s {
            self.jumped = true;
            self.gyro_bias.iter_mut().for_each(|b| *b += c.gyro_bias_jump_radps);
        }
        let r = rpy_to_matrix(rover.roll, rover.pitch, rover.yaw);
        let a = rover.acceleration;
        let specific = mul_transpose_vec(&r, [a[0], a[1], a[2] + GRAVITY]);
        let gyro = std::array::from_fn(|i| {
            rover.angular_rate[i] + self.gyro_bias[i] + c.gyro_noise_radps * normal(&mut self.rng)
        });
        let accel =
            std::array::from_fn(|i| specific[i] + self.accel_bias[i] + c.accel_noise_mps2 * normal(&mut self.rng));
        let mag = c.magnetometer.then(|| {
            let (dip, dec) = (c.mag_inclination_deg.to_radians(), c.mag_declination_deg.to_radians());
            let horizontal = c.mag_field_ut * dip.cos();
            let world = [horizontal * dec.sin(), horizontal * dec.cos(), -c.mag_field_ut * dip.sin()];
            let body = mul_transpose_vec(&r, world);
            std::array::from_fn(|i| body[i] + c.mag_noise_ut * normal(&mut self.rng))
        });
        Imu { t_s, gyro, accel, mag }
    }
}
