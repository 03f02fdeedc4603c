//! Reading the evidence layers into a map (docs/mapper.md, "Reading the
//! evidence"): per cell, the orientation with the most reflector evidence is
//! weighed against the free evidence of the views that should have seen a
//! reflector of that orientation.
//!
//! This is `radarmap.mapping.carving.interpret_evidence`, moved here from
//! numpy (its cost follows the map's area: every chunk map of the SLAM's
//! cross-check and every export read it). Each expression keeps the
//! precision and the order of operations numpy gave it (f32 where both
//! operands were float32, f64 where one was float64), so that the maps are
//! the ones the numpy form made.

// Index loops over parallel per-bin arrays are deliberate.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

/// Reflector evidence (views) that keeps a cell from being called free: one
/// view of an echo behind a mapped reflector (`occluded_weight`'s 0.1).
const PROTECT_MIN_EVIDENCE: f32 = 0.1;
/// A cell with reflector evidence is at least this doubtful.
const P_DOUBTFUL: f64 = 0.3;
/// Evidence (views, free + reflector) that makes a cell known (also read by
/// the Python side's traversed-path rule, as `_core.CARVING_KNOWN_MIN_EVIDENCE`).
pub const KNOWN_MIN_EVIDENCE: f32 = 0.5;
/// Free evidence (views) that counts an orientation bin as looked through.
const BIN_LOOKED_THROUGH: f32 = 0.5;

/// How evidence is read (the `interpret_evidence` keyword arguments).
#[derive(Clone, Copy, Debug)]
pub struct ReadParams {
    /// Laplace prior a: p = (H + a) / (H + λ·F + 2a).
    pub prior: f64,
    /// Orientation bins of free evidence that make a cell fully free.
    pub full_free_bins: f64,
    /// p of a cell looked through from every orientation.
    pub p_free_floor: f64,
    /// Weight λ of the misses that faced the reflector.
    pub lam: f64,
    /// Weight of the other free evidence.
    pub lam_other: f64,
    /// Keep only the ridge of each reflector band (its full width at half maximum).
    pub thin: bool,
    /// Half-width of the orientations a miss counts against a reflector (rad).
    pub miss_halfwidth_rad: f64,
}

/// The layers read from the evidence, each `rows × cols`, row-major.
pub struct ReadLayers {
    pub occupancy: Vec<f32>,
    pub known: Vec<bool>,
    pub normal_x: Vec<f32>,
    pub normal_y: Vec<f32>,
    pub hit_weight: Vec<f32>,
    pub free_weight: Vec<f32>,
}

/// numpy's float `%` (the sign of the divisor).
fn py_mod(a: f64, b: f64) -> f64 {
    let m = a % b;
    if m == 0.0 {
        0.0f64.copysign(b)
    } else if (b < 0.0) != (m < 0.0) {
        m + b
    } else {
        m
    }
}

/// numpy's float32 `sum` over a cell's bins (its pairwise summation: below
/// 8 values in order, else eight running sums added pairwise, then the rest).
#[inline]
fn bin_sum(v: &[f32]) -> f32 {
    let n = v.len();
    if n < 8 {
        return v.iter().fold(0.0f32, |acc, &x| acc + x);
    }
    debug_assert!(n <= 128, "numpy splits longer sums recursively");
    let mut r = [0f32; 8];
    r.copy_from_slice(&v[..8]);
    let whole = n - n % 8;
    for i in (8..whole).step_by(8) {
        for j in 0..8 {
            r[j] += v[i + j];
        }
    }
    let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for &x in &v[whole..] {
        res += x;
    }
    res
}

/// Per bin: the orientation of its centre (rad) and cos / sin of twice it.
struct BinGeometry {
    bins: usize,
    centre: Vec<f64>,
    cos2: Vec<f64>,
    sin2: Vec<f64>,
    /// The centre as `facing_misses` wrote it, ((k + ½)·π) / bins.
    centre_misses: Vec<f64>,
    /// The neighbour step (dx, dy) along the line of sight of each bin.
    step: Vec<(isize, isize)>,
}

impl BinGeometry {
    fn new(bins: usize) -> Self {
        let centre: Vec<f64> = (0..bins).map(|k| (k as f64 + 0.5) * (PI / bins as f64)).collect();
        let centre_misses: Vec<f64> = (0..bins).map(|k| (k as f64 + 0.5) * PI / bins as f64).collect();
        let step = centre_misses.iter().map(|&t| (t.cos().round() as isize, t.sin().round() as isize)).collect();
        BinGeometry {
            bins,
            cos2: centre.iter().map(|&c| (2.0 * c).cos()).collect(),
            sin2: centre.iter().map(|&c| (2.0 * c).sin()).collect(),
            centre,
            centre_misses,
            step,
        }
    }

    /// The bins b − 1, b, b + 1 (mod bins).
    fn three(&self, b: usize) -> [usize; 3] {
        let n = self.bins;
        [(b + n - 1) % n, b, (b + 1) % n]
    }
}

