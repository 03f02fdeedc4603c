//! Triangle sweeps: separate range and Doppler from the rising and falling ramps.
//!
//! A measurement restarts the modulation at t = 0, so sample i (time i/f_s)
//! belongs to ramp k = floor(i/(f_s·T)); even ramps rise, odd ramps fall. Whole
//! ramps of each kind are concatenated and range-processed separately.
//!
//! Sign (docs/conventions.md, range rate positive when receding): the beat on a
//! rising ramp is S·2R/c + 2v/λ, so the apparent range is R_up = R + k·v with
//! k = `doppler_range_shift_m_per_mps`; on a falling ramp R_down = R − k·v.
//! Hence R = (R_up + R_down)/2 and v = (R_up − R_down)/(2k); an approaching
//! target (v < 0) appears closer on the rising ramp, as the thesis says.

use crate::config::{ConfigError, Pattern, SensorConfig, Window};
use crate::dsp::detect::{max_response, DetectOptions, Detection, Detector};
use crate::dsp::RangeProcessor;
use std::ops::Range;

/// How the two half-profiles are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleOptions {
    /// Zero-padding factor of each half's FFT: one ramp is short (≈ 97 samples
    /// at Table 4.1), so padding plus interpolation are needed for fine ranges.
    pub padding: u32,
    /// Window of each half; Hann keeps the negative-frequency image and
    /// neighbours out of the peak interpolation.
    pub window: Window,
    pub combine: Combine,
}

/// How several ramps of one kind make one half-profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// Concatenate the ramps' samples and transform once (what the server does
    /// with a saw block). The beat phase jumps at ramp joins, so with more than
    /// one ramp the spectrum is "stripey": peaks snap to multiples of 1/T.
    Concatenate,
    /// Transform each ramp alone and average the magnitudes (non-coherent
    /// integration): one ramp's resolution, no stripes.
    MeanMagnitude,
}

impl Default for TriangleOptions {
    fn default() -> Self {
        TriangleOptions { padding: 16, window: Window::Hann, combine: Combine::Concatenate }
    }
}

/// The whole rising and falling ramps of one block, as sample index ranges.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RampSplit {
    pub up: Vec<Range<usize>>,
    pub down: Vec<Range<usize>>,
}

impl RampSplit {
    /// Concatenated sample indices of the ramps of one kind.
    pub fn indices(ramps: &[Range<usize>]) -> Vec<usize> {
        ramps.iter().flat_map(|r| r.clone()).collect()
    }

    /// Shortest whole ramp (samples); ramps differ by one sample when f_s·T is fractional.
    pub fn min_ramp_len(&self) -> usize {
        self.up.iter().chain(&self.down).map(|r| r.len()).min().unwrap_or(0)
    }
}

/// Splits a block of `config.samples` into whole rising and falling ramps.
pub fn split_ramps(config: &SensorConfig) -> RampSplit {
    let per_ramp = config.sweep_duration_s() * config.sample_rate_hz();
    let n = config.samples as usize;
    let eps = 1e-9;
    let mut split = RampSplit { up: vec![], down: vec![] };
    let mut k = 0usize;
    // Ramp k spans [kT, (k+1)T): samples ceil(k·s) .. ceil((k+1)·s).
    while (k + 1) as f64 * per_ramp <= n as f64 + eps {
        let start = (k as f64 * per_ramp - eps).ceil() as usize;
        let end = (((k + 1) as f64 * per_ramp - eps).ceil() as usize).min(n);
        if k & 1 == 0 {
            split.up.push(start..end)
        } else {
            split.down.push(start..end)
        }
        k += 1;
    }
    split
}

/// (range_m, range_rate_mps) from the apparent ranges of the two ramps.
pub fn range_and_rate(config: &SensorConfig, up_range_m: f64, down_range_m: f64) -> (f64, f64) {
    let k = config.doppler_range_shift_m_per_mps();
    (0.5 * (up_range_m + down_range_m), (up_range_m - down_range_m) / (2.0 * k))
}

/// The two half-profiles of one block.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleProfiles {
    pub up: Vec<f32>,
    pub down: Vec<f32>,
    pub up_range_bin_m: f64,
    pub down_range_bin_m: f64,
}

/// One target seen on both ramps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleEstimate {
    /// True range: mean of the apparent ranges (m).
    pub range_m: f64,
    /// Range rate, positive receding (m/s).
    pub range_rate_mps: f64,
    pub up: Detection,
    pub down: Detection,
}

