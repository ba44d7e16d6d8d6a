//! State estimation: UKF machinery generic over the state size, and the paper's pose
//! UKF over `[x, y, heading]` (Algorithm 1), and the paper's unscented particle filter.
//! No I/O.

pub mod attitude;
pub mod error;
pub mod filter;
pub mod merge;
pub mod odometry;
pub mod pipeline;
pub mod plausible;
pub mod pose;
pub mod standstill;
pub mod ukf;
pub mod upf;

pub use attitude::{AttitudeConfig, AttitudeUkf};
pub use error::FilterError;
pub use pose::{PoseUkf, PoseUkfConfig};
pub use ukf::{MerweWeights, StateSpace, Ukf};
pub use upf::{Upf, UpfConfig};
