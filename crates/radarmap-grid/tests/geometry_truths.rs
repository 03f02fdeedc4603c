//! Geometric truths of the mappers on synthesized profiles.

use radarmap_grid::bench::{measure_throughput, synthetic_profile};
use radarmap_grid::{Algorithm, ArcMode, BayesParams, Mapper, Measurement, SkipReason, ThesisParams};

const BW: f64 = 0.4537856055185257; // 26°

fn meas<'a>(x: f64, y: f64, bearing: f64, range: &'a [f64], profile: &'a [f32]) -> Measurement<'a> {
    Measurement { sensor_xyz_m: [x, y, 0.5], bearing_rad: bearing, beamwidth_rad: BW, range_m: range, profile }
}

fn thesis() -> Mapper {
    Mapper::new(0.05, Algorithm::Thesis(ThesisParams::default())).unwrap()
}

fn p_at(m: &Mapper, x: f64, y: f64) -> Option<f32> {
    m.cell_at(x, y).filter(|c| c.known).map(|c| c.p)
}

#[test]
fn perpendicular_wall_at_3m_is_occupied_free_before_unknown_behind() {
    for algo in [Algorithm::Thesis(ThesisParams::default()), Algorithm::Bayes(BayesParams::default())] {
        let mut m = Mapper::new(0.05, algo).unwrap();
        for s in 0..20 {
            let (r, a) = synthetic_profile(Some(3.0), s);
            m.integrate(&meas(0.0, 0.0, 0.0, &r, &a)).unwrap();
        }
        let p3 = p_at(&m, 3.01, 0.01).unwrap();
        assert!(p3 > 0.8, "{}: p(3 m) = {p3}", m.algorithm().name());
        // The occupied band lies within 3 m ± one bin (0.2 m).
        for k in 0..200 {
            let x = k as f64 * 0.05 + 0.025;
            if let Some(p) = p_at(&m, x, 0.01) {
                if p > 0.5 {
                    assert!((x - 3.0).abs() <= 0.2 + 0.025, "occupied at {x}");
                }
            }
        }
        for x in [0.5, 1.0, 2.0, 2.6] {
            assert!(p_at(&m, x, 0.01).unwrap() < 0.5, "free before at {x}");
        }
        for x in [3.4, 4.0, 10.0] {
            assert!(p_at(&m, x, 0.01).is_none(), "unknown behind at {x}");
        }
    }
}

#[test]
fn grazing_views_keep_the_wall_with_thesis_but_erode_it_with_bayes() {
    // A wall along y = 3 seen from below, then many times along its length.
    let run = |algo: Algorithm| {
        let mut m = Mapper::new(0.05, algo).unwrap();
        for s in 0..20 {
            let (r, a) = synthetic_profile(Some(3.0), s);
            m.integrate(&meas(0.0, 0.0, std::f64::consts::FRAC_PI_2, &r, &a)).unwrap();
        }
        let before = p_at(&m, 0.01, 3.01).unwrap();
        for s in 0..200 {
            let (r, a) = synthetic_profile(None, 100 + s);
            m.integrate(&meas(-4.0, 2.9, 0.0, &r, &a)).unwrap();
        }
        (before, p_at(&m, 0.01, 3.01).unwrap())
    };
    let (t0, t1) = run(Algorithm::Thesis(ThesisParams::default()));
    assert!(t0 > 0.8 && t1 > 0.8, "thesis wall {t0} -> {t1}");
    let (b0, b1) = run(Algorithm::Bayes(BayesParams::default()));
    assert!(b0 > 0.8 && b1 < 0.5, "bayes wall {b0} -> {b1}");
}

#[test]
fn a_cell_seen_from_one_direction_bin_stays_above_p_min_1() {
    let p = ThesisParams::default();
    let floor1 = p.p_min_table()[1];
    let mut m = thesis();
    for s in 0..300 {
        let (r, a) = synthetic_profile(None, s);
        m.integrate(&meas(0.0, 0.0, 0.05, &r, &a)).unwrap();
    }
    let c = m.cell_at(2.0, 0.1).unwrap();
    assert_eq!(c.dir_mask.count_ones(), 1);
    assert!((c.p - floor1).abs() < 1e-6, "p {} vs p_min(1) {floor1}", c.p);
    let map = m.export();
    for (i, &p) in map.p.iter().enumerate() {
        if map.known[i] != 0 {
            let k = map.dir_mask[i].count_ones() as usize;
            assert!(p >= p.min(p_min_of(&ThesisParams::default(), k)) - 1e-6);
            assert!(p >= map.p_min[i] - 1e-7);
        }
    }
}

fn p_min_of(p: &ThesisParams, k: usize) -> f32 {
    p.p_min_table()[k]
}

