//! The thesis update (Burian 2014, 5.5): per-measurement tables, then the
//! cell kernel over the beam in tile-row chunks.

mod direction;
mod kernel;
mod simd;

use self::direction::DirBins;
use self::kernel::ChunkScratch;
use self::simd::{simd_level, thesis_chunk_at};
use super::beam::{cell_step, sweep, Beam, BinAxis};
use crate::interpret::Interpreted;
use crate::params::ThesisParams;
use crate::sector::Sector;
use crate::tiles::{cell_bytes, TileGrid};

/// Entries past the last bin of the per-bin tables: a SIMD build may load a
/// window of 32 entries starting at any bin (the padding belongs to no bin).
const BIN_PAD: usize = 32;

/// Per-bin constants of the thesis update, hoisted out of the cell loop, as
/// struct-of-arrays tables (each `BIN_PAD` longer than the bins), so that a
/// cell gathers three values and a SIMD build can gather whole vectors.
#[derive(Default)]
struct BinTables {
    /// q = p(M|F) / p(M|O): eq. 5.4's factor is upd = p(M|O) / (p(M|O)·p +
    /// p(M|F)·(1 − p)) = 1 / (q + (1 − q)·p), so log2 upd = −log2(q + (1 − q)·p).
    q: Vec<f32>,
    /// Interpolated amplitude where the bin is target-like (p(M|O) > ½), else
    /// 0: only those may set a normal, and a_max ≥ 0, so `amp > a_max` says both.
    amp: Vec<f32>,
    /// Range weight of eq. 5.5 (the cos φ factor is per cell).
    wr: Vec<f32>,
}

impl BinTables {
    fn fill(&mut self, it: &Interpreted, w_range: &[f32]) {
        let n = it.len();
        self.q.clear();
        self.q.extend((0..n).map(|j| it.p_free[j] / it.p_occ[j]));
        self.amp.clear();
        self.amp.extend((0..n).map(|j| if it.p_occ[j] > 0.5 { it.amp[j] } else { 0.0 }));
        self.wr.clear();
        self.wr.extend_from_slice(&w_range[..n]);
        for v in [&mut self.q, &mut self.amp, &mut self.wr] {
            v.resize(n + BIN_PAD, 0.0);
        }
    }
}

/// Per-measurement constants of the thesis cell kernel.
struct ThesisCtx<'a> {
    res: f32,
    axis: BinAxis,
    bins: &'a BinTables,
    dirs: &'a DirBins,
    p_min_table: &'a [f32],
    exponent: i32,
    p_max: f32,
}

/// What the thesis update keeps across measurements: p_min(k), and the
/// per-bin buffers refilled for each (no allocation per measurement).
#[derive(Default)]
pub(super) struct ThesisState {
    p_min_table: Vec<f32>,
    w_range: Vec<f32>,
    bins: BinTables,
}

impl ThesisState {
    pub(super) fn new(p: &ThesisParams) -> Self {
        ThesisState { p_min_table: p.p_min_table(), ..Default::default() }
    }
}

/// Thesis 5.5: normal estimate, weight (eq. 5.5), update (5.4, 5.6), then the
/// confidence bound (5.1.2), for the beam of one measurement at `bearing_rad`.
pub(super) fn sweep_thesis(
    grid: &mut TileGrid,
    sector: &Sector,
    beam: &Beam,
    bearing_rad: f64,
    p: &ThesisParams,
    state: &mut ThesisState,
    simd_cap: u8,
) -> u64 {
    let it = beam.it;
    let (n, rho0, step) = (it.len(), it.rho0_m, it.step_m);
    state.w_range.clear();
    state.w_range.extend((0..n).map(|j| p.range_weight(rho0 + j as f64 * step).clamp(0.0, 1.0) as f32));
    state.bins.fill(it, &state.w_range);
    let dirs = DirBins::new(bearing_rad, sector.half_width_rad, p.direction_bins);
    let ctx = ThesisCtx {
        res: cell_step(grid),
        axis: beam.axis,
        bins: &state.bins,
        dirs: &dirs,
        p_min_table: &state.p_min_table,
        exponent: p.normal_exponent,
        p_max: p.p_max,
    };
    let mut scratch = ChunkScratch::new();
    let level = simd_cap.min(simd_level());
    sweep(grid, sector, beam.sx, |t, off, len, dx0, dy| {
        thesis_chunk_at(level, t, off, len, dx0, dy, &ctx, &mut scratch)
    })
}

/// Bytes of the layers the thesis kernel both reads and writes back per cell:
/// p, normal_x, normal_y and a_max.
pub(super) fn thesis_cell_state_bytes() -> usize {
    cell_bytes(|t| &*t.p) + cell_bytes(|t| &*t.normal_x) + cell_bytes(|t| &*t.normal_y) + cell_bytes(|t| &*t.a_max)
}
