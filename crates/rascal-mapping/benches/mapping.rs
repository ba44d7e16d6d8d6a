//! One full tilt sweep of the simulated rock yard (the servo at 14 deg/s, so a 6.4 s
//! cycle of 258 scans and over 100,000 returns within the mapped 12 m) -> assembled
//! points -> terrain -> fused into a 60 x 60 m global map and re-inflated: the time the
//! Scan state waits for its costmap. Also the inflation of a 1000 x 1000 map on its own
//! (compared with scipy in benches/mapping.py).
//!
//!     cargo bench -p rascal-mapping --bench mapping
use criterion::{Criterion, criterion_group, criterion_main};
use rascal_core::{CmdVel, GridGeometry, LaserScan};
use rascal_mapping::{GlobalMap, Inflation, MappingConfig, Mount, Pose3, Scan, Tilt, assemble, terrain};
use rascal_sim::{ScenarioConfig, SimMessage, Simulator};
use std::hint::black_box;

struct Recorded {
    scans: Vec<LaserScan>,
    tilts: Vec<Tilt>,
    poses: Vec<Pose3>,
    mount: Mount,
}

/// The rover turning slowly in place for one tilt cycle.
fn record() -> Recorded {
    let mut config = ScenarioConfig::default();
    config.lidar.tilt_rate_dps = 14.0;
    let cycle = 2.0 * (config.lidar.tilt_max_deg - config.lidar.tilt_min_deg) / config.lidar.tilt_rate_dps;
    let mount = Mount {
        mount_x_m: config.lidar.mount_x_m,
        mount_z_m: config.lidar.mount_z_m,
        offset_z_m: config.lidar.offset_z_m,
    };
    let mut sim = Simulator::new(config, 1).expect("default scenario");
    sim.command(CmdVel { v_mps: 0.0, omega_radps: 0.1 });
    let (mut scans, mut poses) = (Vec::new(), Vec::new());
    sim.run_until(cycle, &mut |m| match m {
        SimMessage::Scan(s) if s.t_s < cycle - 1e-9 => scans.push(s),
        SimMessage::Truth(t) => poses.push(Pose3 {
            t_s: t.t_s,
            x: t.position[0],
            y: t.position[1],
            z: t.position[2],
            roll: t.rpy[0],
            pitch: t.rpy[1],
            yaw: t.rpy[2],
        }),
        _ => {}
    });
    // Scans within the truth stream only: the last may come after the last pose.
    let last_pose = poses.last().map_or(0.0, |p: &Pose3| p.t_s);
    scans.retain(|s| s.t_s <= last_pose);
    let tilts = scans.iter().map(|s| Tilt { t_s: s.t_s, tilt_rad: s.tilt_rad }).collect();
    Recorded { scans, tilts, poses, mount }
}

fn views(r: &Recorded) -> Vec<Scan<'_>> {
    r.scans
        .iter()
        .map(|s| Scan {
            t_s: s.t_s,
            angle_min: s.angle_min,
            angle_increment: s.angle_increment,
            range_min: s.range_min,
            range_max: s.range_max,
            ranges: &s.ranges,
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let r = record();
    let config = MappingConfig::default();
    let scans = views(&r);
    let sweep = assemble(&scans, &r.tilts, &r.poses, &r.mount, config.max_range_m).unwrap();
    let grid = GridGeometry::new(600, 600, 0.1, (-30.0, -30.0)).unwrap();
    eprintln!("{} scans, {} points", scans.len(), sweep.points.len());
    let mut g = c.benchmark_group("sweep");
    g.sample_size(30);
    let range = config.max_range_m;
    g.bench_function("assemble", |b| {
        b.iter(|| assemble(black_box(&scans), &r.tilts, &r.poses, &r.mount, range).unwrap())
    });
    let n = (2.0 * range / 0.1).ceil() as usize + 4;
    let window = GridGeometry::new(n, n, 0.1, (-range - 0.2, -range - 0.2)).unwrap();
    g.bench_function("terrain", |b| b.iter(|| terrain::build(black_box(&sweep), window, &config)));
    g.bench_function("terrain+fuse+inflate", |b| {
        let mut map = GlobalMap::new(grid, config.clone()).unwrap();
        b.iter(|| map.integrate(black_box(&sweep)))
    });
    g.bench_function("assemble+terrain+fuse+inflate", |b| {
        let mut map = GlobalMap::new(grid, config.clone()).unwrap();
        b.iter(|| {
            let sweep = assemble(black_box(&scans), &r.tilts, &r.poses, &r.mount, range).unwrap();
            map.integrate(&sweep)
        })
    });
    g.finish();
    let inflation = Inflation::new(0.1, 0.3, 0.75, 10.0);
    let mut seed = 7u64;
    let cells: Vec<u8> = (0..1_000_000)
        .map(|_| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            if (seed >> 33) % 100 < 2 { 254 } else { ((seed >> 40) % 200) as u8 }
        })
        .collect();
    c.bench_function("inflate 1000x1000, 2% lethal", |b| b.iter(|| inflation.inflate(black_box(&cells), 1000)));
}

criterion_group!(benches, bench);
criterion_main!(benches);
