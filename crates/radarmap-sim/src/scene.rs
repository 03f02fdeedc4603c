//! Scene files (SPEC §4, version 1): parsing with field paths in every error,
//! validation, and the resolved scene the simulator runs on.

use crate::geometry::{Segment, Vec2};
use crate::materials::{builtin_materials, known_names, Material, MaterialSpec};
use crate::params::{IfChainParams, PropagationParams};
use crate::trajectory::{parse_csv, Trajectory};
use radarmap_core::SensorConfig;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;

/// A scene that does not follow the format: one line naming the field path,
/// the value and what was expected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub path: String,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.path, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

fn serr(path: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError { path: path.into(), message: message.into() }
}

fn invalid(path: impl Into<String>, value: impl fmt::Display, expected: &str) -> SceneError {
    serr(path, format!("{value} is invalid (expected {expected})"))
}

// ---------------------------------------------------------------- raw file

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    version: Option<u32>,
    name: Option<String>,
    description: Option<String>,
    #[serde(default)]
    materials: BTreeMap<String, MaterialSpec>,
    #[serde(default)]
    walls: Vec<RawWall>,
    #[serde(default)]
    targets: Vec<RawTarget>,
    robot: Option<RawRobot>,
    sensor: Option<RawSensor>,
    laser: Option<RawLaser>,
    ceiling: Option<RawPlane>,
    floor: Option<RawPlane>,
    seed: Option<u64>,
    duration_s: Option<f64>,
    propagation: Option<PropagationParams>,
    if_chain: Option<IfChainParams>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWall {
    material: String,
    thickness: Option<f64>,
    points: Vec<[f64; 2]>,
    #[serde(default)]
    closed: bool,
}

#[derive(Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TargetKind {
    /// Retro-reflecting trihedral: strong, no bistatic (mixed) multipath.
    CornerReflector,
    /// Isotropic point scatterer.
    Point,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    kind: TargetKind,
    position: [f64; 2],
    rcs_dbsm: f64,
    velocity: Option<[f64; 2]>,
    z: Option<f64>,
    radius_m: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    trajectory: RawTrajectory,
    odometry_noise: Option<OdometryNoise>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrajectory {
    waypoints: Option<Vec<[f64; 2]>>,
    speed: Option<f64>,
    file: Option<String>,
    turn_rate_deg_s: Option<f64>,
    #[serde(default, rename = "loop")]
    loop_back: bool,
    start_heading_deg: Option<f64>,
}

/// Odometry error model: the odometry pose integrates noisy increments.
#[derive(Deserialize, Clone, Debug, Default, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct OdometryNoise {
    /// Std of the travelled distance, as a fraction of the distance.
    pub translation_std_frac: f64,
    /// Std of the turned angle, as a fraction of the angle.
    pub rotation_std_frac: f64,
    /// Std of the heading drift per metre travelled (deg/m).
    pub drift_std_deg_per_m: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSensor {
    mount: Option<RawMount>,
    sweep: Option<RawSweep>,
    rate_hz: Option<f64>,
    config: Option<SensorConfig>,
}

#[derive(Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawMount {
    x: f64,
    y: f64,
    z: f64,
    yaw_deg: f64,
    tilt_deg: f64,
}

impl Default for RawMount {
    fn default() -> Self {
        RawMount { x: 0.0, y: 0.0, z: 0.5, yaw_deg: 90.0, tilt_deg: 0.0 }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    amplitude_deg: f64,
    period_s: f64,
}

#[derive(Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RawLaser {
    beams: u32,
    fov_deg: f64,
    max_range_m: f64,
    rate_hz: f64,
    noise_std_m: f64,
    x: f64,
    y: f64,
    yaw_deg: f64,
    target_radius_m: f64,
}

