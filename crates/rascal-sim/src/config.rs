//! Every simulator parameter, with its unit, meaning, default and range. Scenario
//! TOML files override them by `section.key`.

use rascal_core::{param_sections, params};

params! {
    /// The world: terrain, rocks, craters, targets, datum and start pose.
    pub struct WorldConfig {
        /// Terrain generator: rockyard, mars or moon.
        kind: String = "rockyard".to_string(), "-", 0, 0;
        /// Side of the square world, centred on the ENU origin.
        size_m: f64 = 60.0, "m", 10.0, 400.0;
        /// Heightmap cell size.
        resolution_m: f64 = 0.1, "m", 0.02, 1.0;
        /// Amplitude of the rolling ground (dunes and ridges on mars).
        relief_m: f64 = 0.4, "m", 0.0, 10.0;
        /// Grey obstacle rocks.
        rocks: usize = 120, "-", 0, 5000;
        /// Smallest obstacle-rock diameter.
        rock_min_m: f64 = 0.1, "m", 0.02, 5.0;
        /// Largest obstacle-rock diameter.
        rock_max_m: f64 = 1.0, "m", 0.02, 5.0;
        /// Craters.
        craters: usize = 3, "-", 0, 2000;
        /// Smallest crater diameter.
        crater_min_m: f64 = 3.0, "m", 0.5, 100.0;
        /// Largest crater diameter.
        crater_max_m: f64 = 10.0, "m", 0.5, 100.0;
        /// Crater depth as a fraction of its diameter.
        crater_depth_ratio: f64 = 0.15, "-", 0.0, 0.5;
        /// Coloured target rocks.
        targets: usize = 12, "-", 0, 500;
        /// Smallest target diameter.
        target_min_m: f64 = 0.05, "m", 0.01, 1.0;
        /// Largest target diameter.
        target_max_m: f64 = 0.15, "m", 0.01, 1.0;
        /// Points for a red rock.
        points_red: u32 = 3, "points", 0, 1000;
        /// Points for an orange rock.
        points_orange: u32 = 2, "points", 0, 1000;
        /// Points for a yellow rock.
        points_yellow: u32 = 1, "points", 0, 1000;
        /// Points for a green rock.
        points_green: u32 = 5, "points", 0, 1000;
        /// Points for a blue rock.
        points_blue: u32 = 4, "points", 0, 1000;
        /// Points for a purple rock.
        points_purple: u32 = 6, "points", 0, 1000;
        /// Latitude of the ENU origin (default near the JSC rock yard).
        datum_lat_deg: f64 = 29.5648, "deg", -89.0, 89.0;
        /// Longitude of the ENU origin.
        datum_lon_deg: f64 = -95.0813, "deg", -180.0, 180.0;
        /// Ellipsoidal height of the ENU origin.
        datum_alt_m: f64 = 10.0, "m", -500.0, 9000.0;
        /// Rover start x (east).
        start_x_m: f64 = 0.0, "m", -1000.0, 1000.0;
        /// Rover start y (north).
        start_y_m: f64 = 0.0, "m", -1000.0, 1000.0;
        /// Rover start heading, counter-clockwise from east.
        start_yaw_rad: f64 = 0.0, "rad", -7.0, 7.0;
        /// No rock or crater within this distance of the start.
        start_clear_m: f64 = 3.0, "m", 0.0, 100.0;
    }
}

