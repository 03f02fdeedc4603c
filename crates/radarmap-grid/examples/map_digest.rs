//! Digest of every output layer of every mapper on deterministic synthetic
//! measurements: `cargo run -p radarmap-grid --release --example map_digest`.
//!
//! Refactors of the mappers must leave maps bit-identical: run this before and
//! after and compare the output. The thesis kernel is run at each SIMD cap the
//! CPU allows (portable, AVX2, AVX-512); `RADARMAP_SIMD=portable|avx2` caps it
//! further. The carving free-space run picks AVX2 by CPU detection alone.

use radarmap_grid::carving::CarvingStats;
use radarmap_grid::{
    Algorithm, BayesParams, CarvingMapper, CarvingParams, DenseMap, Echo, Look, Mapper, Measurement, ParamValue,
    RangeAxes, ThesisParams,
};

const RES: f64 = 0.05;
const BW: f64 = 0.4537856055185257; // 26°
const BINS: usize = 145;
const BIN_M: f64 = 0.2;

/// FNV-1a, 64 bit: stable across Rust versions (unlike DefaultHasher).
fn fnv(bytes: impl IntoIterator<Item = u8>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn f32s(v: &[f32]) -> u64 {
    fnv(v.iter().flat_map(|x| x.to_bits().to_le_bytes()))
}

fn dense_digest(m: &DenseMap) -> String {
    format!(
        "origin {:?} {}x{} p {:016x} nx {:016x} ny {:016x} a_max {:016x} dir_mask {:016x} p_min {:016x} known {:016x}",
        (m.origin_xy_m.0.to_bits(), m.origin_xy_m.1.to_bits()),
        m.width,
        m.height,
        f32s(&m.p),
        f32s(&m.normal_x),
        f32s(&m.normal_y),
        f32s(&m.a_max),
        fnv(m.dir_mask.iter().flat_map(|x| x.to_le_bytes())),
        f32s(&m.p_min),
        fnv(m.known.iter().copied()),
    )
}

/// A room [-4, 4] × [-3, 3] with a round pillar of radius 0.3 at (1.5, 0.8):
/// the range of the nearest surface along a ray, and of the wall behind the pillar.
fn ray(x: f64, y: f64, a: f64) -> (f64, Option<f64>) {
    let (c, s) = (a.cos(), a.sin());
    let tx = if c > 0.0 { (4.0 - x) / c } else { (-4.0 - x) / c };
    let ty = if s > 0.0 { (3.0 - y) / s } else { (-3.0 - y) / s };
    let wall = tx.min(ty);
    let (px, py, r) = (1.5 - x, 0.8 - y, 0.3);
    let b = px * c + py * s;
    let disc = b * b - (px * px + py * py - r * r);
    if disc >= 0.0 {
        let t = b - disc.sqrt();
        if t > 0.0 && t < wall {
            return (t, Some(wall));
        }
    }
    (wall, None)
}

/// Pose i of a robot driving a loop in the room while its radar sweeps.
fn pose(i: usize) -> (f64, f64, f64) {
    let t = i as f64 * 0.013;
    let (x, y) = (2.5 * t.cos() - 0.5, 1.8 * (0.7 * t).sin());
    let bearing = i as f64 * 0.061 + 0.3 * t.sin();
    (x, y, bearing)
}

struct Rng(u32);
impl Rng {
    fn next(&mut self) -> f32 {
        let x = &mut self.0;
        *x ^= *x << 13;
        *x ^= *x >> 17;
        *x ^= *x << 5;
        *x as f32 / u32::MAX as f32
    }
}

/// A profile of BINS bins: noise ≈ 1 and a peak at each surface; every 7th
/// measurement sees nothing (open space), so the no-target path runs too.
fn profile(i: usize, rng: &mut Rng) -> (Vec<f64>, Vec<f32>) {
    let (x, y, a) = pose(i);
    let (near, behind) = ray(x, y, a);
    let range: Vec<f64> =
        (0..BINS).map(|k| k as f64 * BIN_M + if i.is_multiple_of(5) { 0.013 * i as f64 % 0.1 } else { 0.0 }).collect();
    let prof = range
        .iter()
        .map(|&r| {
            let noise = 0.5 + rng.next();
            if i % 7 == 3 {
                return noise;
            }
            let peak = |t: f64, amp: f32| amp * (-((r - t) / 0.15).powi(2) as f32).exp();
            noise + peak(near, 100.0) + behind.map_or(0.0, |b| peak(b, 30.0))
        })
        .collect();
    (range, prof)
}

fn run_mapper(name: &str, algo: Algorithm, simd_cap: u8, n: usize) {
    let mut m = Mapper::new(RES, algo).unwrap();
    m.set_simd_cap(simd_cap);
    let mut rng = Rng(12345);
    for i in 0..n {
        let (range, prof) = profile(i, &mut rng);
        let (x, y, a) = pose(i);
        let mut meas = Measurement {
            sensor_xyz_m: [x, y, 0.4],
            bearing_rad: a,
            beamwidth_rad: BW,
            range_m: &range,
            profile: &prof,
        };
        // A few invalid measurements: counted as skipped, map untouched.
        if i % 97 == 50 {
            meas.beamwidth_rad = 4.0;
        }
        let _ = m.integrate(&meas);
    }
    println!("{name} simd{simd_cap}: {}", dense_digest(&m.export()));
    println!("{name} simd{simd_cap}: stats {:?}", m.stats());
}

fn run_batch(name: &str, algo: Algorithm, simd_cap: u8, n: usize) {
    let mut m = Mapper::new(RES, algo).unwrap();
    m.set_simd_cap(simd_cap);
    let mut rng = Rng(777);
    let (mut xyz, mut bear, mut bw, mut ranges, mut profs) = (vec![], vec![], vec![], vec![], vec![]);
    for i in 0..n {
        let (range, prof) = profile(i + 10_000, &mut rng);
        let (x, y, a) = pose(i + 10_000);
        xyz.push([x, y, 0.4]);
        bear.push(a);
        bw.push(BW);
        ranges.extend(range);
        profs.extend(prof);
    }
    let counts = m.integrate_batch(&xyz, &bear, &bw, RangeAxes::PerRow(&ranges), &profs, BINS).unwrap();
    let shared: Vec<f64> = (0..BINS).map(|k| k as f64 * BIN_M).collect();
    let counts2 = m.integrate_batch(&xyz, &bear, &bw, RangeAxes::Shared(&shared), &profs, BINS).unwrap();
    let err = m.integrate_batch(&xyz, &bear[1..], &bw, RangeAxes::Shared(&shared), &profs, BINS).unwrap_err();
    println!("{name} batch simd{simd_cap}: {}", dense_digest(&m.export()));
    println!("{name} batch simd{simd_cap}: counts {counts:?} {counts2:?} err {err}");
}

fn with(mut p: ThesisParams, kv: &[(&str, ParamValue)]) -> ThesisParams {
    for (k, v) in kv {
        p.set(k, v).unwrap();
    }
    p
}

fn bayes_with(mut p: BayesParams, kv: &[(&str, ParamValue)]) -> BayesParams {
    for (k, v) in kv {
        p.set(k, v).unwrap();
    }
    p
}

fn carving(name: &str, kv: &[(&str, ParamValue)], n: usize) {
    let mut p = CarvingParams::default();
    for (k, v) in kv {
        p.set(k, v).unwrap();
    }
    let mut m = CarvingMapper::new(RES, p).unwrap();
    let mut skipped = Vec::new();
    for i in 0..n {
        let (x, y, a) = pose(i);
        let (near, behind) = ray(x, y, a);
        let mut echoes = Vec::new();
        if i % 7 != 3 {
            echoes.push(Echo { range_m: near, sigma_m: 0.03 + 0.01 * (i % 3) as f64, weight: 1.0 });
            if let Some(b) = behind {
                echoes.push(Echo { range_m: b, sigma_m: 0.05, weight: 0.8 });
            }
            if i % 4 == 1 {
                // A multipath ghost behind the first surface.
                echoes.push(Echo { range_m: near + 1.7 + 0.5 * behind.unwrap_or(0.0), sigma_m: 0.08, weight: 0.5 });
            }
        }
        let mut look = Look {
            sensor_xy_m: (x, y),
            bearing_rad: a,
            beamwidth_rad: BW,
            min_range_m: 0.3,
            max_range_m: 12.0,
            echoes: &echoes,
            view_weight: 1.0,
        };
        if i % 101 == 60 {
            look.min_range_m = -1.0;
        }
        if let Err(e) = m.integrate(&look) {
            skipped.push(e);
        }
    }
    m.refine();
    let ev = m.export();
    let CarvingStats { integrated, no_information, skipped: sk, cells_updated } = m.stats;
    println!(
        "carving {name}: box ({}, {}) {}x{} hit {:016x} free {:016x} tiles {}",
        ev.col_min,
        ev.row_min,
        ev.cols,
        ev.rows,
        f32s(&ev.hit),
        f32s(&ev.free),
        m.tile_count()
    );
    println!("carving {name}: stats {integrated} {no_information} {sk} {cells_updated} skipped {skipped:?}");
}

/// The messages of refused parameters and mappers (they must not change either).
fn messages() {
    use ParamValue::{Null, Num, Text};
    let bad: &[(&str, ParamValue)] = &[
        ("sharpen_bins", Num(0.5)),
        ("threshold", Num(-1.0)),
        ("threshold", Text("x".into())),
        ("threshold_k", Num(f64::NAN)),
        ("threshold_rel", Num(1.0)),
        ("min_range_m", Num(-1.0)),
        ("no_target", Num(1.0)),
        ("arc", Text("round".into())),
        ("interp_step_m", Num(0.0)),
        ("hit_occ", Num(0.5)),
        ("normal_exponent", Num(101.0)),
        ("r_falloff", Num(0.5)),
        ("direction_bins", Num(17.0)),
        ("p_min_floor", Num(0.5)),
        ("p_min_exponent", Null),
        ("p_max", Num(0.5)),
        ("l_occ", Num(-1.0)),
        ("l_free", Num(1.0)),
        ("l_min", Num(10.0)),
        ("nope", Num(1.0)),
    ];
    for (k, v) in bad {
        let t = ThesisParams::default().set(k, v).err().map(|e| e.to_string());
        let b = BayesParams::default().set(k, v).err().map(|e| e.to_string());
        println!("message {k} {v}: thesis {t:?} bayes {b:?}");
    }
    let carving_bad: &[(&str, ParamValue)] = &[
        ("band_sigma", Num(0.1)),
        ("passes", Num(3.0)),
        ("share_by_belief", Text("yes".into())),
        ("no_target", Text("x".into())),
        ("solid_hits", Null),
        ("nope", Num(1.0)),
    ];
    for (k, v) in carving_bad {
        let e = CarvingParams::default().set(k, v).err().map(|e| e.to_string());
        println!("message carving {k} {v}: {e:?}");
    }
    let m = Mapper::new(0.0, Algorithm::Thesis(ThesisParams::default())).err().map(|e| e.to_string());
    let c = CarvingMapper::new(20.0, CarvingParams::default()).err().map(|e| e.to_string());
    println!("message new: {m:?} {c:?}");
    let mut mapper = Mapper::new(RES, Algorithm::Bayes(BayesParams::default())).unwrap();
    let r = [0.0, 0.2];
    for (n, bins, axes, n_values) in
        [(2, 2, RangeAxes::Shared(&r[..1]), 4), (2, 3, RangeAxes::Shared(&r), 4), (1, 2, RangeAxes::PerRow(&r[..1]), 2)]
    {
        let (xyz, b, w) = (vec![[0.0; 3]; n], vec![0.0; n], vec![BW; n]);
        let e = mapper.integrate_batch(&xyz, &b, &w, axes, &vec![1.0; n_values], bins).err();
        println!("message batch: {:?}", e.map(|e| e.to_string()));
    }
}

fn main() {
    use ParamValue::{Num, Text};
    messages();
    let n = 1500;
    let thesis: Vec<(&str, ThesisParams)> = vec![
        ("thesis default", ThesisParams::default()),
        ("thesis line", with(ThesisParams::default(), &[("arc", Text("line".into()))])),
        (
            "thesis step0.1 ignore e7 bins9",
            with(
                ThesisParams::default(),
                &[
                    ("interp_step_m", Num(0.1)),
                    ("no_target", Text("ignore".into())),
                    ("normal_exponent", Num(7.0)),
                    ("direction_bins", Num(9.0)),
                    ("p_max", Num(1.0)),
                ],
            ),
        ),
        (
            "thesis bins16 line",
            with(ThesisParams::default(), &[("direction_bins", Num(16.0)), ("arc", Text("line".into()))]),
        ),
        ("thesis bins1", with(ThesisParams::default(), &[("direction_bins", Num(1.0)), ("min_range_m", Num(0.5))])),
    ];
    for cap in 0..=2u8 {
        for (name, p) in &thesis {
            run_mapper(name, Algorithm::Thesis(p.clone()), cap, n);
        }
        run_batch("thesis default", Algorithm::Thesis(ThesisParams::default()), cap, 300);
    }
    run_mapper("bayes default", Algorithm::Bayes(BayesParams::default()), 2, n);
    run_mapper(
        "bayes line",
        Algorithm::Bayes(bayes_with(BayesParams::default(), &[("arc", Text("line".into()))])),
        2,
        n,
    );
    run_batch("bayes default", Algorithm::Bayes(BayesParams::default()), 2, 300);
    let carving_n = 600;
    carving("default", &[], carving_n);
    carving("passes2", &[("passes", Num(2.0))], carving_n);
    carving(
        "passes2 behind occluded nobelief ignore",
        &[
            ("passes", Num(2.0)),
            ("behind_free_weight", Num(0.5)),
            ("occluded_weight", Num(0.3)),
            ("share_by_belief", Text("false".into())),
            ("no_target", Text("ignore".into())),
            ("solid_hits", Num(0.5)),
        ],
        carving_n,
    );
    carving("band1 behind_hit0", &[("band_sigma", Num(1.0)), ("behind_hit_weight", Num(0.0))], carving_n);
}
