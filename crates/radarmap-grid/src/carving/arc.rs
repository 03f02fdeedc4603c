//! Reflector evidence on an echo's arc. A row chunk of the band splits into
//! runs of one orientation bin (the line of sight turns monotonically along a
//! row), so each run reads and writes contiguous cells of one layer and its
//! loops vectorize, as the free-space runs do.
//!
//! The first of two passes adds each cell's evidence straight away; otherwise
//! the band is collected (evidence and belief per cell), then added as painted
//! or shared by belief (`add_arc`).

use super::evidence::{belief3, is_solid, EvidenceTile, OrientationLayer};
use super::paint::{HitBand, RowChunk};
use super::shape::BeamShape;
use super::{CarvingMapper, ORIENTATION_BINS};
use crate::fastmath;

/// Cells `i0 .. i0 + n` of one tile, orientation `bin`; their evidence and
/// belief are `base[start ..]`, `q[start ..]` of the scratch.
#[derive(Clone, Copy)]
struct ArcRun {
    tile: u32,
    i0: u32,
    n: u32,
    bin: u8,
    start: u32,
}

/// The collected band of the echo being painted (reused allocations).
#[derive(Default)]
pub(super) struct ArcScratch {
    runs: Vec<ArcRun>,
    /// Evidence from the beam pattern, the range density and the occlusion.
    base: Vec<f32>,
    /// Belief (Laplace estimate of "reflects at this orientation") before the echo.
    q: Vec<f32>,
    /// Of the run being collected: 1 where a mirror path may explain the cell.
    explained: Vec<f32>,
}

impl ArcScratch {
    pub(super) fn clear(&mut self) {
        self.runs.clear();
        self.base.clear();
        self.q.clear();
    }
}

/// Where a band's belief is read from.
#[derive(Clone, Copy)]
pub(super) enum BeliefFrom<'a> {
    /// The tile being built (online mapping).
    Building,
    /// The finished first pass's beliefs of the tile, if it has one (second pass).
    Finished(Option<FinishedBelief<'a>>),
}

/// A finished pass's belief layer of one tile (`Belief::q`) and the tile.
#[derive(Clone, Copy)]
pub(super) struct FinishedBelief<'a> {
    pub(super) q: &'a OrientationLayer,
    pub(super) tile: &'a EvidenceTile,
    /// q is times H₃ᵖ (`Belief::by_mass`).
    pub(super) by_mass: bool,
}

impl CarvingMapper {
    /// Adds the collected arc's evidence: as painted, or shared by belief
    /// (`norm` keeps the echo's total unchanged). `mark_solid`: note the cells
    /// that become mapped reflectors (online; with two passes `refine` settles
    /// them from the finished first pass).
    pub(super) fn add_arc(&mut self, share_by_belief: bool, mark_solid: bool) {
        let solid_hits = self.params.solid_hits as f32;
        let a = &self.arc;
        let (total, believed) =
            a.base.iter().zip(&a.q).fold((0f64, 0f64), |(t, b), (&x, &q)| (t + x as f64, b + (x * q) as f64));
        let norm = (share_by_belief && believed > 0.0).then(|| (total / believed) as f32);
        for r in &a.runs {
            let (s, n, i0, bin) = (r.start as usize, r.n as usize, r.i0 as usize, r.bin as usize);
            let (base, q) = (&a.base[s..s + n], &a.q[s..s + n]);
            let tile = &mut self.tiles[r.tile as usize];
            if mark_solid {
                for k in 0..n {
                    let add = norm.map_or(base[k], |m| base[k] * q[k] * m);
                    let (h3, f3) = tile.sums3(bin, i0 + k);
                    tile.hit[bin][i0 + k] += add;
                    // A cell behind a mapped reflector (no evidence) is not tested.
                    if base[k] != 0.0 && is_solid(h3 + add, f3, solid_hits) {
                        tile.solid[i0 + k] = 1;
                    }
                }
            } else {
                let lane = &mut tile.hit[bin][i0..i0 + n];
                match norm {
                    Some(m) => lane.iter_mut().zip(base.iter().zip(q)).for_each(|(h, (&x, &q))| *h += x * q * m),
                    None => lane.iter_mut().zip(base).for_each(|(h, &x)| *h += x),
                }
            }
        }
    }
}

