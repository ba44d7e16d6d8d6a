//! The pose filter the pipeline runs: the paper's UKF (`crate::pose`) or its unscented
//! particle filter (`crate::upf`), behind one interface.

use crate::FilterError;
use crate::pose::{GpsOutcome, PoseCounters, PoseUkf, PoseUkfConfig};
use crate::upf::{Upf, UpfConfig};

/// Which pose filter, and its settings.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum FilterKind {
    /// The paper's pose UKF: one Gaussian, started by the calibration drive.
    #[default]
    Ukf,
    /// The unscented particle filter: starts at the first fix with the heading unknown.
    Upf(UpfConfig),
}

#[allow(clippy::large_enum_variant)] // one per localizer, never moved in a loop
pub enum PoseFilter {
    Ukf(PoseUkf),
    Upf(Box<Upf>),
}

impl PoseFilter {
    /// A filter at (x, y). `heading` None is unknown: the UKF takes 0 with the widest
    /// sigma a heading can have, the particle filter spreads its particles over the circle.
    pub fn new(kind: &FilterKind, pose: &PoseUkfConfig, x: f64, y: f64, heading: Option<f64>) -> Self {
        match (kind, heading) {
            (FilterKind::Ukf, Some(h)) => Self::Ukf(PoseUkf::new(pose.clone(), x, y, h)),
            (FilterKind::Ukf, None) => {
                let unknown = PoseUkfConfig { initial_heading_sigma_rad: std::f64::consts::PI, ..pose.clone() };
                Self::Ukf(PoseUkf::new(unknown, x, y, 0.0))
            }
            (FilterKind::Upf(c), h) => Self::Upf(Box::new(Upf::new(pose.clone(), c.clone(), x, y, h))),
        }
    }

    pub fn state(&self) -> [f64; 3] {
        match self {
            Self::Ukf(f) => f.state(),
            Self::Upf(f) => f.state(),
        }
    }

    /// Covariance of (x, y, heading), upper triangle row by row: xx, xy, xh, yy, yh, hh.
    pub fn covariance(&self) -> [f64; 6] {
        match self {
            Self::Ukf(f) => f.covariance(),
            Self::Upf(f) => f.covariance(),
        }
    }

    pub fn gyro_bias(&self) -> f64 {
        match self {
            Self::Ukf(f) => f.gyro_bias(),
            Self::Upf(f) => f.gyro_bias(),
        }
    }

    pub fn counters(&self) -> PoseCounters {
        match self {
            Self::Ukf(f) => f.counters,
            Self::Upf(f) => f.counters,
        }
    }

    pub fn predict_yaw_rate(&mut self, yaw_rate: f64, dt_s: f64) -> Result<(), FilterError> {
        match self {
            Self::Ukf(f) => f.predict_yaw_rate(yaw_rate, dt_s),
            Self::Upf(f) => f.predict_yaw_rate(yaw_rate, dt_s),
        }
    }

    pub fn predict_encoders(&mut self, left_m: f64, right_m: f64, roll: f64, pitch: f64) -> Result<(), FilterError> {
        match self {
            Self::Ukf(f) => f.predict_encoders(left_m, right_m, roll, pitch),
            Self::Upf(f) => f.predict_encoders(left_m, right_m, roll, pitch),
        }
    }

    pub fn update_zero_rate(&mut self, yaw_rate: f64, sigma_radps: f64) -> Result<f64, FilterError> {
        match self {
            Self::Ukf(f) => f.update_zero_rate(yaw_rate, sigma_radps),
            Self::Upf(f) => f.update_zero_rate(yaw_rate, sigma_radps),
        }
    }

    pub fn update_heading(&mut self, heading: f64, sigma_rad: f64) -> Result<f64, FilterError> {
        match self {
            Self::Ukf(f) => f.update_heading(heading, sigma_rad),
            Self::Upf(f) => f.update_heading(heading, sigma_rad),
        }
    }

    /// A GPS fix at `t_s` (see `PoseUkf::update_gps`).
    #[allow(clippy::too_many_arguments)]
    pub fn update_gps(
        &mut self,
        t_s: f64,
        east: f64,
        north: f64,
        sigma_m: f64,
        heading: Option<f64>,
        speed_mps: f64,
        yaw_rate: f64,
    ) -> Result<GpsOutcome, FilterError> {
        match self {
            Self::Ukf(f) => f.update_gps(east, north, sigma_m, heading, speed_mps, yaw_rate),
            Self::Upf(f) => f.update_gps(t_s, east, north, sigma_m, heading, speed_mps, yaw_rate),
        }
    }
}
