//! Exact A* on a costmap with Euclidean heuristics and a bucketed priority queue.
//!
//! Two searches, chosen per map by [`Search`]. One-way A* is the paper's, with
//! `h = h_goal`. Bidirectional A* runs from both ends with the average potential of
//! Ikeda et al. (1994), `p(v) = (h_goal(v) - h_start(v)) / 2`. Each `h` is the Euclidean
//! distance scaled by the cheapest unit-step cost present in the map; every step costs
//! at least `L * s_min`, so both heuristics are consistent, the reduced edge costs
//! `c(u, v) - p(u) + p(v)` are never negative, and the search is exact. On maps of
//! nearly uniform cost the heuristic is nearly exact and one-way A* expands least;
//! where costs vary it is weak, and two half-radius searches win. Auto picks
//! bidirectional when most cells cost more than the cheapest one, or when start and
//! goal are far enough apart for the two directions to run on two threads.
//!
//! The bidirectional search runs in rounds: each direction expands a batch of nodes on
//! its own labels only, then the two meet at a barrier, where the cells either side
//! improved are checked for a cheaper meeting and the stopping rule is applied (the
//! least keys of the two queues add up to the best meeting cost). A round's work
//! depends only on the state at the last barrier, so the result is the same bit for bit
//! whether the two directions run one after the other or on two threads at once.
//!
//! Ties on a key go to the larger `g` (the deeper node), which keeps open uniform
//! maps from flooding. The queue is exact in its order ([`BucketQueue`]).

use crate::queue::{BucketQueue, Entry};
use crate::{CostModel, PlanError, PlannerConfig, Search};
use rascal_core::{Cell, CoreError, CostmapView, cost};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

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
const FORWARD: usize = 0;
const BACKWARD: usize = 1;
/// Expansions per direction in the first round; each round doubles it up to the last.
/// Short searches stay short; long ones meet at a barrier a few dozen times.
const FIRST_ROUND: usize = 16;
const LAST_ROUND: usize = 4096;
/// Two threads for a bidirectional search only when it is likely to be long enough to
/// repay starting one (about 50 us) [cells of start-goal distance].
const THREAD_DISTANCE: f64 = 200.0;

/// One search direction: its labels, queue and bookkeeping. Each direction writes only
/// its own, so the two can run on two threads; the alignment keeps their counters and
/// vector lengths off each other's cache lines (and the adjacent-line prefetcher's pair).
#[derive(Debug, Default)]
#[repr(align(128))]
struct Side {
    /// Cost from this side's root (start forward, goal backward); +inf unreached, -inf on
    /// the border (so no relaxation enters it).
    g: Vec<f64>,
    /// Index into MOVES of the move from the parent (NO_PARENT when none).
    parent: Vec<u8>,
    queue: BucketQueue,
    /// Cells first labelled by this search (reset afterwards).
    touched: Vec<u32>,
    /// Cells whose g improved in this round (checked for a meeting at the barrier).
    improved: Vec<u32>,
    expansions: usize,
}

impl Side {
    fn lay_out(&mut self, n: usize, prows: usize, pcols: usize) {
        self.g = vec![f64::INFINITY; n];
        self.parent = vec![NO_PARENT; n];
        for c in 0..pcols {
            self.g[c] = f64::NEG_INFINITY;
            self.g[(prows - 1) * pcols + c] = f64::NEG_INFINITY;
        }
        for r in 0..prows {
            self.g[r * pcols] = f64::NEG_INFINITY;
            self.g[r * pcols + pcols - 1] = f64::NEG_INFINITY;
        }
        self.touched.clear();
    }

    fn reset_touched(&mut self) {
        for &i in &self.touched {
            self.g[i as usize] = f64::INFINITY;
            self.parent[i as usize] = NO_PARENT;
        }
        self.touched.clear();
        self.improved.clear();
        self.expansions = 0;
    }
}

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
    sides: [Side; 2],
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
    /// One-way only: the goal's padded index (the search meets it, not another side).
    goal: usize,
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
#[derive(Debug, Clone, Copy)]
struct Meeting {
    cost: f64,
    cell: usize,
}