/// Splits a row chunk of a band into runs of one orientation: `f(k0, k1, bin)`.
#[inline]
fn for_each_run(beam: &BeamShape, c: &RowChunk, mut f: impl FnMut(usize, usize, usize)) {
    let mut k0 = 0;
    while k0 < c.n {
        let b = beam.bin(c.dx0 + k0 as f32 * c.step, c.dy);
        let k1 = beam.run_end(c.dx0, c.step, c.dy, k0, c.n, b);
        f(k0, k1, b);
        k0 = k1;
    }
}

/// Adds a row chunk's band evidence straight to its tile (first of two passes:
/// unshared, untested against occluders).
pub(super) fn add_band_chunk(tile: &mut EvidenceTile, band: &HitBand, beam: &BeamShape, c: &RowChunk) {
    for_each_run(beam, c, |k0, k1, b| {
        band_evidence::<true>(&mut tile.hit[b][c.i0 + k0..c.i0 + k1], &mut [], band, beam, c, k0);
    });
}

/// Collects a row chunk's band cells into `arc` with their evidence and belief.
pub(super) fn collect_arc_chunk(
    arc: &mut ArcScratch,
    band: &HitBand,
    beam: &BeamShape,
    c: &RowChunk,
    tile_idx: u32,
    tile: &EvidenceTile,
    from: BeliefFrom,
) {
    for_each_run(beam, c, |k0, k1, b| {
        let (start, n, i0) = (arc.base.len(), k1 - k0, c.i0 + k0);
        arc.runs.push(ArcRun { tile: tile_idx, i0: i0 as u32, n: n as u32, bin: b as u8, start: start as u32 });
        arc.base.resize(start + n, 0.0);
        arc.q.resize(start + n, 0.0);
        let masked = matches!(from, BeliefFrom::Finished(Some(FinishedBelief { by_mass: true, .. })))
            && band.occlusion.is_some();
        arc.explained.resize(if masked { n } else { 0 }, 0.0);
        band_evidence::<false>(&mut arc.base[start..], &mut arc.explained, band, beam, c, k0);
        let q = &mut arc.q[start..];
        // Laplace estimates; each form keeps the order of additions it always had (maps bit-identical).
        match from {
            BeliefFrom::Finished(Some(fb)) => {
                q.copy_from_slice(&fb.q[b][i0..i0 + n]);
                // Where a mirror path may explain the echo, the belief alone:
                // what `occluded_weight` leaves of a mirror ghost (as consistent
                // across views as a reflector) must stay spread, not gather on it.
                if arc.explained.iter().any(|&e| e != 0.0) {
                    let ([hl, hb, hr], [fl, fm, fr]) = lanes3(fb.tile, b, i0, n);
                    for (k, v) in q.iter_mut().enumerate() {
                        let plain = belief3([hl[k], hb[k], hr[k]], [fl[k], fm[k], fr[k]]);
                        if arc.explained[k] != 0.0 {
                            *v = plain;
                        }
                    }
                }
            }
            BeliefFrom::Finished(None) => q.fill(0.5), // the finished map never saw this cell
            BeliefFrom::Building => {
                let ([hl, hb, hr], [fl, fb, fr]) = lanes3(tile, b, i0, n);
                for k in 0..n {
                    let (h3, f3) = (hl[k] + hb[k] + hr[k], fl[k] + fb[k] + fr[k]);
                    q[k] = (h3 + 1.0) / (h3 + f3 + 2.0);
                }
            }
        }
    });
}

/// The reflector and free lanes of cells i0 .. i0 + n at orientation bins
/// b − 1, b, b + 1.
type Lanes3<'t> = ([&'t [f32]; 3], [&'t [f32]; 3]);
fn lanes3(t: &EvidenceTile, b: usize, i0: usize, n: usize) -> Lanes3<'_> {
    let (l, r) = ((b + ORIENTATION_BINS - 1) % ORIENTATION_BINS, (b + 1) % ORIENTATION_BINS);
    let (h, f) = (&t.hit, &t.free);
    let c = i0..i0 + n;
    ([&h[l][c.clone()], &h[b][c.clone()], &h[r][c.clone()]], [&f[l][c.clone()], &f[b][c.clone()], &f[r][c]])
}

