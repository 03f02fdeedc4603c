//! Echoes closer than two resolution cells: their Hann main lobes overlap, and
//! where the magnitude profile still shows two peaks it shows them pushed apart
//! (measured: two reflectors 0.75 m apart at Table 4.1 come out 0.15 m nearer
//! and 0.20 m farther, three of their σ; docs/mapper.md, "Close echoes").
//!
//! The group is refitted on the ramps' complex spectra: a tone's contribution
//! is its complex amplitude times the window's transform about its frequency,
//! so for given frequencies the amplitudes are a linear least-squares fit, and
//! the frequencies are searched for the fit that explains the
//! most energy with every amplitude refitted: variable projection (Golub &
//! Pereyra 1973), the positions by Gauss–Newton steps. (RELAX, Li & Stoica
//! 1996, re-estimates one tone at a time against the others' fixed
//! amplitudes; for tones a cell apart it needed tens of rounds.)

// Small fixed-size linear algebra (a few tones, a few dozen bins) reads as indices.
#![allow(clippy::needless_range_loop)]

use rustfft::num_complex::Complex64;
use rustfft::num_traits::Zero;
use std::f64::consts::PI;
use std::iter::Sum;
use std::ops::{Div, Mul, Sub, SubAssign};

/// Echoes this close (in resolution cells, as detected) are refined together:
/// two echoes 1.2 m apart at Table 4.1 (two cells) are detected up to 1.3 m
/// apart, and from 2.5 cells on the bias is below a centimetre.
pub const CLOSE_CELLS: f64 = 2.5;
/// … and their amplitudes within this ratio (−10 dB in power).
pub const CLOSE_AMPLITUDE_RATIO: f64 = 0.316;
/// Independent bins fitted on either side of a group: Hann's main lobe (±2).
const MARGIN_BINS: f64 = 2.0;
/// Gauss–Newton steps for a group's positions, at most, …
const ROUNDS: usize = 4;
/// … until none moves by more than this (independent bins; 1.8 mm at Table 4.1).
const TOLERANCE_BINS: f64 = 0.003;
/// A step that does not improve the fit is halved this many times at most.
const HALVINGS: usize = 3;
/// A tone moves this far at most (independent bins): measured, the lobes push
/// two echoes apart by up to a third of one.
const MAX_MOVE_BINS: f64 = 0.4;
/// Two tones of a group are kept at least this many independent bins apart.
const MIN_SEPARATION_BINS: f64 = 0.5;

/// The periodic-Hann window's transform for one ramp length and FFT length.
pub struct HannKernel {
    samples: usize,
    fft_len: usize,
    /// sin, cos of π/N: the half-angle shift of the window's two side kernels
    shift: (f64, f64),
    /// e^{iπ(N−1)/N}: their constant phase turn
    turn: Complex64,
}

/// sin and cos of the half angle θ/2 and of Nθ/2: all the kernel needs.
#[derive(Clone, Copy)]
struct Angles {
    sh: f64,
    ch: f64,
    sn: f64,
    cn: f64,
}

impl Angles {
    fn new(half: f64, n: f64) -> Self {
        let (sh, ch) = half.sin_cos();
        let (sn, cn) = (n * half).sin_cos();
        Angles { sh, ch, sn, cn }
    }

    /// The angles a fixed step further: (sin, cos) of the half-angle step and of N × it.
    fn advance(&self, by: (f64, f64), by_n: (f64, f64)) -> Self {
        Angles {
            sh: self.sh * by.1 + self.ch * by.0,
            ch: self.ch * by.1 - self.sh * by.0,
            sn: self.sn * by_n.1 + self.cn * by_n.0,
            cn: self.cn * by_n.1 - self.sn * by_n.0,
        }
    }
}

impl HannKernel {
    pub fn new(samples: usize, fft_len: usize) -> Self {
        let n = samples as f64;
        HannKernel { samples, fft_len, shift: (PI / n).sin_cos(), turn: Complex64::from_polar(1.0, PI * (n - 1.0) / n) }
    }

    /// Dirichlet kernel Σₙ e^{−iθn}, n = 0 … N−1.
    fn dirichlet(&self, theta: f64) -> Complex64 {
        let n = self.samples as f64;
        let half = 0.5 * theta;
        let s = half.sin();
        // at θ = 2πk the ratio of sines tends to N cos(Nθ/2) / cos(θ/2)
        let mag = if s.abs() < 1e-12 { n * (n * half).cos() / half.cos() } else { (n * half).sin() / s };
        Complex64::from_polar(mag, -half * (n - 1.0))
    }

    fn half_angle(&self, d: f64) -> f64 {
        PI * d / self.fft_len as f64
    }