/// What both directions know at a barrier: the least keys and the best meeting.
#[derive(Debug, Clone, Copy)]
struct Snapshot {
    top: [Option<f64>; 2],
    best: f64,
    round: usize,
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
        let result = self.search(map, &model, config, start, goal);
        self.sides.iter_mut().for_each(Side::reset_touched);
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
            self.sides.iter_mut().for_each(|s| s.lay_out(n, prows, pcols));
            self.shape = (rows, cols);
        }
        for (r, row) in map.cells.chunks_exact(cols).enumerate() {
            let start = (r + 1) * pcols + 1;
            self.cells[start..start + cols].copy_from_slice(row);
        }
        Ok(())
    }

    fn search(
        &mut self,
        map: &CostmapView<'_>,
        model: &CostModel,
        config: &PlannerConfig,
        start: Cell,
        goal: Cell,
    ) -> Result<Plan, PlanError> {
        let pcols = map.geometry.cols + 2;
        let h_scale = model.cheapest_unit_cost(map.cells);
        let padded = |c: Cell| (c.row + 1) * pcols + c.col + 1;
        let (start_p, goal_p) = (padded(start), padded(goal));
        let start_rc = ((start.row + 1) as f64, (start.col + 1) as f64);
        let goal_rc = ((goal.row + 1) as f64, (goal.col + 1) as f64);
        let distance = ((start_rc.0 - goal_rc.0).powi(2) + (start_rc.1 - goal_rc.1).powi(2)).sqrt();
        // Bidirectional where the heuristic is weak (costs vary) or the search is long enough
        // for two threads; one-way for short searches on uniform ground. Never on `threads`,
        // so that the thread count cannot change the path.
        let bidirectional = match config.search {
            Search::OneWay => false,
            Search::Bidirectional => true,
            Search::Auto => distance >= THREAD_DISTANCE || model.cheapest_share(map.cells, h_scale) < 0.5,
        };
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
            goal: goal_p,
        };
        // Keys move by at most 2 * (largest edge cost) per step: the queues' spread.
        let max_step = model.step.iter().copied().filter(|s| s.is_finite()).fold(0.0, f64::max);
        let spread = 2.0 * SQRT_2 * max_step;
        let delta = 0.002 * h_scale.max(f64::MIN_POSITIVE);
        for (dir, root, root_cell, sign) in [(FORWARD, start_p, start, 1.0), (BACKWARD, goal_p, goal, -1.0)] {
            let side = &mut self.sides[dir];
            side.queue.reset(delta, spread);
            side.g[root] = 0.0;
            side.touched.push(root as u32);
            side.improved.push(root as u32);
            let key = sign * problem.potential(root_cell.row + 1, root_cell.col + 1) + problem.key_offset;
            side.queue.push(Entry { f: key.max(0.0), g: 0.0, item: root as u32, tag: (root_cell.row + 1) as u32 });
        }
        let best = if start_p == goal_p {
            Meeting { cost: 0.0, cell: start_p }
        } else if bidirectional {
            let threaded = config.threads >= 2 && distance >= THREAD_DISTANCE;
            search_bidirectional(&problem, &mut self.sides, threaded)
        } else {
            search_one_way(&problem, &mut self.sides)
        };
        let [forward, backward] = &self.sides;
        let expansions = forward.expansions + backward.expansions;
        if !best.cost.is_finite() {
            return Err(PlanError::NoPath { start, goal, expansions });
        }
        let cell_of = |p: usize| Cell::new(p / pcols - 1, p % pcols - 1);
        let offsets = problem.offsets;
        // Forward parents from the meeting cell back to the start, then backward parents on to the goal.
        let mut path = vec![cell_of(best.cell)];
        let mut v = best.cell;
        while v != start_p {
            v = v.wrapping_add_signed(-offsets[forward.parent[v] as usize]);
            path.push(cell_of(v));
        }
        path.reverse();
        let mut v = best.cell;
        while v != goal_p {
            v = v.wrapping_add_signed(-offsets[backward.parent[v] as usize]);
            path.push(cell_of(v));
        }
        let cost = forward.g[best.cell] + backward.g[best.cell];
        Ok(Plan { cells: path, cost, expansions })
    }
}

