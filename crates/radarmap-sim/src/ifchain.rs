//! IF synthesis: a coherent sum of beat tones, the 1–32 kHz band-pass (per tone,
//! analytically), band-limited thermal noise, AGC and the 12-bit ADC, sampled
//! directly at the decimated rate (590 ksps / divisor).
//!
//! Each echo at range R(t) = R0 + ṙ·t has delay τ(t) = 2R(t)/c. On a rising
//! ramp the mixer output phase is 2π(S·τ·t_ramp + F_start·τ); on a falling ramp
//! 2π(F_stop·τ − S·τ·t_ramp). Every measurement restarts the modulation at
//! t = 0 and every ramp restarts the sweep, so the IF is periodic per ramp
//! (for static scenes) — the origin of the thesis's "stripey" unused bins — and
//! the carrier term 4πR/λ makes millimetre moves change the interference.
//! Within a ramp, τ is frozen at its ramp-start value for the S·τ·t term (the
//! neglected range migration is S·2ṙ/c·T² ≈ 0.002 cycles at 1 m/s); the
//! F·τ(t) term keeps ṙ, which is the Doppler shift 2ṙ/λ.

use crate::params::IfChainParams;
use crate::propagation::{Return, ReturnSource};
use radarmap_core::constants::SPEED_OF_LIGHT_MPS;
use radarmap_core::{Pattern, SensorConfig};
use rand::Rng;
use rand_distr::StandardNormal;
use realfft::{ComplexToReal, RealFftPlanner};
use rustfft::num_complex::Complex64;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

/// Butterworth band-pass response at signed frequency `f_hz` (H(−f) = H(f)*).
pub fn bandpass_response(p: &IfChainParams, f_hz: f64) -> Complex64 {
    butter_lowpass(f_hz / p.lowpass_hz, p.lowpass_order) * butter_highpass(f_hz / p.highpass_hz, p.highpass_order)
}

fn butter_poles(n: u32) -> impl Iterator<Item = Complex64> {
    (1..=n).map(move |k| Complex64::from_polar(1.0, PI * (2 * k + n - 1) as f64 / (2 * n) as f64))
}

/// H(s) = Π (−p_k)/(s − p_k) at s = jΩ.
fn butter_lowpass(omega: f64, n: u32) -> Complex64 {
    let s = Complex64::new(0.0, omega);
    butter_poles(n).fold(Complex64::new(1.0, 0.0), |acc, p| acc * (-p) / (s - p))
}

/// Low-pass with s → 1/s: H(s) = Π (−p_k s)/(1 − p_k s).
fn butter_highpass(omega: f64, n: u32) -> Complex64 {
    let s = Complex64::new(0.0, omega);
    let one = Complex64::new(1.0, 0.0);
    butter_poles(n).fold(one, |acc, p| acc * (-p * s) / (one - p * s))
}

/// One ramp's sample span within the measurement.
#[derive(Clone, Copy, Debug)]
struct RampSpan {
    n0: usize,
    n1: usize,
    /// Time of the ramp's start since the measurement start (s).
    t_start_s: f64,
    /// Time of sample n0 since the ramp start (s).
    t_first_s: f64,
    rising: bool,
}

/// Per-measurement IF information.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct IfInfo {
    pub agc_gain_db: f64,
    /// Samples that hit the ADC rails.
    pub clipped_samples: usize,
}

/// Synthesizes raw IF blocks for one configuration; reuses its buffers.
pub struct IfChain {
    params: IfChainParams,
    n: usize,
    dt_s: f64,
    chirp_hz_per_s: f64,
    f_start_hz: f64,
    f_stop_hz: f64,
    spans: Vec<RampSpan>,
    /// Noise std per rfft bin (code0), including folding of noise above Nyquist.
    noise_bin_std: Vec<f64>,
    irfft: Arc<dyn ComplexToReal<f64>>,
    spec: Vec<Complex64>,
    noise: Vec<f64>,
    scratch: Vec<Complex64>,
    x: Vec<f64>,
    g_min: f64,
    g_max: f64,
}

