//! The paper's particle filter: "a particle filter ... would be more effective in
//! resolving orientations ... as it samples a much bigger space of orientations. We are
//! currently working on this particle filter approach with process and measurement
//! updates using the Unscented Transform."
//!
//! An unscented particle filter in the manner of Vernaza and Lee's Rao-Blackwellized
//! filter (the paper's [4]): each particle is a heading hypothesis carrying its own
//! unscented Kalman filter for the rest (the pose UKF of `crate::pose` over x, y, heading
//! and gyro bias), so attitude (its yaw: roll and pitch are observed from gravity alike
//! for every particle, by the attitude UKF) and position are estimated jointly. Every
//! process and measurement update of a particle is its UKF's unscented one; a particle's
//! weight is the likelihood of each GPS fix under its own predicted innovation (the
//! marginal of its Gaussian); particles are resampled when the effective sample size
//! falls below a fraction of their number, and each copy is redrawn from its parent's
//! Gaussian with a shrunk kernel (the regularized particle filter, Musso et al. 2001), so
//! the copies explore rather than coincide.
//!
//! What a single Gaussian cannot hold, the particles do:
//! - **An unknown heading.** The filter starts at the first good fix with headings spread
//!   evenly over the circle (no calibration drive); hypotheses whose predicted track
//!   disagrees with the fixes and courses lose weight, and within metres one survives.
//! - **GPS multipath.** Each particle also carries whether the receiver is in a multipath
//!   episode (a jump Markov model: episodes begin at `multipath_per_min`, last
//!   `multipath_s` on average, and move fixes by up to `multipath_sigma_m`). The mode is
//!   drawn from its exact posterior given the fix (the optimal proposal of a discrete
//!   state), and a particle in an episode does not fuse the fix's position. A jump that
//!   the unimodal filter half follows is, here, explained as an episode and ridden out.

use crate::FilterError;
use crate::pose::{GYRO_BIAS, GpsOutcome, HEADING, PoseCounters, PoseUkf, PoseUkfConfig, X, Y};
use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use rascal_core::params;
use rascal_core::rotation::wrap_angle;

params! {
    /// The unscented particle filter: particle count, resampling, the multipath model.
    pub struct UpfConfig {
        /// Particles (heading hypotheses, each with its own pose UKF).
        particles: u32 = 64, "-", 1, 100000;
        /// Resample when the effective sample size falls below this fraction of the count.
        resample_fraction: f64 = 0.5, "-", 0.0, 1.0;
        /// Mean rate at which the receiver enters a multipath episode: a prior, not a
        /// measurement (a few a minute is an unkind site; the fixes decide). Too low and
        /// an episode is believed only after the filter has half followed it; a clean
        /// receiver costs nothing at 4 (the same ATE on clean drives).
        multipath_per_min: f64 = 4.0, "1/min", 0.0, 600.0;
        /// Mean length of a multipath episode.
        multipath_s: f64 = 5.0, "s", 0.01, 3600.0;
        /// How far multipath moves a fix (standard deviation per axis): jumps well beyond
        /// the receiver's own accuracy are told apart from its noise; smaller ones are
        /// fused as noise, as the UKF fuses them.
        multipath_sigma_m: f64 = 4.0, "m", 0.1, 1000.0;
        /// Seed of the filter's own random stream (resampling, the modes, the kernel).
        seed: u64 = 1, "-", 0, 1e18;
    }
}

/// One hypothesis.
#[derive(Clone)]
struct Particle {
    ukf: PoseUkf,
    log_weight: f64,
    /// In a multipath episode: fixes are not taken for their position.
    multipath: bool,
}

/// The particle filter over the pose, with the interface of `PoseUkf`.
pub struct Upf {
    pub config: UpfConfig,
    particles: Vec<Particle>,
    rng: Pcg64Mcg,
    last_fix_t: Option<f64>,
    pub counters: PoseCounters,
    /// Resamplings so far.
    pub resamples: u64,
    /// Fixes judged multipath (most of the weight in an episode), not fused.
    pub multipath_fixes: u64,
}

/// ln of the density of N(0, s) at `v`, and the NIS.
fn log_gaussian<const M: usize>(v: &SVector<f64, M>, s: &SMatrix<f64, M, M>) -> Option<(f64, f64)> {
    let c = s.cholesky()?;
    let nis = v.dot(&c.solve(v));
    let log_det: f64 = 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
    Some((-0.5 * (nis + log_det + M as f64 * std::f64::consts::TAU.ln()), nis))
}

