//! The thesis cell kernel over one tile-row chunk, portable; the SIMD builds
//! (`simd`) compile this same code with more target features.

// Index loops are deliberate: parallel arrays over whole vectors of lanes,
// written so that they vectorize.
#![allow(clippy::needless_range_loop)]

use super::direction::direction_bits;
use super::ThesisCtx;
use crate::fastmath;
use crate::mapper::beam::CHUNK;
use crate::tiles::{Tile, TILE_CELLS};

/// Scratch of one tile-row chunk (64 cells), struct of arrays.
pub(super) struct ChunkScratch {
    pub(super) inv_d: [f32; CHUNK],
    pub(super) j: [i32; CHUNK],
    pub(super) q: [f32; CHUNK],
    pub(super) amp: [f32; CHUNK],
    pub(super) wr: [f32; CHUNK],
    pub(super) p_new: [f32; CHUNK],
    pub(super) w: [f32; CHUNK],
    /// Direction bit of each cell (0 past the chunk).
    pub(super) bit: [u16; CHUNK],
    pub(super) side: [u32; CHUNK],
}

impl ChunkScratch {
    pub(super) fn new() -> Box<Self> {
        Box::new(ChunkScratch {
            inv_d: [0.0; CHUNK],
            j: [0; CHUNK],
            q: [1.0; CHUNK],
            amp: [0.0; CHUNK],
            wr: [0.0; CHUNK],
            p_new: [0.5; CHUNK],
            w: [0.0; CHUNK],
            bit: [0; CHUNK],
            side: [0; CHUNK],
        })
    }
}

#[inline(always)]
fn sel(c: bool, a: f32, b: f32) -> f32 {
    if c {
        a
    } else {
        b
    }
}

/// |c|^e, with the default e = 10 as four multiplications.
#[inline(always)]
fn cos_pow(c: f32, e: i32) -> f32 {
    if e == 10 {
        let c2 = c * c;
        let c4 = c2 * c2;
        c4 * c4 * c2
    } else {
        c.powi(e)
    }
}

/// The confidence bound (5.1.2) and the optional upper clamp: p_new kept
/// inside [p_min, p_max], branch-free.
#[inline(always)]
fn clamp_p(p_new: f32, p_min: f32, p_max: f32) -> f32 {
    let v = sel(p_new > p_min, p_new, p_min);
    sel(v < p_max, v, p_max)
}

/// Lane k as f32 (k as f32 from a usize is a slow conversion in vector code).
const LANE: [f32; CHUNK] = {
    let mut a = [0.0f32; CHUNK];
    let mut k = 0;
    while k < CHUNK {
        a[k] = k as f32;
        k += 1;
    }
    a
};

/// Gather of the per-bin constants of every lane into struct-of-arrays scratch
/// (portable: one lane at a time).
#[inline(always)]
pub(super) fn gather_scalar(c: &ThesisCtx, s: &mut ChunkScratch, n8: usize) {
    let n = c.axis.last + 1;
    let (tq, ta, tw) = (&c.bins.q[..n], &c.bins.amp[..n], &c.bins.wr[..n]);
    for k in 0..n8 {
        let j = (s.j[k] as usize).min(c.axis.last);
        s.q[k] = tq[j];
        s.amp[k] = ta[j];
        s.wr[k] = tw[j];
    }
}

/// dx of lane k of a chunk: the same expression everywhere, so that the
/// per-lane and the per-range direction decisions agree.
#[inline(always)]
pub(super) fn lane_dx(dx0: f32, k: usize, res: f32) -> f32 {
    dx0 + LANE[k] * res
}

