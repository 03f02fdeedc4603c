//! Targets, not bins: the front end of the `arc-carving` mapper.
//!
//! Per measurement: the comb-free profile (mean of the whole ramps' spectra,
//! [`RampMeanProcessor`]), OS-CFAR at a stated false-alarm probability tested at
//! the profile's local maxima, and per detection a sub-bin range, amplitude,
//! SNR and a range standard deviation that follows from the SNR and the sweep
//! bandwidth (the Cramér-Rao bound of a tone's frequency, docs/mapper.md).
//!
//! The same path takes a ready profile (a server's or a ROS bag's block
//! profile, a Navtech azimuth) with a [`NoiseModel`] that says how its values
//! relate to power.

// Negated comparisons are deliberate: NaN must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::config::{ConfigError, SensorConfig, Window};
use crate::constants::{NEAR_FIELD_M, SPEED_OF_LIGHT_MPS};
use crate::dsp::detect::{interpolate_peak, os_cfar_alpha, os_rank, Interpolation};
use crate::dsp::relax::{refine_group, HannKernel, CLOSE_AMPLITUDE_RATIO, CLOSE_CELLS};
use crate::dsp::RampMeanProcessor;
use rustfft::num_complex::Complex32;

/// Hann's equivalent noise bandwidth in bins: the factor by which windowing
/// widens the peak and so the frequency estimate's variance.
const HANN_ENBW_BINS: f64 = 1.5;

/// How profile values relate to received power.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseModel {
    /// Linear amplitude (FFT magnitude): power = value², noise power exponential.
    Amplitude,
    /// Log-scaled power (a Navtech azimuth: value = power in units of `db_per_unit` dB).
    LogPower { db_per_unit: f64 },
}

/// Detector settings; every default is stated in docs/mapper.md.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetParams {
    /// Design false-alarm probability per independent range cell.
    pub pfa: f64,
    /// Zero padding of each ramp's FFT (interpolated bins between independent ones).
    pub padding: u32,
    /// Guard cells each side of the cell under test, in independent (unpadded) bins.
    pub guard_bins: usize,
    /// Training cells each side, in independent bins (sampled every `padding` bins).
    pub training_bins: usize,
    /// OS-CFAR order statistic as a fraction of the training cells.
    pub rank_fraction: f64,
}

impl Default for TargetParams {
    fn default() -> Self {
        // Guard 2 bins: Hann's main lobe is ±2 bins wide. Pfa 1e-4 per cell:
        // ≈ 0.01 false alarms in the ≈ 40 independent cells of a Table 4.1 ramp.
        TargetParams { pfa: 1e-4, padding: 4, guard_bins: 2, training_bins: 8, rank_fraction: 0.75 }
    }
}

/// One detected target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub range_m: f64,
    /// One standard deviation of `range_m` (m).
    pub sigma_m: f64,
    /// Interpolated peak value in the profile's own units.
    pub amplitude: f64,
    /// Peak power over the CFAR noise estimate (linear power ratio).
    pub snr: f64,
}

/// Where a profile's values are searched and what one independent bin is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileGeometry {
    /// Spacing of the profile's bins (m).
    pub range_bin_m: f64,
    /// Bins per independent bin (the zero-padding factor; 1 without padding).
    pub padding: usize,
    /// Range resolution of the data (m): c / 2B for an FMCW ramp.
    pub resolution_m: f64,
    /// Independent looks averaged into the profile (ramps), for the range variance.
    pub looks: f64,
    /// Window's noise-bandwidth factor (1 = rectangular).
    pub enbw_bins: f64,
    pub min_range_m: f64,
    pub max_range_m: f64,
    /// Below this range (the IF high-pass edge: less than ~1.3 beat cycles per
    /// ramp) a peak is real but its position is not: σ is at least half a
    /// resolution cell there.
    pub reliable_min_range_m: f64,
}

/// Per-detection range standard deviation: the Cramér-Rao bound of a tone's
/// frequency, σ_f = (f_s/N)·√6 / (2π √SNR), in range units (one bin of an
/// unpadded ramp = one resolution cell c/2B), widened by the window's noise
/// bandwidth and reduced by the independent looks averaged.
pub fn range_sigma_m(resolution_m: f64, snr: f64, looks: f64, enbw_bins: f64) -> f64 {
    let snr = snr.max(1e-6);
    resolution_m * (6.0 * enbw_bins).sqrt() / (2.0 * std::f64::consts::PI * (looks.max(1.0) * snr).sqrt())
}

