//! Physics truths of the simulated sensor (seeded, no timing assertions).
mod common;
use common::*;
use radarmap_sim::{ReturnKind, ReturnSource, Simulator};
use rand::{Rng, SeedableRng};

fn target_scene(extra: &str) -> radarmap_sim::Scene {
    scene(extra)
}

/// Table 4.1 (288 samples ≈ 3 ramps): the IF is periodic per ramp, so the
/// spectrum is a comb at multiples of 1/T (every ≈ 2.98 bins) under the
/// target's sinc envelope. A max-response detector therefore lands on the comb
/// line nearest the target: error ≤ half a comb spacing (≈ 1.5 bins ≈ 0.3 m),
/// spread ≈ 0.17 m — the thesis measured std 0.194 m (6.1.2). With one ramp
/// per measurement (96 samples) comb and bins coincide: within one bin.
#[test]
fn point_target_range_is_found_by_max_response() {
    let mut errs = vec![];
    for seed in 0..6u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..10 {
            let r: f64 = rng.gen_range(1.0..20.0);
            for samples in [288u32, 96] {
                let sc = target_scene(&format!(
                    "targets: [{{kind: corner_reflector, position: [{r}, 0.0], rcs_dbsm: 20}}]\nsensor: {{config: {{samples: {samples}}}}}\n"
                ));
                let mut sim = Simulator::new(sc, None, Some(seed)).unwrap();
                let raw = sim.measure_at(origin(), 0.0);
                let p = profile(&sim, &raw);
                let bin = sim.config().range_bin_m();
                let err = argmax(&p, 2) as f64 * bin - r;
                if samples == 96 {
                    assert!(err.abs() <= bin, "1 ramp: r {r:.3} err {err:.3} bin {bin:.3}");
                } else {
                    assert!(err.abs() <= 1.5 * bin + 0.02, "3 ramps: r {r:.3} err {err:.3}");
                    errs.push(err);
                }
            }
        }
    }
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 0.08, "mean {mean}");
    assert!(sd > 0.10 && sd < 0.25, "sd {sd} (thesis 0.194)");
}

/// Band-pass: targets with equal received power (RCS ∝ R⁴) outside 0.8–25 m are ≥ 10 dB down.
#[test]
fn out_of_band_targets_are_suppressed() {
    let r_in = 5.0f64;
    for r_out in [0.5f64, 30.0, 40.0] {
        let rcs_in = 10.0;
        let rcs_out = rcs_in + 40.0 * (r_out / r_in).log10();
        let sc = target_scene(&format!(
            "targets: [{{kind: point, position: [{r_in}, 0.0], rcs_dbsm: {rcs_in}}}, {{kind: point, position: [{r_out}, 0.0], rcs_dbsm: {rcs_out}}}]\npropagation: {{sensor_reflection_coefficient: 0}}\n"
        ));
        let mut sim = Simulator::new(sc, None, Some(3)).unwrap();
        let rets = sim.returns_at(origin(), 0.0);
        let direct: Vec<_> = rets.iter().filter(|r| r.kind == ReturnKind::Direct).collect();
        assert!((direct[0].amplitude / direct[1].amplitude - 1.0).abs() < 1e-9, "equal received power");
        let raw = sim.measure_at(origin(), 0.0);
        let p = profile(&sim, &raw);
        let bin = sim.config().range_bin_m();
        let k_in = (r_in / bin).round() as usize;
        let a_in = p[k_in - 2..=k_in + 2].iter().cloned().fold(0.0, f32::max) as f64;
        // Everything away from the in-band target (includes aliases of the far one).
        let a_out =
            p.iter().enumerate().filter(|(k, _)| k.abs_diff(k_in) > 4 && *k >= 1).map(|(_, v)| *v).fold(0.0, f32::max)
                as f64;
        assert!(db(a_in / a_out) >= 10.0, "r_out {r_out}: {:.1} dB", db(a_in / a_out));
    }
}

fn peak_near(p: &[f32], k: usize, w: usize) -> f64 {
    p[k.saturating_sub(w)..=(k + w).min(p.len() - 1)].iter().cloned().fold(0.0, f32::max) as f64
}

