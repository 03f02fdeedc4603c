//! From a sensor pose to the list of echoes (range, amplitude, range rate).
//!
//! Amplitudes are in "code0": IF amplitude in ADC codes at 0 dB AGC gain.
//! Radar equation: P ∝ G²·σ/R⁴, so amplitude ∝ sqrt(g2)·sqrt(σ)/R², with g2 the
//! two-way pattern gain. Everything is scaled to the reference corner reflector
//! (`reference_amplitude_code0` at `reference_reflector_range_m` on boresight).
//! Walls: a specular return at the foot of the perpendicular (if on the wall
//! and in the fan), shaped by the material's visibility lobe, plus a diffuse
//! part sampled by rays across the beam. Transmissive walls pass the beam on
//! with their transmittance, applied there and back.
//!
//! One submodule per group of paths (`walls`, `planes`, `targets`);
//! `compute` runs them in a fixed order (the order of the returns).

mod index;
mod planes;
mod targets;
#[cfg(test)]
mod tests;
mod walls;

use crate::antenna::Antenna;
use crate::geometry::{ray_segment, wrap_angle, Segment, Vec2};
use crate::scene::{Scene, TargetKind};
use index::WallIndex;
use radarmap_core::{Mount, Pose2};
use std::sync::Mutex;

/// World pose of the radar itself (not the robot): the propagation needs its
/// height and tilt too, which a planar [`Pose2`] has not.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorPose {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    /// Boresight bearing in the world, counter-clockwise from +x (rad).
    pub yaw_rad: f64,
    /// Boresight elevation, positive up (rad).
    pub tilt_rad: f64,
}

impl SensorPose {
    /// The radar on `mount` of a robot at `robot`, panned by `pan_rad` about the mount yaw.
    pub fn on_robot(robot: Pose2, mount: &Mount, pan_rad: f64) -> SensorPose {
        let m = mount;
        let (c, s) = (robot.yaw_rad.cos(), robot.yaw_rad.sin());
        SensorPose {
            x_m: robot.x_m + c * m.x_m - s * m.y_m,
            y_m: robot.y_m + s * m.x_m + c * m.y_m,
            z_m: m.z_m,
            yaw_rad: wrap_angle(robot.yaw_rad + m.yaw_rad + pan_rad),
            tilt_rad: m.tilt_rad,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReturnKind {
    Direct,
    Multipath,
}

/// What produced a return.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReturnSource {
    /// Specular return of a wall (index into `Scene::walls`).
    WallSpecular(usize),
    /// Diffuse return of a wall sampled by one ray.
    WallDiffuse(usize),
    Target(usize),
    Ceiling,
    Floor,
}

/// One echo: a beat tone in the IF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Return {
    /// Range at the start of the measurement (m) — half the round-trip path.
    pub range_m: f64,
    /// IF amplitude before filter and AGC (code0).
    pub amplitude: f64,
    /// d(range)/dt, positive receding (m/s).
    pub range_rate_mps: f64,
    pub kind: ReturnKind,
    pub source: ReturnSource,
}

/// Per-material quantities the hot loop needs.
#[derive(Clone, Debug)]
struct MatPhys {
    /// Perpendicular echo amplitude at the sample range relative to the reference reflector at its range.
    echo: f64,
    /// One-way transmitted amplitude (0 = opaque).
    trans: f64,
    /// Specular visibility lobe L(ψ) = exp(−k ψ²).
    spec_k: f64,
    /// Diffuse power relative to perpendicular specular.
    diffuse: f64,
    mirror: f64,
}

/// Computes returns for one scene; holds scratch buffers so repeated calls do not allocate.
pub struct Propagator {
    antenna: Antenna,
    mats: Vec<MatPhys>,
    /// Ray offsets from boresight (rad) and normalised two-way power weights (Σ = 1).
    rays: Vec<(f64, f64)>,
    a_ref: f64,
    sigma_ref_m2: f64,
    r_ref_m: f64,
    r_sample_m: f64,
    wall_exp: f64,
    min_rel_amp: f64,
    max_range_m: f64,
    multipath_walls: bool,
    multipath_planes: bool,
    min_mirror: f64,
    self_refl: f64,
    clutter_dx_m: f64,
    clutter_max_m: f64,
    seed: u64,
    hits: Vec<(f64, usize)>,
    /// Scratch: segments that reach into the fan (candidate mirrors).
    fan_segments: Vec<usize>,
    /// The walls in a grid, so each ray and mirror looks only at walls near it.
    index: WallIndex,
    /// Whether `index` may use a grid (false: every query returns every wall).
    use_grid: bool,
    /// Scratch: candidate walls of a ray (`collect_hits`) and of a mirror pair.
    ray_walls: Vec<u32>,
    /// Walls that may reach into the fan within range (specular points, mirrors).
    fan_walls: Vec<u32>,
    pair_walls: Vec<u32>,
    /// Scratch of `transmission` (a mutex, never contended, so the `&self`
    /// paths can use it and the propagator stays `Sync`).
    path_walls: Mutex<Vec<u32>>,
}

fn dbsm_to_m2(dbsm: f64) -> f64 {
    10f64.powf(dbsm / 10.0)
}

impl Propagator {
    pub fn new(scene: &Scene) -> Self {
        Self::with_spatial_index(scene, true)
    }

