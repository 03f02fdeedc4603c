//! The beam as the carving cell loops see it from a cell offset: the two-way
//! gain and the orientation bin of the line of sight.

use super::ORIENTATION_BINS;
use crate::fastmath;

/// The beam's pattern and orientation bins as seen from a cell offset (dx, dy).
#[derive(Clone, Copy)]
pub(super) struct BeamShape {
    ux: f32,
    uy: f32,
    /// G²(φ) = 2^(−gain_k φ²): a Gaussian beam, −3 dB one way at ±beamwidth/2.
    gain_k: f32,
    bins_per_rad: f32,
    /// Boresight bearing mod π.
    bearing: f32,
}

impl BeamShape {
    pub(super) fn new(bearing_rad: f64, beamwidth_rad: f64) -> Self {
        let h = 0.5 * beamwidth_rad;
        BeamShape {
            ux: bearing_rad.cos() as f32,
            uy: bearing_rad.sin() as f32,
            gain_k: (2.0 / (h * h)) as f32,
            bins_per_rad: (ORIENTATION_BINS as f64 / std::f64::consts::PI) as f32,
            bearing: bearing_rad.rem_euclid(std::f64::consts::PI) as f32,
        }
    }

    /// sin of the angle from the boresight to the cell (positive clockwise).
    #[inline(always)]
    pub(super) fn sin_off(&self, dx: f32, dy: f32, d: f32) -> f32 {
        (dx * self.uy - dy * self.ux) / d
    }

    /// Two-way power gain towards the cell; φ² ≈ s²(1 + s²/3) from s = sin φ
    /// (no square root needed).
    #[inline(always)]
    pub(super) fn gain(&self, dx: f32, dy: f32) -> f32 {
        let cross = dx * self.uy - dy * self.ux;
        let s2 = cross * cross / (dx * dx + dy * dy).max(1e-12);
        fastmath::exp2(-self.gain_k * s2 * (1.0 + s2 * (1.0 / 3.0)))
    }

    /// End (exclusive) of the run of cells k0.. of a row chunk of n cells that
    /// share orientation bin `b` (binary search: the bin is monotone along a row).
    #[inline]
    pub(super) fn run_end(&self, dx0: f32, step: f32, dy: f32, k0: usize, n: usize, b: usize) -> usize {
        if self.bin(dx0 + (n - 1) as f32 * step, dy) == b {
            return n;
        }
        let (mut lo, mut hi) = (k0, n - 1); // bin(lo) == b, bin(hi) != b
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.bin(dx0 + mid as f32 * step, dy) == b {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// Orientation bin (mod 180°) of the line of sight to the cell.
    #[inline(always)]
    pub(super) fn bin(&self, dx: f32, dy: f32) -> usize {
        self.bin_at(dx, dy, (dx * dx + dy * dy).sqrt().max(1e-6))
    }

    /// As [`BeamShape::bin`] with the cell's distance `d` already known.
    #[inline(always)]
    pub(super) fn bin_at(&self, dx: f32, dy: f32, d: f32) -> usize {
        let s = self.sin_off(dx, dy, d);
        let theta = self.bearing - s * (1.0 + s * s * (1.0 / 6.0));
        let t = theta * self.bins_per_rad;
        let mut b = t as i32; // floor without a libm call (t may be slightly negative)
        if (b as f32) > t {
            b -= 1;
        }
        b.rem_euclid(ORIENTATION_BINS as i32) as usize
    }
}
