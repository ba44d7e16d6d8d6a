//! Control: the robot's follower of a planned path, which the paper left unbuilt.
//! `rollout` samples velocities within the dynamic window, simulates each over a short
//! horizon with the rover's motion model, rejects any whose footprint touches a lethal
//! cell and scores the rest with the critics of `critics/` (one per file), in the manner
//! of ROS base_local_planner and Nav2 DWB; `pursuit` is regulated pure pursuit, the
//! second choice. No I/O.

pub mod config;
pub mod critics;
pub mod footprint;
pub mod guard;
pub mod pursuit;
pub mod rollout;
pub mod trajectory;

pub use config::{PursuitConfig, RolloutConfig};
pub use guard::{Guard, GuardConfig};
pub use rollout::{Decision, Goal, RolloutController};
pub use trajectory::{Pose2, Trajectory, Velocity};
