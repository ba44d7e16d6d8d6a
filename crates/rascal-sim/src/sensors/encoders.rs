//! Wheel encoders: cumulative counts of each wheel's true rotation, quantized to
//! `ticks_per_rev`. Odometry built from them with the nominal radius and track is wrong
//! by the true radii, the effective track and the slip (see rover.rs).

use crate::config::EncoderConfig;
use crate::rover::Rover;
use rascal_core::WheelEncoders;

pub struct EncoderModel {
    ticks_per_rev: u32,
}

impl EncoderModel {
    pub fn new(config: &EncoderConfig) -> Self {
        Self { ticks_per_rev: config.ticks_per_rev }
    }

    pub fn sample(&self, t_s: f64, rover: &Rover) -> WheelEncoders {
        let per_rad = self.ticks_per_rev as f64 / std::f64::consts::TAU;
        let count = |angle: f64| (angle * per_rad).floor() as i64;
        WheelEncoders {
            t_s,
            left_ticks: count(rover.wheel_angle[0]),
            right_ticks: count(rover.wheel_angle[1]),
            ticks_per_rev: self.ticks_per_rev,
        }
    }
}
