//! Python bindings of rascal-nav: the only crate that knows pyo3. Each binding
//! converts its inputs, calls one Rust function with the GIL released, and
//! converts the output; errors map one variant to one exception (errors.rs).

mod costmap;
mod detach;
mod errors;
mod estimation;
mod geodesy;
mod guard;
mod mapping;
mod memory;
mod mission;
mod params;
mod planning;
mod sim;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<costmap::PyCostmap>()?;
    m.add_class::<planning::PyPlanner>()?;
    m.add_function(wrap_pyfunction!(planning::plan, m)?)?;
    m.add_class::<sim::PySimulator>()?;
    m.add_class::<estimation::PyPoseUkf>()?;
    m.add_class::<estimation::PyAttitudeUkf>()?;
    m.add_function(wrap_pyfunction!(estimation::localize, m)?)?;
    m.add_function(wrap_pyfunction!(estimation::upf_params, m)?)?;
    m.add_class::<estimation::PyLocalizer>()?;
    m.add_class::<estimation::PyOdometryLocalizer>()?;
    m.add_function(wrap_pyfunction!(estimation::localize_odometry, m)?)?;
    m.add_function(wrap_pyfunction!(geodesy::geodetic_to_enu, m)?)?;
    m.add_function(wrap_pyfunction!(geodesy::enu_to_geodetic, m)?)?;
    m.add_function(wrap_pyfunction!(sim::scenario_params, m)?)?;
    m.add_class::<mapping::PyMapper>()?;
    m.add_function(wrap_pyfunction!(mapping::inflate, m)?)?;
    m.add_class::<mission::PyController>()?;
    m.add_class::<mission::PyMission>()?;
    m.add_class::<mission::PyPose2>()?;
    m.add_class::<mission::PyEvent>()?;
    m.add_class::<mission::PyAction>()?;
    m.add_class::<mission::PyMissionGoal>()?;
    m.add_class::<mission::PyDecision>()?;
    m.add_class::<guard::PyRobotModel>()?;
    m.add_class::<guard::PyGuard>()?;
    m.add_function(wrap_pyfunction!(guard::mapping_params, m)?)?;
    m.add_function(wrap_pyfunction!(guard::navigator_params, m)?)?;
    errors::register(m)?;
    Ok(())
}
