//! The pose UKF on a robot's own odometry (nav_msgs/Odometry from a wheel controller, as
//! ROS bags carry it) instead of raw encoder ticks: the twist's forward speed becomes wheel
//! travel over the configured track; the heading's process update is the IMU yaw rate when
//! one is given, else the twist's own yaw rate (with the gyro noise); an absolute heading
//! (an IMU orientation, a magnetometer) and GPS positions (ENU) are measurements.
//!
//! Frames. Without GPS the frame starts at (0, 0) with the axes of the heading reference
//! (its first reading sets the initial heading; heading 0 without one). With GPS the frame
//! is ENU and the heading comes from the paper's calibration: the robot drives straight,
//! and the direction of a line fitted through the fixes of that stretch is its course. An
//! absolute heading reference is then mapped into ENU by the offset measured over the same
//! stretch (its magnetic declination, its mounting yaw): no offset needs configuring.

use crate::merge::{Slot, merge};
use crate::pipeline::{PoseEstimate, RunReport};
use crate::pose::{GpsOutcome, PoseUkf, PoseUkfConfig};
use rascal_core::rotation::wrap_angle;

/// Odometry twist: forward speed [m/s] and yaw rate [rad/s] at a time [s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Twist {
    pub t_s: f64,
    pub v_mps: f64,
    pub omega_radps: f64,
}

/// A yaw rate [rad/s] at a time [s] (a gyro, rotated into the robot's frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawRate {
    pub t_s: f64,
    pub yaw_rate: f64,
}

/// An absolute heading [rad] at a time [s] (an IMU's orientation, a magnetometer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading {
    pub t_s: f64,
    pub heading: f64,
}

/// A GPS position in the local ENU frame [m] with its standard deviation [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnuFix {
    pub t_s: f64,
    pub east: f64,
    pub north: f64,
    pub sigma_m: f64,
}

/// What the odometry pipeline fuses; empty streams are not used.
#[derive(Debug, Clone, Copy, Default)]
pub struct OdometryStreams<'a> {
    pub twist: &'a [Twist],
    pub yaw_rates: &'a [YawRate],
    pub headings: &'a [Heading],
    pub gps: &'a [EnuFix],
}

/// How the odometry pipeline weighs and calibrates.
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryConfig {
    pub pose: PoseUkfConfig,
    /// Standard deviation of the absolute heading [rad].
    pub heading_sigma_rad: f64,
    /// Fuse the absolute heading at most this often [s]: its errors (a magnetometer's,
    /// an AHRS's) wander slowly, so 100 Hz of them are not 100 Hz of information.
    pub heading_interval_s: f64,
    /// GPS calibration: the straight stretch must be at least this long [m] ...
    pub calibration_distance_m: f64,
    /// ... turning less than this in total [rad] ...
    pub calibration_max_turn_rad: f64,
    /// ... at this speed or more [m/s].
    pub calibration_min_speed_mps: f64,
    pub reorder_window_s: f64,
}

impl Default for OdometryConfig {
    fn default() -> Self {
        Self {
            pose: PoseUkfConfig::default(),
            heading_sigma_rad: 0.02,
            heading_interval_s: 0.0,
            calibration_distance_m: 8.0,
            calibration_max_turn_rad: 0.05,
            calibration_min_speed_mps: 0.2,
            reorder_window_s: crate::pipeline::REORDER_WINDOW_S,
        }
    }
}

/// The straight stretch being collected for the GPS calibration.
#[derive(Default)]
struct Stretch {
    fixes: Vec<EnuFix>,
    /// Odometry heading change since the stretch began [rad].
    turned: f64,
    /// Sum of the heading reference's unit vectors over the stretch.
    reference: (f64, f64),
}