params! {
    /// The rover body and its drive.
    pub struct RoverConfig {
        /// Footprint length (along x).
        length_m: f64 = 0.9, "m", 0.1, 5.0;
        /// Footprint width (along y).
        width_m: f64 = 0.6, "m", 0.1, 5.0;
        /// Wheel radius.
        wheel_radius_m: f64 = 0.15, "m", 0.02, 1.0;
        /// Distance between left and right wheels.
        track_m: f64 = 0.55, "m", 0.05, 5.0;
        /// Forward speed limit.
        max_speed_mps: f64 = 0.5, "m/s", 0.01, 10.0;
        /// Yaw rate limit.
        max_yaw_rate_radps: f64 = 1.0, "rad/s", 0.01, 10.0;
        /// Forward acceleration limit.
        max_accel_mps2: f64 = 0.5, "m/s^2", 0.01, 20.0;
        /// Yaw acceleration limit.
        max_yaw_accel_radps2: f64 = 2.0, "rad/s^2", 0.01, 50.0;
        /// Time constant of the first-order response to commands.
        response_tau_s: f64 = 0.2, "s", 0.0, 5.0;
        /// Longitudinal slip per unit of uphill slope (tan).
        slip_per_slope: f64 = 0.6, "-", 0.0, 5.0;
        /// Longitudinal slip per m/s of speed.
        slip_per_speed: f64 = 0.04, "s/m", 0.0, 1.0;
        /// Standard deviation of roll and pitch vibration per metre of roughness per m/s.
        vibration_rad: f64 = 0.4, "rad s/m^2", 0.0, 10.0;
        /// Roll beyond which the rover tips over.
        tip_roll_rad: f64 = 0.6, "rad", 0.05, 1.5;
        /// Pitch beyond which the rover tips over.
        tip_pitch_rad: f64 = 0.6, "rad", 0.05, 1.5;
        /// Tallest rock it drives over (taller ones are collisions).
        clearance_m: f64 = 0.15, "m", 0.0, 2.0;
        /// Reach of the collecting arm past the footprint's front edge (0: no arm).
        arm_reach_m: f64 = 0.45, "m", 0.0, 5.0;
        /// A command older than this is dropped and the rover stops.
        cmd_timeout_s: f64 = 1.0, "s", 0.01, 60.0;
        /// Fault: extra longitudinal slip in a window (loose sand, a spinning wheel).
        slip_extra: f64 = 0.0, "-", 0.0, 0.9;
        /// Fault: when the extra slip starts.
        slip_from_s: f64 = 0.0, "s", 0.0, 1e6;
        /// Fault: how long the extra slip lasts (0: never).
        slip_for_s: f64 = 0.0, "s", 0.0, 1e6;
    }
}

params! {
    /// IMU: gyro and accelerometer, optionally a magnetometer.
    pub struct ImuConfig {
        /// Sample rate.
        rate_hz: f64 = 100.0, "Hz", 1.0, 1000.0;
        /// Gyro white noise, per sample.
        gyro_noise_radps: f64 = 0.003, "rad/s", 0.0, 1.0;
        /// Initial gyro bias, standard deviation per axis.
        gyro_bias_radps: f64 = 0.002, "rad/s", 0.0, 1.0;
        /// Gyro bias random walk.
        gyro_bias_walk: f64 = 0.0001, "rad/s/sqrt(s)", 0.0, 0.1;
        /// Accelerometer white noise, per sample.
        accel_noise_mps2: f64 = 0.05, "m/s^2", 0.0, 10.0;
        /// Initial accelerometer bias, standard deviation per axis.
        accel_bias_mps2: f64 = 0.05, "m/s^2", 0.0, 5.0;
        /// Accelerometer bias random walk.
        accel_bias_walk: f64 = 0.001, "m/s^2/sqrt(s)", 0.0, 1.0;
        /// Fit a magnetometer.
        magnetometer: bool = false, "-", 0, 1;
        /// Magnetometer white noise, per sample and axis.
        mag_noise_ut: f64 = 0.5, "uT", 0.0, 100.0;
        /// Total field strength.
        mag_field_ut: f64 = 46.0, "uT", 1.0, 100.0;
        /// Field inclination (dip), positive down.
        mag_inclination_deg: f64 = 58.0, "deg", -90.0, 90.0;
        /// Declination, east of true north.
        mag_declination_deg: f64 = 2.5, "deg", -180.0, 180.0;
        /// Fault: a step added to the gyro bias of every axis (0: none).
        gyro_bias_jump_radps: f64 = 0.0, "rad/s", -1.0, 1.0;
        /// Fault: when the gyro bias jumps.
        gyro_bias_jump_at_s: f64 = 0.0, "s", 0.0, 1e6;
    }
}

params! {
    /// Wheel encoders.
    pub struct EncoderConfig {
        /// Sample rate.
        rate_hz: f64 = 40.0, "Hz", 1.0, 1000.0;
        /// Counts per wheel revolution.
        ticks_per_rev: u32 = 4096, "ticks", 1, 1_000_000;
        /// True left wheel radius over nominal.
        left_radius_scale: f64 = 1.004, "-", 0.5, 1.5;
        /// True right wheel radius over nominal.
        right_radius_scale: f64 = 0.996, "-", 0.5, 1.5;
        /// Effective track width over nominal (skid steering widens it).
        track_scale: f64 = 1.05, "-", 0.5, 3.0;
        /// Fault: when the left encoder dies (its count freezes).
        left_dead_from_s: f64 = 0.0, "s", 0.0, 1e6;
        /// Fault: how long it stays dead (0: never dies).
        left_dead_for_s: f64 = 0.0, "s", 0.0, 1e6;
    }
}

