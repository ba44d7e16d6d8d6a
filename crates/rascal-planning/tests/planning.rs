use proptest::prelude::*;
use rascal_core::{Cell, Costmap, GridGeometry, cost};
use rascal_planning::astar::path_cost;
use rascal_planning::shorten::segment_cost;
use rascal_planning::{AStar, CostModel, PlanError, PlannerConfig, Search, plan, shorten_path};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

fn map(rows: usize, cols: usize, cells: Vec<u8>) -> Costmap {
    Costmap::from_cells(GridGeometry::new(rows, cols, 1.0, (0.0, 0.0)).unwrap(), cells).unwrap()
}

/// Textbook Dijkstra over the same edge rule, written independently of the planner.
fn dijkstra(m: &Costmap, config: &PlannerConfig, start: Cell, goal: Cell) -> Option<f64> {
    let model = CostModel::new(config, m.geometry.resolution_m).unwrap();
    let (rows, cols) = (m.geometry.rows as i64, m.geometry.cols as i64);
    let mut dist = vec![f64::INFINITY; m.cells.len()];
    let mut heap = BinaryHeap::new();
    let idx = |r: i64, c: i64| (r * cols + c) as usize;
    dist[idx(start.row as i64, start.col as i64)] = 0.0;
    heap.push(Reverse((0u64, start.row as i64, start.col as i64)));
    while let Some(Reverse((d_bits, r, c))) = heap.pop() {
        let d = f64::from_bits(d_bits);
        if d > dist[idx(r, c)] {
            continue;
        }
        if (r as usize, c as usize) == (goal.row, goal.col) {
            return Some(d);
        }
        for dr in -1..=1i64 {
            for dc in -1..=1i64 {
                let diag = dr != 0 && dc != 0;
                if (dr == 0 && dc == 0) || (diag && !config.diagonal) {
                    continue;
                }
                let (nr, nc) = (r + dr, c + dc);
                if nr < 0 || nc < 0 || nr >= rows || nc >= cols {
                    continue;
                }
                let unit = model.unit_cost(m.cells[idx(nr, nc)]);
                if unit.is_infinite() {
                    continue;
                }
                if diag
                    && !config.corner_cutting
                    && (!model.traversable(m.cells[idx(r, nc)]) || !model.traversable(m.cells[idx(nr, c)]))
                {
                    continue;
                }
                let nd = d + if diag { std::f64::consts::SQRT_2 } else { 1.0 } * unit;
                if nd < dist[idx(nr, nc)] {
                    dist[idx(nr, nc)] = nd;
                    heap.push(Reverse((nd.to_bits(), nr, nc)));
                }
            }
        }
    }
    None
}

#[test]
fn straight_and_diagonal_paths_have_exact_lengths() {
    let m = map(5, 5, vec![0; 25]);
    let config = PlannerConfig::default();
    let p = plan(&m.view(), (0, 0), (0, 4), &config).unwrap();
    assert_eq!(p.cells.len(), 5);
    assert_eq!(p.cost, 4.0);
    let p = plan(&m.view(), (0, 0), (4, 4), &config).unwrap();
    assert!((p.cost - 4.0 * std::f64::consts::SQRT_2).abs() < 1e-12);
    // Ties go to the deeper node: on an open map one-way A* expands the path alone.
    let one_way = PlannerConfig { search: Search::OneWay, ..config };
    let both = PlannerConfig { search: Search::Bidirectional, ..config };
    assert_eq!(plan(&m.view(), (0, 0), (4, 4), &both).unwrap().cost, p.cost);
    // One-directional A* expands the path but the goal: it stops once the goal's key is least.
    assert_eq!(plan(&m.view(), (0, 0), (4, 4), &one_way).unwrap().expansions, 4);
}

#[test]
fn golden_wall_detour() {
    // A wall across column 2 with a gap at the bottom row.
    #[rustfmt::skip]
    let cells = vec![
        0, 0, 254, 0, 0,
        0, 0, 254, 0, 0,
        0, 0, 254, 0, 0,
        0, 0, 0,   0, 0,
    ];
    let m = map(4, 5, cells);
    let p = plan(&m.view(), (0, 0), (0, 4), &PlannerConfig::default()).unwrap();
    // Into the gap and out of it only by side moves: no corner cutting at the wall's end.
    let expected = 2.0 * (std::f64::consts::SQRT_2 + 2.0) + 2.0;
    assert!((p.cost - expected).abs() < 1e-12, "{}", p.cost);
    assert_eq!(p.cost, dijkstra(&m, &PlannerConfig::default(), Cell::new(0, 0), Cell::new(0, 4)).unwrap());
    assert!(p.cells.iter().all(|c| m.get(*c) < cost::INSCRIBED));
    assert!(p.cells.contains(&Cell::new(3, 2)));
}