/// Glass passes the beam (a clear peak at the reflector behind it); brick occludes.
#[test]
fn reflector_behind_glass_is_seen_behind_brick_not() {
    let mut peaks = vec![];
    for mat in ["glass", "brick", "air"] {
        let sc = target_scene(&format!(
            "walls: [{{material: {mat}, points: [[3.0, -3.0], [3.0, 3.0]]}}]\ntargets: [{{kind: corner_reflector, position: [5.0, 0.0], rcs_dbsm: 20}}]\n"
        ));
        let mut sim = Simulator::new(sc, None, Some(5)).unwrap();
        let raw = sim.measure_at(origin(), 0.0);
        let p = profile(&sim, &raw);
        let bin = sim.config().range_bin_m();
        let k5 = (5.0 / bin).round() as usize;
        let floor = {
            let mut v: Vec<f32> = p[60..].to_vec();
            v.sort_by(|a, b| a.total_cmp(b));
            v[v.len() / 2] as f64
        };
        peaks.push((mat, db(peak_near(&p, k5, 2) / floor), db(peak_near(&p, (3.0 / bin).round() as usize, 2) / floor)));
    }
    let (glass, brick) = (peaks[0], peaks[1]);
    assert!(glass.1 > 20.0, "reflector behind glass {peaks:?}");
    assert!(glass.2 > 15.0, "glass itself visible {peaks:?}");
    assert!(brick.2 > 20.0, "brick visible {peaks:?}");
    assert!(brick.1 < glass.1 - 15.0, "reflector hidden behind brick {peaks:?}");
    let sc = target_scene("walls: [{material: brick, points: [[3.0, -3.0], [3.0, 3.0]]}]\ntargets: [{kind: corner_reflector, position: [5.0, 0.0], rcs_dbsm: 20}]\n");
    let mut sim = Simulator::new(sc, None, Some(5)).unwrap();
    assert!(!sim
        .returns_at(origin(), 0.0)
        .iter()
        .any(|r| matches!(r.source, ReturnSource::Target(_)) && r.kind == ReturnKind::Direct));
}

/// Saw sweep: a target receding at 1 m/s appears 2v/λ·cT/(2BW) ≈ 0.12 m farther.
/// Measured with padding 16 and parabolic interpolation of the log-magnitude
/// peak; the comb of the ramp-periodic IF shifts by the Doppler frequency as a whole.
#[test]
fn doppler_shifts_saw_range_by_012_m_per_mps() {
    for r in [3.0, 6.3, 11.7] {
        let mut res = vec![];
        for v in [0.0, 1.0, -1.0] {
            let sc = target_scene(&format!(
                "targets: [{{kind: point, position: [{r}, 0.0], rcs_dbsm: 20, velocity: [{v}, 0]}}]\nsensor: {{config: {{padding: 16}}}}\n"
            ));
            let mut sim = Simulator::new(sc, None, Some(2)).unwrap();
            let raw = sim.measure_at(origin(), 0.0);
            let p = profile(&sim, &raw);
            res.push(peak_bins(&p, 8) * sim.config().range_bin_m());
        }
        let (up, down) = (res[1] - res[0], res[0] - res[2]);
        assert!((up - 0.12).abs() <= 0.02, "r {r}: receding shift {up}");
        assert!((down - 0.12).abs() <= 0.02, "r {r}: approaching shift {down}");
    }
}

/// Triangle: the falling ramp's Doppler shift is opposite to the rising one's.
#[test]
fn triangle_ramps_alternate_and_differ_for_moving_targets() {
    let mk = |v: f64| {
        let sc = target_scene(&format!(
            "targets: [{{kind: point, position: [6.0, 0.0], rcs_dbsm: 20, velocity: [{v}, 0]}}]\nsensor: {{config: {{pattern: triangle, samples: 192}}}}\nif_chain: {{noise_psd_code0_sq_per_hz: 0}}\n"
        ));
        let mut sim = Simulator::new(sc, None, Some(2)).unwrap();
        sim.measure_at(origin(), 0.0)
    };
    let (s, m) = (mk(0.0), mk(1.0));
    // Static: both ramps carry the same tone (mirrored in time), so their energies match.
    let e = |x: &[i16]| x.iter().map(|&v| (v as f64).powi(2)).sum::<f64>();
    assert!((e(&s[..96]) / e(&s[97..193.min(s.len())]) - 1.0).abs() < 0.2);
    assert_ne!(s, m);
}

