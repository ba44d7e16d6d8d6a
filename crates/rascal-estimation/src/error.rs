use thiserror::Error;

/// Why a filter step was not applied. The state is unchanged in every case.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FilterError {
    /// A NaN or infinite input (measurement, noise, time step), named.
    #[error("{what} is not finite ({value})")]
    NonFinite { what: &'static str, value: f64 },
    /// The innovation failed its chi-square gate.
    #[error("measurement rejected by its gate: NIS {nis:.2} > {gate:.2}")]
    Gated { nis: f64, gate: f64 },
    /// The innovation covariance could not be inverted.
    #[error("innovation covariance is singular")]
    SingularInnovation,
    /// A time step was negative.
    #[error("time step {dt_s} s is negative")]
    NegativeTimeStep { dt_s: f64 },
}
