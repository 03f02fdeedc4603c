//! Target detection over one range profile (linear amplitudes, see
//! docs/conventions.md): maximum response, fixed threshold, CA-CFAR, OS-CFAR.
//!
//! Every detector returns a [`DetectionResult`]: the detections and the
//! threshold it applied at every bin (amplitude units, NaN outside the searched
//! bins) so a viewer can draw it over the profile.
//!
//! CFAR noise model: square-law detection of complex Gaussian noise, i.e. the
//! power |a|² of a noise bin is exponentially distributed. The scale factor α
//! multiplies a power statistic of the training cells; the amplitude threshold
//! is sqrt(α · statistic).

use crate::config::SensorConfig;

/// Sub-bin peak interpolation from the peak bin and its two neighbours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Report the bin centre.
    None,
    /// Parabola through the linear amplitudes.
    Parabolic,
    /// Parabola through the log amplitudes. Identical offset to a parabola on
    /// dB (dB is a scaled log); exact for a Gaussian-shaped peak (Hann window).
    Gaussian,
}

/// Where to search and how to report ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectOptions {
    /// Range spacing of the profile's bins (m).
    pub range_bin_m: f64,
    /// Closest range searched (m); bins below are never detected.
    pub min_range_m: f64,
    /// Farthest range searched (m).
    pub max_range_m: f64,
    /// Keep only local maxima among the cells above threshold (one detection
    /// per peak instead of one per cell).
    pub peaks_only: bool,
    pub interpolation: Interpolation,
}

impl DetectOptions {
    /// The sensor's measurable range [min_range_m, max_range_m] at its bin spacing.
    pub fn for_config(config: &SensorConfig) -> Self {
        DetectOptions {
            range_bin_m: config.range_bin_m(),
            min_range_m: config.min_range_m(),
            max_range_m: config.max_range_m(),
            peaks_only: true,
            interpolation: Interpolation::Gaussian,
        }
    }

    /// Inclusive bin window searched in a profile of `n_bins`; None if empty.
    pub fn bin_window(&self, n_bins: usize) -> Option<(usize, usize)> {
        if n_bins == 0 || self.range_bin_m.is_nan() || self.range_bin_m <= 0.0 {
            return None;
        }
        let lo = (self.min_range_m / self.range_bin_m).ceil().max(0.0) as usize;
        let hi_f = (self.max_range_m / self.range_bin_m).floor();
        if hi_f < 0.0 {
            return None;
        }
        let hi = (hi_f as usize).min(n_bins - 1);
        (lo <= hi).then_some((lo, hi))
    }
}

/// One detected target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Bin index of the cell.
    pub bin: usize,
    /// Interpolated (fractional) bin of the peak.
    pub bin_frac: f64,
    /// Range of the interpolated peak (m).
    pub range_m: f64,
    /// Interpolated peak amplitude (the bin's amplitude without interpolation).
    pub amplitude: f64,
    /// Threshold applied at this bin (amplitude units).
    pub threshold: f64,
}

/// Detections plus the per-bin threshold (NaN outside the searched bins).
#[derive(Clone, Debug, PartialEq)]
pub struct DetectionResult {
    pub detections: Vec<Detection>,
    pub threshold: Vec<f64>,
}

/// CFAR window geometry and the design false-alarm probability.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CfarParams {
    /// Cells skipped on each side of the cell under test (target spill-over).
    pub guard_cells: usize,
    /// Noise-estimate cells on each side, beyond the guard cells.
    pub training_cells: usize,
    /// Design probability of false alarm per cell, in (0, 1).
    pub pfa: f64,
}

impl Default for CfarParams {
    fn default() -> Self {
        CfarParams { guard_cells: 2, training_cells: 8, pfa: 1e-3 }
    }
}

/// OS-CFAR: CFAR geometry plus which order statistic estimates the noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OsCfarParams {
    pub cfar: CfarParams,
    /// Rank of the order statistic as a fraction of the training cells
    /// (k = ceil(fraction · N)); 3/4 is the textbook choice.
    pub rank_fraction: f64,
}

