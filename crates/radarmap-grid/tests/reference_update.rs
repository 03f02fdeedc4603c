//! The optimized thesis cell kernel against a straightforward f64 reference of
//! thesis 5.1.1, eq. 5.4–5.6 and 5.1.2, cell by cell, one measurement at a time.
//!
//! Before each measurement the map is exported; the reference computes every
//! cell's update from that snapshot (which cells lie in the beam, their bin,
//! normal, weight |cos φ|^10 · range weight, p · upd^w with libm powf, the
//! direction bit with atan2, p_min, the clamps) and the mapper's result must
//! match it: p within 2·10⁻⁶ (documented tolerance: fast pow 5·10⁻⁷ relative
//! plus f32 rounding), normals within 10⁻⁵, a_max, mask, p_min, known exactly.
//! Cells whose discrete decisions sit within rounding of a boundary (band or
//! wedge edge, bin centre half-way, direction-bin edge) are not compared.

use radarmap_grid::bench::synthetic_profile;
use radarmap_grid::interpret::{interpret, Interpreted, Scratch};
use radarmap_grid::{Algorithm, DenseMap, Mapper, Measurement, ThesisParams};
use std::f64::consts::{PI, TAU};

const BW: f64 = 0.4537856055185257; // 26°
const RES: f64 = 0.05;

struct Cell {
    p: f64,
    nx: f64,
    ny: f64,
    a_max: f32,
    mask: u16,
    p_min: f32,
    known: bool,
}

fn cell(m: &DenseMap, col: i64, row: i64) -> Cell {
    let c0 = (m.origin_xy_m.0 / m.resolution_m).round() as i64;
    let r0 = (m.origin_xy_m.1 / m.resolution_m).round() as i64;
    let (c, r) = (col - c0, row - r0);
    if m.width == 0 || c < 0 || r < 0 || c >= m.width as i64 || r >= m.height as i64 {
        return Cell { p: 0.5, nx: 0.0, ny: 0.0, a_max: 0.0, mask: 0, p_min: 0.5, known: false };
    }
    let i = r as usize * m.width + c as usize;
    Cell {
        p: m.p[i] as f64,
        nx: m.normal_x[i] as f64,
        ny: m.normal_y[i] as f64,
        a_max: m.a_max[i],
        mask: m.dir_mask[i],
        p_min: m.p_min[i],
        known: m.known[i] != 0,
    }
}

/// Distance of x to the nearest integer + ½ (a rounding boundary).
fn near_half(x: f64) -> f64 {
    ((x - x.floor()) - 0.5).abs()
}

fn angle_diff(a: f64, b: f64) -> f64 {
    (a - b + PI).rem_euclid(TAU) - PI
}

/// Returns (cells compared, cells skipped as ambiguous).
fn check_one(mapper: &mut Mapper, p: &ThesisParams, m: &Measurement) -> (usize, usize) {
    let before = mapper.export();
    let mut scratch = Scratch::default();
    let mut it = Interpreted::default();
    interpret(m.range_m, m.profile, &p.interp, &p.model, RES, &mut scratch, &mut it);
    mapper.integrate(m).unwrap();
    let after = mapper.export();
    if it.is_empty() {
        return (0, 0);
    }
    let (sx, sy) = (m.sensor_xyz_m[0], m.sensor_xyz_m[1]);
    let h = 0.5 * m.beamwidth_rad;
    let n = it.len();
    let s_lo = (it.rho0_m - 0.5 * RES).max(0.0);
    let s_hi = it.rho0_m + (n as f64 - 0.5) * RES;
    let p_min_table = p.p_min_table();
    let k_bins = p.direction_bins as f64;
    let (mut compared, mut skipped) = (0, 0);
    let reach = (s_hi / RES).ceil() as i64 + 2;
    let (cs, rs) = ((sx / RES).floor() as i64, (sy / RES).floor() as i64);
    for row in rs - reach..=rs + reach {
        for col in cs - reach..=cs + reach {
            let dx = (col as f64 + 0.5) * RES - sx;
            let dy = (row as f64 + 0.5) * RES - sy;
            let d = dx.hypot(dy);
            let off_axis = angle_diff(dy.atan2(dx), m.bearing_rad).abs();
            let jf = (d - it.rho0_m) / RES;
            let dir = dy.atan2(dx).rem_euclid(TAU) / (TAU / k_bins);
            let edge = (d - s_lo).abs() < 1e-4 || (d - s_hi).abs() < 1e-4 || (off_axis - h).abs() < 1e-5;
            let inside = d >= s_lo && d < s_hi && off_axis <= h;
            let ambiguous =
                edge || (inside && ((jf > -0.5 && near_half(jf) < 1e-3) || (dir - dir.round()).abs() < 1e-4));
            let old = cell(&before, col, row);
            let new = cell(&after, col, row);
            if ambiguous {
                skipped += 1;
                continue;
            }
            if !inside {
                // Untouched (the layers equal the snapshot's).
                assert_eq!(new.known, old.known, "cell ({col}, {row}) outside the beam changed");
                assert_eq!(new.p, old.p, "cell ({col}, {row}) outside the beam changed");
                continue;
            }
            compared += 1;
            let j = (jf.round().max(0.0) as usize).min(n - 1);
            let po = it.p_occ[j] as f64;
            let pf = it.p_free[j] as f64;
            let amp = it.amp[j];
            // 5.1.1: the normal of the strongest target-like return.
            let (mut a_max, mut nx, mut ny) = (old.a_max, old.nx, old.ny);
            if po > 0.5 && amp > a_max && d > 1e-6 {
                a_max = amp;
                nx = -dx / d;
                ny = -dy / d;
            }
            // Eq. 5.5.
            let cos_w = if a_max > 0.0 && d > 1e-6 {
                ((nx * dx + ny * dy) / d).abs().min(1.0).powi(p.normal_exponent)
            } else {
                1.0
            };
            let w = cos_w * p.range_weight(it.rho0_m + j as f64 * RES).clamp(0.0, 1.0);
            // Eq. 5.4, 5.6.
            let upd = po / (po * old.p + pf * (1.0 - old.p));
            let mut pn = old.p * upd.powf(w);
            // 5.1.2.
            let bit = 1u16 << ((dir.floor() as u32) % p.direction_bins);
            let mut mask = old.mask;
            let mut p_min = old.p_min;
            if mask & bit == 0 {
                mask |= bit;
                p_min = p_min_table[mask.count_ones() as usize];
            }
            pn = pn.max(p_min as f64).min(p.p_max as f64);
            let at = format!("cell ({col}, {row}), d {d:.3} m, bin {j}");
            assert!((new.p - pn).abs() <= 2e-6, "{at}: p {} vs reference {pn}", new.p);
            assert!((new.nx - nx).abs() <= 1e-5 && (new.ny - ny).abs() <= 1e-5, "{at}: normal");
            assert_eq!(new.a_max, a_max, "{at}: a_max");
            assert_eq!(new.mask, mask, "{at}: direction mask");
            assert_eq!(new.p_min, p_min, "{at}: p_min");
            assert!(new.known, "{at}: known");
        }
    }
    (compared, skipped)
}

