//! Sizes checked against the memory the machine has before a large allocation, so that
//! a request too large is a Python MemoryError naming what and how much, never an abort
//! of the process (Rust aborts when an allocation fails).

use pyo3::PyResult;
use pyo3::exceptions::PyMemoryError;

/// Bytes the kernel says can be allocated without swapping (`MemAvailable`), or None
/// where /proc/meminfo is not there.
pub fn available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// MemoryError when `bytes` (an estimate of what `what` allocates) is more than the
/// machine has available, or not a finite size.
pub fn ensure_fits(bytes: f64, what: &str) -> PyResult<()> {
    if !bytes.is_finite() {
        return Err(PyMemoryError::new_err(format!("{what}: its size is not finite")));
    }
    if let Some(free) = available_bytes()
        && bytes > free
    {
        return Err(PyMemoryError::new_err(format!(
            "{what} needs about {:.1} GB; {:.1} GB are available",
            bytes / 1e9,
            free / 1e9
        )));
    }
    Ok(())
}