impl Default for OsCfarParams {
    fn default() -> Self {
        OsCfarParams { cfar: CfarParams::default(), rank_fraction: 0.75 }
    }
}

/// The detectors by name, for callers that choose at run time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Detector {
    MaxResponse,
    /// Fixed amplitude threshold.
    Fixed {
        threshold: f64,
    },
    CaCfar(CfarParams),
    OsCfar(OsCfarParams),
}

impl Detector {
    pub fn run(&self, profile: &[f32], opts: &DetectOptions) -> DetectionResult {
        match *self {
            Detector::MaxResponse => max_response(profile, opts),
            Detector::Fixed { threshold } => fixed_threshold(profile, threshold, opts),
            Detector::CaCfar(p) => ca_cfar(profile, &p, opts),
            Detector::OsCfar(p) => os_cfar(profile, &p, opts),
        }
    }
}

/// CA-CFAR scale factor for N averaged exponential cells: α = N(Pfa^(−1/N) − 1).
pub fn ca_cfar_alpha(n_training: usize, pfa: f64) -> f64 {
    let n = n_training as f64;
    n * (pfa.powf(-1.0 / n) - 1.0)
}

/// OS-CFAR false-alarm probability of scale α with the k-th smallest of N
/// exponential cells: Pfa = Π_{i=0}^{k−1} (N−i)/(N−i+α).
pub fn os_cfar_pfa(n_training: usize, k: usize, alpha: f64) -> f64 {
    let n = n_training as f64;
    (0..k).map(|i| (n - i as f64) / (n - i as f64 + alpha)).product()
}

