//! Transceiver (two-way) antenna pattern of the Lambda, thesis 6.1.1.
//!
//! Horizontal: one Gaussian lobe whose two-way power is −3 dB at ±beamwidth/2.
//! Vertical: a main lobe plus first (≈ −1 dB) and second (≈ −4.5 dB) sidelobes
//! on both sides, each a narrow Gaussian, so that blind spots lie between and
//! the combined height is ≈ 60°.

use crate::params::PropagationParams;

#[derive(Clone, Debug)]
pub struct Antenna {
    /// g2h(β) = exp(−k_h β²), β in rad.
    k_h: f64,
    /// Half-angle of the ray fan (rad): the two-way pattern is at the fan floor there.
    pub fan_half_rad: f64,
    /// (centre rad, linear power level) of each vertical lobe.
    lobes: Vec<(f64, f64)>,
    k_v: f64,
    v_norm: f64,
}

impl Antenna {
    pub fn new(p: &PropagationParams) -> Self {
        let half = (p.beamwidth_3db_deg / 2.0).to_radians();
        let k_h = std::f64::consts::LN_2 / (half * half);
        let floor_lin = 10f64.powf(p.fan_floor_two_way_db / 10.0);
        let fan_half_rad = (-(floor_lin.ln()) / k_h).sqrt();
        let mut lobes = vec![(0.0, 10f64.powf(p.elevation_lobe_levels_db[0] / 10.0))];
        for i in 1..3 {
            let c = p.elevation_lobe_offsets_deg[i].to_radians();
            let l = 10f64.powf(p.elevation_lobe_levels_db[i] / 10.0);
            lobes.push((c, l));
            lobes.push((-c, l));
        }
        let hw = (p.elevation_lobe_width_deg / 2.0).to_radians();
        let k_v = std::f64::consts::LN_2 / (hw * hw);
        let mut a = Antenna { k_h, fan_half_rad, lobes, k_v, v_norm: 1.0 };
        a.v_norm = 1.0 / a.vertical_raw(0.0);
        a
    }

    /// Two-way horizontal power gain at `beta_rad` off boresight (1 on boresight).
    #[inline]
    pub fn horizontal(&self, beta_rad: f64) -> f64 {
        (-self.k_h * beta_rad * beta_rad).exp()
    }

    /// The exponent k of the horizontal pattern exp(−k β²).
    pub fn horizontal_k(&self) -> f64 {
        self.k_h
    }

    fn vertical_raw(&self, e: f64) -> f64 {
        self.lobes.iter().map(|&(c, l)| l * (-self.k_v * (e - c) * (e - c)).exp()).sum()
    }

    /// Two-way vertical power gain at elevation `elev_rad` off boresight (1 on boresight).
    #[inline]
    pub fn vertical(&self, elev_rad: f64) -> f64 {
        if elev_rad.abs() > 1.2 {
            return 0.0;
        }
        self.vertical_raw(elev_rad) * self.v_norm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn horizontal_beamwidth_is_26_deg_and_fan_reaches_minus_25_db() {
        let a = Antenna::new(&PropagationParams::default());
        let db = |g: f64| 10.0 * g.log10();
        assert!((db(a.horizontal(13f64.to_radians())) + 3.0103).abs() < 1e-3);
        assert!((db(a.horizontal(a.fan_half_rad)) + 25.0).abs() < 1e-9);
        assert!(a.fan_half_rad.to_degrees() > 30.0 && a.fan_half_rad.to_degrees() < 45.0);
    }

    #[test]
    fn vertical_has_sidelobes_and_blind_spots() {
        let a = Antenna::new(&PropagationParams::default());
        let db = |e: f64| 10.0 * a.vertical(e.to_radians()).log10();
        assert!(db(0.0).abs() < 1e-9);
        assert!((db(13.0) + 1.0).abs() < 0.3, "{}", db(13.0));
        assert!(db(25.0) < -3.5 && db(25.0) > -5.5, "{}", db(25.0));
        assert!(db(6.5) < -6.0, "blind spot {}", db(6.5));
        assert!(db(19.0) < -7.0, "blind spot {}", db(19.0));
        // ≈ 60° combined: −10 dB edge near ±30°.
        assert!(db(28.0) > -10.0 && db(33.0) < -10.0, "{} {}", db(28.0), db(33.0));
    }
}
