//! The second pass (`passes` 2, the default): the looks are kept and their
//! echoes replayed against the finished first pass (and, with `passes` 3,
//! once more against the finished second pass).
//!
//! The first pass is per cell — free space and every echo, unshared and not
//! tested against occluders — so it does not depend on the order of the looks, and neither
//! does the second, which reads only the frozen first pass: a map split into
//! tiles gives the same cells as one process.

use super::density::{content_key, thin, view_weights, Pose};
use super::evidence::{Belief, EvidenceTile, Refined};
use super::{CarvingMapper, Echo, Look, Preview};

/// A look as kept for `refine` (its echoes are a range of `kept_echoes`).
#[derive(Clone, Copy)]
pub(super) struct KeptLook {
    sensor_xy_m: (f64, f64),
    bearing_rad: f64,
    beamwidth_rad: f64,
    min_range_m: f64,
    max_range_m: f64,
    echoes: (usize, usize),
    view_weight: f64,
}

impl KeptLook {
    /// A key of the look's pose and echoes (`density::keeps`).
    fn key(&self, echoes: &[Echo]) -> u64 {
        let pose = [self.sensor_xy_m.0, self.sensor_xy_m.1, self.bearing_rad];
        let own = echoes[self.echoes.0..self.echoes.1].iter().flat_map(|e| [e.range_m, e.sigma_m, e.weight]);
        content_key(pose.into_iter().chain(own))
    }

    /// The look again, its evidence scaled by `share` of a view.
    fn look<'a>(&self, echoes: &'a [Echo], share: f64) -> Look<'a> {
        Look {
            sensor_xy_m: self.sensor_xy_m,
            bearing_rad: self.bearing_rad,
            beamwidth_rad: self.beamwidth_rad,
            min_range_m: self.min_range_m,
            max_range_m: self.max_range_m,
            echoes: &echoes[self.echoes.0..self.echoes.1],
            view_weight: self.view_weight * share,
        }
    }
}

impl CarvingMapper {
    /// The first pass of every kept look, each at its share of a view by the
    /// density of looks about its pose (`density`), into fresh tiles. No-op
    /// while it is up to date. Counters stay those of the looks, but for
    /// `cells_updated`: the first pass's cells.
    pub(super) fn build_first(&mut self) {
        if self.first_ready || self.params.passes < 2 {
            return;
        }
        let poses: Vec<Pose> = self
            .kept
            .iter()
            .map(|k| Pose { x_m: k.sensor_xy_m.0, y_m: k.sensor_xy_m.1, bearing_rad: k.bearing_rad })
            .collect();
        let beamwidth_rad = self.kept.iter().map(|k| k.beamwidth_rad).fold(0.0, f64::max);
        let p = &self.params;
        self.view_weights =
            view_weights(&poses, p.pose_cell_m, p.pose_cell_beamwidths * beamwidth_rad, p.max_looks_per_pose);
        if p.thin_crowded_looks {
            let echoes = &self.kept_echoes;
            thin(&mut self.view_weights, self.kept.iter().map(|k| k.key(echoes)));
        }
        let stats = self.stats;
        self.tiles.clear();
        self.index.clear();
        self.bbox = None;
        let (kept, echoes) = (std::mem::take(&mut self.kept), std::mem::take(&mut self.kept_echoes));
        let shares = std::mem::take(&mut self.view_weights);
        let cells = self.paint_kept(&kept, &echoes, &shares);
        (self.kept, self.kept_echoes, self.view_weights) = (kept, echoes, shares);
        self.stats = stats;
        self.stats.cells_updated = cells;
        self.first_ready = true;
    }

    /// Paints kept looks (`paint_look`), each at its share of a view (`shares`
    /// by index; missing: a full view; 0: thinned out, not painted). Returns cells painted.
    fn paint_kept(&mut self, kept: &[KeptLook], echoes: &[Echo], shares: &[f64]) -> u64 {
        let share = |i: usize| shares.get(i).copied().unwrap_or(1.0);
        // Every look was checked when first integrated.
        kept.iter()
            .enumerate()
            .filter(|&(i, _)| share(i) > 0.0)
            .map(|(i, k)| self.paint_look(&k.look(echoes, share(i))).unwrap_or(0))
            .sum()
    }

