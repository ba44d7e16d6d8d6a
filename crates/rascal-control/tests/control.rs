//! The rollout controller in closed loop with the unicycle model (commands followed
//! within the acceleration limits): it reaches goals in open space, threads a gap wider
//! than the footprint, refuses one narrower than it, and stops at the tolerance.

use rascal_control::footprint::Footprint;
use rascal_control::pursuit::PursuitController;
use rascal_control::{Decision, Goal, Pose2, PursuitConfig, RolloutConfig, RolloutController, Velocity};
use rascal_core::{Cell, CostmapView, GridGeometry};

const RES: f64 = 0.05;

fn grid() -> GridGeometry {
    GridGeometry::new(240, 320, RES, (-2.0, -6.0)).unwrap()
}

/// A wall across x in [4.0, 4.2] with a gap of `gap` metres centred on y = 0.
fn wall_with_gap(gap: f64) -> Vec<u8> {
    let g = grid();
    let mut cells = vec![0u8; g.len()];
    for r in 0..g.rows {
        for c in 0..g.cols {
            let (x, y) = g.cell_to_world(Cell::new(r, c));
            if (4.0..4.2).contains(&x) && y.abs() > gap / 2.0 {
                cells[r * g.cols + c] = 254;
            }
        }
    }
    cells
}

fn straight_path(from: (f64, f64), to: (f64, f64)) -> Vec<(f64, f64)> {
    let n = (((to.0 - from.0).hypot(to.1 - from.1)) / 0.05).ceil() as usize;
    (0..=n)
        .map(|k| (from.0 + (to.0 - from.0) * k as f64 / n as f64, from.1 + (to.1 - from.1) * k as f64 / n as f64))
        .collect()
}

struct Run {
    reached: bool,
    blocked: Option<String>,
    end: Pose2,
    collided: bool,
    cycles: usize,
}

fn drive(cells: &[u8], start: Pose2, path: &[(f64, f64)], goal: Goal, config: RolloutConfig) -> Run {
    let view = CostmapView::new(grid(), cells).unwrap();
    let footprint = Footprint::rectangle(config.footprint_length_m, config.footprint_width_m, RES);
    let mut c = RolloutController::new(config);
    let (mut pose, mut vel) = (start, Velocity::default());
    let mut run = Run { reached: false, blocked: None, end: pose, collided: false, cycles: 0 };
    for k in 0..1500 {
        run.cycles = k;
        match c.compute(pose, vel, path, goal, &view).unwrap() {
            Decision::Reached => {
                run.reached = true;
                break;
            }
            Decision::Blocked { reason } => {
                run.blocked = Some(reason);
                break;
            }
            Decision::Drive { command, .. } => {
                vel = command;
                pose = pose.advanced(vel, c.config.period_s);
                run.collided |= footprint.collides(&pose, &view);
            }
        }
    }
    run.end = pose;
    run
}

#[test]
fn reaches_a_goal_in_open_space_and_stops_within_the_tolerance() {
    let cells = vec![0u8; grid().len()];
    let goal = Goal { x: 6.0, y: 3.0, heading: Some(1.0) };
    let path = straight_path((0.0, 0.0), (goal.x, goal.y));
    let config = RolloutConfig::default();
    let run = drive(&cells, Pose2 { x: 0.0, y: 0.0, heading: -0.5 }, &path, goal, config.clone());
    assert!(run.reached && !run.collided, "{:?} after {} cycles", run.blocked, run.cycles);
    let d = (run.end.x - goal.x).hypot(run.end.y - goal.y);
    assert!(d <= config.xy_goal_tolerance_m, "stopped {d:.3} m from the goal");
    let yaw = rascal_core::rotation::wrap_angle(run.end.heading - 1.0).abs();
    assert!(yaw <= config.yaw_goal_tolerance_rad, "heading off by {yaw:.3}");
    // 6.7 m at up to 0.5 m/s: well under a minute.
    assert!(run.cycles < 400, "{} cycles", run.cycles);
}

#[test]
fn threads_a_gap_wider_than_the_footprint() {
    let cells = wall_with_gap(0.9);
    let goal = Goal { x: 7.0, y: 0.0, heading: None };
    let path = straight_path((0.0, 0.0), (goal.x, goal.y));
    let run = drive(&cells, Pose2 { x: 0.0, y: 0.3, heading: 0.0 }, &path, goal, RolloutConfig::default());
    assert!(run.reached && !run.collided, "{:?}", run.blocked);
}

