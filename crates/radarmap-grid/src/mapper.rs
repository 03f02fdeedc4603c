//! The mapper: validates a measurement, interprets its vector, and updates the
//! cells of its beam with the thesis's weighted Bayes rule or plain log-odds.

// Index loops are deliberate in the hot paths (parallel arrays, vectorizable);
// negated comparisons are deliberate so that NaN fails the check.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::fastmath;
use crate::interpret::{interpret, Interpreted, Scratch};
use crate::params::{ArcMode, BayesParams, InterpretParams, SensorModel, ThesisParams};
use crate::sector::Sector;
use crate::tiles::{cell_bytes, DenseMap, Tile, TileGrid, TILE_CELLS, TILE_SHIFT};

/// One measurement as the mapper sees it (world frame, radians, metres).
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    pub sensor_xyz_m: [f64; 3],
    pub bearing_rad: f64,
    pub beamwidth_rad: f64,
    pub range_m: &'a [f64],
    pub profile: &'a [f32],
}

/// Why a measurement was skipped (the map is never touched).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkipReason {
    NonFinitePose,
    PoseOutOfRange,
    BadBeamwidth,
    LengthMismatch,
    RangeAxisNotIncreasing,
    NonFiniteProfile,
    TooShort,
}

impl SkipReason {
    pub const ALL: [SkipReason; 7] = [
        SkipReason::NonFinitePose,
        SkipReason::PoseOutOfRange,
        SkipReason::BadBeamwidth,
        SkipReason::LengthMismatch,
        SkipReason::RangeAxisNotIncreasing,
        SkipReason::NonFiniteProfile,
        SkipReason::TooShort,
    ];
    pub fn name(self) -> &'static str {
        match self {
            SkipReason::NonFinitePose => "non_finite_pose",
            SkipReason::PoseOutOfRange => "pose_out_of_range",
            SkipReason::BadBeamwidth => "bad_beamwidth",
            SkipReason::LengthMismatch => "length_mismatch",
            SkipReason::RangeAxisNotIncreasing => "range_axis_not_increasing",
            SkipReason::NonFiniteProfile => "non_finite_profile",
            SkipReason::TooShort => "too_short",
        }
    }
}

/// |x|, |y| beyond this (m) cannot be a pose: it would overflow cell indices.
pub const MAX_ABS_POSITION_M: f64 = 1.0e6;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    pub integrated: u64,
    pub skipped: [u64; 7],
    /// Integrated measurements that carried no information (nothing updated).
    pub no_information: u64,
    pub cells_updated: u64,
}