/// OS-CFAR scale factor solving [`os_cfar_pfa`] = pfa (bisection; Pfa falls
/// monotonically with α).
pub fn os_cfar_alpha(n_training: usize, k: usize, pfa: f64) -> f64 {
    let target = pfa.ln();
    let log_pfa = |a: f64| -> f64 {
        let n = n_training as f64;
        (0..k).map(|i| ((n - i as f64) / (n - i as f64 + a)).ln()).sum()
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while log_pfa(hi) > target && hi < 1e12 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if log_pfa(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Rank k (1-based) of the order statistic for N training cells.
pub fn os_rank(n_training: usize, rank_fraction: f64) -> usize {
    ((rank_fraction * n_training as f64).ceil() as usize).clamp(1, n_training.max(1))
}

/// Offset of the true peak from bin `k` in (−0.5, 0.5) and its amplitude.
pub fn interpolate_peak(profile: &[f32], k: usize, method: Interpolation) -> (f64, f64) {
    let b = profile[k] as f64;
    if method == Interpolation::None || k == 0 || k + 1 >= profile.len() {
        return (0.0, b);
    }
    let (a, c) = (profile[k - 1] as f64, profile[k + 1] as f64);
    let (a, b2, c) = match method {
        Interpolation::Gaussian => {
            // Tiny floor keeps ln finite on exact zeros.
            let f = |v: f64| v.max(1e-30).ln();
            (f(a), f(b), f(c))
        }
        _ => (a, b, c),
    };
    let den = a - 2.0 * b2 + c;
    if den.is_nan() || den >= 0.0 {
        return (0.0, b); // not a strict maximum: no curvature to fit
    }
    let delta = (0.5 * (a - c) / den).clamp(-0.5, 0.5);
    let peak = b2 - 0.25 * (a - c) * delta;
    let amp = if method == Interpolation::Gaussian { peak.exp() } else { peak };
    (delta, amp)
}

fn is_peak(profile: &[f32], i: usize) -> bool {
    let v = profile[i];
    let left_ok = i == 0 || v > profile[i - 1];
    let right_ok = i + 1 >= profile.len() || v >= profile[i + 1];
    left_ok && right_ok
}

fn make_detection(profile: &[f32], i: usize, threshold: f64, opts: &DetectOptions) -> Detection {
    let (delta, amp) = interpolate_peak(profile, i, opts.interpolation);
    let bin_frac = i as f64 + delta;
    Detection { bin: i, bin_frac, range_m: bin_frac * opts.range_bin_m, amplitude: amp, threshold }
}

/// Detections of every searched cell above its threshold (NaN thresholds never pass).
fn threshold_detections(profile: &[f32], threshold: Vec<f64>, opts: &DetectOptions) -> DetectionResult {
    let mut detections = Vec::new();
    if let Some((lo, hi)) = opts.bin_window(profile.len()) {
        for i in lo..=hi {
            let t = threshold[i];
            if (profile[i] as f64) > t && (!opts.peaks_only || is_peak(profile, i)) {
                detections.push(make_detection(profile, i, t, opts));
            }
        }
    }
    DetectionResult { detections, threshold }
}

/// The strongest bin within the searched window (the thesis's detector); its
/// threshold vector is the peak amplitude across the window.
pub fn max_response(profile: &[f32], opts: &DetectOptions) -> DetectionResult {
    let mut threshold = vec![f64::NAN; profile.len()];
    let Some((lo, hi)) = opts.bin_window(profile.len()) else {
        return DetectionResult { detections: vec![], threshold };
    };
    let (k, &v) = profile[lo..=hi].iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("window is non-empty");
    let k = k + lo;
    threshold[lo..=hi].iter_mut().for_each(|t| *t = v as f64);
    DetectionResult { detections: vec![make_detection(profile, k, v as f64, opts)], threshold }
}

/// Every searched cell above a fixed amplitude threshold.
pub fn fixed_threshold(profile: &[f32], level: f64, opts: &DetectOptions) -> DetectionResult {
    let mut threshold = vec![f64::NAN; profile.len()];
    if let Some((lo, hi)) = opts.bin_window(profile.len()) {
        threshold[lo..=hi].iter_mut().for_each(|t| *t = level);
    }
    threshold_detections(profile, threshold, opts)
}

/// Training-cell powers around cell `i` (guard cells excluded), clipped at the
/// profile ends; the caller's α must match the count returned.
fn training_powers(profile: &[f32], i: usize, p: &CfarParams, out: &mut Vec<f64>) {
    out.clear();
    let n = profile.len();
    let g = p.guard_cells;
    let t = p.training_cells;
    // Left side: i-g-t ..= i-g-1.
    if i > g {
        let hi = i - g - 1;
        let lo = i.saturating_sub(g + t);
        out.extend(profile[lo..=hi].iter().map(|&a| (a as f64) * (a as f64)));
    }
    // Right side: i+g+1 ..= i+g+t.
    let lo = i + g + 1;
    if lo < n {
        let hi = (i + g + t).min(n - 1);
        out.extend(profile[lo..=hi].iter().map(|&a| (a as f64) * (a as f64)));
    }
}

/// Generic CFAR sweep: `stat` turns the training powers into a noise power and
/// `alpha` gives the scale for a given training-cell count.
fn cfar(
    profile: &[f32],
    p: &CfarParams,
    opts: &DetectOptions,
    alpha: impl Fn(usize) -> f64,
    stat: impl Fn(&mut Vec<f64>) -> f64,
) -> DetectionResult {
    let mut threshold = vec![f64::NAN; profile.len()];
    if let Some((lo, hi)) = opts.bin_window(profile.len()) {
        // α depends only on the (clipped) training count: compute once per count.
        let alphas: Vec<f64> = (0..=2 * p.training_cells).map(&alpha).collect();
        let mut buf = Vec::with_capacity(2 * p.training_cells);
        for (i, t) in threshold.iter_mut().enumerate().take(hi + 1).skip(lo) {
            training_powers(profile, i, p, &mut buf);
            if buf.is_empty() {
                continue; // no noise estimate: leave NaN, never detect
            }
            let a = alphas[buf.len()];
            *t = (a * stat(&mut buf)).sqrt();
        }
    }
    threshold_detections(profile, threshold, opts)
}

/// Cell-averaging CFAR.
pub fn ca_cfar(profile: &[f32], p: &CfarParams, opts: &DetectOptions) -> DetectionResult {
    cfar(profile, p, opts, |n| ca_cfar_alpha(n, p.pfa), |v| v.iter().sum::<f64>() / v.len() as f64)
}

/// Ordered-statistic CFAR: the k-th smallest training power estimates the
/// noise, robust against neighbouring targets in the training cells.
pub fn os_cfar(profile: &[f32], p: &OsCfarParams, opts: &DetectOptions) -> DetectionResult {
    let frac = p.rank_fraction;
    cfar(
        profile,
        &p.cfar,
        opts,
        |n| {
            if n == 0 {
                f64::NAN
            } else {
                os_cfar_alpha(n, os_rank(n, frac), p.cfar.pfa)
            }
        },
        |v| {
            let k = os_rank(v.len(), frac);
            *v.select_nth_unstable_by(k - 1, |a, b| a.total_cmp(b)).1
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::RangeProcessor;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn opts_all(n: usize) -> DetectOptions {
        DetectOptions {
            range_bin_m: 1.0,
            min_range_m: 0.0,
            max_range_m: n as f64,
            peaks_only: false,
            interpolation: Interpolation::None,
        }
    }

    /// Rayleigh amplitudes: |complex Gaussian| with unit power per component.
    fn rayleigh(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
        (0..n)
            .map(|_| {
                let u: f64 = rng.gen::<f64>().max(1e-300);
                (-2.0 * u.ln()).sqrt() as f32
            })
            .collect()
    }

    #[test]
    fn ca_alpha_matches_closed_form_and_os_alpha_solves_pfa() {
        let a = ca_cfar_alpha(16, 1e-3);
        assert!((a - 16.0 * (1e-3f64.powf(-1.0 / 16.0) - 1.0)).abs() < 1e-12);
        for &(n, k, pfa) in &[(16usize, 12usize, 1e-3), (8, 6, 1e-4), (24, 18, 1e-2)] {
            let a = os_cfar_alpha(n, k, pfa);
            assert!((os_cfar_pfa(n, k, a) / pfa - 1.0).abs() < 1e-6, "n={n} k={k}");
        }
    }

    fn false_alarm_rate(det: &Detector, pfa: f64) -> f64 {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 256;
        let opts = opts_all(n);
        let (mut hits, mut tested) = (0usize, 0usize);
        // Enough cells that the expected count is ≥ 200.
        let profiles = (300.0 / (pfa * n as f64)).ceil() as usize;
        for _ in 0..profiles {
            let prof = rayleigh(&mut rng, n);
            let r = det.run(&prof, &opts);
            hits += r.detections.len();
            tested += r.threshold.iter().filter(|t| t.is_finite()).count();
        }
        hits as f64 / tested as f64
    }

    #[test]
    fn cfar_false_alarm_rate_on_noise_is_near_design() {
        for &pfa in &[1e-2, 1e-3] {
            let cfar = CfarParams { guard_cells: 2, training_cells: 8, pfa };
            let ca = false_alarm_rate(&Detector::CaCfar(cfar), pfa);
            assert!(ca > pfa / 2.0 && ca < pfa * 2.0, "CA pfa {pfa}: measured {ca}");
            let os = false_alarm_rate(&Detector::OsCfar(OsCfarParams { cfar, rank_fraction: 0.75 }), pfa);
            assert!(os > pfa / 2.0 && os < pfa * 2.0, "OS pfa {pfa}: measured {os}");
        }
    }

    #[test]
    fn cfar_false_alarm_rate_through_the_range_fft() {
        // White Gaussian IF noise through the real FFT: bins are complex Gaussian.
        let cfg = SensorConfig::default();
        let mut proc = RangeProcessor::new(&cfg);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let pfa = 1e-2;
        let det = Detector::CaCfar(CfarParams { guard_cells: 1, training_cells: 10, pfa });
        let opts = DetectOptions { peaks_only: false, ..DetectOptions::for_config(&cfg) };
        let (mut hits, mut tested) = (0usize, 0usize);
        for _ in 0..400 {
            let block: Vec<f32> = (0..cfg.samples)
                .map(|_| {
                    let (u1, u2): (f64, f64) = (rng.gen::<f64>().max(1e-300), rng.gen());
                    (50.0 * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
                })
                .collect();
            let r = det.run(&proc.process(&block), &opts);
            hits += r.detections.len();
            tested += r.threshold.iter().filter(|t| t.is_finite()).count();
        }
        let rate = hits as f64 / tested as f64;
        assert!(rate > pfa / 2.0 && rate < pfa * 2.0, "measured {rate}");
    }

    fn tone_profile(cfg: &SensorConfig, bin: f32, amp: f32, noise: f32, seed: u64) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = cfg.samples as usize;
        let block: Vec<f32> = (0..n)
            .map(|i| {
                amp * (std::f32::consts::TAU * bin * i as f32 / n as f32).cos()
                    + noise * (rng.gen::<f32>() - 0.5) * 3.46
            })
            .collect();
        RangeProcessor::new(cfg).process(&block)
    }

    #[test]
    fn every_detector_finds_a_strong_tone() {
        let cfg = SensorConfig::default();
        let prof = tone_profile(&cfg, 40.0, 500.0, 20.0, 1);
        let opts = DetectOptions::for_config(&cfg);
        let dets = [
            Detector::MaxResponse,
            Detector::Fixed { threshold: 100.0 },
            Detector::CaCfar(CfarParams::default()),
            Detector::OsCfar(OsCfarParams::default()),
        ];
        for d in dets {
            let r = d.run(&prof, &opts);
            assert_eq!(r.threshold.len(), prof.len());
            assert!(r.detections.iter().any(|x| x.bin == 40), "{d:?}: {:?}", r.detections);
            let strongest = r.detections.iter().max_by(|a, b| a.amplitude.total_cmp(&b.amplitude)).unwrap();
            assert_eq!(strongest.bin, 40);
            assert!((strongest.range_m - 40.0 * cfg.range_bin_m()).abs() < 0.05);
            assert!(r.detections.len() <= 3, "{d:?}: {} detections", r.detections.len());
        }
    }

    #[test]
    fn search_window_excludes_bins_outside_the_measurable_range() {
        let cfg = SensorConfig::default();
        let opts = DetectOptions::for_config(&cfg);
        let (lo, hi) = opts.bin_window(cfg.n_bins()).unwrap();
        assert_eq!(lo, 4); // 0.79 m / 0.2 m
        assert!(hi >= 120 && hi < cfg.n_bins(), "{hi}");
        let r = max_response(&vec![1.0; cfg.n_bins()], &opts);
        assert!(r.threshold[0].is_nan() && r.threshold[lo].is_finite());
    }

    #[test]
    fn os_cfar_sees_a_weak_target_next_to_a_strong_one() {
        // Two targets 4 bins apart: CA-CFAR's mean is raised by the strong one.
        let mut prof = vec![1.0f32; 128];
        prof[60] = 1000.0;
        prof[65] = 12.0;
        let p = CfarParams { guard_cells: 1, training_cells: 8, pfa: 1e-3 };
        let opts = opts_all(128);
        let os = os_cfar(&prof, &OsCfarParams { cfar: p, rank_fraction: 0.75 }, &opts);
        assert!(os.detections.iter().any(|d| d.bin == 65));
        let ca = ca_cfar(&prof, &p, &opts);
        assert!(!ca.detections.iter().any(|d| d.bin == 65));
    }

    #[test]
    fn interpolation_recovers_an_off_bin_tone() {
        let cfg = SensorConfig { window: crate::Window::Hann, ..Default::default() };
        let prof = tone_profile(&cfg, 30.3, 800.0, 0.0, 0);
        let (d_g, _) = interpolate_peak(&prof, 30, Interpolation::Gaussian);
        assert!((d_g - 0.3).abs() < 0.05, "gaussian {d_g}");
        let (d_p, amp) = interpolate_peak(&prof, 30, Interpolation::Parabolic);
        assert!(d_p > 0.1 && d_p < 0.5, "parabolic {d_p}");
        assert!(amp >= prof[30] as f64);
        assert_eq!(interpolate_peak(&prof, 30, Interpolation::None).0, 0.0);
    }
}
