//! The localization pipeline of Algorithm 1, over whole streams: IMU, wheel encoders
//! and GPS fixes merged in timestamp order; the attitude UKF turns IMU samples into roll,
//! pitch and yaw rate; the pose UKF takes the yaw rate, the encoder travel (rotated by
//! roll and pitch) and the GPS. The initial heading comes from the paper's calibration:
//! "the robot initially waits till it gets a good fix on its position and then drives
//! straight while accumulating GPS readings. It then computes the mean of the headings
//! from the GPS."

use crate::attitude::{AttitudeConfig, AttitudeUkf};
use crate::pose::{GpsOutcome, PoseUkf, PoseUkfConfig};
use rascal_core::rotation::wrap_angle;
use rascal_core::{EnuFrame, FixStatus, GpsFix, Imu, WheelEncoders};

/// Wheel geometry the odometry assumes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    pub radius_m: f64,
    pub ticks_per_rev: u32,
}

/// Calibration fixes: courses averaged before the filter starts.
pub const CALIBRATION_FIXES: usize = 5;

/// One estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    pub t_s: f64,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub roll: f64,
    pub pitch: f64,
    /// Pose covariance, upper triangle row by row: xx, xy, xh, yy, yh, hh.
    pub cov: [f64; 6],
}

impl PoseEstimate {
    fn of(pose: &PoseUkf, t_s: f64, roll: f64, pitch: f64) -> Self {
        let [x, y, heading] = pose.state();
        let p = &pose.ukf.p;
        let cov = [p[(0, 0)], p[(0, 1)], p[(0, 2)], p[(1, 1)], p[(1, 2)], p[(2, 2)]];
        Self { t_s, x, y, heading, roll, pitch, cov }
    }
}

/// What the run saw.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunReport {
    pub estimates: Vec<PoseEstimate>,
    /// NIS of each fused GPS position update.
    pub gps_nis: Vec<f64>,
    pub gps_fused: u64,
    pub gps_heading_fused: u64,
    pub gps_gated: u64,
    pub gps_resets: u64,
    pub gps_no_fix: u64,
    pub rejected: u64,
    /// Time the calibration ended and the filter started [s].
    pub started_at_s: Option<f64>,
}

enum Event<'a> {
    Imu(&'a Imu),
    Wheels(&'a WheelEncoders),
    Gps(&'a GpsFix),
}

fn time_of(e: &Event<'_>) -> f64 {
    match e {
        Event::Imu(m) => m.t_s,
        Event::Wheels(m) => m.t_s,
        Event::Gps(m) => m.t_s,
    }
}

/// Runs the pipeline over time-sorted streams; GPS positions become ENU in `frame`.
pub fn localize(
    imu: &[Imu],
    wheels: &[WheelEncoders],
    gps: &[GpsFix],
    frame: &EnuFrame,
    geometry: Wheels,
    attitude_config: AttitudeConfig,
    pose_config: PoseUkfConfig,
) -> RunReport {
    let mut events: Vec<Event<'_>> = Vec::with_capacity(imu.len() + wheels.len() + gps.len());
    events.extend(imu.iter().map(Event::Imu));
    events.extend(wheels.iter().map(Event::Wheels));
    events.extend(gps.iter().map(Event::Gps));
    // A stable sort keeps each stream's own order for equal times.
    events.sort_by(|a, b| time_of(a).total_cmp(&time_of(b)));

    let mut report = RunReport::default();
    let mut attitude: Option<AttitudeUkf> = None;
    let mut pose: Option<PoseUkf> = None;
    let mut last_imu_t: Option<f64> = None;
    let mut last_ticks: Option<(i64, i64)> = None;
    let mut courses: Vec<f64> = Vec::new();
    let metres_per_tick = std::f64::consts::TAU * geometry.radius_m / geometry.ticks_per_rev as f64;
    let (mut roll, mut pitch, mut yaw_rate) = (0.0, 0.0, 0.0);
    if gps.is_empty() {
        // No GPS fused: dead reckoning in an odom frame that starts at (0, 0), heading 0.
        pose = Some(PoseUkf::new(pose_config.clone(), 0.0, 0.0, 0.0));
        report.started_at_s = events.first().map(time_of);
    }
    for event in &events {
        match event {
            Event::Imu(m) => {
                let a = attitude
                    .get_or_insert_with(|| AttitudeUkf::new(attitude_config.clone(), AttitudeUkf::level_from(m.accel)));
                if let Some(t0) = last_imu_t {
                    let dt = m.t_s - t0;
                    if a.predict(m.gyro, dt).is_err() {
                        report.rejected += 1;
                        continue;
                    }
                    if a.update_accel(m.accel).is_err() {
                        report.rejected += 1;
                    }
                    [roll, pitch, _] = a.rpy();
                    yaw_rate = a.yaw_rate();
                    if let Some(p) = pose.as_mut()
                        && p.predict_yaw_rate(yaw_rate, dt).is_err()
                    {
                        report.rejected += 1;
                    }
                }
                last_imu_t = Some(m.t_s);
            }
            Event::Wheels(m) => {
                if let (Some((l0, r0)), Some(p)) = (last_ticks, pose.as_mut()) {
                    let (dl, dr) =
                        ((m.left_ticks - l0) as f64 * metres_per_tick, (m.right_ticks - r0) as f64 * metres_per_tick);
                    if p.predict_encoders(dl, dr, roll, pitch).is_err() {
                        report.rejected += 1;
                    }
                }
                last_ticks = Some((m.left_ticks, m.right_ticks));
                if let Some(p) = &pose {
                    report.estimates.push(PoseEstimate::of(p, m.t_s, roll, pitch));
                }
            }
            Event::Gps(m) => {
                if m.status == FixStatus::NoFix || !m.lat_deg.is_finite() {
                    report.gps_no_fix += 1;
                    continue;
                }
                let enu =
                    frame.to_enu(rascal_core::Geodetic { lat_deg: m.lat_deg, lon_deg: m.lon_deg, alt_m: m.alt_m });
                // Course over ground, clockwise from north -> ENU heading, counter-clockwise from east.
                let heading = wrap_angle(std::f64::consts::FRAC_PI_2 - m.course_deg.to_radians());
                match pose.as_mut() {
                    None => {
                        let straight = m.ground_speed_mps >= pose_config.gps_heading_min_speed_mps
                            && yaw_rate.abs() <= pose_config.gps_heading_max_yaw_rate_radps;
                        if straight && heading.is_finite() {
                            courses.push(heading);
                        } else {
                            courses.clear();
                        }
                        if courses.len() >= CALIBRATION_FIXES {
                            // The circular mean of the courses seen driving straight.
                            let (s, c) = courses.iter().fold((0.0, 0.0), |(s, c), h| (s + h.sin(), c + h.cos()));
                            pose = Some(PoseUkf::new(pose_config.clone(), enu[0], enu[1], s.atan2(c)));
                            report.started_at_s = Some(m.t_s);
                        }
                    }
                    Some(p) => {
                        match p.update_gps(enu[0], enu[1], m.h_acc_m, Some(heading), m.ground_speed_mps, yaw_rate) {
                            Ok(GpsOutcome::Fused { nis, .. }) => report.gps_nis.push(nis),
                            Ok(_) => {}
                            Err(_) => report.rejected += 1,
                        }
                    }
                }
            }
        }
    }
    if let Some(p) = &pose {
        let c = p.counters;
        report.gps_fused = c.gps_fused;
        report.gps_heading_fused = c.gps_heading_fused;
        report.gps_gated = c.gps_gated;
        report.gps_resets = c.gps_resets;
    }
    report
}

/// Odometry twist: forward speed [m/s] and yaw rate [rad/s] at a time [s] (for example
/// nav_msgs/Odometry from a wheel controller).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Twist {
    pub t_s: f64,
    pub v_mps: f64,
    pub omega_radps: f64,
}

/// An absolute heading [rad] at a time [s] (an IMU's orientation, a magnetometer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading {
    pub t_s: f64,
    pub heading: f64,
}

