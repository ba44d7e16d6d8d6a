use thiserror::Error;

/// Why a mapping step refused its input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MappingError {
    /// A scan's time lies outside the poses or tilts given to place it.
    #[error("scan at t = {t_s} s is outside the {what} stream ({from_s} .. {to_s} s)")]
    OutsideStream { t_s: f64, what: &'static str, from_s: f64, to_s: f64 },
    /// A stream to interpolate was empty or not increasing in time.
    #[error("{what} stream: {problem}")]
    BadStream { what: &'static str, problem: String },
    /// A geometry or configuration value that cannot work, named.
    #[error("{what}: {problem}")]
    Invalid { what: &'static str, problem: String },
}
