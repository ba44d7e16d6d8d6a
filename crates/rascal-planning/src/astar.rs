//! Exact A* on a costmap with a Euclidean heuristic and a bucketed priority queue.
//!
//! Exactness: every step costs at least `L * s_min`, where `s_min` is the cheapest
//! unit-step cost of any cell value present in the map, so `h = s_min * euclid`
//! is admissible and consistent; the first time the goal is popped its cost is least.
//! The queue is a two-level bucket queue, exact in its order ([`BucketQueue`]); ties
//! on `f` go to the larger `g`, the deeper node, which keeps open uniform maps from
//! flooding.

use crate::queue::{BucketQueue, Entry};
use crate::{CostModel, PlanError, PlannerConfig};
use rascal_core::{Cell, CoreError, CostmapView, cost};

/// A least-cost path.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Cells from start to goal inclusive; consecutive cells are neighbours.
    pub cells: Vec<Cell>,
    /// Sum of the edge costs along `cells` [m-equivalent].
    pub cost: f64,
    /// Nodes taken off the queue and expanded.
    pub expansions: usize,
}

const CLOSED: u8 = 0x80;
const NO_PARENT: u8 = 0x7f;
const SQRT_2: f64 = std::f64::consts::SQRT_2;
/// (d_row, d_col) of the 8 moves: 4 side moves (up, down, left, right), then 4 diagonals.
const MOVES: [(i64, i64); 8] = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)];
/// For each diagonal move (index 4..8), the two side moves it passes between.
const DIAGONAL_SIDES: [(usize, usize); 4] = [(0, 2), (0, 3), (1, 2), (1, 3)];

/// A reusable A* search. It works on a copy of the map with a one-cell border
/// that no relaxation can enter, so the hot loop needs no bounds checks; it keeps
/// its buffers between plans on maps of one size and resets only the cells the
/// last search touched.
#[derive(Debug, Default)]
pub struct AStar {
    /// Map shape the buffers are laid out for.
    shape: (usize, usize),
    /// The map's cells inside a one-cell border (padded index = (row + 1) * (cols + 2) + col + 1).
    cells: Vec<u8>,
    /// Cost from the start, +inf when not reached.
    g: Vec<f64>,
    /// CLOSED flag | index into MOVES of the move that reached the cell (NO_PARENT when none).
    state: Vec<u8>,
    touched: Vec<u32>,
    heap: BucketQueue,
}

/// Plans once; see [`AStar::plan`].
///
/// # Errors
/// As [`AStar::plan`].
pub fn plan(
    map: &CostmapView<'_>,
    start: (i64, i64),
    goal: (i64, i64),
    config: &PlannerConfig,
) -> Result<Plan, PlanError> {
    AStar::default().plan(map, start, goal, config)
}

impl AStar {
    pub fn new() -> Self {
        Self::default()
    }

    /// The least-cost path from `start` to `goal`, both `(row, col)`.
    ///
    /// # Errors
    /// [`PlanError::InvalidConfig`], [`PlanError::StartOutOfBounds`], [`PlanError::GoalOutOfBounds`],
    /// [`PlanError::StartOccupied`], [`PlanError::GoalOccupied`], [`PlanError::NoPath`].
    pub fn plan(
        &mut self,
        map: &CostmapView<'_>,
        start: (i64, i64),
        goal: (i64, i64),
        config: &PlannerConfig,
    ) -> Result<Plan, PlanError> {
        let model = CostModel::new(config, map.geometry.resolution_m)?;
        let geo = &map.geometry;
        let (rows, cols) = (geo.rows, geo.cols);
        if !geo.contains(start.0, start.1) {
            return Err(PlanError::StartOutOfBounds { row: start.0, col: start.1, rows, cols });
        }
        if !geo.contains(goal.0, goal.1) {
            return Err(PlanError::GoalOutOfBounds { row: goal.0, col: goal.1, rows, cols });
        }
        let start = Cell::new(start.0 as usize, start.1 as usize);
        let goal = Cell::new(goal.0 as usize, goal.1 as usize);
        if !model.traversable(map.get(start)) {
            return Err(PlanError::StartOccupied { cell: start, cost: map.get(start) });
        }
        if !model.traversable(map.get(goal)) {
            return Err(PlanError::GoalOccupied { cell: goal, cost: map.get(goal) });
        }
        self.prepare(map)?;
        let result = self.search(map, &model, start, goal);
        self.reset_touched();
        result
    }

    /// Lays out the padded buffers for this map's shape (once per shape) and copies its cells in.
    fn prepare(&mut self, map: &CostmapView<'_>) -> Result<(), PlanError> {
        let (rows, cols) = (map.geometry.rows, map.geometry.cols);
        let (prows, pcols) = (rows + 2, cols + 2);
        if self.shape != (rows, cols) {
            let n = prows
                .checked_mul(pcols)
                .filter(|&n| n <= u32::MAX as usize)
                .ok_or(CoreError::GridTooLarge { rows, cols, max: u32::MAX as usize })?;
            self.cells = vec![cost::LETHAL; n];
            self.g = vec![f64::INFINITY; n];
            self.state = vec![NO_PARENT; n];
            // The border is never entered: g = -inf fails every relaxation.
            for c in 0..pcols {
                self.g[c] = f64::NEG_INFINITY;
                self.g[(prows - 1) * pcols + c] = f64::NEG_INFINITY;
            }
            for r in 0..prows {
                self.g[r * pcols] = f64::NEG_INFINITY;
                self.g[r * pcols + pcols - 1] = f64::NEG_INFINITY;
            }
            self.shape = (rows, cols);
            self.touched.clear();
        }
        for (r, row) in map.cells.chunks_exact(cols).enumerate() {
            let start = (r + 1) * pcols + 1;
            self.cells[start..start + cols].copy_from_slice(row);
        }
        Ok(())
    }

