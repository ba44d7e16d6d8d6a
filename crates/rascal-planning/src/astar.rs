//! Exact A* on a costmap with Euclidean heuristics and a bucketed priority queue.
//!
//! Two searches, chosen per map by [`Search`]. Bidirectional A* runs from both ends at
//! once with the average potential of Ikeda et al. (1994): `p(v) = (h_goal(v) - h_start(v)) / 2`,
//! where each `h` is the Euclidean distance scaled by the cheapest unit-step cost
//! present in the map. Every step costs at least `L * s_min`, so both heuristics
//! are consistent, the reduced edge costs `c(u, v) - p(u) + p(v)` are never
//! negative, and the search stops, exact, as soon as the two queues' least keys add
//! up to the best meeting cost found. One-way A* is the paper's, with `h = h_goal`.
//! On maps of nearly uniform cost the Euclidean heuristic is nearly exact and one-way
//! A* expands least; where costs vary it is weak, and halving the radius of each
//! search wins (Auto picks by the share of cells at the cheapest cost).
//!
//! Ties on a key go to the larger `g` (the deeper node), which keeps open uniform
//! maps from flooding. The queue is exact in its order ([`BucketQueue`]).

use crate::queue::{BucketQueue, Entry};
use crate::{CostModel, PlanError, PlannerConfig, Search};
use rascal_core::{Cell, CoreError, CostmapView, cost};

/// A least-cost path.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Cells from start to goal inclusive; consecutive cells are neighbours.
    pub cells: Vec<Cell>,
    /// Sum of the edge costs along `cells` [m-equivalent].
    pub cost: f64,
    /// Nodes taken off the queues and expanded (both directions).
    pub expansions: usize,
}

const NO_PARENT: u8 = 0xff;
const SQRT_2: f64 = std::f64::consts::SQRT_2;
/// (d_row, d_col) of the 8 moves: 4 side moves (up, down, left, right), then 4 diagonals.
const MOVES: [(i64, i64); 8] = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)];

/// Index of the forward (from the start) and backward (from the goal) search in per-cell pairs.
const FORWARD: usize = 0;
const BACKWARD: usize = 1;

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
    /// Per cell, per direction: cost from that direction's root (+inf unreached, -inf on the
    /// border). The pair shares a cache line, so the meeting test costs no extra miss.
    g: Vec<[f64; 2]>,
    /// Per cell, per direction: index into MOVES of the move from the parent (NO_PARENT when none).
    state: Vec<[u8; 2]>,
    queues: [BucketQueue; 2],
    touched: Vec<u32>,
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

/// What one search needs to know, fixed for its duration.
struct Problem<'a> {
    cells: &'a [u8],
    step: &'a [f64; 256],
    offsets: [isize; 8],
    pcols: usize,
    moves: usize,
    check_corners: bool,
    bidirectional: bool,
    h_scale: f64,
    start_rc: (f64, f64),
    goal_rc: (f64, f64),
    /// Added to every key so that keys are never negative (|p| <= this).
    key_offset: f64,
}

impl Problem<'_> {
    /// Potential of a cell (padded row, col) for the forward search; the backward search uses its negation.
    #[inline(always)]
    fn potential(&self, row: usize, col: usize) -> f64 {
        let (r, c) = (row as f64, col as f64);
        let to_goal = ((r - self.goal_rc.0).powi(2) + (c - self.goal_rc.1).powi(2)).sqrt();
        if self.bidirectional {
            let to_start = ((r - self.start_rc.0).powi(2) + (c - self.start_rc.1).powi(2)).sqrt();
            0.5 * self.h_scale * (to_goal - to_start)
        } else {
            self.h_scale * to_goal
        }
    }
}