impl Default for RawLaser {
    fn default() -> Self {
        RawLaser {
            beams: 180,
            fov_deg: 180.0,
            max_range_m: 30.0,
            rate_hz: 10.0,
            noise_std_m: 0.01,
            x: 0.0,
            y: 0.0,
            yaw_deg: 0.0,
            target_radius_m: 0.1,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlane {
    height_m: Option<f64>,
    material: String,
    /// Backscatter coefficient σ⁰ of the rough plane (dB m²/m²); absent = no clutter.
    clutter_db: Option<f64>,
}

// ---------------------------------------------------------------- resolved

/// A wall polyline as given in the file.
#[derive(Clone, Debug)]
pub struct Wall {
    pub material: usize,
    /// Informational (ground-truth maps); the radar sees the polyline as the surface.
    pub thickness_m: f64,
    pub points: Vec<Vec2>,
    pub closed: bool,
}

#[derive(Clone, Debug)]
pub struct Target {
    pub kind: TargetKind,
    /// Position at t = 0 (m).
    pub position: Vec2,
    /// Height (m); None = at the sensor's height.
    pub z_m: Option<f64>,
    pub rcs_dbsm: f64,
    /// Constant velocity (m/s).
    pub velocity: Vec2,
    /// Radius the laser sees (m).
    pub radius_m: f64,
}

impl Target {
    pub fn position_at(&self, t_s: f64) -> Vec2 {
        self.position.add(self.velocity.scale(t_s))
    }
}

/// Horizontal ceiling or floor plane.
#[derive(Clone, Debug)]
pub struct Plane {
    pub height_m: f64,
    pub material: usize,
    /// Distributed (rough-surface) backscatter σ⁰ in m²/m², linear; 0 = none
    /// (scene `clutter_db`). See docs/simulator.md, "Floor/ceiling clutter".
    pub clutter_sigma0: f64,
}

/// Where the radar sits on the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mount {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    pub yaw_rad: f64,
    pub tilt_rad: f64,
}

/// Triangle-wave pan about the mount yaw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    pub amplitude_rad: f64,
    pub period_s: f64,
}

impl Sweep {
    /// Pan angle at `t_s`: 0 at t = 0, rising to +amplitude at a quarter period.
    pub fn pan_rad(&self, t_s: f64) -> f64 {
        let u = t_s / self.period_s;
        self.amplitude_rad * (2.0 / std::f64::consts::PI) * (std::f64::consts::TAU * u).sin().asin()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct LaserSpec {
    pub beams: u32,
    pub fov_rad: f64,
    pub max_range_m: f64,
    pub rate_hz: f64,
    pub noise_std_m: f64,
    /// Scanner pose on the robot.
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    pub target_radius_m: f64,
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub description: String,
    pub materials: Vec<Material>,
    pub walls: Vec<Wall>,
    /// All wall pieces, flattened.
    pub segments: Vec<Segment>,
    pub targets: Vec<Target>,
    pub ceiling: Option<Plane>,
    pub floor: Option<Plane>,
    pub trajectory: Trajectory,
    pub odometry_noise: OdometryNoise,
    pub mount: Mount,
    pub sweep: Option<Sweep>,
    pub rate_hz: f64,
    pub config: SensorConfig,
    pub laser: Option<LaserSpec>,
    pub seed: u64,
    /// Explicit duration, else the trajectory's.
    pub duration_s: Option<f64>,
    pub propagation: PropagationParams,
    pub if_chain: IfChainParams,
}

/// Default turn-on-the-spot rate (deg/s).
pub const DEFAULT_TURN_RATE_DEG_S: f64 = 45.0;
/// Default measurement rate when the scene names none (measurements/s).
pub const DEFAULT_RATE_HZ: f64 = 50.0;
/// Duration of a scene whose robot does not move and which names none (s).
pub const DEFAULT_STATIC_DURATION_S: f64 = 10.0;

fn yaml_message(e: &serde_yaml::Error) -> String {
    let mut msg = e.to_string();
    // serde_yaml appends " at line L column C"; keep it, formatted as a suffix.
    if let Some(loc) = e.location() {
        let suffix = format!(" at line {} column {}", loc.line(), loc.column());
        if let Some(stripped) = msg.strip_suffix(&suffix) {
            msg = format!("{stripped} (line {}, column {})", loc.line(), loc.column());
        }
    }
    msg.replace('`', "'")
}

fn finite_pos(path: &str, v: f64, what: &str) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(path, v, what))
    }
}

fn finite(path: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(path, v, "a finite number"))
    }
}

