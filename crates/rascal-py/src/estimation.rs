use crate::errors::Error;
use crate::params::configure;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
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
        let c: PoseUkfConfig = configure(Some(config))?;
        Ok(Self { filter: PoseUkf::new(c, x, y, heading) })
    }

    /// Every parameter: (key, unit, doc, default, min, max).
    #[staticmethod]
    fn params() -> Vec<crate::params::ParamRow> {
        crate::params::param_rows::<PoseUkfConfig>()
    }

    fn predict_yaw_rate(&mut self, yaw_rate: f64, dt: f64) -> PyResult<()> {
        self.filter.predict_yaw_rate(yaw_rate, dt).map_err(|e| Error::from(e).0)
    }

    fn predict_encoders(&mut self, left: f64, right: f64, roll: f64, pitch: f64) -> PyResult<()> {
        self.filter.predict_encoders(left, right, roll, pitch).map_err(|e| Error::from(e).0)
    }

    /// Returns (outcome, nis): outcome is "fused", "fused+heading", "gated", "reset" or "poor".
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
            GpsOutcome::Poor => ("poor", f64::NAN),
        })
    }

    /// [x, y, heading, gyro yaw-rate bias].
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.filter.ukf.x.iter().copied().collect())
    }

    /// 4 x 4 covariance of `x`.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = &self.filter.ukf.p;
        let n = rascal_estimation::pose::N;
        let rows: Vec<f64> = (0..n).flat_map(|i| (0..n).map(move |j| p[(i, j)])).collect();
        PyArray1::from_vec(py, rows).reshape([n, n])
    }

    #[getter]
    fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.filter.counters;
        let d = PyDict::new(py);
        d.set_item("gps_fused", c.gps_fused)?;
        d.set_item("gps_heading_fused", c.gps_heading_fused)?;
        d.set_item("gps_gated", c.gps_gated)?;
        d.set_item("gps_resets", c.gps_resets)?;
        d.set_item("gps_poor", c.gps_poor)?;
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
        let c: rascal_estimation::AttitudeConfig = configure(Some(config))?;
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

/// upf_params() -> the particle filter's parameters: (key, unit, doc, default, min, max).
#[pyfunction]
pub fn upf_params() -> Vec<crate::params::ParamRow> {
    crate::params::param_rows::<rascal_estimation::UpfConfig>()
}

/// localize(imu, wheels, gps, datum, wheel_radius, ticks_per_rev, attitude=None, pose=None,
/// reorder_window=0.5, magnetometer=None, initial_heading="calibrate", zero_rate_updates=True,
/// filter="ukf", upf=None) -> dict
///
/// `filter`: "ukf" (the paper's pose UKF) or "upf" (its unscented particle filter, which
/// starts at the first good fix with the heading unknown; `upf`: its settings).
///
/// `magnetometer`: (field east, north, up [uT], heading sigma [rad], interval [s]) fuses
/// the IMU's magnetometer (imu columns 7-9) as an absolute heading. `initial_heading`:
/// "calibrate" (the paper's straight drive) or "zero" (start at 0 and converge).
///
/// The whole pipeline over streams laid out as `rascal_nav.sim` batches: imu (N, 10),
/// wheels (M, 3), gps (K, 10). Returns estimates (L, 6: t, x, y, heading, roll, pitch)
/// at the encoder rate, their covariance (L, 6: xx, xy, xh, yy, yh, hh), the GPS NIS values
/// and counters.
#[pyfunction]
#[pyo3(signature = (imu, wheels, gps, datum, wheel_radius, ticks_per_rev, attitude = None, pose = None, reorder_window = rascal_estimation::pipeline::REORDER_WINDOW_S, magnetometer = None, initial_heading = "calibrate", zero_rate_updates = true, filter = "ukf", upf = None))]
#[allow(clippy::too_many_arguments)]
pub fn localize<'py>(
    py: Python<'py>,
    imu: numpy::PyReadonlyArray2<'py, f64>,
    wheels: numpy::PyReadonlyArray2<'py, f64>,
    gps: numpy::PyReadonlyArray2<'py, f64>,
    datum: (f64, f64, f64),
    wheel_radius: f64,
    ticks_per_rev: u32,
    attitude: Option<&Bound<'py, PyDict>>,
    pose: Option<&Bound<'py, PyDict>>,
    reorder_window: f64,
    magnetometer: Option<(f64, f64, f64, f64, f64)>,
    initial_heading: &str,
    zero_rate_updates: bool,
    filter: &str,
    upf: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (imu, wheels, gps) = streams(&imu, &wheels, &gps, ticks_per_rev)?;
    let frame = frame_at(datum);
    let mut config =
        pipeline_config(wheel_radius, ticks_per_rev, attitude, pose, reorder_window, magnetometer, initial_heading)?;
    config.zero_rate_updates = zero_rate_updates;
    config.filter = filter_kind(filter, upf)?;
    let report = crate::detach::detached(py, || -> Result<_, Error> {
        Ok(rascal_estimation::pipeline::localize(&imu, &wheels, &gps, &frame, &config))
    })?;
    report_dict(py, &report)
}