/// ln(sum exp(a_i)) without overflow.
fn log_sum_exp(a: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = a.clone().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + a.map(|v| (v - m).exp()).sum::<f64>().ln()
}

impl Upf {
    /// Starts at a fix (east, north) [m]. With `heading` None the heading is unknown:
    /// particles spread evenly over the circle, each with a standard deviation of half
    /// their spacing. With a heading (a magnetometer's), the particles are drawn around it
    /// with the pose config's initial heading sigma, each with half that sigma.
    pub fn new(pose: PoseUkfConfig, config: UpfConfig, east: f64, north: f64, heading: Option<f64>) -> Self {
        let n = config.particles.max(1) as usize;
        let mut rng = Pcg64Mcg::seed_from_u64(config.seed ^ 0x5550_4600); // "UPF"
        let spacing = std::f64::consts::TAU / n as f64;
        let particles = (0..n)
            .map(|i| {
                let (h, sigma) = match heading {
                    None => (-std::f64::consts::PI + (i as f64 + 0.5) * spacing, spacing / 2.0),
                    Some(h) => {
                        let sigma = pose.initial_heading_sigma_rad;
                        (h + sigma * rng.sample::<f64, _>(StandardNormal), sigma / 2.0)
                    }
                };
                let c = PoseUkfConfig { initial_heading_sigma_rad: sigma, ..pose.clone() };
                Particle { ukf: PoseUkf::new(c, east, north, h), log_weight: 0.0, multipath: false }
            })
            .collect();
        Self {
            config,
            particles,
            rng,
            last_fix_t: None,
            counters: PoseCounters::default(),
            resamples: 0,
            multipath_fixes: 0,
        }
    }

    /// Normalised weights.
    fn weights(&self) -> Vec<f64> {
        let total = log_sum_exp(self.particles.iter().map(|p| p.log_weight));
        self.particles.iter().map(|p| (p.log_weight - total).exp()).collect()
    }

    /// The mixture's mean `[x, y, heading, gyro bias]` (the heading a circular mean).
    pub fn mean(&self) -> [f64; 4] {
        self.mean_with(&self.weights())
    }

    fn mean_with(&self, w: &[f64]) -> [f64; 4] {
        let (mut x, mut y, mut s, mut c, mut b) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (p, w) in self.particles.iter().zip(w) {
            let v = &p.ukf.ukf.x;
            x += w * v[X];
            y += w * v[Y];
            s += w * v[HEADING].sin();
            c += w * v[HEADING].cos();
            b += w * v[GYRO_BIAS];
        }
        [x, y, s.atan2(c), b]
    }

    pub fn state(&self) -> [f64; 3] {
        let [x, y, h, _] = self.mean();
        [x, y, h]
    }

    pub fn gyro_bias(&self) -> f64 {
        self.mean()[3]
    }

    /// The mixture's covariance of (x, y, heading): within each particle plus between
    /// them, upper triangle row by row (xx, xy, xh, yy, yh, hh).
    pub fn covariance(&self) -> [f64; 6] {
        let w = self.weights();
        let [mx, my, mh, _] = self.mean_with(&w);
        let mut p = SMatrix::<f64, 3, 3>::zeros();
        for (q, w) in self.particles.iter().zip(&w) {
            let v = &q.ukf.ukf.x;
            let d = SVector::<f64, 3>::new(v[X] - mx, v[Y] - my, wrap_angle(v[HEADING] - mh));
            p += (q.ukf.ukf.p.fixed_view::<3, 3>(0, 0) + d * d.transpose()) * *w;
        }
        [p[(0, 0)], p[(0, 1)], p[(0, 2)], p[(1, 1)], p[(1, 2)], p[(2, 2)]]
    }

    /// The effective sample size, 1 / sum w^2.
    pub fn effective_size(&self) -> f64 {
        1.0 / self.weights().iter().map(|w| w * w).sum::<f64>()
    }

