//! The wall index changes nothing: indexed queries hold every wall an exact
//! test accepts, and whole runs give bit-identical returns with and without it.

use super::index::WallIndex;
use super::{Propagator, Return, SensorPose};
use crate::geometry::{ray_segment, wrap_angle, Segment, Vec2};
use crate::scene::Scene;
use crate::simulator::Simulator;
use proptest::prelude::*;

/// A random wall piece in a 40 m box: half of them axis-aligned on a 5 cm
/// raster (like walls from a lidar map, with shared ends and collinear runs).
fn piece() -> impl Strategy<Value = Segment> {
    let snapped = (0i32..800, 0i32..800, -30i32..30, any::<bool>()).prop_map(|(x, y, l, horiz)| {
        let a = Vec2::new(x as f64 * 0.05 - 20.0, y as f64 * 0.05 - 20.0);
        let l = if l == 0 { 1 } else { l } as f64 * 0.05;
        let b = if horiz { a.add(Vec2::new(l, 0.0)) } else { a.add(Vec2::new(0.0, l)) };
        Segment { a, b, material: 0, wall: 0 }
    });
    let free = (-20.0..20.0f64, -20.0..20.0f64, 0.05..4.0f64, -3.2..3.2f64).prop_map(|(x, y, l, th)| {
        let a = Vec2::new(x, y);
        Segment { a, b: a.add(Vec2::from_angle(th).scale(l)), material: 0, wall: 0 }
    });
    prop_oneof![snapped, free]
}

fn point() -> impl Strategy<Value = Vec2> {
    prop_oneof![
        (-22.0..22.0f64, -22.0..22.0f64).prop_map(|(x, y)| Vec2::new(x, y)),
        (-440i32..440, -440i32..440).prop_map(|(x, y)| Vec2::new(x as f64 * 0.05, y as f64 * 0.05)),
    ]
}

fn contains(cands: &[u32], i: usize) -> bool {
    cands.binary_search(&(i as u32)).is_ok()
}

/// The exact mirror-pair test of `wall_mirror` without the fan: `i2` is seen
/// perpendicularly from the image of `s` in `w1` through `w1`, within `max_r`.
fn mirror_pair(segs: &[Segment], w1: &Segment, s: Vec2, i2: usize, max_r: f64) -> bool {
    let s_img = w1.mirror(s);
    let Some(f) = segs[i2].foot(s_img) else { return false };
    let d = f.sub(s_img);
    let r = d.norm();
    if r < 1e-3 || r > max_r {
        return false;
    }
    ray_segment(s_img, d.scale(1.0 / r), w1, 1e-9).is_some_and(|tq| tq < r)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn indexed_queries_hold_every_exact_hit(
        segs in prop::collection::vec(piece(), 60..400),
        queries in prop::collection::vec((point(), point(), -3.2..3.2f64, 0.1..1.4f64), 40),
    ) {
        let index = WallIndex::new(&segs, true);
        prop_assert!(index.is_grid());
        let mut cands = Vec::new();
        let max_r = 30.0;
        for (a, b, yaw, half) in queries {
            // Paths a→b (transmission).
            let len = b.sub(a).norm();
            if len > 1e-9 {
                let u = b.sub(a).scale(1.0 / len);
                index.along(a, b, &mut cands);
                prop_assert!(cands.windows(2).all(|w| w[0] < w[1]), "sorted, unique");
                for (i, s) in segs.iter().enumerate() {
                    if ray_segment(a, u, s, 1e-6).is_some_and(|h| h < len - 1e-6) {
                        prop_assert!(contains(&cands, i), "path {a:?}→{b:?} misses wall {i} {s:?}");
                    }
                }
            }
            // Rays, bounded and not (diffuse rays, clutter rays).
            let dir = Vec2::from_angle(yaw);
            for max_t in [Some(max_r), None] {
                index.ray(a, dir, max_t, &mut cands);
                for (i, s) in segs.iter().enumerate() {
                    if ray_segment(a, dir, s, 1e-6).is_some_and(|t| max_t.is_none_or(|m| t < m)) {
                        prop_assert!(contains(&cands, i), "ray from {a:?} at {yaw} misses wall {i}");
                    }
                }
            }
            // The fan: specular points in it within range.
            index.fan(a, yaw, half, max_r, &mut cands);
            for (i, s) in segs.iter().enumerate() {
                let Some(f) = s.foot(a) else { continue };
                let d = f.sub(a);
                if d.norm() <= max_r && wrap_angle(d.angle() - yaw).abs() <= half {
                    prop_assert!(contains(&cands, i), "fan from {a:?} misses wall {i}");
                }
            }
            // Mirror pairs: every mirror w1, every pair wall seen through it.
            for w1 in segs.iter().step_by(7) {
                index.mirror_pairs(w1, w1.mirror(a), max_r, &mut cands);
                for i2 in 0..segs.len() {
                    if mirror_pair(&segs, w1, a, i2, max_r) {
                        prop_assert!(contains(&cands, i2), "mirror {w1:?} from {a:?} misses wall {i2}");
                    }
                }
            }
        }
    }

    #[test]
    fn indexed_returns_are_bit_identical(
        segs in prop::collection::vec(piece(), 60..250),
        poses in prop::collection::vec((point(), -3.2..3.2f64, -0.7..0.7f64), 12),
    ) {
        let mut scene = Scene::empty();
        let names = ["brick", "glass", "ytong", "metal"];
        for (i, s) in segs.iter().enumerate() {
            scene.add_wall(names[i % names.len()], [s.a.x, s.a.y], [s.b.x, s.b.y]);
        }
        let (mut grid, mut brute) = (Propagator::new(&scene), Propagator::with_spatial_index(&scene, false));
        prop_assert!(grid.has_spatial_index() && !brute.has_spatial_index());
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for (p, yaw, tilt) in poses {
            let pose = SensorPose { x_m: p.x, y_m: p.y, z_m: 0.5, yaw_rad: yaw, tilt_rad: tilt };
            let vel = Vec2::new(0.3, -0.2);
            grid.compute(&scene, &pose, vel, 0.0, &mut a);
            brute.compute(&scene, &pose, vel, 0.0, &mut b);
            prop_assert!(same_bits(&a, &b), "returns differ at {pose:?}");
        }
    }
}