fn report_dict<'py>(py: Python<'py>, report: &rascal_estimation::pipeline::RunReport) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let flat: Vec<f64> = report.estimates.iter().flat_map(|e| [e.t_s, e.x, e.y, e.heading, e.roll, e.pitch]).collect();
    out.set_item("estimates", PyArray1::from_vec(py, flat).reshape([report.estimates.len(), 6])?)?;
    let cov: Vec<f64> = report.estimates.iter().flat_map(|e| e.cov).collect();
    out.set_item("covariance", PyArray1::from_vec(py, cov).reshape([report.estimates.len(), 6])?)?;
    out.set_item("gps_nis", PyArray1::from_vec(py, report.gps_nis.clone()))?;
    for (k, v) in [
        ("gps_fused", report.gps_fused),
        ("gps_heading_fused", report.gps_heading_fused),
        ("gps_gated", report.gps_gated),
        ("gps_resets", report.gps_resets),
        ("gps_poor", report.gps_poor),
        ("gps_no_fix", report.gps_no_fix),
        ("gps_standing", report.gps_standing),
        ("late", report.late),
    ] {
        out.set_item(k, v)?;
    }
    // Rejected messages by reason (rascal_estimation::plausible), and their total.
    out.set_item("rejected", report.rejected.total())?;
    out.set_item("rejected_by_reason", report.rejected.0.clone())?;
    out.set_item("started_at", report.started_at_s)?;
    out.set_item("heading_offset", report.heading_offset_rad)?;
    out.set_item("standing", report.standing_spans.clone())?;
    Ok(out)
}

/// localize_odometry(twist (N, 3: t, v, omega), yaw_rates (K, 2: t, rate), headings (M, 2: t,
/// heading), gps (G, 4: t, east, north, sigma), heading_sigma, pose=None,
/// calibration_distance=8.0, heading_interval=0.0, reorder_window=0.5) -> dict
///
/// The pose UKF on a robot's odometry (rascal_estimation::odometry): empty streams are
/// not fused; with GPS the frame is ENU after the straight-drive calibration.
#[pyfunction]
#[pyo3(signature = (twist, yaw_rates, headings, gps, heading_sigma, pose = None, calibration_distance = 8.0, heading_interval = 0.0, reorder_window = rascal_estimation::pipeline::REORDER_WINDOW_S))]
#[allow(clippy::too_many_arguments)]
pub fn localize_odometry<'py>(
    py: Python<'py>,
    twist: numpy::PyReadonlyArray2<'py, f64>,
    yaw_rates: numpy::PyReadonlyArray2<'py, f64>,
    headings: numpy::PyReadonlyArray2<'py, f64>,
    gps: numpy::PyReadonlyArray2<'py, f64>,
    heading_sigma: f64,
    pose: Option<&Bound<'py, PyDict>>,
    calibration_distance: f64,
    heading_interval: f64,
    reorder_window: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use rascal_estimation::odometry::{EnuFix, Heading, OdometryConfig, OdometryStreams, Twist, YawRate};
    let (twist, rates, headings, gps) = (twist.as_array(), yaw_rates.as_array(), headings.as_array(), gps.as_array());
    let columns = [("twist", twist.ncols(), 3), ("yaw_rates", rates.ncols(), 2), ("headings", headings.ncols(), 2)];
    for (name, have, need) in columns.into_iter().chain([("gps", gps.ncols(), 4)]) {
        if have < need && (name == "twist" || have > 0) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!("{name} needs {need} columns, has {have}")));
        }
    }
    let rows = |a: &numpy::ndarray::ArrayView2<'_, f64>| a.rows().into_iter().map(|r| r.to_vec()).collect::<Vec<_>>();
    let twist: Vec<Twist> = rows(&twist).iter().map(|r| Twist { t_s: r[0], v_mps: r[1], omega_radps: r[2] }).collect();
    let rates: Vec<YawRate> = rows(&rates).iter().map(|r| YawRate { t_s: r[0], yaw_rate: r[1] }).collect();
    let headings: Vec<Heading> = rows(&headings).iter().map(|r| Heading { t_s: r[0], heading: r[1] }).collect();
    let gps: Vec<EnuFix> =
        rows(&gps).iter().map(|r| EnuFix { t_s: r[0], east: r[1], north: r[2], sigma_m: r[3] }).collect();
    let config = OdometryConfig {
        pose: configure(pose)?,
        heading_sigma_rad: heading_sigma,
        calibration_distance_m: calibration_distance,
        heading_interval_s: heading_interval,
        reorder_window_s: reorder_window,
        ..OdometryConfig::default()
    };
    let report = crate::detach::detached(py, || -> Result<_, Error> {
        let streams = OdometryStreams { twist: &twist, yaw_rates: &rates, headings: &headings, gps: &gps };
        Ok(rascal_estimation::odometry::localize_odometry(streams, &config))
    })?;
    report_dict(py, &report)
}

