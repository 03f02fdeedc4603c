//! `arc-carving`: evidence of reflectors, kept per wall orientation, carved by
//! the free space other views have seen (docs/mapper.md).
//!
//! A detection at range r says: nothing reflective in the beam closer than r,
//! and a surface tangent to the arc of radius r somewhere in the beam. The first
//! half is free-space evidence for every cell in front of the arc; the second
//! is reflector evidence on the arc, weighted by the two-way beam pattern and
//! the range likelihood of the detection's σ.
//!
//! A radar sees a flat wall only near normal incidence, so evidence is kept per
//! *orientation* of the line of sight (ORIENTATION_BINS bins over 180°, finer
//! than the 26° visibility angle): a view only tests for reflectors that face
//! it. Reflector evidence on a cell is weighed against the free-space evidence
//! of the same orientations; a wall seen perpendicularly once and then swept
//! at grazing incidence many times keeps its hits (the grazing views test
//! other orientations) — the thesis's confidence limiting, in this form. The
//! arc of one view is carved by the views that look through its cells along
//! nearly the same line, as a moving, sweeping sensor provides.

// Index loops are deliberate in the cell loop (parallel arrays); negated
// comparisons are deliberate so that NaN fails the check.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use std::collections::HashMap;

use crate::fastmath;
use crate::params::{ArcMode, NoTarget, ParamValue};
use crate::sector::Sector;
use crate::tiles::{key, KeyHasher, TileMap, TILE_CELLS, TILE_SHIFT, TILE_SIZE};

/// Orientation bins over 180° (22.5° each: finer than the wall visibility angle).
pub const ORIENTATION_BINS: usize = 8;
const TILE_MASK: i32 = TILE_SIZE as i32 - 1;

/// Named parameters of `arc-carving` (docs/mapper.md lists units and reasons).
#[derive(Clone, Debug, PartialEq)]
pub struct CarvingParams {
    /// Half-width of a detection's reflector band and the gap left before it
    /// by the free space, in its range standard deviations.
    pub band_sigma: f64,
    /// Free-space weight of the cells between two detections (the beam went on
    /// past the first, partly): 0 = no update there.
    pub behind_free_weight: f64,
    /// Reflector weight of the detections behind the first (seen through or
    /// past something: glass, a partial occluder, or a multipath ghost).
    pub behind_hit_weight: f64,
    /// Reflector evidence (in full views, over the ±1 orientation bins) that
    /// makes a cell a mapped reflector that occludes what is behind it.
    pub solid_hits: f64,
    /// Weight of a later echo on cells behind a mapped reflector (a mirror
    /// ghost, or a return through it): 0 = explained away.
    pub occluded_weight: f64,
    /// Share each echo's evidence along its arc in proportion to the cells'
    /// current reflector belief (else by beam pattern and range only).
    pub share_by_belief: bool,
    /// 2: the looks are kept and `refine` replays them against the finished
    /// map, so every echo is shared by the final belief and tested against
    /// the final occluders (one EM iteration); 1: online only.
    pub passes: u32,
    /// A measurement without detections: free out to r_max, or no update.
    pub no_target: NoTarget,
}

impl Default for CarvingParams {
    fn default() -> Self {
        CarvingParams {
            band_sigma: 3.0,
            behind_free_weight: 0.0,
            behind_hit_weight: 1.0,
            solid_hits: 2.0,
            occluded_weight: 0.0,
            share_by_belief: true,
            passes: 1,
            no_target: NoTarget::Free,
        }
    }
}

pub const CARVING_KEYS: &[&str] = &[
    "band_sigma",
    "behind_free_weight",
    "behind_hit_weight",
    "solid_hits",
    "occluded_weight",
    "share_by_belief",
    "passes",
    "no_target",
];

impl CarvingParams {
    pub fn set(&mut self, name: &str, v: &ParamValue) -> Result<(), String> {
        let num = |lo: f64, hi: f64, what: &str| -> Result<f64, String> {
            match v {
                ParamValue::Num(x) if x.is_finite() && *x >= lo && *x <= hi => Ok(*x),
                _ => Err(format!("{name}: {v} is invalid (expected {what})")),
            }
        };
        match name {
            "band_sigma" => self.band_sigma = num(0.5, 10.0, "a number of standard deviations, 0.5 … 10")?,
            "behind_free_weight" => self.behind_free_weight = num(0.0, 1.0, "a weight in 0 … 1")?,
            "behind_hit_weight" => self.behind_hit_weight = num(0.0, 1.0, "a weight in 0 … 1")?,
            "solid_hits" => self.solid_hits = num(0.1, 1000.0, "a number of views, 0.1 … 1000")?,
            "occluded_weight" => self.occluded_weight = num(0.0, 1.0, "a weight in 0 … 1")?,
            "passes" => {
                self.passes = match v {
                    ParamValue::Num(x) if *x == 1.0 || *x == 2.0 => *x as u32,
                    _ => return Err(format!("passes: {v} is invalid (expected 1 or 2)")),
                }
            }
            "share_by_belief" => {
                self.share_by_belief = match v {
                    ParamValue::Num(x) if *x == 0.0 || *x == 1.0 => *x == 1.0,
                    ParamValue::Text(t) if t == "true" || t == "false" => t == "true",
                    _ => return Err(format!("share_by_belief: {v} is invalid (expected true or false)")),
                }
            }
            "no_target" => {
                self.no_target = match v {
                    ParamValue::Text(s) if s == "free" => NoTarget::Free,
                    ParamValue::Text(s) if s == "ignore" => NoTarget::Ignore,
                    _ => return Err(format!("no_target: {v} is invalid (expected one of free, ignore)")),
                }
            }
            _ => return Err(format!("parameter: '{name}' is unknown (expected one of {})", CARVING_KEYS.join(", "))),
        }
        Ok(())
    }

