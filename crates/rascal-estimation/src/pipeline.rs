//! The localization pipeline of Algorithm 1, over whole streams: IMU, wheel encoders
//! and GPS fixes merged in timestamp order; the attitude UKF turns IMU samples into roll,
//! pitch and yaw rate; the pose UKF takes the yaw rate, the encoder travel (rotated by
//! roll and pitch) and the GPS. The initial heading comes from the paper's calibration:
//! "the robot initially waits till it gets a good fix on its position and then drives
//! straight while accumulating GPS readings. It then computes the mean of the headings
//! from the GPS."

use crate::attitude::{AttitudeConfig, AttitudeUkf};
use crate::filter::{FilterKind, PoseFilter};
use crate::merge::merge;
use crate::plausible::{self, Rejections};
use crate::pose::{GpsOutcome, PoseCounters, PoseUkfConfig, encoder_step};
use crate::standstill::Standstill;
use rascal_core::rotation::{mul_vec, rpy_to_matrix, wrap_angle};
use rascal_core::{EnuFrame, FixStatus, GpsFix, Imu, WheelEncoders};

/// Wheel geometry the odometry assumes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    pub radius_m: f64,
    pub ticks_per_rev: u32,
}

/// Default reorder window [s] (see `merge`).
pub const REORDER_WINDOW_S: f64 = 0.5;

/// Wheel speed [m/s] below which the course says nothing of the heading's direction.
const COURSE_MIN_WHEEL_SPEED_MPS: f64 = 0.05;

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
    pub(crate) fn of(pose: &PoseFilter, t_s: f64, roll: f64, pitch: f64) -> Self {
        Self::at(t_s, pose.state(), pose.covariance(), roll, pitch)
    }

    pub(crate) fn at(t_s: f64, [x, y, heading]: [f64; 3], cov: [f64; 6], roll: f64, pitch: f64) -> Self {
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
    /// Messages rejected, by reason (rascal_estimation::plausible; `filter_refused`: NaN
    /// or infinite values the filters refused; `bad_stamp`, `future_stamp`: the merge's).
    pub rejected: Rejections,
    /// Arrived after the reorder window (see `merge`), not applied.
    pub late: u64,
    /// Time the calibration ended and the filter started [s].
    pub started_at_s: Option<f64>,
    /// Fixes not fused because the rover stood (their errors repeat).
    pub gps_standing: u64,
    /// Spans the rover stood still (zero-rate updates applied), (from, to) [s].
    pub standing_spans: Vec<(f64, f64)>,
    /// What the calibration found the absolute heading reference reads less than ENU [rad].
    pub heading_offset_rad: Option<f64>,
}

impl RunReport {
    /// Copies the pose filter's GPS verdicts.
    pub(crate) fn take_counters(&mut self, c: PoseCounters) {
        self.gps_fused = c.gps_fused;
        self.gps_heading_fused = c.gps_heading_fused;
        self.gps_gated = c.gps_gated;
        self.gps_resets = c.gps_resets;
        self.gps_poor = c.gps_poor;
    }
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
    /// Zero-rate updates while the rover stands (crate::standstill).
    pub zero_rate_updates: bool,
    /// The pose filter: the paper's UKF, or its particle filter (which needs no
    /// calibration drive: it starts at the first good fix, the heading unknown).
    pub filter: FilterKind,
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

/// The pipeline one message at a time, for a running robot; `localize` feeds it whole
/// logs. Messages must come in stamp order (`merge` puts a log in order).
pub struct Localizer {
    config: PipelineConfig,
    frame: EnuFrame,
    /// GPS will come: the pose waits for its calibration (or first fix, with a
    /// magnetometer); without it the odom frame starts at once.
    with_gps: bool,
    attitude: Option<AttitudeUkf>,
    pose: Option<PoseFilter>,
    last_imu_t: Option<f64>,
    first_imu_t: Option<f64>,
    last_ticks: Option<(i64, i64)>,
    /// The last count rejected as a jump (two that follow each other are a reset).
    rejected_ticks: Option<(f64, i64, i64)>,
    courses: Vec<f64>,
    roll: f64,
    pitch: f64,
    yaw_rate: f64,
    yaw: Option<f64>,
    last_heading_update: Option<f64>,
    metres_per_tick: f64,
    /// Forward speed over the last encoder interval [m/s] and that message's time.
    wheel_speed: f64,
    last_wheel_t: Option<f64>,
    /// Dead reckoning in a continuous odometry frame (ROS's odom) [x, y, heading]: the
    /// same yaw rate, less the pose filter's gyro bias, and the same encoder steps, but
    /// never a GPS or heading correction, so it never jumps. A map placed with poses
    /// anchored to it stays put relative to the rover between anchorings; the filter's
    /// pose moves by tens of centimetres with the GPS.
    odometry: [f64; 3],
    /// The rover's slip model for the odometry: slip = per_slope tan(uphill) + per_speed |v|
    /// of the wheels' travel, as calibrated (zero: none).
    odometry_slip: (f64, f64),
    /// Counters and NIS so far (estimates are not kept here).
    pub report: RunReport,
    /// Whether the rover stands (crate::standstill): the heading then holds and the
    /// gyro's reading is its bias.
    standstill: Standstill,
}

impl Localizer {
    pub fn new(frame: EnuFrame, config: PipelineConfig, with_gps: bool) -> Self {
        let metres_per_tick = std::f64::consts::TAU * config.geometry.radius_m / config.geometry.ticks_per_rev as f64;
        Self {
            config,
            frame,
            with_gps,
            attitude: None,
            pose: None,
            last_imu_t: None,
            first_imu_t: None,
            last_ticks: None,
            rejected_ticks: None,
            courses: Vec::new(),
            roll: 0.0,
            pitch: 0.0,
            yaw_rate: 0.0,
            yaw: None,
            last_heading_update: None,
            metres_per_tick,
            wheel_speed: 0.0,
            last_wheel_t: None,
            odometry: [0.0; 3],
            odometry_slip: (0.0, 0.0),
            report: RunReport::default(),
            standstill: Standstill::default(),
        }
    }