/// Reads `hit` and `free` (`rows × cols × bins`, row-major) into layers.
pub fn read_evidence(hit: &[f32], free: &[f32], rows: usize, cols: usize, bins: usize, p: &ReadParams) -> ReadLayers {
    let cells = rows * cols;
    assert!(bins > 0 && hit.len() == cells * bins && free.len() == cells * bins, "evidence of rows × cols × bins");
    let g = BinGeometry::new(bins);
    let halfwidth = p.miss_halfwidth_rad.max(PI / bins as f64);
    // h3: each bin with its two neighbours, as `hit + roll(hit, 1) + roll(hit, −1)`.
    let mut h3 = vec![0f32; cells * bins];
    let mut best = vec![0usize; cells];
    for i in 0..cells {
        let h = &hit[i * bins..(i + 1) * bins];
        let out = &mut h3[i * bins..(i + 1) * bins];
        for k in 0..bins {
            let [l, _, r] = g.three(k);
            out[k] = h[k] + h[l] + h[r];
        }
        // argmax: the first of equal maxima
        best[i] = (0..bins).fold(0, |b, k| if out[k] > out[b] { k } else { b });
    }
    let mut layers = ReadLayers {
        occupancy: vec![0.5; cells],
        known: vec![false; cells],
        normal_x: vec![0.0; cells],
        normal_y: vec![0.0; cells],
        hit_weight: vec![0.0; cells],
        free_weight: vec![0.0; cells],
    };
    let a = p.prior;
    for i in 0..cells {
        let (h, f) = (&hit[i * bins..(i + 1) * bins], &free[i * bins..(i + 1) * bins]);
        let b = best[i];
        let hb = h3[i * bins + b];
        // Without free evidence there are no misses, whatever the axis.
        let fb =
            if f.iter().any(|&x| x != 0.0) { facing_misses(f, reflector_axis(h, b, &g), halfwidth, &g) } else { 0.0 };
        let free_tot = bin_sum(f);
        let p_hit = (hb + a as f32) as f64 / (hb as f64 + p.lam * fb + p.lam_other * (free_tot as f64 - fb) + 2.0 * a);
        let covered = f.iter().filter(|&&x| x >= BIN_LOOKED_THROUGH).count() as f64;
        let cover = (covered / p.full_free_bins).min(1.0) * free_tot as f64 / (free_tot + a as f32) as f64;
        let p_free = 0.5 - (0.5 - p.p_free_floor) * cover;
        let protected = hb >= PROTECT_MIN_EVIDENCE || (hb > 0.0 && covered < p.full_free_bins);
        let mut occ = if protected {
            p_hit.max(P_DOUBTFUL)
        } else if hb > 0.0 {
            p_hit.min(p_free)
        } else {
            p_free
        };
        if p.thin && occ > 0.5 && !on_ridge(&h3, i, b, rows, cols, &g) {
            occ = 0.5;
        }
        let hit_tot = bin_sum(h);
        let known = free_tot + hit_tot >= KNOWN_MIN_EVIDENCE;
        layers.occupancy[i] = if known { occ as f32 } else { 0.5 };
        layers.known[i] = known;
        if hb > 0.0 {
            let theta = (b as f64 + 0.5) * (PI / bins as f64);
            layers.normal_x[i] = theta.cos() as f32;
            layers.normal_y[i] = theta.sin() as f32;
        }
        layers.hit_weight[i] = hit_tot;
        layers.free_weight[i] = free_tot;
    }
    layers
}

/// The line-of-sight orientation (rad, mod π) of a cell's reflector
/// evidence: the doubled-angle mean over its best bin and the two beside it,
/// so that it does not snap to the bins' centres.
fn reflector_axis(h: &[f32], best: usize, g: &BinGeometry) -> f64 {
    let (mut c, mut s) = (0.0f64, 0.0f64);
    for k in g.three(best) {
        c += h[k] as f64 * g.cos2[k];
        s += h[k] as f64 * g.sin2[k];
    }
    if c != 0.0 || s != 0.0 {
        0.5 * s.atan2(c)
    } else {
        g.centre[best]
    }
}

/// Σ_k free_k · (1 − Δ_k / halfwidth)⁺, Δ_k the angle between bin k and the
/// reflector's axis: the misses a reflector there should have answered. A
/// view sees a flat reflector when its normal lies in the beam; its line of
/// sight to the cell lies anywhere in the beam, so a line of sight Δ off the
/// normal does so with probability 1 − Δ / beamwidth (the half-width here).
fn facing_misses(f: &[f32], axis_rad: f64, halfwidth_rad: f64, g: &BinGeometry) -> f64 {
    let half_pi = PI / 2.0;
    let mut out = 0.0f64;
    for k in 0..g.bins {
        let d = (py_mod((g.centre_misses[k] - axis_rad) + half_pi, PI) - half_pi).abs();
        out += f[k] as f64 * (1.0 - d / halfwidth_rad).max(0.0);
    }
    out
}

