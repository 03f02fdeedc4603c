//! The sim front end on the built-in indoor scene.

mod common;
use radarmap_server::frontend::sim::SimFrontEnd;
use radarmap_server::frontend::FrontEnd;
use radarmap_server::hub::Kind;
use std::path::Path;
use std::time::{Duration, Instant};

#[test]
fn sim_front_end_streams_poses_pan_and_profiles() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../python/radarmap/scenes/indoor.yaml");
    let fe = SimFrontEnd::from_file(&scene, Some(3)).expect("indoor scene loads");
    let rate = fe.nominal_rate_hz(&fe.initial_config().unwrap()).unwrap();
    let engine = common::fast_engine(Box::new(fe));
    let mut sub = common::subscribe(&engine, 4096, Kind::Both);
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut frames = Vec::new();
    while frames.len() < 50 && Instant::now() < deadline {
        if let Ok(d) = sub.rx.try_recv() {
            frames.push(d.frame);
        } else {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    assert_eq!(frames.len(), 50);
    for (k, w) in frames.windows(2).enumerate() {
        assert_eq!(w[1].seq, w[0].seq + 1);
        assert!(((w[1].t_s - w[0].t_s) - 1.0 / rate).abs() < 1e-9, "virtual clock at rate_hz ({k})");
    }
    let f = &frames[10];
    assert!(f.pose.is_some() && f.odometry.is_some());
    assert_eq!(f.n_samples, 288);
    assert!(f.profile().iter().any(|&a| a > 1.0), "some echo in the room");
    assert!((f.mount.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
}