    /// Every particle, applied; the first error (the same input for all) is returned.
    fn each(&mut self, f: impl Fn(&mut PoseUkf) -> Result<(), FilterError>) -> Result<(), FilterError> {
        let mut first = Ok(());
        for p in &mut self.particles {
            if let Err(e) = f(&mut p.ukf) {
                first = first.and(Err(e));
            }
        }
        if first.is_err() {
            self.counters.rejected_non_finite += 1;
        }
        first
    }

    pub fn predict_yaw_rate(&mut self, yaw_rate: f64, dt_s: f64) -> Result<(), FilterError> {
        self.each(|u| u.predict_yaw_rate(yaw_rate, dt_s))
    }

    pub fn predict_encoders(&mut self, left_m: f64, right_m: f64, roll: f64, pitch: f64) -> Result<(), FilterError> {
        self.each(|u| u.predict_encoders(left_m, right_m, roll, pitch))
    }

    pub fn update_zero_rate(&mut self, yaw_rate: f64, sigma_radps: f64) -> Result<f64, FilterError> {
        self.each(|u| u.update_zero_rate(yaw_rate, sigma_radps).map(|_| ()))?;
        Ok(f64::NAN)
    }

    /// An absolute heading (a magnetometer's): each particle's update, weighted by its
    /// likelihood.
    pub fn update_heading(&mut self, heading: f64, sigma_rad: f64) -> Result<f64, FilterError> {
        if !(heading.is_finite() && sigma_rad.is_finite()) || sigma_rad <= 0.0 {
            self.counters.rejected_non_finite += 1;
            return Err(FilterError::NonFinite { what: "heading", value: heading + sigma_rad });
        }
        for p in &mut self.particles {
            let v = SVector::<f64, 1>::new(wrap_angle(heading - p.ukf.ukf.x[HEADING]));
            let s = SMatrix::<f64, 1, 1>::new(p.ukf.ukf.p[(HEADING, HEADING)] + sigma_rad * sigma_rad);
            if let Some((ll, _)) = log_gaussian(&v, &s) {
                p.log_weight += ll;
            }
            // (A particle whose update fails stays as it was; the others go on.)
            if p.ukf.update_heading(heading, sigma_rad).is_err() {
                self.counters.rejected_non_finite += 1;
            }
        }
        self.normalise_and_resample();
        Ok(f64::NAN)
    }