impl Scene {
    /// Parses and validates a scene. `load_file` reads files the scene names
    /// (the trajectory CSV), relative to wherever the caller decides.
    pub fn from_yaml_str(text: &str, load_file: &dyn Fn(&str) -> Result<String, String>) -> Result<Scene, SceneError> {
        if text.trim().is_empty() {
            return Err(serr("scene", "empty document (expected a YAML mapping with walls, robot, sensor, ...)"));
        }
        // Syntax first, so a malformed file is reported as such and not as a bad field.
        if let Err(e) = serde_yaml::from_str::<serde_yaml::Value>(text) {
            return Err(serr("scene", format!("malformed YAML: {}", yaml_message(&e))));
        }
        let de = serde_yaml::Deserializer::from_str(text);
        let raw: RawScene = match serde_path_to_error::deserialize(de) {
            Ok(r) => r,
            Err(e) => {
                let path = e.path().to_string();
                let inner = e.into_inner();
                let mut msg = yaml_message(&inner);
                // serde_yaml sometimes prefixes its own copy of the path.
                if let Some(rest) = msg.strip_prefix(&format!("{path}: ")) {
                    msg = rest.to_string();
                }
                if let Some(rest) = msg.strip_prefix("unknown field '") {
                    // "unknown field 'x', expected one of ..." -> "<path>.x: unknown field (expected ...)"
                    if let Some((field, tail)) = rest.split_once('\'') {
                        let full = if path == "." || path.is_empty() {
                            field.to_string()
                        } else if path == field || path.ends_with(&format!(".{field}")) {
                            path.clone()
                        } else {
                            format!("{path}.{field}")
                        };
                        let tail = tail.trim_start_matches(',').trim();
                        return Err(serr(full, format!("unknown field ({tail})")));
                    }
                }
                if path == "." || path.is_empty() {
                    return Err(serr("scene", msg));
                }
                return Err(serr(path, msg));
            }
        };
        Scene::resolve(raw, load_file)
    }

