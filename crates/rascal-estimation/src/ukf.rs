//! The unscented Kalman filter (Julier & Uhlmann; Wan & van der Merwe), with scaled
//! sigma points (van der Merwe 2004), additive process and measurement noise, and hooks
//! for states on a manifold (angles): `add`, `sub` and a weighted mean.
//!
//! Numerics: weighted means are taken as offsets from the first sigma point (with
//! alpha = 1e-3 the centre weight is about -1e6, and summing raw points loses digits);
//! covariances are kept symmetric; a Cholesky factorisation that fails is retried with
//! growing diagonal jitter (counted), never turned into NaN.

use crate::FilterError;
use nalgebra::{Cholesky, SMatrix, SVector};

pub type Vector<const N: usize> = SVector<f64, N>;
pub type Matrix<const N: usize> = SMatrix<f64, N, N>;

/// How states combine. The default is plain vector arithmetic.
pub trait StateSpace<const N: usize> {
    /// `x (+) dx`.
    fn add(x: &Vector<N>, dx: &Vector<N>) -> Vector<N> {
        x + dx
    }
    /// `a (-) b`: the displacement from b to a.
    fn sub(a: &Vector<N>, b: &Vector<N>) -> Vector<N> {
        a - b
    }
    /// Weighted mean, as offsets from the first point.
    fn mean(points: &[Vector<N>], weights: &[f64]) -> Vector<N> {
        let reference = points[0];
        let offset =
            points.iter().zip(weights).fold(Vector::<N>::zeros(), |acc, (p, w)| acc + Self::sub(p, &reference) * *w);
        Self::add(&reference, &offset)
    }
}

/// Lower Cholesky factor of a symmetric matrix, and whether it needed repair: on failure
/// it retries with diagonal jitter growing tenfold, and at last falls back to the square
/// roots of the diagonal magnitudes. Never NaN.
pub fn cholesky_guarded<const N: usize>(m: Matrix<N>) -> (Matrix<N>, bool) {
    let m = (m + m.transpose()) * 0.5;
    if let Some(c) = Cholesky::new(m) {
        return (c.l(), false);
    }
    let scale = m.diagonal().iter().map(|d| d.abs()).fold(1e-12, f64::max);
    let mut jitter = 1e-12 * scale;
    for _ in 0..12 {
        if let Some(c) = Cholesky::new(m + Matrix::<N>::identity() * jitter) {
            return (c.l(), true);
        }
        jitter *= 10.0;
    }
    (Matrix::<N>::from_diagonal(&m.diagonal().map(|d| d.abs().sqrt())), true)
}

/// Merwe scaled sigma-point weights.
#[derive(Debug, Clone, PartialEq)]
pub struct MerweWeights {
    pub alpha: f64,
    pub beta: f64,
    pub kappa: f64,
    /// lambda = alpha^2 (n + kappa) - n.
    pub lambda: f64,
    pub mean: Vec<f64>,
    pub covariance: Vec<f64>,
}

impl MerweWeights {
    pub fn new(n: usize, alpha: f64, beta: f64, kappa: f64) -> Self {
        let nf = n as f64;
        let lambda = alpha * alpha * (nf + kappa) - nf;
        let edge = 1.0 / (2.0 * (nf + lambda));
        let mut mean = vec![edge; 2 * n + 1];
        let mut covariance = mean.clone();
        mean[0] = lambda / (nf + lambda);
        covariance[0] = mean[0] + (1.0 - alpha * alpha + beta);
        Self { alpha, beta, kappa, lambda, mean, covariance }
    }
}

/// A UKF over an N-dimensional state in state space `S`.
#[derive(Debug, Clone)]
pub struct Ukf<S: StateSpace<N>, const N: usize> {
    pub x: Vector<N>,
    pub p: Matrix<N>,
    pub weights: MerweWeights,
    /// Cholesky factorisations that needed jitter.
    pub cholesky_repairs: u64,
    _space: std::marker::PhantomData<S>,
}