/// Range-processes the rising and falling halves of triangle-sweep blocks.
pub struct TriangleProcessor {
    config: SensorConfig,
    split: RampSplit,
    combine: Combine,
    up: RangeProcessor,
    down: RangeProcessor,
    up_range_bin_m: f64,
    down_range_bin_m: f64,
    buf: Vec<f32>,
}

/// Mean magnitude of each ramp's profile; ramps are cut to their common length.
pub(crate) fn mean_of_ramps<T: Copy + Into<f32>>(
    proc: &mut RangeProcessor,
    ramps: &[Range<usize>],
    block: &[T],
    buf: &mut Vec<f32>,
) -> Vec<f32> {
    mean_of_ramps_with(proc, ramps, block, buf, |proc, _, samples, prof| proc.process_into(samples, prof))
}

/// The mean over the ramps of the magnitude profile `profile` makes of each
/// ramp's samples (given the processor, the ramp's index, its samples and the
/// profile to fill); ramps are cut to their common length.
pub(crate) fn mean_of_ramps_with<T: Copy + Into<f32>>(
    proc: &mut RangeProcessor,
    ramps: &[Range<usize>],
    block: &[T],
    buf: &mut Vec<f32>,
    mut profile: impl FnMut(&mut RangeProcessor, usize, &[f32], &mut [f32]),
) -> Vec<f32> {
    let n = proc.samples();
    let mut acc = vec![0.0f32; proc.n_bins()];
    let mut prof = vec![0.0f32; proc.n_bins()];
    for (k, r) in ramps.iter().enumerate() {
        buf.clear();
        buf.extend(block[r.start..r.start + n].iter().map(|&v| v.into()));
        profile(proc, k, buf, &mut prof);
        acc.iter_mut().zip(&prof).for_each(|(a, p)| *a += p);
    }
    acc.iter_mut().for_each(|a| *a /= ramps.len() as f32);
    acc
}

pub(crate) fn half_config(config: &SensorConfig, n: usize, opts: &TriangleOptions) -> SensorConfig {
    SensorConfig { samples: n as u32, padding: opts.padding, window: opts.window, ..config.clone() }
}

impl TriangleProcessor {
    /// Fails unless the pattern is triangle and the block holds at least one
    /// whole rising and one whole falling ramp.
    pub fn new(config: &SensorConfig, opts: &TriangleOptions) -> Result<Self, ConfigError> {
        if config.pattern != Pattern::Triangle {
            return Err(ConfigError {
                field: "pattern".into(),
                value: "saw".into(),
                expected: "triangle for up/down ramp processing".into(),
            });
        }
        if opts.padding == 0 {
            return Err(ConfigError {
                field: "padding".into(),
                value: "0".into(),
                expected: "a positive zero-padding factor".into(),
            });
        }
        let split = split_ramps(config);
        if split.up.is_empty() || split.down.is_empty() {
            let per_ramp = config.sweep_duration_s() * config.sample_rate_hz();
            return Err(ConfigError {
                field: "samples".into(),
                value: config.samples.to_string(),
                expected: format!(
                    "at least {} samples (two whole ramps of {:.1} samples)",
                    (2.0 * per_ramp - 1e-9).ceil(),
                    per_ramp
                ),
            });
        }
        let (n_up, n_down) = match opts.combine {
            Combine::Concatenate => (split.up.iter().map(|r| r.len()).sum(), split.down.iter().map(|r| r.len()).sum()),
            Combine::MeanMagnitude => (split.min_ramp_len(), split.min_ramp_len()),
        };
        let up_cfg = half_config(config, n_up, opts);
        let down_cfg = half_config(config, n_down, opts);
        Ok(TriangleProcessor {
            config: config.clone(),
            combine: opts.combine,
            up: RangeProcessor::new(&up_cfg),
            down: RangeProcessor::new(&down_cfg),
            up_range_bin_m: up_cfg.range_bin_m(),
            down_range_bin_m: down_cfg.range_bin_m(),
            buf: Vec::with_capacity(config.samples as usize),
            split,
        })
    }

    pub fn split(&self) -> &RampSplit {
        &self.split
    }

