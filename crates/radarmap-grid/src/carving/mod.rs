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

//!
//! This module integrates a look; the cell walk is in `paint` (free space in
//! `free`, the arc in `arc`), occluders in `occlusion`, the second pass in
//! `refine`, the layers in `evidence`.

// Negated comparisons are deliberate so that NaN fails the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// Runs `$avx2` (a call, returning nothing, of a function compiled with
/// `#[target_feature(enable = "avx2,fma")]`) where the CPU has AVX2 and FMA,
/// else `$portable`: the cell loops' one dispatch.
macro_rules! avx2_fma_or {
    ($avx2:expr, $portable:expr) => {{
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { $avx2 }
        } else {
            $portable
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $portable
        };
    }};
}

mod arc;
mod density;
mod evidence;
mod free;
mod occlusion;
mod paint;
mod params;
pub mod read;
mod refine;
mod shape;
mod solid;

pub use self::evidence::EvidenceMap;
pub use self::params::{CarvingParams, CARVING_KEYS};

use self::arc::ArcScratch;
use self::density::{content_key, share, uniform, Pose, PoseIndex};
use self::evidence::{Belief, EvidenceTile, Refined};
use self::occlusion::{Occlusion, RayGeometry};
use self::paint::{HitBand, Paint};
use self::refine::KeptLook;
use self::solid::SolidCells;
use crate::error::Error;
use crate::params::NoTarget;
use crate::tiles::{CellBox, KeyHasher, TileMap, TILE_MASK};
use std::collections::HashMap;

