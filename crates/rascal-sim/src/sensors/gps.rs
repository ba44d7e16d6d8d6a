//! GNSS receiver. Horizontal error per axis = a first-order Gauss-Markov bias
//! (stationary std `bias_sigma_m`, correlation time `bias_tau_s`) + white noise
//! (`white_sigma_m`) + multipath jumps when enabled; vertical error scaled by
//! `vertical_scale`. Ground speed and course come from the true velocity plus white
//! noise (`velocity_sigma_mps`) per axis, so the course error grows as speed falls and
//! is meaningless when stopped or spinning. Dropouts report NoFix with NaN position. A
//! degraded fix (fault `degraded_*`) has white noise `degraded_sigma_m` and says so in
//! its accuracy.

use super::{fault_active, normal, stream};
use crate::config::GpsConfig;
use crate::rover::Rover;
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use rascal_core::{EnuFrame, FixStatus, GpsFix};

pub struct GpsModel {
    config: GpsConfig,
    frame: EnuFrame,
    rng: Pcg64Mcg,
    bias: [f64; 3],
    last_t: Option<f64>,
    dropout_until: f64,
    multipath_until: f64,
    multipath: [f64; 2],
}

impl GpsModel {
    pub fn new(config: &GpsConfig, frame: EnuFrame, seed: u64) -> Self {
        let mut rng = stream(seed, 3);
        let s = config.bias_sigma_m;
        let bias = [s * normal(&mut rng), s * normal(&mut rng), s * config.vertical_scale * normal(&mut rng)];
        Self {
            config: config.clone(),
            frame,
            rng,
            bias,
            last_t: None,
            dropout_until: f64::NEG_INFINITY,
            multipath_until: f64::NEG_INFINITY,
            multipath: [0.0; 2],
        }
    }

    /// Standard deviation of the horizontal error per axis, the figure receivers report [m].
    pub fn sigma_m(&self) -> f64 {
        self.config.bias_sigma_m.hypot(self.config.white_sigma_m)
    }

    pub fn sample(&mut self, t_s: f64, rover: &Rover) -> GpsFix {
        let c = self.config.clone();
        let dt = self.last_t.map_or(0.0, |last| t_s - last);
        self.last_t = Some(t_s);
        let decay = (-dt / c.bias_tau_s).exp();
        let drive = (1.0 - decay * decay).sqrt();
        for i in 0..3 {
            let sigma = if i == 2 { c.bias_sigma_m * c.vertical_scale } else { c.bias_sigma_m };
            self.bias[i] = decay * self.bias[i] + drive * sigma * normal(&mut self.rng);
        }
        // Poisson arrivals of dropouts and multipath jumps.
        if c.dropout_per_min > 0.0 && self.rng.random::<f64>() < c.dropout_per_min / 60.0 * dt {
            self.dropout_until = t_s + c.dropout_s;
        }
        if c.multipath_per_min > 0.0 && self.rng.random::<f64>() < c.multipath_per_min / 60.0 * dt {
            self.multipath_until = t_s + c.multipath_s;
            let a = self.rng.random_range(0.0..std::f64::consts::TAU);
            self.multipath = [c.multipath_m * a.cos(), c.multipath_m * a.sin()];
        }
        let degraded = fault_active(t_s, c.degraded_from_s, c.degraded_for_s);
        let white_sigma = if degraded { c.degraded_sigma_m } else { c.white_sigma_m };
        let white: [f64; 3] = [
            white_sigma * normal(&mut self.rng),
            white_sigma * normal(&mut self.rng),
            white_sigma * c.vertical_scale * normal(&mut self.rng),
        ];
        let jump = if t_s < self.multipath_until { self.multipath } else { [0.0; 2] };
        let ve = rover.velocity[0] + c.velocity_sigma_mps * normal(&mut self.rng);
        let vn = rover.velocity[1] + c.velocity_sigma_mps * normal(&mut self.rng);
        let h_acc = if degraded { c.bias_sigma_m.hypot(white_sigma) } else { self.sigma_m() };
        if t_s < self.dropout_until {
            return GpsFix {
                t_s,
                status: FixStatus::NoFix,
                lat_deg: f64::NAN,
                lon_deg: f64::NAN,
                alt_m: f64::NAN,
                h_acc_m: f64::INFINITY,
                v_acc_m: f64::INFINITY,
                ground_speed_mps: f64::NAN,
                course_deg: f64::NAN,
                num_sats: 0,
            };
        }
        let enu = [
            rover.x + self.bias[0] + white[0] + jump[0],
            rover.y + self.bias[1] + white[1] + jump[1],
            rover.z + self.bias[2] + white[2],
        ];
        let p = self.frame.to_geodetic(enu);
        GpsFix {
            t_s,
            status: FixStatus::Fix3d,
            lat_deg: p.lat_deg,
            lon_deg: p.lon_deg,
            alt_m: p.alt_m,
            h_acc_m: h_acc,
            v_acc_m: h_acc * c.vertical_scale,
            ground_speed_mps: ve.hypot(vn),
            // Clockwise from north, [0, 360).
            course_deg: ve.atan2(vn).to_degrees().rem_euclid(360.0),
            num_sats: c.satellites.min(255) as u8,
        }
    }
}
