use rascal_core::{Cell, CoreError};
use thiserror::Error;

/// Why a plan could not be made. Each variant reaches Python as its own
/// exception in `rascal_nav.errors`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    #[error("start ({row}, {col}) is outside the {rows} x {cols} costmap")]
    StartOutOfBounds { row: i64, col: i64, rows: usize, cols: usize },
    #[error("goal ({row}, {col}) is outside the {rows} x {cols} costmap")]
    GoalOutOfBounds { row: i64, col: i64, rows: usize, cols: usize },
    #[error("start ({}, {}) is not traversable (cost {cost})", cell.row, cell.col)]
    StartOccupied { cell: Cell, cost: u8 },
    #[error("goal ({}, {}) is not traversable (cost {cost})", cell.row, cell.col)]
    GoalOccupied { cell: Cell, cost: u8 },
    #[error("no path from ({}, {}) to ({}, {}) after {expansions} expansions", start.row, start.col, goal.row, goal.col)]
    NoPath { start: Cell, goal: Cell, expansions: usize },
    #[error("invalid planner config: {key} = {value}: {reason}")]
    InvalidConfig { key: &'static str, value: String, reason: &'static str },
    #[error(transparent)]
    Costmap(#[from] CoreError),
}