/// (t, x, y, heading, roll, pitch).
type Estimate = (f64, f64, f64, f64, f64, f64);

/// The live form of the merge's stamp check on one stream: Ok to take `t`, else the
/// reason it is rejected (counted by the caller).
fn admitted(clock: &mut rascal_estimation::merge::StreamClock, t: f64) -> Result<(), &'static str> {
    use rascal_estimation::merge::Verdict;
    match clock.admit(t) {
        Verdict::Take => Ok(()),
        Verdict::Late => Err("late"),
        Verdict::Future => Err("future_stamp"),
        Verdict::BadStamp => Err("bad_stamp"),
    }
}

type Streams = (Vec<rascal_core::Imu>, Vec<rascal_core::WheelEncoders>, Vec<rascal_core::GpsFix>);

/// Arrays in the `rascal_nav.sim` batch layout -> messages.
fn streams<'py>(
    imu: &numpy::PyReadonlyArray2<'py, f64>,
    wheels: &numpy::PyReadonlyArray2<'py, f64>,
    gps: &numpy::PyReadonlyArray2<'py, f64>,
    ticks_per_rev: u32,
) -> PyResult<Streams> {
    use rascal_core::{FixStatus, GpsFix, Imu, WheelEncoders};
    let (imu, wheels, gps) = (imu.as_array(), wheels.as_array(), gps.as_array());
    if imu.ncols() < 7 || wheels.ncols() < 3 || gps.ncols() < 10 {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "imu needs 7+ columns, wheels 3, gps 10 (rascal_nav.sim layout)",
        ));
    }
    let imu: Vec<Imu> = imu
        .rows()
        .into_iter()
        .map(|r| {
            let mag = (r.len() >= 10 && r[7].is_finite()).then(|| [r[7], r[8], r[9]]);
            Imu { t_s: r[0], gyro: [r[1], r[2], r[3]], accel: [r[4], r[5], r[6]], mag }
        })
        .collect();
    let wheels: Vec<WheelEncoders> = wheels
        .rows()
        .into_iter()
        .map(|r| WheelEncoders { t_s: r[0], left_ticks: r[1] as i64, right_ticks: r[2] as i64, ticks_per_rev })
        .collect();
    let gps: Vec<GpsFix> = gps
        .rows()
        .into_iter()
        .map(|r| GpsFix {
            t_s: r[0],
            status: if r[1] >= 3.0 {
                FixStatus::Fix3d
            } else if r[1] >= 2.0 {
                FixStatus::Fix2d
            } else {
                FixStatus::NoFix
            },
            lat_deg: r[2],
            lon_deg: r[3],
            alt_m: r[4],
            h_acc_m: r[5],
            v_acc_m: r[6],
            ground_speed_mps: r[7],
            course_deg: r[8],
            num_sats: r[9] as u8,
        })
        .collect();
    Ok((imu, wheels, gps))
}

