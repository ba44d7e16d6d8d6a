use crate::detach::detached;
use crate::errors::Error;
use crate::params::configure;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rascal_core::{CmdVel, FixStatus};
use rascal_sim::rover::RoverEvent;
use rascal_sim::{ScenarioConfig, SimMessage, Simulator};

fn config_from(overrides: &Bound<'_, PyDict>) -> PyResult<ScenarioConfig> {
    let config: ScenarioConfig = configure(Some(overrides))?;
    config.validate().map_err(Error::from)?;
    Ok(config)
}

/// scenario_params(overrides={}) -> list of dicts (key, unit, doc, default, value, min, max)
///
/// Every simulator parameter with its unit, meaning, default and range.
#[pyfunction]
#[pyo3(signature = (overrides = None))]
pub fn scenario_params<'py>(py: Python<'py>, overrides: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyList>> {
    let config = match overrides {
        Some(o) => config_from(o)?,
        None => ScenarioConfig::default(),
    };
    crate::params::table(py, &config, "")
}

/// Messages of one `run` call, gathered per topic (columns become numpy arrays).
#[derive(Default)]
struct Batch {
    truth: Vec<[f64; 13]>,
    imu: Vec<[f64; 10]>,
    has_mag: bool,
    wheels: Vec<(f64, i64, i64)>,
    gps: Vec<[f64; 10]>,
    scan_t: Vec<f64>,
    scan_tilt: Vec<f64>,
    ranges: Vec<f32>,
    rays: usize,
    images: Vec<(f64, u32, u32, Vec<u8>)>,
    events: Vec<RoverEvent>,
}

impl Batch {
    fn add(&mut self, m: SimMessage) {
        match m {
            SimMessage::Truth(t) => {
                let mut row = [0.0; 13];
                row[0] = t.t_s;
                row[1..4].copy_from_slice(&t.position);
                row[4..7].copy_from_slice(&t.rpy);
                row[7..10].copy_from_slice(&t.velocity);
                row[10..13].copy_from_slice(&t.angular_rate);
                self.truth.push(row);
            }
            SimMessage::Imu(i) => {
                let mag = i.mag.unwrap_or([f64::NAN; 3]);
                self.has_mag |= i.mag.is_some();
                let g = i.gyro;
                let a = i.accel;
                self.imu.push([i.t_s, g[0], g[1], g[2], a[0], a[1], a[2], mag[0], mag[1], mag[2]]);
            }
            SimMessage::Wheels(w) => self.wheels.push((w.t_s, w.left_ticks, w.right_ticks)),
            SimMessage::Gps(g) => {
                let status = match g.status {
                    FixStatus::NoFix => 0.0,
                    FixStatus::Fix2d => 2.0,
                    FixStatus::Fix3d => 3.0,
                };
                self.gps.push([
                    g.t_s,
                    status,
                    g.lat_deg,
                    g.lon_deg,
                    g.alt_m,
                    g.h_acc_m,
                    g.v_acc_m,
                    g.ground_speed_mps,
                    g.course_deg,
                    g.num_sats as f64,
                ]);
            }
            SimMessage::Scan(s) => {
                self.rays = s.ranges.len();
                self.scan_t.push(s.t_s);
                self.scan_tilt.push(s.tilt_rad);
                self.ranges.extend_from_slice(&s.ranges);
            }
            SimMessage::Image(i) => self.images.push((i.t_s, i.width, i.height, i.rgb)),
            SimMessage::Event(e) => self.events.push(e),
        }
    }
}

fn table<'py, const N: usize>(py: Python<'py>, rows: &[[f64; N]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, rows.iter().flatten().copied().collect()).reshape([rows.len(), N])
}