impl Stats {
    pub fn skipped_total(&self) -> u64 {
        self.skipped.iter().sum()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Algorithm {
    Thesis(ThesisParams),
    Bayes(BayesParams),
}

impl Algorithm {
    pub fn name(&self) -> &'static str {
        match self {
            Algorithm::Thesis(_) => "thesis",
            Algorithm::Bayes(_) => "bayes",
        }
    }
    pub fn interp(&self) -> &InterpretParams {
        match self {
            Algorithm::Thesis(p) => &p.interp,
            Algorithm::Bayes(p) => &p.interp,
        }
    }
}

/// Range axes of a batch: one shared by all rows, or one per row.
#[derive(Clone, Copy, Debug)]
pub enum RangeAxes<'a> {
    Shared(&'a [f64]),
    PerRow(&'a [f64]),
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BatchCounts {
    pub integrated: u64,
    pub skipped: u64,
    pub cells_updated: u64,
}

pub struct Mapper {
    grid: TileGrid,
    algo: Algorithm,
    stats: Stats,
    scratch: Scratch,
    interp: Interpreted,
    p_min_table: Vec<f32>,
    w_range: Vec<f32>,
    bins: BinTables,
    simd_cap: u8,
}

/// Direction bins a beam can fall into, resolved with cross products instead
/// of atan2 per cell: bin = first + number of bin boundaries left of the cell.
struct DirBins {
    bounds: [(f32, f32); 32],
    n_bounds: usize,
    /// bits[c]: the mask bit of the bin c boundaries past the first.
    bits: [u16; 33],
    /// The first bin and the number of bins (bit of c = 1 << ((first + c) mod k), mod 16).
    first: u32,
    k: u32,
}

impl DirBins {
    fn new(bearing_rad: f64, half_rad: f64, k: u32) -> Self {
        let tau = std::f64::consts::TAU;
        let bin_w = tau / k as f64;
        let a0 = (bearing_rad - half_rad).rem_euclid(tau);
        let first = ((a0 / bin_w).floor() as u32).min(k - 1);
        let mut bounds = [(0.0f32, 0.0f32); 32];
        let mut n_bounds = 0;
        let mut m = first + 1;
        while (m as f64) * bin_w < a0 + 2.0 * half_rad && n_bounds < 32 {
            let a = m as f64 * bin_w;
            bounds[n_bounds] = (a.cos() as f32, a.sin() as f32);
            n_bounds += 1;
            m += 1;
        }
        let mut bits = [0u16; 33];
        for (c, b) in bits.iter_mut().enumerate() {
            *b = 1u16.wrapping_shl((first + c as u32) % k);
        }
        DirBins { bounds, n_bounds, bits, first, k }
    }
}

/// Per-measurement constants of the cell loop.
struct Beam<'a> {
    sx: f64,
    rho0: f32,
    inv_step: f32,
    last: usize,
    line: bool,
    ux: f32,
    uy: f32,
    inv_k: f32,
    it: &'a Interpreted,
}

impl Beam<'_> {
    /// Interpolated bin of a cell centre at (dx, dy), distance `dist`.
    #[inline(always)]
    fn bin(&self, dx: f32, dy: f32, dist: f32) -> usize {
        let s = if self.line { (self.ux * dx + self.uy * dy) * self.inv_k } else { dist };
        let j = ((s - self.rho0) * self.inv_step + 0.5) as i64;
        j.clamp(0, self.last as i64) as usize
    }
}

/// Visits the beam as chunks of one row inside one tile: `chunk(tile, offset,
/// len, dx0, dy)` with cell k at offset + k and dx = dx0 + k·res (len ≤ 64).
/// Returns cells visited.
fn sweep(
    grid: &mut TileGrid,
    sector: &Sector,
    beam_sx: f64,
    mut chunk: impl FnMut(&mut Tile, usize, usize, f32, f32),
) -> u64 {
    let res = grid.resolution_m;
    let mut count = 0u64;
    sector.for_each_span(res, |row, c0, c1, dy| {
        let dy = dy as f32;
        let mut c = c0;
        while c <= c1 {
            let end = c1.min(c | ((1 << TILE_SHIFT) - 1));
            let (tile, off) = grid.span_mut(row, c, end);
            let dx0 = ((c as f64 + 0.5) * res - beam_sx) as f32;
            let len = (end - c + 1) as usize;
            chunk(tile, off, len, dx0, dy);
            count += len as u64;
            c = end + 1;
        }
    });
    count
}

const CHUNK: usize = 1 << TILE_SHIFT; // cells per tile row

impl Mapper {
    pub fn new(resolution_m: f64, algo: Algorithm) -> Result<Self, String> {
        if !(resolution_m.is_finite() && (1e-3..=10.0).contains(&resolution_m)) {
            return Err(format!("resolution_m: {resolution_m} is invalid (expected 0.001 … 10)"));
        }
        let p_min_table = match &algo {
            Algorithm::Thesis(p) => p.p_min_table(),
            Algorithm::Bayes(_) => vec![],
        };
        // bayes keeps log-odds in the value layer: unknown = 0.
        let p_init = match &algo {
            Algorithm::Thesis(_) => crate::tiles::P_UNKNOWN,
            Algorithm::Bayes(_) => 0.0,
        };
        Ok(Mapper {
            grid: TileGrid::new(resolution_m, p_init),
            algo,
            stats: Stats::default(),
            scratch: Scratch::default(),
            interp: Interpreted::default(),
            p_min_table,
            w_range: Vec::new(),
            bins: BinTables::default(),
            simd_cap: 2,
        })
    }

    /// Cap the build of the thesis cell kernel: 0 portable (baseline x86-64,
    /// other targets), 1 AVX2, 2 AVX-512 (default: the best the CPU has). For
    /// tests and comparisons; the results are the same.
    pub fn set_simd_cap(&mut self, cap: u8) {
        self.simd_cap = cap;
    }

