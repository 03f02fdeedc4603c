//! Saw sweeps: the non-coherent mean of per-ramp spectra.
//!
//! Every ramp restarts the sweep, so a static scene's IF repeats with the ramp
//! period T and the spectrum of a block of several ramps is a comb of lines
//! 1/T apart (≈ 3 bins at Table 4.1; the thesis's "stripey" bins). A
//! max-response detector on the block then lands on the comb line nearest
//! the target, up to ±1.5 bins off. Transforming each whole ramp alone and
//! averaging the magnitudes removes the comb: the envelope's peak is at the
//! target's beat frequency. This is the "better detection" the thesis asks
//! for in 4.4.2; the server's block profile stays as the thesis computes it.

use crate::config::{ConfigError, SensorConfig, Window};
use crate::dsp::triangle::{half_config, mean_of_ramps, mean_of_ramps_with, split_ramps, TriangleOptions};
use crate::dsp::RangeProcessor;
use rustfft::num_complex::Complex32;
use std::ops::Range;

/// The shortest capture transformed as a part of one ramp: fewer samples
/// resolve too little (16 samples at Table 4.1 sweep a sixth of the bandwidth:
/// 3.6 m resolution cells).
pub const MIN_PARTIAL_RAMP_SAMPLES: usize = 16;

/// Averages the magnitude spectra of the whole ramps of a saw block.
pub struct RampMeanProcessor {
    ramps: Vec<Range<usize>>,
    swept_fraction: f64,
    proc: RangeProcessor,
    range_bin_m: f64,
    buf: Vec<f32>,
    samples: usize,
}

impl RampMeanProcessor {
    /// `padding` zero-pads each ramp's FFT (a ramp is short: ≈ 97 samples at
    /// Table 4.1). Fails unless the block holds at least one whole ramp.
    pub fn new(config: &SensorConfig, padding: u32, window: Window) -> Result<Self, ConfigError> {
        Self::build(config, padding, window, false)
    }

    /// As [`RampMeanProcessor::new`], padded to the next power of two at least
    /// `padding` × the ramp length (a prime ramp length transforms slowly).
    pub fn new_pow2(config: &SensorConfig, padding: u32, window: Window) -> Result<Self, ConfigError> {
        Self::build(config, padding, window, true)
    }

    fn build(config: &SensorConfig, padding: u32, window: Window, pow2: bool) -> Result<Self, ConfigError> {
        if padding == 0 || padding > crate::constants::MAX_PADDING {
            return Err(ConfigError {
                field: "padding".into(),
                value: padding.to_string(),
                expected: format!("an integer in 1..={}", crate::constants::MAX_PADDING),
            });
        }
        let split = split_ramps(config);
        let mut ramps: Vec<Range<usize>> = split.up.iter().chain(&split.down).cloned().collect();
        ramps.sort_by_key(|r| r.start);
        let mut ramp_len = split.min_ramp_len();
        let samples = config.samples as usize;
        let per_ramp = config.sweep_duration_s() * config.sample_rate_hz();
        let mut swept_fraction = 1.0;
        if ramps.is_empty() && samples >= MIN_PARTIAL_RAMP_SAMPLES {
            // A capture shorter than one ramp holds no restart (it starts with
            // the sweep): its IF is one beat tone throughout, so the block is its
            // own ramp, sweeping the share samples / ramp of the bandwidth.
            ramps.push(0..samples);
            ramp_len = samples;
            swept_fraction = samples as f64 / per_ramp;
        }
        if ramps.is_empty() || ramp_len < 2 {
            return Err(ConfigError {
                field: "samples".into(),
                value: config.samples.to_string(),
                expected: format!("at least {MIN_PARTIAL_RAMP_SAMPLES} samples"),
            });
        }
        let opts = TriangleOptions { padding, window, ..Default::default() };
        let ramp_cfg = half_config(config, ramp_len, &opts);
        let n_fft = if pow2 { (ramp_len * padding as usize).next_power_of_two() } else { ramp_cfg.fft_len() };
        Ok(RampMeanProcessor {
            swept_fraction,
            proc: RangeProcessor::with_fft_len(&ramp_cfg, n_fft),
            range_bin_m: ramp_cfg.sample_rate_hz() / n_fft as f64 * ramp_cfg.range_per_beat_hz_m(),
            buf: Vec::with_capacity(ramp_len),
            samples: config.samples as usize,
            ramps,
        })
    }

    /// Range spacing of the averaged profile (m).
    pub fn range_bin_m(&self) -> f64 {
        self.range_bin_m
    }

    /// Bins in the averaged profile.
    pub fn n_bins(&self) -> usize {
        self.proc.n_bins()
    }

    /// Number of ramps averaged per block (whole ramps, or the one part of a
    /// ramp a capture shorter than a ramp holds).
    pub fn n_ramps(&self) -> usize {
        self.ramps.len()
    }

    /// Share of the sweep's bandwidth one transformed ramp covers: 1 for whole
    /// ramps (to the sample), samples / ramp for a capture shorter than a ramp.
    /// The range resolution is c / (2 B · this).
    pub fn swept_fraction(&self) -> f64 {
        self.swept_fraction
    }