/// What an update saw.
#[derive(Debug, Clone, PartialEq)]
pub struct Innovation<const M: usize> {
    /// `z (-) z_predicted`.
    pub residual: SVector<f64, M>,
    pub covariance: SMatrix<f64, M, M>,
    /// Normalised innovation squared, `v' S^-1 v` (chi-square with M degrees of freedom).
    pub nis: f64,
}

impl<S: StateSpace<N>, const N: usize> Ukf<S, N> {
    pub fn new(x: Vector<N>, p: Matrix<N>, alpha: f64, beta: f64, kappa: f64) -> Self {
        Self {
            x,
            p,
            weights: MerweWeights::new(N, alpha, beta, kappa),
            cholesky_repairs: 0,
            _space: std::marker::PhantomData,
        }
    }

    /// The 2N + 1 sigma points of (x, P): x, then x (+) column k of sqrt((N + lambda) P), then (-).
    pub fn sigma_points(&mut self) -> Vec<Vector<N>> {
        let scaled = self.p * (N as f64 + self.weights.lambda);
        let l = self.factor(scaled);
        let mut points = Vec::with_capacity(2 * N + 1);
        points.push(self.x);
        for k in 0..N {
            points.push(S::add(&self.x, &l.column(k).into_owned()));
        }
        for k in 0..N {
            points.push(S::add(&self.x, &(-l.column(k).into_owned())));
        }
        points
    }

    fn factor(&mut self, m: Matrix<N>) -> Matrix<N> {
        let (l, repaired) = cholesky_guarded(m);
        self.cholesky_repairs += u64::from(repaired);
        l
    }