/// The paper's A*: forward only; the backward side holds just the goal (g = 0), so a
/// relaxation into the goal is the meeting.
fn search_one_way(p: &Problem<'_>, sides: &mut [Side; 2]) -> Meeting {
    let [forward, _] = sides;
    let mut best = Meeting { cost: f64::INFINITY, cell: usize::MAX };
    forward.improved.clear();
    while let Some(top) = forward.queue.peek_key() {
        if top >= best.cost {
            break;
        }
        expand::<FORWARD, true>(p, forward, 0.0, &mut best);
    }
    best
}

/// Expands up to `budget` nodes of one direction, given the other's least key and the
/// best meeting cost at the last barrier.
fn round<const D: usize>(p: &Problem<'_>, side: &mut Side, other_top: f64, bound: f64, budget: usize) {
    let mut meeting = Meeting { cost: bound, cell: usize::MAX };
    let mut pops = 0;
    while pops < budget {
        let Some(top) = side.queue.peek_key() else { break };
        // Nothing this side could still expand would beat the bound.
        if top + other_top - 2.0 * p.key_offset >= bound {
            break;
        }
        expand::<D, false>(p, side, other_top, &mut meeting);
        pops += 1;
    }
}

/// At a barrier: checks the cells improved since the last one for a cheaper meeting, in a
/// fixed order, and takes the new snapshot.
fn meet(forward: &mut Side, backward: &mut Side, best: &mut Meeting, round: usize) -> Snapshot {
    fn check(this: &mut Side, other: &Side, best: &mut Meeting) {
        for &y in &this.improved {
            let y = y as usize;
            let through = this.g[y] + other.g[y];
            if through < best.cost {
                *best = Meeting { cost: through, cell: y };
            }
        }
        this.improved.clear();
    }
    check(forward, backward, best);
    check(backward, forward, best);
    Snapshot { top: [forward.queue.peek_key(), backward.queue.peek_key()], best: best.cost, round }
}

/// A two-thread barrier that spins (then yields): a round lasts about a millisecond, and
/// a futex sleep and wake-up costs tens of microseconds on a shared VM.
#[derive(Default)]
struct SpinBarrier {
    arrived: AtomicUsize,
    generation: AtomicUsize,
}

impl SpinBarrier {
    fn wait(&self) {
        let generation = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) == 1 {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::AcqRel);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == generation {
            if spins < 1 << 14 {
                std::hint::spin_loop();
                spins += 1;
            } else {
                std::thread::yield_now();
            }
        }
    }
}

fn done(p: &Problem<'_>, s: &Snapshot) -> bool {
    match s.top {
        [Some(f), Some(b)] => f + b - 2.0 * p.key_offset >= s.best,
        _ => true,
    }
}

fn budget(round: usize) -> usize {
    (FIRST_ROUND << round.min(16)).min(LAST_ROUND)
}

fn search_bidirectional(p: &Problem<'_>, sides: &mut [Side; 2], threaded: bool) -> Meeting {
    let mut best = Meeting { cost: f64::INFINITY, cell: usize::MAX };
    let [forward, backward] = sides;
    let mut snap = meet(forward, backward, &mut best, 0);
    if !threaded {
        while !done(p, &snap) {
            let (top_f, top_b) = (snap.top[0].unwrap(), snap.top[1].unwrap());
            round::<FORWARD>(p, forward, top_b, snap.best, budget(snap.round));
            round::<BACKWARD>(p, backward, top_f, snap.best, budget(snap.round));
            snap = meet(forward, backward, &mut best, snap.round + 1);
        }
        return best;
    }
    // The same rounds, the backward ones on a second thread. Each side is locked by the
    // thread working on it; at the barrier the main thread locks both to meet them.
    let forward = Mutex::new(forward);
    let backward = Mutex::new(backward);
    let shared = Mutex::new(snap);
    let barrier = SpinBarrier::default();
    std::thread::scope(|scope| {
        scope.spawn(|| {
            loop {
                barrier.wait(); // a round starts (or the search is over)
                let s = *shared.lock().unwrap();
                if done(p, &s) {
                    break;
                }
                let mut side = backward.lock().unwrap();
                round::<BACKWARD>(p, &mut side, s.top[0].unwrap(), s.best, budget(s.round));
                drop(side);
                barrier.wait(); // the round is over
            }
        });
        loop {
            barrier.wait();
            if done(p, &snap) {
                break;
            }
            {
                let mut side = forward.lock().unwrap();
                round::<FORWARD>(p, &mut side, snap.top[1].unwrap(), snap.best, budget(snap.round));
            }
            barrier.wait();
            let mut f = forward.lock().unwrap();
            let mut b = backward.lock().unwrap();
            snap = meet(&mut f, &mut b, &mut best, snap.round + 1);
            *shared.lock().unwrap() = snap;
        }
    });
    best
}

