//! The costmap: a grid of u8 costs in the Nav2 convention (nav2_costmap_2d
//! `cost_values.hpp`), with the geometry that places it in the world.

use crate::CoreError;

/// Cell values of the Nav2 convention.
pub mod cost {
    /// Free space.
    pub const FREE: u8 = 0;
    /// Highest graded (non-obstacle) cost; 1..=252 are graded costs.
    pub const MAX_NON_OBSTACLE: u8 = 252;
    /// The robot centre here would make the footprint touch an obstacle.
    pub const INSCRIBED: u8 = 253;
    /// An obstacle.
    pub const LETHAL: u8 = 254;
    /// Never observed.
    pub const UNKNOWN: u8 = 255;
}

/// Largest number of cells a grid may have: planners index cells with u32.
pub const MAX_CELLS: usize = u32::MAX as usize;

/// A grid cell, `(row, col)`: row along world +y, column along world +x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cell {
    pub row: usize,
    pub col: usize,
}

impl Cell {
    pub const fn new(row: usize, col: usize) -> Self {
        Self { row, col }
    }
}

/// Where a grid sits in the world: shape, metres per cell, and the world
/// position `(x, y)` of the outer corner of cell (0, 0), as in Nav2's
/// `origin_x/origin_y` and Foxglove's Grid `pose`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    pub rows: usize,
    pub cols: usize,
    /// Edge length of one cell [m].
    pub resolution_m: f64,
    /// World position of cell (0, 0)'s corner [m].
    pub origin: (f64, f64),
}

impl GridGeometry {
    /// Checks the shape, resolution and origin.
    ///
    /// # Errors
    /// [`CoreError::EmptyGrid`], [`CoreError::GridTooLarge`],
    /// [`CoreError::InvalidResolution`], [`CoreError::InvalidOrigin`].
    pub fn new(rows: usize, cols: usize, resolution_m: f64, origin: (f64, f64)) -> Result<Self, CoreError> {
        if rows == 0 || cols == 0 {
            return Err(CoreError::EmptyGrid { rows, cols });
        }
        if rows.checked_mul(cols).is_none_or(|n| n > MAX_CELLS) {
            return Err(CoreError::GridTooLarge { rows, cols, max: MAX_CELLS });
        }
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(CoreError::InvalidResolution { value: resolution_m });
        }
        if !(origin.0.is_finite() && origin.1.is_finite()) {
            return Err(CoreError::InvalidOrigin { x: origin.0, y: origin.1 });
        }
        Ok(Self { rows, cols, resolution_m, origin })
    }

    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn contains(&self, row: i64, col: i64) -> bool {
        row >= 0 && col >= 0 && (row as u64) < self.rows as u64 && (col as u64) < self.cols as u64
    }

    /// Row-major index of a cell (no bounds check beyond a debug assertion).
    #[inline]
    pub fn index(&self, cell: Cell) -> usize {
        debug_assert!(cell.row < self.rows && cell.col < self.cols);
        cell.row * self.cols + cell.col
    }

    #[inline]
    pub fn cell(&self, index: usize) -> Cell {
        Cell::new(index / self.cols, index % self.cols)
    }

    /// The cell holding world point `(x, y)` [m], or `None` outside the grid.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<Cell> {
        let col = ((x - self.origin.0) / self.resolution_m).floor();
        let row = ((y - self.origin.1) / self.resolution_m).floor();
        if !(col.is_finite() && row.is_finite()) || col < 0.0 || row < 0.0 {
            return None;
        }
        let (row, col) = (row as usize, col as usize);
        (row < self.rows && col < self.cols).then_some(Cell::new(row, col))
    }

    /// World position `(x, y)` [m] of a cell's centre.
    pub fn cell_to_world(&self, cell: Cell) -> (f64, f64) {
        (
            self.origin.0 + (cell.col as f64 + 0.5) * self.resolution_m,
            self.origin.1 + (cell.row as f64 + 0.5) * self.resolution_m,
        )
    }
}

