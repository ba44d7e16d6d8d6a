//! The guard's cases: a wall at braking distance, a rover starting on lethal cells, a
//! turn in place beside a rock, backing up blind; and a rover of another size guarded
//! by its own footprint.

use rascal_control::{Guard, GuardConfig, Pose2, Velocity};
use rascal_core::{Cell, CostmapView, GridGeometry, RobotModel};

const RES: f64 = 0.1;

fn grid() -> GridGeometry {
    GridGeometry::new(100, 100, RES, (-5.0, -5.0)).unwrap()
}

/// A map with the cells whose centres satisfy `lethal` at 254.
fn map_where(lethal: impl Fn(f64, f64) -> bool) -> Vec<u8> {
    let g = grid();
    let mut cells = vec![0u8; g.len()];
    for r in 0..g.rows {
        for c in 0..g.cols {
            let (x, y) = g.cell_to_world(Cell::new(r, c));
            if lethal(x, y) {
                cells[r * g.cols + c] = 254;
            }
        }
    }
    cells
}

fn guard_moving_at(model: RobotModel, v: f64) -> Guard {
    let mut g = Guard::new(model, GuardConfig::default());
    for _ in 0..50 {
        g.commanded(v, 0.0, 0.1);
    }
    g
}

/// Whether the command is refused at `pose` on `cells`.
fn refused(guard: &mut Guard, pose: Pose2, cmd: Velocity, cells: &[u8]) -> bool {
    let view = CostmapView::new(grid(), cells).unwrap();
    guard.command_enters_lethal(pose, cmd, &view)
}

#[test]
fn a_wall_at_braking_distance_stops_the_rover_in_time() {
    let model = RobotModel::default();
    let mut guard = guard_moving_at(model, 0.5);
    assert!((guard.velocity().v - 0.5).abs() < 1e-3);
    let path = guard.braking_path(Pose2::default(), Velocity { v: 0.5, omega: 0.0 });
    let stop = path.last().unwrap().x;
    // The rover at 0.5 m/s runs on one tick, then brakes within its response and limit.
    assert!(stop > 0.25 && stop < 0.6, "stops after {stop} m");
    let front = model.length_m / 2.0;
    let cmd = Velocity { v: 0.5, omega: 0.0 };
    // A wall beyond the braking distance and the margin lets the command through ...
    let far = map_where(|x, _| x > front + stop + 0.2 && x < front + stop + 0.5);
    assert!(!refused(&mut guard, Pose2::default(), cmd, &far));
    // ... one within it does not, though the footprint is not on it yet.
    let near = map_where(|x, _| x > front + stop - 0.1 && x < front + stop + 0.2);
    assert!(refused(&mut guard, Pose2::default(), cmd, &near));
    // Standing still the same wall lets a stop through.
    let mut standing = Guard::new(model, GuardConfig::default());
    assert!(!refused(&mut standing, Pose2::default(), Velocity::default(), &near));
}

#[test]
fn a_rover_starting_on_lethal_cells_may_leave_them_but_not_go_deeper() {
    let model = RobotModel::default();
    let mut guard = Guard::new(model, GuardConfig::default());
    // A rock under the rover's rear half and beyond it: cells x in [-0.75, -0.1].
    let cells = map_where(|x, y| (-0.75..-0.1).contains(&x) && y.abs() < 0.2);
    let view = CostmapView::new(grid(), &cells).unwrap();
    assert!(!guard.lethal_under(&Pose2::default(), &view).is_empty());
    // Driving forward leaves them: allowed.
    assert!(!refused(&mut guard, Pose2::default(), Velocity { v: 0.3, omega: 0.0 }, &cells));
    // Backing further onto the rock: cells it is not on yet.
    let mut backing = guard_moving_at(model, -0.2);
    assert!(refused(&mut backing, Pose2::default(), Velocity { v: -0.2, omega: 0.0 }, &cells));
}

