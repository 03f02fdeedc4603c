//! The evidence layers: per-orientation tiles, the finished map read while
//! refining, and the dense export.

use super::{CarvingMapper, ORIENTATION_BINS};
use crate::tiles::{key, TileMap, TILE_CELLS, TILE_SHIFT, TILE_SIZE};

/// Per-orientation values of the cells of one tile.
pub(super) type OrientationLayer = [[f32; TILE_CELLS]; ORIENTATION_BINS];

/// An orientation layer of zeros, on the heap (128 KiB: too large for the stack).
fn zero_layer() -> Box<OrientationLayer> {
    vec![[0.0; TILE_CELLS]; ORIENTATION_BINS].into_boxed_slice().try_into().unwrap()
}

/// Per-orientation reflector (hit) and free-space evidence of 64 × 64 cells,
/// orientation-major: a beam's cells share one or two orientations, so a span
/// of cells touches contiguous memory.
pub(super) struct EvidenceTile {
    pub(super) hit: Box<OrientationLayer>,
    pub(super) free: Box<OrientationLayer>,
    /// 1 once the cell is a mapped reflector (occludes later echoes behind it).
    pub(super) solid: Box<[u8; TILE_CELLS]>,
}

impl EvidenceTile {
    pub(super) fn new() -> Self {
        EvidenceTile { solid: Box::new([0u8; TILE_CELLS]), hit: zero_layer(), free: zero_layer() }
    }

    /// Marks the cells that are mapped reflectors by their finished evidence:
    /// at some orientation (±1 bin) at least `solid_hits` views of reflector
    /// evidence and more of it than free. (While mapping online a cell is
    /// marked the moment it qualifies; settled, it does not depend on the
    /// order of the looks.)
    pub(super) fn settle_solid(&mut self, solid_hits: f32) {
        for i in 0..TILE_CELLS {
            let solid = (0..ORIENTATION_BINS).any(|b| {
                let (h3, f3) = self.sums3(b, i);
                is_solid(h3, f3, solid_hits)
            });
            self.solid[i] = solid as u8;
        }
    }

    /// Reflector and free evidence of cell `i` over orientation bin `b` and
    /// its two neighbours (±34°, the wall visibility angle plus a bin).
    #[inline(always)]
    pub(super) fn sums3(&self, b: usize, i: usize) -> (f32, f32) {
        let n = ORIENTATION_BINS;
        let (l, r) = ((b + n - 1) % n, (b + 1) % n);
        let (h, f) = (&self.hit, &self.free);
        (h[l][i] + h[b][i] + h[r][i], f[l][i] + f[b][i] + f[r][i])
    }

    /// Every cell's belief per orientation (see `Belief::q`), times its
    /// reflector evidence H₃ to the power `mass_power` (0: the belief alone).
    fn belief_by_mass(&self, mass_power: f32) -> Box<OrientationLayer> {
        let mut q = zero_layer();
        let n = ORIENTATION_BINS;
        let (h, f) = (&self.hit, &self.free);
        for (b, qb) in q.iter_mut().enumerate() {
            let (l, r) = ((b + n - 1) % n, (b + 1) % n);
            let plain = |i: usize| belief3([h[l][i], h[b][i], h[r][i]], [f[l][i], f[b][i], f[r][i]]);
            let h3 = |i: usize| h[l][i] + h[b][i] + h[r][i];
            if mass_power == 0.0 {
                qb.iter_mut().enumerate().for_each(|(i, v)| *v = plain(i));
            } else if mass_power == 0.5 {
                // the default: a square root, not a powf per cell
                qb.iter_mut().enumerate().for_each(|(i, v)| *v = plain(i) * h3(i).sqrt());
            } else {
                qb.iter_mut().enumerate().for_each(|(i, v)| *v = plain(i) * h3(i).powf(mass_power));
            }
        }
        q
    }

    /// A tile with this one's free evidence and no reflector evidence.
    pub(super) fn free_only(&self) -> Self {
        EvidenceTile { solid: Box::new([0u8; TILE_CELLS]), hit: zero_layer(), free: self.free.clone() }
    }
}