#[test]
fn corner_cutting_rule() {
    #[rustfmt::skip]
    let cells = vec![
        0, 254,
        0, 0,
    ];
    let m = map(2, 2, cells);
    let strict = plan(&m.view(), (0, 0), (1, 1), &PlannerConfig::default()).unwrap();
    assert_eq!(strict.cost, 2.0);
    let cutting = PlannerConfig { corner_cutting: true, ..Default::default() };
    let p = plan(&m.view(), (0, 0), (1, 1), &cutting).unwrap();
    assert_eq!(p.cost, std::f64::consts::SQRT_2);
}

#[test]
fn unknown_cells_cost_or_block() {
    let m = map(1, 3, vec![0, 255, 0]);
    let p = plan(&m.view(), (0, 0), (0, 2), &PlannerConfig::default()).unwrap();
    assert!((p.cost - (1.0 + 128.0 / 252.0 + 1.0)).abs() < 1e-12);
    let blocked = PlannerConfig { unknown_cost: None, ..Default::default() };
    assert!(matches!(plan(&m.view(), (0, 0), (0, 2), &blocked), Err(PlanError::NoPath { .. })));
}

#[test]
fn typed_errors() {
    let m = map(3, 3, vec![0, 0, 0, 0, 254, 0, 0, 0, 253]);
    let c = PlannerConfig::default();
    assert!(matches!(plan(&m.view(), (-1, 0), (0, 0), &c), Err(PlanError::StartOutOfBounds { row: -1, .. })));
    assert!(matches!(plan(&m.view(), (0, 0), (0, 3), &c), Err(PlanError::GoalOutOfBounds { col: 3, .. })));
    assert!(matches!(plan(&m.view(), (1, 1), (0, 0), &c), Err(PlanError::StartOccupied { cost: 254, .. })));
    assert!(matches!(plan(&m.view(), (0, 0), (2, 2), &c), Err(PlanError::GoalOccupied { cost: 253, .. })));
    let bad = PlannerConfig { cost_weight: -1.0, ..Default::default() };
    let err = plan(&m.view(), (0, 0), (0, 1), &bad).unwrap_err();
    assert!(err.to_string().contains("cost_weight"), "{err}");
    let bad = PlannerConfig { unknown_cost: Some(253), ..Default::default() };
    assert!(matches!(plan(&m.view(), (0, 0), (0, 1), &bad), Err(PlanError::InvalidConfig { key: "unknown_cost", .. })));
    // Walled-in goal.
    let m = map(3, 3, vec![0, 254, 0, 254, 254, 0, 0, 0, 0]);
    assert!(matches!(plan(&m.view(), (0, 0), (2, 2), &c), Err(PlanError::NoPath { .. })));
}

#[test]
fn reused_planner_gives_the_same_answers() {
    let m = map(20, 20, (0..400).map(|i| ((i * 37) % 300).min(254) as u8).collect());
    let mut planner = AStar::new();
    let c = PlannerConfig::default();
    for &(s, g) in &[((0, 0), (19, 19)), ((19, 0), (0, 19)), ((0, 0), (19, 19))] {
        match (planner.plan(&m.view(), s, g, &c), plan(&m.view(), s, g, &c)) {
            (Ok(a), Ok(b)) => assert_eq!(a, b),
            (Err(a), Err(b)) => assert_eq!(a, b),
            other => panic!("reuse changed the outcome: {other:?}"),
        }
    }
}