/// The simulated rock yard (see rascal_nav.sim for the Python face).
#[pyclass(name = "Simulator", module = "rascal_nav")]
pub struct PySimulator {
    sim: Simulator,
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (overrides, seed))]
    fn new(py: Python<'_>, overrides: &Bound<'_, PyDict>, seed: u64) -> PyResult<Self> {
        let config = config_from(overrides)?;
        let sim = detached(py, || Simulator::new(config, seed).map_err(Error::from))?;
        Ok(Self { sim })
    }

    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time_s()
    }

    /// Distance driven [m].
    #[getter]
    fn odometer(&self) -> f64 {
        self.sim.odometer_m
    }

    /// Commands (v [m/s], omega [rad/s]) from now on.
    fn command(&mut self, v: f64, omega: f64) {
        self.sim.command(CmdVel { v_mps: v, omega_radps: omega });
    }

    /// From now on the LIDAR's servo holds the tilt `deg` [deg], turning there at its
    /// rate; None: it sweeps again, on from where it is.
    #[pyo3(signature = (deg=None))]
    fn hold_tilt(&mut self, deg: Option<f64>) -> PyResult<()> {
        if deg.is_some_and(|d| !d.is_finite()) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "hold_tilt({deg:?}): the tilt must be finite [deg], or None to sweep"
            )));
        }
        self.sim.hold_tilt(deg);
        Ok(())
    }

    /// Runs to `t_end` [s]; returns the messages per topic as numpy arrays.
    fn run<'py>(&mut self, py: Python<'py>, t_end: f64) -> PyResult<Bound<'py, PyDict>> {
        if !t_end.is_finite() {
            return Err(pyo3::exceptions::PyValueError::new_err(format!("run({t_end}): the end time must be finite")));
        }
        let c = &self.sim.config;
        let span = (t_end - self.sim.time_s()).max(0.0);
        let rays = (c.lidar.fov_deg / c.lidar.step_deg).ceil() + 1.0;
        let camera = if c.camera.enabled {
            c.camera.rate_hz * f64::from(c.camera.width) * f64::from(c.camera.height) * 3.0
        } else {
            0.0
        };
        // What one call gathers before it returns: scans, frames and the small messages.
        let per_s =
            c.lidar.rate_hz * (rays * 4.0 + 16.0) + camera + c.imu.rate_hz * 80.0 + c.truth.rate_hz * 104.0 + 400.0;
        crate::memory::ensure_fits(span * per_s, &format!("run({t_end}): {span:.0} s of sensor messages"))?;
        let sim = &mut self.sim;
        let batch = detached(py, || -> Result<Batch, PyErr> {
            let mut batch = Batch::default();
            sim.run_until(t_end, &mut |m| batch.add(m));
            Ok(batch)
        })?;
        let out = PyDict::new(py);
        out.set_item("truth", table(py, &batch.truth)?)?;
        out.set_item("imu", table(py, &batch.imu)?)?;
        out.set_item("imu_has_mag", batch.has_mag)?;
        let wheels: Vec<[f64; 3]> = batch.wheels.iter().map(|&(t, l, r)| [t, l as f64, r as f64]).collect();
        out.set_item("wheels", table(py, &wheels)?)?;
        out.set_item("ticks_per_rev", self.sim.config.encoders.ticks_per_rev)?;
        out.set_item("gps", table(py, &batch.gps)?)?;
        out.set_item("scan_t", PyArray1::from_vec(py, batch.scan_t.clone()))?;
        out.set_item("scan_tilt", PyArray1::from_vec(py, batch.scan_tilt))?;
        let n = batch.scan_t.len();
        out.set_item("scan_ranges", PyArray1::from_vec(py, batch.ranges).reshape([n, batch.rays])?)?;
        let images = PyList::empty(py);
        for (t, w, h, rgb) in batch.images {
            let img = PyArray1::from_vec(py, rgb).reshape([h as usize, w as usize, 3])?;
            let img: Bound<'_, PyArray3<u8>> = img;
            images.append((t, img))?;
        }
        out.set_item("images", images)?;
        let events = PyList::empty(py);
        for e in batch.events {
            let d = PyDict::new(py);
            match e {
                RoverEvent::Collision { t_s, rock_id } => {
                    d.set_item("kind", "collision")?;
                    d.set_item("t", t_s)?;
                    d.set_item("rock_id", rock_id)?;
                }
                RoverEvent::TipOver { t_s, roll_rad, pitch_rad } => {
                    d.set_item("kind", "tip_over")?;
                    d.set_item("t", t_s)?;
                    d.set_item("roll", roll_rad)?;
                    d.set_item("pitch", pitch_rad)?;
                }
            }
            events.append(d)?;
        }
        out.set_item("events", events)?;
        Ok(out)
    }

    /// The world: rocks, craters, heightmap, datum and the LIDAR's geometry.
    fn world<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let w = &self.sim.world;
        let out = PyDict::new(py);
        let rocks: Vec<[f64; 8]> = w
            .rocks
            .iter()
            .map(|r| {
                [
                    r.id as f64,
                    r.centre[0],
                    r.centre[1],
                    r.centre[2],
                    r.radius_m,
                    r.height_m,
                    r.points as f64,
                    f64::from(u8::from(r.present)),
                ]
            })
            .collect();
        out.set_item("rocks", table(py, &rocks)?)?;
        out.set_item("rock_columns", ["id", "x", "y", "z", "radius", "height", "points", "present"])?;
        out.set_item("rock_colours", w.rocks.iter().map(|r| r.colour.name()).collect::<Vec<_>>())?;
        let craters: Vec<[f64; 5]> =
            w.craters.iter().map(|c| [c.centre.0, c.centre.1, c.radius_m, c.depth_m, c.rim_m]).collect();
        out.set_item("craters", table(py, &craters)?)?;
        out.set_item("crater_columns", ["x", "y", "radius", "depth", "rim"])?;
        let t = &w.terrain;
        let z = PyArray1::from_vec(py, t.z.clone()).reshape([t.rows, t.cols])?;
        out.set_item("heightmap", z)?;
        out.set_item("heightmap_origin", t.origin)?;
        out.set_item("heightmap_resolution", t.resolution_m)?;
        let d = self.sim.frame.datum;
        out.set_item("datum", (d.lat_deg, d.lon_deg, d.alt_m))?;
        let l = &self.sim.config.lidar;
        out.set_item("lidar_mount", (l.mount_x_m, l.mount_z_m, l.offset_z_m))?;
        out.set_item(
            "lidar_angles",
            (-l.fov_deg.to_radians() / 2.0, l.step_deg.to_radians(), l.range_min_m, l.range_max_m),
        )?;
        out.set_item("kind", &self.sim.config.world.kind)?;
        Ok(out)
    }

    /// True rover state: x, y, z, roll, pitch, yaw, tipped.
    fn rover<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.sim.rover;
        let out = PyDict::new(py);
        for (k, v) in [("x", r.x), ("y", r.y), ("z", r.z), ("roll", r.roll), ("pitch", r.pitch), ("yaw", r.yaw)] {
            out.set_item(k, v)?;
        }
        out.set_item("tipped", r.tipped)?;
        Ok(out)
    }

    /// Pixel (u, v) where the camera sees world point (x, y, z) now, or None.
    fn project(&self, x: f64, y: f64, z: f64) -> Option<(f64, f64)> {
        self.sim.camera.as_ref()?.project(&self.sim.rover, [x, y, z])
    }

    /// Removes a target rock (collected); returns its points, or None.
    fn collect(&mut self, rock_id: usize) -> Option<u32> {
        self.sim.world.collect(rock_id)
    }
}