impl IfChain {
    pub fn new(config: &SensorConfig, params: &IfChainParams) -> Self {
        let n = config.samples as usize;
        let fs = params.adc_base_rate_sps / config.divisor as f64;
        let dt_s = 1.0 / fs;
        let ramp_s = config.sweep_duration_s();
        let mut spans = Vec::new();
        let mut k = 0usize;
        loop {
            let t0 = k as f64 * ramp_s;
            let n0 = (t0 / dt_s - 1e-9).ceil().max(0.0) as usize;
            if n0 >= n {
                break;
            }
            let n1 = ((((k + 1) as f64 * ramp_s) / dt_s - 1e-9).ceil() as usize).min(n);
            if n1 > n0 {
                let rising = config.pattern == Pattern::Saw || k.is_multiple_of(2);
                spans.push(RampSpan { n0, n1, t_start_s: t0, t_first_s: n0 as f64 * dt_s - t0, rising });
            }
            k += 1;
        }
        // Noise PSD seen after picking every divisor-th sample: Σ over aliases of |H|².
        let n_bins = n / 2 + 1;
        let df = fs / n as f64;
        let f_top = params.adc_base_rate_sps / 2.0;
        let noise_bin_std = (0..n_bins)
            .map(|k| {
                let f = k as f64 * df;
                let mut h2 = 0.0;
                let mut m = 0.0;
                // Relative PSD shape: white plus mixer flicker noise.
                let shape = |fa: f64| 1.0 + params.flicker_corner_hz / fa.abs().max(1.0);
                while m * fs - f <= f_top {
                    h2 += bandpass_response(params, f + m * fs).norm_sqr() * shape(f + m * fs);
                    if m > 0.0 {
                        h2 += bandpass_response(params, m * fs - f).norm_sqr() * shape(m * fs - f);
                    }
                    m += 1.0;
                }
                // E|X_k|² = PSD·|H|²·Δf/2 for interior bins of the unnormalised inverse FFT.
                let var = params.noise_psd_code0_sq_per_hz * h2 * df / 2.0;
                if k == 0 {
                    0.0
                } else {
                    var.sqrt()
                }
            })
            .collect();
        let mut planner = RealFftPlanner::<f64>::new();
        let irfft = planner.plan_fft_inverse(n);
        let spec = irfft.make_input_vec();
        let noise = irfft.make_output_vec();
        let scratch = irfft.make_scratch_vec();
        let g_min = 10f64.powf(params.agc_min_gain_db / 20.0);
        let g_max = g_min * 10f64.powf(params.agc_range_db / 20.0);
        IfChain {
            params: params.clone(),
            n,
            dt_s,
            chirp_hz_per_s: config.chirp_rate_hz_per_s(),
            f_start_hz: config.start_frequency_hz(),
            f_stop_hz: config.start_frequency_hz() + config.bandwidth_hz(),
            spans,
            noise_bin_std,
            irfft,
            spec,
            noise,
            scratch,
            x: vec![0.0; n],
            g_min,
            g_max,
        }
    }

    pub fn samples(&self) -> usize {
        self.n
    }

    /// Adds the filtered tones of `returns` to the internal buffer (code0).
    fn add_tones<R: Rng>(&mut self, returns: &[Return], rng: &mut R) {
        let c = SPEED_OF_LIGHT_MPS;
        for r in returns {
            // A rough wall's diffuse return is the sum of many facets whose phases
            // change with sub-wavelength motion: a new random phase per measurement,
            // so averaged measurements add it in power (thesis 6.2.2's smooth −4 dB).
            let speckle = if matches!(r.source, ReturnSource::WallDiffuse(_)) { rng.gen::<f64>() * TAU } else { 0.0 };
            for sp in &self.spans {
                let tau = 2.0 * (r.range_m + r.range_rate_mps * sp.t_start_s) / c;
                let (f0, sign) = if sp.rising { (self.f_start_hz, 1.0) } else { (self.f_stop_hz, -1.0) };
                // Beat frequency in this ramp (signed) including Doppler from F·τ(t).
                let f_beat = sign * self.chirp_hz_per_s * tau + 2.0 * r.range_rate_mps * f0 / c;
                let h = bandpass_response(&self.params, f_beat);
                let amp = r.amplitude * h.norm();
                if amp < 1e-12 {
                    continue;
                }
                let carrier = (f0 * tau).fract() * TAU;
                let w = TAU * f_beat;
                let ph = carrier + speckle + w * sp.t_first_s + h.arg();
                let (mut zi, mut zr) = (amp * ph.sin(), amp * ph.cos());
                let (si, cr) = (w * self.dt_s).sin_cos();
                for x in &mut self.x[sp.n0..sp.n1] {
                    *x += zr;
                    let nr = zr * cr - zi * si;
                    zi = zr * si + zi * cr;
                    zr = nr;
                }
            }
        }
    }

