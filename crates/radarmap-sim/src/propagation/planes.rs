//! Ceiling and floor: the direct (perpendicular) echo when the sensor is
//! tilted towards a plane, and the distributed clutter of a rough plane.

use super::{Propagator, Return, ReturnKind, ReturnSource, Shot};
use crate::geometry::Vec2;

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

/// A plane with clutter, as its rays see it.
struct RoughPlane {
    /// Backscatter coefficient σ⁰ (m²/m², linear).
    sigma0: f64,
    /// Height above the sensor (m), negative below.
    h: f64,
    /// Angular width of one ray (rad).
    dbeta: f64,
    src: ReturnSource,
}

impl Propagator {
    /// Ceiling / floor seen directly (only when tilted towards them).
    pub(super) fn plane_direct(&self, shot: &Shot, out: &mut Vec<Return>) {
        let (scene, pose) = (shot.scene, shot.pose);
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
    }

    /// Rough floor / ceiling: distributed clutter (scene `clutter_db`), sampled
    /// per ray of the fan × ground-range patch, seen through the vertical pattern
    /// (the strong sidelobes light the floor at 1.3 m below from ≈ 2.5 m on), and
    /// passed/blocked by the walls along the ray (walls are full height).
    /// Constant-γ model: σ⁰(ψ) = γ·sin ψ at grazing angle ψ. Facet heights are
    /// random on the wavelength scale but fixed to the floor: a deterministic
    /// sub-wavelength range offset per world patch (same pose → same echo, 6.3.1).
    pub(super) fn plane_clutter(&mut self, shot: &Shot, out: &mut Vec<Return>) {
        let scene = shot.scene;
        for (plane, src) in [(&scene.ceiling, ReturnSource::Ceiling), (&scene.floor, ReturnSource::Floor)] {
            let Some(pl) = plane else { continue };
            if pl.clutter_sigma0 <= 0.0 {
                continue;
            }
            let h = pl.height_m - shot.pose.z_m;
            if h.abs() < 1e-3 {
                continue;
            }
            let n = self.rays.len();
            let dbeta = if n > 1 { 2.0 * shot.half / (n - 1) as f64 } else { 2.0 * shot.half };
            let rough = RoughPlane { sigma0: pl.clutter_sigma0, h, dbeta, src };
            for ri in 0..n {
                self.clutter_ray(shot, &rough, ri, out);
            }
        }
    }

    /// The clutter patches along ray `ri` of the fan.
    fn clutter_ray(&mut self, shot: &Shot, plane: &RoughPlane, ri: usize, out: &mut Vec<Return>) {
        let (s, segs, pose) = (shot.s, &shot.scene.segments, shot.pose);
        let (h, src) = (plane.h, plane.src);
        let dx = self.clutter_dx_m;
        let (beta, _) = self.rays[ri];
        let g_h = self.antenna.horizontal(beta);
        let dir = Vec2::from_angle(pose.yaw_rad + beta);
        self.collect_hits(segs, s, dir, None);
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
            let sigma = plane.sigma0 * (h.abs() / rs) * x * plane.dbeta * dx;
            let amp = self.point_amp(sigma, rs, rs) * (g_h * g_v).sqrt() * tr * tr;
            let p = s.add(dir.scale(x));
            let (qx, qy) = ((p.x / dx).floor() as i64, (p.y / dx).floor() as i64);
            let jitter = hash01(self.seed, qx, qy, ri as u64 ^ ((src == ReturnSource::Ceiling) as u64) << 32)
                * 0.5
                * WAVELENGTH_M;
            out.push(Return {
                range_m: rs + jitter,
                amplitude: amp,
                range_rate_mps: -shot.vel.dot(dir) * x / rs,
                kind: ReturnKind::Direct,
                source: src,
            });
        }
    }
}
