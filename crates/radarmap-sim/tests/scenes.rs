//! Scene-file errors, laser, built-in scenes and a speed report.
mod common;
use common::*;
use radarmap_core::dsp::RangeProcessor;
use radarmap_sim::{Scene, SensorPose, Simulator};

fn err(yaml: &str) -> String {
    let files = |name: &str| -> Result<String, String> {
        if name == "ok.csv" {
            Ok("t,x,y,theta\n0,0,0,0\n1,1,0,0\n".into())
        } else {
            Err("No such file or directory".into())
        }
    };
    match Scene::from_yaml_str(yaml, &files) {
        Ok(_) => panic!("scene should be rejected:\n{yaml}"),
        Err(e) => {
            let s = e.to_string();
            assert!(!s.contains('\n'), "one line: {s}");
            s
        }
    }
}

#[test]
fn broken_scenes_give_one_line_with_the_field_path() {
    let walls = "walls:\n  - {material: brick, points: [[0, 0], [1, 0]]}\n  - {material: brick, points: [[0, 0], [1, 0]]}\n  - {material: brick, points: [[0, 0], [1, 0]]}\n";
    let e = err(&format!("{walls}  - {{material: bricks, points: [[0, 0], [1, 0]]}}\n"));
    assert_eq!(
        e,
        "walls[3].material: unknown 'bricks' (known: air, paper, polystyrene, cloth, cardboard, glass, spruce, aluminium, ytong, brick, concrete, metal)"
    );
    assert_eq!(err("walls: [{material: brick, points: [[0, 0]]}]\n"), "walls[0].points: needs at least 2 points");
    let e = err("walls: [{material: brick}]\n");
    assert!(e.starts_with("walls[0]: missing field 'points'"), "{e}");
    assert_eq!(
        err("robot: {trajectory: {waypoints: [[0, 0], [1, 1]], speed: -1}}\n"),
        "robot.trajectory.speed: -1 is invalid (expected a positive number of m/s)"
    );
    assert_eq!(
        err("sensor: {config: {divisor: 600}}\n"),
        "sensor.config.divisor: 600 is invalid (expected an integer in 1..=512)"
    );
    let e = err("walls: [{material: brick, thickness: thick, points: [[0, 0], [1, 0]]}]\n");
    assert!(e.starts_with("walls[0].thickness: invalid type: string \"thick\", expected f64"), "{e}");
    let e = err("wals: []\n");
    assert!(e.starts_with("wals: unknown field (expected one of"), "{e}");
    let e = err("walls: [{material: brick, points: [[0, 0], [1, 0]]\n");
    assert!(e.starts_with("scene: malformed YAML: "), "{e}");
    assert_eq!(
        err("robot: {trajectory: {file: missing.csv}}\n"),
        "robot.trajectory.file: cannot read 'missing.csv': No such file or directory"
    );
    let e = err("sensor: {config: {pattern: sawtooth}}\n");
    assert!(e.starts_with("sensor.config.pattern: unknown variant 'sawtooth'"), "{e}");
    let e = err("targets: [{kind: corner_reflector, position: [1, 2, 3], rcs_dbsm: 1}]\n");
    assert!(e.starts_with("targets[0].position: invalid length 3"), "{e}");
    assert_eq!(
        err("materials: {plaster: {transmittance_db: -3}}\n"),
        "materials.plaster.reflectivity_db: missing (expected a number of dB)"
    );
    assert_eq!(
        err("sensor: {rate_hz: 0}\n"),
        "sensor.rate_hz: 0 is invalid (expected a positive number of measurements/s)"
    );
    assert_eq!(err("ceiling: {material: concrete}\n"), "ceiling.height_m: missing (expected a height in m)");
    assert_eq!(err(""), "scene: empty document (expected a YAML mapping with walls, robot, sensor, ...)");
    // The CSV trajectory loads through the callback.
    Scene::from_yaml_str("robot: {trajectory: {file: ok.csv}}\n", &|_| Ok("t,x,y,theta\n0,0,0,0\n1,1,0,0\n".into()))
        .unwrap();
}