#[test]
fn refuses_a_gap_narrower_than_the_footprint() {
    let cells = wall_with_gap(0.5);
    let goal = Goal { x: 7.0, y: 0.0, heading: None };
    let path = straight_path((0.0, 0.0), (goal.x, goal.y));
    let run = drive(&cells, Pose2 { x: 0.0, y: 0.0, heading: 0.0 }, &path, goal, RolloutConfig::default());
    assert!(!run.reached && !run.collided);
    let reason = run.blocked.expect("it stops and says why");
    assert!(reason.contains("no valid trajectory"), "{reason}");
    assert!(run.end.x < 4.0, "it stopped at x = {:.2}, before the wall", run.end.x);
}

#[test]
fn pure_pursuit_reaches_the_goal_and_refuses_to_hit_a_wall() {
    let cells = vec![0u8; grid().len()];
    let view = CostmapView::new(grid(), &cells).unwrap();
    let goal = Goal { x: 6.0, y: -2.0, heading: None };
    let path = straight_path((0.0, 0.0), (goal.x, goal.y));
    let p = PursuitController::new(PursuitConfig::default());
    let mut pose = Pose2::default();
    let mut reached = false;
    for _ in 0..1000 {
        match p.compute(pose, &path, goal, &view).unwrap() {
            Decision::Reached => {
                reached = true;
                break;
            }
            Decision::Drive { command, .. } => pose = pose.advanced(command, 0.1),
            Decision::Blocked { reason } => panic!("{reason}"),
        }
    }
    assert!(reached && (pose.x - 6.0).hypot(pose.y + 2.0) <= 0.25);
    let wall = wall_with_gap(0.2);
    let view = CostmapView::new(grid(), &wall).unwrap();
    let path = straight_path((3.5, 0.5), (7.0, 0.5));
    let d = p.compute(Pose2 { x: 3.5, y: 0.5, heading: 0.0 }, &path, Goal { x: 7.0, y: 0.5, heading: None }, &view);
    assert!(matches!(d.unwrap(), Decision::Blocked { .. }));
}

#[test]
fn bad_inputs_are_errors() {
    let cells = vec![0u8; grid().len()];
    let view = CostmapView::new(grid(), &cells).unwrap();
    let mut c = RolloutController::new(RolloutConfig::default());
    let goal = Goal { x: 1.0, y: 0.0, heading: None };
    assert!(c.compute(Pose2::default(), Velocity::default(), &[], goal, &view).is_err());
    let nan = Pose2 { x: f64::NAN, ..Pose2::default() };
    assert!(c.compute(nan, Velocity::default(), &[(1.0, 0.0)], goal, &view).is_err());
}

/// A sweep placed with an older pose can put lethal cells under the rover where it
/// stands. Those do not trap it: it drives out along the path, and the rest of the
/// obstacle (the cells ahead of them) still stops it going deeper.
#[test]
fn lethal_cells_under_the_rover_do_not_trap_it_but_the_rest_still_stop_it() {
    let g = grid();
    let mut cells = vec![0u8; g.len()];
    // A wall under the rear of the rover (at the origin, facing +x), 1 m thick behind it.
    for r in 0..g.rows {
        for c in 0..g.cols {
            let (x, y) = g.cell_to_world(Cell::new(r, c));
            if (-1.4..-0.3).contains(&x) && y.abs() < 2.0 {
                cells[r * g.cols + c] = 254;
            }
        }
    }
    let start = Pose2 { x: 0.0, y: 0.0, heading: 0.0 };
    let ahead = drive(
        &cells,
        start,
        &straight_path((0.0, 0.0), (3.0, 0.0)),
        Goal { x: 3.0, y: 0.0, heading: None },
        RolloutConfig::default(),
    );
    assert!(ahead.reached, "blocked: {:?}", ahead.blocked);
    // Backwards into it: the cells behind the ones it stands on are lethal still.
    let behind = RolloutConfig { min_speed_mps: -0.3, ..RolloutConfig::default() };
    let back =
        drive(&cells, start, &straight_path((0.0, 0.0), (-3.0, 0.0)), Goal { x: -3.0, y: 0.0, heading: None }, behind);
    assert!(!back.reached);
    assert!(back.end.x > -0.35, "went {:.2} m into the obstacle", -back.end.x);
}

