//! Sensor configuration (modulation, ADC, processing) and the physics derived
//! from it. Defaults are the thesis's Table 4.1.
//!
//! About STEP: eq. 4.2 makes one STEP LSB 6103.5 Hz at the DDS, i.e. 12.5 MHz
//! at RF after the ×2048 PLL, so a 250 MHz sweep over 512 increments (0.49 MHz
//! per increment) is not representable as printed. Following the thesis's
//! measurements, `bw_mhz` is taken as the physical RF sweep and STEP is kept
//! informational only ([`SensorConfig::step_register`]).

use crate::constants::*;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Modulation pattern of the DDS.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pattern {
    /// Rising ramps only; each ramp restarts at FSTART.
    Saw,
    /// Alternating rising and falling ramps; one triangle period is two ramps.
    Triangle,
}

/// Window applied to the sample block before the FFT.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    None,
    Hann,
}

/// The one error type of radarmap-core: every failure is a parameter that is
/// out of range, so it names which one, the value given and what is allowed
/// (callers read the fields to place it, e.g. under `sensor.config.`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {value} is invalid (expected {expected})")]
pub struct ConfigError {
    pub field: String,
    pub value: String,
    pub expected: String,
}

/// The Lambda's configuration: DDS registers, RF bandwidth, ADC and FFT settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    pub pattern: Pattern,
    /// DDS FSTART register: F_start = 50 MHz · FSTART / 2^13 at the DDS, ×2048 at RF.
    pub fstart: u32,
    /// DDS SLOPE register: duration of one frequency increment in 20 ns units.
    pub slope: u32,
    /// DDS NINCR register: frequency increments per ramp.
    pub nincr: u32,
    /// Physical RF sweep bandwidth of one ramp (MHz).
    pub bw_mhz: f64,
    /// ADC decimation divisor applied to the 590 ksps base rate.
    pub divisor: u32,
    /// Samples per measurement after decimation.
    pub samples: u32,
    /// FFT zero-padding factor (FFT length = samples · padding).
    pub padding: u32,
    pub window: Window,
}

impl Default for SensorConfig {
    fn default() -> Self {
        // Thesis Table 4.1.
        SensorConfig {
            pattern: Pattern::Saw,
            fstart: 1920,
            slope: 128,
            nincr: 512,
            bw_mhz: 250.0,
            divisor: 8,
            samples: 288,
            padding: 1,
            window: Window::None,
        }
    }
}

fn err(field: &str, value: impl fmt::Display, expected: impl Into<String>) -> ConfigError {
    ConfigError { field: field.to_string(), value: value.to_string(), expected: expected.into() }
}

fn check_range(field: &str, value: u32, low: u32, high: u32) -> Result<(), ConfigError> {
    if value < low || value > high {
        return Err(err(field, value, format!("an integer in {low}..={high}")));
    }
    Ok(())
}