params! {
    /// GNSS receiver (u-blox class).
    pub struct GpsConfig {
        /// Fix rate.
        rate_hz: f64 = 5.0, "Hz", 0.1, 100.0;
        /// Slowly wandering bias, stationary standard deviation per horizontal axis. With
        /// the white noise, about 1.5 m horizontal (the paper's 1-1.5 m); a receiver with
        /// SBAS is white-dominated like this. No filter can remove this part without a
        /// second absolute reference: it bounds the achievable error (docs/benchmarks.md).
        bias_sigma_m: f64 = 0.3, "m", 0.0, 100.0;
        /// Correlation time of the bias (first-order Gauss-Markov).
        bias_tau_s: f64 = 60.0, "s", 0.1, 100000.0;
        /// White noise per horizontal axis.
        white_sigma_m: f64 = 1.0, "m", 0.0, 100.0;
        /// Vertical error over horizontal error.
        vertical_scale: f64 = 1.5, "-", 0.0, 10.0;
        /// Velocity noise per axis (sets the course error at low speed).
        velocity_sigma_mps: f64 = 0.05, "m/s", 0.0, 10.0;
        /// Mean dropouts per minute (0: none).
        dropout_per_min: f64 = 0.0, "1/min", 0.0, 60.0;
        /// Length of a dropout.
        dropout_s: f64 = 5.0, "s", 0.0, 600.0;
        /// Mean multipath jumps per minute (0: none).
        multipath_per_min: f64 = 0.0, "1/min", 0.0, 60.0;
        /// Size of a multipath jump.
        multipath_m: f64 = 5.0, "m", 0.0, 100.0;
        /// Length of a multipath jump.
        multipath_s: f64 = 3.0, "s", 0.0, 600.0;
        /// Fault: when the fix degrades (fewer satellites, poor geometry).
        degraded_from_s: f64 = 0.0, "s", 0.0, 1e6;
        /// Fault: how long it stays degraded (0: never).
        degraded_for_s: f64 = 0.0, "s", 0.0, 1e6;
        /// Fault: white noise per horizontal axis while degraded (the fix reports it).
        degraded_sigma_m: f64 = 5.0, "m", 0.0, 100.0;
        /// Satellites in view.
        satellites: u32 = 12, "-", 0, 64;
    }
}

params! {
    /// 2D LIDAR on a tilting servo.
    pub struct LidarConfig {
        /// Scans per second.
        rate_hz: f64 = 40.0, "Hz", 0.1, 200.0;
        /// Field of view in the scan plane, centred ahead.
        fov_deg: f64 = 270.0, "deg", 1.0, 360.0;
        /// Angle between rays.
        step_deg: f64 = 0.25, "deg", 0.05, 10.0;
        /// Longest range.
        range_max_m: f64 = 30.0, "m", 0.5, 200.0;
        /// Shortest range.
        range_min_m: f64 = 0.1, "m", 0.0, 10.0;
        /// Range noise, standard deviation.
        range_noise_m: f64 = 0.01, "m", 0.0, 1.0;
        /// Tilt at one end of the sweep (negative: up).
        tilt_min_deg: f64 = -10.0, "deg", -90.0, 90.0;
        /// Tilt at the other end (positive: down).
        tilt_max_deg: f64 = 35.0, "deg", -90.0, 90.0;
        /// Servo speed.
        tilt_rate_dps: f64 = 30.0, "deg/s", 0.0, 1000.0;
        /// Tilt axis ahead of the body origin.
        mount_x_m: f64 = 0.35, "m", -5.0, 5.0;
        /// Tilt axis above the body origin.
        mount_z_m: f64 = 0.45, "m", -5.0, 5.0;
        /// Optical centre above the tilt axis.
        offset_z_m: f64 = 0.05, "m", -1.0, 1.0;
        /// Threads casting one scan's rays (the scan is the same for any number; more
        /// help a lone simulation, not missions run side by side).
        threads: u32 = 1, "-", 1, 64;
        /// Fitted at all.
        enabled: bool = true, "-", 0, 1;
        /// Fault: mean dropouts per minute, no scan published (0: none).
        dropout_per_min: f64 = 0.0, "1/min", 0.0, 60.0;
        /// Fault: length of a dropout.
        dropout_s: f64 = 3.0, "s", 0.0, 600.0;
        /// Fault: share of rays that return a spurious short range (dust, glints).
        spurious_fraction: f64 = 0.0, "-", 0.0, 1.0;
        /// Fault: farthest spurious return.
        spurious_max_m: f64 = 5.0, "m", 0.0, 200.0;
        /// Fault: when the tilt servo sticks (holding the tilt it had).
        tilt_stuck_from_s: f64 = 0.0, "s", 0.0, 1e6;
        /// Fault: how long it stays stuck (0: never).
        tilt_stuck_for_s: f64 = 0.0, "s", 0.0, 1e6;
    }
}