    /// Half-profiles of one block of `config.samples` values.
    pub fn profiles<T: Copy + Into<f32>>(&mut self, block: &[T]) -> TriangleProfiles {
        assert_eq!(block.len(), self.config.samples as usize, "block length must equal configured samples");
        let (up, down) = match self.combine {
            Combine::Concatenate => {
                self.buf.clear();
                self.buf.extend(self.split.up.iter().flat_map(|r| r.clone()).map(|i| block[i].into()));
                let up = self.up.process(&self.buf);
                self.buf.clear();
                self.buf.extend(self.split.down.iter().flat_map(|r| r.clone()).map(|i| block[i].into()));
                (up, self.down.process(&self.buf))
            }
            Combine::MeanMagnitude => {
                let up = mean_of_ramps(&mut self.up, &self.split.up, block, &mut self.buf);
                (up, mean_of_ramps(&mut self.down, &self.split.down, block, &mut self.buf))
            }
        };
        TriangleProfiles { up, down, up_range_bin_m: self.up_range_bin_m, down_range_bin_m: self.down_range_bin_m }
    }

    fn half_opts(base: &DetectOptions, bin_m: f64) -> DetectOptions {
        DetectOptions { range_bin_m: bin_m, ..*base }
    }

    /// The strongest target on each ramp (max response within the window of
    /// `opts`, whose `range_bin_m` is ignored), combined into range and rate.
    pub fn estimate<T: Copy + Into<f32>>(&mut self, block: &[T], opts: &DetectOptions) -> Option<TriangleEstimate> {
        let p = self.profiles(block);
        let up = *max_response(&p.up, &Self::half_opts(opts, p.up_range_bin_m)).detections.first()?;
        let down = *max_response(&p.down, &Self::half_opts(opts, p.down_range_bin_m)).detections.first()?;
        let (range_m, range_rate_mps) = range_and_rate(&self.config, up.range_m, down.range_m);
        Some(TriangleEstimate { range_m, range_rate_mps, up, down })
    }

    /// Every target found by `detector` on both ramps, paired greedily from the
    /// strongest: an up detection pairs with the closest unused down detection
    /// within the Doppler shift of `max_speed_mps` (2·k·v_max apart at most).
    pub fn estimate_all<T: Copy + Into<f32>>(
        &mut self,
        block: &[T],
        detector: &Detector,
        opts: &DetectOptions,
        max_speed_mps: f64,
    ) -> Vec<TriangleEstimate> {
        let p = self.profiles(block);
        let mut up = detector.run(&p.up, &Self::half_opts(opts, p.up_range_bin_m)).detections;
        let down = detector.run(&p.down, &Self::half_opts(opts, p.down_range_bin_m)).detections;
        up.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
        // One (padded) bin of slack for interpolation error on top of the Doppler gate.
        let gate_m = 2.0 * self.config.doppler_range_shift_m_per_mps() * max_speed_mps.abs()
            + self.up_range_bin_m.max(self.down_range_bin_m);
        let mut used = vec![false; down.len()];
        let mut out = Vec::new();
        for u in up {
            let best = down
                .iter()
                .enumerate()
                .filter(|(j, d)| !used[*j] && (d.range_m - u.range_m).abs() <= gate_m)
                .min_by(|a, b| (a.1.range_m - u.range_m).abs().total_cmp(&(b.1.range_m - u.range_m).abs()));
            if let Some((j, d)) = best {
                used[j] = true;
                let (range_m, range_rate_mps) = range_and_rate(&self.config, u.range_m, d.range_m);
                out.push(TriangleEstimate { range_m, range_rate_mps, up: u, down: *d });
            }
        }
        out.sort_by(|a, b| a.range_m.total_cmp(&b.range_m));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::detect::{CfarParams, Interpolation};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn triangle_cfg() -> SensorConfig {
        SensorConfig { pattern: Pattern::Triangle, ..Default::default() }
    }

    /// IF block of point targets (range_m, range_rate_mps, amplitude) on a
    /// triangle sweep from the beat phase 2π·f_tx(t)·2R(t)/c, with f_tx rising
    /// on even ramps and falling on odd ones and R(t) = R + v·t.
    fn synth(cfg: &SensorConfig, targets: &[(f64, f64, f64)], noise: f64, seed: u64) -> Vec<i16> {
        let fs = cfg.sample_rate_hz();
        let t_ramp = cfg.sweep_duration_s();
        let (f0, bw) = (cfg.start_frequency_hz(), cfg.bandwidth_hz());
        let c = crate::constants::SPEED_OF_LIGHT_MPS;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..cfg.samples as usize)
            .map(|i| {
                let t = i as f64 / fs;
                let ramp = (t / t_ramp).floor() as usize;
                let x = t / t_ramp - ramp as f64;
                let f_tx = if ramp.is_multiple_of(2) { f0 + bw * x } else { f0 + bw * (1.0 - x) };
                let mut v = noise * (rng.gen::<f64>() - 0.5) * 3.46;
                for &(r, rate, a) in targets {
                    let tau = 2.0 * (r + rate * t) / c;
                    v += a * (std::f64::consts::TAU * (f_tx * tau)).cos();
                }
                v.round().clamp(-2048.0, 2047.0) as i16
            })
            .collect()
    }