    /// The spectrum a unit tone `d` padded bins off reads, relative to its
    /// peak: Hann = ½ D(θ) − ¼ D(θ − 2π/N) − ¼ D(θ + 2π/N), over its gain N/2.
    pub fn at(&self, d: f64) -> Complex64 {
        let half = self.half_angle(d);
        self.at_angles(Angles::new(half, self.samples as f64), half)
    }

    /// `at` from the angles: shifting θ by ±2π/N turns sin(Nθ/2) into its
    /// negative and rotates the phase by a constant, so the three kernels
    /// share their sines; the exact form where a denominator vanishes.
    fn at_angles(&self, a: Angles, half: f64) -> Complex64 {
        let n = self.samples as f64;
        let (sp, cp) = self.shift;
        let (s_minus, s_plus) = (a.sh * cp - a.ch * sp, a.sh * cp + a.ch * sp);
        if a.sh.abs() < 1e-9 || s_minus.abs() < 1e-9 || s_plus.abs() < 1e-9 {
            let (theta, step) = (2.0 * half, 2.0 * PI / n);
            let w = self.dirichlet(theta) * 0.5 - (self.dirichlet(theta - step) + self.dirichlet(theta + step)) * 0.25;
            return w / (0.5 * n);
        }
        // e^{−iθ(N−1)/2} = e^{−iNθ/2} · e^{iθ/2}
        let phase = Complex64::new(a.cn, -a.sn) * Complex64::new(a.ch, a.sh);
        let main = phase * (a.sn / a.sh);
        let minus = phase * self.turn * (-a.sn / s_minus);
        let plus = phase * self.turn.conj() * (-a.sn / s_plus);
        (main * 0.5 - (minus + plus) * 0.25) / (0.5 * n)
    }

    /// `at` for the offsets `d0, d0 + step, …` into `out`: the angles advanced
    /// by constant rotations instead of new sines (a shape is one per fitted bin).
    pub fn along_into(&self, d0: f64, step: f64, out: &mut [Complex64]) {
        let n = self.samples as f64;
        let dh = self.half_angle(step);
        let (by, by_n) = (dh.sin_cos(), (n * dh).sin_cos());
        let mut half = self.half_angle(d0);
        let mut a = Angles::new(half, n);
        for o in out.iter_mut() {
            *o = self.at_angles(a, half);
            a = a.advance(by, by_n);
            half += dh;
        }
    }

    /// Padded bins per independent bin.
    pub fn padding(&self) -> f64 {
        self.fft_len as f64 / self.samples as f64
    }
}

/// Tones refitted together at most (a longer run of close echoes is left as
/// detected), fitted bins and ramps at most: fixed arrays, no allocation.
const MAX_TONES: usize = 4;
const MAX_BINS: usize = 48;
const MAX_RAMPS: usize = 8;

type C = Complex64;
const ZERO: C = C::new(0.0, 0.0);
type Shape = [C; MAX_BINS];
/// Per ramp, per tone.
type Amps = [[C; MAX_TONES]; MAX_RAMPS];

/// A group's spectra on its fitted bins (`n` padded bins from `first`,
/// `stride` apart: the padded spectrum interpolates, one independent bin apart
/// is enough), its `t` tones' shapes there, `r` ramps.
struct Group<'a> {
    kernel: &'a HannKernel,
    first: f64,
    stride: f64,
    n: usize,
    t: usize,
    r: usize,
    spectra: [Shape; MAX_RAMPS],
    shapes: [Shape; MAX_TONES],
}

fn dot(a: &[C], b: &[C]) -> C {
    a.iter().zip(b).map(|(x, y)| x * y.conj()).sum()
}

