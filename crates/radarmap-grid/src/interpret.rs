//! Range-response vector interpretation (thesis 5.4): sharpening, threshold
//! classification into p(M|O), p(M|F), and linear interpolation to the map
//! resolution.

// Index loops are deliberate in the hot paths (parallel arrays, vectorizable);
// negated comparisons are deliberate so that NaN fails the check.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use crate::params::{InterpretParams, NoTarget, SensorModel};

/// Interpolated bins j = 0 … n−1 at ranges rho0_m + j·step_m.
#[derive(Default, Debug, Clone)]
pub struct Interpreted {
    pub rho0_m: f64,
    pub step_m: f64,
    pub amp: Vec<f32>,
    pub p_occ: Vec<f32>,
    pub p_free: Vec<f32>,
    /// Threshold T actually used.
    pub threshold: f32,
    /// N: number of targets (runs of sharpened bins above T).
    pub n_targets: usize,
}

impl Interpreted {
    pub fn len(&self) -> usize {
        self.amp.len()
    }
    pub fn is_empty(&self) -> bool {
        self.amp.is_empty()
    }
}

/// Scratch buffers reused across measurements (no allocation per measurement).
#[derive(Default)]
pub struct Scratch {
    sharp: Vec<f32>,
    prefix: Vec<f64>,
    sort: Vec<f32>,
    p_occ: Vec<f32>,
    p_free: Vec<f32>,
}

/// a′_i = a_i − mean(a_{i−N/2} … a_{i+N/2}), window clipped at the ends (eq. 5.1).
pub fn sharpen(a: &[f32], n: usize, prefix: &mut Vec<f64>, out: &mut Vec<f32>) {
    let len = a.len();
    prefix.clear();
    prefix.push(0.0);
    let mut s = 0.0f64;
    for &x in a {
        s += x as f64;
        prefix.push(s);
    }
    out.clear();
    let half = n / 2;
    for i in 0..len {
        let lo = i.saturating_sub(half);
        let hi = (i + half).min(len - 1);
        let mean = (prefix[hi + 1] - prefix[lo]) / (hi + 1 - lo) as f64;
        out.push((a[i] as f64 - mean) as f32);
    }
}

