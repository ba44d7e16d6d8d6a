//! One way to run long Rust work from Python: with the GIL released, so other
//! Python threads run meanwhile (after polars' `enter_polars`).

use pyo3::prelude::*;

/// Runs `work` without the GIL and converts its error with `From`.
pub fn detached<T, E, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    F: Send + FnOnce() -> Result<T, E>,
    T: Send,
    E: Send,
    PyErr: From<E>,
{
    py.detach(work).map_err(PyErr::from)
}
