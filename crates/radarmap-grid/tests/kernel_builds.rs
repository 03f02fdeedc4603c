//! The builds of the thesis cell kernel (portable, AVX2, AVX-512; each capped
//! to what this CPU has) give bit-identical maps: they do the same f32
//! operations in the same order (no fused multiply-adds), and the SIMD
//! gathers move the same table values. Covers exact and line arcs, wide beams
//! (several direction boundaries per beam), an interpolation step finer than
//! the cells (a row of 16 cells spans more than 32 bins: the AVX-512 hardware
//! gather instead of the window permute) and repeated passes over the same
//! cells.

use radarmap_grid::bench::synthetic_profile;
use radarmap_grid::{Algorithm, ArcMode, DenseMap, Mapper, Measurement, ThesisParams};

fn map(cap: u8, p: &ThesisParams, bw: f64) -> DenseMap {
    let mut m = Mapper::new(0.05, Algorithm::Thesis(p.clone())).unwrap();
    m.set_simd_cap(cap);
    for i in 0..160u32 {
        let (r, a) = synthetic_profile(if i % 5 == 4 { None } else { Some(2.0 + (i % 7) as f64 * 0.9) }, i);
        let x = 0.3 * ((i / 40) as f64) - 0.137;
        let meas = Measurement {
            sensor_xyz_m: [x, 0.021 * (i % 9) as f64, 0.5],
            bearing_rad: i as f64 * 0.29,
            beamwidth_rad: bw,
            range_m: &r,
            profile: &a,
        };
        m.integrate(&meas).unwrap();
    }
    m.export()
}

fn same(a: &DenseMap, b: &DenseMap, what: &str) {
    assert_eq!((a.width, a.height, a.origin_xy_m), (b.width, b.height, b.origin_xy_m), "{what}: extent");
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(bits(&a.p) == bits(&b.p), "{what}: p");
    assert!(bits(&a.normal_x) == bits(&b.normal_x) && bits(&a.normal_y) == bits(&b.normal_y), "{what}: normals");
    assert!(bits(&a.a_max) == bits(&b.a_max), "{what}: a_max");
    assert!(a.dir_mask == b.dir_mask && bits(&a.p_min) == bits(&b.p_min), "{what}: direction masks");
    assert!(a.known == b.known, "{what}: known");
}

#[test]
fn every_build_of_the_kernel_gives_the_same_map() {
    let line = {
        let mut p = ThesisParams::default();
        p.interp.arc = ArcMode::Line;
        p
    };
    let fine = {
        let mut p = ThesisParams::default();
        p.interp.interp_step_m = Some(0.02);
        p
    };
    let cases = [
        ("default", ThesisParams::default(), 26f64.to_radians()),
        ("line arcs", line, 26f64.to_radians()),
        ("wide beam", ThesisParams::default(), 100f64.to_radians()),
        ("2 cm interpolation step", fine, 26f64.to_radians()),
    ];
    for (name, p, bw) in &cases {
        let portable = map(0, p, *bw);
        assert!(portable.known.iter().filter(|&&k| k != 0).count() > 50_000, "{name}: too few cells");
        same(&map(1, p, *bw), &portable, &format!("{name}, AVX2 vs portable"));
        same(&map(2, p, *bw), &portable, &format!("{name}, AVX-512 vs portable"));
    }
}