/// Hann's highest sidelobe is −31.5 dB: a peak weaker than this (power ratio,
/// −25 dB: 6.5 dB margin for noise on the sidelobe) within
/// [`SIDELOBE_REACH_BINS`] of a stronger peak is that peak's sidelobe.
const SIDELOBE_POWER_RATIO: f64 = 3.16e-3;
const SIDELOBE_REACH_BINS: usize = 8;

/// Up to this many cells an OS-CFAR window's statistic is found by counting ranks rather than a selection.
const RANK_COUNT_MAX_CELLS: usize = 20;

/// OS-CFAR statistic and its (α, E[stat]/μ) for `cells` exponential powers.
fn os_statistic(cells: &mut [f64], rank_fraction: f64, pfa: f64) -> Option<(f64, f64, f64)> {
    let m = cells.len();
    if m < 2 {
        return None;
    }
    let k = os_rank(m, rank_fraction);
    // The k-th smallest is one value however it is found; in a CFAR window's
    // few cells counting each one's rank (branch-free) is faster than sorting
    // or partitioning them.
    let stat = if m <= RANK_COUNT_MAX_CELLS {
        kth_smallest_by_rank(cells, k)
    } else {
        cells.select_nth_unstable_by(k - 1, |a, b| a.total_cmp(b));
        cells[k - 1]
    };
    let (alpha, h) = os_constants(m, k, pfa);
    Some((stat, alpha, h))
}

/// The k-th smallest (1-based) of a few values: the one that exactly k − 1
/// others precede, ties broken by position. (`<` orders them as `total_cmp`
/// does but for NaN, which goes to the sort: the same value either way.)
fn kth_smallest_by_rank(cells: &mut [f64], k: usize) -> f64 {
    if !cells.iter().any(|v| v.is_nan()) {
        for (i, &x) in cells.iter().enumerate() {
            let rank: usize = cells.iter().enumerate().map(|(j, &y)| ((y < x) | ((y == x) & (j < i))) as usize).sum();
            if rank == k - 1 {
                return x;
            }
        }
    }
    cells.sort_unstable_by(|a, b| a.total_cmp(b));
    cells[k - 1]
}

/// (m, k, Pfa bits) → (α, E[stat]/μ): solving for α takes a bisection.
type OsConstants = std::collections::HashMap<(usize, usize, u64), (f64, f64)>;

/// The last two windows' constants: a profile's windows are nearly all one
/// size (and the whole-profile window another), so most lookups skip the map.
type RecentConstants = [Option<((usize, usize, u64), (f64, f64))>; 2];

thread_local! {
    static OS_CONSTANTS: std::cell::RefCell<OsConstants> = Default::default();
    static OS_RECENT: std::cell::Cell<RecentConstants> = const { std::cell::Cell::new([None; 2]) };
}

fn os_constants(m: usize, k: usize, pfa: f64) -> (f64, f64) {
    let key = (m, k, pfa.to_bits());
    let recent = OS_RECENT.get();
    if let Some((_, v)) = recent.iter().flatten().find(|(k, _)| *k == key) {
        return *v;
    }
    let v = OS_CONSTANTS.with(|c| {
        *c.borrow_mut().entry(key).or_insert_with(|| {
            // E[k-th smallest of m exponentials] = μ · Σ_{i=m−k+1}^{m} 1/i
            let h: f64 = ((m - k + 1)..=m).map(|i| 1.0 / i as f64).sum();
            (os_cfar_alpha(m, k, pfa), h)
        })
    });
    OS_RECENT.set([Some((key, v)), recent[0]]);
    v
}

