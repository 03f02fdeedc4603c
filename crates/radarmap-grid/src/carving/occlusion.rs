//! Occlusion of later echoes: where rays across the beam first meet a mapped
//! reflector, and how much weight an echo behind it keeps (mirror paths are
//! explained away).

// Index loops are deliberate: a ray's index k picks its angle and its entry
// in several parallel arrays; negated comparisons are deliberate so that NaN
// fails the check.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use super::{floor_i32, CarvingMapper, Echo, Look};
use crate::tiles::{cell_in_tile, TILE_SHIFT};

/// A mirror image this close to the sensor is the robot's own double bounce.
const ROBOT_RADIUS_M: f64 = 0.5;

/// A mapped reflector whose orientation (its best bin's centre) lies within
/// 1.5 bins (±34°) of a ray's line of sight faces it: the ray's bin and its two
/// neighbours, the orientations `interpret_evidence` weighs a view against.
const FACING_RAD: f64 = 1.5 * std::f64::consts::PI / super::ORIENTATION_BINS as f64;

/// Free evidence (views) at an echo's mirror image that rules a mirror path out.
const MIRROR_FREE_VIEWS: f32 = 1.0;

/// Rays across the beam for the occlusion test of later echoes.
const OCCLUSION_RAYS: usize = 9;

/// Range of the first mapped reflector along each of OCCLUSION_RAYS rays
/// spread evenly over the beam (∞ where the ray is clear).
#[derive(Clone, Copy)]
pub(super) struct Occlusion {
    range_m: [f32; OCCLUSION_RAYS],
    /// Weight of the current echo's cells behind the occluder, per ray.
    pub(super) weight: [f32; OCCLUSION_RAYS],
    /// Ray index per unit of sin(off-boresight angle).
    rays_per_sin: f32,
    /// Per ray: the current echo's mirror image in the occluder lies where the
    /// first pass saw free space, so no mirror path explains it.
    pub(super) mirror_free: [bool; OCCLUSION_RAYS],
}

/// The rays' directions and their occluders' normals (for the mirror test of
/// `behind_weights`; kept apart from `Occlusion`, which every band cell reads).
pub(super) struct RayGeometry {
    /// Each ray's unit direction.
    ray_xy: [(f64, f64); OCCLUSION_RAYS],
    /// The occluder's normal axis (its best orientation bin's centre, mod π) as a unit vector.
    normal_xy: [(f64, f64); OCCLUSION_RAYS],
}

impl Occlusion {
    /// The angles (rad from the boresight, counter-clockwise) of the rays
    /// whose cells from `lo_m` on can get weight — None when none can. A
    /// ray's cells are those whose nearest ray it is (see `factor`); the
    /// wedge is widened by one cell at `lo_m` so that no such cell is missed.
    pub(super) fn visible_wedge(&self, lo_m: f64, margin_m: f64, half_width_rad: f64) -> Option<(f64, f64)> {
        let visible = |k: usize| self.weight[k] > 0.0 || self.range_m[k] as f64 + margin_m >= lo_m;
        let k_min = (0..OCCLUSION_RAYS).find(|&k| visible(k))?;
        let k_max = (0..OCCLUSION_RAYS).rev().find(|&k| visible(k))?;
        let half = 0.5 * OCCLUSION_RAYS as f64;
        let rps = self.rays_per_sin as f64;
        let pad = margin_m / lo_m.max(margin_m);
        let angle = |k: f64| ((k - half) / rps).clamp(-1.0, 1.0).asin();
        let a0 = if k_min == 0 { -half_width_rad } else { (angle(k_min as f64) - pad).max(-half_width_rad) };
        let a1 = if k_max == OCCLUSION_RAYS - 1 {
            half_width_rad
        } else {
            (angle(k_max as f64 + 1.0) + pad).min(half_width_rad)
        };
        Some((a0, a1))
    }

    /// May a mirror path explain a cell at off-boresight sine `s` and distance
    /// `d`: behind its nearest ray's occluder, the mirror image not on free
    /// space? (Selects, not an indexed load, as in `factor`: the loop vectorizes.)
    #[inline(always)]
    pub(super) fn explains(&self, s: f32, d: f32, margin_m: f32) -> bool {
        let t = (-s * self.rays_per_sin + 0.5 * OCCLUSION_RAYS as f32).max(0.0);
        let (mut range_m, mut free) = (self.range_m[0], self.mirror_free[0]);
        for k in 1..OCCLUSION_RAYS {
            if t >= k as f32 {
                (range_m, free) = (self.range_m[k], self.mirror_free[k]);
            }
        }
        d > range_m + margin_m && !free
    }