    pub fn algorithm(&self) -> &Algorithm {
        &self.algo
    }
    pub fn resolution_m(&self) -> f64 {
        self.grid.resolution_m
    }
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
    pub fn grid(&self) -> &TileGrid {
        &self.grid
    }
    /// Dense layers; `p` is always p(O) (bayes log-odds are converted).
    pub fn export(&self) -> DenseMap {
        let mut m = self.grid.export();
        if let Algorithm::Bayes(_) = self.algo {
            for v in m.p.iter_mut() {
                *v = 1.0 / (1.0 + (-*v).exp());
            }
        }
        m
    }
    /// Layer bytes one cell update reads, as the cell kernel does it:
    /// thesis: p, normal_x, normal_y, a_max (normal and weight), p_min (the
    /// clamp) and dir_mask (the check for a new direction bin); bayes: p
    /// (cells whose bin carries information; the others are not touched).
    pub fn bytes_read_per_cell_update(&self) -> usize {
        match self.algo {
            Algorithm::Thesis(_) => {
                thesis_cell_state_bytes() + cell_bytes(|t| &*t.p_min) + cell_bytes(|t| &*t.dir_mask)
            }
            Algorithm::Bayes(_) => cell_bytes(|t| &*t.p),
        }
    }

    /// Layer bytes one cell update writes: thesis: p, normal_x, normal_y and
    /// a_max (stored back unchanged where no normal is set: the kernel has
    /// no branch there) and known; dir_mask and p_min only when the cell sees a
    /// direction bin for the first time (rare once a place has been seen from
    /// there), not counted. bayes: p and known.
    pub fn bytes_written_per_cell_update(&self) -> usize {
        match self.algo {
            Algorithm::Thesis(_) => thesis_cell_state_bytes() + cell_bytes(|t| &*t.known),
            Algorithm::Bayes(_) => cell_bytes(|t| &*t.p) + cell_bytes(|t| &*t.known),
        }
    }

    /// Bytes of memory traffic per cell update, counted like a copy bandwidth
    /// (STREAM: bytes read + bytes written): thesis 22 + 17 = 39, bayes 4 + 5.
    pub fn bytes_touched_per_cell_update(&self) -> usize {
        self.bytes_read_per_cell_update() + self.bytes_written_per_cell_update()
    }

    pub fn validate(m: &Measurement) -> Result<(), SkipReason> {
        let [x, y, z] = m.sensor_xyz_m;
        if !(x.is_finite() && y.is_finite() && z.is_finite() && m.bearing_rad.is_finite()) {
            return Err(SkipReason::NonFinitePose);
        }
        if x.abs() > MAX_ABS_POSITION_M || y.abs() > MAX_ABS_POSITION_M {
            return Err(SkipReason::PoseOutOfRange);
        }
        if !(m.beamwidth_rad > 0.0 && m.beamwidth_rad < std::f64::consts::PI) {
            return Err(SkipReason::BadBeamwidth);
        }
        if m.range_m.len() != m.profile.len() {
            return Err(SkipReason::LengthMismatch);
        }
        if m.range_m.len() < 2 {
            return Err(SkipReason::TooShort);
        }
        if !m.range_m.iter().all(|r| r.is_finite()) || m.range_m.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(SkipReason::RangeAxisNotIncreasing);
        }
        if !m.profile.iter().all(|a| a.is_finite()) {
            return Err(SkipReason::NonFiniteProfile);
        }
        Ok(())
    }

    /// Integrate one measurement; returns the cells updated, or why it was skipped.
    pub fn integrate(&mut self, m: &Measurement) -> Result<u64, SkipReason> {
        if let Err(r) = Self::validate(m) {
            self.stats.skipped[r as usize] += 1;
            return Err(r);
        }
        self.stats.integrated += 1;
        let res = self.grid.resolution_m;
        let (ip, model) = match &self.algo {
            Algorithm::Thesis(p) => (&p.interp, p.model),
            Algorithm::Bayes(p) => (&p.interp, SensorModel::default()),
        };
        let step = ip.interp_step_m.unwrap_or(res);
        interpret(m.range_m, m.profile, ip, &model, step, &mut self.scratch, &mut self.interp);
        if self.interp.is_empty() {
            self.stats.no_information += 1;
            return Ok(0);
        }
        let n = self.interp.len();
        let rho0 = self.interp.rho0_m;
        let sector = Sector::new(
            m.sensor_xyz_m[0],
            m.sensor_xyz_m[1],
            m.bearing_rad,
            m.beamwidth_rad,
            rho0 - 0.5 * step,
            rho0 + (n as f64 - 0.5) * step,
            ip.arc,
        );
        let beam = Beam {
            sx: m.sensor_xyz_m[0],
            rho0: rho0 as f32,
            inv_step: (1.0 / step) as f32,
            last: n - 1,
            line: ip.arc == ArcMode::Line,
            ux: sector.ux as f32,
            uy: sector.uy as f32,
            inv_k: (1.0 / sector.chord_k) as f32,
            it: &self.interp,
        };
        let cells = match &self.algo {
            Algorithm::Thesis(p) => {
                self.w_range.clear();
                self.w_range.extend((0..n).map(|j| p.range_weight(rho0 + j as f64 * step).clamp(0.0, 1.0) as f32));
                self.bins.fill(&self.interp, &self.w_range);
                let dirs = DirBins::new(m.bearing_rad, sector.half_width_rad, p.direction_bins);
                sweep_thesis(&mut self.grid, &sector, &beam, &self.bins, &dirs, &self.p_min_table, p, self.simd_cap)
            }
            Algorithm::Bayes(p) => sweep_bayes(&mut self.grid, &sector, &beam, p),
        };
        self.stats.cells_updated += cells;
        Ok(cells)
    }

