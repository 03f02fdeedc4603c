//! IF sample block -> range profile (magnitude per range bin).

use crate::config::{SensorConfig, Window};
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex32;
use std::sync::Arc;

/// Turns sample blocks into range profiles for one configuration.
///
/// The block is the whole measurement (whole ramps as configured); its mean is
/// removed, the window applied, zeros appended up to `samples · padding`, and
/// the magnitude of bins 0..=N/2 returned, scaled so that a full-scale sine of
/// amplitude A on an exact bin reads A (window gain compensated).
pub struct RangeProcessor {
    samples: usize,
    fft: Arc<dyn RealToComplex<f32>>,
    window: Vec<f32>,
    scale: f32,
    input: Vec<f32>,
    spectrum: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl RangeProcessor {
    pub fn new(config: &SensorConfig) -> Self {
        Self::with_fft_len(config, config.fft_len())
    }

    /// As [`RangeProcessor::new`] but zero-padded to `n_fft` (≥ samples) points,
    /// e.g. a power of two, which transforms fastest.
    pub fn with_fft_len(config: &SensorConfig, n_fft: usize) -> Self {
        let samples = config.samples as usize;
        let n_fft = n_fft.max(samples);
        let mut planner = RealFftPlanner::<f32>::new();
        let fft = planner.plan_fft_forward(n_fft);
        let window: Vec<f32> = match config.window {
            Window::None => vec![1.0; samples],
            Window::Hann => (0..samples)
                .map(|i| {
                    let x = std::f32::consts::PI * 2.0 * i as f32 / samples as f32;
                    0.5 - 0.5 * x.cos()
                })
                .collect(),
        };
        let gain: f32 = window.iter().sum();
        let input = fft.make_input_vec();
        let spectrum = fft.make_output_vec();
        let scratch = fft.make_scratch_vec();
        RangeProcessor { samples, fft, window, scale: 2.0 / gain, input, spectrum, scratch }
    }

    /// Number of bins in each profile.
    pub fn n_bins(&self) -> usize {
        self.spectrum.len()
    }

    /// Samples expected per block.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Processes one block of `samples` values into `out` (length `n_bins`).
    pub fn process_into<T: Copy + Into<f32>>(&mut self, block: &[T], out: &mut [f32]) {
        assert_eq!(out.len(), self.n_bins(), "output length must equal n_bins");
        self.transform(block);
        // √(re² + im²), not hypot: no overflow to guard against here, and hypot
        // was a tenth of the front end's time
        for (o, c) in out.iter_mut().zip(&self.spectrum) {
            *o = c.norm_sqr().sqrt() * self.scale;
        }
    }

    /// Mean removed, windowed, zero-padded and transformed into `self.spectrum`.
    fn transform<T: Copy + Into<f32>>(&mut self, block: &[T]) {
        assert_eq!(block.len(), self.samples, "block length must equal configured samples");
        let mean = block.iter().map(|&v| v.into()).sum::<f32>() / self.samples as f32;
        for (dst, (&v, &w)) in self.input.iter_mut().zip(block.iter().zip(&self.window)) {
            *dst = (v.into() - mean) * w;
        }
        for dst in self.input[self.samples..].iter_mut() {
            *dst = 0.0;
        }
        self.fft
            .process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch)
            .expect("buffer sizes are fixed at construction");
    }

    /// As [`RangeProcessor::process_into`], but the complex spectrum (same
    /// scale: a sine of amplitude A on an exact bin reads A·e^{iφ}).
    pub fn process_complex_into<T: Copy + Into<f32>>(&mut self, block: &[T], out: &mut [Complex32]) {
        assert_eq!(out.len(), self.n_bins(), "output length must equal n_bins");
        self.transform(block);
        for (o, c) in out.iter_mut().zip(&self.spectrum) {
            *o = c * self.scale;
        }
    }

    /// Points of the (zero-padded) transform.
    pub fn fft_len(&self) -> usize {
        self.input.len()
    }

    /// Processes one block and returns a fresh profile.
    pub fn process<T: Copy + Into<f32>>(&mut self, block: &[T]) -> Vec<f32> {
        let mut out = vec![0.0; self.n_bins()];
        self.process_into(block, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_on_a_bin_reads_its_amplitude_at_that_bin() {
        let cfg = SensorConfig::default();
        let mut p = RangeProcessor::new(&cfg);
        let k = 37usize;
        let n = cfg.samples as usize;
        let block: Vec<f32> =
            (0..n).map(|i| 1000.0 * (2.0 * std::f32::consts::PI * k as f32 * i as f32 / n as f32).cos()).collect();
        let prof = p.process(&block);
        let argmax = prof.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
        assert_eq!(argmax, k);
        assert!((prof[k] - 1000.0).abs() < 1.0, "{}", prof[k]);
        assert!(prof[0] < 1e-2, "DC removed");
    }

    #[test]
    fn padding_interpolates_bins() {
        let cfg = SensorConfig { padding: 4, window: Window::Hann, ..Default::default() };
        let mut p = RangeProcessor::new(&cfg);
        assert_eq!(p.n_bins(), 288 * 4 / 2 + 1);
        let n = cfg.samples as usize;
        let f = 20.25; // between bins at padding 1, on a bin at padding 4
        let block: Vec<f32> = (0..n).map(|i| (2.0 * std::f32::consts::PI * f * i as f32 / n as f32).sin()).collect();
        let prof = p.process(&block);
        let argmax = prof.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
        assert_eq!(argmax, 81);
    }
}
