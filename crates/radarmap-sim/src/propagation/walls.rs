//! Wall echoes: the specular point, the diffuse part sampled by rays, and walls
//! seen in the mirror of another wall.

use super::{mirror_vec, Propagator, Return, ReturnKind, ReturnSource, Shot};
use crate::geometry::{wrap_angle, Segment, Vec2};

impl Propagator {
    /// The specular point of each wall: the foot of the perpendicular, if on the wall and in the fan.
    pub(super) fn wall_specular(&self, shot: &Shot, out: &mut Vec<Return>) {
        let (s, segs) = (shot.s, &shot.scene.segments);
        // A specular point in the fan within range lies on a wall of `fan_walls`.
        for &si in &self.fan_walls {
            let (si, seg) = (si as usize, &segs[si as usize]);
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
            let beta = wrap_angle(d.angle() - shot.pose.yaw_rad);
            if beta.abs() > shot.half {
                continue;
            }
            let tr = self.transmission(segs, s, f, [si, usize::MAX]);
            if tr == 0.0 {
                continue;
            }
            let g = self.antenna.horizontal(beta) * (-mp.spec_k * beta * beta).exp() * shot.v_wall;
            let amp = self.wall_amp(seg.material, r) * g.sqrt() * tr * tr;
            out.push(Return {
                range_m: r,
                amplitude: amp,
                range_rate_mps: -shot.vel.dot(d.scale(1.0 / r)),
                kind: ReturnKind::Direct,
                source: ReturnSource::WallSpecular(seg.wall),
            });
        }
    }

    /// The diffuse part, sampled by rays; rays pass transmissive walls.
    pub(super) fn wall_diffuse(&mut self, shot: &Shot, out: &mut Vec<Return>) {
        let segs = &shot.scene.segments;
        for ri in 0..self.rays.len() {
            let (beta, w) = self.rays[ri];
            let dir = Vec2::from_angle(shot.pose.yaw_rad + beta);
            self.collect_hits(segs, shot.s, dir, Some(self.max_range_m));
            let mut tr = 1.0;
            for k in 0..self.hits.len() {
                let (t, si) = self.hits[k];
                let m = segs[si].material;
                let mp = &self.mats[m];
                if mp.diffuse > 0.0 && mp.echo > 0.0 {
                    let amp = self.wall_amp(m, t) * (mp.diffuse * w * shot.v_wall).sqrt() * tr * tr;
                    out.push(Return {
                        range_m: t,
                        amplitude: amp,
                        range_rate_mps: -shot.vel.dot(dir),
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

    /// Walls seen in a mirror: one specular bounce off another wall.
    pub(super) fn wall_mirror(&mut self, shot: &Shot, out: &mut Vec<Return>) {
        let (s, segs) = (shot.s, &shot.scene.segments);
        // The bounce point lies on the mirror, inside the fan and within range
        // (as far from the sensor as from its image), so only mirrors that
        // reach into the fan within range can act (`fan_walls`).
        let mut mirrors = std::mem::take(&mut self.fan_segments);
        mirrors.clear();
        mirrors.extend(self.fan_walls.iter().map(|&i| i as usize).filter(|&i| {
            self.mats[segs[i].material].mirror >= self.min_mirror
                && segment_reaches_fan(&segs[i], s, shot.pose.yaw_rad, shot.half)
        }));
        let mut cands = std::mem::take(&mut self.pair_walls);
        for &i1 in &mirrors {
            let w1 = &segs[i1];
            let g1 = self.mats[w1.material].mirror;
            let s_img = w1.mirror(s);
            // Only walls seen through the mirror's window can be its pair.
            self.index.mirror_pairs(w1, s_img, self.max_range_m, &mut cands);
            for &i2 in &cands {
                let (i2, w2) = (i2 as usize, &segs[i2 as usize]);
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
                let Some((q, beta)) = self.mirror_bounce(shot, w1, s_img, u, r) else {
                    continue;
                };
                let mp2 = &self.mats[w2.material];
                let g = self.antenna.horizontal(beta) * (-mp2.spec_k * beta * beta).exp() * shot.v_wall;
                let amp0 = self.wall_amp(w2.material, r) * g.sqrt() * g1 * g1;
                if amp0 < 1e-9 {
                    continue;
                }
                let tr = self.transmission(segs, s, q, [i1, i2]) * self.transmission(segs, q, f, [i1, i2]);
                if tr == 0.0 {
                    continue;
                }
                let v_img = mirror_vec(w1, shot.vel);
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
        self.pair_walls = cands;
    }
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