/// Two-window OS-CFAR at the local maxima of a profile. Training cells are one
/// independent bin apart (zero-padded bins are correlated). The noise is the
/// smaller of the local estimate (guard + training cells each side) and the
/// whole searched profile's median: indoors, returns fill metres of range
/// and raise any local estimate, while the median of the profile still sits
/// on the receiver noise. Peaks within a stronger peak's sidelobe envelope
/// are dropped.
pub fn detect_targets(profile: &[f32], g: &ProfileGeometry, p: &TargetParams, noise: NoiseModel) -> Vec<Target> {
    let n = profile.len();
    if n < 3 || !(g.range_bin_m > 0.0) {
        return Vec::new();
    }
    let step = g.padding.max(1);
    // Power per bin, once: a peak's training cells overlap its neighbours'.
    let powers: Vec<f64> = profile
        .iter()
        .map(|&v| {
            let v = v as f64;
            match noise {
                NoiseModel::Amplitude => v * v,
                NoiseModel::LogPower { db_per_unit } => 10f64.powf(v * db_per_unit / 10.0),
            }
        })
        .collect();
    let power = |i: usize| powers[i];
    let lo = ((g.min_range_m / g.range_bin_m).ceil().max(1.0)) as usize;
    let hi = ((g.max_range_m / g.range_bin_m).floor() as usize).min(n - 2);
    if lo > hi {
        return Vec::new();
    }
    let mut whole: Vec<f64> = (lo..=hi).step_by(step).map(power).collect();
    let global = os_statistic(&mut whole, 0.5, p.pfa).map(|(stat, alpha, h)| (alpha * stat, stat / h));
    let mut train: Vec<f64> = Vec::with_capacity(2 * p.training_bins);
    // (bin, power, noise power) of every peak above its threshold
    let mut peaks: Vec<(usize, f64, f64)> = Vec::new();
    for i in lo..=hi {
        let v = profile[i];
        if !(v > profile[i - 1] && v >= profile[i + 1]) {
            continue;
        }
        train.clear();
        for side in [-1i64, 1] {
            for k in 0..p.training_bins {
                let j = i as i64 + ((p.guard_bins + 1 + k) * step) as i64 * side;
                if j >= 0 && (j as usize) < n {
                    train.push(power(j as usize));
                }
            }
        }
        let local = os_statistic(&mut train, p.rank_fraction, p.pfa).map(|(stat, alpha, h)| (alpha * stat, stat / h));
        let best = match (local, global) {
            (Some(a), Some(b)) => {
                if a.0 <= b.0 {
                    a
                } else {
                    b
                }
            }
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => continue,
        };
        let pk = power(i);
        if pk > best.0 {
            peaks.push((i, pk, best.1.max(f64::MIN_POSITIVE)));
        }
    }
    let reach = SIDELOBE_REACH_BINS * step;
    let kept = peaks.iter().filter(|&&(i, pk, _)| {
        !peaks.iter().any(|&(j, pj, _)| pj > pk && i.abs_diff(j) <= reach && pk < pj * SIDELOBE_POWER_RATIO)
    });
    let mut targets: Vec<Target> = kept
        .map(|&(i, pk, noise_power)| {
            let (delta, amp) = match noise {
                NoiseModel::Amplitude => interpolate_peak(profile, i, Interpolation::Gaussian),
                // A log profile is already a log: a parabola through it is the Gaussian fit.
                NoiseModel::LogPower { .. } => interpolate_peak(profile, i, Interpolation::Parabolic),
            };
            let snr = pk / noise_power;
            let range_m = (i as f64 + delta) * g.range_bin_m;
            let mut sigma_m = range_sigma_m(g.resolution_m, snr, g.looks, g.enbw_bins);
            if range_m < g.reliable_min_range_m {
                sigma_m = sigma_m.max(0.5 * g.resolution_m);
            }
            Target { range_m, sigma_m, amplitude: amp, snr }
        })
        .collect();
    widen_for_neighbours(&mut targets, g.resolution_m * g.enbw_bins.max(1.0));
    targets
}

/// Two echoes closer than the window's main lobe (±`lobe_m`) pull each
/// other's peaks: up to half a resolution cell when they coincide, nothing
/// once they are a lobe apart, in proportion to the neighbour's amplitude.
/// σ is at least that bias.
fn widen_for_neighbours(targets: &mut [Target], lobe_m: f64) {
    let snapshot: Vec<(f64, f64)> = targets.iter().map(|t| (t.range_m, t.amplitude)).collect();
    for (k, t) in targets.iter_mut().enumerate() {
        let mut bias: f64 = 0.0;
        for (j, &(r, a)) in snapshot.iter().enumerate() {
            let gap = (r - t.range_m).abs();
            if j != k && gap < 2.0 * lobe_m && t.amplitude > 0.0 {
                let overlap = 1.0 - gap / (2.0 * lobe_m);
                bias = bias.max(0.25 * lobe_m * overlap * (a / t.amplitude).min(1.0));
            }
        }
        t.sigma_m = t.sigma_m.max(bias);
    }
}

