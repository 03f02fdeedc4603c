//! Point targets: the direct echo, echoes via a wall mirror and via the
//! ceiling/floor image, each with its bistatic (mixed) path for point scatterers.

use super::{dbsm_to_m2, mirror_vec, Propagator, Return, ReturnKind, ReturnSource, Shot};
use crate::geometry::{wrap_angle, Vec2};
use crate::scene::{Target, TargetKind};

/// One target as the sensor sees it on the direct path.
struct Sight {
    ti: usize,
    /// Position now and height (m).
    p: Vec2,
    z_t: f64,
    /// Height above the sensor (m).
    dz: f64,
    /// Horizontal and slant range (m).
    rh: f64,
    r: f64,
    sigma_m2: f64,
    /// Horizontal unit vector towards the target.
    uh: Vec2,
    velocity: Vec2,
    /// Target velocity relative to the sensor (m/s).
    vrel: Vec2,
    range_rate_mps: f64,
    /// Bearing off boresight (rad).
    beta: f64,
    in_fan: bool,
    /// One-way transmission of the direct path (0 when not needed: neither in the fan nor plane multipath).
    tr_direct: f64,
    /// Horizontal and two-way pattern gains of the direct path.
    g_h: f64,
    g_direct: f64,
    /// Point scatterers also send the mixed sensor → target → mirror → sensor path.
    bistatic: bool,
}

impl Propagator {
    /// Every target: direct, via wall mirrors, via ceiling/floor images.
    pub(super) fn targets(&self, shot: &Shot, out: &mut Vec<Return>) {
        for (ti, tg) in shot.scene.targets.iter().enumerate() {
            let Some(sight) = self.sight(shot, ti, tg) else { continue };
            self.target_direct(&sight, out);
            if self.multipath_walls {
                self.target_via_walls(shot, &sight, out);
            }
            if self.multipath_planes && sight.beta.abs() <= shot.half && sight.tr_direct > 0.0 {
                self.target_via_planes(shot, &sight, out);
            }
        }
    }

    /// The direct geometry of target `ti`; None when the sensor is on it.
    fn sight(&self, shot: &Shot, ti: usize, tg: &Target) -> Option<Sight> {
        let (s, pose) = (shot.s, shot.pose);
        let p = tg.position_at(shot.t_s);
        let z_t = tg.z_m.unwrap_or(pose.z_m);
        let dz = z_t - pose.z_m;
        let rel = p.sub(s);
        let rh = rel.norm();
        if rh < 1e-6 {
            return None;
        }
        let sigma_m2 = dbsm_to_m2(tg.rcs_dbsm);
        let uh = rel.scale(1.0 / rh);
        let r = rh.hypot(dz);
        let vrel = tg.velocity.sub(shot.vel);
        let range_rate_mps = vrel.dot(uh) * rh / r;
        let beta = wrap_angle(rel.angle() - pose.yaw_rad);
        let in_fan = beta.abs() <= shot.half && r <= self.max_range_m;
        let none = [usize::MAX, usize::MAX];
        let tr_direct =
            if in_fan || self.multipath_planes { self.transmission(&shot.scene.segments, s, p, none) } else { 0.0 };
        let g_h = self.antenna.horizontal(beta);
        let g_direct = g_h * self.antenna.vertical(dz.atan2(rh) - pose.tilt_rad);
        Some(Sight {
            ti,
            p,
            z_t,
            dz,
            rh,
            r,
            sigma_m2,
            uh,
            velocity: tg.velocity,
            vrel,
            range_rate_mps,
            beta,
            in_fan,
            tr_direct,
            g_h,
            g_direct,
            bistatic: tg.kind == TargetKind::Point,
        })
    }

    fn target_direct(&self, t: &Sight, out: &mut Vec<Return>) {
        if t.in_fan && t.tr_direct > 0.0 && t.g_direct > 0.0 {
            out.push(Return {
                range_m: t.r,
                amplitude: self.point_amp(t.sigma_m2, t.r, t.r) * t.g_direct.sqrt() * t.tr_direct * t.tr_direct,
                range_rate_mps: t.range_rate_mps,
                kind: ReturnKind::Direct,
                source: ReturnSource::Target(t.ti),
            });
        }
    }

