//! Simulated time per wall-clock second with every sensor on (LIDAR and camera
//! included), on one core, driving a lawn-mower pattern over the default rock yard.
//! Prints the speed factor and LIDAR rays per second.
//!
//!     cargo bench -p rascal-sim --bench sim_speed [-- SIM_SECONDS]
use rascal_core::CmdVel;
use rascal_sim::{ScenarioConfig, SimMessage, Simulator};
use std::time::Instant;

fn main() {
    let sim_seconds: f64 = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(3600.0);
    let build = Instant::now();
    let mut sim = Simulator::new(ScenarioConfig::default(), 1).expect("default scenario");
    let build_s = build.elapsed().as_secs_f64();
    let (mut scans, mut images, mut events) = (0u64, 0u64, 0u64);
    let start = Instant::now();
    let mut t = 0.0;
    let mut backing_until = f64::NEG_INFINITY;
    while t < sim_seconds {
        // Lawn-mower: 16 s straight, 6 s turning, alternating sides; after a collision,
        // 3 s backing away while turning.
        let leg = (t / 22.0) as u64;
        let turning = t % 22.0 > 16.0;
        let omega = if turning { if leg.is_multiple_of(2) { 0.5 } else { -0.5 } } else { 0.0 };
        let cmd = if t < backing_until {
            CmdVel { v_mps: -0.3, omega_radps: 0.6 }
        } else {
            CmdVel { v_mps: 0.4, omega_radps: omega }
        };
        sim.command(cmd);
        t += 0.1;
        let mut hit = false;
        sim.run_until(t, &mut |m| match m {
            SimMessage::Scan(_) => scans += 1,
            SimMessage::Image(_) => images += 1,
            SimMessage::Event(_) => {
                events += 1;
                hit = true;
            }
            _ => {}
        });
        if hit {
            backing_until = t + 3.0;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "simulated {sim_seconds:.0} s in {wall:.2} s (world built in {build_s:.2} s): {:.1}x real time; \
         {scans} scans, {images} images, {events} events, {:.0} m driven; {:.2} M LIDAR rays/s",
        sim_seconds / wall,
        sim.odometer_m,
        sim.lidar.rays_cast as f64 / wall / 1e6
    );
}