    /// Integrate n measurements: `sensor_xyz_m`, `bearing_rad`, `beamwidth_rad`
    /// of length n, `profiles` n × n_bins row-major.
    pub fn integrate_batch(
        &mut self,
        sensor_xyz_m: &[[f64; 3]],
        bearing_rad: &[f64],
        beamwidth_rad: &[f64],
        range_m: RangeAxes,
        profiles: &[f32],
        n_bins: usize,
    ) -> Result<BatchCounts, String> {
        let n = sensor_xyz_m.len();
        if bearing_rad.len() != n || beamwidth_rad.len() != n {
            return Err(format!(
                "bearing_rad/beamwidth_rad: lengths {}/{} are invalid (expected {n} = len(sensor_xyz_m))",
                bearing_rad.len(),
                beamwidth_rad.len()
            ));
        }
        if profiles.len() != n * n_bins {
            return Err(format!("profiles: {} values is invalid (expected {n} × {n_bins})", profiles.len()));
        }
        match range_m {
            RangeAxes::Shared(r) if r.len() != n_bins => {
                return Err(format!("range_m: length {} is invalid (expected {n_bins} = profile bins)", r.len()))
            }
            RangeAxes::PerRow(r) if r.len() != n * n_bins => {
                return Err(format!("range_m: {} values is invalid (expected {n} × {n_bins})", r.len()))
            }
            _ => {}
        }
        let mut counts = BatchCounts::default();
        for i in 0..n {
            let range = match range_m {
                RangeAxes::Shared(r) => r,
                RangeAxes::PerRow(r) => &r[i * n_bins..(i + 1) * n_bins],
            };
            let m = Measurement {
                sensor_xyz_m: sensor_xyz_m[i],
                bearing_rad: bearing_rad[i],
                beamwidth_rad: beamwidth_rad[i],
                range_m: range,
                profile: &profiles[i * n_bins..(i + 1) * n_bins],
            };
            match self.integrate(&m) {
                Ok(c) => {
                    counts.integrated += 1;
                    counts.cells_updated += c;
                }
                Err(_) => counts.skipped += 1,
            }
        }
        Ok(counts)
    }

