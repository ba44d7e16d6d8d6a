//! Grid planning on Nav2-convention costmaps.
//!
//! The paper's planner: "An efficient implementation of the AStar search
//! algorithm is used for this purpose. Euclidean distance is used as the
//! heuristic. The implementation was done in C++ using a priority queue to
//! efficiently sort the states." ([`astar`]). Its output can be shortened by
//! line of sight without raising its cost ([`shorten`]).

pub mod astar;
pub mod error;
pub mod model;
pub mod queue;
pub mod shorten;

pub use astar::{AStar, Plan, plan};
pub use error::PlanError;
pub use model::{CostModel, PlannerConfig, Search};
pub use shorten::{ShortenedPath, shorten_path};
