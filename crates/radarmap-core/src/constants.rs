//! Physical and hardware constants of the Lambda sensor (thesis ch. 4, SPEC §1).

/// Speed of light in vacuum (m/s).
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;
/// DDS reference clock (Hz); F = 50 MHz · REG / 2^13 (eq. 4.1, 4.2).
pub const DDS_CLOCK_HZ: f64 = 50.0e6;
/// DDS frequency register scale: 2^13.
pub const DDS_REGISTER_SCALE: f64 = 8192.0;
/// PLL multiplication from DDS output to RF.
pub const PLL_MULTIPLIER: f64 = 2048.0;
/// One SLOPE unit: 20 ns per frequency increment (eq. 4.4).
pub const SLOPE_UNIT_S: f64 = 20.0e-9;
/// Lower edge of the 24 GHz ISM band (Hz).
pub const BAND_LOW_HZ: f64 = 24.00e9;
/// Upper edge of the 24 GHz ISM band (Hz).
pub const BAND_HIGH_HZ: f64 = 24.25e9;
/// IF band-pass lower cut-off (Hz), confirmed by thesis experiment 6.1.2.
pub const IF_HIGHPASS_HZ: f64 = 1.0e3;
/// IF band-pass upper cut-off (Hz).
pub const IF_LOWPASS_HZ: f64 = 32.0e3;
/// ADC base sampling rate (samples/s); decimated in software by the divisor.
pub const ADC_BASE_RATE_SPS: f64 = 590.0e3;
/// Largest number of raw samples the server captures per measurement.
pub const CAPTURE_LIMIT_SAMPLES: u32 = 16384;
/// ADC resolution (bits); codes are signed around mid-scale: -2048..=2047.
pub const ADC_BITS: u32 = 12;
/// Largest ADC decimation divisor.
pub const MAX_DIVISOR: u32 = 512;
/// AGC adjustable gain range (dB).
pub const AGC_RANGE_DB: f64 = 40.0;
/// Horizontal −3 dB beamwidth of the transceiver pattern (deg), thesis 6.1.1.
pub const BEAMWIDTH_DEG: f64 = 26.0;
/// Largest register values accepted (16-bit DDS registers).
pub const MAX_REGISTER: u32 = 65535;
/// Largest FFT zero-padding factor accepted.
pub const MAX_PADDING: u32 = 64;
/// Far edge of the antenna's near field (thesis 4.2: 28.8 cm); nothing closer is searched.
pub const NEAR_FIELD_M: f64 = 0.288;
