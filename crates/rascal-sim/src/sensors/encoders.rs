//! Wheel encoders: cumulative counts of each wheel's true rotation, quantized to
//! `ticks_per_rev`. Odometry built from them with the nominal radius and track is wrong
//! by the true radii, the effective track and the slip (see rover.rs). A dead left
//! encoder (fault `left_dead_*`) repeats the count it had when it died.

use super::fault_active;
use crate::config::EncoderConfig;
use crate::rover::Rover;
use rascal_core::WheelEncoders;

pub struct EncoderModel {
    config: EncoderConfig,
    /// The left count while the left encoder is dead.
    left_frozen: Option<i64>,
}

impl EncoderModel {
    pub fn new(config: &EncoderConfig) -> Self {
        Self { config: config.clone(), left_frozen: None }
    }

    pub fn sample(&mut self, t_s: f64, rover: &Rover) -> WheelEncoders {
        let c = &self.config;
        let per_rad = c.ticks_per_rev as f64 / std::f64::consts::TAU;
        let count = |angle: f64| (angle * per_rad).floor() as i64;
        let mut left = count(rover.wheel_angle[0]);
        if fault_active(t_s, c.left_dead_from_s, c.left_dead_for_s) {
            left = *self.left_frozen.get_or_insert(left);
        } else {
            self.left_frozen = None;
        }
        WheelEncoders {
            t_s,
            left_ticks: left,
            right_ticks: count(rover.wheel_angle[1]),
            ticks_per_rev: c.ticks_per_rev,
        }
    }
}