fn frame_at(datum: (f64, f64, f64)) -> rascal_core::EnuFrame {
    rascal_core::EnuFrame::new(rascal_core::Geodetic { lat_deg: datum.0, lon_deg: datum.1, alt_m: datum.2 })
}

/// "ukf" or "upf" (with the particle filter's settings, keys of UpfConfig).
fn filter_kind(filter: &str, upf: Option<&Bound<'_, PyDict>>) -> PyResult<rascal_estimation::filter::FilterKind> {
    use rascal_estimation::filter::FilterKind;
    match filter {
        "ukf" if upf.is_some_and(|d| !d.is_empty()) => {
            Err(crate::errors::InvalidConfig::new_err("upf settings given with filter = \"ukf\": use filter = \"upf\""))
        }
        "ukf" => Ok(FilterKind::Ukf),
        "upf" => Ok(FilterKind::Upf(configure(upf)?)),
        other => Err(crate::errors::InvalidConfig::new_err(format!("filter = {other:?}: use \"ukf\" or \"upf\""))),
    }
}

fn pipeline_config(
    wheel_radius: f64,
    ticks_per_rev: u32,
    attitude: Option<&Bound<'_, PyDict>>,
    pose: Option<&Bound<'_, PyDict>>,
    reorder_window: f64,
    magnetometer: Option<(f64, f64, f64, f64, f64)>,
    initial_heading: &str,
) -> PyResult<rascal_estimation::pipeline::PipelineConfig> {
    use rascal_estimation::pipeline::InitialHeading;
    let initial_heading = match initial_heading {
        "calibrate" => InitialHeading::Calibrate,
        "zero" => InitialHeading::Zero,
        other => {
            return Err(crate::errors::InvalidConfig::new_err(format!(
                "initial_heading = {other:?}: use \"calibrate\" or \"zero\""
            )));
        }
    };
    Ok(rascal_estimation::pipeline::PipelineConfig {
        geometry: rascal_estimation::pipeline::Wheels { radius_m: wheel_radius, ticks_per_rev },
        attitude: configure(attitude)?,
        pose: configure(pose)?,
        reorder_window_s: reorder_window,
        magnetometer: magnetometer.map(|(e, n, u, sigma, interval)| rascal_estimation::pipeline::MagnetometerAiding {
            field_enu_ut: [e, n, u],
            heading_sigma_rad: sigma,
            interval_s: interval,
        }),
        initial_heading,
        zero_rate_updates: true,
        filter: rascal_estimation::filter::FilterKind::Ukf,
    })
}

/// Localizer(datum, wheel_radius, ticks_per_rev, with_gps=True, attitude=None, pose=None,
/// magnetometer=None, initial_heading="calibrate", odometry_slip=(0, 0),
/// zero_rate_updates=True): the pipeline for a running robot (`odometry_slip`: see
/// `odometry`; `zero_rate_updates`: rascal_estimation::standstill).
/// `feed(imu, wheels, gps)` takes the messages since the last call (batch layout) in
/// stamp order and returns the latest estimate (t, x, y, heading, roll, pitch) or None
/// before the calibration is done.
#[pyclass(name = "Localizer", module = "rascal_nav")]
pub struct PyLocalizer {
    inner: rascal_estimation::pipeline::Localizer,
    ticks_per_rev: u32,
    last: Option<rascal_estimation::pipeline::PoseEstimate>,
    /// Each stream's clock (IMU, wheels, GPS): the live form of the merge's stamp check.
    clocks: [rascal_estimation::merge::StreamClock; 3],
}

