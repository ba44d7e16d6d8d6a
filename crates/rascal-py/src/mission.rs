use crate::costmap::PyCostmap;
use crate::errors::Error;
use crate::params::configure;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2};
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

    /// compute(pose (x, y, heading), velocity (v, omega), path (N, 2), goal (x, y,
    /// heading or None), costmap) -> dict: kind "drive" (v, omega, trajectory (K, 3),
    /// score, valid), "reached" or "blocked" (reason).
    fn compute<'py>(
        &mut self,
        py: Python<'py>,
        pose: (f64, f64, f64),
        velocity: (f64, f64),
        path: PyReadonlyArray2<'py, f64>,
        goal: (f64, f64, Option<f64>),
        costmap: &PyCostmap,
    ) -> PyResult<Bound<'py, PyDict>> {
        let path = path.as_array();
        if path.ncols() < 2 {
            return Err(value_error("path needs (x, y) columns"));
        }
        let path: Vec<(f64, f64)> = path.rows().into_iter().map(|r| (r[0], r[1])).collect();
        let pose = Pose2 { x: pose.0, y: pose.1, heading: pose.2 };
        let velocity = Velocity { v: velocity.0, omega: velocity.1 };
        let goal = Goal { x: goal.0, y: goal.1, heading: goal.2 };
        let decision = costmap.with_view(py, |view| {
            self.inner.compute(pose, velocity, &path, goal, &view).map_err(|e| Error::from(e).into())
        })?;
        let out = PyDict::new(py);
        match decision {
            Decision::Drive { command, trajectory, score, valid } => {
                out.set_item("kind", "drive")?;
                out.set_item("v", command.v)?;
                out.set_item("omega", command.omega)?;
                out.set_item("score", score)?;
                out.set_item("valid", valid)?;
                let flat: Vec<f64> = trajectory.poses.iter().flat_map(|p| [p.x, p.y, p.heading]).collect();
                out.set_item("trajectory", PyArray1::from_vec(py, flat).reshape([trajectory.poses.len(), 3])?)?;
            }
            Decision::Reached => out.set_item("kind", "reached")?,
            Decision::Blocked { reason } => {
                out.set_item("kind", "blocked")?;
                out.set_item("reason", reason)?;
            }
        }
        Ok(out)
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

fn get<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    d.get_item(key)?.ok_or_else(|| value_error(format!("event needs {key:?}")))?.extract().map_err(Into::into)
}

fn event_of(d: &Bound<'_, PyDict>) -> PyResult<Event> {
    let kind: String = get(d, "kind")?;
    let reason = || -> PyResult<String> { Ok(d.get_item("reason")?.map(|r| r.to_string()).unwrap_or_default()) };
    Ok(match kind.as_str() {
        "tick" => Event::Tick { t_s: get(d, "t")?, x: get(d, "x")?, y: get(d, "y")?, heading: get(d, "heading")? },
        "pose_ready" => Event::PoseReady,
        "goal" => {
            let source: String = get(d, "source")?;
            let source = match source.as_str() {
                "operator" => GoalSource::Operator,
                "classifier" => GoalSource::Classifier,
                other => return Err(value_error(format!("goal source {other:?}: use operator or classifier"))),
            };
            Event::Goal(GoalRequest { id: get(d, "id")?, x: get(d, "x")?, y: get(d, "y")?, source })
        }
        "faced" => Event::Faced,
        "sweep_done" => Event::SweepDone,
        "planned" => Event::Planned { length_m: get(d, "length_m")? },
        "plan_failed" => Event::PlanFailed { reason: reason()? },
        "blocked" => Event::Blocked { reason: reason()? },
        "goal_reached" => Event::GoalReached,
        "forward" => Event::OperatorForward { distance_m: get(d, "distance_m")? },
        "turn" => Event::OperatorTurn { angle_rad: get(d, "angle_rad")? },
        "back_up" => Event::OperatorBackUp { distance_m: get(d, "distance_m")? },
        "motion_done" => Event::MotionDone,
        "cancel" => Event::Cancel,
        other => return Err(value_error(format!("unknown event kind {other:?}"))),
    })
}

fn action_dict<'py>(py: Python<'py>, a: &Action) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match a {
        Action::Stop => d.set_item("kind", "stop")?,
        Action::FaceGoal { x, y } => {
            d.set_item("kind", "face_goal")?;
            d.set_item("x", x)?;
            d.set_item("y", y)?;
        }
        Action::Sweep => d.set_item("kind", "sweep")?,
        Action::Plan { x, y } => {
            d.set_item("kind", "plan")?;
            d.set_item("x", x)?;
            d.set_item("y", y)?;
        }
        Action::FollowPlan => d.set_item("kind", "follow")?,
        Action::Forward { distance_m } => {
            d.set_item("kind", "forward")?;
            d.set_item("distance_m", distance_m)?;
        }
        Action::Turn { angle_rad } => {
            d.set_item("kind", "turn")?;
            d.set_item("angle_rad", angle_rad)?;
        }
        Action::BackUp { distance_m } => {
            d.set_item("kind", "back_up")?;
            d.set_item("distance_m", distance_m)?;
        }
        Action::GoalDone { id } => {
            d.set_item("kind", "goal_done")?;
            d.set_item("id", id)?;
        }
        Action::GoalAbandoned { id, reason } => {
            d.set_item("kind", "goal_abandoned")?;
            d.set_item("id", id)?;
            d.set_item("reason", reason)?;
        }
    }
    Ok(d)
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

    /// handle(event: dict) -> list of action dicts. Raises MissionTransitionError for an
    /// event the current state cannot take (nothing changes).
    fn handle<'py>(&mut self, py: Python<'py>, event: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyList>> {
        let event = event_of(event)?;
        let actions = self.inner.handle(event).map_err(Error::from)?;
        let list = PyList::empty(py);
        for a in &actions {
            list.append(action_dict(py, a)?)?;
        }
        Ok(list)
    }

    /// "Initial", "Wait", "Scan/facing", "Scan/sweeping", "Scan/planning", "Follow", ...
    #[getter]
    fn state(&self) -> String {
        state_name(self.inner.state())
    }

    /// The current goal (id, x, y, source) or None.
    #[getter]
    fn goal(&self) -> Option<(u64, f64, f64, &'static str)> {
        self.inner
            .goal()
            .map(|g| (g.id, g.x, g.y, if g.source == GoalSource::Operator { "operator" } else { "classifier" }))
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
