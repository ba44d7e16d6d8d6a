use crate::errors::Error;
use crate::params::configure;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rascal_core::GridGeometry;
use rascal_mapping::{GlobalMap, Inflation, MappingConfig, Mount, Pose3, Scan, Tilt};

fn value_error(message: String) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(message)
}

fn grid<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    data: &[T],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    PyArray1::from_slice(py, data).reshape([rows, cols])
}

/// A costmap window and the world position of its cell (0, 0)'s corner.
type CellsAndOrigin<'py> = (Bound<'py, PyArray2<u8>>, (f64, f64));

/// Mapper(rows, cols, resolution, origin, mount=(0.35, 0.45, 0.05), config=None)
///
/// A global map (rascal_mapping::GlobalMap) over a fixed grid; `integrate` adds one
/// sweep. `mount` is (tilt axis ahead of the body origin, tilt axis above it, optical
/// centre above the axis) [m].
#[pyclass(name = "Mapper", module = "rascal_nav")]
pub struct PyMapper {
    map: GlobalMap,
    mount: Mount,
}

#[pymethods]
impl PyMapper {
    #[new]
    #[pyo3(signature = (rows, cols, resolution, origin, mount = (0.35, 0.45, 0.05), config = None))]
    fn new(
        rows: usize,
        cols: usize,
        resolution: f64,
        origin: (f64, f64),
        mount: (f64, f64, f64),
        config: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut config: MappingConfig = configure(config)?;
        config.resolution_m = resolution;
        // Log-odds, ground heights, classes, costs and observation counts: ~48 bytes a cell.
        crate::memory::ensure_fits(48.0 * rows as f64 * cols as f64, &format!("a map of {rows} x {cols} cells"))?;
        let geometry = GridGeometry::new(rows, cols, resolution, origin).map_err(Error::from)?;
        let map = GlobalMap::new(geometry, config).map_err(Error::from)?;
        Ok(Self { map, mount: Mount { mount_x_m: mount.0, mount_z_m: mount.1, offset_z_m: mount.2 } })
    }

    /// Every mapping parameter: (key, unit, meaning, default, min, max).
    #[staticmethod]
    fn params() -> Vec<crate::params::ParamRow> {
        crate::params::param_rows::<MappingConfig>()
    }

