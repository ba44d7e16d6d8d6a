//! Standing still as a measurement (zero-velocity and zero-angular-rate updates). A
//! rover in Scan or Wait stands for minutes; without motion the gyro's bias is
//! unobserved and the heading turns with it (0.1-0.2 deg/s). While the wheels and the
//! IMU agree that the rover stands, its true rates are zero: the gyro then reads its
//! bias, which both filters learn, and the heading holds.
//!
//! The decision has hysteresis: the rover is taken to stand once the wheels' counts have
//! not changed and the gyro has stayed under `ENTER_RADPS` for `SETTLE_S`; it moves again
//! at once when a count changes or the gyro passes `EXIT_RADPS`. The gyro's noise is
//! measured over the stand itself (no datasheet needed), with a floor.

/// Quiet this long before the rover is taken to stand [s].
pub const SETTLE_S: f64 = 0.5;
/// Every gyro axis under this while settling [rad/s] (a bias is a few mrad/s; a rover
/// turning in place turns at tenths of a rad/s).
pub const ENTER_RADPS: f64 = 0.05;
/// Any gyro axis over this, bias taken off, and the rover is moving [rad/s].
pub const EXIT_RADPS: f64 = 0.1;
/// The gyro's measured noise is never taken below this [rad/s].
pub const NOISE_FLOOR_RADPS: f64 = 5e-4;
/// Samples of the stand before its noise is trusted and the updates start.
pub const MIN_SAMPLES: u64 = 20;

#[derive(Debug, Clone, Default)]
pub struct Standstill {
    /// Since when the evidence has been quiet (None: it is not).
    quiet_since: Option<f64>,
    standing: bool,
    /// Spans stood, (from, to) [s]; the last one open while standing.
    pub spans: Vec<(f64, f64)>,
    // Welford's running mean and variance of the gyro over the stand, per axis.
    n: u64,
    mean: [f64; 3],
    m2: [f64; 3],
}

impl Standstill {
    pub fn standing(&self) -> bool {
        self.standing
    }

    /// Total time stood [s].
    pub fn stood_s(&self) -> f64 {
        self.spans.iter().map(|(a, b)| b - a).sum()
    }

    fn moving(&mut self, t_s: f64) {
        self.quiet_since = None;
        if self.standing {
            self.standing = false;
            if let Some(span) = self.spans.last_mut() {
                span.1 = t_s;
            }
        }
    }

    fn quiet(&mut self, t_s: f64) {
        let since = *self.quiet_since.get_or_insert(t_s);
        if !self.standing && t_s - since >= SETTLE_S {
            self.standing = true;
            self.spans.push((t_s, t_s));
            (self.n, self.mean, self.m2) = (0, [0.0; 3], [0.0; 3]);
        }
        if self.standing
            && let Some(span) = self.spans.last_mut()
        {
            span.1 = t_s;
        }
    }

    /// A wheel count arrived: `changed`, whether either wheel moved since the last.
    pub fn wheels(&mut self, t_s: f64, changed: bool) {
        if changed {
            self.moving(t_s);
        } else if self.quiet_since.is_none() {
            self.quiet_since = Some(t_s);
        }
    }

    /// A gyro reading [rad/s] and the bias the attitude filter holds for it.
    pub fn gyro(&mut self, t_s: f64, gyro: [f64; 3], bias: [f64; 3]) {
        let limit = if self.standing { EXIT_RADPS } else { ENTER_RADPS };
        if (0..3).any(|i| (gyro[i] - bias[i]).abs() > limit) {
            self.moving(t_s);
            return;
        }
        if self.quiet_since.is_some() {
            self.quiet(t_s);
        }
        if self.standing {
            self.n += 1;
            for (i, &g) in gyro.iter().enumerate() {
                let d = g - self.mean[i];
                self.mean[i] += d / self.n as f64;
                self.m2[i] += d * (g - self.mean[i]);
            }
        }
    }

    /// The gyro's noise per axis over the stand [rad/s], once enough of it was seen.
    pub fn noise_radps(&self) -> Option<f64> {
        (self.standing && self.n >= MIN_SAMPLES).then(|| {
            let var = self.m2.iter().fold(0.0f64, |a, &m| a.max(m / (self.n - 1) as f64));
            var.sqrt().max(NOISE_FLOOR_RADPS)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_stands_after_settling_and_moves_at_once() {
        let mut s = Standstill::default();
        let mut t = 0.0;
        for k in 0..100 {
            t = k as f64 * 0.01;
            if k % 4 == 0 {
                s.wheels(t, false);
            }
            s.gyro(t, [0.002, -0.001, 0.003], [0.0; 3]);
        }
        assert!(s.standing() && t >= SETTLE_S);
        assert!(s.noise_radps().is_some());
        s.wheels(t + 0.01, true);
        assert!(!s.standing() && s.spans.len() == 1);
        assert!((s.spans[0].1 - (t + 0.01)).abs() < 1e-9);
    }

    #[test]
    fn turning_in_place_is_not_standing_and_hysteresis_holds() {
        let mut s = Standstill::default();
        for k in 0..200 {
            let t = k as f64 * 0.01;
            s.wheels(t, false); // (a count that lags: the gyro says it turns)
            s.gyro(t, [0.0, 0.0, 0.3], [0.0; 3]);
        }
        assert!(!s.standing());
        // Quiet again, wheels and gyro: it stands; then a reading between the two
        // thresholds does not end it.
        for k in 200..300 {
            let t = k as f64 * 0.01;
            s.wheels(t, false);
            s.gyro(t, [0.0, 0.0, 0.001], [0.0; 3]);
        }
        assert!(s.standing());
        s.gyro(3.01, [0.0, 0.0, 0.07], [0.0; 3]);
        assert!(s.standing());
        s.gyro(3.02, [0.0, 0.0, 0.2], [0.0; 3]);
        assert!(!s.standing());
    }
}
