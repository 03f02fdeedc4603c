//! What the mapper accepts: a measurement it can integrate (else a
//! `SkipReason`), and batch arrays of consistent shapes.

// Negated comparisons are deliberate so that NaN fails the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{Mapper, Measurement, RangeAxes, SkipReason};
use crate::error::Error;

/// |x|, |y| beyond this (m) cannot be a pose: it would overflow cell indices.
pub const MAX_ABS_POSITION_M: f64 = 1.0e6;

impl Mapper {
    pub fn validate(m: &Measurement) -> Result<(), SkipReason> {
        let [x, y, z] = m.sensor_xyz_m;
        if !(x.is_finite() && y.is_finite() && z.is_finite() && m.bearing_rad.is_finite()) {
            return Err(SkipReason::NonFinitePose);
        }
        if x.abs() > MAX_ABS_POSITION_M || y.abs() > MAX_ABS_POSITION_M {
            return Err(SkipReason::PoseOutOfRange);
        }
        if !(m.beamwidth_rad > 0.0 && m.beamwidth_rad < std::f64::consts::PI) {
            return Err(SkipReason::BadBeamwidth);
        }
        if m.range_m.len() != m.profile.len() {
            return Err(SkipReason::LengthMismatch);
        }
        if m.range_m.len() < 2 {
            return Err(SkipReason::TooShort);
        }
        if !m.range_m.iter().all(|r| r.is_finite()) || m.range_m.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(SkipReason::RangeAxisNotIncreasing);
        }
        if !m.profile.iter().all(|a| a.is_finite()) {
            return Err(SkipReason::NonFiniteProfile);
        }
        Ok(())
    }
}

/// The shapes of a batch (`Mapper::integrate_batch`): n poses, n × n_bins
/// profile values, and a range axis of n_bins (shared) or n × n_bins (per row).
pub(super) fn check_batch(
    sensor_xyz_m: &[[f64; 3]],
    bearing_rad: &[f64],
    beamwidth_rad: &[f64],
    range_m: RangeAxes,
    profiles: &[f32],
    n_bins: usize,
) -> Result<(), Error> {
    let n = sensor_xyz_m.len();
    if bearing_rad.len() != n || beamwidth_rad.len() != n {
        return Err(Error::PoseLengths { bearing: bearing_rad.len(), beamwidth: beamwidth_rad.len(), poses: n });
    }
    if profiles.len() != n * n_bins {
        return Err(Error::invalid("profiles", format!("{} values", profiles.len()), format!("{n} × {n_bins}")));
    }
    match range_m {
        RangeAxes::Shared(r) if r.len() != n_bins => {
            return Err(Error::invalid("range_m", format!("length {}", r.len()), format!("{n_bins} = profile bins")))
        }
        RangeAxes::PerRow(r) if r.len() != n * n_bins => {
            return Err(Error::invalid("range_m", format!("{} values", r.len()), format!("{n} × {n_bins}")))
        }
        _ => {}
    }
    Ok(())
}
