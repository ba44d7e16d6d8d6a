//! Sweep assembly: LIDAR scans + platform tilt + robot pose + mounting geometry -> 3D
//! points in the world frame. The paper: "Once these points are obtained, they are
//! rotated and translated to the world frame using the robot's current pose estimate and
//! the angle of the tilting platform."
//!
//! Geometry (the simulator's, `rascal-sim/src/sensors/lidar.rs`): the tilt axis is the
//! body's y axis moved to `(mount_x, 0, mount_z)`; the optical centre sits `offset_z`
//! above it and tilts with it; tilt is positive nose down. A ray at scan angle `a` leaves
//! along `R_body(roll, pitch, yaw) * R_y(tilt) * (cos a, sin a, 0)`.

use crate::MappingError;
use rascal_core::rotation::{Mat3, mul, mul_vec, rot_y, rpy_to_matrix, wrap_angle};

/// Where the LIDAR sits on the robot [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// Tilt axis ahead of the body origin.
    pub mount_x_m: f64,
    /// Tilt axis above the body origin.
    pub mount_z_m: f64,
    /// Optical centre above the tilt axis.
    pub offset_z_m: f64,
}

/// Robot pose at a time: position [m] and roll, pitch, yaw [rad] (ZYX, ENU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose3 {
    pub t_s: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

/// Platform tilt at a time [rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tilt {
    pub t_s: f64,
    pub tilt_rad: f64,
}

/// One scan: rays at `angle_min + i * angle_increment`; non-finite or out-of-range
/// ranges are no return.
#[derive(Debug, Clone, Copy)]
pub struct Scan<'a> {
    pub t_s: f64,
    pub angle_min: f64,
    pub angle_increment: f64,
    pub range_min: f64,
    pub range_max: f64,
    pub ranges: &'a [f32],
}

/// The points of a sweep, with where each came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sweep {
    /// Returns in the world frame [m].
    pub points: Vec<[f32; 3]>,
    /// For each point: its scan's index in `origins` and its ray's index in the scan.
    pub scan_of: Vec<u32>,
    pub ray_of: Vec<u32>,
    /// Optical centre of each scan in the world frame [m].
    pub origins: Vec<[f64; 3]>,
    /// Where the robot's body origin was at each scan, world frame [m].
    pub bases: Vec<[f64; 3]>,
    /// Tilt of each scan [rad].
    pub tilts: Vec<f64>,
    /// Rays that returned nothing within range.
    pub no_return: u64,
}

impl Mount {
    /// World position of the optical centre and the rotation LIDAR -> world.
    pub fn pose(&self, p: &Pose3, tilt: f64) -> ([f64; 3], Mat3) {
        let body = rpy_to_matrix(p.roll, p.pitch, p.yaw);
        let tilted = rot_y(tilt);
        let centre = mul_vec(&tilted, [0.0, 0.0, self.offset_z_m]);
        let offset = mul_vec(&body, [self.mount_x_m + centre[0], centre[1], self.mount_z_m + centre[2]]);
        ([p.x + offset[0], p.y + offset[1], p.z + offset[2]], mul(&body, &tilted))
    }
}

fn check_times(what: &'static str, times: impl Iterator<Item = f64>) -> Result<(f64, f64), MappingError> {
    let mut first = None;
    let mut last = f64::NEG_INFINITY;
    for t in times {
        if !t.is_finite() || t < last {
            return Err(MappingError::BadStream { what, problem: format!("time {t} s after {last} s") });
        }
        first.get_or_insert(t);
        last = t;
    }
    match first {
        Some(f) => Ok((f, last)),
        None => Err(MappingError::BadStream { what, problem: "empty".into() }),
    }
}

/// Index `i` with `t[i] <= t_s <= t[i + 1]` and the fraction between them.
fn bracket(times: &[f64], t_s: f64) -> (usize, f64) {
    let i = times.partition_point(|&t| t <= t_s).saturating_sub(1).min(times.len().saturating_sub(2));
    if times.len() < 2 {
        return (0, 0.0);
    }
    let span = times[i + 1] - times[i];
    (i, if span > 0.0 { ((t_s - times[i]) / span).clamp(0.0, 1.0) } else { 0.0 })
}

fn lerp_angle(a: f64, b: f64, f: f64) -> f64 {
    wrap_angle(a + wrap_angle(b - a) * f)
}

/// Pose at `t_s`, linear between samples (angles along the shorter arc).
pub fn pose_at(poses: &[Pose3], times: &[f64], t_s: f64) -> Pose3 {
    let (i, f) = bracket(times, t_s);
    let (a, b) = (&poses[i], &poses[(i + 1).min(poses.len() - 1)]);
    let l = |u: f64, v: f64| u + (v - u) * f;
    Pose3 {
        t_s,
        x: l(a.x, b.x),
        y: l(a.y, b.y),
        z: l(a.z, b.z),
        roll: lerp_angle(a.roll, b.roll, f),
        pitch: lerp_angle(a.pitch, b.pitch, f),
        yaw: lerp_angle(a.yaw, b.yaw, f),
    }
}

