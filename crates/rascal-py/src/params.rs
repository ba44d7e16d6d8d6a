//! Component configs from Python dicts of `key -> value`, one way for every config:
//! unknown keys, wrong types and out-of-range values become `InvalidConfig` naming the key.

use crate::errors::Error;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rascal_core::params::{ParamValue, Params};

fn to_value(v: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    // bool first: Python's bool is an int.
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(ParamValue::Bool(b.is_true()));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(ParamValue::Int(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(ParamValue::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(ParamValue::Text(s));
    }
    Ok(ParamValue::Text(v.repr()?.to_string()))
}

pub fn from_value<'py>(py: Python<'py>, v: &ParamValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        ParamValue::Float(f) => f.into_pyobject(py)?.into_any(),
        ParamValue::Int(i) => i.into_pyobject(py)?.into_any(),
        ParamValue::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        ParamValue::Text(s) => s.into_pyobject(py)?.into_any(),
    })
}

/// `P::default()` with the dict's overrides applied.
pub fn configure<P: Params + Default>(config: Option<&Bound<'_, PyDict>>) -> PyResult<P> {
    let mut c = P::default();
    if let Some(config) = config {
        for (key, value) in config.iter() {
            let key: String = key.extract()?;
            c.set(&key, &to_value(&value)?).map_err(Error::from)?;
        }
    }
    Ok(c)
}

/// A parameter table row for Python: (key, unit, meaning, default, min, max).
pub type ParamRow = (String, &'static str, &'static str, String, f64, f64);

/// Every parameter of `P` as table rows.
pub fn param_rows<P: Params + Default>() -> Vec<ParamRow> {
    P::default().params().into_iter().map(|p| (p.key, p.unit, p.doc, p.default.to_string(), p.min, p.max)).collect()
}