    pub fn pairs(&self) -> Vec<(&'static str, ParamValue)> {
        let nt = match self.no_target {
            NoTarget::Free => "free",
            NoTarget::Ignore => "ignore",
        };
        vec![
            ("band_sigma", ParamValue::Num(self.band_sigma)),
            ("behind_free_weight", ParamValue::Num(self.behind_free_weight)),
            ("behind_hit_weight", ParamValue::Num(self.behind_hit_weight)),
            ("solid_hits", ParamValue::Num(self.solid_hits)),
            ("occluded_weight", ParamValue::Num(self.occluded_weight)),
            ("share_by_belief", ParamValue::Num(if self.share_by_belief { 1.0 } else { 0.0 })),
            ("passes", ParamValue::Num(self.passes as f64)),
            ("no_target", ParamValue::Text(nt.into())),
        ]
    }
}

/// One detection as the mapper needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Echo {
    pub range_m: f64,
    pub sigma_m: f64,
    /// Reflector weight of this echo (1 = a full view's evidence).
    pub weight: f64,
}

/// One measurement: where the beam was and what it found, nearest first.
#[derive(Clone, Copy, Debug)]
pub struct Look<'a> {
    pub sensor_xy_m: (f64, f64),
    pub bearing_rad: f64,
    pub beamwidth_rad: f64,
    /// Range searched by the detector: cells closer than `min_range_m` are never
    /// tested, nothing beyond `max_range_m` is claimed free.
    pub min_range_m: f64,
    pub max_range_m: f64,
    pub echoes: &'a [Echo],
}

/// Per-orientation reflector (hit) and free-space evidence of 64 × 64 cells,
/// orientation-major: a beam's cells share one or two orientations, so a span
/// of cells touches contiguous memory.
struct EvidenceTile {
    hit: Box<[[f32; TILE_CELLS]; ORIENTATION_BINS]>,
    free: Box<[[f32; TILE_CELLS]; ORIENTATION_BINS]>,
    /// 1 once the cell is a mapped reflector (occludes later echoes behind it).
    solid: Box<[u8; TILE_CELLS]>,
}

impl EvidenceTile {
    fn new() -> Self {
        EvidenceTile {
            solid: Box::new([0u8; TILE_CELLS]),
            hit: vec![[0.0; TILE_CELLS]; ORIENTATION_BINS].into_boxed_slice().try_into().unwrap(),
            free: vec![[0.0; TILE_CELLS]; ORIENTATION_BINS].into_boxed_slice().try_into().unwrap(),
        }
    }
}

/// The evidence layers over the bounding box of touched cells, `[row][col][bin]`.
pub struct EvidenceMap {
    pub col_min: i32,
    pub row_min: i32,
    pub cols: usize,
    pub rows: usize,
    pub hit: Vec<f32>,
    pub free: Vec<f32>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CarvingStats {
    pub integrated: u64,
    pub no_information: u64,
    pub skipped: u64,
    pub cells_updated: u64,
}

/// What one cell loop adds: hit (reflector) or free evidence.
#[derive(Clone, Copy)]
enum Paint {
    Free {
        weight: f32,
    },
    /// Collects the arc's cells (into `CarvingMapper::arc`) with the evidence
    /// the beam pattern and the range density give them and their current
    /// belief; `add_arc` then adds it.
    Hit {
        range_m: f32,
        inv_two_var: f32,
        weight: f32,
        occlusion: Option<Occlusion>,
    },
}

/// Adds `weight · G²` to a run of cells of one row and one orientation. The
/// one place where the map's free space is written; with AVX2 + FMA where the
/// CPU has them (8 cells per instruction), else the portable loop.
fn add_free_run(lane: &mut [f32], beam: &BeamShape, dx0: f32, step: f32, dy: f32, weight: f32) {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { add_free_run_avx2(lane, beam, dx0, step, dy, weight) };
            return;
        }
    }
    add_free_run_portable(lane, beam, dx0, step, dy, weight);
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