impl SensorConfig {
    /// Checks every parameter; the first violation is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_range("fstart", self.fstart, 1, MAX_REGISTER)?;
        check_range("slope", self.slope, 1, MAX_REGISTER)?;
        check_range("nincr", self.nincr, 1, MAX_REGISTER)?;
        check_range("divisor", self.divisor, 1, MAX_DIVISOR)?;
        check_range("samples", self.samples, 1, CAPTURE_LIMIT_SAMPLES)?;
        check_range("padding", self.padding, 1, MAX_PADDING)?;
        if !(self.bw_mhz.is_finite() && self.bw_mhz > 0.0) {
            return Err(err("bw_mhz", self.bw_mhz, "a positive number of MHz"));
        }
        let raw = self.samples as u64 * self.divisor as u64;
        if raw > CAPTURE_LIMIT_SAMPLES as u64 {
            return Err(err(
                "samples",
                format!("{} (× divisor {} = {} raw samples)", self.samples, self.divisor, raw),
                format!("samples × divisor ≤ {CAPTURE_LIMIT_SAMPLES}"),
            ));
        }
        let start_hz = self.start_frequency_hz();
        if !(BAND_LOW_HZ..=BAND_HIGH_HZ).contains(&start_hz) {
            let lo = (BAND_LOW_HZ * DDS_REGISTER_SCALE / DDS_CLOCK_HZ / PLL_MULTIPLIER).ceil() as u32;
            let hi = (BAND_HIGH_HZ * DDS_REGISTER_SCALE / DDS_CLOCK_HZ / PLL_MULTIPLIER).floor() as u32;
            return Err(err(
                "fstart",
                format!("{} ({:.4} GHz)", self.fstart, start_hz / 1e9),
                format!("{lo}..={hi} so the sweep starts inside 24.00–24.25 GHz"),
            ));
        }
        let stop_hz = start_hz + self.bandwidth_hz();
        if stop_hz > BAND_HIGH_HZ + 1.0 {
            let room_mhz = (BAND_HIGH_HZ - start_hz) / 1e6;
            return Err(err(
                "bw_mhz",
                format!("{} (sweep {:.4}–{:.4} GHz)", self.bw_mhz, start_hz / 1e9, stop_hz / 1e9),
                format!("at most {room_mhz:.3} MHz so the sweep ends by 24.25 GHz"),
            ));
        }
        Ok(())
    }

    /// RF sweep bandwidth of one ramp (Hz).
    pub fn bandwidth_hz(&self) -> f64 {
        self.bw_mhz * 1e6
    }

    /// Duration of one ramp T = NINCR · SLOPE · 20 ns (s), eq. 4.4.
    pub fn sweep_duration_s(&self) -> f64 {
        self.nincr as f64 * self.slope as f64 * SLOPE_UNIT_S
    }

    /// RF start frequency (Hz), eq. 4.1 × PLL.
    pub fn start_frequency_hz(&self) -> f64 {
        DDS_CLOCK_HZ * self.fstart as f64 / DDS_REGISTER_SCALE * PLL_MULTIPLIER
    }

    /// Mid-sweep RF frequency (Hz), used for the wavelength and Doppler.
    pub fn center_frequency_hz(&self) -> f64 {
        self.start_frequency_hz() + 0.5 * self.bandwidth_hz()
    }

    /// Carrier wavelength at mid-sweep (m).
    pub fn wavelength_m(&self) -> f64 {
        SPEED_OF_LIGHT_MPS / self.center_frequency_hz()
    }

    /// Sweep slope (Hz/s).
    pub fn chirp_rate_hz_per_s(&self) -> f64 {
        self.bandwidth_hz() / self.sweep_duration_s()
    }

    /// Informational STEP register value the server would program (eq. 4.2);
    /// see the module docs for why it cannot reproduce `bw_mhz` exactly.
    pub fn step_register(&self) -> u32 {
        let step_rf_hz = self.bandwidth_hz() / self.nincr as f64;
        (step_rf_hz / PLL_MULTIPLIER * DDS_REGISTER_SCALE / DDS_CLOCK_HZ).round() as u32
    }

    /// Decimated sample rate (samples/s).
    pub fn sample_rate_hz(&self) -> f64 {
        ADC_BASE_RATE_SPS / self.divisor as f64
    }

    /// Range per Hz of beat frequency, c·T/(2·BW) (m/Hz), eq. 3.5.
    pub fn range_per_beat_hz_m(&self) -> f64 {
        SPEED_OF_LIGHT_MPS * self.sweep_duration_s() / (2.0 * self.bandwidth_hz())
    }

    /// FFT length after zero padding.
    pub fn fft_len(&self) -> usize {
        self.samples as usize * self.padding as usize
    }

    /// Number of range bins in a profile: bins 0..=N/2 of the real FFT.
    pub fn n_bins(&self) -> usize {
        self.fft_len() / 2 + 1
    }

    /// Spacing of the FFT bins in beat frequency (Hz).
    pub fn bin_hz(&self) -> f64 {
        self.sample_rate_hz() / self.fft_len() as f64
    }

    /// Range spacing of the profile's bins (m).
    pub fn range_bin_m(&self) -> f64 {
        self.bin_hz() * self.range_per_beat_hz_m()
    }

    /// Range of the 1 kHz high-pass edge (m): closer targets are suppressed.
    pub fn min_range_m(&self) -> f64 {
        IF_HIGHPASS_HZ * self.range_per_beat_hz_m()
    }

    /// Largest measurable range (m): the lower of the 32 kHz low-pass and Nyquist.
    pub fn max_range_m(&self) -> f64 {
        IF_LOWPASS_HZ.min(0.5 * self.sample_rate_hz()) * self.range_per_beat_hz_m()
    }

    /// Maximum unambiguous range c·T/2 (m), eq. 3.4.
    pub fn max_unambiguous_range_m(&self) -> f64 {
        0.5 * SPEED_OF_LIGHT_MPS * self.sweep_duration_s()
    }

    /// Apparent range shift per m/s of closing speed on a rising ramp (m per m/s):
    /// Doppler f_D = 2v/λ times the range-per-Hz factor.
    pub fn doppler_range_shift_m_per_mps(&self) -> f64 {
        2.0 / self.wavelength_m() * self.range_per_beat_hz_m()
    }

    /// Time to acquire one measurement's samples (s).
    pub fn measurement_duration_s(&self) -> f64 {
        self.samples as f64 / self.sample_rate_hz()
    }

    /// Largest measurement rate the sensor can sustain (measurements/s).
    pub fn max_measurement_rate_hz(&self) -> f64 {
        1.0 / self.measurement_duration_s()
    }

    /// Ramps contained in one measurement (may be fractional).
    pub fn ramps_per_measurement(&self) -> f64 {
        self.measurement_duration_s() / self.sweep_duration_s()
    }

    /// Range of every profile bin (m), length [`Self::n_bins`].
    pub fn range_axis_m(&self) -> Vec<f64> {
        let bin_m = self.range_bin_m();
        (0..self.n_bins()).map(|i| i as f64 * bin_m).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn table_4_1_derived_values_match_the_thesis() {
        let c = SensorConfig::default();
        c.validate().unwrap();
        assert!(close(c.sweep_duration_s(), 1.31072e-3, 1e-9));
        assert!(close(c.start_frequency_hz(), 24.0e9, 1.0));
        assert!(close(c.sample_rate_hz(), 73_750.0, 1e-6));
        assert!(close(c.range_bin_m(), 0.20, 0.005), "{}", c.range_bin_m());
        assert!(close(c.measurement_duration_s(), 3.905e-3, 1e-5));
        assert!(close(c.max_measurement_rate_hz(), 256.0, 0.5));
        assert!(close(c.min_range_m(), 0.79, 0.02));
        assert!(close(c.max_range_m(), 25.2, 0.1));
        assert!(close(c.doppler_range_shift_m_per_mps(), 0.12, 0.01));
        assert!(c.max_unambiguous_range_m() > 1e5);
        assert_eq!(c.n_bins(), 145);
    }

    #[test]
    fn nyquist_limits_max_range_at_high_divisor() {
        let c = SensorConfig { divisor: 16, ..Default::default() };
        // 590k/16 = 36.9 kHz -> Nyquist 18.4 kHz is below the 32 kHz low-pass.
        let expected = 0.5 * c.sample_rate_hz() * c.range_per_beat_hz_m();
        assert!(close(c.max_range_m(), expected, 1e-9));
    }

    fn rejected(c: SensorConfig, field: &str) -> ConfigError {
        let e = c.validate().expect_err("configuration should be rejected");
        assert_eq!(e.field, field, "{e}");
        assert!(!e.expected.is_empty());
        e
    }

    #[test]
    fn every_invalid_parameter_is_named() {
        let d = SensorConfig::default;
        rejected(SensorConfig { divisor: 0, ..d() }, "divisor");
        rejected(SensorConfig { divisor: 513, ..d() }, "divisor");
        let e = rejected(SensorConfig { samples: 4096, divisor: 8, ..d() }, "samples");
        assert!(e.to_string().contains("16384"), "{e}");
        rejected(SensorConfig { samples: 0, ..d() }, "samples");
        rejected(SensorConfig { slope: 0, ..d() }, "slope");
        rejected(SensorConfig { nincr: 70000, ..d() }, "nincr");
        rejected(SensorConfig { padding: 0, ..d() }, "padding");
        rejected(SensorConfig { bw_mhz: -5.0, ..d() }, "bw_mhz");
        rejected(SensorConfig { bw_mhz: f64::NAN, ..d() }, "bw_mhz");
        rejected(SensorConfig { bw_mhz: 300.0, ..d() }, "bw_mhz");
        rejected(SensorConfig { fstart: 1900, ..d() }, "fstart");
        rejected(SensorConfig { fstart: 1930, bw_mhz: 250.0, ..d() }, "bw_mhz");
        let e = rejected(SensorConfig { divisor: 600, ..d() }, "divisor");
        assert_eq!(e.to_string(), "divisor: 600 is invalid (expected an integer in 1..=512)");
    }

    #[test]
    fn step_register_is_informational() {
        // 250 MHz / 512 increments is far below one 12.5 MHz STEP LSB.
        assert_eq!(SensorConfig::default().step_register(), 0);
    }
}