    /// The current estimate, once the filter has started.
    pub fn estimate(&self, t_s: f64) -> Option<PoseEstimate> {
        self.pose.as_ref().map(|p| PoseEstimate::of(p, t_s, self.roll, self.pitch))
    }

    /// The odometry takes off the wheels' slip: `per_slope` tan(uphill pitch) +
    /// `per_speed` |speed| of their travel (a rover's calibration of itself; a simulated
    /// rover's own slip model). Uphill on a crater wall the wheels slip 15-20%: 0.3 m of
    /// odometry drift between two scans 2 m apart.
    pub fn set_odometry_slip(&mut self, per_slope: f64, per_speed: f64) {
        self.odometry_slip = (per_slope, per_speed);
    }

    /// The odometry frame's pose [x, y, heading] (starts at zero with the first message).
    pub fn odometry(&self) -> [f64; 3] {
        self.odometry
    }

    /// Counts a message rejected before it reached the localizer (a stamp check).
    pub fn count_rejected(&mut self, reason: &'static str) {
        self.report.rejected.add(reason);
    }

    /// Messages rejected so far, by reason.
    pub fn rejected(&self) -> &Rejections {
        &self.report.rejected
    }

    /// The pose filter has started (calibration done).
    pub fn started(&self) -> bool {
        self.pose.is_some()
    }

    fn start_if_unaided(&mut self, t_s: f64) {
        if self.pose.is_none() && !self.with_gps && self.config.magnetometer.is_none() {
            // No GPS fused: dead reckoning in an odom frame that starts at (0, 0), heading 0.
            self.pose = Some(PoseFilter::new(&self.config.filter, &self.config.pose, 0.0, 0.0, Some(0.0)));
            self.report.started_at_s = Some(t_s);
        }
    }

    pub fn imu(&mut self, m: &Imu) {
        if let Err(reason) = plausible::imu(m) {
            self.report.rejected.add(reason);
            return;
        }
        self.start_if_unaided(m.t_s);
        let report = &mut self.report;
        let a = self
            .attitude
            .get_or_insert_with(|| AttitudeUkf::new(self.config.attitude.clone(), AttitudeUkf::level_from(m.accel)));
        self.first_imu_t.get_or_insert(m.t_s);
        // (Off, the detector is not run at all: the IMU's rate is the hot path.)
        let (standing, noise) = if self.config.zero_rate_updates {
            let still = &mut self.standstill;
            still.gyro(m.t_s, m.gyro, a.bias.into());
            (still.standing(), still.noise_radps())
        } else {
            (false, None)
        };
        if let Some(t0) = self.last_imu_t {
            let dt = m.t_s - t0;
            if a.predict(m.gyro, dt).is_err() {
                report.rejected.add("filter_refused");
                return;
            }
            if a.update_accel(m.accel).is_err() {
                report.rejected.add("filter_refused");
            }
            if let Some(sigma) = noise
                && a.update_zero_rate(m.gyro, sigma).is_err()
            {
                report.rejected.add("filter_refused");
            }
            if let (Some(aid), Some(mag)) = (self.config.magnetometer, m.mag) {
                if a.update_mag(mag, aid.field_enu_ut).is_err() {
                    report.rejected.add("filter_refused");
                }
                self.yaw = Some(a.rpy()[2]);
            }
            [self.roll, self.pitch, _] = a.rpy();
            self.yaw_rate = a.yaw_rate();
            let bias = self.pose.as_ref().map_or(0.0, PoseFilter::gyro_bias);
            if !standing {
                self.odometry[2] = wrap_angle(self.odometry[2] + (self.yaw_rate - bias) * dt);
            }
            if let Some(p) = self.pose.as_mut() {
                // Standing, the heading holds (its rate is its bias) and the reading is
                // the bias, measured.
                let rate = if standing { bias } else { self.yaw_rate };
                if p.predict_yaw_rate(rate, dt).is_err() {
                    report.rejected.add("filter_refused");
                }
                if let Some(sigma) = noise
                    && p.update_zero_rate(self.yaw_rate, sigma).is_err()
                {
                    report.rejected.add("filter_refused");
                }
            }
            if let (Some(aid), Some(h), Some(p)) = (self.config.magnetometer, self.yaw, self.pose.as_mut())
                && self.last_heading_update.is_none_or(|t0| m.t_s - t0 >= aid.interval_s)
            {
                self.last_heading_update = Some(m.t_s);
                if p.update_heading(h, aid.heading_sigma_rad).is_err() {
                    report.rejected.add("filter_refused");
                }
            }
        }
        self.last_imu_t = Some(m.t_s);
    }