/// Whether cell i's reflector evidence in its best bin is at least half that
/// of its stronger neighbour along the line of sight (the band's full width
/// at half maximum, not its tails); beyond the map's edge a neighbour holds none.
fn on_ridge(h3: &[f32], i: usize, b: usize, rows: usize, cols: usize, g: &BinGeometry) -> bool {
    let bins = g.bins;
    let (row, col) = ((i / cols) as isize, (i % cols) as isize);
    let (dx, dy) = g.step[b];
    let at = |r: isize, c: isize| -> f32 {
        if r < 0 || c < 0 || r >= rows as isize || c >= cols as isize {
            0.0
        } else {
            h3[(r as usize * cols + c as usize) * bins + b]
        }
    };
    let here = h3[i * bins + b];
    here >= 0.5 * at(row + dy, col + dx).max(at(row - dy, col - dx))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ReadParams {
        ReadParams {
            prior: 1.0,
            full_free_bins: 4.0,
            p_free_floor: 0.05,
            lam: 1.0,
            lam_other: 0.0,
            thin: true,
            miss_halfwidth_rad: 26f64.to_radians(),
        }
    }

    #[test]
    fn an_axis_aligned_walls_axis_lies_between_its_two_bins_not_at_either_centre() {
        let g = BinGeometry::new(8);
        let mut h = [0f32; 8];
        (h[3], h[4]) = (5.0, 5.0);
        assert!((reflector_axis(&h, 3, &g) - PI / 2.0).abs() < 1e-9);
        // The axis is an orientation (mod 180°): bin 7 lies next to bin 0.
        let mut w = [0f32; 8];
        (w[7], w[0]) = (1.0, 1.0);
        let axis = reflector_axis(&w, 0, &g);
        assert!(axis.abs().min((axis.abs() - PI).abs()) < 1e-9, "{axis}");
    }

    #[test]
    fn a_miss_counts_against_a_reflector_as_likely_as_its_beam_held_the_reflectors_normal() {
        let g = BinGeometry::new(8);
        let width = 26f64.to_radians();
        // One view of free evidence per bin: bins 3 and 4 lie 11.25° off an
        // axis at 90° (1 − 11.25/26 each), bins 2 and 5 33.75° off (0).
        let ones = [1f32; 8];
        assert!((facing_misses(&ones, PI / 2.0, width, &g) - 2.0 * (1.0 - 11.25 / 26.0)).abs() < 1e-12);
        let mut one = [0f32; 8];
        one[3] = 1.0;
        let centre = 3.5 * PI / 8.0;
        assert!((facing_misses(&one, centre, width, &g) - 1.0).abs() < 1e-12, "along the normal: in full");
        assert!(facing_misses(&one, centre + width, width, &g).abs() < 1e-12, "a beamwidth off: not at all");
    }

    #[test]
    fn a_cell_seen_once_behind_a_reflector_is_doubtful_and_stray_evidence_is_free() {
        // A wall seen once through glass (0.1 of a view), a stray tail (0.02),
        // and nothing; ten views of free space in five other orientations each.
        let (mut hit, mut free) = (vec![0f32; 3 * 8], vec![0f32; 3 * 8]);
        (hit[2], hit[8 + 2]) = (0.1, 0.02);
        for c in 0..3 {
            for k in [0, 4, 5, 6, 7] {
                free[c * 8 + k] = 10.0;
            }
        }
        let l = read_evidence(&hit, &free, 1, 3, 8, &params());
        assert!(l.occupancy[0] >= 0.3, "{:?}", l.occupancy);
        assert!(l.occupancy[1] < 0.196 && l.occupancy[2] < 0.196, "{:?}", l.occupancy);
        assert!(l.known.iter().all(|&k| k));
    }

    #[test]
    fn a_band_keeps_its_ridge_and_an_unseen_cell_stays_unknown() {
        // A row of five cells along bin 0's line of sight (11.25°: the next
        // cell is one column over), reflector evidence 1, 4, 10, 4, 1 views:
        // only the peak holds at least half its stronger neighbour's.
        let (rows, cols, bins) = (1, 5, 8);
        let mut hit = vec![0f32; rows * cols * bins];
        for (c, v) in [1.0f32, 4.0, 10.0, 4.0, 1.0].into_iter().enumerate() {
            hit[c * bins] = v;
        }
        let free = vec![0f32; rows * cols * bins];
        let l = read_evidence(&hit, &free, rows, cols, bins, &params());
        assert!(l.occupancy[2] > 0.65, "{:?}", l.occupancy);
        assert_eq!((l.occupancy[1], l.occupancy[3]), (0.5, 0.5), "{:?}", l.occupancy);
        let thick = read_evidence(&hit, &free, rows, cols, bins, &ReadParams { thin: false, ..params() });
        assert!(thick.occupancy[1] > 0.65, "without thinning the tails stay: {:?}", thick.occupancy);
        let faint = read_evidence(&[0.0; 8], &[0.05; 8], 1, 1, 8, &params());
        assert!(!faint.known[0] && faint.occupancy[0] == 0.5, "0.4 views in all: unknown");
    }
}
