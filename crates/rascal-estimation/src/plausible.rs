//! Input plausibility, one check per sensor, before any filter sees a message: readings
//! beyond what the sensor can report, positions off the Earth, encoder counts that jump
//! further than the wheels can turn. A message that fails is rejected and counted by its
//! reason (`Rejections`); its stream goes on. NaN and infinite values are the filters'
//! own refusals (`filter_refused`), stamps the merge's (`bad_stamp`, `future_stamp`).
//!
//! The limits are the sensors' physical ranges, far beyond anything a rover does, so that
//! only what cannot be true is rejected: a MEMS gyro's widest range (2000 deg/s), a
//! 16 g accelerometer, a magnetometer's 1300 uT (the Earth's field is 25-65 uT), a
//! wheel surface faster than 20 m/s.

use rascal_core::{GpsFix, Imu, WheelEncoders};
use std::collections::BTreeMap;

/// Widest angular rate a gyro reports [rad/s] (2000 deg/s).
pub const MAX_GYRO_RADPS: f64 = 34.9;
/// Widest specific force an accelerometer reports [m/s^2] (16 g).
pub const MAX_ACCEL_MPS2: f64 = 16.0 * 9.81;
/// Strongest field a magnetometer reports [uT].
pub const MAX_MAG_UT: f64 = 1300.0;
/// Fastest a wheel's surface moves [m/s].
pub const MAX_WHEEL_SPEED_MPS: f64 = 20.0;
/// Altitudes a ground rover's fix can have [m]: the Dead Sea shore to the highest road,
/// with room.
pub const ALTITUDE_RANGE_M: (f64, f64) = (-1000.0, 10_000.0);

/// Rejected messages by reason.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rejections(pub BTreeMap<&'static str, u64>);

impl Rejections {
    pub fn add(&mut self, reason: &'static str) {
        *self.0.entry(reason).or_default() += 1;
    }

    pub fn add_n(&mut self, reason: &'static str, n: u64) {
        if n > 0 {
            *self.0.entry(reason).or_default() += n;
        }
    }

    pub fn total(&self) -> u64 {
        self.0.values().sum()
    }
}

/// Why an IMU sample cannot be true.
pub fn imu(m: &Imu) -> Result<(), &'static str> {
    let norm = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    // Non-finite values are left to the filters (they refuse them, counted apart).
    if m.gyro.iter().any(|x| x.is_finite() && x.abs() > MAX_GYRO_RADPS) {
        return Err("gyro_out_of_range");
    }
    if m.accel.iter().all(|x| x.is_finite()) && norm(m.accel) > MAX_ACCEL_MPS2 {
        return Err("accel_out_of_range");
    }
    if let Some(mag) = m.mag
        && mag.iter().all(|x| x.is_finite())
        && norm(mag) > MAX_MAG_UT
    {
        return Err("mag_out_of_range");
    }
    Ok(())
}

/// Why a fix cannot be true: a position off the Earth, a negative accuracy.
pub fn gps(m: &GpsFix) -> Result<(), &'static str> {
    let finite = m.lat_deg.is_finite() && m.lon_deg.is_finite();
    if finite && (m.lat_deg.abs() > 90.0 || m.lon_deg.abs() > 180.0) {
        return Err("position_off_earth");
    }
    if m.alt_m.is_finite() && !(ALTITUDE_RANGE_M.0..=ALTITUDE_RANGE_M.1).contains(&m.alt_m) {
        return Err("altitude_out_of_range");
    }
    if m.h_acc_m < 0.0 || m.ground_speed_mps < 0.0 {
        return Err("negative_accuracy_or_speed");
    }
    Ok(())
}

/// Why a count cannot follow the previous one (`last`: its stamp and counts): either
/// wheel turned further than MAX_WHEEL_SPEED_MPS allows in the time between (a counter
/// jump, a reset, a corrupt message).
pub fn wheels(last: Option<(f64, i64, i64)>, m: &WheelEncoders, metres_per_tick: f64) -> Result<(), &'static str> {
    let Some((t0, l0, r0)) = last else { return Ok(()) };
    let dt = (m.t_s - t0).max(0.0);
    // A step's worth of slack, so that a stamp jitter never rejects a good count.
    let reach = MAX_WHEEL_SPEED_MPS * (dt + 0.05);
    let moved = |a: i64, b: i64| (a.saturating_sub(b)) as f64 * metres_per_tick;
    if moved(m.left_ticks, l0).abs() > reach || moved(m.right_ticks, r0).abs() > reach {
        return Err("encoder_jump");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rascal_core::FixStatus;

    fn fix(lat: f64, lon: f64) -> GpsFix {
        GpsFix {
            t_s: 0.0,
            status: FixStatus::Fix3d,
            lat_deg: lat,
            lon_deg: lon,
            alt_m: 100.0,
            h_acc_m: 1.0,
            v_acc_m: 2.0,
            ground_speed_mps: 0.0,
            course_deg: 0.0,
            num_sats: 9,
        }
    }

    #[test]
    fn what_cannot_be_true_is_named() {
        let still = Imu { t_s: 0.0, gyro: [0.01, 0.0, 0.2], accel: [0.0, 0.0, 9.81], mag: Some([20.0, 0.0, -40.0]) };
        assert_eq!(imu(&still), Ok(()));
        assert_eq!(imu(&Imu { gyro: [1e300, 0.0, 0.0], ..still }), Err("gyro_out_of_range"));
        assert_eq!(imu(&Imu { accel: [0.0, 0.0, 1e4], ..still }), Err("accel_out_of_range"));
        assert_eq!(imu(&Imu { mag: Some([1e5, 0.0, 0.0]), ..still }), Err("mag_out_of_range"));
        // NaN is the filters' to refuse.
        assert_eq!(imu(&Imu { gyro: [f64::NAN, 0.0, 0.0], ..still }), Ok(()));
        assert_eq!(gps(&fix(47.0, 8.0)), Ok(()));
        assert_eq!(gps(&fix(214.0, 8.0)), Err("position_off_earth"));
        assert_eq!(gps(&fix(47.0, -181.0)), Err("position_off_earth"));
        let k = 2.0 * std::f64::consts::PI * 0.15 / 4096.0;
        let m = |t, l| WheelEncoders { t_s: t, left_ticks: l, right_ticks: 0, ticks_per_rev: 4096 };
        assert_eq!(wheels(Some((0.0, 0, 0)), &m(0.025, 60), k), Ok(()));
        assert_eq!(wheels(Some((0.0, 0, 0)), &m(0.025, 1_000_000), k), Err("encoder_jump"));
        assert_eq!(wheels(None, &m(0.025, 1_000_000), k), Ok(()));
    }
}