    /// integrate(scan_t (N,), scan_ranges (N, R) float32, angles (angle_min, increment,
    /// range_min, range_max), tilts (M, 2: t, tilt), poses (K, 7: t, x, y, z, roll, pitch,
    /// yaw)) -> dict
    ///
    /// Assembles the scans into a sweep, builds its terrain, fuses it and re-inflates.
    /// Returns the sweep's points (P, 3) and, over its window (row0, col0, rows, cols) of
    /// the grid: class (0 unknown, 1 ground, 2 obstacle, 3 slope, 4 negative), cost,
    /// inflated (the sweep alone, inflated), hits, ground_z, slope, roughness, cleared;
    /// z_offset (vertical registration) and shared_ground.
    fn integrate<'py>(
        &mut self,
        py: Python<'py>,
        scan_t: PyReadonlyArray1<'py, f64>,
        scan_ranges: PyReadonlyArray2<'py, f32>,
        angles: (f64, f64, f64, f64),
        tilts: PyReadonlyArray2<'py, f64>,
        poses: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (t, ranges, tilts, poses) = (scan_t.as_array(), scan_ranges.as_array(), tilts.as_array(), poses.as_array());
        if ranges.nrows() != t.len() {
            return Err(value_error(format!("{} scan times for {} rows of ranges", t.len(), ranges.nrows())));
        }
        if tilts.ncols() < 2 || poses.ncols() < 7 {
            return Err(value_error("tilts need (t, tilt) columns, poses (t, x, y, z, roll, pitch, yaw)".into()));
        }
        let rows: Vec<Vec<f32>> = ranges.rows().into_iter().map(|r| r.to_vec()).collect();
        let tilts: Vec<Tilt> = tilts.rows().into_iter().map(|r| Tilt { t_s: r[0], tilt_rad: r[1] }).collect();
        let poses: Vec<Pose3> = poses
            .rows()
            .into_iter()
            .map(|r| Pose3 { t_s: r[0], x: r[1], y: r[2], z: r[3], roll: r[4], pitch: r[5], yaw: r[6] })
            .collect();
        let times: Vec<f64> = t.to_vec();
        let (mount, max_range) = (self.mount, self.map.config.max_range_m);
        let map = &mut self.map;
        let (sweep, update, inflated) = crate::detach::detached(py, || -> Result<_, Error> {
            let scans: Vec<Scan<'_>> = times
                .iter()
                .zip(&rows)
                .map(|(&t_s, r)| Scan {
                    t_s,
                    angle_min: angles.0,
                    angle_increment: angles.1,
                    range_min: angles.2,
                    range_max: angles.3,
                    ranges: r,
                })
                .collect();
            let sweep = rascal_mapping::assemble(&scans, &tilts, &poses, &mount, max_range)?;
            let update = map.integrate(&sweep);
            let inflated = update.as_ref().map(|u| map.inflate_terrain(&u.terrain));
            Ok((sweep, update, inflated))
        })?;
        let out = PyDict::new(py);
        let flat: Vec<f32> = sweep.points.iter().flatten().copied().collect();
        out.set_item("points", PyArray1::from_vec(py, flat).reshape([sweep.points.len(), 3])?)?;
        out.set_item("no_return", sweep.no_return)?;
        let Some(u) = update else {
            out.set_item("window", py.None())?;
            return Ok(out);
        };
        let t = &u.terrain;
        let (r, c) = (t.geometry.rows, t.geometry.cols);
        out.set_item("window", (u.row0, u.col0, r, c))?;
        out.set_item("origin", t.geometry.origin)?;
        let class: Vec<u8> = t.class.iter().map(|&k| k as u8).collect();
        out.set_item("class", grid(py, &class, r, c)?)?;
        out.set_item("cost", grid(py, &t.cost, r, c)?)?;
        out.set_item("inflated", grid(py, &inflated.unwrap_or_default(), r, c)?)?;
        out.set_item("hits", grid(py, &t.hits, r, c)?)?;
        out.set_item("ground_z", grid(py, &t.ground_z, r, c)?)?;
        out.set_item("slope", grid(py, &t.slope_rad, r, c)?)?;
        out.set_item("roughness", grid(py, &t.roughness_m, r, c)?)?;
        let cleared: Vec<u8> = t.cleared.iter().map(|&b| u8::from(b)).collect();
        out.set_item("cleared", grid(py, &cleared, r, c)?)?;
        out.set_item("z_offset", u.z_offset_m)?;
        out.set_item("shared_ground", u.shared_ground)?;
        Ok(out)
    }

    /// The inflated global costmap (rows, cols), a copy.
    #[getter]
    fn costmap<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let g = self.map.geometry;
        grid(py, self.map.costmap(), g.rows, g.cols)
    }

    /// The global costmap before inflation.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let g = self.map.geometry;
        grid(py, self.map.base(), g.rows, g.cols)
    }

    #[getter]
    fn ground_z<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let g = self.map.geometry;
        grid(py, self.map.ground_z(), g.rows, g.cols)
    }

    #[getter]
    fn log_odds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let g = self.map.geometry;
        grid(py, self.map.log_odds(), g.rows, g.cols)
    }

    /// Each cell's class as the map holds it (0 unknown, 1 ground, 2 obstacle, 3 slope,
    /// 4 negative).
    #[getter]
    fn classes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let g = self.map.geometry;
        let classes: Vec<u8> = self.map.classes().into_iter().map(|c| c as u8).collect();
        grid(py, &classes, g.rows, g.cols)
    }

    /// Sweeps whose returns landed in each cell.
    #[getter]
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u16>>> {
        let g = self.map.geometry;
        grid(py, self.map.observations(), g.rows, g.cols)
    }

    /// Cells the fused heights show as a ledge's top (lethal for that alone or not).
    #[getter]
    fn ledges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let g = self.map.geometry;
        grid(py, self.map.ledges(), g.rows, g.cols)
    }

    #[getter]
    fn sweeps(&self) -> u64 {
        self.map.sweeps
    }

    /// How near each sweep's sensor ledges are looked for in the fused heights
    /// (mapping.ledge_reach_m; 0: not at all). Spurious returns put ground at heights
    /// it is not, so a navigator that knows of them stops looking.
    #[getter]
    fn ledge_reach_m(&self) -> f64 {
        self.map.config.ledge_reach_m
    }

    #[setter]
    fn set_ledge_reach_m(&mut self, reach_m: f64) -> PyResult<()> {
        if !(reach_m.is_finite() && reach_m >= 0.0) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "ledge_reach_m = {reach_m}: must be a finite distance of 0 m or more"
            )));
        }
        self.map.config.ledge_reach_m = reach_m;
        Ok(())
    }

    /// local_costmap(x, y, size) -> (cells, origin): the inflated map's window centred on
    /// (x, y), `size` metres across (unknown outside the grid).
    fn local_costmap<'py>(&self, py: Python<'py>, x: f64, y: f64, size: f64) -> PyResult<CellsAndOrigin<'py>> {
        let local = self.map.local_costmap(x, y, size);
        let g = local.geometry;
        Ok((grid(py, &local.cells, g.rows, g.cols)?, g.origin))
    }
}

/// inflate(cells (rows, cols) uint8, resolution, inscribed_radius, inflation_radius,
/// cost_scaling_factor) -> uint8 array: Nav2's inflation (rascal_mapping::inflate).
#[pyfunction]
pub fn inflate<'py>(
    py: Python<'py>,
    cells: PyReadonlyArray2<'py, u8>,
    resolution: f64,
    inscribed_radius: f64,
    inflation_radius: f64,
    cost_scaling_factor: f64,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    for (name, v) in
        [("resolution", resolution), ("inscribed_radius", inscribed_radius), ("inflation_radius", inflation_radius)]
    {
        if !(v.is_finite() && v >= 0.0) || (name == "resolution" && v <= 0.0) {
            return Err(crate::errors::InvalidConfig::new_err(format!("{name} = {v}: must be finite and positive")));
        }
    }
    let shape = cells.shape().to_vec();
    let owned;
    let data: &[u8] = match cells.as_slice() {
        Ok(s) => s,
        Err(_) => {
            owned = cells.as_array().iter().copied().collect::<Vec<u8>>();
            &owned
        }
    };
    // Past the map's diagonal every cell is within reach already: the same result, and
    // a cost table the size of the map at most.
    let diagonal = (shape[0] as f64).hypot(shape[1] as f64) * resolution;
    let inflation = Inflation::new(resolution, inscribed_radius, inflation_radius.min(diagonal), cost_scaling_factor);
    let out = crate::detach::detached(py, || -> Result<_, Error> { Ok(inflation.inflate(data, shape[1])) })?;
    grid(py, &out, shape[0], shape[1])
}
