//! Corner-to-corner plan on a 1000 x 1000 grid of uniform random costs, timed
//! (min and median of 15 runs): a quick loop for profiling the planner.
use rascal_core::{Costmap, GridGeometry};
use rascal_planning::{AStar, PlannerConfig};
use std::time::Instant;

fn main() {
    let n = 1000;
    let mut s = 12345u64;
    let cells = (0..n * n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 33) % 253) as u8
        })
        .collect();
    let map = Costmap::from_cells(GridGeometry::new(n, n, 1.0, (0.0, 0.0)).unwrap(), cells).unwrap();
    let threads = std::env::var("THREADS").ok().and_then(|t| t.parse().ok()).unwrap_or(2);
    let config = PlannerConfig { threads, ..Default::default() };
    let mut times = Vec::new();
    let mut planner = AStar::new();
    let mut last = None;
    for _ in 0..std::env::var("RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(15) {
        let t = Instant::now();
        last = Some(planner.plan(&map.view(), (0, 0), (n as i64 - 1, n as i64 - 1), &config).unwrap());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let p = last.unwrap();
    println!(
        "min {:.1} ms, median {:.1} ms, {} expansions, cost {:.3}",
        times[0],
        times[times.len() / 2],
        p.expansions,
        p.cost
    );
}