    /// Weight factor of a cell at off-boresight sine `s` and distance `d`: its
    /// nearest ray's weight if it lies behind that ray's occluder, else 1.
    #[inline(always)]
    pub(super) fn factor(&self, s: f32, d: f32, margin_m: f32) -> f32 {
        // floor, clamped to the rays (max/min also map NaN to ray 0), in f32
        // ops; the ray's range and weight are picked by selects, not an
        // indexed load, so that the cell loop vectorizes.
        let t =
            (-s * self.rays_per_sin + 0.5 * OCCLUSION_RAYS as f32).floor().max(0.0).min((OCCLUSION_RAYS - 1) as f32);
        let (mut range_m, mut weight) = (self.range_m[0], self.weight[0]);
        for k in 1..OCCLUSION_RAYS {
            if t >= k as f32 {
                (range_m, weight) = (self.range_m[k], self.weight[k]);
            }
        }
        if d > range_m + margin_m {
            weight
        } else {
            1.0
        }
    }
}

impl CarvingMapper {
    /// Marches OCCLUSION_RAYS rays across the beam out to `r_to_m` and notes
    /// where each first meets a mapped reflector.
    pub(super) fn occlusion(&self, look: &Look, r_to_m: f64) -> (Occlusion, RayGeometry) {
        let seen_k = self.params.occluder_seen_sigma;
        let spread = super::RangeSpread::new(self.resolution_m, look.beamwidth_rad);
        // With `occluder_seen_sigma`: the range windows of the look's own echoes (an
        // off-centre ray meets a wall across the beam up to r / cos(h) away).
        let inv_cos = 1.0 / (0.5 * look.beamwidth_rad).cos();
        let seen: Vec<(f64, f64)> = if seen_k > 0.0 {
            look.echoes
                .iter()
                .map(|e| {
                    let slack = seen_k * spread.sigma(e) + self.resolution_m;
                    (e.range_m - slack, e.range_m * inv_cos + slack)
                })
                .collect()
        } else {
            Vec::new()
        };
        let h = 0.5 * look.beamwidth_rad;
        let res = self.resolution_m;
        let step = res;
        let (sx, sy) = look.sensor_xy_m;
        // While refining: the finished first pass's reflectors.
        let solid = self.solid_source();
        let mut range_m = [f32::INFINITY; OCCLUSION_RAYS];
        let mut normal_xy = [(1.0, 0.0); OCCLUSION_RAYS];
        let mut ray_xy = [(1.0, 0.0); OCCLUSION_RAYS];
        for k in 0..OCCLUSION_RAYS {
            let a = look.bearing_rad - h + 2.0 * h * k as f64 / (OCCLUSION_RAYS - 1) as f64;
            let (s, c) = a.sin_cos();
            ray_xy[k] = (c, s);
            let mut t = look.min_range_m;
            let mut last = None;
            while t < r_to_m {
                let (col, row) = (floor_i32((sx + t * c) / res), floor_i32((sy + t * s) / res));
                let tk = (col >> TILE_SHIFT, row >> TILE_SHIFT);
                let tile = match last {
                    Some((at, tile)) if at == tk => tile,
                    _ => solid.tile(tk.0, tk.1),
                };
                last = Some((tk, tile));
                let cell = cell_in_tile(col, row);
                let unseen = |n: f32| {
                    // A reflector facing the ray (its orientation within `FACING_RAD`
                    // of the line of sight) would have returned an echo at its range.
                    let d = (a - n as f64).rem_euclid(std::f64::consts::PI);
                    let facing = d.min(std::f64::consts::PI - d) <= FACING_RAD;
                    seen_k > 0.0 && facing && !seen.iter().any(|&(lo, hi)| t >= lo && t <= hi)
                };
                if let Some(n) = tile.and_then(|t| t.normal(cell)).filter(|&n| !unseen(n)) {
                    range_m[k] = t as f32;
                    let (ns, nc) = (n as f64).sin_cos();
                    normal_xy[k] = (nc, ns);
                    break;
                }
                t += step;
            }
        }
        let rays_per_sin = ((OCCLUSION_RAYS - 1) as f64 / (2.0 * h.sin())) as f32;
        (
            Occlusion { range_m, weight: [1.0; OCCLUSION_RAYS], rays_per_sin, mirror_free: [false; OCCLUSION_RAYS] },
            RayGeometry { ray_xy, normal_xy },
        )
    }

