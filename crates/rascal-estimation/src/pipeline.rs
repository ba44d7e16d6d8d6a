//! The localization pipeline of Algorithm 1, over whole streams: IMU, wheel encoders
//! and GPS fixes merged in timestamp order; the attitude UKF turns IMU samples into roll,
//! pitch and yaw rate; the pose UKF takes the yaw rate, the encoder travel (rotated by
//! roll and pitch) and the GPS. The initial heading comes from the paper's calibration:
//! "the robot initially waits till it gets a good fix on its position and then drives
//! straight while accumulating GPS readings. It then computes the mean of the headings
//! from the GPS."

use crate::attitude::{AttitudeConfig, AttitudeUkf};
use crate::merge::merge;
use crate::pose::{GpsOutcome, PoseUkf, PoseUkfConfig};
use rascal_core::rotation::wrap_angle;
use rascal_core::{EnuFrame, FixStatus, GpsFix, Imu, WheelEncoders};

/// Wheel geometry the odometry assumes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    pub radius_m: f64,
    pub ticks_per_rev: u32,
}

/// Default reorder window [s] (see `merge`).
pub const REORDER_WINDOW_S: f64 = 0.5;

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
    pub(crate) fn of(pose: &PoseUkf, t_s: f64, roll: f64, pitch: f64) -> Self {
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
    /// Not fused: accuracy reported worse than `gps_max_accuracy_m`.
    pub gps_poor: u64,
    pub gps_no_fix: u64,
    /// Non-finite stamps and values the filters refused.
    pub rejected: u64,
    /// Arrived after the reorder window (see `merge`), not applied.
    pub late: u64,
    /// Time the calibration ended and the filter started [s].
    pub started_at_s: Option<f64>,
    /// What the calibration found the absolute heading reference reads less than ENU [rad].
    pub heading_offset_rad: Option<f64>,
}

impl RunReport {
    /// Copies the pose filter's GPS verdicts.
    pub(crate) fn take_counters(&mut self, pose: &PoseUkf) {
        let c = pose.counters;
        self.gps_fused = c.gps_fused;
        self.gps_heading_fused = c.gps_heading_fused;
        self.gps_gated = c.gps_gated;
        self.gps_resets = c.gps_resets;
        self.gps_poor = c.gps_poor;
    }
}

enum Event<'a> {
    Imu(&'a Imu),
    Wheels(&'a WheelEncoders),
    Gps(&'a GpsFix),
}

/// A magnetometer's absolute heading (`--fuse imu-yaw` on encoder logs): the attitude UKF
/// fuses the field, and its yaw is a heading measurement of the pose UKF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagnetometerAiding {
    /// The Earth's field at the site in ENU [uT] (strength, dip and declination, as a
    /// world magnetic model gives them).
    pub field_enu_ut: [f64; 3],
    /// Standard deviation of the attitude UKF's yaw as a heading measurement [rad].
    pub heading_sigma_rad: f64,
    /// Fuse that yaw at most this often [s]: its errors wander slowly.
    pub interval_s: f64,
}

/// Everything the pipeline is configured with.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineConfig {
    pub geometry: Wheels,
    pub attitude: AttitudeConfig,
    pub pose: PoseUkfConfig,
    pub reorder_window_s: f64,
    pub magnetometer: Option<MagnetometerAiding>,
    pub initial_heading: InitialHeading,
}

/// Where the heading starts when GPS is fused and no magnetometer is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum InitialHeading {
    /// The paper's calibration: drive straight, take the circular mean of the GPS courses.
    #[default]
    Calibrate,
    /// The alternative the paper mentions: start at the first good fix with heading 0, as
    /// uncertain as a heading can be, and let GPS course and positions pull it in.
    Zero,
}