/// The thesis update of one tile-row chunk: cell k at tile index off + k,
/// sensor → cell vector (dx0 + k·res, dy), over whole vectors of 8 lanes (the
/// layers are padded: lanes len..n8 store back what they load). Passes:
/// 1. geometry: 1/distance and the interpolated bin;
/// 2. gather of the three per-bin constants (`gather`: portable or SIMD);
/// 3. branch-free normal estimate (5.1.1) and weight (eq. 5.5);
/// 4. p · upd^w (eq. 5.4, 5.6) and the clamp to [p_min, p_max];
/// 5. the direction bit of every cell (per chunk or per lane,
///    `direction_bits`) and a vectorized check whether any cell sees a bin it
///    has not seen;
/// 6. only then (rare once a place has been seen from there): the scalar
///    pass that sets the new bits and p_min (5.1.2) and redoes those cells' clamp.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn thesis_chunk(
    t: &mut Tile,
    off: usize,
    len: usize,
    dx0: f32,
    dy: f32,
    c: &ThesisCtx,
    s: &mut ChunkScratch,
    gather: impl Fn(&ThesisCtx, &mut ChunkScratch, usize),
) {
    let len = len.clamp(1, CHUNK);
    let off = off.min(TILE_CELLS - len);
    let res = c.res;
    let lastf = c.axis.last as f32;
    // Whole vectors of 8 lanes; lanes len..n8 hold values of no cell of the chunk.
    let n8 = ((len + 7) & !7).min(CHUNK);
    let lenf = len as f32;
    // 1: 1/distance (0 for the sensor's own cell: no direction) and the
    // interpolated bin of every lane, up to whole 16-lane vectors (gathers).
    let n16 = ((len + 15) & !15).min(CHUNK);
    for k in 0..n16 {
        let dx = lane_dx(dx0, k, res);
        let d = (dx * dx + dy * dy).sqrt();
        s.inv_d[k] = sel(d > 1e-6, 1.0 / d, 0.0);
        let jf = c.axis.position(dx, dy, d).max(0.0).min(lastf);
        // SAFETY: jf ∈ [0, last] (clamped above; the position is finite), so it fits i32
        // (signed: SSE2 has no unsigned conversion, and it would be scalarized).
        s.j[k] = unsafe { jf.to_int_unchecked::<i32>() };
    }
    // 2.
    gather(c, s, n8);
    // 3, 4.
    let (p_max, e) = (c.p_max, c.exponent);
    {
        let a_max = &mut t.a_max[off..off + n8];
        let nx = &mut t.normal_x[off..off + n8];
        let ny = &mut t.normal_y[off..off + n8];
        let p = &mut t.p[off..off + n8];
        let pm = &t.p_min[off..off + n8];
        let (inv_d, q, amp, wr) = (&s.inv_d[..n8], &s.q[..n8], &s.amp[..n8], &s.wr[..n8]);
        let (p_new, wgt) = (&mut s.p_new[..n8], &mut s.w[..n8]);
        for k in 0..n8 {
            let live = LANE[k] < lenf;
            let dx = lane_dx(dx0, k, res);
            let inv = inv_d[k];
            let has_dir = inv > 0.0;
            // Strongest target-like return so far: the normal points from the cell to the sensor.
            let set = (amp[k] > a_max[k]) & has_dir & live;
            let a = sel(set, amp[k], a_max[k]);
            let nxk = sel(set, -(dx * inv), nx[k]);
            let nyk = sel(set, -(dy * inv), ny[k]);
            a_max[k] = a;
            nx[k] = nxk;
            ny[k] = nyk;
            let cs = ((nxk * dx + nyk * dy) * inv).abs();
            let cs = sel(cs < 1.0, cs, 1.0);
            // No normal yet (or the sensor's own cell): nothing to weigh against.
            let cos_w = sel((a > 0.0) & has_dir, cos_pow(cs, e), 1.0);
            wgt[k] = cos_w * wr[k];
        }
        // upd^w = 2^(−w · log2(q + (1 − q)·p)): a pass of its own, pure
        // arithmetic, so that even SSE2 vectorizes it.
        for k in 0..n8 {
            let live = LANE[k] < lenf;
            let pk = p[k];
            let qk = q[k];
            let pn = fastmath::mul_exp2(pk, -(wgt[k] * fastmath::log2(qk + (1.0 - qk) * pk)));
            p_new[k] = pn;
            p[k] = sel(live, clamp_p(pn, pm[k], p_max), pk);
        }
    }
    // 5.
    let fresh = match direction_bits(c.dirs, dx0, dy, res, len, n8, s) {
        Some(bit) => {
            // One bit for the chunk: is it missing from any cell's mask?
            let mut all = u16::MAX;
            for &m in &t.dir_mask[off..off + len] {
                all &= m;
            }
            let fresh = all & bit != bit;
            if fresh {
                s.bit[..len].fill(bit);
            }
            fresh
        }
        None => {
            let mut fresh = 0u16;
            let dm = &t.dir_mask[off..off + n8];
            let bit = &s.bit[..n8];
            for k in 0..n8 {
                fresh |= !dm[k] & bit[k];
            }
            fresh != 0
        }
    };
    // 6.
    if fresh {
        let dm = &mut t.dir_mask[off..off + len];
        let pm = &mut t.p_min[off..off + len];
        let p = &mut t.p[off..off + len];
        for k in 0..len {
            let bit = s.bit[k];
            let mask = dm[k];
            if mask & bit == 0 {
                let m = mask | bit;
                dm[k] = m;
                pm[k] = c.p_min_table[(m.count_ones() as usize).min(c.p_min_table.len() - 1)];
                p[k] = clamp_p(s.p_new[k], pm[k], p_max);
            }
        }
    }
    t.known[off..off + len].fill(1);
}