    /// Encoder ticks; returns the estimate at their time once started.
    pub fn wheels(&mut self, m: &WheelEncoders) -> Option<PoseEstimate> {
        let last = self.last_wheel_t.zip(self.last_ticks).map(|(t, (l, r))| (t, l, r));
        if let Err(reason) = plausible::wheels(last, m, self.metres_per_tick) {
            self.report.rejected.add(reason);
            // Two in a row that follow each other: the counter was reset (a driver
            // restart), not corrupt. Counting goes on from the new value, no motion taken.
            let this = (m.t_s, m.left_ticks, m.right_ticks);
            let rejected = self.rejected_ticks.replace(this);
            if rejected.is_some_and(|r| plausible::wheels(Some(r), m, self.metres_per_tick).is_ok()) {
                self.report.rejected.add("encoder_reset");
                self.last_wheel_t = Some(m.t_s);
                self.last_ticks = Some((m.left_ticks, m.right_ticks));
                self.rejected_ticks = None;
            }
            return None;
        }
        self.rejected_ticks = None;
        self.start_if_unaided(m.t_s);
        // The magnetometer's heading starts a GPS-less run once the attitude has seen a
        // second of the field.
        if self.pose.is_none()
            && !self.with_gps
            && let (Some(h), Some(t0)) = (self.yaw, self.first_imu_t)
            && m.t_s - t0 >= 1.0
        {
            self.pose = Some(PoseFilter::new(&self.config.filter, &self.config.pose, 0.0, 0.0, Some(h)));
            self.report.started_at_s = Some(m.t_s);
        }
        if let Some((l0, r0)) = self.last_ticks {
            if self.config.zero_rate_updates {
                self.standstill.wheels(m.t_s, m.left_ticks != l0 || m.right_ticks != r0);
            }
            let k = self.metres_per_tick;
            let (dl, dr) = ((m.left_ticks - l0) as f64 * k, (m.right_ticks - r0) as f64 * k);
            if let Some(t0) = self.last_wheel_t
                && m.t_s > t0
            {
                self.wheel_speed = (dl + dr) / 2.0 / (m.t_s - t0);
            }
            let mut body = encoder_step(dl, dr, self.config.pose.track_m);
            let (per_slope, per_speed) = self.odometry_slip;
            if per_slope != 0.0 || per_speed != 0.0 {
                // Positive pitch is nose down: uphill is nose up driving forward.
                let uphill = if dl + dr >= 0.0 { -self.pitch.tan() } else { self.pitch.tan() };
                let slip = (per_slope * uphill.max(0.0) + per_speed * self.wheel_speed.abs()).clamp(0.0, 0.9);
                body = body.map(|b| b * (1.0 - slip));
            }
            let d = mul_vec(&rpy_to_matrix(self.roll, self.pitch, self.odometry[2]), body);
            self.odometry[0] += d[0];
            self.odometry[1] += d[1];
            if let Some(p) = self.pose.as_mut()
                && p.predict_encoders(dl, dr, self.roll, self.pitch).is_err()
            {
                self.report.rejected.add("filter_refused");
            }
        }
        self.last_wheel_t = Some(m.t_s);
        self.last_ticks = Some((m.left_ticks, m.right_ticks));
        self.estimate(m.t_s)
    }