#[test]
fn the_spec_example_scene_is_accepted() {
    let yaml = r#"
name: entrance-hall
materials:
  plaster: {transmittance_db: -6.0, reflectivity_db: -1.0, visibility_deg: 26}
walls:
  - {material: brick, thickness: 0.3, points: [[0, 0], [20, 0], [20, 12]]}
  - {material: glass, points: [[5, 12], [6.3, 12]], closed: false}
targets:
  - {kind: corner_reflector, position: [4.0, 6.0], rcs_dbsm: 20}
  - {kind: point, position: [9.0, 3.0], rcs_dbsm: 0, velocity: [0.5, 0.0]}
robot:
  trajectory:
    waypoints: [[1, 1], [15, 1], [15, 8]]
    speed: 0.3
sensor:
  mount: {x: 0.0, y: 0.0, z: 0.5, yaw_deg: 90}
  sweep: {amplitude_deg: 70, period_s: 6}
  rate_hz: 50
  config: {pattern: saw, slope: 128, nincr: 512, bw_mhz: 250, divisor: 8, samples: 288, padding: 1}
laser: {beams: 180, fov_deg: 180, max_range_m: 30}
seed: 1
"#;
    let sc = scene(yaml);
    assert_eq!(sc.segments.len(), 3);
    let mut sim = Simulator::new(sc, None, None).unwrap();
    let m = sim.next_measurement();
    assert_eq!(m.raw_if.len(), 288);
    let m2 = sim.next_measurement();
    assert!((m2.t_s - 0.02).abs() < 1e-12);
    assert!(sim.duration_s() > 14.0 / 0.3);
}

#[test]
fn laser_sees_a_wall_at_3_m_and_mostly_through_glass() {
    let sc = scene("walls: [{material: brick, points: [[3, -20], [3, 20]]}]\nlaser: {beams: 181, fov_deg: 180, max_range_m: 30, noise_std_m: 0.005}\n");
    let mut sim = Simulator::new(sc, None, Some(1)).unwrap();
    let scan = sim.laser_scan(0.0).unwrap();
    let mid = scan.ranges_m[90] as f64;
    assert!((mid - 3.0).abs() < 0.03, "{mid}");
    // Beam at angle a hits the wall at 3 / cos(a).
    for i in [60usize, 120] {
        let a = scan.angle_min_rad + scan.angle_increment_rad * i as f64;
        assert!((scan.ranges_m[i] as f64 - 3.0 / a.cos()).abs() < 0.03);
    }
    let sc = scene("walls: [{material: glass, points: [[3, -20], [3, 20]]}, {material: brick, points: [[6, -40], [6, 40]]}]\nlaser: {beams: 181, fov_deg: 120}\n");
    let mut sim = Simulator::new(sc, None, Some(1)).unwrap();
    let scan = sim.laser_scan(0.0).unwrap();
    let through = scan.ranges_m.iter().filter(|&&r| r > 4.0).count() as f64 / scan.ranges_m.len() as f64;
    assert!(through > 0.8 && through < 0.98, "{through}");
}

fn indoor() -> Scene {
    scene(include_str!("../../../python/radarmap/scenes/indoor.yaml"))
}

#[test]
fn builtin_scenes_run_and_see_things() {
    for yaml in [
        include_str!("../../../python/radarmap/scenes/indoor.yaml"),
        include_str!("../../../python/radarmap/scenes/open.yaml"),
    ] {
        let mut sim = Simulator::new(scene(yaml), None, None).unwrap();
        assert!(sim.duration_s() > 40.0 && sim.duration_s() < 90.0, "{}", sim.duration_s());
        let m = sim.next_measurement();
        assert!(m.raw_if.iter().any(|&v| v.abs() > 500));
        assert!(sim.laser_scan(0.0).unwrap().ranges_m.iter().any(|r| r.is_finite()));
    }
}

/// Prints measurements/s for the indoor scene (Table 4.1) including range processing.
#[test]
fn report_speed() {
    let mut sim = Simulator::new(indoor(), None, None).unwrap();
    let mut rp = RangeProcessor::new(sim.config());
    let mut raw = vec![0i16; 288];
    let mut prof = vec![0f32; rp.n_bins()];
    let n = 3000;
    let t0 = std::time::Instant::now();
    let mut n_ret = 0;
    for _ in 0..n {
        sim.next_measurement_into(&mut raw);
        rp.process_into(&raw, &mut prof);
    }
    let dt = t0.elapsed().as_secs_f64();
    for i in 0..20 {
        let pose = SensorPose { x_m: 2.0 + 0.3 * i as f64, y_m: 1.8, z_m: 0.5, yaw_rad: 1.57, tilt_rad: 0.0 };
        n_ret += sim.returns_at(pose, 0.0).len();
    }
    println!(
        "indoor: {:.0} measurements/s ({:.1} µs each), ~{} returns each",
        n as f64 / dt,
        dt / n as f64 * 1e6,
        n_ret / 20
    );
}