fn median(values: &mut [f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    *m
}

/// Interpret one vector. `range_m` is strictly increasing, equal length to `a`.
/// `step_m` is the interpolation step. Returns an empty result when nothing
/// carries information (e.g. no valid bins, or no target with NoTarget::Ignore).
pub fn interpret(
    range_m: &[f64],
    a: &[f32],
    p: &InterpretParams,
    model: &SensorModel,
    step_m: f64,
    scratch: &mut Scratch,
    out: &mut Interpreted,
) {
    out.amp.clear();
    out.p_occ.clear();
    out.p_free.clear();
    out.step_m = step_m;
    out.n_targets = 0;
    // Valid bins: within [min_range, r_max]; the axis is sorted, so a slice.
    let first = range_m.partition_point(|&r| r < p.min_range_m);
    let end = range_m.partition_point(|&r| r <= p.r_max_m);
    if end <= first {
        return;
    }
    let Scratch { sharp, prefix, sort, p_occ, p_free } = scratch;
    sharpen(a, p.sharpen_bins, prefix, sharp);
    let t = match p.threshold {
        Some(t) => t,
        None => {
            sort.clear();
            sort.extend_from_slice(&a[first..end]);
            (p.threshold_k * median(sort)).max(f32::MIN_POSITIVE)
        }
    };
    let peak = sharp[first..end].iter().fold(0.0f32, |m, &v| m.max(v));
    let t = t.max(p.threshold_rel * peak);
    out.threshold = t;

    // Count targets N (runs above T) among valid bins.
    let mut n_runs = 0usize;
    let mut prev = false;
    for &s in &sharp[first..end] {
        let hit = s > t;
        if hit && !prev {
            n_runs += 1;
        }
        prev = hit;
    }
    out.n_targets = n_runs;
    if n_runs == 0 && p.no_target == NoTarget::Ignore {
        return;
    }

    // Per-bin probabilities (eq. 5.2, 5.3) and the last bin carrying information.
    p_occ.clear();
    p_free.clear();
    let mut n_before = 0usize; // n: targets wholly in front of the bin
    let mut in_run = false;
    let mut last_info = None;
    for (k, &s) in sharp[first..end].iter().enumerate() {
        let hit = s > t;
        if !hit && in_run {
            n_before += 1;
        }
        in_run = hit;
        let f = if n_runs == 0 { 1.0 } else { (n_runs - n_before) as f32 / n_runs as f32 };
        if f > 0.0 {
            last_info = Some(k);
        }
        if hit {
            p_occ.push(0.5 + model.hit_occ * f);
            p_free.push(0.5 - model.hit_free * f);
        } else {
            p_occ.push(0.5 - model.miss_occ * f);
            p_free.push(0.5 + model.miss_free * f);
        }
    }
    let Some(last_info) = last_info else { return };
    // Interpolate up to the bin after the last target (where the values reach ½),
    // exclusive; with no target, up to the last valid bin inclusive.
    let r = &range_m[first..end];
    let amp = &a[first..end];
    let (last_k, inclusive) = if last_info + 1 < r.len() { (last_info + 1, false) } else { (last_info, true) };
    let rho0 = r[0];
    let span = r[last_k] - rho0;
    // Tolerance keeps e.g. 4.2 / 0.2 from becoming 20.999… or 21.000…1.
    let ratio = span / step_m;
    let n_samples =
        if inclusive { (ratio + 1e-9).floor() as usize + 1 } else { ((ratio - 1e-9).ceil() as usize).max(1) };
    out.rho0_m = rho0;
    let mut k = 0usize;
    for j in 0..n_samples {
        let rho = rho0 + j as f64 * step_m;
        while k + 1 < last_k && r[k + 1] <= rho {
            k += 1;
        }
        let (w, k1) = if k < last_k && r[k + 1] > r[k] {
            (((rho - r[k]) / (r[k + 1] - r[k])).clamp(0.0, 1.0) as f32, k + 1)
        } else {
            (0.0, k)
        };
        let lerp = |v: &[f32]| v[k] + (v[k1] - v[k]) * w;
        out.amp.push(lerp(amp));
        out.p_occ.push(lerp(p_occ));
        out.p_free.push(lerp(p_free));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(n: usize, bin: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * bin).collect()
    }

    #[test]
    fn sharpen_subtracts_clipped_local_mean() {
        let a = [1.0, 1.0, 10.0, 1.0, 1.0];
        let mut pre = Vec::new();
        let mut out = Vec::new();
        sharpen(&a, 2, &mut pre, &mut out);
        assert!((out[0] - (1.0 - 1.0)).abs() < 1e-6); // window [0,1]
        assert!((out[2] - (10.0 - 4.0)).abs() < 1e-6); // window [1,3]
        assert!((out[1] - (1.0 - 4.0)).abs() < 1e-6);
    }

    #[test]
    fn probabilities_follow_eq_5_2_and_5_3_with_two_targets() {
        let r = axis(40, 0.2);
        let mut a = vec![1.0f32; 40];
        a[10] = 50.0; // 2 m
        a[20] = 50.0; // 4 m
        let p = InterpretParams::default();
        let m = SensorModel::default();
        let mut s = Scratch::default();
        let mut out = Interpreted::default();
        interpret(&r, &a, &p, &m, 0.2, &mut s, &mut out);
        assert_eq!(out.n_targets, 2);
        // Step = bin, so samples are the bins 0..=21 (21 is where info ends).
        assert_eq!(out.len(), 21);
        assert!((out.p_occ[5] - 0.4).abs() < 1e-6); // free, n = 0
        assert!((out.p_free[5] - 0.55).abs() < 1e-6);
        assert!((out.p_occ[10] - 0.8).abs() < 1e-6); // first target
        assert!((out.p_occ[15] - (0.5 - 0.1 * 0.5)).abs() < 1e-6); // between, n = 1
        assert!((out.p_occ[20] - (0.5 + 0.3 * 0.5)).abs() < 1e-6); // second target
    }

    #[test]
    fn interpolation_is_linear_between_bins() {
        let r = axis(40, 0.2);
        let mut a = vec![1.0f32; 40];
        a[15] = 50.0;
        let mut s = Scratch::default();
        let mut out = Interpreted::default();
        interpret(&r, &a, &InterpretParams::default(), &SensorModel::default(), 0.05, &mut s, &mut out);
        // 3.0 m is sample 60, 3.05 m is a quarter towards the next bin (½).
        assert!((out.p_occ[60] - 0.8).abs() < 1e-5);
        assert!((out.p_occ[61] - (0.8 - 0.3 * 0.25)).abs() < 1e-5);
        assert_eq!(out.len(), 64); // up to 3.2 m exclusive
    }

    #[test]
    fn threshold_rel_drops_returns_weaker_than_its_fraction_of_the_peak() {
        let r = axis(60, 0.2);
        let mut a = vec![1.0f32; 60];
        a[10] = 100.0;
        a[13] = 20.0; // a comb tooth / sidelobe at 0.2 of the peak
        a[30] = 50.0; // a real second target at 0.5
        let m = SensorModel::default();
        let mut s = Scratch::default();
        let mut out = Interpreted::default();
        interpret(&r, &a, &InterpretParams::default(), &m, 0.2, &mut s, &mut out);
        assert_eq!(out.n_targets, 2);
        let p0 = InterpretParams { threshold_rel: 0.0, ..InterpretParams::default() };
        interpret(&r, &a, &p0, &m, 0.2, &mut s, &mut out);
        assert_eq!(out.n_targets, 3);
    }
}