fn run(simd_cap: u8) {
    run_with(simd_cap, ThesisParams::default(), BW);
}

fn run_with(simd_cap: u8, p: ThesisParams, bw: f64) {
    let mut mapper = Mapper::new(RES, Algorithm::Thesis(p.clone())).unwrap();
    mapper.set_simd_cap(simd_cap);
    // A wall-like target seen head-on and obliquely (normals, weights < 1),
    // long free beams (range weight), several direction bins, a sensor off
    // the cell grid, and a second pass over the same cells (p ≠ ½ before).
    let poses: [(f64, f64, f64, Option<f64>); 12] = [
        (0.013, -0.021, 0.0, Some(3.0)),
        (0.013, -0.021, 0.0, Some(3.0)),
        (0.4, 0.9, -0.3, Some(3.1)),
        (-0.7, -1.2, 0.45, Some(3.6)),
        (0.0, 0.0, 0.0, Some(6.0)),
        (1.1, 0.2, PI, Some(4.0)),
        (0.3, 0.3, 1.9, None),
        (0.31, 0.29, 0.05, None),
        (-2.0, 1.0, -0.6, Some(5.2)),
        (2.5, -0.5, 2.7, Some(2.2)),
        (0.013, -0.021, 0.0, Some(3.0)),
        (0.6, -0.4, -1.4, None),
    ];
    let (mut compared, mut skipped) = (0, 0);
    for (i, &(x, y, b, target)) in poses.iter().enumerate() {
        let (r, a) = synthetic_profile(target, i as u32);
        let m = Measurement { sensor_xyz_m: [x, y, 0.5], bearing_rad: b, beamwidth_rad: bw, range_m: &r, profile: &a };
        let (c, s) = check_one(&mut mapper, &p, &m);
        compared += c;
        skipped += s;
    }
    assert!(compared > 100_000, "compared {compared}");
    assert!(skipped * 50 < compared, "too many ambiguous cells: {skipped} of {compared}");
}

#[test]
fn optimized_kernel_matches_the_reference_cell_by_cell() {
    run(2); // the best build this CPU runs (AVX-512, AVX2 or portable)
}

#[test]
fn avx2_kernel_matches_the_reference_cell_by_cell() {
    run(1); // portable where the CPU has no AVX2
}

#[test]
fn portable_kernel_matches_the_reference_cell_by_cell() {
    run(0);
}

/// Wide beams: several direction-bin boundaries inside one beam (the per-lane
/// direction count of the kernel), each build.
#[test]
fn kernels_match_the_reference_with_a_wide_beam() {
    for cap in [2, 1, 0] {
        run_with(cap, ThesisParams::default(), 100f64.to_radians());
    }
}

/// One direction bin (beams across its boundary at 0 rad; every bit is bit 0)
/// and an exponent other than 10 (powi instead of the four multiplications).
#[test]
fn kernels_match_the_reference_with_one_direction_bin_and_exponent_7() {
    let p = ThesisParams { direction_bins: 1, normal_exponent: 7, ..ThesisParams::default() };
    for cap in [2, 1, 0] {
        run_with(cap, p.clone(), BW);
    }
}
