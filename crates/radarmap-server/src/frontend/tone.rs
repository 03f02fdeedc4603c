//! A tone generator standing in for the radar in pipeline tests: each target
//! is a beat tone at the frequency its range maps to (eq. 3.5), plus a
//! deterministic pseudo-random noise floor. Sample `i` encodes nothing else, so
//! tests can check the processing end to end.

use super::{AcquireMeta, AcquireRequest, FrontEnd, FrontEndError};
use radarmap_core::SensorConfig;

pub struct ToneFrontEnd {
    config: SensorConfig,
    /// (range_m, amplitude in ADC codes)
    targets: Vec<(f64, f64)>,
    noise_codes: f64,
    rng: u64,
    /// acquire() fails once for each of these sequence numbers (fault tests).
    pub fail_on: Vec<u64>,
    /// Counts configure() calls (tests).
    pub configure_calls: u64,
}

impl ToneFrontEnd {
    pub fn new(targets: Vec<(f64, f64)>) -> Self {
        ToneFrontEnd {
            config: SensorConfig::default(),
            targets,
            noise_codes: 4.0,
            rng: 0x9E37_79B9_7F4A_7C15,
            fail_on: Vec::new(),
            configure_calls: 0,
        }
    }

    fn next_noise(&mut self) -> f64 {
        // xorshift64*: deterministic, cheap.
        self.rng ^= self.rng >> 12;
        self.rng ^= self.rng << 25;
        self.rng ^= self.rng >> 27;
        let v = self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

impl Default for ToneFrontEnd {
    fn default() -> Self {
        ToneFrontEnd::new(vec![(5.0, 800.0)])
    }
}

impl FrontEnd for ToneFrontEnd {
    fn name(&self) -> String {
        "tone".into()
    }

    fn configure(&mut self, config: &SensorConfig) -> Result<(), FrontEndError> {
        self.config = config.clone();
        self.configure_calls += 1;
        Ok(())
    }

    fn acquire(&mut self, req: &AcquireRequest, buf: &mut Vec<i16>) -> Result<AcquireMeta, FrontEndError> {
        if let Some(i) = self.fail_on.iter().position(|&s| s == req.seq) {
            self.fail_on.remove(i);
            return Err(FrontEndError(format!("tone: injected failure at seq {}", req.seq)));
        }
        let n = self.config.samples as usize;
        let fs = self.config.sample_rate_hz();
        let per_hz = self.config.range_per_beat_hz_m();
        let tones: Vec<(f64, f64)> = self.targets.iter().map(|&(r, a)| (r / per_hz, a)).collect();
        buf.clear();
        buf.reserve(n);
        for i in 0..n {
            let t = i as f64 / fs;
            let mut v = 0.0;
            for &(f, a) in &tones {
                v += a * (2.0 * std::f64::consts::PI * f * t).sin();
            }
            v += self.noise_codes * self.next_noise();
            buf.push(v.round().clamp(-2048.0, 2047.0) as i16);
        }
        Ok(AcquireMeta::default())
    }

    fn nominal_rate_hz(&self, config: &SensorConfig) -> Option<f64> {
        // Emulates the hardware: one measurement takes its acquisition time.
        Some(config.max_measurement_rate_hz())
    }
}
