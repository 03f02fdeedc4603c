//! The SIMD builds of the thesis cell kernel (AVX2, AVX-512) and the choice
//! among them: the same f32 operations in the same order as the portable
//! build (no fused multiply-adds), so every build gives the same map.

use super::kernel::{gather_scalar, thesis_chunk, ChunkScratch};
use super::ThesisCtx;
use crate::tiles::Tile;
#[cfg(target_arch = "x86_64")]
use {super::BIN_PAD, crate::mapper::beam::CHUNK};

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,popcnt")]
unsafe fn thesis_chunk_avx2(
    t: &mut Tile,
    off: usize,
    len: usize,
    dx0: f32,
    dy: f32,
    c: &ThesisCtx,
    s: &mut ChunkScratch,
) {
    thesis_chunk(t, off, len, dx0, dy, c, s, gather_scalar)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma,popcnt")]
unsafe fn thesis_chunk_avx512(
    t: &mut Tile,
    off: usize,
    len: usize,
    dx0: f32,
    dy: f32,
    c: &ThesisCtx,
    s: &mut ChunkScratch,
) {
    // SAFETY (of the gather): the caller's CPU has AVX-512 (this function's contract).
    thesis_chunk(t, off, len, dx0, dy, c, s, |c, s, n8| unsafe { gather_avx512(c, s, n8) })
}

/// The gather with AVX-512, 16 lanes at a time: when the lanes' bins lie
/// within a window of 32 consecutive bins, two vector loads and a two-table
/// permute per constant; otherwise a hardware gather. The window ends at the
/// larger of the first and the last lane's bin: along a row the bin is a
/// convex (exact arcs) or monotone (line arcs) function of the lane, so its
/// maximum is at an end, and with 5 cm cells and steps 16 cells span at most
/// 17 bins (the check is exact: any lane outside the window takes the
/// hardware gather). The same values as `gather_scalar`, for whole 16-lane
/// vectors (pass 1 fills j up to them).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma,popcnt")]
unsafe fn gather_avx512(c: &ThesisCtx, s: &mut ChunkScratch, n8: usize) {
    use std::arch::x86_64::*;
    let n16 = ((n8 + 15) & !15).min(CHUNK);
    let t = c.bins;
    debug_assert!(t.q.len() == c.axis.last + 1 + BIN_PAD && t.amp.len() == t.q.len() && t.wr.len() == t.q.len());
    let (tq, ta, tw) = (t.q.as_ptr(), t.amp.as_ptr(), t.wr.as_ptr());
    let last = c.axis.last as i32;
    let (zero, vlast, width) = (_mm512_setzero_si512(), _mm512_set1_epi32(last), _mm512_set1_epi32(32));
    let mut g = 0;
    while g < n16 {
        // SAFETY: g + 16 ≤ CHUNK, the scratch arrays' length.
        let j = unsafe { _mm512_loadu_si512(s.j.as_ptr().add(g) as *const _) };
        let j = _mm512_min_epi32(_mm512_max_epi32(j, zero), vlast);
        let end = s.j[g].max(s.j[g + 15]).clamp(0, last);
        let lo = (end - 31).max(0);
        let idx = _mm512_sub_epi32(j, _mm512_set1_epi32(lo));
        let (q, a, w);
        // Unsigned: a lane below the window wraps to a large index.
        if _mm512_cmplt_epu32_mask(idx, width) == 0xffff {
            let b = lo as usize;
            // SAFETY: 0 ≤ lo ≤ last, and each table has last + 1 + BIN_PAD ≥ lo + 32 entries.
            unsafe {
                q = _mm512_permutex2var_ps(_mm512_loadu_ps(tq.add(b)), idx, _mm512_loadu_ps(tq.add(b + 16)));
                a = _mm512_permutex2var_ps(_mm512_loadu_ps(ta.add(b)), idx, _mm512_loadu_ps(ta.add(b + 16)));
                w = _mm512_permutex2var_ps(_mm512_loadu_ps(tw.add(b)), idx, _mm512_loadu_ps(tw.add(b + 16)));
            }
        } else {
            // SAFETY: every lane's j ∈ [0, last] (clamped above), within the tables.
            unsafe {
                q = _mm512_i32gather_ps::<4>(j, tq);
                a = _mm512_i32gather_ps::<4>(j, ta);
                w = _mm512_i32gather_ps::<4>(j, tw);
            }
        }
        // SAFETY: g + 16 ≤ CHUNK.
        unsafe {
            _mm512_storeu_ps(s.q.as_mut_ptr().add(g), q);
            _mm512_storeu_ps(s.amp.as_mut_ptr().add(g), a);
            _mm512_storeu_ps(s.wr.as_mut_ptr().add(g), w);
        }
        g += 16;
    }
}

/// The portable build (baseline x86-64, other targets).
fn thesis_chunk_base(t: &mut Tile, off: usize, len: usize, dx0: f32, dy: f32, c: &ThesisCtx, s: &mut ChunkScratch) {
    thesis_chunk(t, off, len, dx0, dy, c, s, gather_scalar)
}

/// Which build of the cell kernel may run: 0 portable, 1 AVX2, 2 AVX-512
/// (checked once; the results are the same: no fused multiply-adds are used).
/// `RADARMAP_SIMD=portable|avx2` caps it.
pub(super) fn simd_level() -> u8 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static LEVEL: OnceLock<u8> = OnceLock::new();
        *LEVEL.get_or_init(|| {
            let cap = match std::env::var("RADARMAP_SIMD").as_deref() {
                Ok("portable") => 0,
                Ok("avx2") => 1,
                _ => 2,
            };
            let avx2 = is_x86_feature_detected!("avx2")
                && is_x86_feature_detected!("fma")
                && is_x86_feature_detected!("popcnt");
            let avx512 = avx2
                && is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512vl")
                && is_x86_feature_detected!("avx512bw")
                && is_x86_feature_detected!("avx512dq");
            cap.min(if avx512 {
                2
            } else if avx2 {
                1
            } else {
                0
            })
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        0
    }
}

/// The thesis update of one chunk with the build `level` (≤ `simd_level()`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn thesis_chunk_at(
    level: u8,
    t: &mut Tile,
    off: usize,
    len: usize,
    dx0: f32,
    dy: f32,
    c: &ThesisCtx,
    s: &mut ChunkScratch,
) {
    #[cfg(target_arch = "x86_64")]
    match level {
        // SAFETY: the CPU has the features (checked in simd_level).
        2 => return unsafe { thesis_chunk_avx512(t, off, len, dx0, dy, c, s) },
        1 => return unsafe { thesis_chunk_avx2(t, off, len, dx0, dy, c, s) },
        _ => {}
    }
    let _ = level;
    thesis_chunk_base(t, off, len, dx0, dy, c, s)
}
