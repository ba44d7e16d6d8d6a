//! The one robot model: the rover's footprint, clearance, limits and its response to
//! commands. The simulator moves its rover by it, and the navigator's planner margins,
//! controller, guard and mapper size themselves by it, so that a rover of another size
//! changes all of them at once (scenario keys `rover.*`).

/// The rover as every stage sees it. Built from the `rover.*` keys
/// (`rascal_sim::RoverConfig::model`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotModel {
    /// Footprint length along the body x axis, centred on the body origin [m].
    pub length_m: f64,
    /// Footprint width along y [m].
    pub width_m: f64,
    /// Tallest step or rock it drives over [m].
    pub clearance_m: f64,
    /// Reach of the collecting arm past the footprint's front edge [m] (0: no arm).
    pub arm_reach_m: f64,
    /// Forward speed limit [m/s].
    pub max_speed_mps: f64,
    /// Yaw rate limit [rad/s].
    pub max_yaw_rate_radps: f64,
    /// Forward acceleration limit [m/s^2].
    pub max_accel_mps2: f64,
    /// Yaw acceleration limit [rad/s^2].
    pub max_yaw_accel_radps2: f64,
    /// Time constant of the first-order response to commands [s].
    pub response_tau_s: f64,
}

impl Default for RobotModel {
    /// The RASCAL rover of the paper's size: 0.9 x 0.6 m.
    fn default() -> Self {
        Self {
            length_m: 0.9,
            width_m: 0.6,
            clearance_m: 0.15,
            arm_reach_m: 0.45,
            max_speed_mps: 0.5,
            max_yaw_rate_radps: 1.0,
            max_accel_mps2: 0.5,
            max_yaw_accel_radps2: 2.0,
            response_tau_s: 0.2,
        }
    }
}

impl RobotModel {
    /// Half the width: the largest circle about the centre inside the footprint [m].
    pub fn inscribed_radius_m(&self) -> f64 {
        self.width_m.min(self.length_m) / 2.0
    }

    /// Half the diagonal: the circle the corners sweep turning in place [m].
    pub fn circumscribed_radius_m(&self) -> f64 {
        self.length_m.hypot(self.width_m) / 2.0
    }

    /// How far from the centre the arm reaches [m].
    pub fn reach_from_centre_m(&self) -> f64 {
        self.length_m / 2.0 + self.arm_reach_m
    }

    /// The body speeds (v, omega) after `dt_s` of the command `(v_cmd, omega_cmd)` from
    /// `(v, omega)`: the command clamped to the limits, a first-order response with the
    /// time constant, then the acceleration limits (the simulator's rover, one physics
    /// step).
    pub fn respond(&self, v: f64, omega: f64, v_cmd: f64, omega_cmd: f64, dt_s: f64) -> (f64, f64) {
        let v_target = v_cmd.clamp(-self.max_speed_mps, self.max_speed_mps);
        let w_target = omega_cmd.clamp(-self.max_yaw_rate_radps, self.max_yaw_rate_radps);
        let k = dt_s / (self.response_tau_s + dt_s);
        let dv = ((v_target - v) * k).clamp(-self.max_accel_mps2 * dt_s, self.max_accel_mps2 * dt_s);
        let dw = ((w_target - omega) * k).clamp(-self.max_yaw_accel_radps2 * dt_s, self.max_yaw_accel_radps2 * dt_s);
        (v + dv, omega + dw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_response_settles_on_the_command_within_the_limits() {
        let m = RobotModel::default();
        let (mut v, mut w) = (0.0, 0.0);
        for _ in 0..500 {
            (v, w) = m.respond(v, w, 2.0, -5.0, 0.01);
        }
        assert!((v - m.max_speed_mps).abs() < 1e-9 && (w + m.max_yaw_rate_radps).abs() < 1e-9);
        // The first step is bounded by the acceleration limit.
        let (v1, _) = m.respond(0.0, 0.0, 0.5, 0.0, 0.1);
        assert!(v1 <= m.max_accel_mps2 * 0.1 + 1e-12);
    }

    #[test]
    fn radii_follow_the_footprint() {
        let m = RobotModel { length_m: 1.3, width_m: 1.2, ..RobotModel::default() };
        assert!((m.inscribed_radius_m() - 0.6).abs() < 1e-12);
        assert!((m.circumscribed_radius_m() - 1.3f64.hypot(1.2) / 2.0).abs() < 1e-12);
        assert!((m.reach_from_centre_m() - 1.1).abs() < 1e-12);
    }
}