#[pymethods]
impl PyLocalizer {
    #[new]
    #[pyo3(signature = (datum, wheel_radius, ticks_per_rev, with_gps = true, attitude = None, pose = None, magnetometer = None, initial_heading = "calibrate", odometry_slip = (0.0, 0.0), zero_rate_updates = true, filter = "ukf", upf = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        datum: (f64, f64, f64),
        wheel_radius: f64,
        ticks_per_rev: u32,
        with_gps: bool,
        attitude: Option<&Bound<'_, PyDict>>,
        pose: Option<&Bound<'_, PyDict>>,
        magnetometer: Option<(f64, f64, f64, f64, f64)>,
        initial_heading: &str,
        odometry_slip: (f64, f64),
        zero_rate_updates: bool,
        filter: &str,
        upf: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (per_slope, per_speed) = odometry_slip;
        if !(per_slope.is_finite() && per_speed.is_finite() && per_slope >= 0.0 && per_speed >= 0.0) {
            return Err(crate::errors::InvalidConfig::new_err(format!(
                "odometry_slip = {odometry_slip:?}: two finite numbers >= 0 (per unit of uphill slope, per m/s)"
            )));
        }
        let window = rascal_estimation::pipeline::REORDER_WINDOW_S;
        let mut config =
            pipeline_config(wheel_radius, ticks_per_rev, attitude, pose, window, magnetometer, initial_heading)?;
        config.zero_rate_updates = zero_rate_updates;
        config.filter = filter_kind(filter, upf)?;
        let mut inner = rascal_estimation::pipeline::Localizer::new(frame_at(datum), config, with_gps);
        inner.set_odometry_slip(per_slope, per_speed);
        Ok(Self { inner, ticks_per_rev, last: None, clocks: Default::default() })
    }

    fn feed<'py>(
        &mut self,
        imu: numpy::PyReadonlyArray2<'py, f64>,
        wheels: numpy::PyReadonlyArray2<'py, f64>,
        gps: numpy::PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Option<Estimate>> {
        let (imu, wheels, gps) = streams(&imu, &wheels, &gps, self.ticks_per_rev)?;
        let mut events: Vec<(f64, usize, usize)> = Vec::with_capacity(imu.len() + wheels.len() + gps.len());
        events.extend(imu.iter().enumerate().map(|(i, m)| (m.t_s, 0, i)));
        events.extend(wheels.iter().enumerate().map(|(i, m)| (m.t_s, 1, i)));
        events.extend(gps.iter().enumerate().map(|(i, m)| (m.t_s, 2, i)));
        events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (t, stream, i) in events {
            if let Err(reason) = admitted(&mut self.clocks[stream], t) {
                self.inner.count_rejected(reason);
                continue;
            }
            match stream {
                0 => self.inner.imu(&imu[i]),
                1 => {
                    if let Some(e) = self.inner.wheels(&wheels[i]) {
                        self.last = Some(e);
                    }
                }
                _ => self.inner.gps(&gps[i]),
            }
        }
        Ok(self.last.map(|e| (e.t_s, e.x, e.y, e.heading, e.roll, e.pitch)))
    }

    /// The odometry frame's pose (x, y, heading): dead reckoning that never jumps (see
    /// the Rust `Localizer::odometry`).
    #[getter]
    fn odometry(&self) -> (f64, f64, f64) {
        let [x, y, h] = self.inner.odometry();
        (x, y, h)
    }

    /// Started: the calibration is done.
    #[getter]
    fn started(&self) -> bool {
        self.inner.started()
    }

    /// The pose's covariance now (xx, xy, xh, yy, yh, hh), None before the start.
    #[getter]
    fn covariance(&self) -> Option<[f64; 6]> {
        self.inner.estimate(0.0).map(|e| e.cov)
    }

    /// Messages rejected so far, by reason (plausibility and stamp checks).
    #[getter]
    fn rejected(&self) -> std::collections::BTreeMap<&'static str, u64> {
        self.inner.rejected().0.clone()
    }
}

/// OdometryLocalizer(gps, yaw_rates, headings, heading_sigma, pose=None,
/// calibration_distance=8.0, heading_interval=0.0)
///
/// `localize_odometry` one batch at a time, for a running robot whose wheels come as
/// odometry (nav_msgs/Odometry): `gps`, `yaw_rates` and `headings` say which streams it
/// fuses (a log's are the streams it has). `feed` takes each stream's new rows, in the
/// layouts of `localize_odometry`, and returns the latest estimate.
#[pyclass(name = "OdometryLocalizer", module = "rascal_nav")]
pub struct PyOdometryLocalizer {
    inner: rascal_estimation::odometry::OdometryLocalizer,
    last: Option<rascal_estimation::pipeline::PoseEstimate>,
    clocks: [rascal_estimation::merge::StreamClock; 4],
}

