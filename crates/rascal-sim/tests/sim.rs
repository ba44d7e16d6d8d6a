use rascal_core::params::{ParamError, ParamValue, Params};
use rascal_core::{CmdVel, FixStatus, Geodetic};
use rascal_sim::config::ScenarioConfig;
use rascal_sim::rover::RoverEvent;
use rascal_sim::terrain::Heightmap;
use rascal_sim::world::{RockColour, World, make_rock};
use rascal_sim::{SimMessage, Simulator};

fn small() -> ScenarioConfig {
    let mut c = ScenarioConfig::default();
    c.world.size_m = 30.0;
    c.world.rocks = 20;
    c
}

/// `small()` without the LIDAR and the camera (fast, for tests of the other sensors).
fn blind() -> ScenarioConfig {
    let mut c = small();
    c.lidar.enabled = false;
    c.camera.enabled = false;
    c
}

/// `small()` with only the LIDAR, noiseless, its servo parked at `tilt_deg`.
fn fixed_lidar(tilt_deg: f64) -> ScenarioConfig {
    let mut c = small();
    c.camera.enabled = false;
    c.lidar.range_noise_m = 0.0;
    c.lidar.tilt_rate_dps = 0.0;
    c.lidar.tilt_min_deg = tilt_deg;
    c.lidar.tilt_max_deg = tilt_deg;
    c
}

/// The first scan of a fresh run.
fn first_scan(sim: &mut Simulator) -> rascal_core::LaserScan {
    run(sim, 0.0).into_iter().find_map(|m| if let SimMessage::Scan(s) = m { Some(s) } else { None }).unwrap()
}

fn flat_world(size: f64, rocks: &[(f64, f64, f64, RockColour)]) -> World {
    let cells = (size / 0.1) as usize;
    let terrain = Heightmap::from_fn((-size / 2.0, -size / 2.0), 0.1, cells, cells, |_, _| 0.0);
    let rocks = rocks.iter().enumerate().map(|(i, &(x, y, r, c))| make_rock(&terrain, i, x, y, r, c, 1)).collect();
    World::assemble(terrain, rocks, vec![])
}

fn run(sim: &mut Simulator, t: f64) -> Vec<SimMessage> {
    let mut out = Vec::new();
    sim.run_until(t, &mut |m| out.push(m));
    out
}

#[test]
fn message_rates_are_exact() {
    let mut sim = Simulator::new(small(), 1).unwrap();
    let msgs = run(&mut sim, 2.0);
    let times = |f: fn(&SimMessage) -> Option<f64>| msgs.iter().filter_map(f).collect::<Vec<_>>();
    let imu = times(|m| if let SimMessage::Imu(i) = m { Some(i.t_s) } else { None });
    let wheels = times(|m| if let SimMessage::Wheels(w) = m { Some(w.t_s) } else { None });
    let gps = times(|m| if let SimMessage::Gps(g) = m { Some(g.t_s) } else { None });
    let scans = times(|m| if let SimMessage::Scan(s) = m { Some(s.t_s) } else { None });
    let images = times(|m| if let SimMessage::Image(i) = m { Some(i.t_s) } else { None });
    // [0, 2] inclusive at 100, 40, 5, 40 and 5 Hz.
    assert_eq!((imu.len(), wheels.len(), gps.len(), scans.len(), images.len()), (201, 81, 11, 81, 11));
    for (k, t) in imu.iter().enumerate() {
        assert!((t - k as f64 * 0.01).abs() < 1e-12);
    }
    for (k, t) in gps.iter().enumerate() {
        assert!((t - k as f64 * 0.2).abs() < 1e-12);
    }
    // In time order, and a later call continues without repeats.
    let all: Vec<f64> = msgs.iter().filter_map(t_of).collect();
    assert!(all.windows(2).all(|w| w[0] <= w[1]));
    let more = run(&mut sim, 3.0);
    let first = more.iter().find_map(|m| if let SimMessage::Imu(i) = m { Some(i.t_s) } else { None }).unwrap();
    assert!((first - 2.01).abs() < 1e-12);
}

/// Kasa's algebraic circle fit: x^2 + y^2 = 2 a x + 2 b y + c.
fn fit_circle(points: &[(f64, f64)]) -> (f64, f64, f64) {
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    for &(x, y) in points {
        let row = [2.0 * x, 2.0 * y, 1.0];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
            v[i] += row[i] * (x * x + y * y);
        }
    }
    // Cramer's rule.
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let solve = |k: usize| {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = v[i];
        }
        det(&mk) / d
    };
    let (a, b, c) = (solve(0), solve(1), solve(2));
    (a, b, (c + a * a + b * b).sqrt())
}

