//! The direction bins of the confidence limiting (thesis 5.1.2): which bin
//! the line of sight to each cell of a chunk falls into, without atan2.

// Index loops are deliberate: lanes of parallel arrays, written to vectorize.
#![allow(clippy::needless_range_loop)]

use super::kernel::{lane_dx, ChunkScratch};

/// Direction bins a beam can fall into, resolved with cross products instead
/// of atan2 per cell: bin = first + number of bin boundaries left of the cell.
pub(super) struct DirBins {
    bounds: [(f32, f32); 32],
    n_bounds: usize,
    /// bits[c]: the mask bit of the bin c boundaries past the first.
    bits: [u16; 33],
    /// The first bin and the number of bins (bit of c = 1 << ((first + c) mod k), mod 16).
    first: u32,
    k: u32,
}

impl DirBins {
    pub(super) fn new(bearing_rad: f64, half_rad: f64, k: u32) -> Self {
        let tau = std::f64::consts::TAU;
        let bin_w = tau / k as f64;
        let a0 = (bearing_rad - half_rad).rem_euclid(tau);
        let first = ((a0 / bin_w).floor() as u32).min(k - 1);
        let mut bounds = [(0.0f32, 0.0f32); 32];
        let mut n_bounds = 0;
        let mut m = first + 1;
        while (m as f64) * bin_w < a0 + 2.0 * half_rad && n_bounds < 32 {
            let a = m as f64 * bin_w;
            bounds[n_bounds] = (a.cos() as f32, a.sin() as f32);
            n_bounds += 1;
            m += 1;
        }
        let mut bits = [0u16; 33];
        for (c, b) in bits.iter_mut().enumerate() {
            *b = 1u16.wrapping_shl((first + c as u32) % k);
        }
        DirBins { bounds, n_bounds, bits, first, k }
    }
}

/// 2^x for an integer 0 ≤ x < 31 through the float exponent: a constant shift
/// and a float → int conversion, so it vectorizes on SSE2 too (which has no
/// per-lane variable shift).
#[inline(always)]
fn pow2_u32(x: u32) -> u32 {
    let f = f32::from_bits((x + 127) << 23);
    // SAFETY: f = 2^x ≤ 2^30 is an exact integer within i32.
    (unsafe { f.to_int_unchecked::<i32>() }) as u32
}

/// The direction bit (5.1.2) of the cells of a chunk: bin = first + the
/// boundaries left of the cell (cross product ≥ 0). Along a row the cross
/// product with a boundary is monotone in the lane (as computed in f32 too),
/// so when every boundary gives the same answer at both ends of the chunk,
/// all its cells share one bit: returned. Otherwise (a boundary ray crosses
/// the chunk) the bits are made per lane into `s.bit[..n8]` (0 for lanes
/// len..n8) and None is returned.
#[inline(always)]
pub(super) fn direction_bits(
    dirs: &DirBins,
    dx0: f32,
    dy: f32,
    res: f32,
    len: usize,
    n8: usize,
    s: &mut ChunkScratch,
) -> Option<u16> {
    let left = |b: (f32, f32), k: usize| b.0 * dy - b.1 * lane_dx(dx0, k, res) >= 0.0;
    let bounds = &dirs.bounds[..dirs.n_bounds];
    let mut side0 = 0usize;
    let mut uniform = true;
    for &b in bounds {
        let at0 = left(b, 0);
        side0 += at0 as usize;
        uniform &= left(b, len - 1) == at0;
    }
    if uniform {
        return Some(dirs.bits[side0.min(32)]);
    }
    let bitv = &mut s.bit;
    if dirs.n_bounds < dirs.k as usize {
        // first + count < 2k: the bin is first + count, less k past the last bin.
        let side = &mut s.side[..n8];
        side.fill(dirs.first);
        for &(bx, by) in bounds {
            let bxdy = bx * dy;
            for k in 0..n8 {
                side[k] += (bxdy - by * lane_dx(dx0, k, res) >= 0.0) as u32;
            }
        }
        let kb = dirs.k;
        for k in 0..n8 {
            let x = side[k];
            let x = if x >= kb { x - kb } else { x };
            bitv[k] = pow2_u32(x & 15) as u16;
        }
    } else {
        for k in 0..len {
            let n = bounds.iter().filter(|&&b| left(b, k)).count();
            bitv[k] = dirs.bits[n.min(32)];
        }
    }
    bitv[len..n8].fill(0);
    None
}