    /// The target seen in the mirror of each wall.
    fn target_via_walls(&self, shot: &Shot, t: &Sight, out: &mut Vec<Return>) {
        let (s, segs, pose) = (shot.s, &shot.scene.segments, shot.pose);
        for (wi, w) in segs.iter().enumerate() {
            let gm = self.mats[w.material].mirror;
            if gm < self.min_mirror {
                continue;
            }
            let s_img = w.mirror(s);
            let d = t.p.sub(s_img);
            let lh = d.norm();
            if lh < 1e-6 || lh > self.max_range_m {
                continue;
            }
            let u = d.scale(1.0 / lh);
            let Some((q, bq)) = self.mirror_bounce(shot, w, s_img, u, lh) else {
                continue;
            };
            let l = lh.hypot(t.dz);
            let gq = self.antenna.horizontal(bq) * self.antenna.vertical(t.dz.atan2(lh) - pose.tilt_rad);
            if gq <= 0.0 {
                continue;
            }
            let tr =
                self.transmission(segs, s, q, [wi, usize::MAX]) * self.transmission(segs, q, t.p, [wi, usize::MAX]);
            if tr == 0.0 {
                continue;
            }
            let v_img = mirror_vec(w, shot.vel);
            let rr_img = t.velocity.sub(v_img).dot(u) * lh / l;
            // sensor → wall → target → wall → sensor (a retro-reflector sends it back this way).
            out.push(Return {
                range_m: l,
                amplitude: self.point_amp(t.sigma_m2, l, l) * gq.sqrt() * gm * gm * tr * tr,
                range_rate_mps: rr_img,
                kind: ReturnKind::Multipath,
                source: ReturnSource::Target(t.ti),
            });
            // sensor → target → wall → sensor and back the other way: equal lengths, add coherently.
            if t.bistatic && t.in_fan && t.tr_direct > 0.0 {
                out.push(self.mixed_path(t, l, gq, gm, tr, rr_img));
            }
        }
    }

    /// The target seen in the mirror image of the ceiling and the floor.
    fn target_via_planes(&self, shot: &Shot, t: &Sight, out: &mut Vec<Return>) {
        let (scene, pose) = (shot.scene, shot.pose);
        for plane in [&scene.ceiling, &scene.floor] {
            let Some(pl) = plane else { continue };
            let gm = self.mats[pl.material].mirror;
            if gm < self.min_mirror {
                continue;
            }
            let z_img = 2.0 * pl.height_m - pose.z_m;
            // Both sensor and target must be on the same side of the plane.
            if (pose.z_m - pl.height_m) * (t.z_t - pl.height_m) <= 0.0 {
                continue;
            }
            let dz_img = t.z_t - z_img;
            let l = t.rh.hypot(dz_img);
            // The real ray leaves the sensor mirrored in z.
            let elev = (-dz_img).atan2(t.rh);
            let gq = t.g_h * self.antenna.vertical(elev - pose.tilt_rad);
            if gq <= 0.0 {
                continue;
            }
            let rr_img = t.vrel.dot(t.uh) * t.rh / l;
            out.push(Return {
                range_m: l,
                amplitude: self.point_amp(t.sigma_m2, l, l) * gq.sqrt() * gm * gm * t.tr_direct * t.tr_direct,
                range_rate_mps: rr_img,
                kind: ReturnKind::Multipath,
                source: ReturnSource::Target(t.ti),
            });
            if t.bistatic && t.g_direct > 0.0 {
                out.push(self.mixed_path(t, l, gq, gm, t.tr_direct, rr_img));
            }
        }
    }

    /// The two mixed paths sensor → target → mirror → sensor and back, of
    /// equal length `l` via the mirror, which add coherently.
    fn mixed_path(&self, t: &Sight, l: f64, gq: f64, gm: f64, tr_mirror: f64, rr_img: f64) -> Return {
        Return {
            range_m: 0.5 * (t.r + l),
            amplitude: 2.0
                * self.point_amp(t.sigma_m2, t.r, l)
                * (t.g_direct * gq).sqrt().sqrt()
                * gm
                * tr_mirror
                * t.tr_direct,
            range_rate_mps: 0.5 * (t.range_rate_mps + rr_img),
            kind: ReturnKind::Multipath,
            source: ReturnSource::Target(t.ti),
        }
    }
}
