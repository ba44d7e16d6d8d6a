//! The one robot model and the guard (rascal_core::RobotModel, rascal_control::Guard),
//! and the parameter tables of the navigator's groups (`mapping.*`, `mission.*`).

use crate::costmap::PyCostmap;
use crate::mission::PyPose2;
use crate::params::{configure_group, table};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rascal_control::{Guard, GuardConfig, Pose2, Velocity};
use rascal_core::RobotModel;
use rascal_mapping::MappingConfig;
use rascal_mission::NavigatorConfig;
use rascal_sim::config::RoverConfig;

/// RobotModel(params=None): the rover as every stage sees it, from the `rover.*` keys
/// of a parameter dict (other keys are ignored; a bad rover key is InvalidConfig).
#[pyclass(name = "RobotModel", module = "rascal_nav", frozen)]
#[derive(Clone)]
pub struct PyRobotModel {
    pub inner: RobotModel,
}

#[pymethods]
impl PyRobotModel {
    #[new]
    #[pyo3(signature = (params = None))]
    fn new(params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let rover: RoverConfig = configure_group(params, "rover.")?;
        Ok(Self { inner: rover.model() })
    }

    #[getter]
    fn length_m(&self) -> f64 {
        self.inner.length_m
    }
    #[getter]
    fn width_m(&self) -> f64 {
        self.inner.width_m
    }
    #[getter]
    fn clearance_m(&self) -> f64 {
        self.inner.clearance_m
    }
    #[getter]
    fn arm_reach_m(&self) -> f64 {
        self.inner.arm_reach_m
    }
    #[getter]
    fn max_speed_mps(&self) -> f64 {
        self.inner.max_speed_mps
    }
    #[getter]
    fn max_yaw_rate_radps(&self) -> f64 {
        self.inner.max_yaw_rate_radps
    }
    #[getter]
    fn max_accel_mps2(&self) -> f64 {
        self.inner.max_accel_mps2
    }
    #[getter]
    fn max_yaw_accel_radps2(&self) -> f64 {
        self.inner.max_yaw_accel_radps2
    }
    #[getter]
    fn response_tau_s(&self) -> f64 {
        self.inner.response_tau_s
    }
    /// Half the smaller side [m].
    #[getter]
    fn inscribed_radius_m(&self) -> f64 {
        self.inner.inscribed_radius_m()
    }
    /// Half the diagonal [m].
    #[getter]
    fn circumscribed_radius_m(&self) -> f64 {
        self.inner.circumscribed_radius_m()
    }
    /// The arm's reach from the rover's centre [m].
    #[getter]
    fn reach_from_centre_m(&self) -> f64 {
        self.inner.reach_from_centre_m()
    }

    /// respond(v, omega, v_cmd, omega_cmd, dt_s) -> (v, omega) after dt_s of the command.
    fn respond(&self, v: f64, omega: f64, v_cmd: f64, omega_cmd: f64, dt_s: f64) -> (f64, f64) {
        self.inner.respond(v, omega, v_cmd, omega_cmd, dt_s)
    }

    /// The model as a dict of its fields.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let m = &self.inner;
        for (k, v) in [
            ("length_m", m.length_m),
            ("width_m", m.width_m),
            ("clearance_m", m.clearance_m),
            ("arm_reach_m", m.arm_reach_m),
            ("max_speed_mps", m.max_speed_mps),
            ("max_yaw_rate_radps", m.max_yaw_rate_radps),
            ("max_accel_mps2", m.max_accel_mps2),
            ("max_yaw_accel_radps2", m.max_yaw_accel_radps2),
            ("response_tau_s", m.response_tau_s),
        ] {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("RobotModel({:?})", self.inner)
    }
}

fn pose(p: PyRef<'_, PyPose2>) -> Pose2 {
    (*p).into()
}

/// The pose moved `back_m` backwards along its heading.
fn moved_back(p: PyRef<'_, PyPose2>, back_m: f64) -> Pose2 {
    Pose2 { x: p.x - back_m * p.heading.cos(), y: p.y - back_m * p.heading.sin(), heading: p.heading }
}

/// Guard(model, margin_m=0.05, command_s=0.1, step_s=0.05): the collision monitor on the
/// rover's own map. Poses are Pose2; cell sets are sorted flat indices.
#[pyclass(name = "Guard", module = "rascal_nav")]
pub struct PyGuard {
    inner: Guard,
}

#[pymethods]
impl PyGuard {
    #[new]
    #[pyo3(signature = (model, margin_m = 0.05, command_s = 0.1, step_s = 0.05))]
    fn new(model: &PyRobotModel, margin_m: f64, command_s: f64, step_s: f64) -> PyResult<Self> {
        if !(margin_m.is_finite() && margin_m >= 0.0 && command_s > 0.0 && step_s > 0.0) {
            return Err(crate::errors::InvalidConfig::new_err(format!(
                "guard: margin_m {margin_m} must be >= 0, command_s {command_s} and step_s {step_s} > 0"
            )));
        }
        Ok(Self { inner: Guard::new(model.inner, GuardConfig { margin_m, command_s, step_s }) })
    }

