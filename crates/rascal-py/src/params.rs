//! Component configs from Python dicts of `key -> value`, one way for every config:
//! unknown keys, wrong types and out-of-range values become `InvalidConfig` naming the key.

use crate::errors::Error;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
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

/// Every parameter of `config` as dicts (key, unit, doc, default, value, min, max), the
/// keys prefixed by `prefix` (a group's name and a dot, or nothing).
pub fn table<'py, P: Params>(py: Python<'py>, config: &P, prefix: &str) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for p in config.params() {
        let d = PyDict::new(py);
        d.set_item("key", format!("{prefix}{}", p.key))?;
        d.set_item("unit", p.unit)?;
        d.set_item("doc", p.doc)?;
        d.set_item("default", from_value(py, &p.default)?)?;
        d.set_item("value", from_value(py, &config.get(&p.key).expect("listed key"))?)?;
        d.set_item("min", p.min)?;
        d.set_item("max", p.max)?;
        list.append(d)?;
    }
    Ok(list)
}

/// `P::default()` with the overrides whose keys start with `prefix` applied (the prefix
/// taken off); an error names the whole key.
pub fn configure_group<P: Params + Default>(overrides: Option<&Bound<'_, PyDict>>, prefix: &str) -> PyResult<P> {
    let mut c = P::default();
    if let Some(overrides) = overrides {
        for (key, value) in overrides.iter() {
            let key: String = key.extract()?;
            let Some(rest) = key.strip_prefix(prefix) else { continue };
            c.set(rest, &to_value(&value)?).map_err(|e| Error::from(renamed(e, &key)))?;
        }
    }
    Ok(c)
}

/// The error with the whole key in it.
fn renamed(e: rascal_core::params::ParamError, key: &str) -> rascal_core::params::ParamError {
    use rascal_core::params::ParamError as E;
    let key = key.to_string();
    match e {
        E::UnknownKey { .. } => E::UnknownKey { key },
        E::WrongType { expected, got, .. } => E::WrongType { key, expected, got },
        E::OutOfRange { value, min, max, unit, .. } => E::OutOfRange { key, value, min, max, unit },
        E::Invalid { reason, .. } => E::Invalid { key, reason },
    }
}