/// Thesis 6.3.1: moving the sensor in 1 mm steps towards an aluminium sheet at
/// 1.35 m changes the profile with a period of λ/2 ≈ 6.2 mm. Period = the lag
/// (mm) at which the normalised profiles repeat best.
#[test]
fn millimetre_moves_interfere_with_half_wavelength_period() {
    let sc = target_scene("walls: [{material: aluminium, points: [[1.35, -0.5], [1.35, 0.5]]}]\n");
    let mut sim = Simulator::new(sc, None, Some(9)).unwrap();
    let steps = 50;
    let profs: Vec<Vec<f32>> = (0..steps)
        .map(|i| {
            let mut pose = origin();
            pose.x_m = -(i as f64) * 0.001;
            let raw = sim.measure_at(pose, 0.0);
            let p = profile(&sim, &raw);
            let s: f32 = p.iter().sum();
            p.iter().map(|v| v / s).collect()
        })
        .collect();
    let dist = |lag: usize| -> f64 {
        (0..steps - lag)
            .map(|i| profs[i].iter().zip(&profs[i + lag]).map(|(a, b)| ((a - b) as f64).powi(2)).sum::<f64>())
            .sum::<f64>()
            / (steps - lag) as f64
    };
    let best = (2..=10).min_by(|&a, &b| dist(a).total_cmp(&dist(b))).unwrap();
    assert!(best == 6 || best == 7, "period {best} mm; {:?}", (1..=10).map(dist).collect::<Vec<_>>());
    assert!(dist(best) < 0.5 * dist(3), "λ/2 dominates");
}

#[test]
fn same_seed_same_if_different_seed_different_noise() {
    // Diffuse returns get a new speckle phase per measurement (seeded), so the
    // "same signal" comparison uses a wall without a diffuse part.
    let yaml = "materials: {brick: {diffuse: false}}\nwalls: [{material: brick, points: [[4, -3], [4, 3]]}]\ntargets: [{kind: point, position: [2.5, 0.4], rcs_dbsm: 0}]\nrobot: {trajectory: {waypoints: [[0, 0], [1, 0]], speed: 0.5}}\nsensor: {mount: {yaw_deg: 0}, rate_hz: 20}\n";
    let run = |seed: u64| {
        let mut sim = Simulator::new(scene(yaml), None, Some(seed)).unwrap();
        (0..5).map(|_| sim.next_measurement().raw_if).collect::<Vec<_>>()
    };
    assert_eq!(run(7), run(7));
    let (a, b) = (run(7), run(8));
    assert_ne!(a, b);
    // Different noise, same signal: the difference is small compared with the signal.
    let diff: f64 = a[0].iter().zip(&b[0]).map(|(x, y)| ((x - y) as f64).powi(2)).sum();
    let sig: f64 = a[0].iter().map(|&x| (x as f64).powi(2)).sum();
    assert!(diff < 0.1 * sig, "{diff} vs {sig}");
}

#[test]
fn agc_keeps_the_if_near_full_scale_within_40_db() {
    for r in [2.0, 8.0, 15.0] {
        let sc = scene(&format!("targets: [{{kind: corner_reflector, position: [{r}, 0.0], rcs_dbsm: 20}}]\n"));
        let mut sim = Simulator::new(sc, None, Some(1)).unwrap();
        let mut raw = vec![0i16; 288];
        let info = sim.measure_at_into(origin(), Default::default(), 0.0, &mut raw);
        let peak = raw.iter().map(|v| v.unsigned_abs()).max().unwrap();
        assert!(info.agc_gain_db >= 0.0 && info.agc_gain_db <= 40.0);
        assert!(peak > 1000 && peak <= 2048, "r {r}: peak {peak} gain {}", info.agc_gain_db);
    }
}