fn random_map() -> impl Strategy<Value = (Costmap, PlannerConfig)> {
    (4usize..24, 4usize..24, any::<u64>(), 0.0f64..3.0, any::<bool>(), any::<bool>(), any::<bool>(), 0..3u8).prop_map(
        |(rows, cols, seed, weight, diagonal, corner_cutting, unknown, search)| {
            // Small LCG: obstacles, unknown cells and graded costs.
            let mut s = seed | 1;
            let cells = (0..rows * cols)
                .map(|_| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    match (s >> 33) % 10 {
                        0 | 1 => 254,
                        2 => 255,
                        3 => 253,
                        _ => ((s >> 40) % 253) as u8,
                    }
                })
                .collect();
            let config = PlannerConfig {
                cost_weight: weight,
                diagonal,
                corner_cutting,
                search: [Search::Auto, Search::OneWay, Search::Bidirectional][search as usize],
                unknown_cost: if unknown { Some(128) } else { None },
                ..Default::default()
            };
            (map(rows, cols, cells), config)
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn paths_are_legal_and_optimal((m, config) in random_map(), s in any::<(u16, u16, u16, u16)>()) {
        let (rows, cols) = (m.geometry.rows, m.geometry.cols);
        let start = Cell::new(s.0 as usize % rows, s.1 as usize % cols);
        let goal = Cell::new(s.2 as usize % rows, s.3 as usize % cols);
        let mut m = m;
        m.set(start, 0);
        m.set(goal, 0);
        let model = CostModel::new(&config, 1.0).unwrap();
        let oracle = dijkstra(&m, &config, start, goal);
        match plan(&m.view(), (start.row as i64, start.col as i64), (goal.row as i64, goal.col as i64), &config) {
            Ok(p) => {
                prop_assert_eq!(p.cells[0], start);
                prop_assert_eq!(*p.cells.last().unwrap(), goal);
                prop_assert!(p.cells.iter().all(|&c| model.traversable(m.get(c))));
                let sum = path_cost(&m.view(), &model, &p.cells);
                prop_assert!((sum - p.cost).abs() <= 1e-9 * sum.max(1.0), "cost {} vs edge sum {}", p.cost, sum);
                let best = oracle.expect("planner found a path the oracle did not");
                prop_assert!((p.cost - best).abs() <= 1e-9 * best.max(1.0), "cost {} vs optimal {}", p.cost, best);
                let short = shorten_path(&m.view(), &model, &p.cells);
                prop_assert_eq!(short.waypoints[0], start);
                prop_assert_eq!(*short.waypoints.last().unwrap(), goal);
                prop_assert!(short.cost <= short.original_cost * (1.0 + 1e-9) + 1e-12);
                for w in short.waypoints.windows(2) {
                    prop_assert!(segment_cost(&m.view(), &model, w[0], w[1]).is_some());
                }
            }
            Err(PlanError::NoPath { .. }) => prop_assert!(oracle.is_none()),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

#[test]
fn shortening_straightens_an_open_path() {
    let m = map(10, 10, vec![0; 100]);
    let config = PlannerConfig::default();
    let model = CostModel::new(&config, 1.0).unwrap();
    let p = plan(&m.view(), (0, 0), (3, 9), &config).unwrap();
    let short = shorten_path(&m.view(), &model, &p.cells);
    assert_eq!(short.waypoints, vec![Cell::new(0, 0), Cell::new(3, 9)]);
    assert!((short.cost - (9.0f64 * 9.0 + 3.0 * 3.0).sqrt()).abs() < 1e-12);
    assert!(short.cost < p.cost);
}

#[test]
fn shortening_never_crosses_an_obstacle_corner() {
    #[rustfmt::skip]
    let cells = vec![
        0, 0, 0,
        0, 254, 0,
        0, 0, 0,
    ];
    let m = map(3, 3, cells);
    let model = CostModel::new(&PlannerConfig::default(), 1.0).unwrap();
    // (0,0) -> (2,2) passes through the blocked centre; (0,1) -> (1,2) touches only its corner.
    assert_eq!(segment_cost(&m.view(), &model, Cell::new(0, 0), Cell::new(2, 2)), None);
    assert_eq!(segment_cost(&m.view(), &model, Cell::new(0, 1), Cell::new(1, 2)), None);
    assert!(segment_cost(&m.view(), &model, Cell::new(0, 0), Cell::new(0, 2)).is_some());
}

/// Large enough for the bidirectional search to run on two threads: its result must be
/// the same, bit for bit, as on one thread, and least.
#[test]
fn two_threads_give_the_one_thread_answer() {
    for seed in 1..=6u64 {
        let (rows, cols) = (240 + 17 * seed as usize, 260);
        let mut s = seed;
        let cells: Vec<u8> = (0..rows * cols)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                match (s >> 33) % 20 {
                    0 => 254,
                    1 => 255,
                    _ => ((s >> 40) % 253) as u8,
                }
            })
            .collect();
        let mut m = map(rows, cols, cells);
        let (start, goal) = (Cell::new(2, 3), Cell::new(rows - 3, cols - 2));
        m.set(start, 0);
        m.set(goal, 0);
        let one = PlannerConfig { search: Search::Bidirectional, threads: 1, ..Default::default() };
        let two = PlannerConfig { threads: 2, ..one };
        let s_ = (start.row as i64, start.col as i64);
        let g_ = (goal.row as i64, goal.col as i64);
        let a = plan(&m.view(), s_, g_, &one).unwrap();
        let b = plan(&m.view(), s_, g_, &two).unwrap();
        assert_eq!(a, b, "seed {seed}");
        let best = dijkstra(&m, &one, start, goal).unwrap();
        assert!((a.cost - best).abs() <= 1e-9 * best, "seed {seed}: {} vs {best}", a.cost);
    }
}
