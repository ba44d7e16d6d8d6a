//! The simulator: the world, the rover and its sensors, advanced in time order.
//!
//! Every source runs on a whole-nanosecond schedule (`t = k * period`), so message
//! rates are exact; physics steps at most `PHYSICS_DT_NS` and lands on every sample
//! time. Within one instant the order is fixed: truth, IMU, encoders, GPS, LIDAR,
//! camera. The same scenario and seed give the same messages, bit for bit.

use crate::config::ScenarioConfig;
use crate::rover::{Rover, RoverEvent};
use crate::sensors::camera::CameraModel;
use crate::sensors::encoders::EncoderModel;
use crate::sensors::gps::GpsModel;
use crate::sensors::imu::ImuModel;
use crate::sensors::lidar::LidarModel;
use crate::sensors::stream;
use crate::world::World;
use rand_pcg::Pcg64Mcg;
use rascal_core::params::ParamError;
use rascal_core::{CmdVel, EnuFrame, Geodetic, GpsFix, GroundTruth, Image, Imu, LaserScan, WheelEncoders};

/// Longest physics step [ns].
pub const PHYSICS_DT_NS: u64 = 5_000_000;

/// One output of the simulator.
#[derive(Debug, Clone, PartialEq)]
pub enum SimMessage {
    Truth(GroundTruth),
    Imu(Imu),
    Wheels(WheelEncoders),
    Gps(GpsFix),
    Scan(LaserScan),
    Image(Image),
    Event(RoverEvent),
}

const TRUTH: usize = 0;
const IMU: usize = 1;
const WHEELS: usize = 2;
const GPS: usize = 3;
const LIDAR: usize = 4;

pub struct Simulator {
    pub config: ScenarioConfig,
    pub world: World,
    pub rover: Rover,
    pub frame: EnuFrame,
    t_ns: u64,
    periods: [u64; 6],
    next: [u64; 6],
    enabled: [bool; 6],
    imu: ImuModel,
    encoders: EncoderModel,
    gps: GpsModel,
    pub lidar: LidarModel,
    pub camera: Option<CameraModel>,
    rover_rng: Pcg64Mcg,
    cmd: CmdVel,
    cmd_t_s: f64,
    /// Distance driven so far [m].
    pub odometer_m: f64,
}

impl Simulator {
    /// # Errors
    /// [`ParamError`] naming the offending key.
    pub fn new(config: ScenarioConfig, seed: u64) -> Result<Self, ParamError> {
        config.validate()?;
        let world = World::generate(&config.world, seed)?;
        Self::with_world(config, world, seed)
    }

    /// A simulator in a given world (analytic test scenes).
    ///
    /// # Errors
    /// [`ParamError`] naming the offending key.
    pub fn with_world(config: ScenarioConfig, world: World, seed: u64) -> Result<Self, ParamError> {
        config.validate()?;
        let w = &config.world;
        let rover = Rover::new(&world, w.start_x_m, w.start_y_m, w.start_yaw_rad, &config.rover);
        let frame =
            EnuFrame::new(Geodetic { lat_deg: w.datum_lat_deg, lon_deg: w.datum_lon_deg, alt_m: w.datum_alt_m });
        let period = |hz: f64| (1e9 / hz).round() as u64;
        let periods = [
            period(config.truth.rate_hz),
            period(config.imu.rate_hz),
            period(config.encoders.rate_hz),
            period(config.gps.rate_hz),
            period(config.lidar.rate_hz),
            period(config.camera.rate_hz),
        ];
        let camera = config.camera.enabled.then(|| CameraModel::new(&config.camera, &world, &w.kind, seed));
        Ok(Self {
            imu: ImuModel::new(&config.imu, seed),
            encoders: EncoderModel::new(&config.encoders),
            gps: GpsModel::new(&config.gps, frame, seed),
            lidar: LidarModel::new(&config.lidar, seed),
            enabled: [true, true, true, true, config.lidar.enabled, config.camera.enabled],
            camera,
            rover_rng: stream(seed, 6),
            world,
            rover,
            frame,
            t_ns: 0,
            periods,
            next: [0; 6],
            cmd: CmdVel::default(),
            cmd_t_s: f64::NEG_INFINITY,
            odometer_m: 0.0,
            config,
        })
    }