impl Stretch {
    /// Course of the stretch: the principal axis of its fixes, pointing from first to last,
    /// and its standard deviation from the fixes' scatter about the line.
    fn course(&self) -> Option<(f64, f64)> {
        let n = self.fixes.len() as f64;
        let (first, last) = (self.fixes.first()?, self.fixes.last()?);
        let (me, mn) = self.fixes.iter().fold((0.0, 0.0), |(e, n_), f| (e + f.east, n_ + f.north));
        let (me, mn) = (me / n, mn / n);
        let (mut see, mut snn, mut sen) = (0.0, 0.0, 0.0);
        for f in &self.fixes {
            let (de, dn) = (f.east - me, f.north - mn);
            see += de * de;
            snn += dn * dn;
            sen += de * dn;
        }
        let mut axis = 0.5 * (2.0 * sen).atan2(see - snn);
        let along = (last.east - first.east) * axis.cos() + (last.north - first.north) * axis.sin();
        if along < 0.0 {
            axis = wrap_angle(axis + std::f64::consts::PI);
        }
        // Lateral scatter over the spread along the line gives the slope's uncertainty.
        let spread = (see + snn + ((see - snn).powi(2) + 4.0 * sen * sen).sqrt()) / 2.0;
        let lateral = (see + snn - spread).max(0.0) / (n - 2.0).max(1.0);
        Some((axis, (lateral / spread.max(1e-9)).sqrt().max(1e-3)))
    }

    fn length(&self) -> f64 {
        match (self.fixes.first(), self.fixes.last()) {
            (Some(a), Some(b)) => (b.east - a.east).hypot(b.north - a.north),
            _ => 0.0,
        }
    }
}

/// Which streams an odometry run fuses (known before the first message, as a live
/// robot's configuration says; a log's are the streams it has).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OdometryFusion {
    pub gps: bool,
    pub yaw_rates: bool,
    pub headings: bool,
}

/// The odometry pipeline one message at a time, for a running robot; `localize_odometry`
/// feeds it a whole log in stamp order (`merge`).
pub struct OdometryLocalizer {
    config: OdometryConfig,
    fusion: OdometryFusion,
    pose: Option<PoseUkf>,
    last_twist: Option<Twist>,
    last_rate: Option<YawRate>,
    last_heading: Option<f64>,
    last_heading_update: Option<f64>,
    /// Heading reference -> ENU, from the calibration.
    reference_offset: f64,
    stretch: Stretch,
    /// Dead reckoning in a continuous frame (ROS's odom): the same travel and yaw rate,
    /// never a GPS or heading correction.
    odometry: [f64; 3],
    pub report: RunReport,
}

impl OdometryLocalizer {
    pub fn new(config: OdometryConfig, fusion: OdometryFusion) -> Self {
        Self {
            config,
            fusion,
            pose: None,
            last_twist: None,
            last_rate: None,
            last_heading: None,
            last_heading_update: None,
            reference_offset: 0.0,
            stretch: Stretch::default(),
            odometry: [0.0; 3],
            report: RunReport::default(),
        }
    }

    /// The pose filter has started (at once without GPS or a heading reference; after
    /// the first heading without GPS; after the calibration with GPS).
    pub fn started(&self) -> bool {
        self.pose.is_some()
    }

    /// The odometry frame's pose [x, y, heading].
    pub fn odometry(&self) -> [f64; 3] {
        self.odometry
    }

    /// The current estimate, once started.
    pub fn estimate(&self, t_s: f64) -> Option<PoseEstimate> {
        self.pose.as_ref().map(|p| PoseEstimate::at(t_s, p.state(), p.covariance(), 0.0, 0.0))
    }

    /// Counts a message rejected before it reached the filter (a stamp check).
    pub fn count_rejected(&mut self, reason: &'static str) {
        self.report.rejected.add(reason);
    }

    fn start_unaided(&mut self, t_s: f64) {
        if self.pose.is_none() && !self.fusion.gps && !self.fusion.headings {
            self.pose = Some(PoseUkf::new(self.config.pose.clone(), 0.0, 0.0, 0.0));
            self.report.started_at_s = Some(t_s);
        }
    }

    fn refused(&mut self, ok: bool) {
        if !ok {
            self.report.rejected.add("filter_refused");
        }
    }

