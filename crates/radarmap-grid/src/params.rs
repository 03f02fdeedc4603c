//! Named parameters of the mappers, with the thesis's values (or documented
//! choices where the thesis is silent) as defaults. See docs/mapper.md.

use crate::error::Error;
use radarmap_core::SensorConfig;

/// How the cells of one interpolated range bin are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArcMode {
    /// Every cell whose centre lies in the annular sector of the bin (default).
    Exact,
    /// The thesis's least-squares chord of the arc, one interpolation step thick.
    Line,
}

/// What a vector without any target above T means (eq. 5.2/5.3 divide by N = 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoTarget {
    /// Free out to r_max with the full miss confidence, (N − n)/N := 1.
    Free,
    /// No information: the measurement updates nothing.
    Ignore,
}

/// Turning a range-response vector into per-bin p(M|O), p(M|F) (thesis 5.4).
#[derive(Clone, Debug, PartialEq)]
pub struct InterpretParams {
    /// N of eq. 5.1: the local mean runs over bins i − N/2 … i + N/2.
    pub sharpen_bins: usize,
    /// Absolute threshold T on the sharpened amplitude; None = threshold_k · median(a).
    pub threshold: Option<f32>,
    /// T = threshold_k · median of the profile's amplitudes (its own noise floor).
    pub threshold_k: f32,
    /// T is at least this fraction of the vector's largest sharpened value
    /// (suppresses sidelobes and the "stripey" comb of multi-ramp captures).
    pub threshold_rel: f32,
    /// Bins closer than this are not used (near field, IF high-pass).
    pub min_range_m: f64,
    /// r_max of eq. 5.5 and the last range used: the configuration's maximum range.
    pub r_max_m: f64,
    pub no_target: NoTarget,
    pub arc: ArcMode,
    /// Spacing of the interpolated bins; None = the map resolution.
    pub interp_step_m: Option<f64>,
}

impl Default for InterpretParams {
    fn default() -> Self {
        InterpretParams {
            sharpen_bins: 4,
            threshold: None,
            threshold_k: 3.0,
            threshold_rel: 0.3,
            min_range_m: 0.0,
            r_max_m: SensorConfig::default().max_range_m(),
            no_target: NoTarget::Free,
            arc: ArcMode::Exact,
            interp_step_m: None,
        }
    }
}

/// Offsets of eq. 5.2/5.3 from ½.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    pub hit_occ: f32,
    pub hit_free: f32,
    pub miss_occ: f32,
    pub miss_free: f32,
}

impl Default for SensorModel {
    fn default() -> Self {
        SensorModel { hit_occ: 0.3, hit_free: 0.15, miss_occ: 0.1, miss_free: 0.05 }
    }
}

/// Everything the thesis algorithm (chapter 5) needs.
#[derive(Clone, Debug, PartialEq)]
pub struct ThesisParams {
    pub interp: InterpretParams,
    pub model: SensorModel,
    /// Exponent of |cos φ| in eq. 5.5 (10: weight ≈ 1/3 at 26°).
    pub normal_exponent: i32,
    /// r_falloff of eq. 5.5: the range weight is 1 at r = 0 and 1/r_falloff at r_max.
    pub r_falloff: f64,
    /// Direction bins of the confidence limiting: 360° / 26° wall visibility ≈ 14.
    pub direction_bins: u32,
    /// p_min when every direction bin has been seen.
    pub p_min_floor: f32,
    /// Shape of p_min(k) = floor + (½ − floor)·(1 − k/K)^exponent.
    pub p_min_exponent: f32,
    /// Upper clamp of p(O) so a wall stays revisable in f32 (1.0 disables).
    pub p_max: f32,
}

/// 360° / wall visibility angle (26°, experiment 6.2.2), rounded.
pub fn direction_bins_for_visibility(visibility_rad: f64) -> u32 {
    (std::f64::consts::TAU / visibility_rad).round().max(1.0) as u32
}

impl Default for ThesisParams {
    fn default() -> Self {
        ThesisParams {
            interp: InterpretParams::default(),
            model: SensorModel::default(),
            normal_exponent: 10,
            r_falloff: 4.0,
            direction_bins: direction_bins_for_visibility(26f64.to_radians()),
            p_min_floor: 0.05,
            p_min_exponent: 3.0,
            p_max: 0.999,
        }
    }
}

impl ThesisParams {
    /// p_min(k) for k = 0 … K bins seen: ½ at k = 0, the floor only at k = K.
    pub fn p_min_table(&self) -> Vec<f32> {
        let k_all = self.direction_bins as f32;
        (0..=self.direction_bins)
            .map(|k| {
                let left = 1.0 - k as f32 / k_all;
                self.p_min_floor + (0.5 - self.p_min_floor) * left.powf(self.p_min_exponent)
            })
            .collect()
    }

    /// Range weight of eq. 5.5 (the second factor).
    pub fn range_weight(&self, r_m: f64) -> f64 {
        let r_max = self.interp.r_max_m;
        let f = self.r_falloff;
        (r_max - r_m) / r_max * (f - 1.0) / f + 1.0 / f
    }