/// Orientation bins over 180° (22.5° each: finer than the wall visibility angle).
pub const ORIENTATION_BINS: usize = 8;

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
    /// The look's evidence in views (1: a full view): less where looks crowd
    /// the same pose, so that sampling a drive more densely does not add views.
    pub view_weight: f64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CarvingStats {
    pub integrated: u64,
    pub no_information: u64,
    pub skipped: u64,
    pub cells_updated: u64,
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

/// A detection's range spread: its own σ (SNR, bandwidth), the range extent
/// of the beam's footprint on a surface across the beam, r·(1/cos h − 1), as
/// a uniform spread (/√12), and the cell size.
struct RangeSpread {
    /// Variance of a uniform spread over one cell.
    cell_var: f64,
    /// Footprint spread per metre of range.
    footprint: f64,
}

impl RangeSpread {
    fn new(resolution_m: f64, beamwidth_rad: f64) -> Self {
        RangeSpread {
            cell_var: resolution_m * resolution_m / 12.0,
            footprint: (1.0 / (0.5 * beamwidth_rad).cos() - 1.0) / 12f64.sqrt(),
        }
    }

    fn sigma(&self, e: &Echo) -> f64 {
        let fp = self.footprint * e.range_m;
        (e.sigma_m * e.sigma_m + fp * fp + self.cell_var).sqrt()
    }
}

/// What one echo adds (`CarvingMapper::echo_weight`).
struct EchoWeight {
    /// Its reflector weight as painted.
    weight: f32,
    /// Its own weight (before `weak_echo_draw`): what the floor tests read.
    own: f64,
    /// Its band's half-width in σ.
    kb: f64,
}

pub struct CarvingMapper {
    pub resolution_m: f64,
    pub params: CarvingParams,
    tiles: Vec<EvidenceTile>,
    index: TileMap,
    bbox: Option<(i32, i32, i32, i32)>,
    pub stats: CarvingStats,
    /// The cells of the arc being painted (reused allocations).
    arc: ArcScratch,
    /// Every integrated look (with `passes` 2), its echoes in `kept_echoes`.
    kept: Vec<KeptLook>,
    kept_echoes: Vec<Echo>,
    /// While refining: the finished map the looks are replayed against.
    belief: Option<Belief>,
    /// After `refine`, until the next look: the second pass's map.
    refined: Option<Refined>,
    /// Cells outside this box are never visited (tile-parallel: one work unit).
    clip: Option<CellBox>,
    /// The whole map's first-pass reflectors, when this mapper holds only part
    /// of it (`set_solid_cells`): what `refine` tests occlusion against.
    solid_cells: Option<SolidCells>,
    /// With `passes` 2 or more: `tiles` hold the first pass of every kept look
    /// (built by `refine` or `first_pass_solid_cells`, at `view_weights`).
    first_ready: bool,
    /// Each kept look's share of a view (`density`), set with the first pass.
    view_weights: Vec<f64>,
    /// Online (`passes` 1): the poses of the looks so far, for their shares
    /// (the first look's beamwidth sets the pose cell).
    online_poses: Option<PoseIndex>,
    /// The first pass drawn as the looks came, unweighted, for `export`
    /// before `refine` (a live picture); painted only when asked for.
    preview: Option<Preview>,
}

/// A first pass painted as the looks come, up to kept look `upto`.
struct Preview {
    tiles: Vec<EvidenceTile>,
    index: TileMap,
    bbox: Option<(i32, i32, i32, i32)>,
    upto: usize,
}

impl CarvingMapper {
    pub fn new(resolution_m: f64, params: CarvingParams) -> Result<Self, Error> {
        if !(resolution_m.is_finite() && (0.001..=10.0).contains(&resolution_m)) {
            return Err(Error::invalid("resolution_m", resolution_m, "0.001 … 10 m"));
        }
        Ok(CarvingMapper {
            resolution_m,
            params,
            tiles: Vec::new(),
            index: HashMap::with_hasher(std::hash::BuildHasherDefault::<KeyHasher>::default()),
            bbox: None,
            stats: CarvingStats::default(),
            arc: ArcScratch::default(),
            kept: Vec::new(),
            kept_echoes: Vec::new(),
            belief: None,
            refined: None,
            clip: None,
            solid_cells: None,
            first_ready: false,
            view_weights: Vec::new(),
            preview: None,
            online_poses: None,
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
        if !(look.view_weight > 0.0 && look.view_weight <= 1.0) {
            return Some("bad_view_weight");
        }
        if look.echoes.windows(2).any(|w| w[1].range_m < w[0].range_m) {
            return Some("echoes_not_sorted");
        }
        None
    }

    /// Integrates one look; returns cells updated, or the reason it was skipped.
    /// With `passes` 2 or more the look is kept and painted by `refine` (0
    /// cells now): its view weight needs every look's pose (`density`).
    pub fn integrate(&mut self, look: &Look) -> Result<u64, &'static str> {
        if let Some(why) = Self::check(look) {
            self.stats.skipped += 1;
            return Err(why);
        }
        if self.params.passes >= 2 && self.belief.is_none() {
            self.refined = None; // a new look: both passes are out of date
            self.first_ready = false;
            self.keep(look);
            if Self::in_window(look).next().is_none() && self.params.no_target == NoTarget::Ignore {
                self.stats.no_information += 1;
            } else {
                self.stats.integrated += 1;
            }
            return Ok(0);
        }
        if self.belief.is_none() {
            self.refined = None; // a new look: the second pass is out of date
        }
        if self.params.max_looks_per_pose > 0.0 && self.belief.is_none() {
            // Online: the share by the looks so far in this look's pose cell.
            let (p, half_rad) = (&self.params, self.params.pose_cell_beamwidths * look.beamwidth_rad);
            let index = self.online_poses.get_or_insert_with(|| PoseIndex::new(p.pose_cell_m, half_rad));
            let pose = Pose { x_m: look.sensor_xy_m.0, y_m: look.sensor_xy_m.1, bearing_rad: look.bearing_rad };
            index.insert(pose);
            let view_weight = look.view_weight * share(self.params.max_looks_per_pose, index.count_near(&pose));
            return self.paint_look(&Look { view_weight, ..*look });
        }
        self.paint_look(look)
    }

    /// The look's echoes inside its searched range window.
    fn in_window<'l>(look: &'l Look) -> impl Iterator<Item = Echo> + 'l {
        look.echoes.iter().copied().filter(|e| e.range_m >= look.min_range_m && e.range_m <= look.max_range_m)
    }

    /// Paints one (checked) look: free space and echoes in the first pass (or
    /// online), echoes only while refining.
    fn paint_look(&mut self, look: &Look) -> Result<u64, &'static str> {
        let echoes: Vec<Echo> = Self::in_window(look).collect();
        if echoes.is_empty() && self.params.no_target == NoTarget::Ignore {
            self.stats.no_information += 1;
            return Ok(0);
        }
        let spread = RangeSpread::new(self.resolution_m, look.beamwidth_rad);
        // Free space up to the first echo's band (or r_max without echoes);
        // the second pass keeps the first pass's (it is per cell, the same).
        let k = self.params.band_sigma;
        let free_end = echoes.first().map_or(look.max_range_m, |e| e.range_m - k * spread.sigma(e));
        let mut cells = match self.belief {
            Some(_) => 0,
            None => self.paint(look, look.min_range_m, free_end, Paint::Free { weight: look.view_weight as f32 }, None),
        };
        cells += self.paint_echoes(look, &echoes, &spread);
        self.stats.integrated += 1;
        self.stats.cells_updated += cells;
        Ok(cells)
    }

    /// The evidence echo `i` of a look adds, if any: None below the floor or
    /// not drawn (`weak_echo_draw`; the first echo still ends the free space
    /// in front of it).
    fn echo_weight(&self, look: &Look, i: usize, e: &Echo) -> Option<EchoWeight> {
        let weight = (e.weight * if i == 0 { 1.0 } else { self.params.behind_hit_weight }) as f32;
        if weight <= 0.0 || (weight as f64) < self.params.evidence_floor {
            return None;
        }
        // The band as wide as the echo's own weight reaches the floor.
        let (own, kb) = (weight as f64, self.params.band_half_width_sigma(weight as f64));
        let draw = self.params.weak_echo_draw;
        if i > 0 && own < draw {
            let (x, y) = look.sensor_xy_m;
            let key = content_key([x, y, look.bearing_rad, e.range_m, e.sigma_m, e.weight].into_iter());
            return (uniform(key) < own / draw).then_some(EchoWeight { weight: draw as f32, own, kb });
        }
        Some(EchoWeight { weight, own, kb })
    }

    /// Reflector evidence on each echo's band (nearest first), the free space
    /// between echoes (`behind_free_weight`), and the occlusion of the echoes
    /// behind the first by mapped reflectors. Returns cells visited.
    fn paint_echoes(&mut self, look: &Look, echoes: &[Echo], spread: &RangeSpread) -> u64 {
        let k = self.params.band_sigma;
        let mut cells = 0;
        let bfw = (self.params.behind_free_weight * look.view_weight) as f32;
        // The first of two passes is per cell: every echo, unshared and not
        // tested against occluders (what it would share by and test against
        // is the finished first pass).
        let per_cell = self.params.passes >= 2 && self.belief.is_none();
        // First mapped reflector along rays across the beam (for echoes behind the first).
        let mut occluders: Option<(Occlusion, RayGeometry)> = None;
        for (i, e) in echoes.iter().enumerate() {
            let s = spread.sigma(e);
            // The free space between echoes, as in front of the first: painted
            // once, by the first pass (the second keeps the first's free evidence).
            if i > 0 && bfw > 0.0 && self.belief.is_none() {
                let prev = &echoes[i - 1];
                let from = prev.range_m + k * spread.sigma(prev);
                cells += self.paint(look, from, e.range_m - k * s, Paint::Free { weight: bfw }, None);
            }
            let Some(EchoWeight { weight, own, kb }) = self.echo_weight(look, i, e) else { continue };
            if i > 0 && occluders.is_none() && !per_cell {
                occluders = Some(self.occlusion(look, echoes[echoes.len() - 1].range_m));
            }
            let occlusion = match (i, &occluders) {
                (0, _) | (_, None) => None,
                (_, Some((o, rays))) => {
                    let mut o = *o;
                    (o.weight, o.mirror_free) = self.behind_weights(look, &o, rays, e, own);
                    Some(o)
                }
            };
            // Evidence per cell ∝ the range density: an echo whose range is
            // uncertain over many cells puts less on each (1 at cell-size σ).
            let weight = weight * ((spread.cell_var.sqrt() / s).min(1.0) * look.view_weight) as f32;
            let (lo, hi) = ((e.range_m - kb * s).max(look.min_range_m), e.range_m + kb * s);
            // Only the rays not hidden behind a mapped reflector need painting.
            let margin = self.resolution_m;
            let widen = if per_cell { 1.0 } else { self.params.hit_wedge_beamwidths };
            let half_rad = 0.5 * look.beamwidth_rad * widen;
            let wedge = match occlusion.map(|o| o.visible_wedge(lo, margin, half_rad)) {
                Some(None) => continue, // every ray is behind a mapped reflector with weight 0: nothing to add
                Some(Some(w)) => Some(w),
                None if widen != 1.0 => Some((-half_rad, half_rad)),
                None => None,
            };
            let inv_two_var = (0.5 / (s * s)) as f32;
            // Share the echo's evidence out by the arc cells' current belief:
            // where other views already saw a reflector, the echo most likely
            // came from there (the views that agree sharpen the arc).
            // The first of two passes adds the evidence at once; otherwise the
            // arc's cells are collected with their evidence and belief, then
            // the evidence is added, shared by belief if asked.
            let band =
                Paint::Hit(HitBand { range_m: e.range_m as f32, inv_two_var, weight, occlusion, direct: per_cell });
            cells += self.paint(look, lo, hi, band, wedge);
            if !per_cell {
                // Online, cells become mapped reflectors as they qualify; with two
                // passes `refine` settles them from the finished first pass.
                self.add_arc(self.params.share_by_belief, self.belief.is_none());
            }
        }
        cells
    }

    pub fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    /// Visit only the cells of `clip` from now on (None: all). Both passes
    /// paint per cell, so inside the box the evidence is that of an unclipped
    /// mapper — given, for the second pass, the whole map's first-pass
    /// reflectors (`set_solid_cells`).
    pub fn set_clip(&mut self, clip: Option<CellBox>) {
        self.clip = clip;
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
            view_weight: 1.0,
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

    /// Looks from a circle inside a 10 m × 8 m room: the wall echo along the
    /// boresight and a weaker one behind it (a ghost or a return through).
    fn room_looks() -> Vec<((f64, f64), f64, [Echo; 2])> {
        (0..400)
            .map(|i| {
                let a = i as f64 * 0.05;
                let (x, y) = (2.0 * a.cos(), 1.5 * a.sin());
                let b = 2.7 * a;
                let (c, s) = (b.cos(), b.sin());
                let tx = if c.abs() > 1e-9 { ((if c > 0.0 { 5.0 } else { -5.0 }) - x) / c } else { f64::INFINITY };
                let ty = if s.abs() > 1e-9 { ((if s > 0.0 { 4.0 } else { -4.0 }) - y) / s } else { f64::INFINITY };
                let r = tx.min(ty);
                let e = [
                    Echo { range_m: r, sigma_m: 0.03, weight: 1.0 },
                    Echo { range_m: 1.6 * r, sigma_m: 0.05, weight: 0.5 },
                ];
                ((x, y), b, e)
            })
            .collect()
    }

    #[test]
    fn work_units_given_the_whole_maps_reflectors_match_the_whole_map_without_belief_sharing() {
        // With belief sharing an echo's share of a cell is normalised over its
        // whole arc, which crosses units: that sum is the one piece of the
        // second pass that is not per cell (docs/scaling.md), so units match
        // only with `share_by_belief` false — and differ with it (below).
        let (res, looks) = (0.05, room_looks());
        let map = |params: &CarvingParams, clip: Option<CellBox>, solid: Option<&[(i32, i32, u8)]>, refine: bool| {
            let mut m = CarvingMapper::new(res, params.clone()).unwrap();
            m.set_clip(clip);
            for (xy, b, e) in &looks {
                m.integrate(&look(xy.0, xy.1, *b, e)).unwrap();
            }
            let cells = m.first_pass_solid_cells();
            m.set_solid_cells(solid);
            if refine {
                m.refine();
            }
            (m.export(), cells)
        };
        let local = CarvingParams { share_by_belief: false, ..Default::default() };
        let (whole, whole_solid) = map(&local, None, None, true);
        assert!(whole_solid.len() > 100, "the walls are reflectors: {}", whole_solid.len());
        // Four units split at col 0, row 0 (tile borders, as work units are).
        let units = [
            (i32::MIN / 2, -1, i32::MIN / 2, -1),
            (0, i32::MAX / 2, i32::MIN / 2, -1),
            (i32::MIN / 2, -1, 0, i32::MAX / 2),
            (0, i32::MAX / 2, 0, i32::MAX / 2),
        ];
        let boxes: Vec<CellBox> = units
            .iter()
            .map(|&(c0, c1, r0, r1)| CellBox { col_min: c0, row_min: r0, col_max: c1, row_max: r1 })
            .collect();
        let mut solid: Vec<(i32, i32, u8)> = boxes.iter().flat_map(|b| map(&local, Some(*b), None, false).1).collect();
        solid.sort_unstable();
        assert_eq!(solid, whole_solid, "the units' first-pass reflectors are the whole map's");
        let (mut compared, mut differing) = (0usize, 0usize);
        for b in &boxes {
            let (part, _) = map(&local, Some(*b), Some(&solid), true);
            for row in 0..part.rows {
                for col in 0..part.cols {
                    let (c, r) = (part.col_min + col as i32, part.row_min + row as i32);
                    assert!(
                        c >= b.col_min && c <= b.col_max && r >= b.row_min && r <= b.row_max,
                        "cell outside the unit"
                    );
                    let (wc, wr) = ((c - whole.col_min) as usize, (r - whole.row_min) as usize);
                    for k in 0..ORIENTATION_BINS {
                        let (pi, wi) = (
                            (row * part.cols + col) * ORIENTATION_BINS + k,
                            (wr * whole.cols + wc) * ORIENTATION_BINS + k,
                        );
                        compared += 1;
                        differing += (part.hit[pi].to_bits() != whole.hit[wi].to_bits()
                            || part.free[pi].to_bits() != whole.free[wi].to_bits())
                            as usize;
                    }
                }
            }
        }
        assert!(compared > 100_000);
        assert_eq!(differing, 0, "{differing} of {compared} values differ from the whole map");
        // Without the whole map's reflectors a unit tests only its own; with
        // belief sharing its arcs are normalised over its part only: both differ.
        let differs = |params: &CarvingParams, solid: Option<&[(i32, i32, u8)]>| {
            let (whole, _) = map(params, None, None, true);
            let (part, _) = map(params, Some(boxes[0]), solid, true);
            let (c0, r0) = ((part.col_min - whole.col_min) as usize, (part.row_min - whole.row_min) as usize);
            (0..part.rows * part.cols * ORIENTATION_BINS).any(|i| {
                let (cell, k) = (i / ORIENTATION_BINS, i % ORIENTATION_BINS);
                let (row, col) = (cell / part.cols, cell % part.cols);
                part.hit[i].to_bits()
                    != whole.hit[((r0 + row) * whole.cols + c0 + col) * ORIENTATION_BINS + k].to_bits()
            })
        };
        assert!(differs(&local, None), "the unit's own reflectors alone should not suffice");
        assert!(differs(&CarvingParams::default(), Some(&solid)), "belief sharing is normalised over whole arcs");
    }

    #[test]
    fn a_mirror_free_weight_is_read_with_or_without_sharing_by_mass() {
        // The room's later echo at 1.6 r lies behind the wall; its mirror image
        // in the wall (0.4 r inside) is the room's seen free space, so no mirror
        // path explains it: `mirror_free_weight` lifts its evidence behind the
        // wall whether or not the sharing is by mass. (Most evidence out there is
        // the first pass's, unshared and untested: the lift is some 10 %.)
        let looks = room_looks();
        let behind_wall = |params: CarvingParams| {
            let mut m = CarvingMapper::new(0.05, params).unwrap();
            for (xy, b, e) in &looks {
                m.integrate(&look(xy.0, xy.1, *b, e)).unwrap();
            }
            m.refine();
            let ev = m.export();
            let mut total = 0f64;
            for row in 0..ev.rows {
                for col in 0..ev.cols {
                    let (x, y) = ((ev.col_min + col as i32) as f64 * 0.05, (ev.row_min + row as i32) as f64 * 0.05);
                    if x.abs() > 5.5 || y.abs() > 4.5 {
                        let o = (row * ev.cols + col) * ORIENTATION_BINS;
                        total += ev.hit[o..o + ORIENTATION_BINS].iter().map(|&v| v as f64).sum::<f64>();
                    }
                }
            }
            total
        };
        for mass in [0.0, 0.5] {
            let p = |w: f64| CarvingParams { share_mass_power: mass, mirror_free_weight: w, ..Default::default() };
            let (off, on) = (behind_wall(p(0.0)), behind_wall(p(1.0)));
            assert!(
                on > 1.05 * off,
                "share_mass_power {mass}: evidence behind the walls {on:.1} with, {off:.1} without"
            );
        }
    }

    #[test]
    fn sharing_by_mass_gathers_a_point_reflectors_arcs_onto_it() {
        // A point reflector at the origin seen from a row of poses 4 m away,
        // the beam swept ±10° about it: every echo's arc crosses it, and its
        // cell holds more views than any one arc's flank. Sharing by belief ×
        // √H₃ gives it more of each echo than sharing by belief alone.
        let mut looks = Vec::new();
        for i in 0..41 {
            let (x, y): (f64, f64) = (-2.0 + 0.1 * i as f64, -4.0);
            let to = (0.0 - y).atan2(0.0 - x);
            for j in 0..5 {
                let off = (-10.0 + 5.0 * j as f64).to_radians();
                looks.push(((x, y), to + off, [Echo { range_m: x.hypot(y), sigma_m: 0.03, weight: 1.0 }]));
            }
        }
        let near_share = |power: f64| {
            let mut m =
                CarvingMapper::new(0.05, CarvingParams { share_mass_power: power, ..Default::default() }).unwrap();
            for (xy, b, e) in &looks {
                m.integrate(&look(xy.0, xy.1, *b, e)).unwrap();
            }
            m.refine();
            let ev = m.export();
            let (mut near, mut all) = (0f64, 0f64);
            for row in 0..ev.rows {
                for col in 0..ev.cols {
                    let (x, y) = (
                        (ev.col_min + col as i32) as f64 * 0.05 + 0.025,
                        (ev.row_min + row as i32) as f64 * 0.05 + 0.025,
                    );
                    let o = (row * ev.cols + col) * ORIENTATION_BINS;
                    let h: f64 = ev.hit[o..o + ORIENTATION_BINS].iter().map(|&v| v as f64).sum();
                    all += h;
                    if x.hypot(y) <= 0.3 {
                        near += h;
                    }
                }
            }
            near / all
        };
        let (plain, mass) = (near_share(0.0), near_share(0.5));
        assert!(mass > 1.1 * plain, "share of the evidence within 0.3 m: {mass:.3} by mass, {plain:.3} by belief");
    }

    #[test]
    fn a_facing_reflector_occludes_only_where_the_look_saw_it() {
        // Many looks map a wall at y = 3 (facing them). Probe looks along the
        // same line report an echo at 1.5 m and a later one at 7 m: with the
        // rule, those that did not see the wall at 3 m are not occluded by it
        // (to them the mapped cells are another view's flank or ghost), those
        // that did see it are, as every probe is without the rule.
        let res = 0.05;
        let wall = [Echo { range_m: 3.0, sigma_m: 0.02, weight: 1.0 }];
        let unseen =
            [Echo { range_m: 1.5, sigma_m: 0.02, weight: 1.0 }, Echo { range_m: 7.0, sigma_m: 0.03, weight: 0.5 }];
        let seen = [
            Echo { range_m: 1.5, sigma_m: 0.02, weight: 1.0 },
            Echo { range_m: 3.0, sigma_m: 0.02, weight: 0.5 },
            Echo { range_m: 7.0, sigma_m: 0.03, weight: 0.5 },
        ];
        let behind = |seen_sigma: f64, probe: &[Echo]| {
            let params = CarvingParams { occluder_seen_sigma: seen_sigma, ..Default::default() };
            let mut m = CarvingMapper::new(res, params).unwrap();
            for i in 0..200 {
                m.integrate(&look(-0.5 + i as f64 * 0.005, 0.0, std::f64::consts::FRAC_PI_2, &wall)).unwrap();
            }
            for _ in 0..20 {
                m.integrate(&look(0.0, 0.0, std::f64::consts::FRAC_PI_2, probe)).unwrap();
            }
            m.refine();
            cell(&m.export(), 0.01, 7.0, res).0
        };
        let (off, on) = (behind(0.0, &unseen), behind(0.5, &unseen));
        assert!(off > 0.0 && on > 5.0 * off, "behind an unseen facing reflector: {on} with the rule, {off} without");
        let (off, on) = (behind(0.0, &seen), behind(0.5, &seen));
        assert!((on - off).abs() <= 1e-6 * off.max(1e-6), "behind a reflector the look saw: {on} against {off}");
    }

    #[test]
    fn crowded_looks_thinned_paint_the_same_evidence_in_any_order() {
        // 400 looks from one pose at a wall 3 m ahead: with the cap at 45 they
        // are worth 45 views, thinned (45 of them painted) or not (each at
        // 45/400), in any order — the echo's range jittered as noise does, or
        // all 400 exact duplicates (a replayed log, a noiseless simulation).
        let jittered: Vec<[Echo; 1]> = (0..400)
            .map(|i| [Echo { range_m: 3.0 + 0.002 * (i as f64 * 0.37).sin(), sigma_m: 0.03, weight: 1.0 }])
            .collect();
        let duplicates = vec![[Echo { range_m: 3.0, sigma_m: 0.03, weight: 1.0 }]; 400];
        let hit = |looks: &[[Echo; 1]], thin: bool, reverse: bool| {
            let params = CarvingParams { thin_crowded_looks: thin, ..Default::default() };
            let mut m = CarvingMapper::new(0.05, params).unwrap();
            let mut order: Vec<usize> = (0..looks.len()).collect();
            if reverse {
                order.reverse();
            }
            for &i in &order {
                m.integrate(&look(0.0, 0.0, 0.0, &looks[i])).unwrap();
            }
            m.refine();
            let ev = m.export();
            (cell(&ev, 3.0, 0.01, 0.05).0, ev.hit.iter().sum::<f32>())
        };
        for looks in [&jittered, &duplicates] {
            let (shared, shared_total) = hit(looks, false, false);
            let (thinned, thinned_total) = hit(looks, true, false);
            // 45 of 400 looks painted: binomial, σ ≈ 14 % of the evidence.
            assert!((thinned_total / shared_total - 1.0).abs() < 0.45, "{thinned_total} against {shared_total}");
            assert!((thinned / shared - 1.0).abs() < 0.45, "at the wall {thinned} against {shared}");
            // The same looks kept either way (the sums equal up to the order of float additions).
            let (again, again_total) = hit(looks, true, true);
            let same = |a: f32, b: f32| (a - b).abs() <= 1e-5 * b.abs();
            assert!(
                same(again, thinned) && same(again_total, thinned_total),
                "order: {again_total} against {thinned_total}"
            );
        }
        // A look alone in its pose cell keeps its full view.
        assert_eq!(hit(&duplicates[..1], true, false), hit(&duplicates[..1], false, false));
    }

    #[test]
    fn weak_later_echoes_drawn_keep_their_expected_evidence_in_any_order() {
        // 600 looks along a corridor, each with a wall echo at 2 m and a weak
        // later one at 6 m (a twentieth of the wall's power): drawn at 0.3 a
        // sixth of the weak echoes are painted, at six times their weight, so
        // the evidence out there is the same in expectation (binomial: ±10 %),
        // the cells painted are fewer, and the order of the looks does not matter.
        let looks: Vec<((f64, f64), [Echo; 2])> = (0..600)
            .map(|i| {
                let x = i as f64 * 0.01;
                let e = [
                    Echo { range_m: 2.0 + 0.001 * (i as f64 * 0.7).sin(), sigma_m: 0.03, weight: 1.0 },
                    Echo { range_m: 6.0 + 0.001 * (i as f64 * 1.3).cos(), sigma_m: 0.05, weight: 0.05 },
                ];
                ((x, 0.0), e)
            })
            .collect();
        let far = |draw: f64, reverse: bool| {
            // Passed through the wall in full (not `occluded_weight`'s tenth):
            // the draw, not the occlusion, is under test.
            let params = CarvingParams { weak_echo_draw: draw, occluded_weight: 1.0, ..Default::default() };
            let mut m = CarvingMapper::new(0.05, params).unwrap();
            let mut order: Vec<usize> = (0..looks.len()).collect();
            if reverse {
                order.reverse();
            }
            for &i in &order {
                let (xy, e) = &looks[i];
                m.integrate(&look(xy.0, xy.1, std::f64::consts::FRAC_PI_2, e)).unwrap();
            }
            m.refine();
            let cells = m.stats.cells_updated;
            let ev = m.export();
            let mut total = 0f64;
            for row in 0..ev.rows {
                if (ev.row_min + row as i32) as f64 * 0.05 > 4.0 {
                    let o = row * ev.cols * ORIENTATION_BINS;
                    total += ev.hit[o..o + ev.cols * ORIENTATION_BINS].iter().map(|&v| v as f64).sum::<f64>();
                }
            }
            (total, cells)
        };
        let ((off, off_cells), (on, on_cells)) = (far(0.0, false), far(0.3, false));
        assert!(off > 0.0 && (on / off - 1.0).abs() < 0.3, "evidence beyond 4 m: {on:.2} drawn, {off:.2} not");
        assert!(on_cells < off_cells, "cells painted: {on_cells} drawn, {off_cells} not");
        let (again, _) = far(0.3, true);
        assert!((again - on).abs() <= 1e-4 * on, "reversed: {again} against {on}");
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
}