/// Runs the pipeline over streams in arrival order (`merge` puts them in stamp order within
/// `reorder_window_s`); GPS positions become ENU in `frame`. Without GPS the frame starts at
/// (0, 0) with heading 0, or with the magnetometer's heading when one is fused; with a
/// magnetometer and GPS the filter starts at the first good fix, no calibration drive
/// needed.
pub fn localize(
    imu: &[Imu],
    wheels: &[WheelEncoders],
    gps: &[GpsFix],
    frame: &EnuFrame,
    config: &PipelineConfig,
) -> RunReport {
    let (geometry, attitude_config, pose_config) = (config.geometry, &config.attitude, &config.pose);
    let reorder_window_s = config.reorder_window_s;
    let aiding = config.magnetometer;
    let stamps: [Vec<f64>; 3] = [
        imu.iter().map(|m| m.t_s).collect(),
        wheels.iter().map(|m| m.t_s).collect(),
        gps.iter().map(|m| m.t_s).collect(),
    ];
    let merged = merge(&[&stamps[0], &stamps[1], &stamps[2]], reorder_window_s);
    let events = merged.order.iter().map(|slot| match slot.stream {
        0 => Event::Imu(&imu[slot.index]),
        1 => Event::Wheels(&wheels[slot.index]),
        _ => Event::Gps(&gps[slot.index]),
    });
    let mut report =
        RunReport { late: merged.late.len() as u64, rejected: merged.bad_stamp.len() as u64, ..RunReport::default() };
    let mut attitude: Option<AttitudeUkf> = None;
    let mut pose: Option<PoseUkf> = None;
    let mut last_imu_t: Option<f64> = None;
    let mut last_ticks: Option<(i64, i64)> = None;
    let mut courses: Vec<f64> = Vec::new();
    let metres_per_tick = std::f64::consts::TAU * geometry.radius_m / geometry.ticks_per_rev as f64;
    let (mut roll, mut pitch, mut yaw_rate, mut yaw) = (0.0, 0.0, 0.0, None);
    let mut last_heading_update: Option<f64> = None;
    if gps.is_empty() && aiding.is_none() {
        // No GPS fused: dead reckoning in an odom frame that starts at (0, 0), heading 0.
        pose = Some(PoseUkf::new(pose_config.clone(), 0.0, 0.0, 0.0));
        report.started_at_s = merged.order.first().map(|s| stamps[s.stream][s.index]);
    }
    for event in events {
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
                    if let (Some(aid), Some(mag)) = (aiding, m.mag) {
                        if a.update_mag(mag, aid.field_enu_ut).is_err() {
                            report.rejected += 1;
                        }
                        yaw = Some(a.rpy()[2]);
                    }
                    [roll, pitch, _] = a.rpy();
                    yaw_rate = a.yaw_rate();
                    if let Some(p) = pose.as_mut()
                        && p.predict_yaw_rate(yaw_rate, dt).is_err()
                    {
                        report.rejected += 1;
                    }
                    if let (Some(aid), Some(h), Some(p)) = (aiding, yaw, pose.as_mut())
                        && last_heading_update.is_none_or(|t0| m.t_s - t0 >= aid.interval_s)
                    {
                        last_heading_update = Some(m.t_s);
                        if p.update_heading(h, aid.heading_sigma_rad).is_err() {
                            report.rejected += 1;
                        }
                    }
                }
                last_imu_t = Some(m.t_s);
            }
            Event::Wheels(m) => {
                // The magnetometer's heading starts a GPS-less run once the attitude has
                // seen a second of the field.
                if pose.is_none()
                    && gps.is_empty()
                    && let (Some(h), Some(t0)) = (yaw, stamps[0].first())
                    && m.t_s - t0 >= 1.0
                {
                    pose = Some(PoseUkf::new(pose_config.clone(), 0.0, 0.0, h));
                    report.started_at_s = Some(m.t_s);
                }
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
                    None if yaw.is_some() && last_imu_t.is_some_and(|t| t - stamps[0][0] >= 1.0) => {
                        pose = Some(PoseUkf::new(pose_config.clone(), enu[0], enu[1], yaw.unwrap_or(0.0)));
                        report.started_at_s = Some(m.t_s);
                    }
                    None if config.initial_heading == InitialHeading::Zero => {
                        let unknown =
                            PoseUkfConfig { initial_heading_sigma_rad: std::f64::consts::PI, ..pose_config.clone() };
                        pose = Some(PoseUkf::new(unknown, enu[0], enu[1], 0.0));
                        report.started_at_s = Some(m.t_s);
                    }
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
        report.take_counters(p);
    }
    report
}