    /// Full weight of eq. 5.5 for |cos φ| and range r.
    pub fn weight(&self, abs_cos_phi: f64, r_m: f64) -> f64 {
        abs_cos_phi.powi(self.normal_exponent) * self.range_weight(r_m)
    }
}

/// The standard log-odds occupancy filter (Probabilistic Robotics ch. 9).
#[derive(Clone, Debug, PartialEq)]
pub struct BayesParams {
    pub interp: InterpretParams,
    /// Log-odds added where the interpreted bin is a target (OctoMap's hit 0.7).
    pub l_occ: f32,
    /// Log-odds added where it is free (OctoMap's miss 0.4).
    pub l_free: f32,
    /// Clamps (OctoMap's 0.12 … 0.97).
    pub l_min: f32,
    pub l_max: f32,
}

pub fn logit(p: f64) -> f32 {
    (p / (1.0 - p)).ln() as f32
}

impl Default for BayesParams {
    fn default() -> Self {
        BayesParams {
            interp: InterpretParams::default(),
            l_occ: logit(0.7),
            l_free: logit(0.4),
            l_min: logit(0.12),
            l_max: logit(0.97),
        }
    }
}

/// A parameter value by name (for bindings and config files).
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Num(f64),
    Bool(bool),
    Text(String),
    Null,
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Num(x) => write!(f, "{x}"),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Text(s) => write!(f, "'{s}'"),
            ParamValue::Null => write!(f, "None"),
        }
    }
}

fn num(name: &str, v: &ParamValue) -> Result<f64, Error> {
    match v {
        ParamValue::Num(x) if x.is_finite() => Ok(*x),
        other => Err(Error::invalid(name, other, "a finite number")),
    }
}

fn positive(name: &str, v: &ParamValue) -> Result<f64, Error> {
    let x = num(name, v)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(Error::invalid(name, x, "> 0"))
    }
}

/// An offset of eq. 5.2/5.3 from ½: p = ½ ± offset·(N−n)/N must stay inside (0, 1).
fn half_offset(name: &str, v: &ParamValue) -> Result<f64, Error> {
    let x = num(name, v)?;
    if x > 0.0 && x < 0.5 {
        Ok(x)
    } else {
        Err(Error::invalid(name, x, "0 < value < 0.5: an offset from ½ that keeps the probability inside 0…1"))
    }
}

fn int_in(name: &str, v: &ParamValue, lo: i64, hi: i64) -> Result<i64, Error> {
    let x = num(name, v)?;
    if x.fract() == 0.0 && x >= lo as f64 && x <= hi as f64 {
        Ok(x as i64)
    } else {
        Err(Error::invalid(name, x, format!("an integer {lo}…{hi}")))
    }
}

pub const INTERPRET_KEYS: &[&str] = &[
    "sharpen_bins",
    "threshold",
    "threshold_k",
    "threshold_rel",
    "min_range_m",
    "r_max_m",
    "no_target",
    "arc",
    "interp_step_m",
];
pub const THESIS_KEYS: &[&str] = &[
    "hit_occ",
    "hit_free",
    "miss_occ",
    "miss_free",
    "normal_exponent",
    "r_falloff",
    "direction_bins",
    "p_min_floor",
    "p_min_exponent",
    "p_max",
];
pub const BAYES_KEYS: &[&str] = &["l_occ", "l_free", "l_min", "l_max"];