    /// Layers of the cell containing world (x, y), if its tile exists.
    pub fn cell_at(&self, x_m: f64, y_m: f64) -> Option<CellView> {
        let res = self.grid.resolution_m;
        let col = (x_m / res).floor() as i32;
        let row = (y_m / res).floor() as i32;
        let t = self.grid.tile(col >> TILE_SHIFT, row >> TILE_SHIFT)?;
        let i = ((row & 63) as usize) * 64 + (col & 63) as usize;
        let p = match self.algo {
            Algorithm::Thesis(_) => t.p[i],
            Algorithm::Bayes(_) => 1.0 / (1.0 + (-t.p[i]).exp()),
        };
        Some(CellView {
            p,
            normal: (t.normal_x[i], t.normal_y[i]),
            a_max: t.a_max[i],
            dir_mask: t.dir_mask[i],
            p_min: t.p_min[i],
            known: t.known[i] != 0,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellView {
    pub p: f32,
    pub normal: (f32, f32),
    pub a_max: f32,
    pub dir_mask: u16,
    pub p_min: f32,
    pub known: bool,
}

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
    rho0: f32,
    inv_step: f32,
    last: usize,
    line: bool,
    ux: f32,
    uy: f32,
    inv_k: f32,
    bins: &'a BinTables,
    dirs: &'a DirBins,
    p_min_table: &'a [f32],
    exponent: i32,
    p_max: f32,
}

/// Scratch of one tile-row chunk (64 cells), struct of arrays.
struct ChunkScratch {
    inv_d: [f32; CHUNK],
    j: [i32; CHUNK],
    q: [f32; CHUNK],
    amp: [f32; CHUNK],
    wr: [f32; CHUNK],
    p_new: [f32; CHUNK],
    w: [f32; CHUNK],
    /// Direction bit of each cell (0 past the chunk).
    bit: [u16; CHUNK],
    side: [u32; CHUNK],
}

impl ChunkScratch {
    fn new() -> Box<Self> {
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
fn gather_scalar(c: &ThesisCtx, s: &mut ChunkScratch, n8: usize) {
    let n = c.last + 1;
    let (tq, ta, tw) = (&c.bins.q[..n], &c.bins.amp[..n], &c.bins.wr[..n]);
    for k in 0..n8 {
        let j = (s.j[k] as usize).min(c.last);
        s.q[k] = tq[j];
        s.amp[k] = ta[j];
        s.wr[k] = tw[j];
    }
}

/// dx of lane k of a chunk: the same expression everywhere, so that the
/// per-lane and the per-range direction decisions agree.
#[inline(always)]
fn lane_dx(dx0: f32, k: usize, res: f32) -> f32 {
    dx0 + LANE[k] * res
}

/// 2^x for an integer 0 ≤ x < 31 through the float exponent: a constant shift
/// and a float → int conversion, so it vectorizes on SSE2 too (which has no
/// per-lane variable shift).
#[inline(always)]
fn pow2_u32(x: u32) -> u32 {
    let f = f32::from_bits((x + 127) << 23);
    // SAFETY: f = 2^x ≤ 2^30 is an exact integer within i32.
    (unsafe { f.to_int_unchecked::<i32>() }) as u32
}

/// The direction bit (5.1.2) of the cells of a chunk: bin = first + the
/// boundaries left of the cell (cross product ≥ 0). Along a row the cross
/// product with a boundary is monotone in the lane (as computed in f32 too),
/// so when every boundary gives the same answer at both ends of the chunk,
/// all its cells share one bit: returned. Otherwise (a boundary ray crosses
/// the chunk) the bits are made per lane into `s.bit[..n8]` (0 for lanes
/// len..n8) and None is returned.
#[inline(always)]
fn direction_bits(
    dirs: &DirBins,
    dx0: f32,
    dy: f32,
    res: f32,
    len: usize,
    n8: usize,
    s: &mut ChunkScratch,
) -> Option<u16> {
    let left = |b: (f32, f32), k: usize| b.0 * dy - b.1 * lane_dx(dx0, k, res) >= 0.0;
    let bounds = &dirs.bounds[..dirs.n_bounds];
    let mut side0 = 0usize;
    let mut uniform = true;
    for &b in bounds {
        let at0 = left(b, 0);
        side0 += at0 as usize;
        uniform &= left(b, len - 1) == at0;
    }
    if uniform {
        return Some(dirs.bits[side0.min(32)]);
    }
    let bitv = &mut s.bit;
    if dirs.n_bounds < dirs.k as usize {
        // first + count < 2k: the bin is first + count, less k past the last bin.
        let side = &mut s.side[..n8];
        side.fill(dirs.first);
        for &(bx, by) in bounds {
            let bxdy = bx * dy;
            for k in 0..n8 {
                side[k] += (bxdy - by * lane_dx(dx0, k, res) >= 0.0) as u32;
            }
        }
        let kb = dirs.k;
        for k in 0..n8 {
            let x = side[k];
            let x = if x >= kb { x - kb } else { x };
            bitv[k] = pow2_u32(x & 15) as u16;
        }
    } else {
        for k in 0..len {
            let n = bounds.iter().filter(|&&b| left(b, k)).count();
            bitv[k] = dirs.bits[n.min(32)];
        }
    }
    bitv[len..n8].fill(0);
    None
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
fn thesis_chunk(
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
    let lastf = c.last as f32;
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
        let r = if c.line { (c.ux * dx + c.uy * dy) * c.inv_k } else { d };
        let jf = ((r - c.rho0) * c.inv_step + 0.5).max(0.0).min(lastf);
        // SAFETY: jf ∈ [0, last] (clamped above; r is finite), so it fits i32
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
    debug_assert!(t.q.len() == c.last + 1 + BIN_PAD && t.amp.len() == t.q.len() && t.wr.len() == t.q.len());
    let (tq, ta, tw) = (t.q.as_ptr(), t.amp.as_ptr(), t.wr.as_ptr());
    let last = c.last as i32;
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

fn thesis_chunk_base(t: &mut Tile, off: usize, len: usize, dx0: f32, dy: f32, c: &ThesisCtx, s: &mut ChunkScratch) {
    thesis_chunk(t, off, len, dx0, dy, c, s, gather_scalar)
}

/// Which build of the cell kernel may run: 0 portable, 1 AVX2, 2 AVX-512
/// (checked once; the results are the same: no fused multiply-adds are used).
/// `RADARMAP_SIMD=portable|avx2` caps it.
fn simd_level() -> u8 {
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

/// Thesis 5.5: normal estimate, weight (eq. 5.5), update (5.4, 5.6), then the
/// confidence bound (5.1.2).
#[allow(clippy::too_many_arguments)]
fn sweep_thesis(
    grid: &mut TileGrid,
    sector: &Sector,
    beam: &Beam,
    bins: &BinTables,
    dirs: &DirBins,
    p_min_table: &[f32],
    p: &ThesisParams,
    simd_cap: u8,
) -> u64 {
    let ctx = ThesisCtx {
        res: sector_res(grid),
        rho0: beam.rho0,
        inv_step: beam.inv_step,
        last: beam.last,
        line: beam.line,
        ux: beam.ux,
        uy: beam.uy,
        inv_k: beam.inv_k,
        bins,
        dirs,
        p_min_table,
        exponent: p.normal_exponent,
        p_max: p.p_max,
    };
    let mut scratch = ChunkScratch::new();
    let level = simd_cap.min(simd_level());
    sweep(grid, sector, beam.sx, |t, off, len, dx0, dy| {
        #[cfg(target_arch = "x86_64")]
        match level {
            // SAFETY: the CPU has the features (checked in simd_level).
            2 => return unsafe { thesis_chunk_avx512(t, off, len, dx0, dy, &ctx, &mut scratch) },
            1 => return unsafe { thesis_chunk_avx2(t, off, len, dx0, dy, &ctx, &mut scratch) },
            _ => {}
        }
        let _ = level;
        thesis_chunk_base(t, off, len, dx0, dy, &ctx, &mut scratch)
    })
}

fn sector_res(grid: &TileGrid) -> f32 {
    grid.resolution_m as f32
}

/// Log-odds occupancy filter with a binary inverse sensor model. The value
/// layer holds log-odds l for this algorithm (0 = unknown); `export` converts.
fn sweep_bayes(grid: &mut TileGrid, sector: &Sector, beam: &Beam, p: &BayesParams) -> u64 {
    let it = beam.it;
    let (l_occ, l_free, l_min, l_max) = (p.l_occ, p.l_free, p.l_min, p.l_max);
    let res = sector_res(grid);
    sweep(grid, sector, beam.sx, |t, off, len, dx0, dy| {
        for k in 0..len {
            let i = (off + k) & (TILE_CELLS - 1);
            let dx = dx0 + k as f32 * res;
            let dist = (dx * dx + dy * dy).sqrt();
            let j = beam.bin(dx, dy, dist);
            let (p_occ, p_free) = (it.p_occ[j], it.p_free[j]);
            if p_occ == p_free {
                continue;
            }
            let l_meas = if p_occ > p_free { l_occ } else { l_free };
            t.p[i] = (t.p[i] + l_meas).clamp(l_min, l_max);
            t.known[i] = 1;
        }
    })
}

/// Bytes of the layers the thesis kernel both reads and writes back per cell:
/// p, normal_x, normal_y and a_max.
fn thesis_cell_state_bytes() -> usize {
    cell_bytes(|t| &*t.p) + cell_bytes(|t| &*t.normal_x) + cell_bytes(|t| &*t.normal_y) + cell_bytes(|t| &*t.a_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Read + written bytes of a cell update, STREAM-style (see the Performance
    /// section of docs/mapper.md): the layers `thesis_chunk` and `sweep_bayes` touch.
    #[test]
    fn bytes_per_cell_update_count_reads_and_writes() {
        let thesis = Mapper::new(0.05, Algorithm::Thesis(ThesisParams::default())).unwrap();
        assert_eq!(thesis.bytes_read_per_cell_update(), 4 * 5 + 2);
        assert_eq!(thesis.bytes_written_per_cell_update(), 4 * 4 + 1);
        assert_eq!(thesis.bytes_touched_per_cell_update(), 39);
        let bayes = Mapper::new(0.05, Algorithm::Bayes(BayesParams::default())).unwrap();
        assert_eq!((bayes.bytes_read_per_cell_update(), bayes.bytes_written_per_cell_update()), (4, 5));
    }
}
