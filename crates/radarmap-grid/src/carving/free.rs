//! Free-space evidence: the one place the map's free layers are written.

use super::evidence::EvidenceTile;
use super::paint::RowChunk;
use super::shape::BeamShape;

/// Adds `weight · G²` free-space evidence to the cells of a row chunk. The
/// line of sight turns monotonically along a row, so the chunk splits into
/// runs of one orientation (vectorizable).
pub(super) fn free_chunk(tile: &mut EvidenceTile, beam: &BeamShape, c: &RowChunk, weight: f32) {
    let (i0, n, dx0, dy, step) = (c.i0, c.n, c.dx0, c.dy, c.step);
    let mut k0 = 0;
    while k0 < n {
        let b = beam.bin(dx0 + k0 as f32 * step, dy);
        let k1 = beam.run_end(dx0, step, dy, k0, n, b);
        let lane = &mut tile.free[b][i0 + k0..i0 + k1];
        add_free_run(lane, beam, dx0 + k0 as f32 * step, step, dy, weight);
        k0 = k1;
    }
}

/// Adds `weight · G²` to a run of cells of one row and one orientation; with
/// AVX2 + FMA where the CPU has them (8 cells per instruction), else the
/// portable loop.
fn add_free_run(lane: &mut [f32], beam: &BeamShape, dx0: f32, step: f32, dy: f32, weight: f32) {
    avx2_fma_or!(
        add_free_run_avx2(lane, beam, dx0, step, dy, weight),
        add_free_run_portable(lane, beam, dx0, step, dy, weight)
    )
}

#[inline(always)]
fn add_free_run_portable(lane: &mut [f32], beam: &BeamShape, dx0: f32, step: f32, dy: f32, weight: f32) {
    for (k, v) in lane.iter_mut().enumerate() {
        *v += weight * beam.gain(dx0 + k as f32 * step, dy);
    }
}

/// The same loop compiled for AVX2 + FMA (auto-vectorized; SIMD kernel: the
/// free-space run is most of the cells a measurement touches).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn add_free_run_avx2(lane: &mut [f32], beam: &BeamShape, dx0: f32, step: f32, dy: f32, weight: f32) {
    add_free_run_portable(lane, beam, dx0, step, dy, weight);
}