/// Table 6.1 setup: material at 3 m, reference reflector at 5 m: the reflector
/// behind a transmissive sample is down by the table's transmittance, which the
/// thesis measured as the reflector's reading with / without the sample (two-way).
#[test]
fn table_6_1_transmittance_is_the_two_way_reading() {
    let get = |mat: &str| {
        let sc = scene(&format!(
            "walls: [{{material: {mat}, points: [[3.0, -3.0], [3.0, 3.0]]}}]\ntargets: [{{kind: corner_reflector, position: [5.0, 0.0], rcs_dbsm: 20}}]\n"
        ));
        let mut sim = Simulator::new(sc, None, Some(1)).unwrap();
        let r = sim.returns_at(origin(), 0.0);
        let t =
            r.iter().find(|x| x.source == ReturnSource::Target(0) && x.kind == ReturnKind::Direct).map(|x| x.amplitude);
        let w = r
            .iter()
            .find(|x| x.source == ReturnSource::WallSpecular(0) && x.kind == ReturnKind::Direct)
            .map(|x| x.amplitude);
        (t, w)
    };
    let (air, _) = get("air");
    let (glass, glass_wall) = get("glass");
    let (spruce, _) = get("spruce");
    assert!((db(glass.unwrap() / air.unwrap()) + 2.688).abs() < 1e-6);
    assert!((db(spruce.unwrap() / air.unwrap()) + 3.893).abs() < 1e-6);
    // Glass echo relative to the reference reflector = power excess of Table 6.1 over background.
    let expect = (10f64.powf(-2.768 / 10.0) - 10f64.powf(-5.963 / 10.0)).sqrt();
    assert!((glass_wall.unwrap() / air.unwrap() - expect).abs() < 1e-9);
}

/// Thesis 6.2.2: sensor aimed at a spot of a large wall 2 m away from varying
/// angles; the −3 dB width of the return is the material's visibility angle.
#[test]
fn visibility_angles_are_26_deg_brick_18_deg_glass() {
    for (mat, vis) in [("brick", 26.0), ("glass", 18.0)] {
        let sc = scene(&format!("walls: [{{material: {mat}, points: [[2.0, -40.0], [2.0, 40.0]]}}]\npropagation: {{multipath_walls: false, sensor_reflection_coefficient: 0}}\n"));
        let mut sim = Simulator::new(sc, None, Some(1)).unwrap();
        let mut power = |psi_deg: f64| {
            let a = psi_deg.to_radians();
            // On an arc around the spot (2, 0), aimed at it.
            let pose = radarmap_sim::SensorPose {
                x_m: 2.0 - 2.0 * a.cos(),
                y_m: -2.0 * a.sin(),
                z_m: 0.5,
                yaw_rad: a,
                tilt_rad: 0.0,
            };
            sim.returns_at(pose, 0.0).iter().map(|r| r.amplitude * r.amplitude).sum::<f64>()
        };
        let p0 = power(0.0);
        let half = vis / 2.0;
        let ratio = 10.0 * (power(half) / p0).log10();
        assert!((ratio + 3.0).abs() < 0.6, "{mat}: {ratio:.2} dB at {half}°");
        let far = 10.0 * (power(45.0) / p0).log10();
        if mat == "glass" {
            assert!(far < -20.0, "glass has no diffuse part: {far}");
        } else {
            assert!(far > -8.0 && far < -3.0, "brick diffuse floor: {far}");
        }
    }
}

#[test]
fn mirror_multipath_shows_a_ghost_of_the_reflector() {
    // Reflector at 4 m; a metal wall parallel to the beam at y = 1 m gives the
    // sensor → wall → reflector → wall → sensor ghost at sqrt(4² + 2²).
    let sc = scene("walls: [{material: metal, points: [[-1, 1], [10, 1]]}]\ntargets: [{kind: corner_reflector, position: [4.0, 0.0], rcs_dbsm: 20}]\n");
    let mut sim = Simulator::new(sc, None, Some(1)).unwrap();
    let r = sim.returns_at(origin(), 0.0);
    let ghost = r.iter().find(|x| {
        x.kind == ReturnKind::Multipath
            && x.source == ReturnSource::Target(0)
            && (x.range_m - 20f64.sqrt()).abs() < 1e-6
    });
    assert!(ghost.is_some(), "{r:?}");
    // Ceiling image: sensor → ceiling → reflector → ceiling → sensor.
    let sc = scene("ceiling: {height_m: 2.5, material: concrete}\ntargets: [{kind: corner_reflector, position: [8.0, 0.0], rcs_dbsm: 20}]\n");
    let mut sim = Simulator::new(sc, None, Some(1)).unwrap();
    let r = sim.returns_at(origin(), 0.0);
    // The image path leaves at 26.6° elevation: the second vertical sidelobe.
    assert!(r.iter().any(|x| x.kind == ReturnKind::Multipath && (x.range_m - 8f64.hypot(4.0)).abs() < 1e-6), "{r:?}");
}