/// Pops and expands one node of direction `D`; does nothing for a stale entry.
/// Forward, the edge into neighbour `y` costs `L * step(y)`; backward, `y` is a
/// predecessor of the expanded `x` and the edge `y -> x` costs `L * step(x)`.
///
/// `INLINE` (one-way): a relaxation into the goal is a meeting, recorded in `best` at
/// once. Otherwise improved cells are listed for the barrier and `best` only bounds.
/// A neighbour whose new key plus `other_top` (less the offsets) reaches the best cost
/// is labelled but not queued: any path through it on this label costs at least that
/// much, because the rest of it must pass a node still queued on the other side.
#[inline(always)]
fn expand<const D: usize, const INLINE: bool>(p: &Problem<'_>, side: &mut Side, other_top: f64, best: &mut Meeting) {
    let Some(Entry { g: g_x, item, tag: row, .. }) = side.queue.pop() else { return };
    let x = item as usize;
    assert!(x > p.pcols && x + p.pcols + 1 < p.cells.len() && side.g.len() == p.cells.len());
    // SAFETY (every unchecked index below): x is an interior cell of the padded grid (only
    // interior cells are ever queued: the border's g of -inf fails every relaxation), so x
    // and its 8 neighbours, at most pcols + 1 away, lie inside `cells`, `g` and `parent`,
    // which have one length (asserted above).
    let cell = |i: usize| unsafe { *p.cells.get_unchecked(i) };
    // A cell is queued again only when its g strictly improves, so an entry whose g is no
    // longer the cell's is stale; the live entry is popped once (its key is then least and
    // final), so no closed flag is needed.
    if g_x != unsafe { *side.g.get_unchecked(x) } {
        return;
    }
    side.expansions += 1;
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
            let g_old = unsafe { *side.g.get_unchecked(y) };
            if g_y < g_old {
                if g_old == f64::INFINITY {
                    side.touched.push(y as u32);
                }
                unsafe {
                    *side.g.get_unchecked_mut(y) = g_y;
                    *side.parent.get_unchecked_mut(y) = k as u8;
                }
                if INLINE {
                    if y == p.goal && g_y < best.cost {
                        *best = Meeting { cost: g_y, cell: y };
                    }
                } else {
                    side.improved.push(y as u32);
                }
                let (dr, dc) = MOVES[k];
                let row_y = (row as i64 + dr) as usize;
                let key = g_y + sign * p.potential(row_y, (col as i64 + dc) as usize) + p.key_offset;
                if key + other_top - 2.0 * p.key_offset < best.cost {
                    side.queue.push(Entry { f: key.max(0.0), g: g_y, item: y as u32, tag: row_y as u32 });
                }
            }
        }};
    }
    // Side moves; bit k of `free` set when side move k leads to a traversable cell.
    let mut free = 0u8;
    macro_rules! side_move {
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
    macro_rules! diagonal_move {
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
    side_move!(0);
    side_move!(1);
    side_move!(2);
    side_move!(3);
    if p.moves == 8 {
        diagonal_move!(4, 0b0101); // up-left: up, left
        diagonal_move!(5, 0b1001); // up-right: up, right
        diagonal_move!(6, 0b0110); // down-left: down, left
        diagonal_move!(7, 0b1010); // down-right: down, right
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