/// ⌊x⌋ without a libm call.
#[inline(always)]
fn floor_i32(x: f64) -> i32 {
    let t = x as i32;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// A mirror image this close to the sensor is the robot's own double bounce.
const ROBOT_RADIUS_M: f64 = 0.5;

/// Rays across the beam for the occlusion test of later echoes.
const OCCLUSION_RAYS: usize = 9;

/// Range of the first mapped reflector along each of OCCLUSION_RAYS rays
/// spread evenly over the beam (∞ where the ray is clear).
#[derive(Clone, Copy)]
struct Occlusion {
    range_m: [f32; OCCLUSION_RAYS],
    /// The occluder's normal axis (its best orientation bin's centre, rad mod π).
    normal_rad: [f32; OCCLUSION_RAYS],
    /// Weight of the current echo's cells behind the occluder, per ray.
    weight: [f32; OCCLUSION_RAYS],
    /// Ray index per unit of sin(off-boresight angle).
    rays_per_sin: f32,
}

impl Occlusion {
    /// The angles (rad from the boresight, counter-clockwise) of the rays
    /// whose cells from `lo_m` on can get weight — None when none can. A
    /// ray's cells are those whose nearest ray it is (see `factor`); the
    /// wedge is widened by one cell at `lo_m` so that no such cell is missed.
    fn visible_wedge(&self, lo_m: f64, margin_m: f64, half_width_rad: f64) -> Option<(f64, f64)> {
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

    #[inline(always)]
    fn factor(&self, s: f32, d: f32, margin_m: f32) -> f32 {
        let k = (floor_i32((-s * self.rays_per_sin + 0.5 * OCCLUSION_RAYS as f32) as f64))
            .clamp(0, OCCLUSION_RAYS as i32 - 1) as usize;
        if d > self.range_m[k] + margin_m {
            self.weight[k]
        } else {
            1.0
        }
    }
}

/// A look as kept for `refine` (its echoes are a range of `kept_echoes`).
#[derive(Clone, Copy)]
struct KeptLook {
    sensor_xy_m: (f64, f64),
    bearing_rad: f64,
    beamwidth_rad: f64,
    min_range_m: f64,
    max_range_m: f64,
    echoes: (usize, usize),
}

/// A finished map's evidence, read while the looks are replayed.
struct Belief {
    tiles: Vec<EvidenceTile>,
    index: TileMap,
}

/// One cell of an echo's reflector band, with what it is to receive.
#[derive(Clone, Copy)]
struct ArcCell {
    tile: u32,
    cell: u16,
    bin: u8,
    /// Evidence from the beam pattern and the range density.
    base: f32,
    /// The cell's belief at this orientation before the echo.
    q: f32,
    /// Reflector and free evidence of the ±1 orientations before the echo.
    h3: f32,
    f3: f32,
}

/// The beam's pattern and orientation bins as seen from a cell offset (dx, dy).
#[derive(Clone, Copy)]
struct BeamShape {
    ux: f32,
    uy: f32,
    /// G²(φ) = 2^(−gain_k φ²): a Gaussian beam, −3 dB one way at ±beamwidth/2.
    gain_k: f32,
    bins_per_rad: f32,
    /// Boresight bearing mod π.
    bearing: f32,
}

impl BeamShape {
    fn new(bearing_rad: f64, beamwidth_rad: f64) -> Self {
        let h = 0.5 * beamwidth_rad;
        BeamShape {
            ux: bearing_rad.cos() as f32,
            uy: bearing_rad.sin() as f32,
            gain_k: (2.0 / (h * h)) as f32,
            bins_per_rad: (ORIENTATION_BINS as f64 / std::f64::consts::PI) as f32,
            bearing: bearing_rad.rem_euclid(std::f64::consts::PI) as f32,
        }
    }

    /// sin of the angle from the boresight to the cell (positive clockwise).
    #[inline(always)]
    fn sin_off(&self, dx: f32, dy: f32, d: f32) -> f32 {
        (dx * self.uy - dy * self.ux) / d
    }

    /// Two-way power gain towards the cell; φ² ≈ s²(1 + s²/3) from s = sin φ
    /// (no square root needed).
    #[inline(always)]
    fn gain(&self, dx: f32, dy: f32) -> f32 {
        let cross = dx * self.uy - dy * self.ux;
        let s2 = cross * cross / (dx * dx + dy * dy).max(1e-12);
        fastmath::exp2(-self.gain_k * s2 * (1.0 + s2 * (1.0 / 3.0)))
    }

    /// End (exclusive) of the run of cells k0.. of a row chunk of n cells that
    /// share orientation bin `b` (binary search: the bin is monotone along a row).
    #[inline]
    fn run_end(&self, dx0: f32, step: f32, dy: f32, k0: usize, n: usize, b: usize) -> usize {
        if self.bin(dx0 + (n - 1) as f32 * step, dy) == b {
            return n;
        }
        let (mut lo, mut hi) = (k0, n - 1); // bin(lo) == b, bin(hi) != b
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.bin(dx0 + mid as f32 * step, dy) == b {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// Orientation bin (mod 180°) of the line of sight to the cell.
    #[inline(always)]
    fn bin(&self, dx: f32, dy: f32) -> usize {
        self.bin_at(dx, dy, (dx * dx + dy * dy).sqrt().max(1e-6))
    }

    /// As [`BeamShape::bin`] with the cell's distance `d` already known.
    #[inline(always)]
    fn bin_at(&self, dx: f32, dy: f32, d: f32) -> usize {
        let s = self.sin_off(dx, dy, d);
        let theta = self.bearing - s * (1.0 + s * s * (1.0 / 6.0));
        let t = theta * self.bins_per_rad;
        let mut b = t as i32; // floor without a libm call (t may be slightly negative)
        if (b as f32) > t {
            b -= 1;
        }
        b.rem_euclid(ORIENTATION_BINS as i32) as usize
    }
}

pub struct CarvingMapper {
    pub resolution_m: f64,
    pub params: CarvingParams,
    tiles: Vec<EvidenceTile>,
    index: TileMap,
    bbox: Option<(i32, i32, i32, i32)>,
    pub stats: CarvingStats,
    /// The cells of the arc being painted (reused allocation).
    arc: Vec<ArcCell>,
    /// Every integrated look (with `passes` 2), its echoes in `kept_echoes`.
    kept: Vec<KeptLook>,
    kept_echoes: Vec<Echo>,
    /// While refining: the finished map the looks are replayed against.
    belief: Option<Belief>,
}

impl CarvingMapper {
    pub fn new(resolution_m: f64, params: CarvingParams) -> Result<Self, String> {
        if !(resolution_m.is_finite() && (0.001..=10.0).contains(&resolution_m)) {
            return Err(format!("resolution_m: {resolution_m} is invalid (expected 0.001 … 10 m)"));
        }
        Ok(CarvingMapper {
            resolution_m,
            params,
            tiles: Vec::new(),
            index: HashMap::with_hasher(std::hash::BuildHasherDefault::<KeyHasher>::default()),
            bbox: None,
            stats: CarvingStats::default(),
            arc: Vec::new(),
            kept: Vec::new(),
            kept_echoes: Vec::new(),
            belief: None,
        })
    }

    /// Why a look cannot be used, if it cannot.
    fn check(look: &Look) -> Option<&'static str> {
        let (x, y) = look.sensor_xy_m;
        if !(x.is_finite() && y.is_finite() && look.bearing_rad.is_finite()) {
            return Some("non_finite_pose");
        }
        if x.abs() > 1e6 || y.abs() > 1e6 {
            return Some("pose_out_of_range");
        }
        if !(look.beamwidth_rad > 0.0 && look.beamwidth_rad < std::f64::consts::PI) {
            return Some("bad_beamwidth");
        }
        if !(look.min_range_m >= 0.0 && look.max_range_m > look.min_range_m && look.max_range_m < 1e4) {
            return Some("bad_range_window");
        }
        if look.echoes.iter().any(|e| {
            !(e.range_m.is_finite() && e.sigma_m.is_finite() && e.sigma_m >= 0.0 && (0.0..=1.0).contains(&e.weight))
        }) {
            return Some("non_finite_echo");
        }
        if look.echoes.windows(2).any(|w| w[1].range_m < w[0].range_m) {
            return Some("echoes_not_sorted");
        }
        None
    }

    /// Integrates one look; returns cells updated, or the reason it was skipped.
    pub fn integrate(&mut self, look: &Look) -> Result<u64, &'static str> {
        if let Some(why) = Self::check(look) {
            self.stats.skipped += 1;
            return Err(why);
        }
        if self.params.passes >= 2 && self.belief.is_none() {
            let start = self.kept_echoes.len();
            self.kept_echoes.extend_from_slice(look.echoes);
            self.kept.push(KeptLook {
                sensor_xy_m: look.sensor_xy_m,
                bearing_rad: look.bearing_rad,
                beamwidth_rad: look.beamwidth_rad,
                min_range_m: look.min_range_m,
                max_range_m: look.max_range_m,
                echoes: (start, self.kept_echoes.len()),
            });
        }
        let echoes: Vec<Echo> = look
            .echoes
            .iter()
            .copied()
            .filter(|e| e.range_m >= look.min_range_m && e.range_m <= look.max_range_m)
            .collect();
        if echoes.is_empty() && self.params.no_target == NoTarget::Ignore {
            self.stats.no_information += 1;
            return Ok(0);
        }
        // A detection's range spread: its own σ (SNR, bandwidth), the range
        // extent of the beam's footprint on a surface across the beam,
        // r·(1/cos h − 1), as a uniform spread (/√12), and the cell size.
        let cell_var = self.resolution_m * self.resolution_m / 12.0;
        let footprint = (1.0 / (0.5 * look.beamwidth_rad).cos() - 1.0) / 12f64.sqrt();
        let sigma = |e: &Echo| {
            let fp = footprint * e.range_m;
            (e.sigma_m * e.sigma_m + fp * fp + cell_var).sqrt()
        };
        let k = self.params.band_sigma;
        let mut cells = 0;
        // Free space up to the first echo's band (or r_max without echoes).
        let free_end = echoes.first().map_or(look.max_range_m, |e| e.range_m - k * sigma(e));
        cells += self.paint(look, look.min_range_m, free_end, Paint::Free { weight: 1.0 }, None);
        let bfw = self.params.behind_free_weight as f32;
        // First mapped reflector along rays across the beam (for echoes behind the first).
        let mut occluders: Option<Occlusion> = None;
        for (i, e) in echoes.iter().enumerate() {
            let s = sigma(e);
            if i > 0 && bfw > 0.0 {
                let prev = &echoes[i - 1];
                let from = prev.range_m + k * sigma(prev);
                cells += self.paint(look, from, e.range_m - k * s, Paint::Free { weight: bfw }, None);
            }
            let weight = (e.weight * if i == 0 { 1.0 } else { self.params.behind_hit_weight }) as f32;
            if weight <= 0.0 {
                continue;
            }
            if i == 1 {
                occluders = Some(self.occlusion(look, echoes[echoes.len() - 1].range_m));
            }
            let occlusion = match (i, occluders) {
                (0, _) | (_, None) => None,
                (_, Some(mut o)) => {
                    o.weight = self.behind_weights(look, &o, e.range_m);
                    Some(o)
                }
            };
            // Evidence per cell ∝ the range density: an echo whose range is
            // uncertain over many cells puts less on each (1 at cell-size σ).
            let weight = weight * (cell_var.sqrt() / s).min(1.0) as f32;
            let (lo, hi) = ((e.range_m - k * s).max(look.min_range_m), e.range_m + k * s);
            // Only the rays not hidden behind a mapped reflector need painting.
            let margin = self.resolution_m;
            let wedge = match occlusion.map(|o| o.visible_wedge(lo, margin, 0.5 * look.beamwidth_rad)) {
                Some(None) => continue, // every ray is behind a mapped reflector with weight 0: nothing to add
                Some(Some(w)) => Some(w),
                None => None,
            };
            let inv_two_var = (0.5 / (s * s)) as f32;
            // Share the echo's evidence out by the arc cells' current belief:
            // where other views already saw a reflector, the echo most likely
            // came from there (the views that agree sharpen the arc).
            // One pass collects the arc's cells with their evidence and belief;
            // the evidence is then added, shared by belief if asked.
            let band = Paint::Hit { range_m: e.range_m as f32, inv_two_var, weight, occlusion };
            cells += self.paint(look, lo, hi, band, wedge);
            self.add_arc(self.params.share_by_belief);
        }
        self.stats.integrated += 1;
        self.stats.cells_updated += cells;
        Ok(cells)
    }

    /// Adds evidence to every cell centre of the beam between two ranges.
    /// `wedge`: only the cells within these angles (rad, counter-clockwise
    /// from the boresight) need visiting; the beam pattern stays the look's.
    fn paint(&mut self, look: &Look, r_lo: f64, r_hi: f64, paint: Paint, wedge: Option<(f64, f64)>) -> u64 {
        if !(r_hi > r_lo) {
            return 0;
        }
        let (sx, sy) = look.sensor_xy_m;
        let (a0, a1) = wedge.unwrap_or((-0.5 * look.beamwidth_rad, 0.5 * look.beamwidth_rad));
        let sector = Sector::new(sx, sy, look.bearing_rad + 0.5 * (a0 + a1), a1 - a0, r_lo, r_hi, ArcMode::Exact);
        let beam = BeamShape::new(look.bearing_rad, look.beamwidth_rad);
        let res = self.resolution_m;
        let margin = res as f32;
        let mut count = 0u64;
        let paint_belief = self.belief.is_some();
        let mut arc = std::mem::take(&mut self.arc);
        arc.clear();
        // While refining, an echo is shared by the finished map's belief.
        let belief = self.belief.take();
        sector.for_each_span(res, |row, c0, c1, dy| {
            let dy = dy as f32;
            let mut col = c0;
            while col <= c1 {
                // Cut the span at tile borders: one tile lookup per chunk.
                let chunk_end = c1.min(col | TILE_MASK);
                let tile_idx = self.tile_index(row, col, chunk_end);
                let prior = belief.as_ref().and_then(|b| {
                    b.index.get(&key(col >> TILE_SHIFT, row >> TILE_SHIFT)).map(|&j| &b.tiles[j as usize])
                });
                let tile = &mut self.tiles[tile_idx as usize];
                let i0 = ((row & TILE_MASK) as usize) * TILE_SIZE + (col & TILE_MASK) as usize;
                let dx0 = ((col as f64 + 0.5) * res - sx) as f32;
                let n = (chunk_end - col + 1) as usize;
                let resf = res as f32;
                match paint {
                    Paint::Free { weight } => {
                        // The line of sight turns monotonically along a row, so the
                        // chunk splits into runs of one orientation (vectorizable).
                        let mut k0 = 0;
                        while k0 < n {
                            let b = beam.bin(dx0 + k0 as f32 * resf, dy);
                            let k1 = beam.run_end(dx0, resf, dy, k0, n, b);
                            let lane = &mut tile.free[b][i0 + k0..i0 + k1];
                            add_free_run(lane, &beam, dx0 + k0 as f32 * resf, resf, dy, weight);
                            k0 = k1;
                        }
                    }
                    Paint::Hit { range_m, inv_two_var, weight, occlusion } => {
                        for k in 0..n {
                            let (dx, i) = (dx0 + k as f32 * resf, i0 + k);
                            let d = (dx * dx + dy * dy).sqrt().max(1e-6);
                            let e = d - range_m;
                            let w = occlusion.map_or(weight, |o| weight * o.factor(beam.sin_off(dx, dy, d), d, margin));
                            if w == 0.0 {
                                continue; // behind a mapped reflector: explained away
                            }
                            let b = beam.bin_at(dx, dy, d);
                            let (l, r) = ((b + ORIENTATION_BINS - 1) % ORIENTATION_BINS, (b + 1) % ORIENTATION_BINS);
                            let base = w * beam.gain(dx, dy) * fastmath::exp(-e * e * inv_two_var);
                            let (h, f) = (&tile.hit, &tile.free);
                            let (h3, f3) = (h[l][i] + h[b][i] + h[r][i], f[l][i] + f[b][i] + f[r][i]);
                            // Laplace estimate of "this cell reflects at this orientation".
                            let q = match (&paint_belief, prior) {
                                (true, Some(t)) => {
                                    let (h, f) = (&t.hit, &t.free);
                                    (h[l][i] + h[b][i] + h[r][i] + 1.0)
                                        / (h[l][i] + h[b][i] + h[r][i] + f[l][i] + f[b][i] + f[r][i] + 2.0)
                                }
                                (true, None) => 0.5, // the finished map never saw this cell
                                _ => (h3 + 1.0) / (h3 + f3 + 2.0),
                            };
                            arc.push(ArcCell { tile: tile_idx, cell: i as u16, bin: b as u8, base, q, h3, f3 });
                        }
                    }
                }
                count += n as u64;
                col = chunk_end + 1;
            }
        });
        self.arc = arc;
        self.belief = belief;
        count
    }

    /// Adds the collected arc's evidence: as painted, or shared by belief
    /// (`norm` keeps the echo's total unchanged).
    fn add_arc(&mut self, share_by_belief: bool) {
        let solid_hits = self.params.solid_hits as f32;
        let (total, believed) =
            self.arc.iter().fold((0f64, 0f64), |(t, b), c| (t + c.base as f64, b + (c.base * c.q) as f64));
        let norm = (share_by_belief && believed > 0.0).then(|| (total / believed) as f32);
        for c in &self.arc {
            let add = norm.map_or(c.base, |n| c.base * c.q * n);
            let tile = &mut self.tiles[c.tile as usize];
            tile.hit[c.bin as usize][c.cell as usize] += add;
            if c.h3 + add >= solid_hits && c.h3 + add > c.f3 {
                tile.solid[c.cell as usize] = 1;
            }
        }
    }

    /// Marches OCCLUSION_RAYS rays across the beam out to `r_to_m` and notes
    /// where each first meets a mapped reflector.
    fn occlusion(&self, look: &Look, r_to_m: f64) -> Occlusion {
        let h = 0.5 * look.beamwidth_rad;
        let res = self.resolution_m;
        let step = res;
        let (sx, sy) = look.sensor_xy_m;
        let mut range_m = [f32::INFINITY; OCCLUSION_RAYS];
        let mut normal_rad = [0f32; OCCLUSION_RAYS];
        for k in 0..OCCLUSION_RAYS {
            let a = look.bearing_rad - h + 2.0 * h * k as f64 / (OCCLUSION_RAYS - 1) as f64;
            let (c, s) = (a.cos(), a.sin());
            let mut t = look.min_range_m;
            let mut last: Option<(i32, i32, Option<u32>)> = None;
            while t < r_to_m {
                let (col, row) = (floor_i32((sx + t * c) / res), floor_i32((sy + t * s) / res));
                let tk = (col >> TILE_SHIFT, row >> TILE_SHIFT);
                let idx = match last {
                    Some((a, b, i)) if (a, b) == tk => i,
                    _ => self.index.get(&key(tk.0, tk.1)).copied(),
                };
                last = Some((tk.0, tk.1, idx));
                if let Some(i) = idx {
                    let cell = ((row & TILE_MASK) as usize) * TILE_SIZE + (col & TILE_MASK) as usize;
                    let tile = &self.tiles[i as usize];
                    if tile.solid[cell] != 0 {
                        range_m[k] = t as f32;
                        normal_rad[k] = Self::normal_axis(tile, cell);
                        break;
                    }
                }
                t += step;
            }
        }
        let rays_per_sin = ((OCCLUSION_RAYS - 1) as f64 / (2.0 * h.sin())) as f32;
        Occlusion { range_m, normal_rad, weight: [1.0; OCCLUSION_RAYS], rays_per_sin }
    }

    /// Centre (rad, mod π) of the orientation bin with the most reflector evidence.
    fn normal_axis(tile: &EvidenceTile, cell: usize) -> f32 {
        let best = (0..ORIENTATION_BINS).max_by(|&a, &b| tile.hit[a][cell].total_cmp(&tile.hit[b][cell])).unwrap_or(0);
        ((best as f64 + 0.5) * std::f64::consts::PI / ORIENTATION_BINS as f64) as f32
    }

    /// Is there a solid cell within one cell of (x, y)?
    fn solid_near(&self, x: f64, y: f64) -> bool {
        let res = self.resolution_m;
        let (c0, r0) = (floor_i32(x / res), floor_i32(y / res));
        (-1..=1).any(|dr| {
            (-1..=1).any(|dc| {
                let (col, row) = (c0 + dc, r0 + dr);
                let (tiles, index) = self.reader();
                index.get(&key(col >> TILE_SHIFT, row >> TILE_SHIFT)).is_some_and(|&i| {
                    tiles[i as usize].solid[((row & TILE_MASK) as usize) * TILE_SIZE + (col & TILE_MASK) as usize] != 0
                })
            })
        })
    }

    /// Per-ray weight of an echo at `range_m` behind the mapped occluders: 0 where
    /// a mirror path explains it — its mirror image in the occluder's surface
    /// lies on a mapped reflector or at the sensor (the robot's own double
    /// bounce) — else `occluded_weight` (a return through the occluder).
    fn behind_weights(&self, look: &Look, occ: &Occlusion, range_m: f64) -> [f32; OCCLUSION_RAYS] {
        let h = 0.5 * look.beamwidth_rad;
        let (sx, sy) = look.sensor_xy_m;
        let through = self.params.occluded_weight as f32;
        let mut w = [1.0f32; OCCLUSION_RAYS];
        for k in 0..OCCLUSION_RAYS {
            let rho = occ.range_m[k] as f64;
            if !(rho.is_finite() && range_m > rho) {
                continue;
            }
            let a = look.bearing_rad - h + 2.0 * h * k as f64 / (OCCLUSION_RAYS - 1) as f64;
            let (ux, uy) = (a.cos(), a.sin());
            let (nx, ny) = ((occ.normal_rad[k] as f64).cos(), (occ.normal_rad[k] as f64).sin());
            // Mirror the echo's position in the occluder's surface line.
            let (gx, gy) = (sx + range_m * ux, sy + range_m * uy);
            let off = (gx - (sx + rho * ux)) * nx + (gy - (sy + rho * uy)) * ny;
            let (mx, my) = (gx - 2.0 * off * nx, gy - 2.0 * off * ny);
            let at_sensor = ((mx - sx).powi(2) + (my - sy).powi(2)).sqrt() < ROBOT_RADIUS_M;
            w[k] = if at_sensor || self.solid_near(mx, my) { 0.0 } else { through };
        }
        w
    }

    /// Second pass (`passes` 2): replays every kept look into a fresh map,
    /// sharing each echo by the finished map's belief and testing later
    /// echoes against its occluders — an early view's arc is then explained
    /// by the reflector the later views found. Counters stay those of the
    /// first pass. No-op with `passes` 1 or nothing kept.
    pub fn refine(&mut self) {
        if self.params.passes < 2 || self.kept.is_empty() {
            return;
        }
        let stats = self.stats;
        let belief = Belief { tiles: std::mem::take(&mut self.tiles), index: std::mem::take(&mut self.index) };
        self.belief = Some(belief);
        self.bbox = None;
        let kept = std::mem::take(&mut self.kept);
        let echoes = std::mem::take(&mut self.kept_echoes);
        for k in &kept {
            let look = Look {
                sensor_xy_m: k.sensor_xy_m,
                bearing_rad: k.bearing_rad,
                beamwidth_rad: k.beamwidth_rad,
                min_range_m: k.min_range_m,
                max_range_m: k.max_range_m,
                echoes: &echoes[k.echoes.0..k.echoes.1],
            };
            let _ = self.integrate(&look); // checked when first integrated
        }
        self.belief = None;
        self.kept = kept;
        self.kept_echoes = echoes;
        self.stats = stats;
    }

    /// The map that beliefs and occluders are read from: the finished one
    /// while refining, else the one being built.
    fn reader(&self) -> (&[EvidenceTile], &TileMap) {
        match &self.belief {
            Some(b) => (&b.tiles, &b.index),
            None => (&self.tiles, &self.index),
        }
    }

    fn tile_index(&mut self, row: i32, col0: i32, col1: i32) -> u32 {
        let b = self.bbox.get_or_insert((col0, row, col1, row));
        *b = (b.0.min(col0), b.1.min(row), b.2.max(col1), b.3.max(row));
        let k = key(col0 >> TILE_SHIFT, row >> TILE_SHIFT);
        let next = self.tiles.len() as u32;
        let idx = *self.index.entry(k).or_insert(next);
        if idx == next {
            self.tiles.push(EvidenceTile::new());
        }
        idx
    }

    /// Dense copy of the evidence over the bounding box of touched cells.
    pub fn export(&self) -> EvidenceMap {
        let Some((c0, r0, c1, r1)) = self.bbox else {
            return EvidenceMap { col_min: 0, row_min: 0, cols: 0, rows: 0, hit: vec![], free: vec![] };
        };
        let (cols, rows) = ((c1 - c0 + 1) as usize, (r1 - r0 + 1) as usize);
        let n = cols * rows * ORIENTATION_BINS;
        let (mut hit, mut free) = (vec![0f32; n], vec![0f32; n]);
        for (&k, &idx) in &self.index {
            let (tc, tr) = ((k >> 32) as u32 as i32, k as u32 as i32);
            let t = &self.tiles[idx as usize];
            for lr in 0..TILE_SIZE {
                let row = (tr << TILE_SHIFT) + lr as i32;
                if row < r0 || row > r1 {
                    continue;
                }
                for lc in 0..TILE_SIZE {
                    let col = (tc << TILE_SHIFT) + lc as i32;
                    if col < c0 || col > c1 {
                        continue;
                    }
                    let o = (((row - r0) as usize) * cols + (col - c0) as usize) * ORIENTATION_BINS;
                    let i = lr * TILE_SIZE + lc;
                    for b in 0..ORIENTATION_BINS {
                        hit[o + b] = t.hit[b][i];
                        free[o + b] = t.free[b][i];
                    }
                }
            }
        }
        EvidenceMap { col_min: c0, row_min: r0, cols, rows, hit, free }
    }

    pub fn tile_count(&self) -> usize {
        self.tiles.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn look(x: f64, y: f64, bearing: f64, echoes: &[Echo]) -> Look<'_> {
        Look {
            sensor_xy_m: (x, y),
            bearing_rad: bearing,
            beamwidth_rad: 26f64.to_radians(),
            min_range_m: 0.3,
            max_range_m: 25.0,
            echoes,
        }
    }

    fn cell(m: &EvidenceMap, x: f64, y: f64, res: f64) -> (f32, f32) {
        let col = (x / res).floor() as i32 - m.col_min;
        let row = (y / res).floor() as i32 - m.row_min;
        let o = (row as usize * m.cols + col as usize) * ORIENTATION_BINS;
        (m.hit[o..o + ORIENTATION_BINS].iter().sum(), m.free[o..o + ORIENTATION_BINS].iter().sum())
    }

    #[test]
    fn one_echo_paints_free_before_hit_on_and_nothing_behind() {
        let mut m = CarvingMapper::new(0.05, CarvingParams::default()).unwrap();
        let e = [Echo { range_m: 3.0, sigma_m: 0.02, weight: 1.0 }];
        m.integrate(&look(0.0, 0.0, 0.0, &e)).unwrap();
        let ev = m.export();
        let (h, f) = cell(&ev, 3.0, 0.01, 0.05);
        assert!(h > 0.2 && f == 0.0, "on the arc: hit {h} free {f}");
        let (h, f) = cell(&ev, 1.5, 0.01, 0.05);
        assert!(h == 0.0 && f > 0.9, "in front: hit {h} free {f}");
        assert!(3.3 / 0.05 > (ev.col_min + ev.cols as i32) as f64, "nothing behind the echo is touched");
    }

    #[test]
    fn bad_looks_are_skipped_and_named() {
        let mut m = CarvingMapper::new(0.05, CarvingParams::default()).unwrap();
        assert_eq!(m.integrate(&look(f64::NAN, 0.0, 0.0, &[])), Err("non_finite_pose"));
        let e = [Echo { range_m: 3.0, sigma_m: 0.02, weight: 1.0 }, Echo { range_m: 2.0, sigma_m: 0.02, weight: 1.0 }];
        assert_eq!(m.integrate(&look(0.0, 0.0, 0.0, &e)), Err("echoes_not_sorted"));
        assert_eq!(m.stats.skipped, 2);
        assert_eq!(m.tile_count(), 0);
    }

    #[test]
    fn params_are_checked() {
        let mut p = CarvingParams::default();
        assert!(p.set("band_sigma", &ParamValue::Num(0.0)).unwrap_err().contains("band_sigma"));
        assert!(p.set("nope", &ParamValue::Num(1.0)).unwrap_err().contains("unknown"));
        p.set("no_target", &ParamValue::Text("ignore".into())).unwrap();
        assert_eq!(p.no_target, NoTarget::Ignore);
    }
}
