//! Every tunable physical constant of the simulator, with units in the names.
//! Both structs can be overridden per scene (`propagation:` / `if_chain:`).
//! Calibration of each value is explained in docs/simulator.md.

// Negated comparisons are deliberate: NaN must fail the checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::error::SimError;
use serde::{Deserialize, Serialize};

/// Antenna, radar-equation and multipath constants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PropagationParams {
    /// Horizontal −3 dB beamwidth of the two-way (transceiver) pattern (deg), thesis 6.1.1.
    pub beamwidth_3db_deg: f64,
    /// Rays span the horizontal pattern out to where the two-way power is this low (dB).
    pub fan_floor_two_way_db: f64,
    /// Rays across the fan (diffuse wall returns are sampled per ray).
    pub rays_per_beam: usize,
    /// Elevation of the vertical-pattern lobes above/below boresight (deg): main, first, second.
    pub elevation_lobe_offsets_deg: [f64; 3],
    /// Two-way power level of each lobe relative to the main lobe (dB).
    pub elevation_lobe_levels_db: [f64; 3],
    /// −3 dB full width of each vertical lobe (deg); narrow lobes leave blind spots between.
    pub elevation_lobe_width_deg: f64,
    /// RCS of the reference corner reflector that Table 6.1 is relative to (dBsm).
    pub reference_reflector_rcs_dbsm: f64,
    /// Range of the reference reflector in the Table 6.1 setup (m).
    pub reference_reflector_range_m: f64,
    /// Range of the material sample in the Table 6.1 setup (m).
    pub material_sample_range_m: f64,
    /// IF amplitude of the reference reflector at its range on boresight, in ADC
    /// codes at 0 dB AGC gain ("code0"); sets the absolute scale against noise.
    pub reference_amplitude_code0: f64,
    /// Wall echo amplitude falls as (R_sample / R)^this; 1 = large flat wall
    /// (mirror image of the sensor), 2 = small plate (point-like).
    pub wall_range_exponent: f64,
    /// Mirror paths via walls (targets and walls seen through one specular bounce).
    pub multipath_walls: bool,
    /// Image-method paths via the optional ceiling/floor planes.
    pub multipath_planes: bool,
    /// Amplitude reflection of the sensor's own front face: a strong echo bounces
    /// sensor → target → sensor → target → sensor and appears at twice the range.
    /// Its phase moves twice as fast as the direct echo's, so the two interfere
    /// with the λ/2 period of thesis 6.3.1. 0 disables.
    pub sensor_reflection_coefficient: f64,
    /// Walls with a smaller mirror coefficient produce no multipath.
    pub min_mirror_coefficient: f64,
    /// Returns weaker than the strongest by more than this are dropped (dB).
    pub min_relative_amplitude_db: f64,
    /// Nothing beyond this range is traced (m); the IF low-pass kills it anyway.
    pub max_trace_range_m: f64,
    /// Ground-range step of the patches that sample a rough floor/ceiling's
    /// clutter (`clutter_db` of the plane), per ray of the fan (m).
    pub clutter_patch_m: f64,
    /// Plane clutter is sampled out to this horizontal range (m).
    pub clutter_max_range_m: f64,
}

impl Default for PropagationParams {
    fn default() -> Self {
        PropagationParams {
            beamwidth_3db_deg: 26.0,
            fan_floor_two_way_db: -25.0,
            rays_per_beam: 25,
            elevation_lobe_offsets_deg: [0.0, 13.0, 25.0],
            elevation_lobe_levels_db: [0.0, -1.0, -4.5],
            elevation_lobe_width_deg: 6.5,
            reference_reflector_rcs_dbsm: 20.0,
            reference_reflector_range_m: 5.0,
            material_sample_range_m: 3.0,
            reference_amplitude_code0: 200.0,
            wall_range_exponent: 1.0,
            multipath_walls: true,
            multipath_planes: true,
            sensor_reflection_coefficient: 0.3,
            min_mirror_coefficient: 0.05,
            min_relative_amplitude_db: -80.0,
            max_trace_range_m: 60.0,
            clutter_patch_m: 0.1,
            clutter_max_range_m: 25.0,
        }
    }
}