/// The band evidence of cells k0 .. k0 + out.len() of a row chunk, written to
/// (or, `ADD`, added to) `out`; AVX2 + FMA where the CPU has them. With an
/// occlusion and a non-empty `explained` (as long as `out`): 1 where a mirror
/// path may explain the cell (`Occlusion::explains`), else 0.
fn band_evidence<const ADD: bool>(
    out: &mut [f32],
    explained: &mut [f32],
    band: &HitBand,
    beam: &BeamShape,
    c: &RowChunk,
    k0: usize,
) {
    avx2_fma_or!(
        band_evidence_avx2::<ADD>(out, explained, band, beam, c, k0),
        band_evidence_portable::<ADD>(out, explained, band, beam, c, k0)
    )
}

/// Cells per block of the band loops: one AVX2 vector of f32.
const BLOCK: usize = 8;

#[inline(always)]
fn band_evidence_portable<const ADD: bool>(
    out: &mut [f32],
    explained: &mut [f32],
    band: &HitBand,
    beam: &BeamShape,
    c: &RowChunk,
    k0: usize,
) {
    // A band crosses most rows in a few cells, so the runs are short: each is
    // computed in whole blocks of BLOCK lanes (the fixed-size loop vectorizes;
    // a lane computes what the scalar loop would, so the map is the same) and
    // only its own cells are stored. Two loops, so that the unoccluded one
    // (most cells) has no occlusion lookup.
    let margin = c.step; // the occlusion margin: one cell
    let mut v = [0f32; BLOCK];
    let mut m = [0f32; BLOCK];
    // Each lane's off-boresight sine and distance, for the mirror test.
    let (mut sin_off, mut dist) = ([0f32; BLOCK], [0f32; BLOCK]);
    let masked = !explained.is_empty();
    match &band.occlusion {
        None => {
            for (b, dst) in out.chunks_mut(BLOCK).enumerate() {
                let k = k0 + b * BLOCK;
                for (j, x) in v.iter_mut().enumerate() {
                    let (_, _, gain, range_lik) = band_shape(band, beam, c, k + j);
                    *x = band.weight * gain * range_lik;
                }
                for (d, &x) in dst.iter_mut().zip(&v) {
                    put::<ADD>(d, x);
                }
            }
        }
        Some(o) => {
            for (b, dst) in out.chunks_mut(BLOCK).enumerate() {
                let k = k0 + b * BLOCK;
                // The weight and the mirror test in separate loops: each has
                // no branch in its lanes, so both vectorize.
                for (j, x) in v.iter_mut().enumerate() {
                    let (dx, d, gain, range_lik) = band_shape(band, beam, c, k + j);
                    let s = beam.sin_off(dx, c.dy, d);
                    // Behind a mapped reflector the weight is the occlusion's (0: explained away).
                    *x = band.weight * o.factor(s, d, margin) * gain * range_lik;
                    (sin_off[j], dist[j]) = (s, d);
                }
                if masked {
                    for (j, mj) in m.iter_mut().enumerate() {
                        *mj = if o.explains(sin_off[j], dist[j], margin) { 1.0 } else { 0.0 };
                    }
                    let at = b * BLOCK;
                    explained[at..at + dst.len()].copy_from_slice(&m[..dst.len()]);
                }
                for (d, &x) in dst.iter_mut().zip(&v) {
                    put::<ADD>(d, x);
                }
            }
        }
    }
}

/// (dx, distance, two-way beam gain, range likelihood) of cell k of a row chunk.
#[inline(always)]
fn band_shape(band: &HitBand, beam: &BeamShape, c: &RowChunk, k: usize) -> (f32, f32, f32, f32) {
    let dx = c.dx0 + k as f32 * c.step;
    let d = (dx * dx + c.dy * c.dy).sqrt().max(1e-6);
    let e = d - band.range_m;
    (dx, d, beam.gain(dx, c.dy), fastmath::exp(-e * e * band.inv_two_var))
}

#[inline(always)]
fn put<const ADD: bool>(v: &mut f32, x: f32) {
    if ADD {
        *v += x;
    } else {
        *v = x;
    }
}

/// The same loop compiled for AVX2 + FMA (auto-vectorized where unoccluded).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn band_evidence_avx2<const ADD: bool>(
    out: &mut [f32],
    explained: &mut [f32],
    band: &HitBand,
    beam: &BeamShape,
    c: &RowChunk,
    k0: usize,
) {
    band_evidence_portable::<ADD>(out, explained, band, beam, c, k0);
}