impl InterpretParams {
    pub fn set(&mut self, name: &str, v: &ParamValue) -> Result<bool, Error> {
        match name {
            "sharpen_bins" => self.sharpen_bins = int_in(name, v, 0, 1000)? as usize,
            "threshold" => {
                self.threshold = match v {
                    ParamValue::Null => None,
                    ParamValue::Text(s) if s == "auto" => None,
                    _ => Some(positive(name, v)? as f32),
                }
            }
            "threshold_k" => self.threshold_k = positive(name, v)? as f32,
            "threshold_rel" => {
                let x = num(name, v)?;
                if !(0.0..1.0).contains(&x) {
                    return Err(Error::invalid(name, x, "0 <= value < 1"));
                }
                self.threshold_rel = x as f32
            }
            "min_range_m" => {
                let x = num(name, v)?;
                if x < 0.0 {
                    return Err(Error::invalid(name, x, ">= 0"));
                }
                self.min_range_m = x
            }
            "r_max_m" => self.r_max_m = positive(name, v)?,
            "no_target" => {
                self.no_target = match v {
                    ParamValue::Text(s) if s == "free" => NoTarget::Free,
                    ParamValue::Text(s) if s == "ignore" => NoTarget::Ignore,
                    other => return Err(Error::invalid(name, other, "one of free, ignore")),
                }
            }
            "arc" => {
                self.arc = match v {
                    ParamValue::Text(s) if s == "exact" => ArcMode::Exact,
                    ParamValue::Text(s) if s == "line" => ArcMode::Line,
                    other => return Err(Error::invalid(name, other, "one of exact, line")),
                }
            }
            "interp_step_m" => {
                self.interp_step_m = match v {
                    ParamValue::Null => None,
                    _ => Some(positive(name, v)?),
                }
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    pub fn pairs(&self) -> Vec<(&'static str, ParamValue)> {
        use ParamValue::*;
        vec![
            ("sharpen_bins", Num(self.sharpen_bins as f64)),
            ("threshold", self.threshold.map_or(Null, f32n)),
            ("threshold_k", f32n(self.threshold_k)),
            ("threshold_rel", f32n(self.threshold_rel)),
            ("min_range_m", Num(self.min_range_m)),
            ("r_max_m", Num(self.r_max_m)),
            (
                "no_target",
                Text(
                    match self.no_target {
                        NoTarget::Free => "free",
                        NoTarget::Ignore => "ignore",
                    }
                    .into(),
                ),
            ),
            (
                "arc",
                Text(
                    match self.arc {
                        ArcMode::Exact => "exact",
                        ArcMode::Line => "line",
                    }
                    .into(),
                ),
            ),
            ("interp_step_m", self.interp_step_m.map_or(Null, Num)),
        ]
    }
}

impl ThesisParams {
    pub fn set(&mut self, name: &str, v: &ParamValue) -> Result<(), Error> {
        if self.interp.set(name, v)? {
            return Ok(());
        }
        match name {
            "hit_occ" => self.model.hit_occ = half_offset(name, v)? as f32,
            "hit_free" => self.model.hit_free = half_offset(name, v)? as f32,
            "miss_occ" => self.model.miss_occ = half_offset(name, v)? as f32,
            "miss_free" => self.model.miss_free = half_offset(name, v)? as f32,
            "normal_exponent" => self.normal_exponent = int_in(name, v, 0, 100)? as i32,
            "r_falloff" => {
                let x = num(name, v)?;
                if x < 1.0 {
                    return Err(Error::invalid(name, x, ">= 1"));
                }
                self.r_falloff = x
            }
            // The scanned-direction layer is a u16 bitmask: one bit per bin.
            "direction_bins" => self.direction_bins = int_in(name, v, 1, 16)? as u32,
            "p_min_floor" => {
                let x = num(name, v)?;
                if !(0.0..0.5).contains(&x) {
                    return Err(Error::invalid(name, x, "0 <= value < 0.5"));
                }
                self.p_min_floor = x as f32
            }
            "p_min_exponent" => self.p_min_exponent = positive(name, v)? as f32,
            "p_max" => {
                let x = num(name, v)?;
                if !(x > 0.5 && x <= 1.0) {
                    return Err(Error::invalid(name, x, "0.5 < value <= 1"));
                }
                self.p_max = x as f32
            }
            other => return Err(unknown(other, INTERPRET_KEYS, THESIS_KEYS)),
        }
        Ok(())
    }

    pub fn pairs(&self) -> Vec<(&'static str, ParamValue)> {
        use ParamValue::*;
        let mut v = self.interp.pairs();
        v.extend([
            ("hit_occ", f32n(self.model.hit_occ)),
            ("hit_free", f32n(self.model.hit_free)),
            ("miss_occ", f32n(self.model.miss_occ)),
            ("miss_free", f32n(self.model.miss_free)),
            ("normal_exponent", Num(self.normal_exponent as f64)),
            ("r_falloff", Num(self.r_falloff)),
            ("direction_bins", Num(self.direction_bins as f64)),
            ("p_min_floor", f32n(self.p_min_floor)),
            ("p_min_exponent", f32n(self.p_min_exponent)),
            ("p_max", f32n(self.p_max)),
        ]);
        v
    }
}

impl BayesParams {
    pub fn set(&mut self, name: &str, v: &ParamValue) -> Result<(), Error> {
        if self.interp.set(name, v)? {
            return Ok(());
        }
        match name {
            "l_occ" => self.l_occ = positive(name, v)? as f32,
            "l_free" => {
                let x = num(name, v)?;
                if x >= 0.0 {
                    return Err(Error::invalid(name, x, "< 0"));
                }
                self.l_free = x as f32
            }
            "l_min" => self.l_min = num(name, v)? as f32,
            "l_max" => self.l_max = num(name, v)? as f32,
            other => return Err(unknown(other, INTERPRET_KEYS, BAYES_KEYS)),
        }
        if self.l_min >= self.l_max {
            return Err(Error::invalid("l_min", self.l_min, format!("< l_max = {}", self.l_max)));
        }
        Ok(())
    }

    pub fn pairs(&self) -> Vec<(&'static str, ParamValue)> {
        let mut v = self.interp.pairs();
        v.extend([
            ("l_occ", f32n(self.l_occ)),
            ("l_free", f32n(self.l_free)),
            ("l_min", f32n(self.l_min)),
            ("l_max", f32n(self.l_max)),
        ]);
        v
    }
}

fn unknown(name: &str, a: &[&'static str], b: &[&'static str]) -> Error {
    Error::UnknownParameter { name: name.into(), known: a.iter().chain(b.iter()).copied().collect() }
}

/// An f32 parameter as the f64 with the same shortest decimal form (0.3, not 0.30000001).
fn f32n(x: f32) -> ParamValue {
    ParamValue::Num(x.to_string().parse().unwrap_or(x as f64))
}
