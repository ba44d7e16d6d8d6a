//! Corner-to-corner plan on a 1000 x 1000 grid of uniform random costs (for profiling).
use rascal_core::{Costmap, GridGeometry};
use rascal_planning::{PlannerConfig, plan};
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
    let config = PlannerConfig::default();
    for _ in 0..10 {
        let t = Instant::now();
        let p = plan(&map.view(), (0, 0), (n as i64 - 1, n as i64 - 1), &config).unwrap();
println!("{:.1} ms, {} expansions, cost {:.3}", t.elapsed().as_secs_f64() * 1e3, p.expansions, p.cost);
    }
}