    fn reset_touched(&mut self) {
        for &i in &self.touched {
            self.g[i as usize] = f64::INFINITY;
            self.state[i as usize] = NO_PARENT;
        }
        self.touched.clear();
    }

    fn search(&mut self, map: &CostmapView<'_>, model: &CostModel, start: Cell, goal: Cell) -> Result<Plan, PlanError> {
        let pcols = map.geometry.cols + 2;
        let h_scale = model.cheapest_unit_cost(map.cells);
        let padded = |c: Cell| (c.row + 1) * pcols + c.col + 1;
        let (start_p, goal_p) = (padded(start), padded(goal));
        let (goal_row, goal_col) = ((goal.row + 1) as f64, (goal.col + 1) as f64);
        // Euclidean distance in cells, scaled by the cheapest unit step (padded coordinates).
        let heuristic = |row: usize, col: usize| {
            let (dr, dc) = (row as f64 - goal_row, col as f64 - goal_col);
            h_scale * (dr * dr + dc * dc).sqrt()
        };
        let offsets: [isize; 8] = MOVES.map(|(dr, dc)| dr as isize * pcols as isize + dc as isize);
        let diagonal = model.diagonal;
        let check_corners = !model.corner_cutting;
        let step = &model.step;
        let max_step = step.iter().copied().filter(|s| s.is_finite()).fold(0.0, f64::max);
        self.heap.reset(0.0005 * h_scale.max(f64::MIN_POSITIVE), 2.0 * SQRT_2 * max_step);

        let (cells, g, state, heap, touched) =
            (&self.cells[..], &mut self.g[..], &mut self.state[..], &mut self.heap, &mut self.touched);
        g[start_p] = 0.0;
        touched.push(start_p as u32);
        heap.push(Entry { f: heuristic(start.row + 1, start.col + 1), g: 0.0, item: start_p as u32, tag: (start.row + 1) as u32 });
        let mut expansions = 0usize;
        let mut reached = false;

        while let Some(Entry { g: g_u, item, tag: row, .. }) = heap.pop() {
            let u = item as usize;
            if state[u] & CLOSED != 0 {
                continue; // a stale queue entry
            }
            state[u] |= CLOSED;
            expansions += 1;
            if u == goal_p {
                reached = true;
                break;
            }
            let row = row as usize;
            let col = u - row * pcols;
            // Relax the edge u -> v by move k. A closed cell needs no check of its own:
            // under a consistent heuristic its g is already least, so the test fails.
            macro_rules! relax {
                ($k:expr, $cost:expr) => {{
                    let v = u.wrapping_add_signed(offsets[$k]);
                    let g_v = g_u + $cost;
                    let g_old = g[v];
                    if g_v < g_old {
                        if g_old == f64::INFINITY {
                            touched.push(v as u32);
                        }
                        g[v] = g_v;
                        state[v] = $k as u8;
                        let (dr, dc) = MOVES[$k];
                        let row_v = (row as i64 + dr) as usize;
                        let h = heuristic(row_v, (col as i64 + dc) as usize);
                        heap.push(Entry { f: g_v + h, g: g_v, item: v as u32, tag: row_v as u32 });
                    }
                }};
            }
            let mut side_free = [false; 4];
            for k in 0..4 {
                let s = step[cells[u.wrapping_add_signed(offsets[k])] as usize];
                side_free[k] = s != f64::INFINITY;
                if side_free[k] {
                    relax!(k, s);
                }
            }
            if diagonal {
                for (j, &(a, b)) in DIAGONAL_SIDES.iter().enumerate() {
                    let k = 4 + j;
                    // A diagonal move needs both side neighbours traversable (no corner cutting).
                    if check_corners && !(side_free[a] && side_free[b]) {
                        continue;
                    }
                    let s = step[cells[u.wrapping_add_signed(offsets[k])] as usize];
                    if s != f64::INFINITY {
                        relax!(k, SQRT_2 * s);
                    }
                }
            }
        }
        if !reached {
            return Err(PlanError::NoPath { start, goal, expansions });
        }
        let cell_of = |p: usize| Cell::new(p / pcols - 1, p % pcols - 1);
        let mut path = vec![goal];
        let mut v = goal_p;
        while v != start_p {
            let k = (state[v] & !CLOSED) as usize;
            v = v.wrapping_add_signed(-offsets[k]);
            path.push(cell_of(v));
        }
        path.reverse();
        Ok(Plan { cells: path, cost: g[goal_p], expansions })
    }
}

/// Sum of the edge costs of a cell path under `model`; +inf if any step is not a
/// legal move. The reference the planner's `cost` is tested against.
pub fn path_cost(map: &CostmapView<'_>, model: &CostModel, path: &[Cell]) -> f64 {
    let mut total = 0.0;
    for pair in path.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let dr = b.row as i64 - a.row as i64;
        let dc = b.col as i64 - a.col as i64;
        let diagonal = dr != 0 && dc != 0;
        if dr.abs() > 1 || dc.abs() > 1 || (dr == 0 && dc == 0) || (diagonal && !model.diagonal) {
            return f64::INFINITY;
        }
        if diagonal && !model.corner_cutting {
            let side_a = map.get(Cell::new(a.row, b.col));
            let side_b = map.get(Cell::new(b.row, a.col));
            if !(model.traversable(side_a) && model.traversable(side_b)) {
                return f64::INFINITY;
            }
        }
        let length = if diagonal { SQRT_2 } else { 1.0 };
        total += length * model.unit_cost(map.get(b));
    }
    total
}