    /// A GPS fix at `t_s`: position (ENU) [m] with the receiver's accuracy [m], and the
    /// course as a heading when speed and yaw rate allow. Each particle draws its
    /// multipath mode from the mode's posterior, is weighted by the fix's likelihood
    /// summed over the modes, and fuses the position when clean (the course always).
    /// Returns the outcome as the mixture sees it: fused (with the mixture's NIS), or
    /// gated when most of the weight explains the fix as multipath.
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
        if ![east, north, sigma_m].iter().all(|v| v.is_finite()) || sigma_m <= 0.0 {
            self.counters.rejected_non_finite += 1;
            return Err(FilterError::NonFinite { what: "GPS position", value: east + north + sigma_m });
        }
        let reference = &self.particles[0].ukf;
        if sigma_m > reference.config.gps_max_accuracy_m {
            self.counters.gps_poor += 1;
            return Ok(GpsOutcome::Poor);
        }
        let pos_var = reference.gps_variance(sigma_m);
        let course_sigma = reference.course_sigma(heading, speed_mps, yaw_rate);
        // The mixture's NIS of the position, before the update (its consistency).
        let nis = {
            let [mx, my, _] = self.state();
            let c = self.covariance();
            let v = SVector::<f64, 2>::new(east - mx, north - my);
            let s = SMatrix::<f64, 2, 2>::new(c[0] + pos_var, c[1], c[1], c[3] + pos_var);
            log_gaussian(&v, &s).map_or(f64::NAN, |(_, nis)| nis)
        };
        // The modes' transition probabilities over the time since the last fix.
        let dt = self.last_fix_t.map_or(0.2, |t0| (t_s - t0).clamp(0.0, 60.0));
        self.last_fix_t = Some(t_s);
        let c = &self.config;
        let enter = 1.0 - (-c.multipath_per_min / 60.0 * dt).exp();
        let leave = 1.0 - (-dt / c.multipath_s).exp();
        let extra = c.multipath_sigma_m.powi(2);
        for p in &mut self.particles {
            let (x, cov) = (&p.ukf.ukf.x, &p.ukf.ukf.p);
            // Log-likelihood of the fix in each mode (position, and the course if fused).
            let mode = |extra: f64| -> f64 {
                let v2 = SVector::<f64, 2>::new(east - x[X], north - x[Y]);
                match course_sigma {
                    Some(sh) => {
                        let v = SVector::<f64, 3>::new(v2[0], v2[1], wrap_angle(heading.unwrap_or(0.0) - x[HEADING]));
                        let mut s = cov.fixed_view::<3, 3>(0, 0).into_owned();
                        s[(0, 0)] += pos_var + extra;
                        s[(1, 1)] += pos_var + extra;
                        s[(2, 2)] += sh * sh;
                        log_gaussian(&v, &s).map_or(f64::NEG_INFINITY, |(l, _)| l)
                    }
                    None => {
                        let mut s = cov.fixed_view::<2, 2>(0, 0).into_owned();
                        s[(0, 0)] += pos_var;
                        s[(1, 1)] += pos_var;
                        s += SMatrix::<f64, 2, 2>::identity() * extra;
                        log_gaussian(&v2, &s).map_or(f64::NEG_INFINITY, |(l, _)| l)
                    }
                }
            };
            let to_multipath = if p.multipath { 1.0 - leave } else { enter };
            let clean = mode(0.0) + (1.0 - to_multipath).ln();
            let episode = mode(extra) + to_multipath.ln();
            let total = log_sum_exp([clean, episode].into_iter());
            p.log_weight += total;
            p.multipath = self.rng.random::<f64>() < (episode - total).exp();
            // The inputs were checked above: an update that still fails (a singular
            // innovation) leaves that particle as it was, and the others go on.
            let updated = if p.multipath {
                course_sigma.map_or(Ok(()), |sh| p.ukf.update_heading(heading.unwrap_or(0.0), sh).map(|_| ()))
            } else {
                p.ukf.update_gps(east, north, sigma_m, heading, speed_mps, yaw_rate).map(|_| ())
            };
            if updated.is_err() {
                self.counters.rejected_non_finite += 1;
            }
        }
        self.normalise_and_resample();
        // The posterior's share of the weight that explains the fix as multipath.
        let w = self.weights();
        let multipath_weight: f64 = self.particles.iter().zip(&w).filter(|(p, _)| p.multipath).map(|(_, w)| w).sum();
        if multipath_weight > 0.5 {
            self.multipath_fixes += 1;
            self.counters.gps_gated += 1;
            return Ok(GpsOutcome::Gated { nis });
        }
        self.counters.gps_fused += 1;
        self.counters.gps_heading_fused += u64::from(course_sigma.is_some());
        Ok(GpsOutcome::Fused { nis, with_heading: course_sigma.is_some() })
    }

    /// Weights back to a sum of one (in logs); systematic resampling when the effective
    /// sample size is low, each copy after the first redrawn around its parent.
    fn normalise_and_resample(&mut self) {
        let total = log_sum_exp(self.particles.iter().map(|p| p.log_weight));
        if !total.is_finite() {
            // Every particle found the fix impossible: forget the weights, keep the states.
            self.particles.iter_mut().for_each(|p| p.log_weight = 0.0);
            return;
        }
        self.particles.iter_mut().for_each(|p| p.log_weight -= total);
        let n = self.particles.len();
        if self.effective_size() >= self.config.resample_fraction * n as f64 {
            return;
        }
        self.resamples += 1;
        let w = self.weights();
        let start: f64 = self.rng.random::<f64>() / n as f64;
        let mut chosen = Vec::with_capacity(n);
        let (mut cumulative, mut i) = (w[0], 0);
        for k in 0..n {
            let u = start + k as f64 / n as f64;
            while u > cumulative && i + 1 < n {
                i += 1;
                cumulative += w[i];
            }
            chosen.push(i);
        }
        // The regularized filter's kernel: Silverman's bandwidth for a Gaussian in the
        // state's 4 dimensions, times each parent's own covariance.
        let bandwidth = (4.0 / (n as f64 * 6.0)).powf(1.0 / 8.0);
        let mut next = Vec::with_capacity(n);
        for (k, &i) in chosen.iter().enumerate() {
            let mut p = self.particles[i].clone();
            p.log_weight = 0.0;
            if k > 0 && chosen[k - 1] == i {
                let (l, _) = crate::ukf::cholesky_guarded(p.ukf.ukf.p);
                let z = SVector::<f64, 4>::from_fn(|_, _| self.rng.sample(StandardNormal));
                let mut x = p.ukf.ukf.x + l * z * bandwidth;
                x[HEADING] = wrap_angle(x[HEADING]);
                p.ukf.ukf.x = x;
            }
            next.push(p);
        }
        self.particles = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Drives east at 1 m/s from the origin; returns the filter after `seconds`.
    fn drive_east(upf: &mut Upf, seconds: f64, fix: impl Fn(f64) -> (f64, f64)) {
        let steps = (seconds * 40.0) as usize;
        for k in 1..=steps {
            upf.predict_encoders(0.025, 0.025, 0.0, 0.0).unwrap();
            if k % 8 == 0 {
                let t = k as f64 / 40.0;
                let (e, n) = fix(t);
                upf.update_gps(t, e, n, 1.0, Some(0.0), 1.0, 0.0).unwrap();
            }
        }
    }

    #[test]
    fn an_unknown_heading_is_found_from_the_fixes() {
        let mut upf = Upf::new(PoseUkfConfig::default(), UpfConfig::default(), 0.0, 0.0, None);
        assert!(upf.covariance()[5] > 2.0, "the heading starts unknown: {:?}", upf.covariance());
        drive_east(&mut upf, 10.0, |t| (t, 0.0));
        let [x, y, h] = upf.state();
        assert!(h.abs() < 0.05, "heading {h}");
        assert!((x - 10.0).abs() < 1.0 && y.abs() < 1.0, "{x} {y}");
        assert!(upf.covariance()[5].sqrt() < 0.05, "converged: {:?}", upf.covariance());
        assert!(upf.resamples > 0);
    }

    #[test]
    fn a_multipath_jump_is_ridden_out_where_the_ukf_follows_it() {
        let fix = |t: f64| if (20.0..25.0).contains(&t) { (t + 6.0, 3.0) } else { (t, 0.0) };
        let config = UpfConfig { particles: 128, ..Default::default() };
        let mut upf = Upf::new(PoseUkfConfig::default(), config, 0.0, 0.0, Some(0.0));
        let mut ukf = PoseUkf::new(PoseUkfConfig::default(), 0.0, 0.0, 0.0);
        let (mut worst_upf, mut worst_ukf) = (0.0f64, 0.0f64);
        for k in 1..=(40 * 40) {
            upf.predict_encoders(0.025, 0.025, 0.0, 0.0).unwrap();
            ukf.predict_encoders(0.025, 0.025, 0.0, 0.0).unwrap();
            let t = k as f64 / 40.0;
            if k % 8 == 0 {
                let (e, n) = fix(t);
                upf.update_gps(t, e, n, 1.0, Some(0.0), 1.0, 0.0).unwrap();
                ukf.update_gps(e, n, 1.0, Some(0.0), 1.0, 0.0).unwrap();
            }
            let error = |s: [f64; 3]| (s[0] - t).hypot(s[1]);
            worst_upf = worst_upf.max(error(upf.state()));
            worst_ukf = worst_ukf.max(error(ukf.state()));
        }
        assert!(upf.multipath_fixes >= 15, "{} fixes taken as multipath", upf.multipath_fixes);
        assert!(worst_ukf > 1.0 && worst_upf < worst_ukf / 2.0, "UPF {worst_upf} m, UKF {worst_ukf} m");
    }

    #[test]
    fn the_same_seed_gives_the_same_filter() {
        let run = || {
            let mut upf = Upf::new(PoseUkfConfig::default(), UpfConfig::default(), 0.0, 0.0, None);
            drive_east(&mut upf, 5.0, |t| (t + (t * 7.0).sin(), (t * 3.0).cos()));
            upf.state()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn bad_input_leaves_the_filter_alone() {
        let mut upf = Upf::new(PoseUkfConfig::default(), UpfConfig::default(), 0.0, 0.0, None);
        let before = upf.state();
        assert!(upf.update_gps(0.2, f64::NAN, 0.0, 1.0, None, 0.0, 0.0).is_err());
        assert!(upf.predict_encoders(f64::INFINITY, 0.0, 0.0, 0.0).is_err());
        assert_eq!(upf.state(), before);
        assert_eq!(upf.counters.rejected_non_finite, 2);
    }
}
