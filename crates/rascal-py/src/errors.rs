//! Rust errors as Python exceptions, one class per variant, re-exported by
//! `rascal_nav.errors`. The matches are exhaustive on purpose: a new variant
//! does not compile until it has its exception.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use rascal_control::rollout::ControlError as ControlFault;
use rascal_core::CoreError;
use rascal_core::params::ParamError;
use rascal_estimation::FilterError;
use rascal_mapping::MappingError;
use rascal_mission::MissionError;
use rascal_planning::PlanError;

create_exception!(rascal_nav.errors, RascalError, PyException, "Base class of every rascal-nav error.");
create_exception!(
    rascal_nav.errors,
    InvalidConfig,
    RascalError,
    "A parameter is out of its range; the message names the key."
);
create_exception!(
    rascal_nav.errors,
    InvalidCostmap,
    RascalError,
    "A costmap's shape, resolution or origin is unusable."
);
create_exception!(rascal_nav.errors, PlanningError, RascalError, "Base class of planning failures.");
create_exception!(rascal_nav.errors, OutOfBounds, PlanningError, "A start or goal lies outside the costmap.");
create_exception!(rascal_nav.errors, StartOutOfBounds, OutOfBounds, "The start lies outside the costmap.");
create_exception!(rascal_nav.errors, GoalOutOfBounds, OutOfBounds, "The goal lies outside the costmap.");
create_exception!(rascal_nav.errors, Occupied, PlanningError, "A start or goal cell is not traversable.");
create_exception!(rascal_nav.errors, StartOccupied, Occupied, "The start cell is not traversable.");
create_exception!(rascal_nav.errors, GoalOccupied, Occupied, "The goal cell is not traversable.");
create_exception!(rascal_nav.errors, NoPath, PlanningError, "No traversable path joins start and goal.");
create_exception!(
    rascal_nav.errors,
    BadMessage,
    RascalError,
    "A message or filter input is not usable (NaN, infinite, negative dt)."
);
create_exception!(
    rascal_nav.errors,
    MappingInputError,
    RascalError,
    "Scans, poses or tilts that cannot be assembled (empty, unsorted, out of range)."
);
create_exception!(
    rascal_nav.errors,
    MissionTransitionError,
    RascalError,
    "An event the mission's current state cannot take (nothing changed)."
);
create_exception!(
    rascal_nav.errors,
    ControlError,
    RascalError,
    "Controller inputs it cannot work with (an empty path, a NaN pose or velocity)."
);
create_exception!(rascal_nav.errors, EstimationError, RascalError, "Base class of filter failures.");
create_exception!(rascal_nav.errors, Gated, EstimationError, "A measurement failed its chi-square gate.");
create_exception!(
    rascal_nav.errors,
    SingularInnovation,
    EstimationError,
    "An innovation covariance could not be inverted."
);

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RascalError", py.get_type::<RascalError>())?;
    m.add("InvalidConfig", py.get_type::<InvalidConfig>())?;
    m.add("InvalidCostmap", py.get_type::<InvalidCostmap>())?;
    m.add("MappingInputError", py.get_type::<MappingInputError>())?;
    m.add("MissionTransitionError", py.get_type::<MissionTransitionError>())?;
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    m.add("OutOfBounds", py.get_type::<OutOfBounds>())?;
    m.add("StartOutOfBounds", py.get_type::<StartOutOfBounds>())?;
    m.add("GoalOutOfBounds", py.get_type::<GoalOutOfBounds>())?;
    m.add("Occupied", py.get_type::<Occupied>())?;
    m.add("StartOccupied", py.get_type::<StartOccupied>())?;
    m.add("GoalOccupied", py.get_type::<GoalOccupied>())?;
    m.add("NoPath", py.get_type::<NoPath>())?;
    m.add("BadMessage", py.get_type::<BadMessage>())?;
    m.add("EstimationError", py.get_type::<EstimationError>())?;
    m.add("ControlError", py.get_type::<ControlError>())?;
    m.add("Gated", py.get_type::<Gated>())?;
    m.add("SingularInnovation", py.get_type::<SingularInnovation>())?;
    Ok(())
}

/// Wraps a domain error so that `?` converts it (orphan rule: PyErr and the
/// domain enums both live outside this crate).
pub struct Error(pub PyErr);

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        e.0
    }
}

impl From<CoreError> for Error {
    fn from(e: CoreError) -> Self {
        let message = e.to_string();
        Error(match e {
            CoreError::ShapeMismatch { .. }
            | CoreError::EmptyGrid { .. }
            | CoreError::InvalidResolution { .. }
            | CoreError::InvalidOrigin { .. }
            | CoreError::GridTooLarge { .. } => InvalidCostmap::new_err(message),
        })
    }
}

impl From<PlanError> for Error {
    fn from(e: PlanError) -> Self {
        let message = e.to_string();
        Error(match e {
            PlanError::StartOutOfBounds { .. } => StartOutOfBounds::new_err(message),
            PlanError::GoalOutOfBounds { .. } => GoalOutOfBounds::new_err(message),
            PlanError::StartOccupied { .. } => StartOccupied::new_err(message),
            PlanError::GoalOccupied { .. } => GoalOccupied::new_err(message),
            PlanError::NoPath { .. } => NoPath::new_err(message),
            PlanError::InvalidConfig { .. } => InvalidConfig::new_err(message),
            PlanError::Costmap(inner) => return Error::from(inner),
        })
    }
}

impl From<ParamError> for Error {
    fn from(e: ParamError) -> Self {
        let message = e.to_string();
        Error(match e {
            ParamError::UnknownKey { .. }
            | ParamError::WrongType { .. }
            | ParamError::OutOfRange { .. }
            | ParamError::Invalid { .. } => InvalidConfig::new_err(message),
        })
    }
}

impl From<FilterError> for Error {
    fn from(e: FilterError) -> Self {
        let message = e.to_string();
        Error(match e {
            FilterError::NonFinite { .. } | FilterError::NegativeTimeStep { .. } => BadMessage::new_err(message),
            FilterError::Gated { .. } => Gated::new_err(message),
            FilterError::SingularInnovation => SingularInnovation::new_err(message),
        })
    }
}

/// A config value outside its range, named by key.
pub fn invalid_config(key: &str, value: impl std::fmt::Display, reason: &str) -> PyErr {
    InvalidConfig::new_err(format!("invalid config: {key} = {value}: {reason}"))
}

impl From<MappingError> for Error {
    fn from(e: MappingError) -> Self {
        let message = e.to_string();
        Error(match e {
            MappingError::OutsideStream { .. } | MappingError::BadStream { .. } => MappingInputError::new_err(message),
            MappingError::Invalid { .. } => InvalidConfig::new_err(message),
        })
    }
}

impl From<MissionError> for Error {
    fn from(e: MissionError) -> Self {
        Error(MissionTransitionError::new_err(e.to_string()))
    }
}

impl From<ControlFault> for Error {
    fn from(e: ControlFault) -> Self {
        let message = e.to_string();
        Error(match e {
            ControlFault::EmptyPath | ControlFault::NonFinite { .. } => ControlError::new_err(message),
        })
    }
}
