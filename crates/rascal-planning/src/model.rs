//! The edge-cost model shared by the planner, the path shortener and the tests.
//!
//! Moving into neighbour cell `b` costs `L * resolution * (1 + cost_weight * c_b / 252)`
//! with `L` = 1 for a side move and sqrt(2) for a diagonal move (Nav2 Smac 2D's
//! `g += L * (1 + m * c / 252)`, in metres). Cells at or above `lethal` are blocked;
//! unknown cells (255) cost `unknown_cost`, or are blocked when it is `None`.

use crate::PlanError;
use rascal_core::cost;

/// Planner parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// Weight `m` of a cell's cost against distance (0 = shortest path) [-].
    pub cost_weight: f64,
    /// Cells with a cost at or above this are blocked (Nav2: 253 = inscribed) [cost].
    pub lethal: u8,
    /// Cost given to unknown cells (255); `None` blocks them (the paper: "medium cost") [cost].
    pub unknown_cost: Option<u8>,
    /// 8-connected when true, 4-connected when false.
    pub diagonal: bool,
    /// Allow a diagonal move past a blocked side neighbour (MovingAI forbids it).
    pub corner_cutting: bool,
    /// One-directional or bidirectional search (same costs; they differ in speed).
    pub search: Search,
    /// Threads for a bidirectional search: 1, or 2 and more (one per direction; the
    /// result is the same bit for bit) [-].
    pub threads: usize,
}

/// Which A* to run. Both return a least-cost path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Search {
    /// Bidirectional where the heuristic is weak (most traversable cells cost more than
    /// the cheapest one) or start and goal are far apart (two threads pay off), else
    /// one-directional. Never depends on the thread count.
    #[default]
    Auto,
    /// The paper's A* from the start, `h = h_goal`.
    OneWay,
    /// A* from both ends with the average potential.
    Bidirectional,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            cost_weight: 1.0,
            lethal: cost::INSCRIBED,
            unknown_cost: Some(128),
            diagonal: true,
            corner_cutting: false,
            search: Search::Auto,
            threads: 1,
        }
    }
}

impl PlannerConfig {
    /// # Errors
    /// [`PlanError::InvalidConfig`] naming the offending key.
    pub fn validate(&self) -> Result<(), PlanError> {
        if !(self.cost_weight.is_finite() && self.cost_weight >= 0.0) {
            return Err(PlanError::InvalidConfig {
                key: "cost_weight",
                value: self.cost_weight.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        if self.threads == 0 {
            return Err(PlanError::InvalidConfig { key: "threads", value: "0".into(), reason: "must be >= 1" });
        }
        if self.lethal == 0 {
            return Err(PlanError::InvalidConfig { key: "lethal", value: "0".into(), reason: "must be in 1..=255" });
        }
        if let Some(u) = self.unknown_cost
            && u > cost::MAX_NON_OBSTACLE
        {
            return Err(PlanError::InvalidConfig {
                key: "unknown_cost",
                value: u.to_string(),
                reason: "must be a graded cost in 0..=252, or None to block unknown cells",
            });
        }
        Ok(())
    }
}

/// Cost of one metre of travel inside a cell, per cell value: `resolution * (1 + m c / 252)`
/// for traversable values, +inf for blocked ones. A 256-entry table keeps the hot loop
/// to one load per neighbour.
#[derive(Debug, Clone)]
pub struct CostModel {
    /// Cost of a unit (one-cell) step into a cell of each value; +inf when blocked.
    pub step: [f64; 256],
    pub diagonal: bool,
    pub corner_cutting: bool,
    /// Cells at or above this value, except unknown (255), are blocked.
    pub lethal: u8,
}

impl CostModel {
    /// # Errors
    /// [`PlanError::InvalidConfig`] for a bad config or resolution.
    pub fn new(config: &PlannerConfig, resolution_m: f64) -> Result<Self, PlanError> {
        config.validate()?;
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(PlanError::InvalidConfig {
                key: "resolution",
                value: resolution_m.to_string(),
                reason: "must be finite and > 0",
            });
        }
        let factor = |c: u8| resolution_m * (1.0 + config.cost_weight * f64::from(c) / 252.0);
        let mut step = [f64::INFINITY; 256];
        for (value, s) in step.iter_mut().enumerate() {
            let value = value as u8;
            *s = if value == cost::UNKNOWN {
                config.unknown_cost.map_or(f64::INFINITY, factor)
            } else if value >= config.lethal {
                f64::INFINITY
            } else {
                factor(value)
            };
        }
        Ok(Self { step, diagonal: config.diagonal, corner_cutting: config.corner_cutting, lethal: config.lethal })
    }

    #[inline]
    pub fn traversable(&self, value: u8) -> bool {
        self.step[value as usize].is_finite()
    }

    /// Cost of a unit step into a cell holding `value` (+inf when blocked).
    #[inline]
    pub fn unit_cost(&self, value: u8) -> f64 {
        self.step[value as usize]
    }

    /// Cheapest unit-step cost over the values present in `cells`: the heuristic's scale,
    /// which keeps Euclidean distance admissible and consistent. +inf when nothing is
    /// traversable.
    pub fn cheapest_unit_cost(&self, cells: &[u8]) -> f64 {
        // Below `lethal` the step cost grows with the value (cost_weight >= 0), so the cheapest
        // graded cell is the least value below lethal: a vectorised min, stopped at 0.
        let mut least = u8::MAX;
        for chunk in cells.chunks(1 << 14) {
            least = chunk.iter().fold(least, |m, &c| if c < self.lethal { m.min(c) } else { m });
            if least == 0 {
                break;
            }
        }
        let mut cheapest = if least < self.lethal { self.step[least as usize] } else { f64::INFINITY };
        let unknown = self.step[cost::UNKNOWN as usize];
        if unknown < cheapest && cells.contains(&cost::UNKNOWN) {
            cheapest = unknown;
        }
        cheapest
    }

    /// Share of traversable cells, estimated from an even sample of about 4096, whose unit
    /// step costs exactly `cheapest`: near 1 the Euclidean heuristic is nearly exact.
    pub fn cheapest_share(&self, cells: &[u8], cheapest: f64) -> f64 {
        let stride = (cells.len() / 4096).max(1);
        let (mut traversable, mut at_cheapest) = (0usize, 0usize);
        for &c in cells.iter().step_by(stride) {
            let s = self.step[c as usize];
            traversable += usize::from(s.is_finite());
            at_cheapest += usize::from(s == cheapest);
        }
        if traversable == 0 { 1.0 } else { at_cheapest as f64 / traversable as f64 }
    }
}