    pub fn time_s(&self) -> f64 {
        self.t_ns as f64 * 1e-9
    }

    /// Sets the command from now on (it goes stale after `rover.cmd_timeout_s`).
    pub fn command(&mut self, cmd: CmdVel) {
        self.cmd = cmd;
        self.cmd_t_s = self.time_s();
    }

    /// From now on the LIDAR's servo holds the tilt `deg` [deg] (`None`: sweeps again).
    pub fn hold_tilt(&mut self, deg: Option<f64>) {
        let t = self.time_s();
        self.lidar.hold_tilt(t, deg);
    }

    /// Advances to `t_end_s`, handing every message due up to and including it to `out`, in
    /// time order (a message is never handed out twice).
    pub fn run_until(&mut self, t_end_s: f64, out: &mut impl FnMut(SimMessage)) {
        let end_ns = (t_end_s * 1e9).round().max(0.0) as u64;
        loop {
            self.emit_due(out);
            if self.t_ns >= end_ns {
                break;
            }
            let next_event = (0..6).filter(|&i| self.enabled[i]).map(|i| self.next[i]).min().unwrap_or(u64::MAX);
            let target = next_event.min(end_ns).min(self.t_ns + PHYSICS_DT_NS);
            self.advance(target, out);
        }
    }

    fn advance(&mut self, target_ns: u64, out: &mut impl FnMut(SimMessage)) {
        let dt = (target_ns - self.t_ns) as f64 * 1e-9;
        let t = target_ns as f64 * 1e-9;
        let cmd = if t - self.cmd_t_s > self.config.rover.cmd_timeout_s { CmdVel::default() } else { self.cmd };
        let (x0, y0) = (self.rover.x, self.rover.y);
        let event =
            self.rover.step(t, dt, cmd, &self.world, &self.config.rover, &self.config.encoders, &mut self.rover_rng);
        self.odometer_m += (self.rover.x - x0).hypot(self.rover.y - y0);
        self.t_ns = target_ns;
        if let Some(e) = event {
            out(SimMessage::Event(e));
        }
    }

    fn emit_due(&mut self, out: &mut impl FnMut(SimMessage)) {
        let t = self.time_s();
        for source in 0..6 {
            if !self.enabled[source] || self.next[source] > self.t_ns {
                continue;
            }
            self.next[source] += self.periods[source];
            let r = &self.rover;
            let message = match source {
                TRUTH => SimMessage::Truth(GroundTruth {
                    t_s: t,
                    position: [r.x, r.y, r.z],
                    rpy: [r.roll, r.pitch, r.yaw],
                    velocity: r.velocity,
                    angular_rate: r.angular_rate,
                }),
                IMU => SimMessage::Imu(self.imu.sample(t, r)),
                WHEELS => SimMessage::Wheels(self.encoders.sample(t, r)),
                GPS => SimMessage::Gps(self.gps.sample(t, r)),
                LIDAR if self.lidar.dropped(t) => continue,
                LIDAR => SimMessage::Scan(self.lidar.scan(t, r, &self.world)),
                _ => match self.camera.as_mut() {
                    Some(camera) => SimMessage::Image(camera.render(t, r, &self.world)),
                    None => continue,
                },
            };
            out(message);
        }
    }

    /// Standard deviation of the GPS horizontal error per axis [m].
    pub fn gps_sigma_m(&self) -> f64 {
        self.gps.sigma_m()
    }

    /// IMU biases now (gyro, accel), for scoring.
    pub fn imu_biases(&self) -> ([f64; 3], [f64; 3]) {
        self.imu.biases()
    }
}