    /// `grid` false: no spatial index, every ray and mirror tests every wall
    /// (the reference the index must reproduce bit for bit).
    pub fn with_spatial_index(scene: &Scene, grid: bool) -> Self {
        let p = &scene.propagation;
        let antenna = Antenna::new(p);
        let mats = scene
            .materials
            .iter()
            .map(|m| {
                let d = m.diffuse_power_ratio();
                // Calibrate the specular lobe so that spec(ψ_v) + D = ½(1 + D) at
                // ψ_v = visibility/2: the thesis 6.2.2 definition of visibility.
                let psi_v = (m.visibility_deg / 2.0).to_radians();
                let want = 0.5 * (1.0 - d) / antenna.horizontal(psi_v);
                let spec_k = if want >= 1.0 {
                    0.0
                } else if want <= 1e-9 {
                    1e6
                } else {
                    -want.ln() / (psi_v * psi_v)
                };
                MatPhys {
                    echo: m.echo_amplitude_ratio(),
                    trans: m.transmittance_amplitude(),
                    spec_k,
                    diffuse: d,
                    mirror: m.mirror_coefficient,
                }
            })
            .collect();
        let n = p.rays_per_beam.max(1);
        let half = antenna.fan_half_rad;
        let mut rays: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let b = if n == 1 { 0.0 } else { -half + 2.0 * half * i as f64 / (n - 1) as f64 };
                (b, antenna.horizontal(b))
            })
            .collect();
        let sum: f64 = rays.iter().map(|r| r.1).sum();
        for r in &mut rays {
            r.1 /= sum;
        }
        Propagator {
            antenna,
            mats,
            rays,
            a_ref: p.reference_amplitude_code0,
            sigma_ref_m2: dbsm_to_m2(p.reference_reflector_rcs_dbsm),
            r_ref_m: p.reference_reflector_range_m,
            r_sample_m: p.material_sample_range_m,
            wall_exp: p.wall_range_exponent,
            min_rel_amp: 10f64.powf(p.min_relative_amplitude_db / 20.0),
            max_range_m: p.max_trace_range_m,
            multipath_walls: p.multipath_walls,
            multipath_planes: p.multipath_planes,
            min_mirror: p.min_mirror_coefficient,
            self_refl: p.sensor_reflection_coefficient,
            clutter_dx_m: p.clutter_patch_m,
            clutter_max_m: p.clutter_max_range_m.min(p.max_trace_range_m),
            seed: scene.seed,
            hits: Vec::with_capacity(64),
            fan_segments: Vec::with_capacity(64),
            index: WallIndex::new(&scene.segments, grid),
            use_grid: grid,
            ray_walls: Vec::with_capacity(64),
            fan_walls: Vec::with_capacity(64),
            pair_walls: Vec::with_capacity(64),
            path_walls: Mutex::new(Vec::with_capacity(64)),
        }
    }

    /// Whether the walls are in a grid (a scene with few walls does without).
    pub fn has_spatial_index(&self) -> bool {
        self.index.is_grid()
    }

    pub fn antenna(&self) -> &Antenna {
        &self.antenna
    }

    /// One-way amplitude transmission along the straight path a→b through every
    /// wall except `skip` (0 if an opaque wall is in the way).
    fn transmission(&self, segs: &[Segment], a: Vec2, b: Vec2, skip: [usize; 2]) -> f64 {
        let d = b.sub(a);
        let len = d.norm();
        if len < 1e-9 {
            return 1.0;
        }
        let u = d.scale(1.0 / len);
        let mut guard = self.path_walls.lock().unwrap_or_else(|e| e.into_inner());
        let cands = &mut *guard;
        self.index.along(a, b, cands);
        let mut t = 1.0;
        for &i in cands.iter() {
            let (i, s) = (i as usize, &segs[i as usize]);
            if i == skip[0] || i == skip[1] {
                continue;
            }
            if let Some(h) = ray_segment(a, u, s, 1e-6) {
                if h < len - 1e-6 {
                    t *= self.mats[s.material].trans;
                    if t == 0.0 {
                        break;
                    }
                }
            }
        }
        t
    }

    /// Perpendicular wall echo amplitude at range `r` for material `m` (code0).
    #[inline]
    fn wall_amp(&self, m: usize, r: f64) -> f64 {
        self.a_ref * self.mats[m].echo * (self.r_sample_m / r.max(0.05)).powf(self.wall_exp)
    }

    /// Point echo amplitude (code0) of RCS `sigma_m2` over one-way path lengths r1, r2.
    #[inline]
    fn point_amp(&self, sigma_m2: f64, r1: f64, r2: f64) -> f64 {
        self.a_ref * (sigma_m2 / self.sigma_ref_m2).sqrt() * self.r_ref_m * self.r_ref_m / (r1.max(0.05) * r2.max(0.05))
    }

    /// All returns for the sensor at `pose` moving at `vel` (m/s), scene time `t_s`.
    pub fn compute(&mut self, scene: &Scene, pose: &SensorPose, vel: Vec2, t_s: f64, out: &mut Vec<Return>) {
        out.clear();
        if !self.index.matches(&scene.segments) {
            self.index = WallIndex::new(&scene.segments, self.use_grid);
        }
        let shot = Shot {
            scene,
            pose,
            s: Vec2::new(pose.x_m, pose.y_m),
            vel,
            t_s,
            half: self.antenna.fan_half_rad,
            v_wall: self.antenna.vertical(-pose.tilt_rad),
        };
        // The order of the paths is the order of `out`, which the IF synthesis sums in.
        if shot.v_wall > 0.0 {
            self.index.fan(shot.s, pose.yaw_rad, shot.half, self.max_range_m, &mut self.fan_walls);
            self.wall_specular(&shot, out);
            self.wall_diffuse(&shot, out);
            if self.multipath_walls {
                self.wall_mirror(&shot, out);
            }
        }
        self.plane_direct(&shot, out);
        self.plane_clutter(&shot, out);
        self.targets(&shot, out);
        if self.self_refl > 0.0 {
            self.self_bounce(scene, out);
        }
        self.prune(out);
    }

    /// Sorts into `self.hits` the (distance, segment) of every wall the ray from
    /// `s` along `dir` crosses, nearer than `max_t` if given.
    fn collect_hits(&mut self, segs: &[Segment], s: Vec2, dir: Vec2, max_t: Option<f64>) {
        self.hits.clear();
        self.index.ray(s, dir, max_t, &mut self.ray_walls);
        for &si in &self.ray_walls {
            let si = si as usize;
            if let Some(t) = ray_segment(s, dir, &segs[si], 1e-6) {
                if max_t.is_none_or(|m| t < m) {
                    self.hits.push((t, si));
                }
            }
        }
        self.hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// Where the path from the sensor image `s_img` along `u` (unit) meets
    /// `mirror` before `len`, with that point's bearing off boresight; None
    /// when it misses the mirror or the point is outside the fan.
    fn mirror_bounce(&self, shot: &Shot, mirror: &Segment, s_img: Vec2, u: Vec2, len: f64) -> Option<(Vec2, f64)> {
        let tq = ray_segment(s_img, u, mirror, 1e-9)?;
        if tq >= len {
            return None;
        }
        let q = s_img.add(u.scale(tq));
        let beta = wrap_angle(q.sub(shot.s).angle() - shot.pose.yaw_rad);
        if beta.abs() > shot.half {
            return None;
        }
        Some((q, beta))
    }

    /// Second-order sensor ↔ target bounce of the direct specular wall and target echoes.
    fn self_bounce(&self, scene: &Scene, out: &mut Vec<Return>) {
        let n = out.len();
        for i in 0..n {
            let r = out[i];
            if r.kind != ReturnKind::Direct {
                continue;
            }
            let ratio = match r.source {
                ReturnSource::WallSpecular(w) => self.mats[scene.walls[w].material].mirror * 0.5f64.powf(self.wall_exp),
                ReturnSource::Target(ti) => match scene.targets[ti].kind {
                    TargetKind::CornerReflector => 0.25,
                    TargetKind::Point => 0.0,
                },
                _ => 0.0,
            };
            if ratio > 0.0 && 2.0 * r.range_m <= self.max_range_m {
                out.push(Return {
                    range_m: 2.0 * r.range_m,
                    amplitude: r.amplitude * self.self_refl * ratio,
                    range_rate_mps: 2.0 * r.range_rate_mps,
                    kind: ReturnKind::Multipath,
                    source: r.source,
                });
            }
        }
    }

    /// Drops negligible echoes: they cost synthesis time and change nothing.
    fn prune(&self, out: &mut Vec<Return>) {
        let max_amp = out.iter().map(|r| r.amplitude).fold(0.0, f64::max);
        let floor = max_amp * self.min_rel_amp;
        out.retain(|r| r.amplitude > floor && r.amplitude.is_finite());
    }
}

/// What every path needs of one `compute` call.
struct Shot<'a> {
    scene: &'a Scene,
    pose: &'a SensorPose,
    /// Sensor position in the plane.
    s: Vec2,
    vel: Vec2,
    t_s: f64,
    /// Half-width of the horizontal fan (rad).
    half: f64,
    /// Vertical pattern gain towards the (full-height) walls.
    v_wall: f64,
}

/// A velocity seen in the mirror of a wall.
fn mirror_vec(w: &Segment, v: Vec2) -> Vec2 {
    let n = w.normal();
    v.sub(n.scale(2.0 * v.dot(n)))
}
