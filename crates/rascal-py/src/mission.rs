use crate::costmap::PyCostmap;
use crate::errors::Error;
use crate::params::configure;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rascal_control::{Decision, Goal, Pose2, RolloutConfig, RolloutController, Velocity};
use rascal_mission::{Action, Event, GoalRequest, GoalSource, Mission, NavigatorConfig, ScanPhase, State};

fn value_error(message: impl Into<String>) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(message.into())
}

/// Controller(config=None): the trajectory-rollout controller (rascal_control).
#[pyclass(name = "Controller", module = "rascal_nav")]
pub struct PyController {
    inner: RolloutController,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (config = None))]
    fn new(config: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let config: RolloutConfig = configure(config)?;
        Ok(Self { inner: RolloutController::new(config) })
    }

    #[staticmethod]
    fn params() -> Vec<crate::params::ParamRow> {
        crate::params::param_rows::<RolloutConfig>()
    }

    /// Forgets the cells forgiven under the rover and the previous command (call it
    /// with a new plan on a new map).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// compute(pose: Pose2, velocity (v, omega), path (N, 2), goal (x, y, heading or
    /// None), costmap) -> Decision. Raises ControlError for an empty path or a NaN input.
    fn compute<'py>(
        &mut self,
        py: Python<'py>,
        pose: PyRef<'_, PyPose2>,
        velocity: (f64, f64),
        path: PyReadonlyArray2<'py, f64>,
        goal: (f64, f64, Option<f64>),
        costmap: &PyCostmap,
    ) -> PyResult<PyDecision> {
        let path = path.as_array();
        if path.ncols() < 2 {
            return Err(value_error("path needs (x, y) columns"));
        }
        let path: Vec<(f64, f64)> = path.rows().into_iter().map(|r| (r[0], r[1])).collect();
        let velocity = Velocity { v: velocity.0, omega: velocity.1 };
        let goal = Goal { x: goal.0, y: goal.1, heading: goal.2 };
        let decision = costmap.with_view(py, |view| {
            self.inner.compute((*pose).into(), velocity, &path, goal, &view).map_err(|e| Error::from(e).into())
        })?;
        Ok(match decision {
            Decision::Drive { command, score, valid, .. } => {
                PyDecision::Drive { v: command.v, omega: command.omega, score, valid }
            }
            Decision::Reached => PyDecision::Reached {},
            Decision::Blocked { reason } => PyDecision::Blocked { reason },
        })
    }
}

/// MissionMachine(config=None): the paper's state machine (rascal_mission), pure.
#[pyclass(name = "MissionMachine", module = "rascal_nav")]
pub struct PyMission {
    inner: Mission,
}

fn state_name(s: State) -> String {
    match s {
        State::Scan(ScanPhase::Facing) => "Scan/facing".into(),
        State::Scan(ScanPhase::Sweeping) => "Scan/sweeping".into(),
        State::Scan(ScanPhase::Planning) => "Scan/planning".into(),
        other => other.name().into(),
    }
}

/// A planar pose (x, y [m], heading [rad]): what the controller and the guard take.
#[pyclass(name = "Pose2", module = "rascal_nav", frozen, eq)]
#[derive(Clone, Copy, PartialEq)]
pub struct PyPose2 {
    #[pyo3(get)]
    pub x: f64,
    #[pyo3(get)]
    pub y: f64,
    #[pyo3(get)]
    pub heading: f64,
}

#[pymethods]
impl PyPose2 {
    #[new]
    fn new(x: f64, y: f64, heading: f64) -> Self {
        Self { x, y, heading }
    }

    fn __repr__(&self) -> String {
        format!("Pose2(x={}, y={}, heading={})", self.x, self.y, self.heading)
    }
}

impl From<PyPose2> for Pose2 {
    fn from(p: PyPose2) -> Self {
        Pose2 { x: p.x, y: p.y, heading: p.heading }
    }
}

/// An event for the state machine (rascal_mission::Event), one class per kind:
/// `Event.Tick(t_s, x, y, heading)`, `Event.Goal(id, x, y, source, max_recoveries=None)`
/// ("operator" or "classifier"; the recoveries the goal is worth, the config's when
/// None), `Event.Faced()`, ...
#[pyclass(name = "Event", module = "rascal_nav", frozen)]
#[derive(Clone)]
pub enum PyEvent {
    Tick {
        t_s: f64,
        x: f64,
        y: f64,
        heading: f64,
    },
    PoseReady {},
    #[pyo3(constructor = (id, x, y, source, max_recoveries = None))]
    Goal {
        id: u64,
        x: f64,
        y: f64,
        source: String,
        max_recoveries: Option<u32>,
    },
    Faced {},
    SweepDone {},
    Planned {
        length_m: f64,
    },
    PlanFailed {
        reason: String,
    },
    Blocked {
        reason: String,
    },
    GoalReached {},
    Forward {
        distance_m: f64,
    },
    Turn {
        angle_rad: f64,
    },
    BackUp {
        distance_m: f64,
    },
    Nudge {
        distance_m: f64,
        reason: String,
    },
    Withdraw {
        reason: String,
    },
    MotionDone {},
    Cancel {},
}

fn source_of(name: &str) -> PyResult<GoalSource> {
    match name {
        "operator" => Ok(GoalSource::Operator),
        "classifier" => Ok(GoalSource::Classifier),
        other => Err(value_error(format!("goal source {other:?}: use operator or classifier"))),
    }
}

fn source_name(s: GoalSource) -> &'static str {
    if s == GoalSource::Operator { "operator" } else { "classifier" }
}

