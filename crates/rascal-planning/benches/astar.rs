//! Criterion benchmarks of the planner alone (the Python harness benches/planners.py
//! times it beside its peers).
use criterion::{Criterion, criterion_group, criterion_main};
use rascal_core::{Costmap, GridGeometry};
use rascal_planning::{AStar, PlannerConfig, Search};
use std::hint::black_box;

/// 1000 x 1000 cells of uniform random cost 0..=252 (seeded LCG).
fn uniform_random(n: usize) -> Costmap {
    let mut s = 12345u64;
    let cells = (0..n * n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 33) % 253) as u8
        })
        .collect();
    Costmap::from_cells(GridGeometry::new(n, n, 1.0, (0.0, 0.0)).unwrap(), cells).unwrap()
}

fn corner_to_corner(c: &mut Criterion) {
    let n = 1000;
    let map = uniform_random(n);
    let mut group = c.benchmark_group("corner_to_corner_1000");
    group.sample_size(20);
    for (name, search) in
        [("auto", Search::Auto), ("one_way", Search::OneWay), ("bidirectional", Search::Bidirectional)]
    {
        let config = PlannerConfig { search, ..Default::default() };
        let mut planner = AStar::new();
        group.bench_function(name, |b| {
            b.iter(|| planner.plan(&map.view(), (0, 0), (n as i64 - 1, n as i64 - 1), black_box(&config)).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, corner_to_corner);
criterion_main!(benches);