/// Wheels + absolute yaw (`--fuse wheels,imu-yaw`): odometry twist drives x and y (as
/// wheel travel over the configured track) and, through its yaw rate, the heading's
/// process update (with the gyro noise); the absolute heading is a measurement with
/// standard deviation `heading_sigma_rad`. The frame starts at (0, 0) with the axes of the
/// heading reference (its first reading sets the initial heading).
pub fn localize_odometry(
    twist: &[Twist],
    headings: &[Heading],
    heading_sigma_rad: f64,
    pose_config: PoseUkfConfig,
) -> RunReport {
    let mut events: Vec<(f64, usize, usize)> = Vec::with_capacity(twist.len() + headings.len());
    events.extend(twist.iter().enumerate().map(|(i, m)| (m.t_s, 0, i)));
    events.extend(headings.iter().enumerate().map(|(i, m)| (m.t_s, 1, i)));
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut report = RunReport::default();
    let half_track = pose_config.track_m / 2.0;
    let mut pose: Option<PoseUkf> = None;
    let mut last_twist: Option<Twist> = None;
    for &(_, kind, i) in &events {
        if kind == 1 {
            let h = headings[i];
            match pose.as_mut() {
                None => {
                    pose = Some(PoseUkf::new(pose_config.clone(), 0.0, 0.0, h.heading));
                    report.started_at_s = Some(h.t_s);
                }
                Some(p) => {
                    if p.update_heading(h.heading, heading_sigma_rad).is_err() {
                        report.rejected += 1;
                    }
                }
            }
            continue;
        }
        let m = twist[i];
        if let (Some(prev), Some(p)) = (last_twist, pose.as_mut()) {
            // The speed over the interval is the earlier sample's (zero-order hold).
            let dt = m.t_s - prev.t_s;
            let (left, right) =
                ((prev.v_mps - prev.omega_radps * half_track) * dt, (prev.v_mps + prev.omega_radps * half_track) * dt);
            if dt < 0.0
                || p.predict_yaw_rate(prev.omega_radps, dt).is_err()
                || p.predict_encoders(left, right, 0.0, 0.0).is_err()
            {
                report.rejected += 1;
            }
            report.estimates.push(PoseEstimate::of(p, m.t_s, 0.0, 0.0));
        }
        last_twist = Some(m);
    }
    report
}
