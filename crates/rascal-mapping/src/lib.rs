//! Mapping: tilting-LIDAR sweeps -> 3D points in the world frame (`sweep`) -> ground,
//! obstacles, slopes and negative obstacles per cell (`terrain`, `dropoff`, `raytrace`)
//! -> a Nav2-convention costmap inflated by the footprint (`inflate`) -> a global map that
//! persists as the robot moves (`global`). No I/O.

pub mod config;
pub mod dropoff;
pub mod error;
pub mod global;
pub mod inflate;
pub mod morphology;
pub mod raytrace;
pub mod sweep;
pub mod terrain;

pub use config::MappingConfig;
pub use error::MappingError;
pub use global::{GlobalMap, Update};
pub use inflate::Inflation;
pub use sweep::{Mount, Pose3, Scan, Sweep, Tilt, assemble};
pub use terrain::{CellClass, Terrain};