    /// Odometry twist; returns the estimate at its time once started.
    pub fn twist(&mut self, m: Twist) -> Option<PoseEstimate> {
        self.start_unaided(m.t_s);
        let mut estimate = None;
        if let Some(prev) = self.last_twist {
            // The speed over the interval is the earlier sample's (zero-order hold).
            let dt = m.t_s - prev.t_s;
            let half_track = self.config.pose.track_m / 2.0;
            if !self.fusion.yaw_rates && !self.fusion.headings {
                self.odometry[2] = wrap_angle(self.odometry[2] + prev.omega_radps * dt);
            }
            self.odometry[0] += prev.v_mps * dt * self.odometry[2].cos();
            self.odometry[1] += prev.v_mps * dt * self.odometry[2].sin();
            if let Some(p) = self.pose.as_mut() {
                let (left, right) = (
                    (prev.v_mps - prev.omega_radps * half_track) * dt,
                    (prev.v_mps + prev.omega_radps * half_track) * dt,
                );
                let heading_ok = self.fusion.yaw_rates || p.predict_yaw_rate(prev.omega_radps, dt).is_ok();
                let ok = heading_ok && p.predict_encoders(left, right, 0.0, 0.0).is_ok();
                estimate = Some(PoseEstimate::at(m.t_s, p.state(), p.covariance(), 0.0, 0.0));
                self.refused(ok);
            } else if self.fusion.gps {
                let straight = prev.v_mps >= self.config.calibration_min_speed_mps;
                self.stretch.turned += prev.omega_radps * dt;
                if !straight || self.stretch.turned.abs() > self.config.calibration_max_turn_rad {
                    self.stretch = Stretch::default();
                }
            }
        }
        self.last_twist = Some(m);
        estimate
    }

    /// A yaw rate (the gyro's, in the robot's frame).
    pub fn yaw_rate(&mut self, m: YawRate) {
        self.start_unaided(m.t_s);
        if let Some(prev) = self.last_rate {
            let dt = m.t_s - prev.t_s;
            self.odometry[2] = wrap_angle(self.odometry[2] + prev.yaw_rate * dt);
            if let Some(p) = self.pose.as_mut() {
                let ok = p.predict_yaw_rate(prev.yaw_rate, dt).is_ok();
                self.refused(ok);
            }
        }
        self.last_rate = Some(m);
    }

    /// An absolute heading (an IMU's orientation, a magnetometer).
    pub fn heading(&mut self, m: Heading) {
        let h = m.heading;
        if !self.fusion.yaw_rates
            && let Some(previous) = self.last_heading
        {
            // Without a gyro the odometry turns by the reference's increments (a skid-steer
            // rover's wheel yaw rate is far worse).
            self.odometry[2] = wrap_angle(self.odometry[2] + wrap_angle(h - previous));
        }
        self.last_heading = Some(h);
        match self.pose.as_mut() {
            None if !self.fusion.gps => {
                self.pose = Some(PoseUkf::new(self.config.pose.clone(), 0.0, 0.0, h));
                self.report.started_at_s = Some(m.t_s);
                self.odometry[2] = h;
            }
            Some(p) if self.last_heading_update.is_none_or(|t0| m.t_s - t0 >= self.config.heading_interval_s) => {
                let enu = wrap_angle(h + self.reference_offset);
                let ok = p.update_heading(enu, self.config.heading_sigma_rad).is_ok();
                self.last_heading_update = Some(m.t_s);
                self.refused(ok);
            }
            _ => {}
        }
    }

    /// A GPS position (ENU).
    pub fn gps(&mut self, m: EnuFix) {
        if !(m.east.is_finite() && m.north.is_finite() && m.sigma_m.is_finite() && m.sigma_m > 0.0) {
            self.report.gps_no_fix += 1;
            return;
        }
        match self.pose.as_mut() {
            None => {
                if let Some(h) = self.last_heading {
                    self.stretch.reference.0 += h.cos();
                    self.stretch.reference.1 += h.sin();
                }
                self.stretch.fixes.push(m);
                if self.stretch.length() >= self.config.calibration_distance_m
                    && let Some((course, sigma)) = self.stretch.course()
                {
                    let mut p0 = self.config.pose.clone();
                    p0.initial_heading_sigma_rad = sigma.max(0.1);
                    p0.initial_position_sigma_m = m.sigma_m;
                    if self.fusion.headings {
                        let reference = self.stretch.reference.1.atan2(self.stretch.reference.0);
                        self.reference_offset = wrap_angle(course - reference);
                    }
                    self.pose = Some(PoseUkf::new(p0, m.east, m.north, course));
                    self.report.started_at_s = Some(m.t_s);
                }
            }
            Some(p) => match p.update_gps(m.east, m.north, m.sigma_m, None, 0.0, 0.0) {
                Ok(GpsOutcome::Fused { nis, .. }) => self.report.gps_nis.push(nis),
                Ok(_) => {}
                Err(_) => self.report.rejected.add("filter_refused"),
            },
        }
    }