fn event_of(e: &PyEvent) -> PyResult<Event> {
    Ok(match e.clone() {
        PyEvent::Tick { t_s, x, y, heading } => Event::Tick { t_s, x, y, heading },
        PyEvent::PoseReady {} => Event::PoseReady,
        PyEvent::Goal { id, x, y, source, max_recoveries } => {
            Event::Goal(GoalRequest { id, x, y, source: source_of(&source)?, max_recoveries })
        }
        PyEvent::Faced {} => Event::Faced,
        PyEvent::SweepDone {} => Event::SweepDone,
        PyEvent::Planned { length_m } => Event::Planned { length_m },
        PyEvent::PlanFailed { reason } => Event::PlanFailed { reason },
        PyEvent::Blocked { reason } => Event::Blocked { reason },
        PyEvent::GoalReached {} => Event::GoalReached,
        PyEvent::Forward { distance_m } => Event::OperatorForward { distance_m },
        PyEvent::Turn { angle_rad } => Event::OperatorTurn { angle_rad },
        PyEvent::BackUp { distance_m } => Event::OperatorBackUp { distance_m },
        PyEvent::Nudge { distance_m, reason } => Event::Nudge { distance_m, reason },
        PyEvent::Withdraw { reason } => Event::Withdraw { reason },
        PyEvent::MotionDone {} => Event::MotionDone,
        PyEvent::Cancel {} => Event::Cancel,
    })
}

/// What the state machine asks for (rascal_mission::Action), one class per kind.
#[pyclass(name = "Action", module = "rascal_nav", frozen, eq)]
#[derive(Clone, PartialEq)]
pub enum PyAction {
    Stop {},
    FaceGoal { x: f64, y: f64 },
    Sweep {},
    Plan { x: f64, y: f64 },
    FollowPlan {},
    Forward { distance_m: f64 },
    Turn { angle_rad: f64 },
    BackUp { distance_m: f64, retrace: bool },
    GoalDone { id: u64 },
    GoalAbandoned { id: u64, reason: String },
}

fn action_of(a: &Action) -> PyAction {
    match a.clone() {
        Action::Stop => PyAction::Stop {},
        Action::FaceGoal { x, y } => PyAction::FaceGoal { x, y },
        Action::Sweep => PyAction::Sweep {},
        Action::Plan { x, y } => PyAction::Plan { x, y },
        Action::FollowPlan => PyAction::FollowPlan {},
        Action::Forward { distance_m } => PyAction::Forward { distance_m },
        Action::Turn { angle_rad } => PyAction::Turn { angle_rad },
        Action::BackUp { distance_m, retrace } => PyAction::BackUp { distance_m, retrace },
        Action::GoalDone { id } => PyAction::GoalDone { id },
        Action::GoalAbandoned { id, reason } => PyAction::GoalAbandoned { id, reason },
    }
}

/// The goal the state machine is after.
#[pyclass(name = "MissionGoal", module = "rascal_nav", frozen)]
pub struct PyMissionGoal {
    #[pyo3(get)]
    id: u64,
    #[pyo3(get)]
    x: f64,
    #[pyo3(get)]
    y: f64,
    /// "operator" or "classifier".
    #[pyo3(get)]
    source: &'static str,
}

/// The controller's decision: `Decision.Drive(v, omega, score, valid)`,
/// `Decision.Reached()` or `Decision.Blocked(reason)`.
#[pyclass(name = "Decision", module = "rascal_nav", frozen)]
#[derive(Clone)]
pub enum PyDecision {
    Drive { v: f64, omega: f64, score: f64, valid: usize },
    Reached {},
    Blocked { reason: String },
}

#[pymethods]
impl PyMission {
    #[new]
    #[pyo3(signature = (config = None))]
    fn new(config: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let config: NavigatorConfig = configure(config)?;
        Ok(Self { inner: Mission::new(config) })
    }

    #[staticmethod]
    fn params() -> Vec<crate::params::ParamRow> {
        crate::params::param_rows::<NavigatorConfig>()
    }

    /// handle(event: Event) -> list of Action. Raises MissionTransitionError for an
    /// event the current state cannot take (nothing changes).
    fn handle(&mut self, event: &PyEvent) -> PyResult<Vec<PyAction>> {
        let actions = self.inner.handle(event_of(event)?).map_err(Error::from)?;
        Ok(actions.iter().map(action_of).collect())
    }

    /// "Initial", "Wait", "Scan/facing", "Scan/sweeping", "Scan/planning", "Follow", ...
    #[getter]
    fn state(&self) -> String {
        state_name(self.inner.state())
    }

    /// The current goal (MissionGoal: id, x, y, source) or None.
    #[getter]
    fn goal(&self) -> Option<PyMissionGoal> {
        self.inner.goal().map(|g| PyMissionGoal { id: g.id, x: g.x, y: g.y, source: source_name(g.source) })
    }

    /// Every transition: dicts of t, from, to, reason.
    #[getter]
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.log_since(py, 0)
    }

    /// The number of transitions so far.
    #[getter]
    fn transitions(&self) -> usize {
        self.inner.log().len()
    }

    /// The transitions from the `start`-th on (a running loop logs only the new ones).
    fn log_since<'py>(&self, py: Python<'py>, start: usize) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for t in self.inner.log().iter().skip(start) {
            let d = PyDict::new(py);
            d.set_item("t", t.t_s)?;
            d.set_item("from", state_name(t.from))?;
            d.set_item("to", state_name(t.to))?;
            d.set_item("reason", &t.reason)?;
            list.append(d)?;
        }
        Ok(list)
    }

    #[getter]
    fn time_in_states(&self) -> std::collections::BTreeMap<&'static str, f64> {
        self.inner.time_in_states().clone()
    }
}