#[pymethods]
impl PyOdometryLocalizer {
    #[new]
    #[pyo3(signature = (gps, yaw_rates, headings, heading_sigma, pose = None, calibration_distance = 8.0, heading_interval = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        gps: bool,
        yaw_rates: bool,
        headings: bool,
        heading_sigma: f64,
        pose: Option<&Bound<'_, PyDict>>,
        calibration_distance: f64,
        heading_interval: f64,
    ) -> PyResult<Self> {
        use rascal_estimation::odometry::{OdometryConfig, OdometryFusion, OdometryLocalizer};
        for (name, value) in [("heading_sigma", heading_sigma), ("calibration_distance", calibration_distance)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(crate::errors::InvalidConfig::new_err(format!("{name} = {value}: must be > 0")));
            }
        }
        if !(heading_interval.is_finite() && heading_interval >= 0.0) {
            return Err(crate::errors::InvalidConfig::new_err(format!(
                "heading_interval = {heading_interval}: must be >= 0"
            )));
        }
        let config = OdometryConfig {
            pose: configure(pose)?,
            heading_sigma_rad: heading_sigma,
            calibration_distance_m: calibration_distance,
            heading_interval_s: heading_interval,
            ..OdometryConfig::default()
        };
        let fusion = OdometryFusion { gps, yaw_rates, headings };
        Ok(Self { inner: OdometryLocalizer::new(config, fusion), last: None, clocks: Default::default() })
    }

    fn feed<'py>(
        &mut self,
        twist: numpy::PyReadonlyArray2<'py, f64>,
        yaw_rates: numpy::PyReadonlyArray2<'py, f64>,
        headings: numpy::PyReadonlyArray2<'py, f64>,
        gps: numpy::PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Option<Estimate>> {
        use rascal_estimation::odometry::{EnuFix, Heading, Twist, YawRate};
        let arrays = [twist.as_array(), yaw_rates.as_array(), headings.as_array(), gps.as_array()];
        let need = [3, 2, 2, 4];
        for (k, (a, n)) in arrays.iter().zip(need).enumerate() {
            if a.nrows() > 0 && a.ncols() < n {
                let name = ["twist", "yaw_rates", "headings", "gps"][k];
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "{name} needs {n} columns, has {}",
                    a.ncols()
                )));
            }
        }
        // The batch in stamp order (streams in the merge's order at equal stamps).
        let mut events: Vec<(f64, usize, usize)> = Vec::new();
        for (stream, a) in arrays.iter().enumerate() {
            events.extend((0..a.nrows()).map(|i| (a[(i, 0)], stream, i)));
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (t, stream, i) in events {
            if let Err(reason) = admitted(&mut self.clocks[stream], t) {
                self.inner.count_rejected(reason);
                continue;
            }
            let r = arrays[stream].row(i);
            match stream {
                0 => {
                    if !(r[1].is_finite() && r[2].is_finite()) {
                        self.inner.count_rejected("not_finite");
                    } else if let Some(e) = self.inner.twist(Twist { t_s: t, v_mps: r[1], omega_radps: r[2] }) {
                        self.last = Some(e);
                    }
                }
                1 if r[1].is_finite() => self.inner.yaw_rate(YawRate { t_s: t, yaw_rate: r[1] }),
                2 if r[1].is_finite() => self.inner.heading(Heading { t_s: t, heading: r[1] }),
                3 => self.inner.gps(EnuFix { t_s: t, east: r[1], north: r[2], sigma_m: r[3] }),
                _ => self.inner.count_rejected("not_finite"),
            }
        }
        Ok(self.last.map(|e| (e.t_s, e.x, e.y, e.heading, e.roll, e.pitch)))
    }

    /// The odometry frame's pose (x, y, heading): dead reckoning that never jumps.
    #[getter]
    fn odometry(&self) -> (f64, f64, f64) {
        let [x, y, h] = self.inner.odometry();
        (x, y, h)
    }

    #[getter]
    fn started(&self) -> bool {
        self.inner.started()
    }

    #[getter]
    fn rejected(&self) -> std::collections::BTreeMap<&'static str, u64> {
        self.inner.report.rejected.0.clone()
    }
}
