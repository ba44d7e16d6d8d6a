//! The simulated rock yard: terrain, rocks and craters, a skid-steer rover resting on
//! the ground, and seeded sensor models (IMU, wheel encoders, GPS, tilting LIDAR,
//! camera) at the paper's rates. Depends on rascal-core only; no I/O.

pub mod config;
pub mod rover;
pub mod sensors;
pub mod sim;
pub mod terrain;
pub mod world;

pub use config::ScenarioConfig;
pub use sim::{SimMessage, Simulator};
pub use world::{Crater, Rock, RockColour, World};