    fn resolve(raw: RawScene, load_file: &dyn Fn(&str) -> Result<String, String>) -> Result<Scene, SceneError> {
        if let Some(v) = raw.version {
            if v != 1 {
                return Err(invalid("version", v, "1"));
            }
        }
        // Materials: built-ins, then the scene's additions and overrides.
        let mut materials = builtin_materials();
        for (name, spec) in &raw.materials {
            let base_idx = materials.iter().position(|m| &m.name == name);
            let m = Material::from_spec(name, spec, base_idx.map(|i| &materials[i]))
                .map_err(|(f, e)| serr(format!("materials.{name}.{f}"), e))?;
            match base_idx {
                Some(i) => materials[i] = m,
                None => materials.push(m),
            }
        }
        let lookup = |path: String, name: &str| -> Result<usize, SceneError> {
            materials
                .iter()
                .position(|m| m.name == name)
                .ok_or_else(|| serr(path, format!("unknown '{name}' (known: {})", known_names(&materials))))
        };

        let mut walls = Vec::new();
        let mut segments = Vec::new();
        for (i, w) in raw.walls.iter().enumerate() {
            let material = lookup(format!("walls[{i}].material"), &w.material)?;
            if w.points.len() < 2 {
                return Err(serr(format!("walls[{i}].points"), "needs at least 2 points"));
            }
            for (j, p) in w.points.iter().enumerate() {
                finite(&format!("walls[{i}].points[{j}][0]"), p[0])?;
                finite(&format!("walls[{i}].points[{j}][1]"), p[1])?;
            }
            let thickness_m = match w.thickness {
                Some(t) => finite_pos(&format!("walls[{i}].thickness"), t, "a positive thickness in m")?,
                None => 0.1,
            };
            let points: Vec<Vec2> = w.points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
            let n = points.len();
            let pieces = if w.closed && n > 2 { n } else { n - 1 };
            for k in 0..pieces {
                let (a, b) = (points[k], points[(k + 1) % n]);
                if b.sub(a).norm() > 1e-9 {
                    segments.push(Segment { a, b, material, wall: i });
                }
            }
            walls.push(Wall { material, thickness_m, points, closed: w.closed });
        }

        let mut targets = Vec::new();
        for (i, t) in raw.targets.iter().enumerate() {
            let p = format!("targets[{i}]");
            finite(&format!("{p}.position[0]"), t.position[0])?;
            finite(&format!("{p}.position[1]"), t.position[1])?;
            if !(t.rcs_dbsm.is_finite() && t.rcs_dbsm.abs() <= 100.0) {
                return Err(invalid(format!("{p}.rcs_dbsm"), t.rcs_dbsm, "a number of dBsm in -100..=100"));
            }
            let velocity = match t.velocity {
                Some(v) => {
                    Vec2::new(finite(&format!("{p}.velocity[0]"), v[0])?, finite(&format!("{p}.velocity[1]"), v[1])?)
                }
                None => Vec2::default(),
            };
            let z_m = t.z.map(|z| finite(&format!("{p}.z"), z)).transpose()?;
            let radius_m = match t.radius_m {
                Some(r) => finite_pos(&format!("{p}.radius_m"), r, "a positive radius in m")?,
                None => 0.1,
            };
            targets.push(Target {
                kind: t.kind,
                position: Vec2::new(t.position[0], t.position[1]),
                z_m,
                rcs_dbsm: t.rcs_dbsm,
                velocity,
                radius_m,
            });
        }

        let plane = |name: &str, p: &Option<RawPlane>, default_h: Option<f64>| -> Result<Option<Plane>, SceneError> {
            let Some(p) = p else { return Ok(None) };
            let material = lookup(format!("{name}.material"), &p.material)?;
            let height_m = match (p.height_m, default_h) {
                (Some(h), _) => finite(&format!("{name}.height_m"), h)?,
                (None, Some(h)) => h,
                (None, None) => return Err(serr(format!("{name}.height_m"), "missing (expected a height in m)")),
            };
            let clutter_sigma0 = match p.clutter_db {
                None => 0.0,
                Some(d) => 10f64.powf(finite(&format!("{name}.clutter_db"), d)? / 10.0),
            };
            Ok(Some(Plane { height_m, material, clutter_sigma0 }))
        };
        let ceiling = plane("ceiling", &raw.ceiling, None)?;
        let floor = plane("floor", &raw.floor, Some(0.0))?;

        // Robot trajectory.
        let (trajectory, odometry_noise) = match &raw.robot {
            None => (Trajectory::from_waypoints(&[[0.0, 0.0]], 1.0, 1.0, None), OdometryNoise::default()),
            Some(r) => {
                let tp = "robot.trajectory";
                let t = &r.trajectory;
                let turn_deg = match t.turn_rate_deg_s {
                    Some(v) => finite_pos(&format!("{tp}.turn_rate_deg_s"), v, "a positive number of deg/s")?,
                    None => DEFAULT_TURN_RATE_DEG_S,
                };
                let traj = match (&t.waypoints, &t.file) {
                    (Some(_), Some(_)) => {
                        return Err(serr(tp, "has both waypoints and file (expected one of them)"));
                    }
                    (None, None) => return Err(serr(tp, "missing waypoints or file (expected one of them)")),
                    (Some(w), None) => {
                        if w.is_empty() {
                            return Err(serr(format!("{tp}.waypoints"), "needs at least 1 point"));
                        }
                        for (j, p) in w.iter().enumerate() {
                            finite(&format!("{tp}.waypoints[{j}][0]"), p[0])?;
                            finite(&format!("{tp}.waypoints[{j}][1]"), p[1])?;
                        }
                        let speed = match t.speed {
                            Some(s) => finite_pos(&format!("{tp}.speed"), s, "a positive number of m/s")?,
                            None if w.len() == 1 => 1.0,
                            None => {
                                return Err(serr(format!("{tp}.speed"), "missing (expected a positive number of m/s)"))
                            }
                        };
                        let mut pts = w.clone();
                        if t.loop_back && pts.len() > 1 {
                            pts.push(pts[0]);
                        }
                        let heading = t.start_heading_deg.map(|h| h.to_radians());
                        Trajectory::from_waypoints(&pts, speed, turn_deg.to_radians(), heading)
                    }
                    (None, Some(f)) => {
                        let text =
                            load_file(f).map_err(|e| serr(format!("{tp}.file"), format!("cannot read '{f}': {e}")))?;
                        let rows = parse_csv(&text).map_err(|e| serr(format!("{tp}.file"), format!("'{f}' {e}")))?;
                        Trajectory::from_samples(&rows)
                    }
                };
                let n = r.odometry_noise.clone().unwrap_or_default();
                for (f, v) in [
                    ("translation_std_frac", n.translation_std_frac),
                    ("rotation_std_frac", n.rotation_std_frac),
                    ("drift_std_deg_per_m", n.drift_std_deg_per_m),
                ] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(invalid(format!("robot.odometry_noise.{f}"), v, "a non-negative number"));
                    }
                }
                (traj, n)
            }
        };

        let sensor = raw.sensor.unwrap_or_default();
        let m = sensor.mount.unwrap_or_default();
        for (f, v) in [("x", m.x), ("y", m.y), ("z", m.z), ("yaw_deg", m.yaw_deg), ("tilt_deg", m.tilt_deg)] {
            finite(&format!("sensor.mount.{f}"), v)?;
        }
        let mount =
            Mount { x_m: m.x, y_m: m.y, z_m: m.z, yaw_rad: m.yaw_deg.to_radians(), tilt_rad: m.tilt_deg.to_radians() };
        let sweep = match sensor.sweep {
            Some(s) => {
                if !(s.amplitude_deg.is_finite() && (0.0..=180.0).contains(&s.amplitude_deg)) {
                    return Err(invalid("sensor.sweep.amplitude_deg", s.amplitude_deg, "an angle in 0..=180 degrees"));
                }
                let period_s = finite_pos("sensor.sweep.period_s", s.period_s, "a positive number of s")?;
                Some(Sweep { amplitude_rad: s.amplitude_deg.to_radians(), period_s })
            }
            None => None,
        };
        let config = sensor.config.unwrap_or_default();
        config.validate().map_err(|e| {
            serr(format!("sensor.config.{}", e.field), format!("{} is invalid (expected {})", e.value, e.expected))
        })?;
        let rate_hz = match sensor.rate_hz {
            Some(r) => finite_pos("sensor.rate_hz", r, "a positive number of measurements/s")?,
            None => DEFAULT_RATE_HZ,
        };

        let laser = match raw.laser {
            None => None,
            Some(l) => {
                if !(1..=100_000).contains(&l.beams) {
                    return Err(invalid("laser.beams", l.beams, "an integer in 1..=100000"));
                }
                if !(l.fov_deg > 0.0 && l.fov_deg <= 360.0) {
                    return Err(invalid("laser.fov_deg", l.fov_deg, "an angle in (0, 360] degrees"));
                }
                let max_range_m = finite_pos("laser.max_range_m", l.max_range_m, "a positive range in m")?;
                let rate_hz = finite_pos("laser.rate_hz", l.rate_hz, "a positive number of scans/s")?;
                if !(l.noise_std_m.is_finite() && l.noise_std_m >= 0.0) {
                    return Err(invalid("laser.noise_std_m", l.noise_std_m, "a non-negative number of m"));
                }
                finite("laser.x", l.x)?;
                finite("laser.y", l.y)?;
                finite("laser.yaw_deg", l.yaw_deg)?;
                let target_radius_m = finite_pos("laser.target_radius_m", l.target_radius_m, "a positive radius in m")?;
                Some(LaserSpec {
                    beams: l.beams,
                    fov_rad: l.fov_deg.to_radians(),
                    max_range_m,
                    rate_hz,
                    noise_std_m: l.noise_std_m,
                    x_m: l.x,
                    y_m: l.y,
                    yaw_rad: l.yaw_deg.to_radians(),
                    target_radius_m,
                })
            }
        };
        let duration_s = raw.duration_s.map(|d| finite_pos("duration_s", d, "a positive number of s")).transpose()?;
        let propagation = raw.propagation.unwrap_or_default();
        propagation.check().map_err(|(f, e)| serr(format!("propagation.{f}"), e))?;
        let if_chain = raw.if_chain.unwrap_or_default();
        if_chain.check().map_err(|(f, e)| serr(format!("if_chain.{f}"), e))?;

        Ok(Scene {
            name: raw.name.unwrap_or_else(|| "unnamed".to_string()),
            description: raw.description.unwrap_or_default(),
            materials,
            walls,
            segments,
            targets,
            ceiling,
            floor,
            trajectory,
            odometry_noise,
            mount,
            sweep,
            rate_hz,
            config,
            laser,
            seed: raw.seed.unwrap_or(0),
            duration_s,
            propagation,
            if_chain,
        })
    }

    /// The run's length: explicit `duration_s`, else the trajectory's (10 s if it does not move).
    pub fn run_duration_s(&self) -> f64 {
        self.duration_s.unwrap_or_else(|| {
            let d = self.trajectory.duration_s();
            if d > 0.0 {
                d
            } else {
                DEFAULT_STATIC_DURATION_S
            }
        })
    }

    /// A scene with nothing but the given walls/targets, for experiments and tests.
    pub fn empty() -> Scene {
        Scene::from_yaml_str("name: empty\n", &|_| Err("no files".into())).expect("empty scene is valid")
    }

    /// Index of a material by name.
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }

    /// Adds a straight wall (for programmatic scenes).
    pub fn add_wall(&mut self, material: &str, a: [f64; 2], b: [f64; 2]) {
        let material = self.material_index(material).expect("known material");
        let wall = self.walls.len();
        let (a, b) = (Vec2::new(a[0], a[1]), Vec2::new(b[0], b[1]));
        self.walls.push(Wall { material, thickness_m: 0.1, points: vec![a, b], closed: false });
        self.segments.push(Segment { a, b, material, wall });
    }

    /// Adds a target (for programmatic scenes).
    pub fn add_target(&mut self, kind: TargetKind, position: [f64; 2], rcs_dbsm: f64, velocity: [f64; 2]) {
        self.targets.push(Target {
            kind,
            position: Vec2::new(position[0], position[1]),
            z_m: None,
            rcs_dbsm,
            velocity: Vec2::new(velocity[0], velocity[1]),
            radius_m: 0.1,
        });
    }
}