fn same_bits(a: &[Return], b: &[Return]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.range_m.to_bits() == y.range_m.to_bits()
                && x.amplitude.to_bits() == y.amplitude.to_bits()
                && x.range_rate_mps.to_bits() == y.range_rate_mps.to_bits()
                && x.kind == y.kind
                && x.source == y.source
        })
}

/// A synthetic office floor: a 7 × 5 grid of 5 m rooms, walls in 0.4–1.6 m
/// pieces with door gaps (like walls traced from a lidar map), some glass and
/// ytong, a few slanted pieces; the robot drives the corridors with a sweeping radar.
fn office_floor() -> Scene {
    let mut walls = String::new();
    let mut piece = |m: &str, a: (f64, f64), b: (f64, f64)| {
        walls.push_str(&format!("  - {{material: {m}, points: [[{}, {}], [{}, {}]]}}\n", a.0, a.1, b.0, b.1));
    };
    let mats = ["brick", "brick", "ytong", "glass"];
    let mut k = 0usize;
    for line in 0..=7 {
        for room in 0..5 {
            // Vertical walls x = 5·line and horizontal ones y = 5·line (rows 0..=5 only).
            let mut y = room as f64 * 5.0;
            while y < room as f64 * 5.0 + 5.0 - 1e-9 {
                let l = 0.4 + 0.3 * ((k * 7) % 5) as f64;
                let y1 = (y + l).min(room as f64 * 5.0 + 5.0);
                let door = (k % 11) == 3;
                if !door {
                    let x = line as f64 * 5.0;
                    piece(mats[k % 4], (x, y), (x, y1));
                    if line <= 5 {
                        piece(mats[(k + 1) % 4], (y + 5.0 * (k % 2) as f64, x), (y1 + 5.0 * (k % 2) as f64, x));
                    }
                }
                y = y1;
                k += 1;
            }
        }
    }
    for i in 0..20 {
        let (x, y) = (1.3 + 1.7 * i as f64, 2.1 + 1.1 * (i % 19) as f64);
        piece("metal", (x, y), (x + 0.5, y + 0.35));
    }
    let yaml = format!(
        "name: office-floor\nwalls:\n{walls}robot:\n  trajectory: {{waypoints: [[2.5, 2.5], [32.5, 2.5], [32.5, 22.5], [2.5, 22.5]], \
         speed: 1.5, loop: true, turn_rate_deg_s: 90}}\nsensor:\n  mount: {{z: 0.5, yaw_deg: 90}}\n  \
         sweep: {{amplitude_deg: 60, period_s: 3}}\n  rate_hz: 50\nduration_s: 25\n"
    );
    Scene::from_yaml_str(&yaml, &|_| Err("no files".into())).unwrap_or_else(|e| panic!("{e}"))
}

/// A whole run of a many-walls building: every measurement's returns are
/// bit-identical with and without the index (the IF is a function of them).
#[test]
fn whole_run_of_a_building_is_bit_identical() {
    let scene = office_floor();
    assert!(scene.segments.len() > 300, "{} pieces", scene.segments.len());
    let mut sim = Simulator::new(scene.clone(), None, None).unwrap();
    let (mut grid, mut brute) = (Propagator::new(&scene), Propagator::with_spatial_index(&scene, false));
    assert!(grid.has_spatial_index());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let n = sim.n_measurements();
    assert!(n >= 1000, "{n}");
    let mut n_ret = 0;
    for _ in 0..1000 {
        let m = sim.next_measurement();
        let vel = Vec2::new(m.robot.yaw_rad.cos(), m.robot.yaw_rad.sin()).scale(1.5);
        grid.compute(&scene, &m.sensor, vel, m.t_s, &mut a);
        brute.compute(&scene, &m.sensor, vel, m.t_s, &mut b);
        assert!(same_bits(&a, &b), "measurement {}: returns differ", m.seq);
        n_ret += a.len();
    }
    assert!(n_ret > 10_000, "{n_ret} returns: the run sees the walls");
}

/// A propagator built for one scene follows another one it is given.
#[test]
fn index_follows_a_changed_scene() {
    let mut scene = office_floor();
    let mut prop = Propagator::new(&scene);
    scene.add_wall("metal", [3.0, 1.0], [3.0, 4.0]);
    let mut brute = Propagator::with_spatial_index(&scene, false);
    let pose = SensorPose { x_m: 1.0, y_m: 2.5, z_m: 0.5, yaw_rad: 0.0, tilt_rad: 0.0 };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    prop.compute(&scene, &pose, Vec2::default(), 0.0, &mut a);
    brute.compute(&scene, &pose, Vec2::default(), 0.0, &mut b);
    assert!(same_bits(&a, &b));
}