fn t_of(m: &SimMessage) -> Option<f64> {
    Some(match m {
        SimMessage::Truth(x) => x.t_s,
        SimMessage::Imu(x) => x.t_s,
        SimMessage::Wheels(x) => x.t_s,
        SimMessage::Gps(x) => x.t_s,
        SimMessage::Scan(x) => x.t_s,
        SimMessage::Image(x) => x.t_s,
        SimMessage::Event(_) => return None,
    })
}

#[test]
fn same_seed_same_streams_other_seed_differs() {
    let drive = |seed| {
        let mut sim = Simulator::new(small(), seed).unwrap();
        sim.command(CmdVel { v_mps: 0.4, omega_radps: 0.2 });
        run(&mut sim, 1.5)
    };
    let (a, b, c) = (drive(7), drive(7), drive(8));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn the_lidar_casts_the_same_scans_on_any_number_of_threads() {
    let drive = |threads| {
        let mut config = small();
        config.lidar.threads = threads;
        let mut sim = Simulator::new(config, 7).unwrap();
        sim.command(CmdVel { v_mps: 0.4, omega_radps: 0.2 });
        run(&mut sim, 1.5)
    };
    let one = drive(1);
    assert_eq!(one, drive(2));
    assert_eq!(one, drive(5));
}

#[test]
fn gps_error_matches_its_configuration() {
    let mut config = blind();
    config.gps.bias_tau_s = 5.0;
    config.gps.rate_hz = 10.0;
    let mut sim = Simulator::new(config, 3).unwrap();
    let expected = sim.gps_sigma_m();
    let frame = sim.frame;
    let mut truth = (0.0, 0.0);
    let mut errors = Vec::new();
    sim.run_until(3600.0, &mut |m| match m {
        SimMessage::Truth(t) => truth = (t.position[0], t.position[1]),
        SimMessage::Gps(g) => {
            assert_eq!(g.status, FixStatus::Fix3d);
            let enu = frame.to_enu(Geodetic { lat_deg: g.lat_deg, lon_deg: g.lon_deg, alt_m: g.alt_m });
            errors.push((enu[0] - truth.0, enu[1] - truth.1));
            assert_eq!(g.h_acc_m, expected);
        }
        _ => {}
    });
    for axis in 0..2 {
        let e: Vec<f64> = errors.iter().map(|p| if axis == 0 { p.0 } else { p.1 }).collect();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let std = (e.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / e.len() as f64).sqrt();
        assert!((std / expected - 1.0).abs() < 0.1, "axis {axis}: std {std} vs {expected}");
    }
}

#[test]
fn straight_is_straight_and_turns_have_their_radius() {
    let mut config = blind();
    config.rover.vibration_rad = 0.0;
    config.encoders.left_radius_scale = 1.0;
    config.encoders.right_radius_scale = 1.0;
    config.encoders.track_scale = 1.0;
    config.rover.slip_per_speed = 0.0;
    let mut sim = Simulator::with_world(config.clone(), flat_world(40.0, &[]), 1).unwrap();
    for k in 0..200 {
        sim.command(CmdVel { v_mps: 0.5, omega_radps: 0.0 });
        run(&mut sim, 0.1 * (k + 1) as f64);
    }
    assert!(sim.rover.y.abs() < 1e-9 && sim.rover.yaw.abs() < 1e-12, "drifted to y {}", sim.rover.y);
    assert!(sim.rover.x > 9.0 && sim.rover.x < 10.0, "x {}", sim.rover.x);

    let mut sim = Simulator::with_world(config, flat_world(40.0, &[]), 1).unwrap();
    let mut points = Vec::new();
    for k in 0..400 {
        sim.command(CmdVel { v_mps: 0.4, omega_radps: 0.2 });
        run(&mut sim, 0.1 * (k + 1) as f64);
        if k > 50 {
            points.push((sim.rover.x, sim.rover.y));
        }
    }
    // Steady state: a circle of radius v / omega = 2 m (least-squares circle fit).
    let (cx, cy, r) = fit_circle(&points);
    assert!((r - 2.0).abs() < 0.01, "radius {r}");
    for (x, y) in points {
        assert!(((x - cx).hypot(y - cy) - r).abs() < 0.01);
    }
}

#[test]
fn driving_into_a_rock_is_a_collision_and_the_rover_stops() {
    let config = blind();
    let world = flat_world(40.0, &[(3.0, 0.0, 0.4, RockColour::Grey)]);
    let mut sim = Simulator::with_world(config, world, 1).unwrap();
    let mut events = Vec::new();
    for k in 0..200 {
        sim.command(CmdVel { v_mps: 0.5, omega_radps: 0.0 });
        sim.run_until(0.1 * (k + 1) as f64, &mut |m| {
            if let SimMessage::Event(e) = m {
                events.push(e)
            }
        });
    }
    assert!(matches!(events.first(), Some(RoverEvent::Collision { rock_id: 0, .. })), "{events:?}");
    // Stopped at contact: front edge (x + 0.45) at the rock's edge (3.0 - 0.4).
    assert!((sim.rover.x + 0.45 - 2.6).abs() < 0.02, "x {}", sim.rover.x);
}

#[test]
fn lidar_ranges_match_flat_ground_and_a_rock() {
    let mut sim = Simulator::with_world(fixed_lidar(20.0), flat_world(60.0, &[]), 1).unwrap();
    let scan = first_scan(&mut sim);
    assert!((scan.tilt_rad - 20f64.to_radians()).abs() < 1e-12);
    // The centre ray leaves the optical centre at height H, pointing 20 degrees down.
    let (origin, _) = sim.lidar.pose(&sim.rover, scan.tilt_rad);
    let centre = scan.ranges.len() / 2;
    let expected = origin[2] / 20f64.to_radians().sin();
    assert!((scan.ranges[centre] as f64 - expected).abs() < 2e-3, "{} vs {expected}", scan.ranges[centre]);
    // A ray 30 degrees to the side is still in the tilted plane: range H / (sin(tilt) cos(30)).
    let side = centre + (30.0 / 0.25) as usize;
    let expected_side = origin[2] / (20f64.to_radians().sin() * 30f64.to_radians().cos());
    assert!((scan.ranges[side] as f64 - expected_side).abs() < 3e-3);

    // Level scan plane, a rock dead ahead at the LIDAR's height: range = distance - radius.
    let world = flat_world(60.0, &[(8.0, 0.0, 0.6, RockColour::Grey)]);
    let mut sim = Simulator::with_world(fixed_lidar(0.0), world, 1).unwrap();
    let rock_centre = sim.world.rocks[0].centre;
    let scan = first_scan(&mut sim);
    let (origin, _) = sim.lidar.pose(&sim.rover, 0.0);
    let dz = origin[2] - rock_centre[2];
    let expected = (rock_centre[0] - origin[0]) - (0.6f64.powi(2) - dz * dz).sqrt();
    assert!((scan.ranges[centre] as f64 - expected).abs() < 1e-4, "{} vs {expected}", scan.ranges[centre]);
    // Level rays that miss the rock see nothing (flat ground never rises to meet them).
    assert!(scan.ranges[centre + 200].is_infinite());
}

#[test]
fn a_rock_appears_in_the_image_where_the_projection_says() {
    let mut config = small();
    config.lidar.enabled = false;
    let world = flat_world(60.0, &[(4.0, 0.6, 0.12, RockColour::Blue)]);
    let mut sim = Simulator::with_world(config, world, 1).unwrap();
    let image =
        run(&mut sim, 0.0).into_iter().find_map(|m| if let SimMessage::Image(i) = m { Some(i) } else { None }).unwrap();
    let camera = sim.camera.as_ref().unwrap();
    let (u, v) = camera.project(&sim.rover, sim.world.rocks[0].centre).unwrap();
    assert!(u > 0.0 && u < 320.0 && v > 0.0 && v < 240.0, "({u}, {v})");
    let px = |u: f64, v: f64| {
        let i = 3 * (v as usize * image.width as usize + u as usize);
        [image.rgb[i], image.rgb[i + 1], image.rgb[i + 2]]
    };
    let [r, g, b] = px(u, v);
    assert!(b > 60 && b as i32 > r as i32 + 40 && b as i32 > g as i32 + 40, "rock pixel {r} {g} {b}");
    // Ground beside it is not blue.
    let [r, g, b] = px(u + 40.0, v);
    assert!((b as i32) < r as i32 + 30, "ground pixel {r} {g} {b}");
}

#[test]
fn bad_parameters_name_their_key() {
    let mut c = ScenarioConfig::default();
    assert!(
        matches!(c.set("imu.rate_hz", &ParamValue::Text("fast".into())), Err(ParamError::WrongType { key, .. }) if key == "imu.rate_hz")
    );
    assert!(
        matches!(c.set("imu.rat_hz", &ParamValue::Float(1.0)), Err(ParamError::UnknownKey { key }) if key == "imu.rat_hz")
    );
    let err = c.set("gps.rate_hz", &ParamValue::Float(-5.0)).unwrap_err();
    assert_eq!(err.to_string(), "gps.rate_hz = -5: must be in [0.1, 100] Hz");
    c.set("world.kind", &ParamValue::Text("venus".into())).unwrap();
    assert!(matches!(Simulator::new(c, 1), Err(ParamError::Invalid { key, .. }) if key == "world.kind"));
    assert!(ScenarioConfig::default().params().len() > 80);
}

#[test]
fn lidar_range_to_a_box_face_at_a_known_distance() {
    // A 1 m tall box whose near face is at x = 8 m (cell edges fall on it).
    let terrain = Heightmap::from_fn((-30.0, -30.0), 0.1, 600, 600, |x, y| {
        if (8.0..9.0).contains(&x) && y.abs() < 2.0 { 1.0 } else { 0.0 }
    });
    let mut sim = Simulator::with_world(fixed_lidar(0.0), World::assemble(terrain, vec![], vec![]), 1).unwrap();
    let scan = first_scan(&mut sim);
    let (origin, _) = sim.lidar.pose(&sim.rover, 0.0);
    let centre = scan.ranges.len() / 2;
    // Heights live at cell centres and interpolate linearly between them, so the face rises
    // from 0 at x = 7.95 to 1 m at x = 8.05: a level ray at height z meets it at 7.95 + 0.1 z.
    let face_x = 7.95 + 0.1 * origin[2];
    let expected = face_x - origin[0];
    assert!((scan.ranges[centre] as f64 - expected).abs() < 1e-3, "{} vs {expected}", scan.ranges[centre]);
}

#[test]
fn a_slope_past_the_limit_tips_the_rover_over_for_good() {
    let config = blind();
    let terrain = Heightmap::from_fn((-20.0, -20.0), 0.1, 400, 400, |x, _| (x - 2.0).max(0.0) * 0.9);
    let mut sim = Simulator::with_world(config, World::assemble(terrain, vec![], vec![]), 1).unwrap();
    let mut events = Vec::new();
    for k in 0..200 {
        sim.command(CmdVel { v_mps: 0.5, omega_radps: 0.0 });
        sim.run_until(0.1 * (k + 1) as f64, &mut |m| {
            if let SimMessage::Event(e) = m {
                events.push(e)
            }
        });
    }
    assert!(matches!(events.as_slice(), [RoverEvent::TipOver { pitch_rad, .. }] if *pitch_rad < -0.6), "{events:?}");
    assert!(sim.rover.tipped);
    let x = sim.rover.x;
    sim.command(CmdVel { v_mps: -0.5, omega_radps: 0.0 });
    run(&mut sim, 25.0);
    assert_eq!(sim.rover.x, x, "a tipped rover does not move");
}

#[test]
fn imu_noise_matches_its_configuration_at_rest() {
    let mut config = blind();
    config.imu.gyro_bias_walk = 0.0;
    config.imu.accel_bias_walk = 0.0;
    let mut sim = Simulator::with_world(config.clone(), flat_world(20.0, &[]), 11).unwrap();
    let (gyro_bias, accel_bias) = sim.imu_biases();
    let mut gyro = Vec::new();
    let mut accel_z = Vec::new();
    sim.run_until(600.0, &mut |m| {
        if let SimMessage::Imu(i) = m {
            gyro.push(i.gyro[0] - gyro_bias[0]);
            accel_z.push(i.accel[2] - accel_bias[2]);
        }
    });
    let stats = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt())
    };
    let (g_mean, g_std) = stats(&gyro);
    assert!(g_mean.abs() < 1e-4 && (g_std / config.imu.gyro_noise_radps - 1.0).abs() < 0.05, "{g_mean} {g_std}");
    let (a_mean, a_std) = stats(&accel_z);
    assert!((a_mean - rascal_sim::sensors::imu::GRAVITY).abs() < 2e-3, "gravity reads {a_mean}");
    assert!((a_std / config.imu.accel_noise_mps2 - 1.0).abs() < 0.05);
}

#[test]
fn gps_dropouts_report_no_fix() {
    let mut config = blind();
    config.gps.dropout_per_min = 3.0;
    config.gps.dropout_s = 4.0;
    let mut sim = Simulator::new(config, 5).unwrap();
    let (mut fixes, mut lost) = (0, 0);
    sim.run_until(600.0, &mut |m| {
        if let SimMessage::Gps(g) = m {
            if g.status == FixStatus::NoFix {
                assert!(g.lat_deg.is_nan() && g.h_acc_m.is_infinite());
                lost += 1;
            } else {
                fixes += 1;
            }
        }
    });
    // About 30 dropouts of 4 s at 5 Hz: roughly a fifth of the fixes.
    assert!(lost > 200 && lost < 1200 && fixes > 1800, "{lost} lost, {fixes} good");
}
