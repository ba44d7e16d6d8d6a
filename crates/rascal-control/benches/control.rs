//! One rollout cycle with 20 x 20 samples over a 1.7 s horizon on a 20 x 20 m costmap
//! with rocks (issue 6: at most 2 ms).
//!
//!     cargo bench -p rascal-control --bench control
use criterion::{Criterion, criterion_group, criterion_main};
use rascal_control::{Goal, Pose2, RolloutConfig, RolloutController, Velocity};
use rascal_core::{CostmapView, GridGeometry};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let g = GridGeometry::new(200, 200, 0.1, (-10.0, -10.0)).unwrap();
    let mut cells = vec![10u8; g.len()];
    for (cx, cy) in [(3.0f64, 0.6f64), (5.0, -1.0), (7.0, 1.0)] {
        for r in 0..g.rows {
            for col in 0..g.cols {
                let (x, y) = g.cell_to_world(rascal_core::Cell::new(r, col));
                let d = (x - cx).hypot(y - cy);
                if d < 0.3 {
                    cells[r * g.cols + col] = 254;
                } else if d < 0.6 {
                    cells[r * g.cols + col] = 200;
                }
            }
        }
    }
    let view = CostmapView::new(g, &cells).unwrap();
    let path: Vec<(f64, f64)> = (0..100).map(|k| (k as f64 * 0.09, 0.0)).collect();
    let goal = Goal { x: 9.0, y: 0.0, heading: None };
    let mut controller = RolloutController::new(RolloutConfig::default());
    let (pose, vel) = (Pose2 { x: 0.0, y: 0.0, heading: 0.1 }, Velocity { v: 0.3, omega: 0.0 });
    c.bench_function("rollout 20x20, 1.7 s", |b| {
        b.iter(|| controller.compute(black_box(pose), vel, &path, goal, &view).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
