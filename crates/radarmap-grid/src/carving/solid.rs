//! The mapped reflectors (occluders) that later echoes are tested against:
//! read from the evidence tiles, or — for a mapper that holds one work unit
//! of a tile-parallel map — from the whole map's first-pass reflectors,
//! handed in as cells (`set_solid_cells`).

use super::evidence::EvidenceTile;
use super::{CarvingMapper, ORIENTATION_BINS};
use crate::tiles::{cell_in_tile, key, TileMap, TILE_CELLS, TILE_SHIFT, TILE_SIZE};
use std::collections::HashMap;

/// Reflector cells by tile: 0 = none, 1 + b = a reflector whose strongest
/// evidence is in orientation bin b.
#[derive(Default)]
pub(super) struct SolidCells {
    tiles: HashMap<u64, Box<[u8; TILE_CELLS]>>,
}

/// One tile as the occlusion test reads it.
#[derive(Clone, Copy)]
pub(super) enum SolidTile<'a> {
    Evidence(&'a EvidenceTile),
    Cells(&'a [u8; TILE_CELLS]),
}

impl SolidTile<'_> {
    #[inline]
    pub(super) fn is_solid(&self, cell: usize) -> bool {
        match *self {
            SolidTile::Evidence(t) => t.solid[cell] != 0,
            SolidTile::Cells(c) => c[cell] != 0,
        }
    }

    /// The normal axis (rad, mod π: its best orientation bin's centre) of a
    /// reflector cell, None where the cell is not one.
    #[inline]
    pub(super) fn normal(&self, cell: usize) -> Option<f32> {
        if !self.is_solid(cell) {
            return None;
        }
        let bin = match *self {
            SolidTile::Evidence(t) => best_bin(t, cell),
            SolidTile::Cells(c) => usize::from(c[cell] - 1),
        };
        Some(((bin as f64 + 0.5) * std::f64::consts::PI / ORIENTATION_BINS as f64) as f32)
    }
}

/// The orientation bin with the most reflector evidence.
fn best_bin(tile: &EvidenceTile, cell: usize) -> usize {
    (0..ORIENTATION_BINS).max_by(|&a, &b| tile.hit[a][cell].total_cmp(&tile.hit[b][cell])).unwrap_or(0)
}

/// Where the occlusion test reads reflectors from.
pub(super) enum SolidSource<'a> {
    Tiles(&'a [EvidenceTile], &'a TileMap),
    Cells(&'a SolidCells),
}

impl<'a> SolidSource<'a> {
    pub(super) fn tile(&self, tile_col: i32, tile_row: i32) -> Option<SolidTile<'a>> {
        let k = key(tile_col, tile_row);
        match *self {
            SolidSource::Tiles(tiles, index) => index.get(&k).map(|&i| SolidTile::Evidence(&tiles[i as usize])),
            SolidSource::Cells(c) => c.tiles.get(&k).map(|t| SolidTile::Cells(t)),
        }
    }

    /// Is (col, row) a reflector cell?
    pub(super) fn is_solid(&self, col: i32, row: i32) -> bool {
        self.tile(col >> TILE_SHIFT, row >> TILE_SHIFT).is_some_and(|t| t.is_solid(cell_in_tile(col, row)))
    }
}

impl CarvingMapper {
    /// The reflectors later echoes are tested against: the whole map's
    /// first-pass cells while refining a work unit, else the map being read.
    pub(super) fn solid_source(&self) -> SolidSource<'_> {
        match (&self.belief, &self.solid_cells) {
            (Some(_), Some(c)) => SolidSource::Cells(c),
            _ => {
                let (tiles, index) = self.reader();
                SolidSource::Tiles(tiles, index)
            }
        }
    }

    /// The first pass's reflector cells (col, row, best orientation bin), by
    /// its finished evidence — what `refine` would test against. (Two passes.)
    pub fn first_pass_solid_cells(&mut self) -> Vec<(i32, i32, u8)> {
        self.build_first();
        let solid_hits = self.params.solid_hits as f32;
        let mut out = Vec::new();
        for (&k, &i) in &self.index {
            let (tc, tr) = ((k >> 32) as u32 as i32, k as u32 as i32);
            let t = &mut self.tiles[i as usize];
            t.settle_solid(solid_hits);
            for cell in (0..TILE_CELLS).filter(|&c| t.solid[c] != 0) {
                let (col, row) =
                    ((tc << TILE_SHIFT) + (cell % TILE_SIZE) as i32, (tr << TILE_SHIFT) + (cell / TILE_SIZE) as i32);
                out.push((col, row, best_bin(t, cell) as u8));
            }
        }
        out.sort_unstable();
        out
    }

    /// Test later echoes in `refine` against these reflector cells (from
    /// `first_pass_solid_cells` of every work unit) instead of this mapper's
    /// own first pass; None: its own again.
    pub fn set_solid_cells(&mut self, cells: Option<&[(i32, i32, u8)]>) {
        self.solid_cells = cells.map(|cells| {
            let mut s = SolidCells::default();
            for &(col, row, bin) in cells {
                let t = s
                    .tiles
                    .entry(key(col >> TILE_SHIFT, row >> TILE_SHIFT))
                    .or_insert_with(|| Box::new([0; TILE_CELLS]));
                t[cell_in_tile(col, row)] = 1 + bin.min(ORIENTATION_BINS as u8 - 1);
            }
            s
        });
    }
}