/// Best meeting found so far: its cost and cell (padded index).
struct Meeting {
    cost: f64,
    cell: usize,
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
        let result = self.search(map, &model, config.search, start, goal);
        self.reset_touched();
        result
    }

    /// Lays out the padded buffers for this map's shape (once per shape) and copies its cells in.
    fn prepare(&mut self, map: &CostmapView<'_>) -> Result<(), PlanError> {
        let (rows, cols) = (map.geometry.rows, map.geometry.cols);
        let (prows, pcols) = (rows + 2, cols + 2);
        if self.shape != (rows, cols) {
            let n = prows.checked_mul(pcols).filter(|&n| n <= u32::MAX as usize).ok_or(CoreError::GridTooLarge {
                rows,
                cols,
                max: u32::MAX as usize,
            })?;
            self.cells = vec![cost::LETHAL; n];
            self.g = vec![[f64::INFINITY; 2]; n];
            self.state = vec![[NO_PARENT; 2]; n];
            // The border is never entered: g = -inf fails every relaxation.
            let border = [f64::NEG_INFINITY; 2];
            for c in 0..pcols {
                self.g[c] = border;
                self.g[(prows - 1) * pcols + c] = border;
            }
            for r in 0..prows {
                self.g[r * pcols] = border;
                self.g[r * pcols + pcols - 1] = border;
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
            self.g[i as usize] = [f64::INFINITY; 2];
            self.state[i as usize] = [NO_PARENT; 2];
        }
        self.touched.clear();
    }

    fn search(
        &mut self,
        map: &CostmapView<'_>,
        model: &CostModel,
        search: Search,
        start: Cell,
        goal: Cell,
    ) -> Result<Plan, PlanError> {
        let pcols = map.geometry.cols + 2;
        let h_scale = model.cheapest_unit_cost(map.cells);
        let bidirectional = match search {
            Search::OneWay => false,
            Search::Bidirectional => true,
            Search::Auto => model.cheapest_share(map.cells, h_scale) < 0.5,
        };
        let padded = |c: Cell| (c.row + 1) * pcols + c.col + 1;
        let (start_p, goal_p) = (padded(start), padded(goal));
        let start_rc = ((start.row + 1) as f64, (start.col + 1) as f64);
        let goal_rc = ((goal.row + 1) as f64, (goal.col + 1) as f64);
        let distance = ((start_rc.0 - goal_rc.0).powi(2) + (start_rc.1 - goal_rc.1).powi(2)).sqrt();
        let problem = Problem {
            cells: &self.cells,
            step: &model.step,
            offsets: MOVES.map(|(dr, dc)| dr as isize * pcols as isize + dc as isize),
            pcols,
            moves: if model.diagonal { 8 } else { 4 },
            check_corners: !model.corner_cutting,
            bidirectional,
            h_scale,
            start_rc,
            goal_rc,
            key_offset: if bidirectional { 0.5 * h_scale * distance } else { 0.0 },
        };
        // Keys move by at most 2 * (largest edge cost) per step: the queues' spread.
        let max_step = model.step.iter().copied().filter(|s| s.is_finite()).fold(0.0, f64::max);
        let spread = 2.0 * SQRT_2 * max_step;
        let delta = 0.002 * h_scale.max(f64::MIN_POSITIVE);
        let mut labels = Labels { g: &mut self.g, state: &mut self.state, touched: &mut self.touched };
        for (dir, root, root_cell, sign) in [(FORWARD, start_p, start, 1.0), (BACKWARD, goal_p, goal, -1.0)] {
            let queue = &mut self.queues[dir];
            queue.reset(delta, spread);
            labels.g[root][dir] = 0.0;
            let key = sign * problem.potential(root_cell.row + 1, root_cell.col + 1) + problem.key_offset;
            queue.push(Entry { f: key.max(0.0), g: 0.0, item: root as u32, tag: (root_cell.row + 1) as u32 });
            labels.touched.push(root as u32);
        }
        let mut best = Meeting { cost: f64::INFINITY, cell: usize::MAX };
        if start_p == goal_p {
            best = Meeting { cost: 0.0, cell: start_p };
        }
        let [forward, backward] = &mut self.queues;
        let mut expansions = 0usize;
        loop {
            let top_f = forward.peek_key();
            let top_b = if bidirectional { backward.peek_key() } else { Some(problem.key_offset) };
            let (Some(top_f), Some(top_b)) = (top_f, top_b) else { break };
            // Every undiscovered path costs at least the sum of the least keys (less the offsets).
            if top_f + top_b - 2.0 * problem.key_offset >= best.cost {
                break;
            }
            let expanded = if !bidirectional || top_f <= top_b {
                expand::<FORWARD>(&problem, forward, top_b, &mut labels, &mut best)
            } else {
                expand::<BACKWARD>(&problem, backward, top_f, &mut labels, &mut best)
            };
            expansions += usize::from(expanded);
        }
        if !best.cost.is_finite() {
            return Err(PlanError::NoPath { start, goal, expansions });
        }
        let cell_of = |p: usize| Cell::new(p / pcols - 1, p % pcols - 1);
        let offsets = problem.offsets;
        // Forward parents from the meeting cell back to the start, then backward parents on to the goal.
        let mut path = vec![cell_of(best.cell)];
        let mut v = best.cell;
        while v != start_p {
            v = v.wrapping_add_signed(-offsets[self.state[v][FORWARD] as usize]);
            path.push(cell_of(v));
        }
        path.reverse();
        let mut v = best.cell;
        while v != goal_p {
            v = v.wrapping_add_signed(-offsets[self.state[v][BACKWARD] as usize]);
            path.push(cell_of(v));
        }
        let cost = self.g[best.cell][FORWARD] + self.g[best.cell][BACKWARD];
        Ok(Plan { cells: path, cost, expansions })
    }
}