/// Two echoes whose amplitudes are within [`CLOSE_AMPLITUDE_RATIO`] of each
/// other: a much weaker neighbour sits on the stronger one's flank, where a
/// wall's echo (spread over the ranges the beam spans) is wider than one tone,
/// and a refit would slide it into that flank.
fn comparable(a: &Target, b: &Target) -> bool {
    let (lo, hi) = if a.amplitude < b.amplitude { (a.amplitude, b.amplitude) } else { (b.amplitude, a.amplitude) };
    lo >= CLOSE_AMPLITUDE_RATIO * hi
}

/// Raw IF blocks → targets: comb-free profile, then [`detect_targets`], then
/// echoes closer than two resolution cells refitted together on the ramps'
/// complex spectra ([`crate::dsp::relax`]).
pub struct TargetDetector {
    proc: RampMeanProcessor,
    geometry: ProfileGeometry,
    params: TargetParams,
    kernel: HannKernel,
    spectra: Vec<Vec<Complex32>>,
}

impl TargetDetector {
    pub fn new(config: &SensorConfig, params: TargetParams) -> Result<Self, ConfigError> {
        let check = |field: &str, ok: bool, value: String, expected: &str| {
            if ok {
                Ok(())
            } else {
                Err(ConfigError { field: field.into(), value, expected: expected.into() })
            }
        };
        check("pfa", params.pfa > 0.0 && params.pfa < 0.5, params.pfa.to_string(), "a probability in (0, 0.5)")?;
        check("training_bins", (1..=64).contains(&params.training_bins), params.training_bins.to_string(), "1 … 64")?;
        check("guard_bins", params.guard_bins <= 16, params.guard_bins.to_string(), "0 … 16")?;
        check(
            "rank_fraction",
            params.rank_fraction > 0.0 && params.rank_fraction <= 1.0,
            params.rank_fraction.to_string(),
            "a fraction in (0, 1]",
        )?;
        let proc = RampMeanProcessor::new_pow2(config, params.padding, Window::Hann)?;
        // c / 2B of the bandwidth one transformed ramp sweeps
        let resolution_m = SPEED_OF_LIGHT_MPS / (2.0 * config.bandwidth_hz() * proc.swept_fraction());
        let geometry = ProfileGeometry {
            range_bin_m: proc.range_bin_m(),
            // Independent bins are 1/T apart: n_fft / ramp length padded bins.
            padding: (resolution_m / proc.range_bin_m()).round().max(1.0) as usize,
            resolution_m,
            looks: proc.n_ramps() as f64,
            enbw_bins: HANN_ENBW_BINS,
            // Searched from the near field: a wall closer than the high-pass
            // edge is still a strong, if misplaced, peak — and it blocks the beam.
            min_range_m: NEAR_FIELD_M,
            max_range_m: config.max_range_m(),
            reliable_min_range_m: config.min_range_m(),
        };
        let ramp = proc.ramp_processor();
        let kernel = HannKernel::new(ramp.samples(), ramp.fft_len());
        Ok(TargetDetector { proc, geometry, params, kernel, spectra: Vec::new() })
    }

    pub fn geometry(&self) -> &ProfileGeometry {
        &self.geometry
    }

    /// Targets of one block of `config.samples` values, nearest first.
    pub fn detect<T: Copy + Into<f32>>(&mut self, block: &[T]) -> Vec<Target> {
        let prof = self.proc.process_keeping_spectra(block, &mut self.spectra);
        let mut targets = detect_targets(&prof, &self.geometry, &self.params, NoiseModel::Amplitude);
        self.refine_close(&mut targets);
        targets
    }

