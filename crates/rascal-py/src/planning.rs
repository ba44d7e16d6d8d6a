use crate::costmap::PyCostmap;
use crate::detach::detached;
use crate::errors::{Error, invalid_config};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rascal_core::{Cell, GridGeometry};
use rascal_planning::{AStar, CostModel, PlannerConfig, Search, shorten_path};

fn config(
    cost_weight: f64,
    lethal: i64,
    unknown_cost: Option<i64>,
    diagonal: bool,
    corner_cutting: bool,
    bidirectional: Option<bool>,
    threads: i64,
) -> PyResult<PlannerConfig> {
    let threads = usize::try_from(threads)
        .ok()
        .filter(|&t| t >= 1)
        .ok_or_else(|| invalid_config("threads", threads, "must be >= 1"))?;
    let lethal = u8::try_from(lethal)
        .ok()
        .filter(|&l| l >= 1)
        .ok_or_else(|| invalid_config("lethal", lethal, "must be in 1..=255"))?;
    let unknown_cost = match unknown_cost {
        None => None,
        Some(u) => Some(
            u8::try_from(u)
                .ok()
                .ok_or_else(|| invalid_config("unknown_cost", u, "must be a graded cost in 0..=252, or None"))?,
        ),
    };
    let search = match bidirectional {
        None => Search::Auto,
        Some(false) => Search::OneWay,
        Some(true) => Search::Bidirectional,
    };
    let config = PlannerConfig { cost_weight, lethal, unknown_cost, diagonal, corner_cutting, search, threads };
    config.validate().map_err(Error::from)?;
    Ok(config)
}

fn cells_array<'py>(py: Python<'py>, cells: &[Cell]) -> PyResult<Bound<'py, PyArray2<i64>>> {
    let flat: Vec<i64> = cells.iter().flat_map(|c| [c.row as i64, c.col as i64]).collect();
    PyArray1::from_vec(py, flat).reshape([cells.len(), 2])
}

fn world_array<'py>(py: Python<'py>, geometry: &GridGeometry, cells: &[Cell]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = cells
        .iter()
        .flat_map(|&c| {
            let (x, y) = geometry.cell_to_world(c);
            [x, y]
        })
        .collect();
    PyArray1::from_vec(py, flat).reshape([cells.len(), 2])
}

/// Runs one search and returns a dict of numpy arrays and numbers (wrapped into
/// `rascal_nav.Plan` by the Python layer).
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    astar: &mut AStar,
    costmap: &PyCostmap,
    start: (i64, i64),
    goal: (i64, i64),
    config: PlannerConfig,
    shorten: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let geometry = costmap.geometry;
    // g-costs, parents, the open list and the closed set, both ways: about 40 bytes a cell.
    crate::memory::ensure_fits(
        40.0 * geometry.len() as f64,
        &format!("a plan on {} x {} cells", geometry.rows, geometry.cols),
    )?;
    let (plan, shortened) = costmap.with_view(py, |view| {
        detached(py, || -> Result<_, Error> {
            let plan = astar.plan(&view, start, goal, &config)?;
            let shortened = if shorten {
                let model = CostModel::new(&config, geometry.resolution_m)?;
                Some(shorten_path(&view, &model, &plan.cells))
            } else {
                None
            };
            Ok((plan, shortened))
        })
    })?;
    let out = PyDict::new(py);
    out.set_item("cells", cells_array(py, &plan.cells)?)?;
    out.set_item("waypoints", world_array(py, &geometry, &plan.cells)?)?;
    out.set_item("cost", plan.cost)?;
    out.set_item("expansions", plan.expansions)?;
    if let Some(s) = shortened {
        out.set_item("shortened_cells", cells_array(py, &s.waypoints)?)?;
        out.set_item("shortened_waypoints", world_array(py, &geometry, &s.waypoints)?)?;
        out.set_item("shortened_cost", s.cost)?;
        out.set_item("segment_model_cost", s.original_cost)?;
    }
    Ok(out)
}

/// plan(costmap, start, goal, cost_weight, lethal, unknown_cost, diagonal, corner_cutting, shorten) -> dict
///
/// Exact A* from `start` to `goal` (`(row, col)`), GIL released while searching.
#[pyfunction]
#[pyo3(signature = (costmap, start, goal, cost_weight = 1.0, lethal = 253, unknown_cost = Some(128), diagonal = true, corner_cutting = false, bidirectional = None, threads = 1, shorten = false))]
#[allow(clippy::too_many_arguments)]
pub fn plan<'py>(
    py: Python<'py>,
    costmap: PyRef<'py, PyCostmap>,
    start: (i64, i64),
    goal: (i64, i64),
    cost_weight: f64,
    lethal: i64,
    unknown_cost: Option<i64>,
    diagonal: bool,
    corner_cutting: bool,
    bidirectional: Option<bool>,
    threads: i64,
    shorten: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let config = config(cost_weight, lethal, unknown_cost, diagonal, corner_cutting, bidirectional, threads)?;
    // One planner per thread keeps its buffers between calls: a fresh 1000 x 1000 search
    // would otherwise fault in ~20 MB of new pages every time.
    THREAD_PLANNER.with_borrow_mut(|astar| run(py, astar, &costmap, start, goal, config, shorten))
}

thread_local! {
    static THREAD_PLANNER: std::cell::RefCell<AStar> = std::cell::RefCell::new(AStar::new());
}

/// A planner that keeps its search buffers between calls: many plans on maps of
/// one size (a benchmark's scenarios, a mission's replans) skip the allocation.
#[pyclass(name = "Planner", module = "rascal_nav")]
pub struct PyPlanner {
    astar: AStar,
    config: PlannerConfig,
}

#[pymethods]
impl PyPlanner {
    #[new]
    #[pyo3(signature = (cost_weight = 1.0, lethal = 253, unknown_cost = Some(128), diagonal = true, corner_cutting = false, bidirectional = None, threads = 1))]
    fn new(
        cost_weight: f64,
        lethal: i64,
        unknown_cost: Option<i64>,
        diagonal: bool,
        corner_cutting: bool,
        bidirectional: Option<bool>,
        threads: i64,
    ) -> PyResult<Self> {
        let config = config(cost_weight, lethal, unknown_cost, diagonal, corner_cutting, bidirectional, threads)?;
        Ok(Self { astar: AStar::new(), config })
    }

    #[pyo3(signature = (costmap, start, goal, shorten = false))]
    fn plan<'py>(
        &mut self,
        py: Python<'py>,
        costmap: PyRef<'py, PyCostmap>,
        start: (i64, i64),
        goal: (i64, i64),
        shorten: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let config = self.config;
        run(py, &mut self.astar, &costmap, start, goal, config, shorten)
    }
}
