//! Named parameters of `arc-carving` and their checks (docs/mapper.md).

use crate::error::Error;
use crate::params::{NoTarget, ParamValue};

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
    /// A later echo at least this many times stronger (power) than this look's
    /// own echo from the occluder in front of it came through that occluder
    /// (glass, a railing): full weight behind it instead of `occluded_weight`.
    /// A mirror ghost via the occluder is weaker than the occluder's direct
    /// echo. 0 = off.
    pub transparent_ratio: f64,
    /// Reflector evidence (in views) below which an echo adds none: an echo
    /// behind the first whose weight (power relative to the measurement's
    /// strongest echo, × `behind_hit_weight`, × `occluded_weight` on the rays
    /// behind a mapped reflector) is below it is not painted, and every
    /// echo's band ends where its weight × range likelihood falls to it
    /// (`band_half_width_sigma`). It takes 1/floor such contributions on one
    /// cell to make one view; weak later echoes are most of a look's cells.
    /// 0 = every echo, bands of `band_sigma`.
    pub evidence_floor: f64,
    /// 2: a first pass per cell (free space, every echo unshared and untested), then
    /// `refine` re-adds every look's echoes shared by its belief and tested
    /// against its occluders (order-independent, tile-exact); 1: online, each
    /// echo against the map as the looks before it left it.
    pub passes: u32,
    /// A mapped reflector that faces a ray (its orientation within ±1.5
    /// orientation bins of the line of sight) occludes a later echo on that
    /// ray only where the look itself has an echo at its range: a reflector
    /// that faces the beam returns, so one the look did not see there is most
    /// likely another view's arc flank or ghost, not a wall. The range slack,
    /// in the echo's range spread σ (plus one cell, and out to r / cos(h) for
    /// the beam's edge); 0 = off (every mapped reflector occludes). Reflectors
    /// seen obliquely occlude without an echo (they block but do not return).
    pub occluder_seen_sigma: f64,
    /// The looks in one pose cell (sensor positions
    /// within `pose_cell_m`, bearings within `pose_cell_beamwidths` × the
    /// beamwidth) share at most this many views (see `density`): a log
    /// recorded more densely — a faster sensor, a robot standing still —
    /// holds no more views of the same geometry. Online (`passes` 1) a look
    /// counts the looks before it. 0 = off (every look a view).
    pub max_looks_per_pose: f64,
    /// Radius of a pose cell in position (m): half the range resolution of the
    /// Table 4.1 sweep (c/4B at 250 MHz), a move that leaves an echo in its range cell.
    pub pose_cell_m: f64,
    /// Radius of a pose cell in bearing, in beamwidths.
    pub pose_cell_beamwidths: f64,
    /// Where looks crowd a pose cell (`max_looks_per_pose`), paint each with
    /// probability equal to its share, as a full view, instead of every one
    /// at its share: the same evidence in expectation for the painting of
    /// `max_looks_per_pose` looks a pose cell. Which looks are painted follows
    /// from each look's own content (`density::keeps`), not its place in the
    /// stream, so the map stays order-independent and tile-exact.
    pub thin_crowded_looks: bool,
    /// A measurement without detections: free out to r_max, or no update.
    pub no_target: NoTarget,
    /// Share each echo by belief × (reflector evidence)^this instead of belief alone.
    pub share_mass_power: f64,
    /// Half-width of the wedge an echo's reflector evidence is shared over in
    /// the second pass, in half-beamwidths (the two-way pattern weighs it).
    pub hit_wedge_beamwidths: f64,
    /// Weight of a later echo behind a mapped reflector whose mirror image in
    /// it lies on free space (at least `occluded_weight`).
    pub mirror_free_weight: f64,
    /// A later echo weaker than this (but above `evidence_floor`) is painted
    /// at this weight with probability weight / this, else not at all — drawn
    /// from the look's pose and the echo, so both passes and every work unit
    /// keep the same echoes. The expected evidence is unchanged; the weak
    /// echoes' cost (each costs its band's cells, whatever its weight) falls.
    /// 0 = off.
    pub weak_echo_draw: f64,
}