    /// The rover was sent (v, omega) for dt_s: the velocity it has follows its response.
    fn commanded(&mut self, v: f64, omega: f64, dt_s: f64) {
        self.inner.commanded(v, omega, dt_s);
    }

    /// The velocity the rover has by its response (v, omega).
    #[getter]
    fn velocity(&self) -> (f64, f64) {
        let v = self.inner.velocity();
        (v.v, v.omega)
    }

    /// Every cell under the footprint at `pose` (sorted flat indices).
    fn cells_under<'py>(
        &mut self,
        py: Python<'py>,
        pose: PyRef<'_, PyPose2>,
        costmap: &PyCostmap,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let cells = costmap.with_view(py, |view| Ok(self.inner.cells_under(&self::pose(pose), &view)))?;
        Ok(PyArray1::from_vec(py, cells.into_iter().map(|k| k as i64).collect()))
    }

    /// The lethal cells under the footprint at `pose` moved `back_m` backwards.
    #[pyo3(signature = (pose, costmap, back_m = 0.0))]
    fn lethal_under<'py>(
        &mut self,
        py: Python<'py>,
        pose: PyRef<'_, PyPose2>,
        costmap: &PyCostmap,
        back_m: f64,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let cells = costmap.with_view(py, |view| Ok(self.inner.lethal_under(&moved_back(pose, back_m), &view)))?;
        Ok(PyArray1::from_vec(py, cells.into_iter().map(|k| k as i64).collect()))
    }

    /// The footprint at `pose` moved `back_m` backwards is on a lethal cell not in `covered`.
    #[pyo3(signature = (pose, costmap, covered, back_m = 0.0))]
    fn enters_lethal_at(
        &mut self,
        py: Python<'_>,
        pose: PyRef<'_, PyPose2>,
        costmap: &PyCostmap,
        covered: PyReadonlyArray1<'_, i64>,
        back_m: f64,
    ) -> PyResult<bool> {
        let covered = indices(&covered);
        costmap.with_view(py, |view| Ok(self.inner.enters_lethal_at(&moved_back(pose, back_m), &view, &covered)))
    }

    /// Holding `cmd` (v, omega) one tick and then braking puts the footprint on a lethal
    /// cell it is not on at `pose`, or the grown footprint on one it is not on there.
    fn command_enters_lethal(
        &mut self,
        py: Python<'_>,
        pose: PyRef<'_, PyPose2>,
        cmd: (f64, f64),
        costmap: &PyCostmap,
    ) -> PyResult<bool> {
        let cmd = Velocity { v: cmd.0, omega: cmd.1 };
        costmap.with_view(py, |view| Ok(self.inner.command_enters_lethal(self::pose(pose), cmd, &view)))
    }

    /// The poses (x, y, heading) of holding `cmd` one tick and braking, from the velocity it has.
    fn braking_path(&self, pose: PyRef<'_, PyPose2>, cmd: (f64, f64)) -> Vec<(f64, f64, f64)> {
        let path = self.inner.braking_path(self::pose(pose), Velocity { v: cmd.0, omega: cmd.1 });
        path.into_iter().map(|p| (p.x, p.y, p.heading)).collect()
    }

    /// A lethal cell within `margin_m` of the circle the corners sweep turning in place.
    fn obstacle_in_turning_circle(
        &self,
        py: Python<'_>,
        pose: PyRef<'_, PyPose2>,
        costmap: &PyCostmap,
        margin_m: f64,
    ) -> PyResult<bool> {
        costmap.with_view(py, |view| Ok(self.inner.obstacle_in_turning_circle(&self::pose(pose), &view, margin_m)))
    }
}

fn indices(a: &PyReadonlyArray1<'_, i64>) -> Vec<usize> {
    let mut v: Vec<usize> = a.as_array().iter().filter(|&&k| k >= 0).map(|&k| k as usize).collect();
    v.sort_unstable();
    v
}

/// mapping_params(overrides=None) -> list of dicts: the `mapping.*` keys with their values.
#[pyfunction]
#[pyo3(signature = (overrides = None))]
pub fn mapping_params<'py>(py: Python<'py>, overrides: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyList>> {
    let config: MappingConfig = configure_group(overrides, "mapping.")?;
    table(py, &config, "mapping.")
}

/// navigator_params(overrides=None) -> list of dicts: the `mission.*` keys with their values.
#[pyfunction]
#[pyo3(signature = (overrides = None))]
pub fn navigator_params<'py>(py: Python<'py>, overrides: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyList>> {
    let config: NavigatorConfig = configure_group(overrides, "mission.")?;
    table(py, &config, "mission.")
}