    #[test]
    fn table_4_1_triangle_has_one_whole_ramp_each_way() {
        let s = split_ramps(&triangle_cfg());
        // 96.67 samples per ramp; 288 samples end before ramp 2 does.
        assert_eq!(s.up, vec![0..97]);
        assert_eq!(s.down, vec![97..194]);
        let longer = SensorConfig { samples: 600, ..triangle_cfg() };
        let s = split_ramps(&longer);
        assert_eq!((s.up.len(), s.down.len()), (3, 3));
        assert_eq!(RampSplit::indices(&s.up).len() + RampSplit::indices(&s.down).len(), 580);
        assert_eq!(s.min_ramp_len(), 96);
    }

    #[test]
    fn recovers_range_and_rate_with_the_right_sign() {
        let cfg = triangle_cfg();
        let mut p = TriangleProcessor::new(&cfg, &TriangleOptions::default()).unwrap();
        let opts = DetectOptions::for_config(&cfg);
        for &(r, v) in &[(5.0, 1.0), (5.0, -1.0), (8.3, 0.0), (12.7, -2.5), (3.1, 0.4)] {
            let block = synth(&cfg, &[(r, v, 800.0)], 4.0, 9);
            let e = p.estimate(&block, &opts).unwrap();
            assert!((e.range_m - r).abs() < 0.05, "R {r} v {v}: range {}", e.range_m);
            assert!((e.range_rate_mps - v).abs() < 0.1, "R {r} v {v}: rate {}", e.range_rate_mps);
            if v < 0.0 {
                assert!(e.up.range_m < e.down.range_m, "approaching looks closer on the rising ramp");
            }
        }
    }

    #[test]
    fn longer_blocks_pair_several_targets() {
        // Concatenated ramps are stripey (peaks snap to 1/T); average magnitudes instead.
        let cfg = SensorConfig { samples: 600, ..triangle_cfg() };
        let topts = TriangleOptions { combine: Combine::MeanMagnitude, ..Default::default() };
        let mut p = TriangleProcessor::new(&cfg, &topts).unwrap();
        let opts = DetectOptions { interpolation: Interpolation::Gaussian, ..DetectOptions::for_config(&cfg) };
        let block = synth(&cfg, &[(4.0, 1.0, 600.0), (10.0, -0.5, 400.0)], 2.0, 1);
        let det = Detector::OsCfar(crate::dsp::detect::OsCfarParams {
            cfar: CfarParams { guard_cells: 48, training_cells: 64, pfa: 1e-6 },
            rank_fraction: 0.75,
        });
        let est = p.estimate_all(&block, &det, &opts, 3.0);
        let near =
            est.iter().find(|e| (e.range_m - 4.0).abs() < 0.1).unwrap_or_else(|| panic!("4 m target in {est:?}"));
        let far = est.iter().find(|e| (e.range_m - 10.0).abs() < 0.1).expect("10 m target");
        assert!((near.range_rate_mps - 1.0).abs() < 0.1, "{near:?}");
        assert!((far.range_rate_mps + 0.5).abs() < 0.1, "{far:?}");
    }

    #[test]
    fn rejects_saw_and_too_short_blocks() {
        let e = TriangleProcessor::new(&SensorConfig::default(), &TriangleOptions::default()).err().unwrap();
        assert_eq!(e.field, "pattern");
        let short = SensorConfig { samples: 150, ..triangle_cfg() };
        let e = TriangleProcessor::new(&short, &TriangleOptions::default()).err().unwrap();
        assert_eq!(e.field, "samples");
        assert!(e.expected.contains("194"), "{e}");
    }
}
