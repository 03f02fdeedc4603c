//! Branch-free log2 / exp2 for f32 in the cell loop, accurate to a few 1e-7
//! relative (near f32 precision), several times faster than libm's powf.

/// log2(x) for finite x > 0 (normal numbers).
#[inline(always)]
pub fn log2(x: f32) -> f32 {
    // Split x = 2^e · m with m ∈ [√½, √2) without a branch (a data-dependent
    // branch here mispredicts half the time): offset the bits by √½'s bits.
    const SQRT_HALF_BITS: u32 = 0x3f35_04f3;
    let ix = x.to_bits().wrapping_sub(SQRT_HALF_BITS);
    let e = (ix as i32) >> 23;
    let m = f32::from_bits((ix & 0x007f_ffff).wrapping_add(SQRT_HALF_BITS));
    // log2 m = 2 atanh(t) / ln 2, t = (m − 1)/(m + 1), |t| ≤ 0.1716: the odd
    // series to t⁷ with 2/ln 2 folded into the coefficients, evaluated with
    // Estrin's scheme (two independent halves joined by t⁴: the cell loop is
    // bound by this dependency chain, which is shorter than Horner's).
    const A1: f32 = 2.0 * std::f32::consts::LOG2_E;
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let t4 = t2 * t2;
    let s = (A1 + t2 * (A1 / 3.0)) + t4 * (A1 / 5.0 + t2 * (A1 / 7.0));
    e as f32 + t * s
}

/// 2^y = 2^n · 2^g with n = round(y), |g| ≤ ½, y clamped to −126 … 127:
/// returns (2^n, 2^g).
#[inline(always)]
fn exp2_parts(y: f32) -> (f32, f32) {
    let y = y.clamp(-126.0, 127.0);
    // Round to nearest with the 1.5·2²³ trick: adding it leaves round(y) in the
    // low mantissa bits. Only float adds and integer bit operations, so the
    // loop vectorizes (a float → int `as` cast is scalarized: it saturates).
    const MAGIC: f32 = 12_582_912.0;
    let t = y + MAGIC;
    let n = (t.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
    let g = y - (t - MAGIC);
    // 2^g on |g| ≤ ½: a degree-6 polynomial with the constant term 1 (so
    // 2^0 = 1 exactly: a zero weight leaves a cell unchanged), its other
    // coefficients fitted for least maximum relative error (1.6e-7 for the
    // Taylor series of e^(g ln 2), 2e-9 for these: f32 rounding dominates).
    // Estrin's scheme (independent pairs joined by g², g⁴) instead of Horner's:
    // the cell loop is bound by this dependency chain. (The fitted C[1]
    // rounds to ln 2 in f32.)
    const C: [f32; 7] =
        [1.0, std::f32::consts::LN_2, 0.240_226_48, 0.055_503_324, 0.009_618_437, 0.001_339_887_5, 0.000_153_533_62];
    let g2 = g * g;
    let g4 = g2 * g2;
    let lo = (C[0] + g * C[1]) + g2 * (C[2] + g * C[3]);
    let hi = (C[4] + g * C[5]) + g2 * C[6];
    (f32::from_bits(((n + 127) as u32) << 23), lo + g4 * hi)
}

/// 2^y for y in about −126 … 127 (clamped).
#[inline(always)]
pub fn exp2(y: f32) -> f32 {
    let (scale, p) = exp2_parts(y);
    scale * p
}

/// a · 2^y, with the power of two applied to `a` while the polynomial is
/// still being evaluated (off its dependency chain). Scaling by a power of
/// two is exact, so this equals `a * exp2(y)` whenever no product leaves the
/// normal range.
#[inline(always)]
pub fn mul_exp2(a: f32, y: f32) -> f32 {
    let (scale, p) = exp2_parts(y);
    (a * scale) * p
}

/// x^w for x > 0.
#[inline(always)]
pub fn pow(x: f32, w: f32) -> f32 {
    exp2(w * log2(x))
}

#[inline(always)]
pub fn ln(x: f32) -> f32 {
    log2(x) * std::f32::consts::LN_2
}

#[inline(always)]
pub fn exp(x: f32) -> f32 {
    exp2(x * std::f32::consts::LOG2_E)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_matches_libm() {
        let mut worst = 0.0f64;
        for i in 1..2000 {
            let x = 0.3 + i as f32 * 0.0012; // update factors ~0.4 … 2.7
            for k in 0..=20 {
                let w = k as f32 / 20.0;
                let a = pow(x, w) as f64;
                let b = (x as f64).powf(w as f64);
                worst = worst.max((a / b - 1.0).abs());
            }
        }
        assert!(worst < 5e-7, "worst relative error {worst}");
        for x in [1e-6f32, 0.01, 0.12, 0.5, 0.97, 1.0, 3.0, 1e6] {
            assert!((ln(x) as f64 - (x as f64).ln()).abs() < 2e-6 * (1.0 + (x as f64).ln().abs()));
            assert!((exp(ln(x)) / x - 1.0).abs() < 2e-6);
        }
    }

    #[test]
    fn exp2_and_log2_match_libm_over_wide_ranges() {
        // exp2: relative error ≤ 3e-7 over −20 … 20 (the round-to-nearest split).
        let mut worst = 0.0f64;
        for i in -200_000..=200_000 {
            let y = i as f32 * 1e-4;
            let e = (exp2(y) as f64 / 2f64.powf(y as f64) - 1.0).abs();
            worst = worst.max(e);
        }
        assert!(worst < 3e-7, "exp2 worst relative error {worst}");
        // log2: error ≤ 2.5e-7 · max(1, |log2 x|) over 1e-3 … 1e3 (f32 rounding
        // of the result included; pow's accuracy rests on it).
        let mut worst = 0.0f64;
        for i in 0..=600_000 {
            let x = 10f64.powf(-3.0 + i as f64 * 1e-5) as f32;
            let exact = (x as f64).log2();
            worst = worst.max((log2(x) as f64 - exact).abs() / exact.abs().max(1.0));
        }
        assert!(worst < 2.5e-7, "log2 worst scaled error {worst}");
    }

    #[test]
    fn mul_exp2_is_a_times_exp2_and_a_zero_exponent_is_exact() {
        assert_eq!(exp2(0.0), 1.0);
        assert_eq!(exp2(-0.0), 1.0);
        for i in -4000..=4000 {
            let y = i as f32 * 1.7e-3;
            for a in [0.05f32, 0.3, 0.5, 0.77, 0.999] {
                assert_eq!(mul_exp2(a, y).to_bits(), (a * exp2(y)).to_bits(), "a {a}, y {y}");
            }
        }
    }
}