    pub fn gps(&mut self, m: &GpsFix) {
        if let Err(reason) = plausible::gps(m) {
            self.report.rejected.add(reason);
            return;
        }
        if m.status == FixStatus::NoFix || !(m.lat_deg.is_finite() && m.lon_deg.is_finite()) {
            self.report.gps_no_fix += 1;
            return;
        }
        let pose_config = &self.config.pose;
        // A fix without a height (2-D, or its field lost) still places the rover: at the
        // datum's height, which moves east and north by millimetres over a site.
        let alt_m = if m.alt_m.is_finite() { m.alt_m } else { self.frame.datum.alt_m };
        let enu = self.frame.to_enu(rascal_core::Geodetic { lat_deg: m.lat_deg, lon_deg: m.lon_deg, alt_m });
        // Course over ground, clockwise from north -> ENU heading, counter-clockwise from east.
        let course = wrap_angle(std::f64::consts::FRAC_PI_2 - m.course_deg.to_radians());
        // The course is the direction of travel: the heading when the wheels turn forward,
        // opposite it backing up (a BackUp fused as it is turns the heading round), and
        // nothing while they are still. Without encoders it is taken as the heading.
        let heading = match self.last_wheel_t {
            None => course,
            Some(_) if self.wheel_speed >= COURSE_MIN_WHEEL_SPEED_MPS => course,
            Some(_) if self.wheel_speed <= -COURSE_MIN_WHEEL_SPEED_MPS => wrap_angle(course + std::f64::consts::PI),
            Some(_) => f64::NAN,
        };
        match self.pose.as_mut() {
            None if self.yaw.is_some()
                && self.last_imu_t.zip(self.first_imu_t).is_some_and(|(t, t0)| t - t0 >= 1.0) =>
            {
                let yaw = self.yaw.unwrap_or(0.0);
                self.pose = Some(PoseFilter::new(&self.config.filter, pose_config, enu[0], enu[1], Some(yaw)));
                self.report.started_at_s = Some(m.t_s);
            }
            None if self.config.initial_heading == InitialHeading::Zero
                || matches!(self.config.filter, FilterKind::Upf(_)) =>
            {
                self.pose = Some(PoseFilter::new(&self.config.filter, pose_config, enu[0], enu[1], None));
                self.report.started_at_s = Some(m.t_s);
            }
            None => {
                // The calibration drive is forward (a reversed course would average in as
                // the heading's opposite).
                let straight = m.ground_speed_mps >= pose_config.gps_heading_min_speed_mps
                    && self.yaw_rate.abs() <= pose_config.gps_heading_max_yaw_rate_radps
                    && (self.last_wheel_t.is_none() || self.wheel_speed > 0.0);
                if straight && heading.is_finite() {
                    self.courses.push(heading);
                } else {
                    self.courses.clear();
                }
                if self.courses.len() >= CALIBRATION_FIXES {
                    // The circular mean of the courses seen driving straight.
                    let (s, c) = self.courses.iter().fold((0.0, 0.0), |(s, c), h| (s + h.sin(), c + h.cos()));
                    let heading = Some(s.atan2(c));
                    self.pose = Some(PoseFilter::new(&self.config.filter, pose_config, enu[0], enu[1], heading));
                    self.report.started_at_s = Some(m.t_s);
                }
            }
            // Standing, the fixes are not independent: they repeat the receiver's slow
            // error, and averaging them shrinks the covariance, not the error (NEES 5.3
            // over a 300 s stop). The position holds on the zero-velocity evidence.
            Some(_) if self.standstill.standing() => self.report.gps_standing += 1,
            Some(p) => {
                match p.update_gps(m.t_s, enu[0], enu[1], m.h_acc_m, Some(heading), m.ground_speed_mps, self.yaw_rate) {
                    Ok(GpsOutcome::Fused { nis, .. }) => self.report.gps_nis.push(nis),
                    Ok(_) => {}
                    Err(_) => self.report.rejected.add("filter_refused"),
                }
            }
        }
    }

    /// The report so far, counters included.
    pub fn finish(mut self) -> RunReport {
        if let Some(p) = self.pose.as_ref() {
            self.report.take_counters(p.counters());
        }
        self.report.standing_spans = std::mem::take(&mut self.standstill.spans);
        self.report
    }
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
    let stamps: [Vec<f64>; 3] = [
        imu.iter().map(|m| m.t_s).collect(),
        wheels.iter().map(|m| m.t_s).collect(),
        gps.iter().map(|m| m.t_s).collect(),
    ];
    let merged = merge(&[&stamps[0], &stamps[1], &stamps[2]], config.reorder_window_s);
    let mut l = Localizer::new(*frame, config.clone(), !gps.is_empty());
    let mut estimates = Vec::with_capacity(wheels.len());
    for slot in &merged.order {
        match slot.stream {
            0 => l.imu(&imu[slot.index]),
            1 => estimates.extend(l.wheels(&wheels[slot.index])),
            _ => l.gps(&gps[slot.index]),
        }
    }
    let mut report = l.finish();
    report.estimates = estimates;
    report.late = merged.late.len() as u64;
    report.rejected.add_n("bad_stamp", merged.bad_stamp.len() as u64);
    report.rejected.add_n("future_stamp", merged.future_stamp.len() as u64);
    report
}
