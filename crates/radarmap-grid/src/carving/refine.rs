//! The second pass (`passes` 2): the looks are kept and replayed against the
//! finished map.

use super::evidence::Belief;
use super::{CarvingMapper, Look};

/// A look as kept for `refine` (its echoes are a range of `kept_echoes`).
#[derive(Clone, Copy)]
pub(super) struct KeptLook {
    sensor_xy_m: (f64, f64),
    bearing_rad: f64,
    beamwidth_rad: f64,
    min_range_m: f64,
    max_range_m: f64,
    echoes: (usize, usize),
}

impl CarvingMapper {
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
            });
        }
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
}
