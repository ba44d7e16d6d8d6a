//! Analytic scenes swept by a simulated tilting LIDAR (rays cast against exact surfaces):
//! a plane at a known tilt gives only ground, a box gives lethal cells exactly under it, a
//! ramp the expected slope cost, a pit a negative obstacle.

use rascal_core::GridGeometry;
use rascal_core::costmap::cost;
use rascal_mapping::{CellClass, GlobalMap, MappingConfig, Mount, Pose3, Scan, Tilt, assemble, terrain};

const MOUNT: Mount = Mount { mount_x_m: 0.35, mount_z_m: 0.45, offset_z_m: 0.05 };

/// A scene: a ground height function and boxes (x0, x1, y0, y1, top).
struct Scene {
    ground: Box<dyn Fn(f64, f64) -> f64>,
    boxes: Vec<[f64; 5]>,
}

impl Scene {
    fn solid(&self, x: f64, y: f64, z: f64) -> bool {
        z <= (self.ground)(x, y)
            || self.boxes.iter().any(|b| x >= b[0] && x <= b[1] && y >= b[2] && y <= b[3] && z <= b[4])
    }

    /// First hit along o + t d, t <= max (marching, then bisection).
    fn cast(&self, o: [f64; 3], d: [f64; 3], max: f64) -> Option<f64> {
        let at = |t: f64| self.solid(o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]);
        let step = 0.01;
        let mut t = 0.0;
        while t < max {
            let next = t + step;
            if at(next) {
                let (mut lo, mut hi) = (t, next);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    if at(mid) { hi = mid } else { lo = mid }
                }
                return Some(hi);
            }
            t = next;
        }
        None
    }
}

/// One full tilt cycle (-10 .. 35 .. -10 deg at 0.75 deg per scan) from a robot at the
/// origin facing +x, resting on the ground at z = `ground(0, 0)`.
fn sweep(scene: &Scene, config: &MappingConfig) -> rascal_mapping::Sweep {
    let z = (scene.ground)(0.0, 0.0);
    let pose = Pose3 { t_s: 0.0, x: 0.0, y: 0.0, z, roll: 0.0, pitch: 0.0, yaw: 0.0 };
    let poses = [pose, Pose3 { t_s: 10.0, ..pose }];
    let tilts_deg: Vec<f64> =
        (0..=60).map(|k| -10.0 + 0.75 * k as f64).chain((1..60).map(|k| 35.0 - 0.75 * k as f64)).collect();
    let (angle_min, increment, count) = (-135f64.to_radians(), 0.25f64.to_radians(), 1081);
    let mut tilts = Vec::new();
    let mut all_ranges = Vec::new();
    for (k, &deg) in tilts_deg.iter().enumerate() {
        let tilt = deg.to_radians();
        let t = k as f64 * 0.025;
        tilts.push(Tilt { t_s: t, tilt_rad: tilt });
        let (origin, r) = MOUNT.pose(&pose, tilt);
        let ranges: Vec<f32> = (0..count)
            .map(|i| {
                let (s, c) = (angle_min + i as f64 * increment).sin_cos();
                let d = [r[0][0] * c + r[0][1] * s, r[1][0] * c + r[1][1] * s, r[2][0] * c + r[2][1] * s];
                scene.cast(origin, d, config.max_range_m * 1.2).map_or(f32::INFINITY, |t| t as f32)
            })
            .collect();
        all_ranges.push((t, ranges));
    }
    let scans: Vec<Scan<'_>> = all_ranges
        .iter()
        .map(|(t, ranges)| Scan {
            t_s: *t,
            angle_min,
            angle_increment: increment,
            range_min: 0.1,
            range_max: 30.0,
            ranges,
        })
        .collect();
    assemble(&scans, &tilts, &poses, &MOUNT, config.max_range_m).unwrap()
}

fn config() -> MappingConfig {
    // (The scenes' robot pose is on the ground itself.)
    MappingConfig { max_range_m: 8.0, base_height_m: 0.0, ..MappingConfig::default() }
}

fn geometry() -> GridGeometry {
    GridGeometry::new(160, 160, 0.1, (-8.0, -8.0)).unwrap()
}

fn build(scene: &Scene) -> rascal_mapping::Terrain {
    let c = config();
    terrain::build(&sweep(scene, &c), geometry(), &c)
}

fn count(t: &rascal_mapping::Terrain, f: impl Fn(CellClass) -> bool) -> usize {
    t.class.iter().filter(|&&c| f(c)).count()
}