/// The belief (H₃ + 1) / (H₃ + F₃ + 2) that a cell reflects at an orientation,
/// from its reflector and free evidence in that bin and its two neighbours
/// (`[b − 1, b, b + 1]`), added in the order of the per-cell form it replaced
/// (maps bit-identical). The finished pass's `Belief::q` and the fallback of
/// `arc::collect_arc_chunk` both read it.
#[inline(always)]
pub(super) fn belief3(h: [f32; 3], f: [f32; 3]) -> f32 {
    (h[0] + h[1] + h[2] + 1.0) / (h[0] + h[1] + h[2] + f[0] + f[1] + f[2] + 2.0)
}

/// A mapped reflector (an occluder of later echoes): at some orientation
/// (±1 bin) at least `solid_hits` views of reflector evidence, more than free.
#[inline(always)]
pub(super) fn is_solid(h3: f32, f3: f32, solid_hits: f32) -> bool {
    h3 >= solid_hits && h3 > f3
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

/// A finished map's evidence, read while the looks are replayed.
pub(super) struct Belief {
    pub(super) tiles: Vec<EvidenceTile>,
    pub(super) index: TileMap,
    /// Per tile of `tiles`: each cell's belief that it reflects at each
    /// orientation, the Laplace estimate over the bin and its two neighbours
    /// (H₃ + 1)/(H₃ + F₃ + 2). The finished map does not change while the looks
    /// are replayed, so it is computed once, not for every band cell.
    pub(super) q: Vec<Box<OrientationLayer>>,
    /// Whether q is times H₃ᵖ (`share_mass_power` p > 0): a reflector many
    /// views saw draws more of an echo than an arc's flank or a wing few views
    /// painted. (Where a mirror path may explain an echo the belief alone is
    /// used, `arc::collect_arc_chunk`.)
    pub(super) by_mass: bool,
}

impl Belief {
    pub(super) fn new(tiles: Vec<EvidenceTile>, index: TileMap, mass_power: f32) -> Self {
        let q = tiles.iter().map(|t| t.belief_by_mass(mass_power)).collect();
        Belief { tiles, index, q, by_mass: mass_power > 0.0 }
    }
}

/// The second pass's map (`refine`), kept until the next look.
pub(super) struct Refined {
    pub(super) tiles: Vec<EvidenceTile>,
    pub(super) index: TileMap,
    pub(super) bbox: Option<(i32, i32, i32, i32)>,
}

impl CarvingMapper {
    /// The map that beliefs and occluders are read from: the finished one
    /// while refining, else the one being built.
    pub(super) fn reader(&self) -> (&[EvidenceTile], &TileMap) {
        match &self.belief {
            Some(b) => (&b.tiles, &b.index),
            None => (&self.tiles, &self.index),
        }
    }

    pub(super) fn tile_index(&mut self, row: i32, col0: i32, col1: i32) -> u32 {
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

    /// Dense copy of the evidence over the bounding box of touched cells: the
    /// second pass's after `refine` (until the next look); before it, with two
    /// passes, the first pass as the looks came (unweighted); else the map's.
    pub fn export(&mut self) -> EvidenceMap {
        if let Some(r) = &self.refined {
            return dense(&r.tiles, &r.index, r.bbox);
        }
        if self.params.passes >= 2 && !self.first_ready {
            let p = self.preview();
            return dense(&p.tiles, &p.index, p.bbox);
        }
        dense(&self.tiles, &self.index, self.bbox)
    }
}

fn dense(tiles: &[EvidenceTile], index: &TileMap, bbox: Option<(i32, i32, i32, i32)>) -> EvidenceMap {
    let Some((c0, r0, c1, r1)) = bbox else {
        return EvidenceMap { col_min: 0, row_min: 0, cols: 0, rows: 0, hit: vec![], free: vec![] };
    };
    let (cols, rows) = ((c1 - c0 + 1) as usize, (r1 - r0 + 1) as usize);
    let n = cols * rows * ORIENTATION_BINS;
    let (mut hit, mut free) = (vec![0f32; n], vec![0f32; n]);
    for (&k, &idx) in index {
        let (tc, tr) = ((k >> 32) as u32 as i32, k as u32 as i32);
        let t = &tiles[idx as usize];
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