    /// Averaged profile of one block of `config.samples` values.
    pub fn process<T: Copy + Into<f32>>(&mut self, block: &[T]) -> Vec<f32> {
        assert_eq!(block.len(), self.samples, "block length must equal configured samples");
        mean_of_ramps(&mut self.proc, &self.ramps, block, &mut self.buf)
    }

    /// As [`RampMeanProcessor::process`], also leaving each ramp's complex
    /// spectrum (the same scale) in `spectra` — one per ramp, `n_bins` each.
    pub fn process_keeping_spectra<T: Copy + Into<f32>>(
        &mut self,
        block: &[T],
        spectra: &mut Vec<Vec<Complex32>>,
    ) -> Vec<f32> {
        assert_eq!(block.len(), self.samples, "block length must equal configured samples");
        let bins = self.proc.n_bins();
        spectra.resize_with(self.ramps.len(), Vec::new);
        spectra.iter_mut().for_each(|spec| spec.resize(bins, Complex32::new(0.0, 0.0)));
        mean_of_ramps_with(&mut self.proc, &self.ramps, block, &mut self.buf, |proc, k, samples, prof| {
            let spec = &mut spectra[k];
            proc.process_complex_into(samples, spec);
            prof.iter_mut().zip(spec.iter()).for_each(|(p, c)| *p = c.norm_sqr().sqrt());
        })
    }

    /// The range processor of one ramp (its window and transform length).
    pub fn ramp_processor(&self) -> &RangeProcessor {
        &self.proc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SensorConfig;

    /// The IF of one static target: a beat tone restarting with every ramp.
    fn ramp_periodic_tone(cfg: &SensorConfig, range_m: f64) -> Vec<f32> {
        let fs = cfg.sample_rate_hz();
        let t_ramp = cfg.sweep_duration_s();
        let f_beat = range_m / cfg.range_per_beat_hz_m();
        (0..cfg.samples)
            .map(|i| {
                let t = i as f64 / fs;
                let tr = t % t_ramp;
                (1000.0 * (2.0 * std::f64::consts::PI * f_beat * tr + 0.7).cos()) as f32
            })
            .collect()
    }

    #[test]
    fn ramp_mean_peak_is_within_one_bin_where_the_block_peak_is_not() {
        let cfg = SensorConfig::default();
        let mut block_proc = RangeProcessor::new(&cfg);
        let mut mean_proc = RampMeanProcessor::new(&cfg, 4, Window::Hann).unwrap();
        assert_eq!(mean_proc.n_ramps(), 2);
        let bin = cfg.range_bin_m();
        let mut worst_block = 0.0f64;
        let mut worst_mean = 0.0f64;
        for i in 0..60 {
            let r = 2.0 + 0.29 * i as f64;
            let x = ramp_periodic_tone(&cfg, r);
            let argmax = |p: &[f32]| p.iter().enumerate().skip(3).max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
            let b = block_proc.process(&x);
            worst_block = worst_block.max((argmax(&b) as f64 * bin - r).abs());
            let m = mean_proc.process(&x);
            worst_mean = worst_mean.max((argmax(&m) as f64 * mean_proc.range_bin_m() - r).abs());
        }
        assert!(worst_mean <= bin, "ramp mean worst error {worst_mean:.3} m");
        // The comb: the block's peak can be more than a bin off.
        assert!(worst_block > bin, "block worst error {worst_block:.3} m");
    }

    #[test]
    fn too_few_samples_are_named() {
        let cfg = SensorConfig { samples: (MIN_PARTIAL_RAMP_SAMPLES - 1) as u32, ..Default::default() };
        let e = RampMeanProcessor::new(&cfg, 4, Window::Hann).err().unwrap();
        assert_eq!(e.field, "samples");
        assert!(e.expected.contains(&MIN_PARTIAL_RAMP_SAMPLES.to_string()), "{}", e.expected);
    }

    #[test]
    fn a_capture_shorter_than_a_ramp_is_its_own_ramp() {
        let cfg = SensorConfig { samples: 60, ..Default::default() };
        let per_ramp = cfg.sweep_duration_s() * cfg.sample_rate_hz();
        assert!(per_ramp > 60.0, "the test needs a capture shorter than one ramp ({per_ramp} samples)");
        let mut proc = RampMeanProcessor::new(&cfg, 4, Window::Hann).unwrap();
        assert_eq!(proc.n_ramps(), 1);
        assert!((proc.swept_fraction() - 60.0 / per_ramp).abs() < 1e-12);
        // one resolution cell of the bandwidth the 60 samples sweep
        let cell_m = crate::constants::SPEED_OF_LIGHT_MPS / (2.0 * cfg.bandwidth_hz() * proc.swept_fraction());
        for r in [3.1, 7.3, 12.45] {
            let m = proc.process(&ramp_periodic_tone(&cfg, r));
            let peak = m.iter().enumerate().skip(3).max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
            let err = (peak as f64 * proc.range_bin_m() - r).abs();
            assert!(err <= 0.5 * cell_m, "target at {r} m peaks {err:.3} m off (cell {cell_m:.2} m)");
        }
    }
}
