//! Sensor models. Each owns a random stream seeded from the run's seed and its own
//! stream number, so adding or removing one sensor leaves the others' draws unchanged.

pub mod camera;
pub mod encoders;
pub mod gps;
pub mod imu;
pub mod lidar;
pub mod raycast;

use crate::terrain::splitmix;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// The random stream of one sensor (or the rover) for a run.
pub fn stream(seed: u64, id: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(splitmix(splitmix(seed) ^ id.wrapping_mul(0xA24B_AED4_963E_E407)))
}

/// Whether a fault that starts at `from_s` and lasts `for_s` is active at `t_s` (a fault
/// of no length is never active: every fault is off by default).
#[inline]
pub fn fault_active(t_s: f64, from_s: f64, for_s: f64) -> bool {
    for_s > 0.0 && t_s >= from_s && t_s < from_s + for_s
}

/// Stream numbers of the faults' own random draws: a run without faults draws exactly
/// what it drew before faults existed.
pub const FAULT_STREAM_LIDAR: u64 = 7;

/// Draws a standard normal.
#[inline]
pub fn normal<R: rand::Rng>(rng: &mut R) -> f64 {
    rng.sample(rand_distr::StandardNormal)
}
