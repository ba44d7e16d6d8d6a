//! The rover: skid-steer drive commanded by (v, omega), velocity and acceleration
//! limits and a first-order response, resting on the terrain under its four wheels,
//! with slip that grows with slope and speed and vibration on rough ground.
//!
//! The wheels turn as commanded (that is what the encoders count); the body moves by
//! the wheels' true radii over the effective track, less slip.

use crate::config::{EncoderConfig, RoverConfig};
use crate::world::World;
use rand::Rng;
use rand_distr::StandardNormal;
use rascal_core::CmdVel;
use rascal_core::rotation::wrap_angle;

/// What happened to the rover in a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoverEvent {
    /// Its footprint touched a rock taller than the clearance; it stopped short (reported
    /// once per contact: pressing on, or bumping the same rock within a second, adds none).
    Collision { t_s: f64, rock_id: usize },
    /// Roll or pitch passed its limit; it will not move again.
    TipOver { t_s: f64, roll_rad: f64, pitch_rad: f64 },
}

/// The rover's true state.
#[derive(Debug, Clone, PartialEq)]
pub struct Rover {
    pub x: f64,
    pub y: f64,
    /// Body origin height (axle height above the ground) [m].
    pub z: f64,
    pub roll: f64,
    pub pitch: f64,
    /// Heading, counter-clockwise from east [rad].
    pub yaw: f64,
    /// Commanded body speeds after limits and the first-order response (what the wheels do).
    pub wheel_v: f64,
    pub wheel_omega: f64,
    /// Wheel angular speeds, left and right [rad/s], and their angles [rad].
    pub wheel_rate: [f64; 2],
    pub wheel_angle: [f64; 2],
    /// World velocity [m/s] and body angular rate [rad/s] over the last step.
    pub velocity: [f64; 3],
    pub angular_rate: [f64; 3],
    /// World acceleration over the last step [m/s^2].
    pub acceleration: [f64; 3],
    pub tipped: bool,
    /// Touching a rock now (a collision is reported when contact begins).
    pub in_contact: bool,
    /// The last rock touched and when, so that bumping the same rock again within a
    /// second is the same collision.
    last_contact: Option<(usize, f64)>,
    /// Vibration state (filtered noise on roll and pitch) [rad].
    vibration: [f64; 2],
}

impl Rover {
    pub fn new(world: &World, x: f64, y: f64, yaw: f64, config: &RoverConfig) -> Self {
        let mut rover = Self {
            x,
            y,
            z: 0.0,
            roll: 0.0,
            pitch: 0.0,
            yaw,
            wheel_v: 0.0,
            wheel_omega: 0.0,
            wheel_rate: [0.0; 2],
            wheel_angle: [0.0; 2],
            velocity: [0.0; 3],
            angular_rate: [0.0; 3],
            acceleration: [0.0; 3],
            tipped: false,
            in_contact: false,
            last_contact: None,
            vibration: [0.0; 2],
        };
        let (z, roll, pitch, _) = rover.rest(world, x, y, yaw, config);
        (rover.z, rover.roll, rover.pitch) = (z, roll, pitch);
        rover
    }

    /// Height, roll and pitch of the body resting at (x, y, yaw), and the ground's twist
    /// under the wheels (a roughness measure) [m, rad, rad, m].
    fn rest(&self, world: &World, x: f64, y: f64, yaw: f64, config: &RoverConfig) -> (f64, f64, f64, f64) {
        let (hl, hw) = (config.length_m / 2.0, config.width_m / 2.0);
        let (s, c) = yaw.sin_cos();
        let at = |fx: f64, fy: f64| world.terrain.height(x + c * fx - s * fy, y + s * fx + c * fy);
        let (fl, fr, rl, rr) = (at(hl, hw), at(hl, -hw), at(-hl, hw), at(-hl, -hw));
        // Positive pitch is nose down (front lower); positive roll raises the left side.
        let pitch = ((rl + rr) - (fl + fr)).atan2(2.0 * config.length_m);
        let roll = ((fl + rl) - (fr + rr)).atan2(2.0 * config.width_m);
        let twist = (fl - fr - rl + rr).abs();
        ((fl + fr + rl + rr) / 4.0 + config.wheel_radius_m, roll, pitch, twist)
    }