/// Assembles `scans` into world points with poses and tilts interpolated to each scan's
/// time. Returns farther than `max_range_m` horizontally from the sensor are dropped.
///
/// # Errors
/// [`MappingError::BadStream`] for empty or unsorted poses/tilts,
/// [`MappingError::OutsideStream`] for a scan outside them.
pub fn assemble(
    scans: &[Scan<'_>],
    tilts: &[Tilt],
    poses: &[Pose3],
    mount: &Mount,
    max_range_m: f64,
) -> Result<Sweep, MappingError> {
    let (p0, p1) = check_times("pose", poses.iter().map(|p| p.t_s))?;
    let (t0, t1) = check_times("tilt", tilts.iter().map(|t| t.t_s))?;
    let pose_times: Vec<f64> = poses.iter().map(|p| p.t_s).collect();
    let tilt_times: Vec<f64> = tilts.iter().map(|t| t.t_s).collect();
    let mut sweep = Sweep::default();
    let tolerance = 1e-9;
    for scan in scans {
        for (what, from_s, to_s) in [("pose", p0, p1), ("tilt", t0, t1)] {
            if scan.t_s < from_s - tolerance || scan.t_s > to_s + tolerance {
                return Err(MappingError::OutsideStream { t_s: scan.t_s, what, from_s, to_s });
            }
        }
        let pose = pose_at(poses, &pose_times, scan.t_s);
        let (i, f) = bracket(&tilt_times, scan.t_s);
        let tilt = match tilts.get(i + 1) {
            Some(next) => tilts[i].tilt_rad + (next.tilt_rad - tilts[i].tilt_rad) * f,
            None => tilts[i].tilt_rad,
        };
        let (origin, r) = mount.pose(&pose, tilt);
        let scan_index = sweep.origins.len() as u32;
        sweep.origins.push(origin);
        sweep.bases.push([pose.x, pose.y, pose.z]);
        sweep.tilts.push(tilt);
        // Columns 0 and 1 of R: the scan plane's axes in the world.
        let (ax, ay) = ([r[0][0], r[1][0], r[2][0]], [r[0][1], r[1][1], r[2][1]]);
        for (k, &range) in scan.ranges.iter().enumerate() {
            let range = f64::from(range);
            if !(range.is_finite() && range >= scan.range_min && range <= scan.range_max) {
                sweep.no_return += 1;
                continue;
            }
            let (s, c) = (scan.angle_min + k as f64 * scan.angle_increment).sin_cos();
            let d = [c * ax[0] + s * ay[0], c * ax[1] + s * ay[1], c * ax[2] + s * ay[2]];
            let (dx, dy) = (range * d[0], range * d[1]);
            if dx * dx + dy * dy > max_range_m * max_range_m {
                continue;
            }
            sweep.points.push([(origin[0] + dx) as f32, (origin[1] + dy) as f32, (origin[2] + range * d[2]) as f32]);
            sweep.scan_of.push(scan_index);
            sweep.ray_of.push(k as u32);
        }
    }
    Ok(sweep)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOUNT: Mount = Mount { mount_x_m: 0.35, mount_z_m: 0.45, offset_z_m: 0.05 };

    fn still(yaw: f64) -> Vec<Pose3> {
        (0..2).map(|k| Pose3 { t_s: k as f64, x: 1.0, y: 2.0, z: 0.0, roll: 0.0, pitch: 0.0, yaw }).collect()
    }

    #[test]
    fn a_ray_straight_ahead_tilted_down_lands_where_trigonometry_says() {
        let tilt = 0.3f64;
        let tilts = [Tilt { t_s: 0.0, tilt_rad: tilt }, Tilt { t_s: 1.0, tilt_rad: tilt }];
        let (origin, _) = MOUNT.pose(&still(0.0)[0], tilt);
        let height = origin[2];
        let range = (height / tilt.sin()) as f32;
        let ranges = [range];
        let scan =
            Scan { t_s: 0.5, angle_min: 0.0, angle_increment: 0.01, range_min: 0.1, range_max: 30.0, ranges: &ranges };
        let sweep = assemble(&[scan], &tilts, &still(0.0), &MOUNT, 30.0).unwrap();
        let p = sweep.points[0];
        assert!((p[2]).abs() < 1e-5, "{p:?}");
        assert!((f64::from(p[0]) - (origin[0] + height / tilt.tan())).abs() < 1e-4);
        assert!((f64::from(p[1]) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn poses_and_tilts_are_interpolated_and_bad_streams_named() {
        let poses = [
            Pose3 { t_s: 0.0, x: 0.0, y: 0.0, z: 0.0, roll: 0.0, pitch: 0.0, yaw: 3.0 },
            Pose3 { t_s: 1.0, x: 2.0, y: 0.0, z: 0.0, roll: 0.0, pitch: 0.0, yaw: -3.0 },
        ];
        let times = [0.0, 1.0];
        let mid = pose_at(&poses, &times, 0.5);
        assert!((mid.x - 1.0).abs() < 1e-12);
        // Across the wrap: the short way, through pi.
        assert!((wrap_angle(mid.yaw - std::f64::consts::PI)).abs() < 1e-12, "{}", mid.yaw);
        let tilts = [Tilt { t_s: 0.0, tilt_rad: 0.0 }, Tilt { t_s: 1.0, tilt_rad: 0.2 }];
        let ranges = [1.0f32, f32::INFINITY];
        let scan =
            Scan { t_s: 2.0, angle_min: 0.0, angle_increment: 0.01, range_min: 0.1, range_max: 30.0, ranges: &ranges };
        let err = assemble(&[scan], &tilts, &poses, &MOUNT, 30.0).unwrap_err();
        assert!(matches!(err, MappingError::OutsideStream { what: "pose", .. }), "{err}");
        let scan = Scan { t_s: 0.5, ..scan };
        let sweep = assemble(&[scan], &tilts, &poses, &MOUNT, 30.0).unwrap();
        assert_eq!((sweep.points.len(), sweep.no_return), (1, 1));
        assert!((sweep.tilts[0] - 0.1).abs() < 1e-12);
        let err = assemble(&[scan], &[], &poses, &MOUNT, 30.0).unwrap_err();
        assert!(err.to_string().contains("tilt stream: empty"), "{err}");
    }
}