/// The per-cell labels of both directions, borrowed for one search.
struct Labels<'a> {
    g: &'a mut [[f64; 2]],
    state: &'a mut [[u8; 2]],
    touched: &'a mut Vec<u32>,
}

/// Pops and expands one node of direction `D`; false when the popped entry was stale.
/// Forward, the edge into neighbour `y` costs `L * step(y)`; backward, `y` is a
/// predecessor of the expanded `x` and the edge `y -> x` costs `L * step(x)`.
///
/// `other_top` is the other queue's least key (the goal's key when one-way). A neighbour
/// whose new key plus `other_top` (less the offsets) reaches the best meeting cost is
/// labelled but not queued: any path through it on this label costs at least that much,
/// because the rest of it must pass a node still queued on the other side.
#[inline(always)]
fn expand<const D: usize>(
    p: &Problem<'_>,
    queue: &mut BucketQueue,
    other_top: f64,
    labels: &mut Labels<'_>,
    best: &mut Meeting,
) -> bool {
    let Some(Entry { g: g_x, item, tag: row, .. }) = queue.pop() else { return false };
    let x = item as usize;
    assert!(x >= p.pcols + 1 && x + p.pcols + 1 < p.cells.len() && labels.g.len() == p.cells.len());
    // SAFETY (every unchecked index below): x is an interior cell of the padded grid (only
    // interior cells are ever queued: the border's g of -inf fails every relaxation), so x
    // and its 8 neighbours, at most pcols + 1 away, lie inside `cells`, `g` and `state`,
    // which have one length (asserted above).
    let cell = |i: usize| unsafe { *p.cells.get_unchecked(i) };
    // A cell is queued again only when its g strictly improves, so an entry whose g is no
    // longer the cell's is stale; the live entry is popped once (its key is then least and
    // final), so no closed flag is needed.
    if g_x != unsafe { labels.g.get_unchecked(x)[D] } {
        return false;
    }
    let row = row as usize;
    let col = x - row * p.pcols;
    let step_x = p.step[p.cells[x] as usize];
    let sign = if D == FORWARD { 1.0 } else { -1.0 };
    // Relax the edge by move k. A closed cell needs no check of its own: under
    // consistent potentials its g is already least, so the test fails.
    macro_rules! relax {
        ($k:expr, $y:expr, $cost:expr) => {{
            let (k, y): (usize, usize) = ($k, $y);
            let g_y = g_x + $cost;
            let pair = unsafe { *labels.g.get_unchecked(y) };
            if g_y < pair[D] {
                if pair[D] == f64::INFINITY {
                    labels.touched.push(y as u32);
                }
                unsafe {
                    labels.g.get_unchecked_mut(y)[D] = g_y;
                    labels.state.get_unchecked_mut(y)[D] = k as u8;
                }
                let (dr, dc) = MOVES[k];
                let row_y = (row as i64 + dr) as usize;
                let through = g_y + pair[1 - D];
                if through < best.cost {
                    *best = Meeting { cost: through, cell: y };
                }
                let key = g_y + sign * p.potential(row_y, (col as i64 + dc) as usize) + p.key_offset;
                if key + other_top - 2.0 * p.key_offset < best.cost {
                    queue.push(Entry { f: key.max(0.0), g: g_y, item: y as u32, tag: row_y as u32 });
                }
            }
        }};
    }
    // Side moves; bit k of `free` set when side move k leads to a traversable cell.
    let mut free = 0u8;
    macro_rules! side {
        ($k:literal) => {{
            let y = x.wrapping_add_signed(p.offsets[$k]);
            let s = p.step[cell(y) as usize];
            if s != f64::INFINITY {
                free |= 1 << $k;
                relax!($k, y, if D == FORWARD { s } else { step_x });
            }
        }};
    }
    // Diagonal moves, with the bits of the two side moves each passes between: without
    // corner cutting both must be traversable.
    macro_rules! diagonal {
        ($k:literal, $sides:literal) => {{
            if !p.check_corners || free & $sides == $sides {
                let y = x.wrapping_add_signed(p.offsets[$k]);
                let s = p.step[cell(y) as usize];
                if s != f64::INFINITY {
                    relax!($k, y, SQRT_2 * if D == FORWARD { s } else { step_x });
                }
            }
        }};
    }
    side!(0);
    side!(1);
    side!(2);
    side!(3);
    if p.moves == 8 {
        diagonal!(4, 0b0101); // up-left: up, left
        diagonal!(5, 0b1001); // up-right: up, right
        diagonal!(6, 0b0110); // down-left: down, left
        diagonal!(7, 0b1010); // down-right: down, right
    }
    true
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