/// The padding is kept like the footprint: a 0.9 m gap takes the 0.6 m rover, not the
/// rover padded by 0.2 m a side.
#[test]
fn the_padding_is_kept_like_the_footprint() {
    let cells = wall_with_gap(0.9);
    let goal = Goal { x: 7.0, y: 0.0, heading: None };
    let path = straight_path((0.0, 0.0), (goal.x, goal.y));
    let padded = RolloutConfig { footprint_padding_m: 0.2, ..RolloutConfig::default() };
    let run = drive(&cells, Pose2 { x: 0.0, y: 0.0, heading: 0.0 }, &path, goal, padded);
    assert!(!run.reached && !run.collided);
    // Kept to within a cell: the padded outline is checked every cell.
    let padded_footprint = Footprint::rectangle(1.3 - 2.0 * RES, 1.0 - 2.0 * RES, RES);
    let view = CostmapView::new(grid(), &cells).unwrap();
    assert!(!padded_footprint.collides(&run.end, &view), "it stopped at {:?}", run.end);
}

/// With `unknown_is_obstacle`, cells never seen stop the rover as lethal ones do, except
/// those under it where it stands (it may leave them); without it they are open ground.
#[test]
fn unknown_cells_stop_it_where_asked_but_not_those_it_stands_on() {
    let g = grid();
    // Unknown under the rover (at the origin) and beyond x = 2 m; seen ground between.
    let mut cells = vec![0u8; g.len()];
    for r in 0..g.rows {
        for c in 0..g.cols {
            let (x, _) = g.cell_to_world(Cell::new(r, c));
            if x < 0.4 || x > 2.0 {
                cells[r * g.cols + c] = 255;
            }
        }
    }
    // (Off the cell boundaries: its sides lie inside the cells it stands on.)
    let start = Pose2 { x: 0.0, y: 0.025, heading: 0.0 };
    let path = straight_path((0.0, 0.025), (4.0, 0.025));
    let goal = Goal { x: 4.0, y: 0.025, heading: None };
    let open = drive(&cells, start, &path, goal, RolloutConfig::default());
    assert!(open.reached, "blocked: {:?}", open.blocked);
    let careful = RolloutConfig { unknown_is_obstacle: true, ..RolloutConfig::default() };
    let run = drive(&cells, start, &path, goal, careful);
    assert!(run.blocked.is_some() && !run.reached);
    // It left the unknown cells it stood on and stopped before the unseen ones ahead.
    assert!(run.end.x > 0.3, "stuck at the start: {:?} {:?}", run.end, run.blocked);
    assert!(run.end.x + 0.45 <= 2.0 + 0.05, "drove into unseen cells: {:?}", run.end);
}

/// Cells the rover is forgiven for leaving (under it at the start of a trajectory) cost
/// what they cost to the critic: a lethal one as much as an inscribed cell, an unknown
/// one nothing, whether or not unknown cells block elsewhere.
#[test]
fn forgiven_unknown_cells_cost_nothing_and_forgiven_lethal_ones_inscribed() {
    let g = grid();
    let footprint = Footprint::rectangle(1.0, 0.8, RES);
    let pose = Pose2 { x: 0.0, y: 0.025, heading: 0.0 };
    for (held, forgiven_cost) in [(255u8, 0u8), (254, 253)] {
        let cells = vec![held; g.len()];
        let map = CostmapView::new(g, &cells).unwrap();
        let under = footprint.cells_under(&pose, &map);
        for unknown_blocks in [false, true] {
            let worst = footprint.max_cost_forgiving(&pose, &map, &under, unknown_blocks);
            assert_eq!(worst, Some(forgiven_cost), "held {held}, unknown blocks {unknown_blocks}");
        }
    }
    let unknown = vec![255u8; g.len()];
    let map = CostmapView::new(g, &unknown).unwrap();
    assert_eq!(footprint.max_cost_forgiving(&pose, &map, &[], true), Some(254));
    assert_eq!(footprint.max_cost_forgiving(&pose, &map, &[], false), Some(0));
}
