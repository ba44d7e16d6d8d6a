//! The rover's motion model: a unicycle holding (v, omega) (exact arcs), the model the
//! simulator's rover follows once its first-order response has settled.

/// A planar pose: position [m] and heading [rad] (0 east, counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
}

/// Forward speed [m/s] and yaw rate [rad/s].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Velocity {
    pub v: f64,
    pub omega: f64,
}

/// One sampled trajectory: its command and the poses every `step_s` after the start.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    pub velocity: Velocity,
    pub poses: Vec<Pose2>,
}

impl Pose2 {
    /// The pose after holding `vel` for `dt` seconds (exact arc).
    pub fn advanced(&self, vel: Velocity, dt: f64) -> Pose2 {
        let turn = vel.omega * dt;
        let (dx, dy) = if turn.abs() < 1e-9 {
            (vel.v * dt * self.heading.cos(), vel.v * dt * self.heading.sin())
        } else {
            let r = vel.v / vel.omega;
            (
                r * ((self.heading + turn).sin() - self.heading.sin()),
                r * (self.heading.cos() - (self.heading + turn).cos()),
            )
        };
        Pose2 { x: self.x + dx, y: self.y + dy, heading: rascal_core::rotation::wrap_angle(self.heading + turn) }
    }
}

/// Simulates `vel` from `start` for `steps` steps of `dt`.
pub fn roll_out(start: Pose2, vel: Velocity, dt: f64, steps: usize, poses: &mut Vec<Pose2>) {
    poses.clear();
    let mut p = start;
    for _ in 0..steps {
        p = p.advanced(vel, dt);
        poses.push(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs_are_exact() {
        // A quarter circle of radius 2: v = 0.4, omega = 0.2 for pi/2 / 0.2 s.
        let end = Pose2::default().advanced(Velocity { v: 0.4, omega: 0.2 }, std::f64::consts::FRAC_PI_2 / 0.2);
        assert!((end.x - 2.0).abs() < 1e-12 && (end.y - 2.0).abs() < 1e-12);
        assert!((end.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