/// A borrowed costmap: geometry plus a row-major slice of cells. Built over a
/// numpy buffer without copying it.
#[derive(Debug, Clone, Copy)]
pub struct CostmapView<'a> {
    pub geometry: GridGeometry,
    pub cells: &'a [u8],
}

impl<'a> CostmapView<'a> {
    /// # Errors
    /// [`CoreError::ShapeMismatch`] when `cells.len() != rows * cols`.
    pub fn new(geometry: GridGeometry, cells: &'a [u8]) -> Result<Self, CoreError> {
        if cells.len() != geometry.len() {
            return Err(CoreError::ShapeMismatch { rows: geometry.rows, cols: geometry.cols, len: cells.len() });
        }
        Ok(Self { geometry, cells })
    }

    #[inline]
    pub fn get(&self, cell: Cell) -> u8 {
        self.cells[self.geometry.index(cell)]
    }
}

/// An owned costmap.
#[derive(Debug, Clone, PartialEq)]
pub struct Costmap {
    pub geometry: GridGeometry,
    pub cells: Vec<u8>,
}

impl Costmap {
    /// A costmap with every cell set to `fill`.
    pub fn filled(geometry: GridGeometry, fill: u8) -> Self {
        Self { geometry, cells: vec![fill; geometry.len()] }
    }

    /// # Errors
    /// [`CoreError::ShapeMismatch`] when `cells.len() != rows * cols`.
    pub fn from_cells(geometry: GridGeometry, cells: Vec<u8>) -> Result<Self, CoreError> {
        CostmapView::new(geometry, &cells)?;
        Ok(Self { geometry, cells })
    }

    pub fn view(&self) -> CostmapView<'_> {
        CostmapView { geometry: self.geometry, cells: &self.cells }
    }

    pub fn get(&self, cell: Cell) -> u8 {
        self.cells[self.geometry.index(cell)]
    }

    pub fn set(&mut self, cell: Cell, value: u8) {
        let i = self.geometry.index(cell);
        self.cells[i] = value;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> GridGeometry {
        GridGeometry::new(4, 6, 0.5, (-1.0, 2.0)).unwrap()
    }

    #[test]
    fn world_cell_round_trip() {
        let g = geometry();
        for row in 0..g.rows {
            for col in 0..g.cols {
                let (x, y) = g.cell_to_world(Cell::new(row, col));
                assert_eq!(g.world_to_cell(x, y), Some(Cell::new(row, col)));
            }
        }
    }

    #[test]
    fn columns_run_east_rows_run_north() {
        let g = geometry();
        assert_eq!(g.cell_to_world(Cell::new(0, 0)), (-0.75, 2.25));
        assert_eq!(g.cell_to_world(Cell::new(1, 2)), (0.25, 2.75));
        assert_eq!(g.world_to_cell(-1.0, 2.0), Some(Cell::new(0, 0)));
        assert_eq!(g.world_to_cell(-1.01, 2.0), None);
        assert_eq!(g.world_to_cell(2.0, 2.0), None); // x = origin + 6 cells is past the last column
        assert_eq!(g.world_to_cell(f64::NAN, 2.0), None);
    }

    #[test]
    fn rejects_bad_geometry_and_buffers() {
        assert_eq!(GridGeometry::new(0, 3, 1.0, (0.0, 0.0)), Err(CoreError::EmptyGrid { rows: 0, cols: 3 }));
        assert!(matches!(GridGeometry::new(2, 3, 0.0, (0.0, 0.0)), Err(CoreError::InvalidResolution { .. })));
        assert!(matches!(GridGeometry::new(2, 3, 1.0, (f64::NAN, 0.0)), Err(CoreError::InvalidOrigin { .. })));
        let err = Costmap::from_cells(geometry(), vec![0; 5]).unwrap_err();
        assert_eq!(err, CoreError::ShapeMismatch { rows: 4, cols: 6, len: 5 });
        assert!(err.to_string().contains("5 cells"));
    }
}