    /// The kept looks painted as a first pass, unweighted, as they came: the
    /// live picture before `refine`. Paints only the looks since the last call.
    pub(super) fn preview(&mut self) -> &Preview {
        let mut pv = self.preview.take().unwrap_or_else(|| Preview {
            tiles: Vec::new(),
            index: Default::default(),
            bbox: None,
            upto: 0,
        });
        std::mem::swap(&mut self.tiles, &mut pv.tiles);
        std::mem::swap(&mut self.index, &mut pv.index);
        std::mem::swap(&mut self.bbox, &mut pv.bbox);
        let stats = self.stats;
        let (kept, echoes) = (std::mem::take(&mut self.kept), std::mem::take(&mut self.kept_echoes));
        self.paint_kept(&kept[pv.upto..], &echoes, &[]);
        pv.upto = kept.len();
        (self.kept, self.kept_echoes) = (kept, echoes);
        self.stats = stats;
        std::mem::swap(&mut self.tiles, &mut pv.tiles);
        std::mem::swap(&mut self.index, &mut pv.index);
        std::mem::swap(&mut self.bbox, &mut pv.bbox);
        self.preview.insert(pv)
    }

    /// A new mapper holding the looks this one keeps for its passes (with
    /// `passes` 2 or more), nothing painted: both passes of the stream so far
    /// can be run on it while this one goes on taking looks (a live view of
    /// the two-pass map). The clip and reflector cells handed in are not carried.
    pub fn fork(&self) -> CarvingMapper {
        let mut m = CarvingMapper::new(self.resolution_m, self.params.clone()).expect("checked when self was made");
        m.kept = self.kept.clone();
        m.kept_echoes = self.kept_echoes.clone();
        m.stats = self.stats;
        m
    }

    /// Keeps a look for `refine` (with `passes` 2, not while refining).
    pub(super) fn keep(&mut self, look: &Look) {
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
                view_weight: look.view_weight,
            });
        }
    }

    /// Second pass (`passes` 2): keeps the first pass's free evidence and
    /// re-adds every kept look's echoes, each shared by the first pass's
    /// belief and the later ones tested against its occluders — an early
    /// view's arc is then explained by the reflector the later views found.
    /// A third pass (`passes` 3) replays them once more against the second
    /// pass's map: its reflectors, with the ghosts and arc flanks explained
    /// away, are fewer and truer occluders than the first pass's.
    /// Counters stay those of the first pass. No-op with `passes` 1 or nothing kept.
    pub fn refine(&mut self) {
        if self.params.passes < 2 || self.kept.is_empty() {
            return;
        }
        self.build_first();
        let stats = self.stats;
        let (first_index, first_bbox) = (self.index.clone(), self.bbox);
        let solid_hits = self.params.solid_hits as f32;
        let kept = std::mem::take(&mut self.kept);
        let echoes = std::mem::take(&mut self.kept_echoes);
        let mut first = std::mem::take(&mut self.tiles);
        first.iter_mut().for_each(|t| t.settle_solid(solid_hits));
        let (first, mut map) = self.replay(first, &kept, &echoes);
        if self.params.passes >= 3 {
            // Reflectors handed in (`set_solid_cells`) are the first pass's.
            let handed = self.solid_cells.take();
            map.iter_mut().for_each(|t| t.settle_solid(solid_hits));
            map = self.replay(map, &kept, &echoes).1;
            self.solid_cells = handed;
        }
        // The first pass stays the map that later looks add to.
        self.refined =
            Some(Refined { tiles: map, index: std::mem::replace(&mut self.index, first_index), bbox: self.bbox });
        self.tiles = first;
        self.bbox = first_bbox;
        self.kept = kept;
        self.kept_echoes = echoes;
        self.stats = stats;
    }

    /// One replay of the kept looks' echoes against `reading` (a finished
    /// pass, its reflectors settled), on top of its free evidence. Returns
    /// `reading` and the new map.
    fn replay(
        &mut self,
        reading: Vec<EvidenceTile>,
        kept: &[KeptLook],
        echoes: &[Echo],
    ) -> (Vec<EvidenceTile>, Vec<EvidenceTile>) {
        self.tiles = reading.iter().map(|t| t.free_only()).collect();
        self.belief = Some(Belief::new(reading, self.index.clone(), self.params.share_mass_power as f32));
        let shares = std::mem::take(&mut self.view_weights);
        self.paint_kept(kept, echoes, &shares);
        self.view_weights = shares;
        let reading = self.belief.take().expect("set above").tiles;
        (reading, std::mem::take(&mut self.tiles))
    }
}