params! {
    /// Forward pinhole camera.
    pub struct CameraConfig {
        /// Frames per second.
        rate_hz: f64 = 5.0, "Hz", 0.1, 60.0;
        /// Image width.
        width: u32 = 320, "px", 8, 4096;
        /// Image height.
        height: u32 = 240, "px", 8, 4096;
        /// Horizontal field of view.
        fov_deg: f64 = 60.0, "deg", 5.0, 170.0;
        /// Camera ahead of the body origin.
        mount_x_m: f64 = 0.4, "m", -5.0, 5.0;
        /// Camera above the body origin.
        mount_z_m: f64 = 0.7, "m", -5.0, 5.0;
        /// Downward pitch.
        pitch_deg: f64 = 20.0, "deg", -60.0, 89.0;
        /// Farthest ground drawn.
        range_max_m: f64 = 40.0, "m", 1.0, 500.0;
        /// Fault: when the camera is blinded (sun glare: a white frame).
        blind_from_s: f64 = 0.0, "s", 0.0, 1e6;
        /// Fault: how long it stays blind (0: never).
        blind_for_s: f64 = 0.0, "s", 0.0, 1e6;
        /// Fitted at all.
        enabled: bool = true, "-", 0, 1;
    }
}

params! {
    /// Ground truth output.
    pub struct TruthConfig {
        /// Pose and velocity rate.
        rate_hz: f64 = 50.0, "Hz", 1.0, 1000.0;
    }
}

param_sections! {
    /// A whole scenario.
    pub struct ScenarioConfig {
        world: WorldConfig;
        rover: RoverConfig;
        imu: ImuConfig;
        encoders: EncoderConfig;
        gps: GpsConfig;
        lidar: LidarConfig;
        camera: CameraConfig;
        truth: TruthConfig;
    }
}

impl ScenarioConfig {
    /// Checks what single ranges cannot: the terrain kind, min below max, rates that divide
    /// the physics tick.
    ///
    /// # Errors
    /// [`rascal_core::params::ParamError::Invalid`] naming the key.
    pub fn validate(&self) -> Result<(), rascal_core::params::ParamError> {
        use rascal_core::params::ParamError::Invalid;
        let w = &self.world;
        if !["rockyard", "mars", "moon"].contains(&w.kind.as_str()) {
            return Err(Invalid {
                key: "world.kind".into(),
                reason: format!("{:?} is not rockyard, mars or moon", w.kind),
            });
        }
        for (key, lo, hi) in [
            ("world.rock_min_m", w.rock_min_m, w.rock_max_m),
            ("world.crater_min_m", w.crater_min_m, w.crater_max_m),
            ("world.target_min_m", w.target_min_m, w.target_max_m),
            ("lidar.tilt_min_deg", self.lidar.tilt_min_deg, self.lidar.tilt_max_deg),
            ("lidar.range_min_m", self.lidar.range_min_m, self.lidar.range_max_m),
        ] {
            if lo > hi {
                return Err(Invalid { key: key.into(), reason: format!("{lo} is above its maximum {hi}") });
            }
        }
        for (key, rate) in [
            ("imu.rate_hz", self.imu.rate_hz),
            ("encoders.rate_hz", self.encoders.rate_hz),
            ("gps.rate_hz", self.gps.rate_hz),
            ("lidar.rate_hz", self.lidar.rate_hz),
            ("camera.rate_hz", self.camera.rate_hz),
            ("truth.rate_hz", self.truth.rate_hz),
        ] {
            let period_ns = 1e9 / rate;
            if (period_ns - period_ns.round()).abs() > 1e-3 {
                return Err(Invalid { key: key.into(), reason: format!("{rate} Hz has no whole-nanosecond period") });
            }
        }
        Ok(())
    }
}

impl RoverConfig {
    /// The one robot model (footprint, clearance, limits, response) that every stage of
    /// the navigator sizes itself by, as the simulator's rover moves by it.
    pub fn model(&self) -> rascal_core::RobotModel {
        rascal_core::RobotModel {
            length_m: self.length_m,
            width_m: self.width_m,
            clearance_m: self.clearance_m,
            arm_reach_m: self.arm_reach_m,
            max_speed_mps: self.max_speed_mps,
            max_yaw_rate_radps: self.max_yaw_rate_radps,
            max_accel_mps2: self.max_accel_mps2,
            max_yaw_accel_radps2: self.max_yaw_accel_radps2,
            response_tau_s: self.response_tau_s,
        }
    }
}