#[test]
fn p_min_falls_from_half_to_the_floor_only_when_all_bins_are_seen() {
    let p = ThesisParams::default();
    let t = p.p_min_table();
    assert_eq!(t.len(), 15);
    assert!((t[0] - 0.5).abs() < 1e-7);
    assert!(t.windows(2).all(|w| w[1] < w[0]));
    assert!((t[14] - p.p_min_floor).abs() < 1e-7);
    assert!(t[13] > p.p_min_floor + 1e-4);
}

#[test]
fn weights_match_eq_5_5_at_zero_and_max_range() {
    let p = ThesisParams::default();
    assert!((p.weight(1.0, 0.0) - 1.0).abs() < 1e-12);
    assert!((p.weight(1.0, p.interp.r_max_m) - 1.0 / p.r_falloff).abs() < 1e-12);
    let c26 = 26f64.to_radians().cos();
    assert!((p.weight(c26, 0.0) - c26.powi(10)).abs() < 1e-12);
    assert!((c26.powi(10) - 1.0 / 3.0).abs() < 0.03); // "≈ 1/3 at 26°"
    assert!((p.weight(c26, p.interp.r_max_m) - c26.powi(10) / p.r_falloff).abs() < 1e-12);
}

#[test]
fn exact_and_line_arcs_agree_within_21cm_at_25m() {
    // One target at 25 m; compare where each mode puts its occupied cells.
    let range: Vec<f64> = (0..145).map(|i| i as f64 * 0.2).collect();
    let mut prof = vec![1.0f32; 145];
    prof[125] = 100.0;
    let cells = |arc: ArcMode| {
        let mut p = ThesisParams::default();
        p.interp.arc = arc;
        p.interp.r_max_m = 26.0;
        let mut m = Mapper::new(0.05, Algorithm::Thesis(p)).unwrap();
        m.integrate(&meas(0.0, 0.0, 0.3, &range, &prof)).unwrap();
        let map = m.export();
        let p_top = map.p.iter().cloned().fold(0.5f32, f32::max);
        assert!(p_top > 0.52, "target visible: {p_top}");
        let mut v = Vec::new();
        for row in 0..map.height {
            for col in 0..map.width {
                let i = row * map.width + col;
                // The target bin's own cells (p(M|O) = 0.8 there): near the largest p.
                if map.known[i] != 0 && map.p[i] > 0.5 + 0.8 * (p_top - 0.5) {
                    let x = map.origin_xy_m.0 + (col as f64 + 0.5) * 0.05;
                    let y = map.origin_xy_m.1 + (row as f64 + 0.5) * 0.05;
                    v.push((x, y));
                }
            }
        }
        v
    };
    let exact = cells(ArcMode::Exact);
    let line = cells(ArcMode::Line);
    assert!(!exact.is_empty() && !line.is_empty());
    // Every exact cell lies at 25 m; the line's cells lie within 21 cm (rms) of
    // the arc, and on the boresight the two differ by ≤ 21 cm + half a cell.
    for &(x, y) in &exact {
        assert!(((x * x + y * y).sqrt() - 25.0).abs() < 0.1);
    }
    let rms =
        (line.iter().map(|&(x, y)| ((x * x + y * y).sqrt() - 25.0).powi(2)).sum::<f64>() / line.len() as f64).sqrt();
    assert!(rms <= 0.21 + 0.025, "rms {rms}");
    let (ux, uy) = (0.3f64.cos(), 0.3f64.sin());
    let on_axis = |v: &[(f64, f64)]| {
        let near: Vec<f64> =
            v.iter().filter(|&&(x, y)| (x * uy - y * ux).abs() < 0.05).map(|&(x, y)| x * ux + y * uy).collect();
        near.iter().sum::<f64>() / near.len() as f64
    };
    let diff = (on_axis(&exact) - on_axis(&line)).abs();
    assert!(diff <= 0.21 + 0.025, "boresight difference {diff}");
    assert!(diff > 0.1, "the chord is inside the arc: {diff}");
}

#[test]
fn the_map_grows_in_every_direction_and_keeps_cells_in_place() {
    let mut m = thesis();
    let (r, a) = synthetic_profile(Some(3.0), 1);
    m.integrate(&meas(0.0, 0.0, 0.0, &r, &a)).unwrap();
    let first = m.export();
    let probe = [(3.025, 0.025), (1.025, 0.125), (2.025, -0.175)];
    let before: Vec<f32> = probe.iter().map(|&(x, y)| p_at(&m, x, y).unwrap()).collect();
    for (x, y, b) in [(60.0, 0.0, 0.0), (-60.0, 0.0, 3.1), (0.0, 60.0, 1.5), (0.0, -60.0, -1.5)] {
        m.integrate(&meas(x, y, b, &r, &a)).unwrap();
    }
    let grown = m.export();
    assert!(grown.origin_xy_m.0 < first.origin_xy_m.0 - 50.0);
    assert!(grown.origin_xy_m.1 < first.origin_xy_m.1 - 50.0);
    assert!(grown.width as f64 * 0.05 > 120.0 && grown.height as f64 * 0.05 > 120.0);
    for (&(x, y), &p) in probe.iter().zip(&before) {
        // Dense lookup through the new origin gives the same value.
        let col = ((x - grown.origin_xy_m.0) / 0.05).floor() as usize;
        let row = ((y - grown.origin_xy_m.1) / 0.05).floor() as usize;
        assert_eq!(grown.p[row * grown.width + col], p);
        let col0 = ((x - first.origin_xy_m.0) / 0.05).floor() as usize;
        let row0 = ((y - first.origin_xy_m.1) / 0.05).floor() as usize;
        assert_eq!(first.p[row0 * first.width + col0], p);
    }
    // Memory follows the explored area: five small patches, few tiles.
    assert!(m.grid().tile_count() < 60, "{} tiles", m.grid().tile_count());
}

