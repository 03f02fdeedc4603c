//! The simulator front end: radarmap-sim's physics for a scene, with the robot
//! on the scene's trajectory and the pan angle from the server's pan source
//! (so SetSweep works); sensor time advances 1/rate_hz per measurement
//! (paced in real time unless `--as-fast-as-possible`).
//!
//! Odometry: the simulator's own integrator is private to its run loop, so this
//! front end integrates the scene's odometry-noise model (same parameters) with
//! its own seeded generator; the poses differ from `radarmap simulate`'s
//! noise draw but follow the same statistics.

use super::{AcquireMeta, AcquireRequest, FrontEnd, FrontEndError};
use radarmap_core::{Mount, Pose2, SensorConfig};
use radarmap_sim::geometry::wrap_angle;
use radarmap_sim::{Scene, Simulator, Vec2};
use std::path::Path;

pub struct SimFrontEnd {
    scene: Scene,
    seed: Option<u64>,
    sim: Simulator,
    odo: Pose2,
    last_truth: Option<Pose2>,
    rng: u64,
}

impl SimFrontEnd {
    /// Loads a scene file; relative `file:` references resolve against its folder.
    pub fn from_file(path: &Path, seed: Option<u64>) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let load = move |rel: &str| std::fs::read_to_string(dir.join(rel)).map_err(|e| format!("{rel}: {e}"));
        let scene = Scene::from_yaml_str(&text, &load).map_err(|e| e.to_string())?;
        SimFrontEnd::new(scene, seed)
    }

    pub fn new(scene: Scene, seed: Option<u64>) -> Result<Self, String> {
        let sim = Simulator::new(scene.clone(), None, seed).map_err(|e| e.to_string())?;
        let start = scene.trajectory.pose(0.0);
        let rng = 0x5DEE_CE66_D1CE_4E5Bu64 ^ sim.seed().wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        Ok(SimFrontEnd { scene, seed, sim, odo: start, last_truth: None, rng })
    }

    fn gauss(&mut self) -> f64 {
        // xorshift64* + Box–Muller.
        let mut u = || {
            self.rng ^= self.rng >> 12;
            self.rng ^= self.rng << 25;
            self.rng ^= self.rng >> 27;
            ((self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    fn step_odometry(&mut self, truth: Pose2) {
        let Some(prev) = self.last_truth else {
            self.last_truth = Some(truth);
            self.odo = truth;
            return;
        };
        let n = self.scene.odometry_noise.clone();
        let (dx, dy) = (truth.x_m - prev.x_m, truth.y_m - prev.y_m);
        let dist = dx.hypot(dy);
        let dth = wrap_angle(truth.yaw_rad - prev.yaw_rad);
        let rel = if dist > 1e-12 { wrap_angle(dy.atan2(dx) - prev.yaw_rad) } else { 0.0 };
        let dist_n = dist * (1.0 + n.translation_std_frac * self.gauss());
        let rot_sd = n.rotation_std_frac * dth.abs() + n.drift_std_deg_per_m.to_radians() * dist;
        let dth_n = dth + rot_sd * self.gauss();
        let th = self.odo.yaw_rad;
        self.odo = Pose2 {
            x_m: self.odo.x_m + dist_n * (th + rel).cos(),
            y_m: self.odo.y_m + dist_n * (th + rel).sin(),
            yaw_rad: wrap_angle(th + dth_n),
        };
        self.last_truth = Some(truth);
    }
}

impl FrontEnd for SimFrontEnd {
    fn name(&self) -> String {
        format!("sim:{}", self.scene.name)
    }

    fn configure(&mut self, config: &SensorConfig) -> Result<(), FrontEndError> {
        if config != self.sim.config() {
            self.sim = Simulator::new(self.scene.clone(), Some(config.clone()), self.seed)
                .map_err(|e| FrontEndError(format!("sim: {e}")))?;
        }
        Ok(())
    }

    fn acquire(&mut self, req: &AcquireRequest, buf: &mut Vec<i16>) -> Result<AcquireMeta, FrontEndError> {
        let t_s = req.t_s;
        let truth = self.scene.trajectory.pose(t_s);
        self.step_odometry(truth);
        let pan = if req.pan_rad.is_finite() { req.pan_rad } else { 0.0 };
        let pose = self.sim.sensor_pose(truth, pan);
        let dt = 1e-3;
        let ahead = self.sim.sensor_pose(self.scene.trajectory.pose(t_s + dt), pan);
        let vel = Vec2::new((ahead.x_m - pose.x_m) / dt, (ahead.y_m - pose.y_m) / dt);
        buf.resize(self.sim.config().samples as usize, 0);
        self.sim.measure_at_into(pose, vel, t_s, buf);
        Ok(AcquireMeta { t_s: None, pan_rad: None, pose: Some(truth), odometry: Some(self.odo) })
    }

    fn nominal_rate_hz(&self, _config: &SensorConfig) -> Option<f64> {
        Some(self.scene.rate_hz)
    }

    fn virtual_clock(&self) -> bool {
        true
    }

    fn mount(&self) -> Mount {
        self.scene.mount
    }

    fn initial_config(&self) -> Option<SensorConfig> {
        Some(self.scene.config.clone())
    }

    fn initial_sweep(&self) -> Option<(f64, f64)> {
        self.scene.sweep.map(|s| (s.amplitude_rad, s.period_s))
    }
}