#[test]
fn flat_ground_at_any_tilt_is_only_ground() {
    let t = build(&Scene { ground: Box::new(|_, _| 0.0), boxes: vec![] });
    let ground = count(&t, |c| c == CellClass::Ground);
    assert!(ground > 5000, "{ground} ground cells");
    // Within 4 m every cell is seen (the tilt steps' gaps are filled by the rays over them).
    let g = t.geometry;
    let near_unknown = (0..t.class.len())
        .filter(|&i| {
            let (x, y) = g.cell_to_world(g.cell(i));
            x > 1.3 && x.hypot(y) < 4.0 && y.abs() < x && t.class[i] == CellClass::Unknown
        })
        .count();
    assert_eq!(near_unknown, 0);
    assert_eq!(count(&t, CellClass::is_lethal), 0);
    let worst = t.cost.iter().filter(|&&c| c != cost::UNKNOWN).max().copied().unwrap();
    assert!(worst <= 5, "flat ground costs up to {worst}");
}

#[test]
fn a_box_taller_than_the_clearance_is_lethal_exactly_under_it() {
    // 0.3 m tall, 0.6 x 0.6 m, 3 m ahead, its sides on cell boundaries.
    let b = [3.0, 3.6, -0.3, 0.3, 0.3];
    let t = build(&Scene { ground: Box::new(|_, _| 0.0), boxes: vec![b] });
    let g = t.geometry;
    for (i, &class) in t.class.iter().enumerate() {
        let (x, y) = g.cell_to_world(g.cell(i));
        let under = x > b[0] && x < b[1] && y > b[2] && y < b[3];
        if class.is_lethal() {
            assert!(under, "lethal cell at ({x:.2}, {y:.2}) is not under the box");
        } else if under && t.hits[i] > 0 {
            panic!("cell ({x:.2}, {y:.2}) under the box was seen but is {class:?}");
        }
    }
    // Its front face is seen (the top is above every ray that clears the front edge): the
    // whole front row of cells is lethal; the cells behind it are in its shadow.
    for k in 0..6 {
        let cell = g.world_to_cell(3.05, -0.25 + 0.1 * k as f64).unwrap();
        assert_eq!(t.class[g.index(cell)], CellClass::Obstacle, "front cell {k}");
    }
}

#[test]
fn a_ramp_costs_its_slope_and_too_steep_a_ramp_is_lethal() {
    let c = config();
    for (deg, lethal) in [(12.0f64, false), (28.0, true)] {
        let tan = deg.to_radians().tan();
        let t =
            build(&Scene { ground: Box::new(move |x, _| if x > 2.0 { (x - 2.0) * tan } else { 0.0 }), boxes: vec![] });
        let g = t.geometry;
        // Cells well inside the ramp (away from its foot) within 5 m.
        let on_ramp: Vec<usize> = (0..t.class.len())
            .filter(|&i| {
                let (x, y) = g.cell_to_world(g.cell(i));
                x > 2.6 && x < 4.5 && y.abs() < 1.5 && t.hits[i] > 0
            })
            .collect();
        assert!(on_ramp.len() > 100, "{deg} deg: {} cells seen on the ramp", on_ramp.len());
        let slope: Vec<f32> = on_ramp.iter().map(|&i| t.slope_rad[i].to_degrees()).collect();
        let mean = slope.iter().sum::<f32>() / slope.len() as f32;
        assert!((f64::from(mean) - deg).abs() < 1.0, "{deg} deg ramp measured {mean} deg");
        let lethal_share = on_ramp.iter().filter(|&&i| t.class[i].is_lethal()).count() as f64 / on_ramp.len() as f64;
        if lethal {
            assert!(lethal_share > 0.95, "{deg} deg: {lethal_share}");
        } else {
            let expected = 1.0 + 251.0 * (deg / c.max_slope_deg).powi(2);
            let costs: Vec<f64> = on_ramp.iter().map(|&i| f64::from(t.cost[i])).collect();
            let mean = costs.iter().sum::<f64>() / costs.len() as f64;
            assert!(
                lethal_share == 0.0 && (mean - expected).abs() < 8.0,
                "{deg} deg: cost {mean}, expected {expected}"
            );
        }
    }
}