#[test]
fn bad_inputs_are_skipped_with_a_count_and_leave_the_map_alone() {
    let mut m = thesis();
    let (r, a) = synthetic_profile(Some(3.0), 1);
    m.integrate(&meas(0.0, 0.0, 0.0, &r, &a)).unwrap();
    let before = m.export();
    let mut unsorted = r.clone();
    unsorted.swap(3, 4);
    let mut nan_prof = a.clone();
    nan_prof[7] = f32::NAN;
    let cases: Vec<(Measurement, SkipReason)> = vec![
        (meas(f64::NAN, 0.0, 0.0, &r, &a), SkipReason::NonFinitePose),
        (meas(0.0, 0.0, f64::INFINITY, &r, &a), SkipReason::NonFinitePose),
        (meas(0.0, 0.0, 0.0, &r[..100], &a), SkipReason::LengthMismatch),
        (meas(0.0, 0.0, 0.0, &unsorted, &a), SkipReason::RangeAxisNotIncreasing),
        (meas(0.0, 0.0, 0.0, &r, &nan_prof), SkipReason::NonFiniteProfile),
        (meas(1e9, 0.0, 0.0, &r, &a), SkipReason::PoseOutOfRange),
        (Measurement { beamwidth_rad: 4.0, ..meas(0.0, 0.0, 0.0, &r, &a) }, SkipReason::BadBeamwidth),
    ];
    for (mm, why) in &cases {
        assert_eq!(m.integrate(mm), Err(*why));
    }
    assert_eq!(m.stats().skipped_total(), cases.len() as u64);
    assert_eq!(m.stats().integrated, 1);
    let after = m.export();
    assert_eq!(before.p, after.p);
    assert_eq!(before.origin_xy_m, after.origin_xy_m);
}

#[test]
fn throughput_is_reported() {
    let t = measure_throughput(Algorithm::Thesis(ThesisParams::default()), 0.05, Some(6.0), 200);
    assert_eq!(t.measurements, 200);
    assert!(t.cells_updated > 200 * 1000);
    eprintln!("thesis indoor: {:.0} meas/s, {:.2e} cells/s", t.measurements_per_s, t.cell_updates_per_s);
}

#[test]
#[ignore = "benchmark: cargo test -p radarmap-grid --release -- --ignored --nocapture"]
fn throughput_report() {
    for (name, algo, target, arc) in [
        ("thesis indoor 6 m exact", Algorithm::Thesis(ThesisParams::default()), Some(6.0), ArcMode::Exact),
        ("thesis indoor 6 m line", Algorithm::Thesis(ThesisParams::default()), Some(6.0), ArcMode::Line),
        ("thesis open 25 m exact", Algorithm::Thesis(ThesisParams::default()), None, ArcMode::Exact),
        ("bayes indoor 6 m exact", Algorithm::Bayes(BayesParams::default()), Some(6.0), ArcMode::Exact),
        ("bayes open 25 m exact", Algorithm::Bayes(BayesParams::default()), None, ArcMode::Exact),
    ] {
        let algo = match algo {
            Algorithm::Thesis(mut p) => {
                p.interp.arc = arc;
                Algorithm::Thesis(p)
            }
            Algorithm::Bayes(mut p) => {
                p.interp.arc = arc;
                Algorithm::Bayes(p)
            }
        };
        let n = if target.is_some() { 20000 } else { 2000 };
        // Best of three: the machine is shared.
        let t = (0..3)
            .map(|_| measure_throughput(algo.clone(), 0.05, target, n))
            .max_by(|a, b| a.measurements_per_s.total_cmp(&b.measurements_per_s))
            .unwrap();
        let cpu = t.cpu_seconds.unwrap_or(t.seconds);
        eprintln!(
            "{name}: {:.0} meas/s wall, {:.0} meas/s per CPU-second ({:.0}× real time), {:.1} M cell updates/CPU-s, {} cells/meas, {} B/update",
            t.measurements_per_s,
            t.measurements as f64 / cpu,
            t.measurements as f64 / cpu / 256.0,
            t.cells_updated as f64 / cpu / 1e6,
            t.cells_updated / t.measurements,
            t.bytes_touched_per_cell_update
        );
    }
}
