//! Rough floor/ceiling clutter (`clutter_db` of a plane): off unless asked for,
//! lit through the vertical sidelobes, blocked by opaque walls, deterministic.
mod common;
use common::scene;
use radarmap_sim::{ReturnSource, SensorPose, Simulator};

const BASE: &str = "name: t\nwalls: []\ntargets: []\nfloor: {height_m: 0.0, material: concrete";

fn floor_returns(yaml_tail: &str, walls: &str) -> Vec<radarmap_sim::Return> {
    let y = format!("{BASE}{yaml_tail}}}\n").replace("walls: []", walls);
    let mut sim = Simulator::new(scene(&y), None, None).unwrap();
    let pose = SensorPose { x_m: 0.0, y_m: 0.0, z_m: 1.3, yaw_rad: 0.0, tilt_rad: 0.0 };
    sim.returns_at(pose, 0.0).into_iter().filter(|r| r.source == ReturnSource::Floor).collect()
}

#[test]
fn no_clutter_unless_the_scene_asks() {
    assert!(floor_returns("", "walls: []").is_empty());
}

#[test]
fn sidelobes_light_the_floor_and_opaque_walls_block_it() {
    let open = floor_returns(", clutter_db: -10", "walls: []");
    assert!(!open.is_empty());
    let power_in = |rs: &[radarmap_sim::Return], lo: f64, hi: f64| -> f64 {
        rs.iter().filter(|r| r.range_m >= lo && r.range_m < hi).map(|r| r.amplitude * r.amplitude).sum()
    };
    // Second sidelobe (25°) hits a floor 1.3 m below at ≈ 3 m slant range; the
    // blind spot between the sidelobes (19°) at ≈ 4 m is darker.
    assert!(power_in(&open, 2.9, 3.3) > 3.0 * power_in(&open, 3.8, 4.2));
    let walled = floor_returns(", clutter_db: -10", "walls: [{material: brick, points: [[3, -10], [3, 10]]}]");
    // Rays up to ±37.5° reach the wall at ≤ 3/cos 37.5° = 3.78 m ground range.
    assert!(walled.iter().all(|r| r.range_m < 3.79f64.hypot(1.3) + 0.02));
    assert!(open.iter().any(|r| r.range_m > 6.0));
    assert!(power_in(&walled, 0.0, 3.2) > 0.99 * power_in(&open, 0.0, 3.2));
    // Deterministic: the same pose gives the same echoes.
    assert_eq!(open, floor_returns(", clutter_db: -10", "walls: []"));
}
