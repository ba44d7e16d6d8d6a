//! Sensor and command messages shared by the simulator, log replay and the filters.
//! Times are seconds on one clock (`t_s`); frames follow REP-103 (body x forward,
//! y left, z up; world ENU).

/// IMU sample in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imu {
    pub t_s: f64,
    /// Angular rate [rad/s].
    pub gyro: [f64; 3],
    /// Specific force (reads +9.81 on z at rest, level) [m/s^2].
    pub accel: [f64; 3],
    /// Magnetic field in the body frame [uT], when a magnetometer is fitted.
    pub mag: Option<[f64; 3]>,
}

/// Cumulative wheel encoder counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelEncoders {
    pub t_s: f64,
    pub left_ticks: i64,
    pub right_ticks: i64,
    /// Counts per wheel revolution.
    pub ticks_per_rev: u32,
}

/// GNSS fix quality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixStatus {
    NoFix,
    Fix2d,
    Fix3d,
}

/// A GNSS fix, as a u-blox NAV-PVT reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    pub t_s: f64,
    pub status: FixStatus,
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Ellipsoidal height [m].
    pub alt_m: f64,
    /// Reported 1-sigma horizontal / vertical accuracy [m].
    pub h_acc_m: f64,
    pub v_acc_m: f64,
    /// Ground speed [m/s] and course over ground, clockwise from north [deg], as NMEA and UBX give it.
    pub ground_speed_mps: f64,
    pub course_deg: f64,
    pub num_sats: u8,
}

/// One 2D LIDAR scan with the tilt of its platform at the scan's time.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScan {
    pub t_s: f64,
    /// Angle of the first ray in the scan plane, counter-clockwise from the LIDAR's x [rad].
    pub angle_min: f64,
    pub angle_increment: f64,
    pub range_min: f64,
    pub range_max: f64,
    /// Ranges [m]; +inf where nothing returned within range.
    pub ranges: Vec<f32>,
    /// Platform tilt about the LIDAR mount's y axis, positive nose down [rad].
    pub tilt_rad: f64,
}

/// An RGB image, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub t_s: f64,
    pub width: u32,
    pub height: u32,
    /// width * height * 3 bytes.
    pub rgb: Vec<u8>,
}

/// Ground truth (simulation only): 3D pose and velocity in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    pub t_s: f64,
    pub position: [f64; 3],
    /// Roll, pitch, yaw (ZYX) [rad].
    pub rpy: [f64; 3],
    /// World-frame velocity [m/s].
    pub velocity: [f64; 3],
    /// Body-frame angular rate [rad/s].
    pub angular_rate: [f64; 3],
}

/// A velocity command: forward speed [m/s] and yaw rate [rad/s].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CmdVel {
    pub v_mps: f64,
    pub omega_radps: f64,
}
