//! Core types of rascal-nav, shared by every domain crate: the costmap and its
//! grid geometry, grid cells, and the errors of building them.
//!
//! Conventions (see docs/architecture.md): SI units, world frame local ENU
//! (x east, y north), costmap cells row-major `(row, col)` with rows along +y
//! and columns along +x, cell values in the Nav2 convention (see [`cost`]).

pub mod costmap;
pub mod error;
pub mod geodesy;
pub mod messages;
pub mod params;
pub mod robot;
pub mod rotation;

pub use costmap::{Cell, Costmap, CostmapView, GridGeometry, cost};
pub use error::CoreError;
pub use geodesy::{EnuFrame, Geodetic};
pub use messages::{CmdVel, FixStatus, GpsFix, GroundTruth, Image, Imu, LaserScan, WheelEncoders};
pub use robot::RobotModel;