#[test]
fn a_pit_is_a_negative_obstacle() {
    // 1.2 m across, 0.5 m deep, its near edge 2.5 m ahead. The near wall is never seen;
    // rays that clear the near edge land on the far wall, below the ground around it.
    let pit = |x: f64, y: f64| if (2.5..3.7).contains(&x) && y.abs() < 0.6 { -0.5 } else { 0.0 };
    let t = build(&Scene { ground: Box::new(pit), boxes: vec![] });
    let g = t.geometry;
    let lethal: Vec<(f64, f64, CellClass)> = (0..t.class.len())
        .filter(|&i| t.class[i].is_lethal())
        .map(|i| {
            let (x, y) = g.cell_to_world(g.cell(i));
            (x, y, t.class[i])
        })
        .collect();
    let negative = lethal.iter().filter(|c| c.2 == CellClass::Negative).count();
    assert!(negative >= 6, "{negative} negative cells");
    // Every lethal cell is at the pit (its wall cells, one cell of slack).
    for &(x, y, class) in &lethal {
        assert!((2.4..3.85).contains(&x) && y.abs() < 0.75, "{class:?} cell at ({x:.2}, {y:.2})");
    }
    // Inside the pit (more than a cell in from its edges: a ray grazing a side wall's top
    // leaves its edge cells ambiguous), nothing was taken for ground.
    for i in 0..t.class.len() {
        let (x, y) = g.cell_to_world(g.cell(i));
        if (2.65..3.6).contains(&x) && y.abs() < 0.4 {
            assert_ne!(t.class[i], CellClass::Ground, "pit cell ({x:.2}, {y:.2}) taken for ground");
        }
    }
}

#[test]
fn the_global_map_keeps_obstacles_and_forgets_a_spurious_return() {
    let c = config();
    let mut map = GlobalMap::new(geometry(), c.clone()).unwrap();
    let scene = Scene { ground: Box::new(|_, _| 0.0), boxes: vec![[3.0, 3.6, -0.3, 0.3, 0.3]] };
    let real = sweep(&scene, &c);
    map.integrate(&real).unwrap();
    let g = map.geometry;
    let box_cell = g.index(g.world_to_cell(3.05, 0.05).unwrap());
    assert_eq!(map.base()[box_cell], cost::LETHAL);
    assert_eq!(map.costmap()[g.index(g.world_to_cell(2.85, 0.05).unwrap())], cost::INSCRIBED);
    // A spurious return 0.5 m above open ground at (2, 2): lethal after that sweep only.
    let mut spurious = real.clone();
    spurious.points.push([2.05, 2.05, 0.5]);
    spurious.scan_of.push(0);
    spurious.ray_of.push(1);
    map.integrate(&spurious).unwrap();
    let ghost = g.index(g.world_to_cell(2.05, 2.05).unwrap());
    assert_eq!(map.base()[ghost], cost::LETHAL);
    map.integrate(&real).unwrap();
    assert_ne!(map.base()[ghost], cost::LETHAL);
    // A sweep that does not see the box (only the left of the scene) leaves it lethal.
    let mut left = real.clone();
    let keep: Vec<usize> = (0..left.points.len()).filter(|&i| left.points[i][1] > 1.0).collect();
    left.points = keep.iter().map(|&i| real.points[i]).collect();
    left.scan_of = keep.iter().map(|&i| real.scan_of[i]).collect();
    left.ray_of = keep.iter().map(|&i| real.ray_of[i]).collect();
    map.integrate(&left).unwrap();
    assert_eq!(map.base()[box_cell], cost::LETHAL);
    assert_eq!(map.sweeps, 4);
}

/// The points of `sweep` that `keep` (by position).
fn part_of(sweep: &rascal_mapping::Sweep, keep: impl Fn([f32; 3]) -> bool) -> rascal_mapping::Sweep {
    let mut part = sweep.clone();
    let kept: Vec<usize> = (0..sweep.points.len()).filter(|&i| keep(sweep.points[i])).collect();
    part.points = kept.iter().map(|&i| sweep.points[i]).collect();
    part.scan_of = kept.iter().map(|&i| sweep.scan_of[i]).collect();
    part.ray_of = kept.iter().map(|&i| sweep.ray_of[i]).collect();
    part
}

