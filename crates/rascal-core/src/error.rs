use thiserror::Error;

/// Errors of building core types from outside data.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// The cell buffer does not hold `rows * cols` values.
    #[error("costmap buffer holds {len} cells but its shape is {rows} x {cols}")]
    ShapeMismatch { rows: usize, cols: usize, len: usize },
    /// A costmap needs at least one row and one column.
    #[error("costmap shape {rows} x {cols} is empty")]
    EmptyGrid { rows: usize, cols: usize },
    /// Resolution must be a finite, positive number of metres per cell.
    #[error("costmap resolution must be finite and > 0 m/cell, got {value}")]
    InvalidResolution { value: f64 },
    /// The origin must be finite.
    #[error("costmap origin must be finite, got ({x}, {y})")]
    InvalidOrigin { x: f64, y: f64 },
    /// A grid this large cannot be indexed with 32-bit cell indices.
    #[error("costmap of {rows} x {cols} cells exceeds the {max} cells supported")]
    GridTooLarge { rows: usize, cols: usize, max: usize },
}