    /// Propagates sigma points through `f` and adds the process noise `q`.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] when `q` or a propagated point is not finite (state unchanged).
    pub fn predict(&mut self, f: impl Fn(&Vector<N>) -> Vector<N>, q: &Matrix<N>) -> Result<(), FilterError> {
        if let Some(v) = q.iter().find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "process noise", value: *v });
        }
        let points: Vec<Vector<N>> = self.sigma_points().iter().map(&f).collect();
        if let Some(v) = points.iter().flat_map(|p| p.iter()).find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "propagated state", value: *v });
        }
        let x = S::mean(&points, &self.weights.mean);
        let mut p = *q;
        for (point, w) in points.iter().zip(&self.weights.covariance) {
            let d = S::sub(point, &x);
            p += d * d.transpose() * *w;
        }
        self.x = x;
        self.p = (p + p.transpose()) * 0.5;
        Ok(())
    }

    /// Measurement update with `z = h(x) + v`, `v ~ N(0, r)`; `z_sub` is the measurement
    /// space's `(-)`. With `gate`, an innovation whose NIS exceeds it is rejected.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`], [`FilterError::Gated`], [`FilterError::SingularInnovation`];
    /// the state is unchanged.
    pub fn update<const M: usize>(
        &mut self,
        z: &SVector<f64, M>,
        h: impl Fn(&Vector<N>) -> SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
        z_sub: impl Fn(&SVector<f64, M>, &SVector<f64, M>) -> SVector<f64, M>,
        gate: Option<f64>,
    ) -> Result<Innovation<M>, FilterError> {
        if let Some(v) = z.iter().find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "measurement", value: *v });
        }
        if let Some(v) = r.iter().find(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite { what: "measurement noise", value: *v });
        }
        let points = self.sigma_points();
        let predicted: Vec<SVector<f64, M>> = points.iter().map(&h).collect();
        let reference = predicted[0];
        let z_hat =
            predicted.iter().zip(&self.weights.mean).fold(reference, |acc, (zi, w)| acc + z_sub(zi, &reference) * *w);
        let mut s = *r;
        let mut pxz = SMatrix::<f64, N, M>::zeros();
        for ((point, zi), w) in points.iter().zip(&predicted).zip(&self.weights.covariance) {
            let dz = z_sub(zi, &z_hat);
            s += dz * dz.transpose() * *w;
            pxz += S::sub(point, &self.x) * dz.transpose() * *w;
        }
        let s = (s + s.transpose()) * 0.5;
        let s_inv = s.try_inverse().ok_or(FilterError::SingularInnovation)?;
        let residual = z_sub(z, &z_hat);
        let nis = (residual.transpose() * s_inv * residual)[(0, 0)];
        if let Some(g) = gate
            && nis > g
        {
            return Err(FilterError::Gated { nis, gate: g });
        }
        let k = pxz * s_inv;
        self.x = S::add(&self.x, &(k * residual));
        let p = self.p - k * s * k.transpose();
        self.p = (p + p.transpose()) * 0.5;
        Ok(Innovation { residual, covariance: s, nis })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone)]
    struct Plain;
    impl StateSpace<2> for Plain {}

    #[test]
    fn weights_sum_to_one_and_match_merwe() {
        let w = MerweWeights::new(3, 1e-3, 2.0, 0.0);
        assert!((w.mean.iter().sum::<f64>() - 1.0).abs() < 1e-6);
        assert!((w.lambda - (1e-6 * 3.0 - 3.0)).abs() < 1e-15);
        assert!(w.mean[0] < -1e5, "centre weight {}", w.mean[0]);
    }

    /// On a linear system the UKF is the Kalman filter.
    #[test]
    fn linear_system_equals_the_kalman_filter() {
        let f = Matrix::<2>::new(1.0, 0.1, 0.0, 1.0);
        let q = Matrix::<2>::new(0.01, 0.0, 0.0, 0.02);
        let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
        let r = SMatrix::<f64, 1, 1>::new(0.5);
        let mut ukf = Ukf::<Plain, 2>::new(Vector::<2>::new(0.0, 1.0), Matrix::<2>::identity(), 0.5, 2.0, 1.0);
        let (mut x, mut p) = (Vector::<2>::new(0.0, 1.0), Matrix::<2>::identity());
        for k in 0..20 {
            ukf.predict(|s| f * s, &q).unwrap();
            x = f * x;
            p = f * p * f.transpose() + q;
            let z = SVector::<f64, 1>::new(0.1 * k as f64 + 0.3 * (k as f64).sin());
            ukf.update(&z, |s| h * s, &r, |a, b| a - b, None).unwrap();
            let s = h * p * h.transpose() + r;
            let kg = p * h.transpose() * s.try_inverse().unwrap();
            x += kg * (z - h * x);
            p -= kg * s * kg.transpose();
            assert!((ukf.x - x).norm() < 1e-9 && (ukf.p - p).norm() < 1e-9, "step {k}");
        }
    }

    #[test]
    fn bad_inputs_leave_the_state_alone() {
        let mut ukf = Ukf::<Plain, 2>::new(Vector::<2>::zeros(), Matrix::<2>::identity(), 1e-3, 2.0, 0.0);
        let before = (ukf.x, ukf.p);
        let z = SVector::<f64, 1>::new(f64::NAN);
        let err = ukf.update(&z, |s| SVector::<f64, 1>::new(s[0]), &SMatrix::<f64, 1, 1>::new(1.0), |a, b| a - b, None);
        assert!(matches!(err, Err(FilterError::NonFinite { what: "measurement", .. })));
        let err = ukf.update(
            &SVector::<f64, 1>::new(100.0),
            |s| SVector::<f64, 1>::new(s[0]),
            &SMatrix::<f64, 1, 1>::new(1.0),
            |a, b| a - b,
            Some(9.0),
        );
        assert!(matches!(err, Err(FilterError::Gated { .. })));
        assert_eq!((ukf.x, ukf.p), before);
    }

    #[test]
    fn an_indefinite_covariance_is_repaired_not_turned_into_nan() {
        let mut ukf = Ukf::<Plain, 2>::new(Vector::<2>::zeros(), Matrix::<2>::new(1.0, 2.0, 2.0, 1.0), 1e-3, 2.0, 0.0);
        let points = ukf.sigma_points();
        assert!(points.iter().all(|p| p.iter().all(|v| v.is_finite())));
        assert_eq!(ukf.cholesky_repairs, 1);
    }
}
