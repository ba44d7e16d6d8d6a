use crate::errors::Error;
use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rascal_core::{Cell, CostmapView, GridGeometry};

/// A costmap over a numpy uint8 array (shared, not copied, when C-contiguous).
///
/// Cells follow the Nav2 convention (0 free, 1..252 graded, 253 inscribed,
/// 254 lethal, 255 unknown); `cells[row, col]` with rows along world +y and
/// columns along +x; `origin` is the world (x, y) of cell (0, 0)'s corner [m];
/// `resolution` is metres per cell.
#[pyclass(name = "Costmap", module = "rascal_nav", frozen)]
pub struct PyCostmap {
    cells: Py<PyArray2<u8>>,
    pub geometry: GridGeometry,
}

impl PyCostmap {
    /// Runs `f` on a borrowed view of the cells.
    pub fn with_view<T>(&self, py: Python<'_>, f: impl FnOnce(CostmapView<'_>) -> PyResult<T>) -> PyResult<T> {
        let array = self.cells.bind(py).readonly();
        let slice = array.as_slice().map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        let view = CostmapView::new(self.geometry, slice).map_err(Error::from)?;
        f(view)
    }
}

#[pymethods]
impl PyCostmap {
    #[new]
    #[pyo3(signature = (cells, resolution = 1.0, origin = (0.0, 0.0)))]
    fn new(py: Python<'_>, cells: PyReadonlyArray2<'_, u8>, resolution: f64, origin: (f64, f64)) -> PyResult<Self> {
        let shape = cells.shape();
        let geometry = GridGeometry::new(shape[0], shape[1], resolution, origin).map_err(Error::from)?;
        // Share a C-contiguous buffer; copy anything else once into one.
        let cells: Py<PyArray2<u8>> = if cells.is_c_contiguous() {
            let shared: &Bound<'_, PyArray2<u8>> = &cells;
            shared.clone().unbind()
        } else {
            PyArray2::from_owned_array(py, cells.as_array().to_owned()).unbind()
        };
        Ok(Self { cells, geometry })
    }

    /// The cell array (the same buffer the costmap was built on when it was C-contiguous).
    #[getter]
    fn cells<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u8>> {
        self.cells.bind(py).clone()
    }

    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.geometry.rows, self.geometry.cols)
    }

    /// Metres per cell.
    #[getter]
    fn resolution(&self) -> f64 {
        self.geometry.resolution_m
    }

    /// World (x, y) of cell (0, 0)'s corner [m].
    #[getter]
    fn origin(&self) -> (f64, f64) {
        self.geometry.origin
    }

    /// The `(row, col)` holding world point `(x, y)` [m], or None outside the map.
    fn world_to_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        self.geometry.world_to_cell(x, y).map(|c| (c.row, c.col))
    }

    /// World `(x, y)` [m] of a cell's centre (cells outside the map are extrapolated).
    fn cell_to_world(&self, row: usize, col: usize) -> (f64, f64) {
        self.geometry.cell_to_world(Cell::new(row, col))
    }

    fn __repr__(&self) -> String {
        let g = &self.geometry;
        format!(
            "Costmap({} x {}, resolution={} m, origin=({}, {}))",
            g.rows, g.cols, g.resolution_m, g.origin.0, g.origin.1
        )
    }
}