    /// Adds band-limited thermal noise: Gaussian bins shaped by |H| in the frequency domain.
    fn add_noise<R: Rng>(&mut self, rng: &mut R) {
        if self.params.noise_psd_code0_sq_per_hz <= 0.0 {
            return;
        }
        let last = self.spec.len() - 1;
        for (k, (b, &sd)) in self.spec.iter_mut().zip(&self.noise_bin_std).enumerate() {
            let re: f64 = rng.sample(StandardNormal);
            let im: f64 = rng.sample(StandardNormal);
            *b = if k == 0 {
                Complex64::new(0.0, 0.0)
            } else if k == last && self.n.is_multiple_of(2) {
                Complex64::new(re * sd, 0.0)
            } else {
                Complex64::new(re * sd * std::f64::consts::FRAC_1_SQRT_2, im * sd * std::f64::consts::FRAC_1_SQRT_2)
            };
        }
        self.irfft
            .process_with_scratch(&mut self.spec, &mut self.noise, &mut self.scratch)
            .expect("buffer sizes are fixed at construction");
        for (x, v) in self.x.iter_mut().zip(&self.noise) {
            *x += v;
        }
    }

    /// Synthesizes one measurement into `out` (length `samples`).
    pub fn synthesize<R: Rng>(&mut self, returns: &[Return], rng: &mut R, out: &mut [i16]) -> IfInfo {
        assert_eq!(out.len(), self.n, "output length must equal config.samples");
        self.x.iter_mut().for_each(|v| *v = 0.0);
        self.add_tones(returns, rng);
        self.add_noise(rng);
        // AGC: one gain per measurement, within its range, aiming the peak at the target level.
        let peak = self.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let full_scale = 2047.0;
        let gain = if peak > 0.0 {
            (self.params.agc_target_fraction * full_scale / peak).clamp(self.g_min, self.g_max)
        } else {
            self.g_max
        };
        let mut clipped = 0;
        for (o, &v) in out.iter_mut().zip(&self.x) {
            let q = (v * gain).round();
            if !(-2048.0..=2047.0).contains(&q) {
                clipped += 1;
            }
            *o = q.clamp(-2048.0, 2047.0) as i16;
        }
        IfInfo { agc_gain_db: 20.0 * gain.log10(), clipped_samples: clipped }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_edges_are_minus_3_db_and_conjugate_symmetric() {
        let p = IfChainParams::default();
        let db = |f: f64| 20.0 * bandpass_response(&p, f).norm().log10();
        assert!((db(1000.0) + 3.01).abs() < 0.05, "{}", db(1000.0));
        assert!((db(32000.0) + 3.01).abs() < 0.05, "{}", db(32000.0));
        assert!(db(8000.0).abs() < 0.01);
        let h = bandpass_response(&p, 5000.0);
        let hn = bandpass_response(&p, -5000.0);
        assert!((h - hn.conj()).norm() < 1e-12);
    }

    #[test]
    fn ramps_cover_the_block() {
        let cfg = SensorConfig::default();
        let ch = IfChain::new(&cfg, &IfChainParams::default());
        assert_eq!(ch.spans.len(), 3);
        assert_eq!(ch.spans[0].n0, 0);
        assert_eq!(ch.spans.last().unwrap().n1, 288);
        for w in ch.spans.windows(2) {
            assert_eq!(w[0].n1, w[1].n0);
        }
    }
}
