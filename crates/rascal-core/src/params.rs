//! Typed component configs that describe themselves: every parameter has a key, a
//! unit, a one-line meaning, a default and a valid range, written once in the
//! [`params!`] declaration. Scenario files set parameters by key; `rascal config`
//! prints them all; a bad value names its key.

use thiserror::Error;

/// A parameter value as scenario files carry it.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    Float(f64),
    Int(i64),
    Bool(bool),
    Text(String),
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Float(v) => write!(f, "{v}"),
            ParamValue::Int(v) => write!(f, "{v}"),
            ParamValue::Bool(v) => write!(f, "{v}"),
            ParamValue::Text(v) => write!(f, "{v:?}"),
        }
    }
}

/// What a parameter is.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamInfo {
    pub key: String,
    pub unit: &'static str,
    pub doc: &'static str,
    pub default: ParamValue,
    pub min: f64,
    pub max: f64,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    #[error("unknown key '{key}'")]
    UnknownKey { key: String },
    #[error("{key}: expected {expected}, got {got}")]
    WrongType { key: String, expected: &'static str, got: String },
    #[error("{key} = {value}: must be in [{min}, {max}] {unit}")]
    OutOfRange { key: String, value: String, min: f64, max: f64, unit: &'static str },
    #[error("{key}: {reason}")]
    Invalid { key: String, reason: String },
}

/// A type a parameter may have.
pub trait ParamType: Sized {
    const EXPECTED: &'static str;
    fn to_value(&self) -> ParamValue;
    fn from_value(v: &ParamValue) -> Option<Self>;
    /// Position on the number line for range checks (0 for non-numbers).
    fn as_f64(&self) -> f64;
}

impl ParamType for f64 {
    const EXPECTED: &'static str = "a number";
    fn to_value(&self) -> ParamValue {
        ParamValue::Float(*self)
    }
    fn from_value(v: &ParamValue) -> Option<Self> {
        match v {
            ParamValue::Float(x) => Some(*x),
            ParamValue::Int(i) => Some(*i as f64),
            _ => None,
        }
    }
    fn as_f64(&self) -> f64 {
        *self
    }
}

macro_rules! int_param {
    ($($t:ty),*) => {$(
        impl ParamType for $t {
            const EXPECTED: &'static str = "an integer";
            fn to_value(&self) -> ParamValue {
                ParamValue::Int(*self as i64)
            }
            fn from_value(v: &ParamValue) -> Option<Self> {
                match v {
                    ParamValue::Int(i) => <$t>::try_from(*i).ok(),
                    _ => None,
                }
            }
            fn as_f64(&self) -> f64 {
                *self as f64
            }
        }
    )*};
}
int_param!(u32, u64, usize, i64);

impl ParamType for bool {
    const EXPECTED: &'static str = "true or false";
    fn to_value(&self) -> ParamValue {
        ParamValue::Bool(*self)
    }
    fn from_value(v: &ParamValue) -> Option<Self> {
        match v {
            ParamValue::Bool(b) => Some(*b),
            _ => None,
        }
    }
    fn as_f64(&self) -> f64 {
        0.0
    }
}

impl ParamType for String {
    const EXPECTED: &'static str = "a string";
    fn to_value(&self) -> ParamValue {
        ParamValue::Text(self.clone())
    }
    fn from_value(v: &ParamValue) -> Option<Self> {
        match v {
            ParamValue::Text(s) => Some(s.clone()),
            _ => None,
        }
    }
    fn as_f64(&self) -> f64 {
        0.0
    }
}

/// A config that lists, reads and sets its parameters by key.
pub trait Params {
    fn params(&self) -> Vec<ParamInfo>;
    fn get(&self, key: &str) -> Option<ParamValue>;
    /// # Errors
    /// [`ParamError`] naming the key: unknown, of the wrong type, or out of range.
    fn set(&mut self, key: &str, value: &ParamValue) -> Result<(), ParamError>;
}

/// Checks type and range, then stores.
///
/// # Errors
/// [`ParamError::WrongType`], [`ParamError::OutOfRange`].
pub fn set_checked<T: ParamType>(
    slot: &mut T,
    key: &str,
    value: &ParamValue,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<(), ParamError> {
    let v = T::from_value(value).ok_or_else(|| ParamError::WrongType {
        key: key.to_string(),
        expected: T::EXPECTED,
        got: value.to_string(),
    })?;
    let x = v.as_f64();
    if !(x.is_finite() && x >= min && x <= max) {
        return Err(ParamError::OutOfRange { key: key.to_string(), value: value.to_string(), min, max, unit });
    }
    *slot = v;
    Ok(())
}

/// Declares a config struct whose fields are parameters:
///
/// ```
/// rascal_core::params! {
///     /// A sensor.
///     pub struct SensorConfig {
///         /// Sample rate.
///         rate_hz: f64 = 100.0, "Hz", 1.0, 1000.0;
///         /// Fitted at all.
///         enabled: bool = true, "-", 0.0, 1.0;
///     }
/// }
/// use rascal_core::params::{Params, ParamValue};
/// let mut c = SensorConfig::default();
/// c.set("rate_hz", &ParamValue::Float(50.0)).unwrap();
/// assert!(c.set("rate_hz", &ParamValue::Float(-1.0)).is_err());
/// assert_eq!(c.params()[0].unit, "Hz");
/// ```
#[macro_export]
macro_rules! params {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[doc = $doc:expr])+ $field:ident : $ty:ty = $default:expr, $unit:literal, $min:expr, $max:expr; )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $name {
            $( $(#[doc = $doc])+ #[doc = concat!(" [", $unit, "]")] pub $field: $ty, )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }

        impl $crate::params::Params for $name {
            fn params(&self) -> Vec<$crate::params::ParamInfo> {
                let defaults = Self::default();
                vec![$(
                    $crate::params::ParamInfo {
                        key: stringify!($field).to_string(),
                        unit: $unit,
                        doc: concat!($($doc),+).trim_ascii(),
                        default: $crate::params::ParamType::to_value(&defaults.$field),
                        min: $min as f64,
                        max: $max as f64,
                    },
                )*]
            }

            fn get(&self, key: &str) -> Option<$crate::params::ParamValue> {
                match key {
                    $( stringify!($field) => Some($crate::params::ParamType::to_value(&self.$field)), )*
                    _ => None,
                }
            }

            fn set(&mut self, key: &str, value: &$crate::params::ParamValue) -> Result<(), $crate::params::ParamError> {
                match key {
                    $( stringify!($field) => $crate::params::set_checked(&mut self.$field, key, value, $min as f64, $max as f64, $unit), )*
                    _ => Err($crate::params::ParamError::UnknownKey { key: key.to_string() }),
                }
            }
        }
    };
}

/// Declares a config made of named sections, each a [`Params`] config; keys are
/// `section.key`.
#[macro_export]
macro_rules! param_sections {
    (
        $(#[$meta:meta])*
        pub struct $name:ident { $( $(#[doc = $doc:expr])* $section:ident : $ty:ty; )* }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Default)]
        pub struct $name { $( $(#[doc = $doc])* pub $section: $ty, )* }

        impl $crate::params::Params for $name {
            fn params(&self) -> Vec<$crate::params::ParamInfo> {
                let mut all = Vec::new();
                $(
                    for mut p in $crate::params::Params::params(&self.$section) {
                        p.key = format!("{}.{}", stringify!($section), p.key);
                        all.push(p);
                    }
                )*
                all
            }

            fn get(&self, key: &str) -> Option<$crate::params::ParamValue> {
                let (section, rest) = key.split_once('.')?;
                match section {
                    $( stringify!($section) => $crate::params::Params::get(&self.$section, rest), )*
                    _ => None,
                }
            }

            fn set(&mut self, key: &str, value: &$crate::params::ParamValue) -> Result<(), $crate::params::ParamError> {
                let unknown = || $crate::params::ParamError::UnknownKey { key: key.to_string() };
                let (section, rest) = key.split_once('.').ok_or_else(unknown)?;
                let result = match section {
                    $( stringify!($section) => $crate::params::Params::set(&mut self.$section, rest, value), )*
                    _ => return Err(unknown()),
                };
                // Name the whole key in errors from the section.
                result.map_err(|e| match e {
                    $crate::params::ParamError::UnknownKey { .. } => unknown(),
                    $crate::params::ParamError::WrongType { expected, got, .. } =>
                        $crate::params::ParamError::WrongType { key: key.to_string(), expected, got },
                    $crate::params::ParamError::OutOfRange { value, min, max, unit, .. } =>
                        $crate::params::ParamError::OutOfRange { key: key.to_string(), value, min, max, unit },
                    $crate::params::ParamError::Invalid { reason, .. } =>
                        $crate::params::ParamError::Invalid { key: key.to_string(), reason },
                })
            }
        }
    };
}