    /// Each run of echoes less than [`CLOSE_CELLS`] resolution cells apart,
    /// refitted together: range and amplitude (its SNR scaled with the
    /// amplitude²). σ stays as the neighbours' widening made it: an upper
    /// bound now (what is left after the refit is up to a tenth of a cell for
    /// echoes under a cell apart, docs/mapper.md "Close echoes").
    fn refine_close(&self, targets: &mut [Target]) {
        let bin_m = self.geometry.range_bin_m;
        let close_m = CLOSE_CELLS * self.geometry.resolution_m;
        let mut start = 0;
        while start < targets.len() {
            let mut end = start + 1;
            while end < targets.len()
                && targets[end].range_m - targets[end - 1].range_m < close_m
                && comparable(&targets[end - 1], &targets[end])
            {
                end += 1;
            }
            if end - start >= 2 {
                let group = &mut targets[start..end];
                let mut at_bin: Vec<f64> = group.iter().map(|t| t.range_m / bin_m).collect();
                let mut amp: Vec<f64> = group.iter().map(|t| t.amplitude).collect();
                refine_group(&self.kernel, &self.spectra, &mut at_bin, &mut amp);
                for (t, (&b, &a)) in group.iter_mut().zip(at_bin.iter().zip(&amp)) {
                    if a > 0.0 && t.amplitude > 0.0 {
                        t.snr *= (a / t.amplitude).powi(2);
                    }
                    t.range_m = b * bin_m;
                    t.amplitude = a;
                }
            }
            start = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rank_count_finds_the_sorts_kth_smallest_with_ties_and_nan() {
        // Windows of 2..20 cells, values from a small set (many ties), some with a NaN.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as usize
        };
        for trial in 0..2000 {
            let m = 2 + next() % 19;
            let mut cells: Vec<f64> = (0..m).map(|_| (next() % 7) as f64 * 0.5).collect();
            if trial % 10 == 0 {
                cells[next() % m] = f64::NAN;
            }
            let k = 1 + next() % m;
            let mut sorted = cells.clone();
            sorted.sort_unstable_by(|a, b| a.total_cmp(b));
            let got = kth_smallest_by_rank(&mut cells, k);
            assert_eq!(got.to_bits(), sorted[k - 1].to_bits(), "m {m} k {k}");
        }
    }

    /// The IF of static targets (range, amplitude): beat tones restarting with
    /// every ramp, plus deterministic pseudo-random noise of `noise_rms`.
    fn block(cfg: &SensorConfig, targets: &[(f64, f64)], noise_rms: f64, seed: u64) -> Vec<f32> {
        let fs = cfg.sample_rate_hz();
        let t_ramp = cfg.sweep_duration_s();
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut gauss = move || {
            // Box-Muller on a 64-bit LCG: reproducible without a dependency.
            let mut u = || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (a, b) = (u(), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        (0..cfg.samples)
            .map(|i| {
                let tr = (i as f64 / fs) % t_ramp;
                let s: f64 = targets
                    .iter()
                    .map(|&(r, a)| a * (std::f64::consts::TAU * r / cfg.range_per_beat_hz_m() * tr + 0.3 * r).cos())
                    .sum();
                (s + noise_rms * gauss()) as f32
            })
            .collect()
    }

    #[test]
    fn single_target_is_found_within_3_cm_at_20_db() {
        let cfg = SensorConfig::default();
        let mut det = TargetDetector::new(&cfg, TargetParams::default()).unwrap();
        // Amplitude 100, noise rms 10 per sample: SNR after the ramp FFT ≫ 20 dB.
        // From 1.2 m (two resolution cells): closer, the real IF's mirror tone at
        // −f overlaps the Hann main lobe and pulls the peak by up to 4 cm
        // (docs/mapper.md, "Front end").
        for k in 0..40 {
            let r = 1.2 + 18.8 * (k as f64 * 0.618034).fract();
            let t = det.detect(&block(&cfg, &[(r, 100.0)], 10.0, k));
            let best = t.iter().max_by(|a, b| a.amplitude.total_cmp(&b.amplitude)).expect("a detection");
            assert!((best.range_m - r).abs() < 0.03, "target at {r}: found {}", best.range_m);
            assert!(best.snr > 100.0, "snr {}", best.snr);
            assert!(best.sigma_m > 0.0 && best.sigma_m < 0.03, "sigma {}", best.sigma_m);
        }
    }

    #[test]
    fn a_capture_shorter_than_a_ramp_finds_its_target_with_the_coarser_resolution() {
        let full = SensorConfig::default();
        let per_ramp = full.sweep_duration_s() * full.sample_rate_hz();
        let short = SensorConfig { samples: (0.75 * per_ramp) as u32, ..full.clone() };
        let mut det = TargetDetector::new(&short, TargetParams::default()).unwrap();
        let cell_m = det.geometry().resolution_m;
        let whole_cell_m = SPEED_OF_LIGHT_MPS / (2.0 * full.bandwidth_hz());
        assert!(cell_m > 1.3 * whole_cell_m, "a part of a ramp sweeps part of the bandwidth: {cell_m} m");
        for (k, r) in [2.4, 7.3, 13.9].into_iter().enumerate() {
            let t = det.detect(&block(&short, &[(r, 100.0)], 10.0, k as u64));
            let best = t.iter().max_by(|a, b| a.amplitude.total_cmp(&b.amplitude)).expect("a detection");
            assert!((best.range_m - r).abs() < 0.05, "target at {r}: found {}", best.range_m);
            assert!((best.range_m - r).abs() < 4.0 * best.sigma_m.max(0.01), "σ {} too small", best.sigma_m);
        }
    }

    #[test]
    fn two_echoes_closer_than_two_cells_are_not_pushed_apart() {
        let cfg = SensorConfig::default();
        let mut det = TargetDetector::new(&cfg, TargetParams::default()).unwrap();
        let cell_m = det.geometry().resolution_m;
        let mut worst: f64 = 0.0;
        let mut pairs = 0;
        for k in 0..60u64 {
            let r1 = 2.0 + 6.0 * (k as f64 * 0.618034).fract();
            let r2 = r1 + 1.25 * cell_m;
            let t = det.detect(&block(&cfg, &[(r1, 100.0), (r2, 80.0)], 0.0, k));
            let near = t.iter().filter(|x| (x.range_m - r1).abs() < 0.3).map(|x| x.range_m - r1).next();
            let far = t.iter().filter(|x| (x.range_m - r2).abs() < 0.3).map(|x| x.range_m - r2).next();
            if let (Some(a), Some(b)) = (near, far) {
                pairs += 1;
                worst = worst.max(a.abs()).max(b.abs());
            }
        }
        assert!(pairs >= 10, "only {pairs} pairs resolved");
        assert!(worst < 0.01, "worst error {worst:.3} m over {pairs} resolved pairs");
    }

    #[test]
    fn sigma_follows_the_cramer_rao_bound() {
        let s20 = range_sigma_m(0.6, 100.0, 1.0, 1.0);
        let s40 = range_sigma_m(0.6, 10_000.0, 1.0, 1.0);
        assert!((s20 / s40 - 10.0).abs() < 1e-9, "σ ∝ 1/√SNR");
        assert!((s20 - 0.6 * 6f64.sqrt() / (2.0 * std::f64::consts::PI * 10.0)).abs() < 1e-12);
        assert!(range_sigma_m(0.6, 100.0, 4.0, 1.0) < s20, "more looks, less variance");
    }

    #[test]
    fn two_equal_targets_1_5_m_apart_are_both_found() {
        let cfg = SensorConfig::default();
        let mut det = TargetDetector::new(&cfg, TargetParams::default()).unwrap();
        for (k, r0) in [3.1, 6.73, 11.4].into_iter().enumerate() {
            let t = det.detect(&block(&cfg, &[(r0, 100.0), (r0 + 1.5, 100.0)], 3.0, k as u64));
            for r in [r0, r0 + 1.5] {
                assert!(t.iter().any(|d| (d.range_m - r).abs() < 0.1), "{r} missing in {t:?}");
            }
        }
    }

    #[test]
    fn target_between_comb_lines_gives_one_detection() {
        let cfg = SensorConfig::default();
        let mut det = TargetDetector::new(&cfg, TargetParams::default()).unwrap();
        // Block bins are 0.2 m, comb lines 3 bins apart: 4.3 m is between two.
        let bin = cfg.range_bin_m();
        let r = (4.3 / (3.0 * bin)).floor() * 3.0 * bin + 1.5 * bin;
        let t = det.detect(&block(&cfg, &[(r, 200.0)], 2.0, 7));
        assert_eq!(t.len(), 1, "{t:?}");
        assert!((t[0].range_m - r).abs() < 0.03);
    }

    #[test]
    fn noise_alone_rarely_detects() {
        let cfg = SensorConfig::default();
        let mut det = TargetDetector::new(&cfg, TargetParams::default()).unwrap();
        let n: usize = (0..200).map(|k| det.detect(&block(&cfg, &[], 20.0, 1000 + k)).len()).sum();
        // ≈ 40 independent cells per block at Pfa 1e-4 → 0.8 expected in 200 blocks.
        assert!(n <= 6, "{n} false alarms in 200 noise blocks");
    }

    #[test]
    fn bad_params_name_the_field() {
        let cfg = SensorConfig::default();
        let e = TargetDetector::new(&cfg, TargetParams { pfa: 0.0, ..Default::default() }).err().unwrap();
        assert_eq!(e.field, "pfa");
    }
}
