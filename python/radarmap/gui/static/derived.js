// Derived sensor quantities, the same formulas as crates/radarmap-core/src/config.rs
// (constants from crates/radarmap-core/src/constants.rs).
export const C = {
  SPEED_OF_LIGHT_MPS: 299792458.0, DDS_CLOCK_HZ: 50.0e6, DDS_REGISTER_SCALE: 8192.0,
  PLL_MULTIPLIER: 2048.0, SLOPE_UNIT_S: 20.0e-9, BAND_LOW_HZ: 24.00e9, BAND_HIGH_HZ: 24.25e9,
  IF_HIGHPASS_HZ: 1.0e3, IF_LOWPASS_HZ: 32.0e3, ADC_BASE_RATE_SPS: 590.0e3,
  CAPTURE_LIMIT_SAMPLES: 16384, MAX_DIVISOR: 512, MAX_REGISTER: 65535, MAX_PADDING: 64,
};

export function derive(cfg) {
  const bw = cfg.bw_mhz * 1e6;
  const sweep = cfg.nincr * cfg.slope * C.SLOPE_UNIT_S;
  const fs = C.ADC_BASE_RATE_SPS / cfg.divisor;
  const perHz = C.SPEED_OF_LIGHT_MPS * sweep / (2 * bw);
  const fft = cfg.samples * cfg.padding;
  const binHz = fs / fft;
  const dur = cfg.samples / fs;
  return {
    sweep_duration_s: sweep,
    sample_rate_hz: fs,
    start_frequency_hz: C.DDS_CLOCK_HZ * cfg.fstart / C.DDS_REGISTER_SCALE * C.PLL_MULTIPLIER,
    range_bin_m: binHz * perHz,
    min_range_m: C.IF_HIGHPASS_HZ * perHz,
    max_range_m: Math.min(C.IF_LOWPASS_HZ, 0.5 * fs) * perHz,
    measurement_duration_s: dur,
    max_measurement_rate_hz: 1 / dur,
    n_bins: Math.floor(fft / 2) + 1,
  };
}

// A local preview of SensorConfig::validate (the server's answer is authoritative).
export function check(cfg) {
  const ints = { fstart: [1, C.MAX_REGISTER], slope: [1, C.MAX_REGISTER], nincr: [1, C.MAX_REGISTER],
    divisor: [1, C.MAX_DIVISOR], samples: [1, C.CAPTURE_LIMIT_SAMPLES], padding: [1, C.MAX_PADDING] };
  for (const [k, [lo, hi]] of Object.entries(ints)) {
    const v = cfg[k];
    if (!Number.isInteger(v) || v < lo || v > hi) return { field: k, message: `${k}: ${v} is invalid (expected an integer in ${lo}..=${hi})` };
  }
  if (!(Number.isFinite(cfg.bw_mhz) && cfg.bw_mhz > 0)) return { field: 'bw_mhz', message: `bw_mhz: ${cfg.bw_mhz} is invalid (expected a positive number of MHz)` };
  if (cfg.samples * cfg.divisor > C.CAPTURE_LIMIT_SAMPLES) return { field: 'samples', message: `samples: samples × divisor = ${cfg.samples * cfg.divisor} (expected ≤ ${C.CAPTURE_LIMIT_SAMPLES})` };
  const d = derive(cfg);
  if (d.start_frequency_hz < C.BAND_LOW_HZ || d.start_frequency_hz > C.BAND_HIGH_HZ) return { field: 'fstart', message: `fstart: ${cfg.fstart} starts the sweep outside 24.00–24.25 GHz` };
  if (d.start_frequency_hz + cfg.bw_mhz * 1e6 > C.BAND_HIGH_HZ + 1) return { field: 'bw_mhz', message: `bw_mhz: the sweep would end above 24.25 GHz` };
  return null;
}

export function fmt(key, v) {
  if (v === undefined || v === null || !Number.isFinite(v)) return '–';
  switch (key) {
    case 'range_bin_m': return `${(v * 100).toFixed(2)} cm`;
    case 'min_range_m': case 'max_range_m': return `${v.toFixed(2)} m`;
    case 'max_measurement_rate_hz': return `${v.toFixed(1)} /s`;
    case 'sweep_duration_s': case 'measurement_duration_s': return `${(v * 1e3).toFixed(3)} ms`;
    case 'n_bins': return `${v}`;
    default: return `${v}`;
  }
}
