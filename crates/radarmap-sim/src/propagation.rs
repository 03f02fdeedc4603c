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

use crate::antenna::Antenna;
use crate::geometry::{ray_segment, wrap_angle, Segment, Vec2};
use crate::scene::{Scene, TargetKind};

/// World pose of the radar itself (not the robot).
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
}

/// Carrier wavelength at 24 GHz (m): rough-surface facet heights are random on this scale.
const WAVELENGTH_M: f64 = 0.0125;

/// splitmix64 of a few integers, as a uniform number in [0, 1).
fn hash01(seed: u64, a: i64, b: i64, c: u64) -> f64 {
    let mut z = seed
        ^ (a as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (b as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ c.wrapping_mul(0x1656_67B1_9E37_79F9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Whether any point of `seg` lies within ±`half_rad` of bearing `yaw_rad` as
/// seen from `s` (conservative: true when unsure, e.g. `s` on the segment).
fn segment_reaches_fan(seg: &Segment, s: Vec2, yaw_rad: f64, half_rad: f64) -> bool {
    let (a, b) = (seg.a.sub(s), seg.b.sub(s));
    if a.norm() < 1e-9 || b.norm() < 1e-9 {
        return true;
    }
    let alpha = wrap_angle(a.angle() - yaw_rad);
    let beta = wrap_angle(b.angle() - yaw_rad);
    if alpha.abs() <= half_rad || beta.abs() <= half_rad {
        return true;
    }
    // Both ends outside the fan: the segment reaches it only if it spans the
    // whole fan, i.e. the boresight (0) lies inside its angular span, which is
    // the short way from alpha to beta (a segment not through `s` spans < π).
    let span = wrap_angle(beta - alpha);
    if (std::f64::consts::PI - span.abs()) < 1e-9 {
        return true; // `s` on the segment's line between its ends
    }
    let to_zero = wrap_angle(-alpha);
    to_zero * span >= 0.0 && to_zero.abs() <= span.abs()
}

fn dbsm_to_m2(dbsm: f64) -> f64 {
    10f64.powf(dbsm / 10.0)
}

impl Propagator {
    pub fn new(scene: &Scene) -> Self {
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
        }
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
        let mut t = 1.0;
        for (i, s) in segs.iter().enumerate() {
            if i == skip[0] || i == skip[1] {
                continue;
            }
            if let Some(h) = ray_segment(a, u, s, 1e-6) {
                if h < len - 1e-6 {
                    t *= self.mats[s.material].trans;
                    if t == 0.0 {
                        return 0.0;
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
        let s = Vec2::new(pose.x_m, pose.y_m);
        let segs = &scene.segments;
        let half = self.antenna.fan_half_rad;
        let v_wall = self.antenna.vertical(-pose.tilt_rad);
        let none = [usize::MAX, usize::MAX];

        // --- walls: specular point per segment.
        if v_wall > 0.0 {
            for (si, seg) in segs.iter().enumerate() {
                let mp = &self.mats[seg.material];
                if mp.echo <= 0.0 {
                    continue;
                }
                let Some(f) = seg.foot(s) else { continue };
                let d = f.sub(s);
                let r = d.norm();
                if r < 1e-3 || r > self.max_range_m {
                    continue;
                }
                let beta = wrap_angle(d.angle() - pose.yaw_rad);
                if beta.abs() > half {
                    continue;
                }
                let tr = self.transmission(segs, s, f, [si, usize::MAX]);
                if tr == 0.0 {
                    continue;
                }
                let g = self.antenna.horizontal(beta) * (-mp.spec_k * beta * beta).exp() * v_wall;
                let amp = self.wall_amp(seg.material, r) * g.sqrt() * tr * tr;
                out.push(Return {
                    range_m: r,
                    amplitude: amp,
                    range_rate_mps: -vel.dot(d.scale(1.0 / r)),
                    kind: ReturnKind::Direct,
                    source: ReturnSource::WallSpecular(seg.wall),
                });
            }
        }

        // --- walls: diffuse part, sampled by rays; rays pass transmissive walls.
        if v_wall > 0.0 {
            for ri in 0..self.rays.len() {
                let (beta, w) = self.rays[ri];
                let dir = Vec2::from_angle(pose.yaw_rad + beta);
                self.hits.clear();
                for (si, seg) in segs.iter().enumerate() {
                    if let Some(t) = ray_segment(s, dir, seg, 1e-6) {
                        if t < self.max_range_m {
                            self.hits.push((t, si));
                        }
                    }
                }
                self.hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
                let mut tr = 1.0;
                for k in 0..self.hits.len() {
                    let (t, si) = self.hits[k];
                    let m = segs[si].material;
                    let mp = &self.mats[m];
                    if mp.diffuse > 0.0 && mp.echo > 0.0 {
                        let amp = self.wall_amp(m, t) * (mp.diffuse * w * v_wall).sqrt() * tr * tr;
                        out.push(Return {
                            range_m: t,
                            amplitude: amp,
                            range_rate_mps: -vel.dot(dir),
                            kind: ReturnKind::Direct,
                            source: ReturnSource::WallDiffuse(segs[si].wall),
                        });
                    }
                    tr *= mp.trans;
                    if tr == 0.0 {
                        break;
                    }
                }
            }
        }

        // --- walls seen in a mirror (one specular bounce off another wall).
        if self.multipath_walls && v_wall > 0.0 {
            // The bounce point lies on the mirror and must be inside the fan, so
            // only mirrors that reach into the fan can act (O(fan × all) pairs
            // instead of O(all²): a CARMEN building has ~1000 segments).
            let mut mirrors = std::mem::take(&mut self.fan_segments);
            mirrors.clear();
            mirrors.extend((0..segs.len()).filter(|&i| {
                self.mats[segs[i].material].mirror >= self.min_mirror
                    && segment_reaches_fan(&segs[i], s, pose.yaw_rad, half)
            }));
            for &i1 in &mirrors {
                let w1 = &segs[i1];
                let g1 = self.mats[w1.material].mirror;
                let s_img = w1.mirror(s);
                for (i2, w2) in segs.iter().enumerate() {
                    if i1 == i2 || self.mats[w2.material].echo <= 0.0 {
                        continue;
                    }
                    let Some(f) = w2.foot(s_img) else { continue };
                    let d = f.sub(s_img);
                    let r = d.norm();
                    if r < 1e-3 || r > self.max_range_m {
                        continue;
                    }
                    let u = d.scale(1.0 / r);
                    let Some(tq) = ray_segment(s_img, u, w1, 1e-9) else {
                        continue;
                    };
                    if tq >= r {
                        continue;
                    }
                    let q = s_img.add(u.scale(tq));
                    let beta = wrap_angle(q.sub(s).angle() - pose.yaw_rad);
                    if beta.abs() > half {
                        continue;
                    }
                    let mp2 = &self.mats[w2.material];
                    let g = self.antenna.horizontal(beta) * (-mp2.spec_k * beta * beta).exp() * v_wall;
                    let amp0 = self.wall_amp(w2.material, r) * g.sqrt() * g1 * g1;
                    if amp0 < 1e-9 {
                        continue;
                    }
                    let tr = self.transmission(segs, s, q, [i1, i2]) * self.transmission(segs, q, f, [i1, i2]);
                    if tr == 0.0 {
                        continue;
                    }
                    let v_img = mirror_vec(w1, vel);
                    out.push(Return {
                        range_m: r,
                        amplitude: amp0 * tr * tr,
                        range_rate_mps: -v_img.dot(u),
                        kind: ReturnKind::Multipath,
                        source: ReturnSource::WallSpecular(w2.wall),
                    });
                }
            }
            self.fan_segments = mirrors;
        }

        // --- ceiling / floor seen directly (only when tilted towards them).
        for (plane, src, up) in
            [(&scene.ceiling, ReturnSource::Ceiling, true), (&scene.floor, ReturnSource::Floor, false)]
        {
            let Some(pl) = plane else { continue };
            let h = pl.height_m - pose.z_m;
            if (up && h <= 0.0) || (!up && h >= 0.0) {
                continue;
            }
            let elev_off = if up {
                std::f64::consts::FRAC_PI_2 - pose.tilt_rad
            } else {
                -std::f64::consts::FRAC_PI_2 - pose.tilt_rad
            };
            let g = self.antenna.vertical(elev_off);
            if g <= 0.0 {
                continue;
            }
            let mp = &self.mats[pl.material];
            let g = g * (-mp.spec_k * elev_off * elev_off).exp();
            out.push(Return {
                range_m: h.abs(),
                amplitude: self.wall_amp(pl.material, h.abs()) * g.sqrt(),
                range_rate_mps: 0.0,
                kind: ReturnKind::Direct,
                source: src,
            });
        }

        // --- rough floor / ceiling: distributed clutter (scene `clutter_db`), sampled
        // per ray of the fan × ground-range patch, seen through the vertical pattern
        // (the strong sidelobes light the floor at 1.3 m below from ≈ 2.5 m on), and
        // passed/blocked by the walls along the ray (walls are full height).
        // Constant-γ model: σ⁰(ψ) = γ·sin ψ at grazing angle ψ. Facet heights are
        // random on the wavelength scale but fixed to the floor: a deterministic
        // sub-wavelength range offset per world patch (same pose → same echo, 6.3.1).
        for (plane, src) in [(&scene.ceiling, ReturnSource::Ceiling), (&scene.floor, ReturnSource::Floor)] {
            let Some(pl) = plane else { continue };
            if pl.clutter_sigma0 <= 0.0 {
                continue;
            }
            let h = pl.height_m - pose.z_m;
            if h.abs() < 1e-3 {
                continue;
            }
            let n = self.rays.len();
            let dbeta = if n > 1 { 2.0 * half / (n - 1) as f64 } else { 2.0 * half };
            let dx = self.clutter_dx_m;
            for ri in 0..n {
                let (beta, _) = self.rays[ri];
                let g_h = self.antenna.horizontal(beta);
                let dir = Vec2::from_angle(pose.yaw_rad + beta);
                self.hits.clear();
                for (si, seg) in segs.iter().enumerate() {
                    if let Some(t) = ray_segment(s, dir, seg, 1e-6) {
                        self.hits.push((t, si));
                    }
                }
                self.hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
                let (mut tr, mut k) = (1.0, 0usize);
                let mut i = 0i64;
                loop {
                    let x = (i as f64 + 0.5) * dx;
                    i += 1;
                    if x > self.clutter_max_m {
                        break;
                    }
                    while k < self.hits.len() && self.hits[k].0 < x {
                        tr *= self.mats[segs[self.hits[k].1].material].trans;
                        k += 1;
                    }
                    if tr == 0.0 {
                        break;
                    }
                    let rs = x.hypot(h);
                    let elev = h.atan2(x);
                    let g_v = self.antenna.vertical(elev - pose.tilt_rad);
                    if g_v < 1e-6 {
                        continue;
                    }
                    let sigma = pl.clutter_sigma0 * (h.abs() / rs) * x * dbeta * dx;
                    let amp = self.point_amp(sigma, rs, rs) * (g_h * g_v).sqrt() * tr * tr;
                    let p = s.add(dir.scale(x));
                    let (qx, qy) = ((p.x / dx).floor() as i64, (p.y / dx).floor() as i64);
                    let jitter = hash01(self.seed, qx, qy, ri as u64 ^ ((src == ReturnSource::Ceiling) as u64) << 32)
                        * 0.5
                        * WAVELENGTH_M;
                    out.push(Return {
                        range_m: rs + jitter,
                        amplitude: amp,
                        range_rate_mps: -vel.dot(dir) * x / rs,
                        kind: ReturnKind::Direct,
                        source: src,
                    });
                }
            }
        }

        // --- point targets: direct, via wall mirrors, via ceiling/floor images.
        for (ti, tg) in scene.targets.iter().enumerate() {
            let p = tg.position_at(t_s);
            let z_t = tg.z_m.unwrap_or(pose.z_m);
            let dz = z_t - pose.z_m;
            let rel = p.sub(s);
            let rh = rel.norm();
            if rh < 1e-6 {
                continue;
            }
            let sigma = dbsm_to_m2(tg.rcs_dbsm);
            let uh = rel.scale(1.0 / rh);
            let r = rh.hypot(dz);
            let vrel = tg.velocity.sub(vel);
            let rr = vrel.dot(uh) * rh / r;
            let beta = wrap_angle(rel.angle() - pose.yaw_rad);
            let in_fan = beta.abs() <= half && r <= self.max_range_m;
            let tr_direct = if in_fan || self.multipath_planes { self.transmission(segs, s, p, none) } else { 0.0 };
            let g_h = self.antenna.horizontal(beta);
            let g_direct = g_h * self.antenna.vertical(dz.atan2(rh) - pose.tilt_rad);
            if in_fan && tr_direct > 0.0 && g_direct > 0.0 {
                out.push(Return {
                    range_m: r,
                    amplitude: self.point_amp(sigma, r, r) * g_direct.sqrt() * tr_direct * tr_direct,
                    range_rate_mps: rr,
                    kind: ReturnKind::Direct,
                    source: ReturnSource::Target(ti),
                });
            }
            let bistatic = tg.kind == TargetKind::Point;

            if self.multipath_walls {
                for (wi, w) in segs.iter().enumerate() {
                    let gm = self.mats[w.material].mirror;
                    if gm < self.min_mirror {
                        continue;
                    }
                    let s_img = w.mirror(s);
                    let d = p.sub(s_img);
                    let lh = d.norm();
                    if lh < 1e-6 || lh > self.max_range_m {
                        continue;
                    }
                    let u = d.scale(1.0 / lh);
                    let Some(tq) = ray_segment(s_img, u, w, 1e-9) else {
                        continue;
                    };
                    if tq >= lh {
                        continue;
                    }
                    let q = s_img.add(u.scale(tq));
                    let bq = wrap_angle(q.sub(s).angle() - pose.yaw_rad);
                    if bq.abs() > half {
                        continue;
                    }
                    let l = lh.hypot(dz);
                    let gq = self.antenna.horizontal(bq) * self.antenna.vertical(dz.atan2(lh) - pose.tilt_rad);
                    if gq <= 0.0 {
                        continue;
                    }
                    let tr = self.transmission(segs, s, q, [wi, usize::MAX])
                        * self.transmission(segs, q, p, [wi, usize::MAX]);
                    if tr == 0.0 {
                        continue;
                    }
                    let v_img = mirror_vec(w, vel);
                    let rr_img = tg.velocity.sub(v_img).dot(u) * lh / l;
                    // sensor → wall → target → wall → sensor (a retro-reflector sends it back this way).
                    out.push(Return {
                        range_m: l,
                        amplitude: self.point_amp(sigma, l, l) * gq.sqrt() * gm * gm * tr * tr,
                        range_rate_mps: rr_img,
                        kind: ReturnKind::Multipath,
                        source: ReturnSource::Target(ti),
                    });
                    // sensor → target → wall → sensor and back the other way: equal lengths, add coherently.
                    if bistatic && in_fan && tr_direct > 0.0 {
                        out.push(Return {
                            range_m: 0.5 * (r + l),
                            amplitude: 2.0
                                * self.point_amp(sigma, r, l)
                                * (g_direct * gq).sqrt().sqrt()
                                * gm
                                * tr
                                * tr_direct,
                            range_rate_mps: 0.5 * (rr + rr_img),
                            kind: ReturnKind::Multipath,
                            source: ReturnSource::Target(ti),
                        });
                    }
                }
            }

            if self.multipath_planes && beta.abs() <= half && tr_direct > 0.0 {
                for plane in [&scene.ceiling, &scene.floor] {
                    let Some(pl) = plane else { continue };
                    let gm = self.mats[pl.material].mirror;
                    if gm < self.min_mirror {
                        continue;
                    }
                    let z_img = 2.0 * pl.height_m - pose.z_m;
                    // Both sensor and target must be on the same side of the plane.
                    if (pose.z_m - pl.height_m) * (z_t - pl.height_m) <= 0.0 {
                        continue;
                    }
                    let dz_img = z_t - z_img;
                    let l = rh.hypot(dz_img);
                    // The real ray leaves the sensor mirrored in z.
                    let elev = (-dz_img).atan2(rh);
                    let gq = g_h * self.antenna.vertical(elev - pose.tilt_rad);
                    if gq <= 0.0 {
                        continue;
                    }
                    let rr_img = vrel.dot(uh) * rh / l;
                    out.push(Return {
                        range_m: l,
                        amplitude: self.point_amp(sigma, l, l) * gq.sqrt() * gm * gm * tr_direct * tr_direct,
                        range_rate_mps: rr_img,
                        kind: ReturnKind::Multipath,
                        source: ReturnSource::Target(ti),
                    });
                    if bistatic && g_direct > 0.0 {
                        out.push(Return {
                            range_m: 0.5 * (r + l),
                            amplitude: 2.0
                                * self.point_amp(sigma, r, l)
                                * (g_direct * gq).sqrt().sqrt()
                                * gm
                                * tr_direct
                                * tr_direct,
                            range_rate_mps: 0.5 * (rr + rr_img),
                            kind: ReturnKind::Multipath,
                            source: ReturnSource::Target(ti),
                        });
                    }
                }
            }
        }

        // Second-order sensor ↔ target bounce of the direct specular wall and target echoes.
        if self.self_refl > 0.0 {
            let n = out.len();
            for i in 0..n {
                let r = out[i];
                if r.kind != ReturnKind::Direct {
                    continue;
                }
                let ratio = match r.source {
                    ReturnSource::WallSpecular(w) => {
                        self.mats[scene.walls[w].material].mirror * 0.5f64.powf(self.wall_exp)
                    }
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

        // Drop negligible echoes: they cost synthesis time and change nothing.
        let max_amp = out.iter().map(|r| r.amplitude).fold(0.0, f64::max);
        let floor = max_amp * self.min_rel_amp;
        out.retain(|r| r.amplitude > floor && r.amplitude.is_finite());
    }
}

/// A velocity seen in the mirror of a wall.
fn mirror_vec(w: &Segment, v: Vec2) -> Vec2 {
    let n = w.normal();
    v.sub(n.scale(2.0 * v.dot(n)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// No false negatives: a segment with any sampled point inside the fan is
    /// always a candidate mirror (skipping it would change the returns).
    #[test]
    fn segment_reaches_fan_never_misses_a_segment_inside_the_fan() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let half = 37.5f64.to_radians();
        let (mut inside, mut outside) = (0, 0);
        for _ in 0..20_000 {
            let p =
                |rng: &mut rand_chacha::ChaCha8Rng| Vec2::new(rng.gen_range(-10.0..10.0), rng.gen_range(-10.0..10.0));
            let seg = Segment { a: p(&mut rng), b: p(&mut rng), material: 0, wall: 0 };
            let s = p(&mut rng);
            let yaw = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let hit = (0..=400).any(|k| {
                let q = seg.a.add(seg.dir().scale(k as f64 / 400.0));
                wrap_angle(q.sub(s).angle() - yaw).abs() <= half
            });
            let got = segment_reaches_fan(&seg, s, yaw, half);
            if hit {
                assert!(got, "missed {seg:?} from {s:?} at yaw {yaw}");
                inside += 1;
            } else if !got {
                outside += 1;
            }
        }
        // Both cases occur, so the filter does skip segments.
        assert!(inside > 1000 && outside > 1000, "{inside} {outside}");
    }
}