impl Group<'_> {
    fn shape(&self, at_bin: f64, out: &mut Shape) {
        self.kernel.along_into(self.first - at_bin, self.stride, &mut out[..self.n]);
    }

    fn gram(&self) -> [[C; MAX_TONES]; MAX_TONES] {
        let (n, t) = (self.n, self.t);
        let mut g = [[ZERO; MAX_TONES]; MAX_TONES];
        for l in 0..t {
            for m in 0..t {
                g[l][m] = dot(&self.shapes[m][..n], &self.shapes[l][..n]);
            }
        }
        g
    }

    /// Least-squares amplitudes of every tone per ramp (the variable
    /// projection: for given positions the amplitudes are linear), and the
    /// spectral energy they explain.
    fn amplitudes(&self) -> (Amps, f64) {
        let (n, t) = (self.n, self.t);
        let gram = self.gram();
        let mut amps = [[ZERO; MAX_TONES]; MAX_RAMPS];
        let mut energy = 0.0;
        for j in 0..self.r {
            let mut b = [ZERO; MAX_TONES];
            for l in 0..t {
                b[l] = dot(&self.spectra[j][..n], &self.shapes[l][..n]);
            }
            amps[j] = solve(&gram, &b, t);
            energy += (0..t).map(|l| (amps[j][l].conj() * b[l]).re).sum::<f64>();
        }
        (amps, energy)
    }

    fn set(&mut self, at_bin: &[f64]) -> (Amps, f64) {
        for (k, &b) in at_bin.iter().enumerate() {
            let mut sh = [ZERO; MAX_BINS];
            self.shape(b, &mut sh);
            self.shapes[k] = sh;
        }
        self.amplitudes()
    }

    /// One Gauss–Newton step for the positions (Kaufman's variable-projection
    /// Jacobian: each position's column c·∂K/∂position, with the tones' own
    /// span projected out), solved as real least squares over every ramp and bin.
    fn step(&self, at_bin: &[f64], amps: &Amps) -> [f64; MAX_TONES] {
        let (n, t) = (self.n, self.t);
        let gram = self.gram();
        // ∂K/∂position by a one-sided difference: the step only steers, the fit's energy decides
        let h = 1e-4 * self.kernel.padding();
        let mut slopes = [[ZERO; MAX_BINS]; MAX_TONES];
        for k in 0..t {
            self.shape(at_bin[k] + h, &mut slopes[k]);
            for m in 0..n {
                slopes[k][m] = (slopes[k][m] - self.shapes[k][m]) / h;
            }
        }
        let mut hess = [[0.0; MAX_TONES]; MAX_TONES];
        let mut grad = [0.0; MAX_TONES];
        for j in 0..self.r {
            let c = &amps[j];
            let mut residual = self.spectra[j];
            for k in 0..t {
                for m in 0..n {
                    residual[m] -= c[k] * self.shapes[k][m];
                }
            }
            let mut cols = [[ZERO; MAX_BINS]; MAX_TONES];
            for k in 0..t {
                for m in 0..n {
                    cols[k][m] = c[k] * slopes[k][m];
                }
                // minus its projection on the shapes' span
                let mut b = [ZERO; MAX_TONES];
                for l in 0..t {
                    b[l] = dot(&cols[k][..n], &self.shapes[l][..n]);
                }
                let coef = solve(&gram, &b, t);
                for m in 0..n {
                    let along: C = (0..t).map(|l| coef[l] * self.shapes[l][m]).sum();
                    cols[k][m] -= along;
                }
            }
            for k in 0..t {
                grad[k] += dot(&residual[..n], &cols[k][..n]).re;
                for l in 0..t {
                    hess[k][l] += dot(&cols[l][..n], &cols[k][..n]).re;
                }
            }
        }
        solve_real(hess, grad, t)
    }
}

/// Solves the small system G c = b (the first `t` rows) by Gaussian
/// elimination with partial pivoting.
fn solve(g: &[[C; MAX_TONES]; MAX_TONES], b: &[C; MAX_TONES], t: usize) -> [C; MAX_TONES] {
    eliminate(*g, *b, t, |c| c.norm_sqr())
}

/// As [`solve`], real.
fn solve_real(a: [[f64; MAX_TONES]; MAX_TONES], b: [f64; MAX_TONES], t: usize) -> [f64; MAX_TONES] {
    eliminate(a, b, t, f64::abs)
}

/// Gaussian elimination with partial pivoting on the first `t` rows, the
/// pivot chosen by `size` (a zero pivot, `size` below 1e-300, leaves 0).
fn eliminate<T>(
    mut a: [[T; MAX_TONES]; MAX_TONES],
    mut y: [T; MAX_TONES],
    t: usize,
    size: impl Fn(T) -> f64,
) -> [T; MAX_TONES]
where
    T: Copy + Zero + Sum + Sub<Output = T> + Mul<Output = T> + Div<Output = T> + SubAssign,
{
    let mut x = [T::zero(); MAX_TONES];
    for col in 0..t {
        let piv = (col..t).max_by(|&i, &j| size(a[i][col]).total_cmp(&size(a[j][col]))).unwrap_or(col);
        a.swap(col, piv);
        y.swap(col, piv);
        let p = a[col][col];
        if size(p) < 1e-300 {
            return x;
        }
        for row in col + 1..t {
            let f = a[row][col] / p;
            for k in col..t {
                let v = a[col][k];
                a[row][k] -= f * v;
            }
            let v = y[col];
            y[row] -= f * v;
        }
    }
    for row in (0..t).rev() {
        let s: T = (row + 1..t).map(|k| a[row][k] * x[k]).sum();
        x[row] = (y[row] - s) / a[row][row];
    }
    x
}