#[test]
fn a_ledge_seen_from_its_top_and_its_foot_by_different_sweeps_is_lethal_at_its_top() {
    // The robot on a 0.6 m high shelf that ends 2 m ahead. One sweep sees only the shelf,
    // the next only the ground below it: level ground each, a 0.6 m step together.
    let shelf = |x: f64, _: f64| if x < 2.0 { 0.6 } else { 0.0 };
    let c = config();
    let from_top = sweep(&Scene { ground: Box::new(shelf), boxes: vec![] }, &c);
    // (From the shelf its foot is in its shadow: the foot as seen from below it.)
    let from_below = sweep(&Scene { ground: Box::new(|_, _| 0.0), boxes: vec![] }, &c);
    let (top, foot) = (part_of(&from_top, |p| p[0] < 2.0), part_of(&from_below, |p| p[0] >= 2.0));
    let lethal_at = |map: &GlobalMap| -> Vec<(f64, f64)> {
        let g = map.geometry;
        (0..g.len()).filter(|&i| map.base()[i] == cost::LETHAL).map(|i| g.cell_to_world(g.cell(i))).collect()
    };
    let mut map = GlobalMap::new(geometry(), c.clone()).unwrap();
    map.integrate(&top).unwrap();
    assert!(lethal_at(&map).is_empty(), "the shelf alone: {:?}", lethal_at(&map));
    map.integrate(&foot).unwrap();
    let g = map.geometry;
    let lethal = lethal_at(&map);
    // The shelf's last cells ahead (within the ledge reach, 4 m, of the sensor) ...
    let edge: Vec<_> = lethal.iter().filter(|(x, y)| (1.85..2.0).contains(x) && y.abs() < 3.0).collect();
    assert!(edge.len() >= 40, "{} edge cells lethal of {lethal:?}", edge.len());
    let classes = map.classes();
    let edge_cell = g.index(g.world_to_cell(1.95, 0.05).unwrap());
    assert_eq!(classes[edge_cell], CellClass::Negative);
    // ... and nothing else: not the ground at its foot, not the shelf farther back.
    for &(x, y) in &lethal {
        assert!((1.85..2.0).contains(&x) && (x.hypot(y) < 4.2), "lethal cell at ({x:.2}, {y:.2})");
    }
    // A sweep that sees the shelf level with the ground beyond it: the ledge is gone.
    map.integrate(&from_below).unwrap();
    assert!(lethal_at(&map).is_empty(), "after the level sweep: {:?}", lethal_at(&map));
    // A step under ledge_step_m (0.35 m) is left to the sweeps that see its face.
    let low = |x: f64, _: f64| if x < 2.0 { 0.2 } else { 0.0 };
    let low_top = part_of(&sweep(&Scene { ground: Box::new(low), boxes: vec![] }, &c), |p| p[0] < 2.0);
    let mut map = GlobalMap::new(geometry(), c.clone()).unwrap();
    map.integrate(&low_top).unwrap();
    map.integrate(&foot).unwrap();
    assert!(lethal_at(&map).is_empty(), "a 0.2 m step: {:?}", lethal_at(&map));
    // Beyond the reach, a ledge is not looked for (the heights there carry the attitude's error).
    let near = MappingConfig { ledge_reach_m: 1.5, ..c.clone() };
    let mut map = GlobalMap::new(geometry(), near).unwrap();
    map.integrate(&top).unwrap();
    map.integrate(&foot).unwrap();
    assert!(lethal_at(&map).is_empty(), "reach 1.5 m: {:?}", lethal_at(&map));
}

#[test]
fn the_ledge_check_adds_no_lethal_cell_on_a_steep_but_traversable_slope() {
    let c = config();
    let tan = 19f64.to_radians().tan();
    let scene = Scene { ground: Box::new(move |x, _| if x > 1.0 { (x - 1.0) * tan } else { 0.0 }), boxes: vec![] };
    let swept = sweep(&scene, &c);
    let lethal = |reach: f64| {
        let mut map = GlobalMap::new(geometry(), MappingConfig { ledge_reach_m: reach, ..c.clone() }).unwrap();
        map.integrate(&swept).unwrap();
        map.integrate(&swept).unwrap();
        map.base().iter().filter(|&&b| b == cost::LETHAL).count()
    };
    assert_eq!(lethal(c.ledge_reach_m), lethal(0.0));
}

#[test]
fn the_blind_zone_in_front_is_assumed_only_when_the_ground_beyond_it_is_level() {
    // Cells in front of the robot (the origin, facing +x) that no ray can reach: from its
    // front at 0.45 m to 1.0 m ahead, across its width.
    let blind = |t: &rascal_mapping::Terrain| -> (usize, usize) {
        let g = t.geometry;
        let (mut unseen, mut assumed) = (0, 0);
        for i in 0..t.class.len() {
            let (x, y) = g.cell_to_world(g.cell(i));
            if (0.45..1.0).contains(&x) && y.abs() < 0.3 && t.class[i] == CellClass::Unknown {
                unseen += 1;
                assumed += usize::from(t.assumed[i] != cost::UNKNOWN);
            }
        }
        (unseen, assumed)
    };
    let flat = build(&Scene { ground: Box::new(|_, _| 0.0), boxes: vec![] });
    let (unseen, assumed) = blind(&flat);
    assert!(unseen > 20 && assumed == unseen, "flat: {assumed} of {unseen} unseen cells assumed");
    // Flat ground beyond it costs what flat ground costs.
    assert!(flat.assumed.iter().filter(|&&c| c != cost::UNKNOWN).all(|&c| c <= 5));
    // A ledge 0.8 m ahead, 0.5 m down: the nearest ground the rays reach is far below the
    // robot's, and nothing in front of it is assumed.
    let ledge = build(&Scene { ground: Box::new(|x, _| if x > 0.8 { -0.5 } else { 0.0 }), boxes: vec![] });
    let (unseen, assumed) = blind(&ledge);
    assert!(unseen > 20 && assumed == 0, "ledge: {assumed} of {unseen} unseen cells assumed");
}