/// IF band-pass, noise, AGC and ADC constants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IfChainParams {
    /// Band-pass lower −3 dB edge (Hz), thesis 4.1.2 / 6.1.2.
    pub highpass_hz: f64,
    /// Butterworth order of the high-pass part.
    pub highpass_order: u32,
    /// Band-pass upper −3 dB edge (Hz).
    pub lowpass_hz: f64,
    /// Butterworth order of the low-pass part.
    pub lowpass_order: u32,
    /// One-sided white (thermal) noise PSD at the IF input before the band-pass (code0²/Hz).
    pub noise_psd_code0_sq_per_hz: f64,
    /// Mixer flicker (1/f) noise corner (Hz): the PSD is N0·(1 + f_c/|f|), so the
    /// floor is higher for near ranges (low beat frequencies). 0 = white only.
    pub flicker_corner_hz: f64,
    /// Lowest AGC gain from code0 to ADC codes (dB).
    pub agc_min_gain_db: f64,
    /// Adjustable AGC range above the minimum (dB), thesis 4.1.2.
    pub agc_range_db: f64,
    /// The AGC aims the block's peak at this fraction of ADC full scale.
    pub agc_target_fraction: f64,
    /// Base ADC rate before decimation (samples/s); noise above the decimated
    /// Nyquist folds in because decimation picks samples.
    pub adc_base_rate_sps: f64,
}

impl Default for IfChainParams {
    fn default() -> Self {
        IfChainParams {
            highpass_hz: radarmap_core::constants::IF_HIGHPASS_HZ,
            highpass_order: 4,
            lowpass_hz: radarmap_core::constants::IF_LOWPASS_HZ,
            lowpass_order: 8,
            noise_psd_code0_sq_per_hz: 3.0e-6,
            flicker_corner_hz: 0.0,
            agc_min_gain_db: -6.0,
            agc_range_db: radarmap_core::constants::AGC_RANGE_DB,
            agc_target_fraction: 0.7,
            adc_base_rate_sps: radarmap_core::constants::ADC_BASE_RATE_SPS,
        }
    }
}

impl PropagationParams {
    /// The first invalid field, named relative to the section.
    pub fn check(&self) -> Result<(), SimError> {
        let pos = |n: &str, v: f64| -> Result<(), SimError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::invalid(n, v, "a positive number"))
            }
        };
        pos("beamwidth_3db_deg", self.beamwidth_3db_deg)?;
        pos("elevation_lobe_width_deg", self.elevation_lobe_width_deg)?;
        pos("reference_reflector_range_m", self.reference_reflector_range_m)?;
        pos("material_sample_range_m", self.material_sample_range_m)?;
        pos("reference_amplitude_code0", self.reference_amplitude_code0)?;
        pos("max_trace_range_m", self.max_trace_range_m)?;
        pos("clutter_patch_m", self.clutter_patch_m)?;
        pos("clutter_max_range_m", self.clutter_max_range_m)?;
        if !(self.fan_floor_two_way_db < -3.0) {
            return Err(SimError::invalid(
                "fan_floor_two_way_db",
                self.fan_floor_two_way_db,
                "a number of dB below -3",
            ));
        }
        if !(1..=1000).contains(&self.rays_per_beam) {
            return Err(SimError::invalid("rays_per_beam", self.rays_per_beam, "an integer in 1..=1000"));
        }
        Ok(())
    }
}

impl IfChainParams {
    /// The first invalid field, named relative to the section.
    pub fn check(&self) -> Result<(), SimError> {
        let bad = |n: &str, v: String, e: &str| Err(SimError::invalid(n, v, e));
        if !(self.highpass_hz > 0.0 && self.highpass_hz < self.lowpass_hz) {
            return bad("highpass_hz", self.highpass_hz.to_string(), "a positive frequency below lowpass_hz");
        }
        if !(1..=16).contains(&self.highpass_order) {
            return bad("highpass_order", self.highpass_order.to_string(), "an integer in 1..=16");
        }
        if !(1..=16).contains(&self.lowpass_order) {
            return bad("lowpass_order", self.lowpass_order.to_string(), "an integer in 1..=16");
        }
        if !(self.noise_psd_code0_sq_per_hz >= 0.0 && self.noise_psd_code0_sq_per_hz.is_finite()) {
            return bad(
                "noise_psd_code0_sq_per_hz",
                self.noise_psd_code0_sq_per_hz.to_string(),
                "a non-negative number",
            );
        }
        if !(self.flicker_corner_hz >= 0.0 && self.flicker_corner_hz.is_finite()) {
            return bad("flicker_corner_hz", self.flicker_corner_hz.to_string(), "a non-negative frequency");
        }
        if !(self.agc_range_db >= 0.0 && self.agc_range_db <= 120.0) {
            return bad("agc_range_db", self.agc_range_db.to_string(), "a number of dB in 0..=120");
        }
        if !(self.agc_target_fraction > 0.0 && self.agc_target_fraction <= 1.0) {
            return bad("agc_target_fraction", self.agc_target_fraction.to_string(), "a fraction in (0, 1]");
        }
        if !(self.adc_base_rate_sps > 0.0) {
            return bad("adc_base_rate_sps", self.adc_base_rate_sps.to_string(), "a positive rate");
        }
        Ok(())
    }
}