    /// The report, counters included (estimates are the caller's to keep).
    pub fn finish(mut self) -> RunReport {
        if let Some(p) = &self.pose {
            self.report.take_counters(p.counters);
        }
        let f = self.fusion;
        self.report.heading_offset_rad = (f.gps && f.headings && self.pose.is_some()).then_some(self.reference_offset);
        self.report
    }
}

/// Runs the pose UKF over `streams` (each in arrival order).
pub fn localize_odometry(streams: OdometryStreams<'_>, config: &OdometryConfig) -> RunReport {
    let s = streams;
    let stamps: [Vec<f64>; 4] = [
        s.twist.iter().map(|m| m.t_s).collect(),
        s.yaw_rates.iter().map(|m| m.t_s).collect(),
        s.headings.iter().map(|m| m.t_s).collect(),
        s.gps.iter().map(|m| m.t_s).collect(),
    ];
    let merged = merge(&[&stamps[0], &stamps[1], &stamps[2], &stamps[3]], config.reorder_window_s);
    let fusion =
        OdometryFusion { gps: !s.gps.is_empty(), yaw_rates: !s.yaw_rates.is_empty(), headings: !s.headings.is_empty() };
    let mut run = OdometryLocalizer::new(config.clone(), fusion);
    run.report.late = merged.late.len() as u64;
    run.report.rejected.add_n("bad_stamp", merged.bad_stamp.len() as u64);
    run.report.rejected.add_n("future_stamp", merged.future_stamp.len() as u64);
    if fusion.gps && s.twist.is_empty() {
        return run.report;
    }
    let mut estimates = Vec::new();
    for &Slot { stream, index } in &merged.order {
        match stream {
            0 => estimates.extend(run.twist(s.twist[index])),
            1 => run.yaw_rate(s.yaw_rates[index]),
            2 => run.heading(s.headings[index]),
            _ => run.gps(s.gps[index]),
        }
    }
    let mut report = run.finish();
    report.estimates = estimates;
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot driving east-north-east at 1 m/s for 60 s, then turning; GPS every 0.4 s
    /// with a little noise; the heading reference reads 1 rad less than ENU.
    #[test]
    fn gps_calibration_finds_the_course_and_the_reference_offset() {
        let course = 0.3f64;
        let twist: Vec<Twist> =
            (0..=600).map(|k| Twist { t_s: k as f64 * 0.1, v_mps: 1.0, omega_radps: 0.0 }).collect();
        let headings: Vec<Heading> =
            (0..=600).map(|k| Heading { t_s: k as f64 * 0.1, heading: course - 1.0 }).collect();
        let gps: Vec<EnuFix> = (0..=150)
            .map(|k| {
                let t = k as f64 * 0.4;
                let wobble = 0.3 * ((k * 7919) % 13) as f64 / 13.0 - 0.15;
                EnuFix { t_s: t, east: t * course.cos() + wobble, north: t * course.sin() - wobble, sigma_m: 1.0 }
            })
            .collect();
        let streams = OdometryStreams { twist: &twist, yaw_rates: &[], headings: &headings, gps: &gps };
        let report = localize_odometry(streams, &OdometryConfig::default());
        assert!(report.started_at_s.is_some_and(|t| t < 10.0), "{:?}", report.started_at_s);
        let offset = report.heading_offset_rad.unwrap();
        assert!((offset - 1.0).abs() < 0.05, "offset {offset}");
        let last = report.estimates.last().unwrap();
        assert!((last.x - 60.0 * course.cos()).abs() < 0.5 && (last.y - 60.0 * course.sin()).abs() < 0.5);
        assert!((wrap_angle(last.heading - course)).abs() < 0.02);
        assert_eq!(report.gps_gated, 0);
    }
}
