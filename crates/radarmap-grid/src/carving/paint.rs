//! The cell walk of one range band of a look, tile-row chunk by chunk: free
//! space (`free`) or the cells of an echo's reflector band (`arc`).

// Negated comparisons are deliberate so that NaN fails the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::arc::{add_band_chunk, collect_arc_chunk, BeliefFrom, FinishedBelief};
use super::free::free_chunk;
use super::occlusion::Occlusion;
use super::shape::BeamShape;
use super::{CarvingMapper, Look, TILE_MASK};
use crate::params::ArcMode;
use crate::sector::Sector;
use crate::tiles::{cell_in_tile, key, TILE_SHIFT};

/// What one cell loop adds: hit (reflector) or free evidence.
#[derive(Clone, Copy)]
pub(super) enum Paint {
    Free {
        weight: f32,
    },
    /// An echo's reflector band: added to the cells at once (`direct`), or
    /// collected (into `CarvingMapper::arc`) with the evidence the beam
    /// pattern and the range density give them and their belief; `add_arc`
    /// then adds it.
    Hit(HitBand),
}

/// An echo's reflector band as its cells are painted.
#[derive(Clone, Copy)]
pub(super) struct HitBand {
    pub(super) range_m: f32,
    pub(super) inv_two_var: f32,
    pub(super) weight: f32,
    pub(super) occlusion: Option<Occlusion>,
    /// Add the evidence at once, unshared (the first of two passes).
    pub(super) direct: bool,
}

/// A run of cells of one row inside one tile: cell k at tile index i0 + k,
/// sensor → cell vector (dx0 + k·step, dy).
#[derive(Clone, Copy)]
pub(super) struct RowChunk {
    pub(super) i0: usize,
    pub(super) n: usize,
    pub(super) dx0: f32,
    pub(super) dy: f32,
    /// The cell size (m), as f32.
    pub(super) step: f32,
}

impl CarvingMapper {
    /// Adds evidence to every cell centre of the beam between two ranges.
    /// `wedge`: only the cells within these angles (rad, counter-clockwise
    /// from the boresight) need visiting; the beam pattern stays the look's.
    pub(super) fn paint(&mut self, look: &Look, r_lo: f64, r_hi: f64, paint: Paint, wedge: Option<(f64, f64)>) -> u64 {
        if !(r_hi > r_lo) {
            self.arc.clear(); // an empty band: nothing for `add_arc` to add
            return 0;
        }
        let (sx, sy) = look.sensor_xy_m;
        let (a0, a1) = wedge.unwrap_or((-0.5 * look.beamwidth_rad, 0.5 * look.beamwidth_rad));
        let sector = Sector::new(sx, sy, look.bearing_rad + 0.5 * (a0 + a1), a1 - a0, r_lo, r_hi, ArcMode::Exact);
        let beam = BeamShape::new(look.bearing_rad, look.beamwidth_rad);
        let res = self.resolution_m;
        let mut count = 0u64;
        let refining = self.belief.is_some();
        let mut arc = std::mem::take(&mut self.arc);
        arc.clear();
        // While refining, an echo is shared by the finished map's belief.
        let belief = self.belief.take();
        let clip = self.clip;
        sector.for_each_span(res, |row, c0, c1, dy| {
            let (c0, c1) = match clip {
                Some(b) if row < b.row_min || row > b.row_max => return,
                Some(b) => (c0.max(b.col_min), c1.min(b.col_max)),
                None => (c0, c1),
            };
            let dy = dy as f32;
            let mut col = c0;
            while col <= c1 {
                // Cut the span at tile borders: one tile lookup per chunk.
                let chunk_end = c1.min(col | TILE_MASK);
                let tile_idx = self.tile_index(row, col, chunk_end);
                let prior = belief.as_ref().and_then(|b| {
                    b.index.get(&key(col >> TILE_SHIFT, row >> TILE_SHIFT)).map(|&j| FinishedBelief {
                        q: &b.q[j as usize],
                        tile: &b.tiles[j as usize],
                        by_mass: b.by_mass,
                    })
                });
                let tile = &mut self.tiles[tile_idx as usize];
                let chunk = RowChunk {
                    i0: cell_in_tile(col, row),
                    n: (chunk_end - col + 1) as usize,
                    dx0: ((col as f64 + 0.5) * res - sx) as f32,
                    dy,
                    step: res as f32,
                };
                match &paint {
                    Paint::Free { weight } => free_chunk(tile, &beam, &chunk, *weight),
                    Paint::Hit(band) if band.direct => add_band_chunk(tile, band, &beam, &chunk),
                    Paint::Hit(band) => {
                        let from = if refining { BeliefFrom::Finished(prior) } else { BeliefFrom::Building };
                        collect_arc_chunk(&mut arc, band, &beam, &chunk, tile_idx, tile, from)
                    }
                }
                count += chunk.n as u64;
                col = chunk_end + 1;
            }
        });
        self.arc = arc;
        self.belief = belief;
        count
    }
}