    /// Did the finished first pass see free space at (x, y) (at least one view's
    /// worth, over every orientation) and no reflector?
    fn free_at(&self, x: f64, y: f64) -> bool {
        let res = self.resolution_m;
        let (col, row) = (floor_i32(x / res), floor_i32(y / res));
        let (tiles, index) = self.reader();
        let Some(&i) = index.get(&crate::tiles::key(col >> TILE_SHIFT, row >> TILE_SHIFT)) else { return false };
        let (t, cell) = (&tiles[i as usize], cell_in_tile(col, row));
        let free: f32 = t.free.iter().map(|b| b[cell]).sum();
        free >= MIRROR_FREE_VIEWS && t.solid[cell] == 0
    }

    /// Is there a reflector cell within one cell of (x, y)?
    fn solid_near(&self, x: f64, y: f64) -> bool {
        let res = self.resolution_m;
        let (c0, r0) = (floor_i32(x / res), floor_i32(y / res));
        let solid = self.solid_source();
        (-1..=1).any(|dr| (-1..=1).any(|dc| solid.is_solid(c0 + dc, r0 + dr)))
    }

    /// Per-ray weight of an echo at `range_m` behind the mapped occluders: 0 where
    /// a mirror path explains it — its mirror image in the occluder's surface
    /// lies on a mapped reflector or at the sensor (the robot's own double
    /// bounce) — else `occluded_weight` (a return through the occluder), or 1
    /// when the echo is `transparent_ratio` times stronger than the look's own
    /// echo from the occluder. `weight`: the echo's reflector weight; a
    /// return through the occluder whose evidence would fall below
    /// `evidence_floor` gets 0.
    pub(super) fn behind_weights(
        &self,
        look: &Look,
        occ: &Occlusion,
        rays: &RayGeometry,
        echo: &Echo,
        weight: f64,
    ) -> ([f32; OCCLUSION_RAYS], [bool; OCCLUSION_RAYS]) {
        let range_m = echo.range_m;
        let (sx, sy) = look.sensor_xy_m;
        let through = self.params.occluded_weight;
        let through = if through * weight < self.params.evidence_floor { 0.0 } else { through as f32 };
        let mut w = [1.0f32; OCCLUSION_RAYS];
        let mut mirror_free = [false; OCCLUSION_RAYS];
        // (only what reads it asks: the sharing by mass, a mirror-free weight)
        let wanted = self.params.share_mass_power > 0.0 || self.params.mirror_free_weight > 0.0;
        for k in 0..OCCLUSION_RAYS {
            let rho = occ.range_m[k] as f64;
            if !(rho.is_finite() && range_m > rho) {
                continue;
            }
            let ((ux, uy), (nx, ny)) = (rays.ray_xy[k], rays.normal_xy[k]);
            // Mirror the echo's position in the occluder's surface line.
            let (gx, gy) = (sx + range_m * ux, sy + range_m * uy);
            let off = (gx - (sx + rho * ux)) * nx + (gy - (sy + rho * uy)) * ny;
            let (mx, my) = (gx - 2.0 * off * nx, gy - 2.0 * off * ny);
            let at_sensor = ((mx - sx).powi(2) + (my - sy).powi(2)).sqrt() < ROBOT_RADIUS_M;
            w[k] = if at_sensor || self.solid_near(mx, my) {
                0.0
            } else if self.params.transparent_ratio > 0.0
                && self.weaker_in_front(look, rho, echo.weight / self.params.transparent_ratio)
            {
                1.0
            } else {
                through
            };
            if w[k] > 0.0 && wanted && self.free_at(mx, my) {
                mirror_free[k] = true;
                w[k] = w[k].max(self.params.mirror_free_weight as f32);
            }
        }
        (w, mirror_free)
    }

    /// Did this look see the occluder at `rho_m` and was that echo weaker than `weight`?
    fn weaker_in_front(&self, look: &Look, rho_m: f64, weight: f64) -> bool {
        let near = |e: &&Echo| (e.range_m - rho_m).abs() <= 2.0 * e.sigma_m + self.resolution_m;
        let mut seen = look.echoes.iter().filter(near).peekable();
        seen.peek().is_some() && seen.all(|e| e.weight < weight)
    }
}