impl Default for CarvingParams {
    fn default() -> Self {
        CarvingParams {
            band_sigma: 3.0,
            behind_free_weight: 0.0,
            behind_hit_weight: 1.0,
            solid_hits: 2.0,
            occluded_weight: 0.1,
            share_by_belief: true,
            transparent_ratio: 0.0,
            evidence_floor: 0.01,
            passes: 2,
            occluder_seen_sigma: 0.5,
            max_looks_per_pose: 45.0,
            pose_cell_m: 0.3,
            pose_cell_beamwidths: 0.25,
            thin_crowded_looks: true,
            no_target: NoTarget::Free,
            share_mass_power: 0.5,
            hit_wedge_beamwidths: 1.4,
            mirror_free_weight: 0.0,
            weak_echo_draw: 0.3,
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
    "transparent_ratio",
    "evidence_floor",
    "passes",
    "occluder_seen_sigma",
    "max_looks_per_pose",
    "pose_cell_m",
    "pose_cell_beamwidths",
    "thin_crowded_looks",
    "no_target",
    "share_mass_power",
    "hit_wedge_beamwidths",
    "mirror_free_weight",
    "weak_echo_draw",
];

impl CarvingParams {
    /// Half-width of the reflector band of an echo of reflector weight
    /// `weight`, in its range σ: `band_sigma`, or less where the Gaussian
    /// range likelihood × weight falls below `evidence_floor` sooner,
    /// √(2 ln(weight / floor)) — a weak echo's band is narrower (0 below the floor).
    pub fn band_half_width_sigma(&self, weight: f64) -> f64 {
        if self.evidence_floor <= 0.0 {
            return self.band_sigma;
        }
        let to_floor = (2.0 * (weight / self.evidence_floor).ln()).max(0.0).sqrt();
        self.band_sigma.min(to_floor)
    }

    pub fn set(&mut self, name: &str, v: &ParamValue) -> Result<(), Error> {
        let num = |lo: f64, hi: f64, what: &str| -> Result<f64, Error> {
            match v {
                ParamValue::Num(x) if x.is_finite() && *x >= lo && *x <= hi => Ok(*x),
                _ => Err(Error::invalid(name, v, what)),
            }
        };
        match name {
            "band_sigma" => self.band_sigma = num(0.5, 10.0, "a number of standard deviations, 0.5 … 10")?,
            "behind_free_weight" => self.behind_free_weight = num(0.0, 1.0, "a weight in 0 … 1")?,
            "behind_hit_weight" => self.behind_hit_weight = num(0.0, 1.0, "a weight in 0 … 1")?,
            "solid_hits" => self.solid_hits = num(0.1, 1000.0, "a number of views, 0.1 … 1000")?,
            "occluded_weight" => self.occluded_weight = num(0.0, 1.0, "a weight in 0 … 1")?,
            "evidence_floor" => self.evidence_floor = num(0.0, 1.0, "a number of views, 0 (off) … 1")?,
            "passes" => {
                self.passes = match v {
                    ParamValue::Num(x) if *x == 1.0 || *x == 2.0 || *x == 3.0 => *x as u32,
                    _ => return Err(Error::invalid("passes", v, "1, 2 or 3")),
                }
            }
            "occluder_seen_sigma" => self.occluder_seen_sigma = num(0.0, 100.0, "a number of σ, 0 (off) … 100")?,
            "max_looks_per_pose" => {
                self.max_looks_per_pose = num(0.0, 1e9, "a number of looks, 0 (off) or ≥ 1")?;
                if self.max_looks_per_pose > 0.0 && self.max_looks_per_pose < 1.0 {
                    return Err(Error::invalid(name, v, "a number of looks, 0 (off) or ≥ 1"));
                }
            }
            "pose_cell_m" => self.pose_cell_m = num(0.001, 100.0, "a radius in m, 0.001 … 100")?,
            "pose_cell_beamwidths" => self.pose_cell_beamwidths = num(0.01, 10.0, "a number of beamwidths, 0.01 … 10")?,
            "share_by_belief" => self.share_by_belief = flag(name, v)?,
            "thin_crowded_looks" => self.thin_crowded_looks = flag(name, v)?,
            "hit_wedge_beamwidths" => {
                self.hit_wedge_beamwidths = num(0.5, 4.0, "a number of half-beamwidths, 0.5 … 4")?
            }
            "mirror_free_weight" => self.mirror_free_weight = num(0.0, 1.0, "a weight in 0 … 1")?,
            "weak_echo_draw" => self.weak_echo_draw = num(0.0, 1.0, "a weight in 0 (off) … 1")?,
            "share_mass_power" => self.share_mass_power = num(0.0, 8.0, "a power, 0 (off) … 8")?,
            "transparent_ratio" => self.transparent_ratio = num(0.0, 1000.0, "a power ratio, 0 (off) … 1000")?,
            "no_target" => {
                self.no_target = match v {
                    ParamValue::Text(s) if s == "free" => NoTarget::Free,
                    ParamValue::Text(s) if s == "ignore" => NoTarget::Ignore,
                    _ => return Err(Error::invalid("no_target", v, "one of free, ignore")),
                }
            }
            _ => return Err(Error::UnknownParameter { name: name.into(), known: CARVING_KEYS.to_vec() }),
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
            ("share_by_belief", ParamValue::Bool(self.share_by_belief)),
            ("transparent_ratio", ParamValue::Num(self.transparent_ratio)),
            ("evidence_floor", ParamValue::Num(self.evidence_floor)),
            ("passes", ParamValue::Num(self.passes as f64)),
            ("occluder_seen_sigma", ParamValue::Num(self.occluder_seen_sigma)),
            ("max_looks_per_pose", ParamValue::Num(self.max_looks_per_pose)),
            ("pose_cell_m", ParamValue::Num(self.pose_cell_m)),
            ("pose_cell_beamwidths", ParamValue::Num(self.pose_cell_beamwidths)),
            ("thin_crowded_looks", ParamValue::Bool(self.thin_crowded_looks)),
            ("no_target", ParamValue::Text(nt.into())),
            ("share_mass_power", ParamValue::Num(self.share_mass_power)),
            ("hit_wedge_beamwidths", ParamValue::Num(self.hit_wedge_beamwidths)),
            ("mirror_free_weight", ParamValue::Num(self.mirror_free_weight)),
            ("weak_echo_draw", ParamValue::Num(self.weak_echo_draw)),
        ]
    }
}

/// A flag given as true/false (a bool or its name) or 1/0.
fn flag(name: &str, v: &ParamValue) -> Result<bool, Error> {
    match v {
        ParamValue::Bool(b) => Ok(*b),
        ParamValue::Num(x) if *x == 0.0 || *x == 1.0 => Ok(*x == 1.0),
        ParamValue::Text(t) if t == "true" || t == "false" => Ok(t == "true"),
        _ => Err(Error::invalid(name, v, "true or false")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_band_ends_where_its_evidence_falls_to_the_floor() {
        let p = CarvingParams::default(); // band_sigma 3, evidence_floor 0.01
                                          // A full view: exp(−k²/2) = 0.01 at k = 3.03 > 3, so band_sigma holds.
        assert_eq!(p.band_half_width_sigma(1.0), 3.0);
        // An echo 10 dB down: 0.1 · exp(−k²/2) = 0.01 at k = √(2 ln 10).
        let k = p.band_half_width_sigma(0.1);
        assert!((k - (2.0 * 10f64.ln()).sqrt()).abs() < 1e-12, "{k}");
        assert!((0.1 * (-0.5 * k * k).exp() - p.evidence_floor).abs() < 1e-12);
        assert_eq!(p.band_half_width_sigma(0.005), 0.0, "below the floor: no band");
        let off = CarvingParams { evidence_floor: 0.0, ..Default::default() };
        assert_eq!(off.band_half_width_sigma(0.001), 3.0);
    }

    #[test]
    fn params_are_checked() {
        let mut p = CarvingParams::default();
        assert!(p.set("band_sigma", &ParamValue::Num(0.0)).unwrap_err().to_string().contains("band_sigma"));
        assert!(p.set("nope", &ParamValue::Num(1.0)).unwrap_err().to_string().contains("unknown"));
        let bad = p.set("transparent_ratio", &ParamValue::Num(-1.0)).unwrap_err().to_string();
        assert!(bad.contains("transparent_ratio") && bad.contains("-1"), "{bad}");
        p.set("transparent_ratio", &ParamValue::Num(2.0)).unwrap();
        assert_eq!(p.transparent_ratio, 2.0);
        p.set("no_target", &ParamValue::Text("ignore".into())).unwrap();
        assert!(p.set("evidence_floor", &ParamValue::Num(2.0)).unwrap_err().to_string().contains("evidence_floor"));
        assert_eq!(p.no_target, NoTarget::Ignore);
    }

    #[test]
    fn flags_are_booleans_both_ways() {
        let mut p = CarvingParams::default();
        p.set("share_by_belief", &ParamValue::Bool(false)).unwrap();
        p.set("thin_crowded_looks", &ParamValue::Text("false".into())).unwrap();
        assert!(!p.share_by_belief && !p.thin_crowded_looks);
        let pairs = p.pairs();
        let reported = |k: &str| pairs.iter().find(|(name, _)| *name == k).map(|(_, v)| v.clone());
        assert_eq!(reported("share_by_belief"), Some(ParamValue::Bool(false)));
        assert_eq!(reported("thin_crowded_looks"), Some(ParamValue::Bool(false)));
        // a flag where a number belongs names the field and what it takes
        let bad = p.set("occluded_weight", &ParamValue::Bool(true)).unwrap_err().to_string();
        assert!(bad.contains("occluded_weight") && bad.contains("true") && bad.contains("weight"), "{bad}");
        assert!(p.set("share_by_belief", &ParamValue::Num(2.0)).unwrap_err().to_string().contains("true or false"));
    }
}