/// Refines the positions (padded bins) and amplitudes of one group of close
/// tones on the per-ramp spectra; `at_bin` sorted ascending. A group of more
/// than [`MAX_TONES`] is left as it is.
pub fn refine_group(
    kernel: &HannKernel,
    spectra: &[Vec<rustfft::num_complex::Complex32>],
    at_bin: &mut [f64],
    amp: &mut [f64],
) {
    let pad = kernel.padding();
    let n_bins = spectra.first().map_or(0, |s| s.len());
    let t = at_bin.len();
    if !(2..=MAX_TONES).contains(&t) || n_bins < 3 {
        return;
    }
    let lo = ((at_bin[0] - MARGIN_BINS * pad).floor().max(1.0)) as usize;
    let hi = ((at_bin[t - 1] + MARGIN_BINS * pad).ceil() as usize).min(n_bins - 1);
    let stride = (pad.floor() as usize).max(1);
    let n = (hi.saturating_sub(lo)) / stride + 1;
    if n < 2 * t || n > MAX_BINS {
        return;
    }
    let r = spectra.len().min(MAX_RAMPS);
    let mut group = Group {
        kernel,
        first: lo as f64,
        stride: stride as f64,
        n,
        t,
        r,
        spectra: [[ZERO; MAX_BINS]; MAX_RAMPS],
        shapes: [[ZERO; MAX_BINS]; MAX_TONES],
    };
    for (j, s) in spectra.iter().take(r).enumerate() {
        for m in 0..n {
            let c = s[lo + m * stride];
            group.spectra[j][m] = C::new(c.re as f64, c.im as f64);
        }
    }
    let start: [f64; MAX_TONES] = std::array::from_fn(|k| if k < t { at_bin[k] } else { 0.0 });
    let gap = MIN_SEPARATION_BINS * pad;
    let last = (lo + (n - 1) * stride) as f64;
    // keep each tone near where the profile put it (the lobes' pull is at most
    // a third of a cell; a wall's echo, spread over the beam's ranges, is wider
    // than one tone, and a weak neighbour let go further slides into its
    // flank), and the tones apart: the profile found them as separate peaks
    let reach = MAX_MOVE_BINS * pad;
    let feasible = |x: &[f64]| x.windows(2).all(|w| w[1] - w[0] >= gap);
    // a step is taken to the nearest position within reach (and the bins fitted)
    let clamp = |k: usize, x: f64| x.clamp((start[k] - reach).max(lo as f64), (start[k] + reach).min(last));
    let (mut amps, mut energy) = group.set(at_bin);
    for _ in 0..ROUNDS {
        let delta = group.step(at_bin, &amps);
        let longest = delta[..t].iter().fold(0.0f64, |m, d| m.max(d.abs()));
        if longest < TOLERANCE_BINS * pad {
            break;
        }
        // at most half an independent bin a step; halved until the fit improves
        let mut scale = if longest > 0.5 * pad { 0.5 * pad / longest } else { 1.0 };
        let kept = group.shapes;
        let mut moved = 0.0;
        for _ in 0..HALVINGS {
            let mut trial = [0.0; MAX_TONES];
            for k in 0..t {
                trial[k] = clamp(k, at_bin[k] + scale * delta[k]);
            }
            if feasible(&trial[..t]) {
                let (a, e) = group.set(&trial[..t]);
                if e > energy {
                    moved = longest * scale;
                    at_bin.copy_from_slice(&trial[..t]);
                    (amps, energy) = (a, e);
                    break;
                }
            }
            scale *= 0.5;
        }
        if moved == 0.0 {
            group.shapes = kept;
        }
        if moved < TOLERANCE_BINS * pad {
            break;
        }
    }
    for (k, a) in amp.iter_mut().enumerate() {
        *a = amps[..r].iter().map(|c| c[k].norm()).sum::<f64>() / r as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernel_is_the_transform_of_the_window() {
        // direct DTFT of the periodic Hann at a few offsets
        let (n, m) = (97usize, 512usize);
        let k = HannKernel::new(n, m);
        let w: Vec<f64> = (0..n).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos()).collect();
        let gain: f64 = w.iter().sum();
        for d in [0.0, 0.37, 1.0, 2.6, -3.3, 11.0] {
            let direct: Complex64 = w
                .iter()
                .enumerate()
                .map(|(i, &wi)| Complex64::from_polar(wi, -2.0 * PI * d * i as f64 / m as f64))
                .sum::<Complex64>()
                / gain;
            assert!((k.at(d) - direct).norm() < 1e-9, "d {d}: {} vs {direct}", k.at(d));
        }
    }
}
