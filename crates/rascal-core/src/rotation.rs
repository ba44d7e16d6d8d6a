//! Rotations as 3x3 matrices (row-major) and roll-pitch-yaw (ZYX, REP-103).

pub type Mat3 = [[f64; 3]; 3];

/// Body-to-world rotation `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_to_matrix(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

pub fn mul_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// `m^T v`: world to body when `m` is body to world.
pub fn mul_transpose_vec(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}

pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// Rotation about the y axis by `angle` (positive tips x down, towards -z).
pub fn rot_y(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI { w - std::f64::consts::TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_pitch_is_nose_down_and_yaw_turns_left() {
        let nose = mul_vec(&rpy_to_matrix(0.0, 0.3, 0.0), [1.0, 0.0, 0.0]);
        assert!(nose[2] < 0.0);
        let nose = mul_vec(&rpy_to_matrix(0.0, 0.0, 0.5), [1.0, 0.0, 0.0]);
        assert!(nose[1] > 0.0);
        let r = rpy_to_matrix(0.1, -0.2, 2.0);
        let v = [0.3, -1.0, 2.0];
        let back = mul_transpose_vec(&r, mul_vec(&r, v));
        assert!((0..3).all(|i| (back[i] - v[i]).abs() < 1e-12));
        assert!((wrap_angle(3.5) - (3.5 - std::f64::consts::TAU)).abs() < 1e-12);
        assert_eq!(wrap_angle(std::f64::consts::PI), std::f64::consts::PI);
    }
}