    /// Advances `dt_s` under `cmd` (already zero if stale). Returns an event if one happened.
    #[allow(clippy::too_many_arguments)]
    pub fn step<R: Rng>(
        &mut self,
        t_s: f64,
        dt_s: f64,
        cmd: CmdVel,
        world: &World,
        config: &RoverConfig,
        wheels: &EncoderConfig,
        rng: &mut R,
    ) -> Option<RoverEvent> {
        // The command's effect on the wheels: the one robot model's response (a tipped
        // rover is commanded to stand).
        let cmd = if self.tipped { CmdVel { v_mps: 0.0, omega_radps: 0.0 } } else { cmd };
        (self.wheel_v, self.wheel_omega) =
            config.model().respond(self.wheel_v, self.wheel_omega, cmd.v_mps, cmd.omega_radps, dt_s);
        let r = config.wheel_radius_m;
        let half_track = config.track_m / 2.0;
        self.wheel_rate =
            [(self.wheel_v - self.wheel_omega * half_track) / r, (self.wheel_v + self.wheel_omega * half_track) / r];
        for i in 0..2 {
            self.wheel_angle[i] += self.wheel_rate[i] * dt_s;
        }
        // Surface speeds of the true wheels over the effective (skid-steer) track.
        let left = self.wheel_rate[0] * r * wheels.left_radius_scale;
        let right = self.wheel_rate[1] * r * wheels.right_radius_scale;
        let surface_v = (left + right) / 2.0;
        let surface_w = (right - left) / (config.track_m * wheels.track_scale);
        // Slip grows with the uphill slope and with speed.
        let uphill = if surface_v >= 0.0 { -self.pitch.tan() } else { self.pitch.tan() };
        // A fault adds slip in a window (loose ground): the wheels turn, the body lags.
        let extra = if crate::sensors::fault_active(t_s, config.slip_from_s, config.slip_for_s) {
            config.slip_extra
        } else {
            0.0
        };
        let slip =
            (config.slip_per_slope * uphill.max(0.0) + config.slip_per_speed * surface_v.abs() + extra).clamp(0.0, 0.9);
        let v = surface_v * (1.0 - slip);
        let omega = surface_w * (1.0 - 0.5 * slip);

        let yaw_mid = self.yaw + 0.5 * omega * dt_s;
        let horizontal = v * self.pitch.cos() * self.roll.cos().max(0.0).sqrt();
        let (nx, ny) = (self.x + horizontal * yaw_mid.cos() * dt_s, self.y + horizontal * yaw_mid.sin() * dt_s);
        let nyaw = wrap_angle(self.yaw + omega * dt_s);
        let mut event = None;
        if let Some(rock_id) = self.touching_rock(world, nx, ny, nyaw, config) {
            // Stop short at contact: keep the pose, drop the speed.
            self.wheel_v = 0.0;
            self.wheel_omega = 0.0;
            let same = self.last_contact.is_some_and(|(id, t)| id == rock_id && t_s - t < 1.0);
            if !self.in_contact && !same {
                event = Some(RoverEvent::Collision { t_s, rock_id });
            }
            self.in_contact = true;
            self.last_contact = Some((rock_id, t_s));
            self.settle(world, self.x, self.y, self.yaw, dt_s, 0.0, config, rng);
        } else {
            self.in_contact = false;
            self.settle(world, nx, ny, nyaw, dt_s, v, config, rng);
        }
        if !self.tipped && (self.roll.abs() > config.tip_roll_rad || self.pitch.abs() > config.tip_pitch_rad) {
            self.tipped = true;
            self.wheel_v = 0.0;
            self.wheel_omega = 0.0;
            event = Some(RoverEvent::TipOver { t_s, roll_rad: self.roll, pitch_rad: self.pitch });
        }
        event
    }

    /// Puts the body at (x, y, yaw) on the ground and updates rates from the change.
    #[allow(clippy::too_many_arguments)]
    fn settle<R: Rng>(
        &mut self,
        world: &World,
        x: f64,
        y: f64,
        yaw: f64,
        dt_s: f64,
        v: f64,
        config: &RoverConfig,
        rng: &mut R,
    ) {
        let (z, roll, pitch, twist) = self.rest(world, x, y, yaw, config);
        // Vibration: filtered noise scaled by roughness under the wheels and by speed.
        let sigma = config.vibration_rad * (twist + 0.01) * v.abs();
        let a = (-dt_s / 0.05f64).exp();
        for i in 0..2 {
            let n: f64 = rng.sample(StandardNormal);
            self.vibration[i] = a * self.vibration[i] + (1.0 - a * a).sqrt() * sigma * n;
        }
        let (roll, pitch) = (roll + self.vibration[0], pitch + self.vibration[1]);
        let velocity = [(x - self.x) / dt_s, (y - self.y) / dt_s, (z - self.z) / dt_s];
        self.acceleration = std::array::from_fn(|i| (velocity[i] - self.velocity[i]) / dt_s);
        let (droll, dpitch, dyaw) =
            ((roll - self.roll) / dt_s, (pitch - self.pitch) / dt_s, wrap_angle(yaw - self.yaw) / dt_s);
        // Euler-angle rates to body rates (ZYX).
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        self.angular_rate = [droll - dyaw * sp, dpitch * cr + dyaw * sr * cp, -dpitch * sr + dyaw * cr * cp];
        self.velocity = velocity;
        (self.x, self.y, self.z, self.roll, self.pitch, self.yaw) = (x, y, z, roll, pitch, yaw);
    }

    /// A rock taller than the clearance that the footprint at (x, y, yaw) would touch.
    fn touching_rock(&self, world: &World, x: f64, y: f64, yaw: f64, config: &RoverConfig) -> Option<usize> {
        let (hl, hw) = (config.length_m / 2.0, config.width_m / 2.0);
        let reach = hl.hypot(hw) + world.max_rock_radius;
        let (s, c) = yaw.sin_cos();
        world.rocks_near(x, y, reach).find_map(|rock| {
            if rock.height_m <= config.clearance_m {
                return None;
            }
            // Distance from the rock's centre to the footprint rectangle, in the body frame.
            let (dx, dy) = (rock.centre[0] - x, rock.centre[1] - y);
            let (bx, by) = (c * dx + s * dy, -s * dx + c * dy);
            let (ox, oy) = ((bx.abs() - hl).max(0.0), (by.abs() - hw).max(0.0));
            (ox.hypot(oy) < rock.radius_m).then_some(rock.id)
        })
    }

    /// Horizontal speed over ground [m/s].
    pub fn ground_speed(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1])
    }
}