#[test]
fn turning_in_place_beside_a_rock_is_refused_where_a_corner_would_touch_it() {
    let model = RobotModel::default();
    let r = model.circumscribed_radius_m();
    // A rock beside the rover's side, inside the circle the corners sweep but clear of
    // the footprint as it stands.
    let rock = map_where(|x, y| (x - 0.3).hypot(y - (r - 0.05)) < 0.08);
    let view = CostmapView::new(grid(), &rock).unwrap();
    let mut guard = Guard::new(model, GuardConfig::default());
    assert!(guard.lethal_under(&Pose2::default(), &view).is_empty());
    assert!(guard.obstacle_in_turning_circle(&Pose2::default(), &view, 0.0));
    let mut turning = Guard::new(model, GuardConfig::default());
    for _ in 0..20 {
        turning.commanded(0.0, 1.0, 0.1);
    }
    assert!(refused(&mut turning, Pose2::default(), Velocity { v: 0.0, omega: 1.0 }, &rock));
    // The same turn far from any rock goes through.
    let empty = map_where(|_, _| false);
    assert!(!refused(&mut turning, Pose2::default(), Velocity { v: 0.0, omega: 1.0 }, &empty));
}

#[test]
fn backing_up_blind_stops_short_of_a_rock_the_map_holds_behind() {
    let model = RobotModel::default();
    let back = -model.length_m / 2.0;
    let behind = map_where(|x, y| (back - 0.3..back - 0.05).contains(&x) && y.abs() < 0.3);
    let mut guard = guard_moving_at(model, -0.2);
    assert!(refused(&mut guard, Pose2::default(), Velocity { v: -0.2, omega: 0.0 }, &behind));
    // Forward, away from it, is free.
    let mut forward = guard_moving_at(model, 0.2);
    assert!(!refused(&mut forward, Pose2::default(), Velocity { v: 0.2, omega: 0.0 }, &behind));
}

#[test]
fn a_bigger_rover_is_guarded_by_its_own_footprint() {
    let big = RobotModel { length_m: 1.3, width_m: 1.2, ..RobotModel::default() };
    // A rock 0.5 m to the side: clear of the 0.6 m rover, under the 1.2 m one.
    let side = map_where(|x, y| x.abs() < 0.2 && (0.45..0.6).contains(&y));
    let view = CostmapView::new(grid(), &side).unwrap();
    let mut small = Guard::new(RobotModel::default(), GuardConfig::default());
    let mut large = Guard::new(big, GuardConfig::default());
    assert!(small.lethal_under(&Pose2::default(), &view).is_empty());
    assert!(!large.lethal_under(&Pose2::default(), &view).is_empty());
    // The one ahead of it only: the small rover passes by, the big one is refused.
    let ahead = map_where(|x, y| (0.8..1.0).contains(&x) && (0.45..0.6).contains(&y));
    let mut small = guard_moving_at(RobotModel::default(), 0.5);
    let mut large = guard_moving_at(big, 0.5);
    let cmd = Velocity { v: 0.5, omega: 0.0 };
    assert!(!refused(&mut small, Pose2::default(), cmd, &ahead));
    assert!(refused(&mut large, Pose2::default(), cmd, &ahead));
}

#[test]
fn backing_straight_along_a_lethal_line_at_its_side_is_not_refused() {
    // A lethal line along the rover's side, on the edge of the footprint grown by the
    // margin, turning off away from it behind; the rover lies diagonal to the grid, so
    // the line's cells step along its side. Backing straight out comes no nearer any of
    // them, at any heading the odometry gives; but which cells the grown footprint is on
    // is sampled every half cell, so along the steps they came and went with a fraction
    // of a millimetre of motion, and the rover was refused (moon seed 10 stood 400 s).
    let model = RobotModel::default();
    let side = model.width_m / 2.0 + GuardConfig::default().margin_m;
    let heading = std::f64::consts::FRAC_PI_4;
    let (s, c) = heading.sin_cos();
    let cells = map_where(|x, y| {
        let (ahead, left) = (c * x + s * y, -s * x + c * y);
        let off = side + 2.0 * (-0.3 - ahead).max(0.0); // away behind the rear
        left > off - 0.02 && left < off + 0.25
    });
    let mut refusals = 0;
    for k in 0..50 {
        let back = 0.002 * f64::from(k);
        let h = heading + 0.0003 * f64::from(k % 7) - 0.001;
        let pose = Pose2 { x: -back * c, y: -back * s, heading: h };
        let mut backing = guard_moving_at(model, -0.2);
        refusals += usize::from(refused(&mut backing, pose, Velocity { v: -0.2, omega: 0.0 }, &cells));
    }
    assert_eq!(refusals, 0);
    // Turning its side onto the line is still refused.
    let mut turning = Guard::new(model, GuardConfig::default());
    let pose = Pose2 { x: 0.0, y: 0.0, heading };
    assert!(refused(&mut turning, pose, Velocity { v: 0.0, omega: 1.0 }, &cells));
}
