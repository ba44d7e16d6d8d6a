use crate::errors::Error;
use crate::sim::to_value;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rascal_core::params::Params;
use rascal_estimation::pose::GpsOutcome;
use rascal_estimation::{PoseUkf, PoseUkfConfig};

/// The paper's pose UKF over [x, y, heading] (see rascal_nav.localization).
#[pyclass(name = "PoseUkf", module = "rascal_nav")]
pub struct PyPoseUkf {
    filter: PoseUkf,
}

#[pymethods]
impl PyPoseUkf {
    #[new]
    #[pyo3(signature = (config, x = 0.0, y = 0.0, heading = 0.0))]
    fn new(config: &Bound<'_, PyDict>, x: f64, y: f64, heading: f64) -> PyResult<Self> {
        let mut c = PoseUkfConfig::default();
        for (key, value) in config.iter() {
            let key: String = key.extract()?;
            c.set(&key, &to_value(&value)?).map_err(Error::from)?;
        }
        Ok(Self { filter: PoseUkf::new(c, x, y, heading) })
    }

    /// Every parameter: (key, unit, doc, default, min, max).
    #[staticmethod]
    fn params() -> Vec<(String, &'static str, &'static str, String, f64, f64)> {
        PoseUkfConfig::default()
            .params()
            .into_iter()
            .map(|p| (p.key, p.unit, p.doc, p.default.to_string(), p.min, p.max))
            .collect()
    }

    fn predict_yaw_rate(&mut self, yaw_rate: f64, dt: f64) -> PyResult<()> {
        self.filter.predict_yaw_rate(yaw_rate, dt).map_err(|e| Error::from(e).0)
    }

    fn predict_encoders(&mut self, left: f64, right: f64, roll: f64, pitch: f64) -> PyResult<()> {
        self.filter.predict_encoders(left, right, roll, pitch).map_err(|e| Error::from(e).0)
    }

    /// Returns (outcome, nis): outcome is "fused", "fused+heading", "gated" or "reset".
    #[pyo3(signature = (east, north, sigma, heading = None, speed = 0.0, yaw_rate = 0.0))]
    fn update_gps(
        &mut self,
        east: f64,
        north: f64,
        sigma: f64,
        heading: Option<f64>,
        speed: f64,
        yaw_rate: f64,
    ) -> PyResult<(&'static str, f64)> {
        let outcome =
            self.filter.update_gps(east, north, sigma, heading, speed, yaw_rate).map_err(|e| Error::from(e).0)?;
        Ok(match outcome {
            GpsOutcome::Fused { nis, with_heading: false } => ("fused", nis),
            GpsOutcome::Fused { nis, with_heading: true } => ("fused+heading", nis),
            GpsOutcome::Gated { nis } => ("gated", nis),
            GpsOutcome::Reset => ("reset", f64::NAN),
        })
    }

    /// [x, y, heading].
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.filter.state().to_vec())
    }

    /// 3 x 3 covariance.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = &self.filter.ukf.p;
        let rows: Vec<f64> = (0..3).flat_map(|i| (0..3).map(move |j| p[(i, j)])).collect();
        PyArray1::from_vec(py, rows).reshape([3, 3])
    }

    #[getter]
    fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.filter.counters;
        let d = PyDict::new(py);
        d.set_item("gps_fused", c.gps_fused)?;
        d.set_item("gps_heading_fused", c.gps_heading_fused)?;
        d.set_item("gps_gated", c.gps_gated)?;
        d.set_item("gps_resets", c.gps_resets)?;
        d.set_item("rejected_non_finite", c.rejected_non_finite)?;
        d.set_item("cholesky_repairs", self.filter.ukf.cholesky_repairs)?;
        Ok(d)
    }
}

/// Attitude UKF after Kraft (2003): quaternion and gyro bias from gyro and accelerometer.
#[pyclass(name = "AttitudeUkf", module = "rascal_nav")]
pub struct PyAttitudeUkf {
    filter: rascal_estimation::AttitudeUkf,
}

#[pymethods]
impl PyAttitudeUkf {
    /// Starts level from the first accelerometer reading `accel` (yaw 0).
    #[new]
    fn new(config: &Bound<'_, PyDict>, accel: [f64; 3]) -> PyResult<Self> {
        let mut c = rascal_estimation::AttitudeConfig::default();
        for (key, value) in config.iter() {
            let key: String = key.extract()?;
            c.set(&key, &to_value(&value)?).map_err(Error::from)?;
        }
        let q = rascal_estimation::AttitudeUkf::level_from(accel);
        Ok(Self { filter: rascal_estimation::AttitudeUkf::new(c, q) })
    }

    /// Filters a whole IMU stream: t (N), gyro (N, 3) [rad/s], accel (N, 3) [m/s^2].
    /// Returns (N, 4): roll, pitch, yaw [rad] and yaw rate [rad/s] after each sample.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t: numpy::PyReadonlyArray1<'py, f64>,
        gyro: numpy::PyReadonlyArray2<'py, f64>,
        accel: numpy::PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (t, gyro, accel) = (t.as_array(), gyro.as_array(), accel.as_array());
        if gyro.nrows() != t.len() || accel.nrows() != t.len() || gyro.ncols() != 3 || accel.ncols() != 3 {
            return Err(pyo3::exceptions::PyValueError::new_err("t (N), gyro (N, 3) and accel (N, 3) must agree"));
        }
        let mut out = Vec::with_capacity(4 * t.len());
        for i in 0..t.len() {
            if i > 0 {
                let dt = t[i] - t[i - 1];
                self.filter.predict([gyro[(i, 0)], gyro[(i, 1)], gyro[(i, 2)]], dt).map_err(|e| Error::from(e).0)?;
            }
            // A bad sample is skipped, not fatal.
            let _ = self.filter.update_accel([accel[(i, 0)], accel[(i, 1)], accel[(i, 2)]]);
            let [r, p, y] = self.filter.rpy();
            out.extend_from_slice(&[r, p, y, self.filter.yaw_rate()]);
        }
        PyArray1::from_vec(py, out).reshape([t.len(), 4])
    }

    /// Gyro bias estimate [rad/s].
    #[getter]
    fn bias(&self) -> [f64; 3] {
        [self.filter.bias[0], self.filter.bias[1], self.filter.bias[2]]
    }
}
