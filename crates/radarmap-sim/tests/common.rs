#![allow(dead_code)]
use radarmap_core::dsp::RangeProcessor;
use radarmap_core::SensorConfig;
use radarmap_sim::{Scene, SensorPose, Simulator};

pub fn scene(yaml: &str) -> Scene {
    Scene::from_yaml_str(yaml, &|_| Err("no files in tests".into())).unwrap_or_else(|e| panic!("{e}"))
}

pub fn origin() -> SensorPose {
    SensorPose { x_m: 0.0, y_m: 0.0, z_m: 0.5, yaw_rad: 0.0, tilt_rad: 0.0 }
}

pub fn profile(sim: &Simulator, raw: &[i16]) -> Vec<f32> {
    RangeProcessor::new(sim.config()).process(raw)
}

/// Index of the largest bin, ignoring bins below `from`.
pub fn argmax(p: &[f32], from: usize) -> usize {
    (from..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap()
}

/// Peak position in bins with parabolic interpolation of the log magnitude.
pub fn peak_bins(p: &[f32], from: usize) -> f64 {
    let k = argmax(p, from);
    if k == 0 || k + 1 >= p.len() {
        return k as f64;
    }
    let (a, b, c) = ((p[k - 1] as f64).ln(), (p[k] as f64).ln(), (p[k + 1] as f64).ln());
    let d = a - 2.0 * b + c;
    if d.abs() < 1e-12 {
        k as f64
    } else {
        k as f64 + 0.5 * (a - c) / d
    }
}

pub fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

pub fn config(yaml_cfg: &str) -> SensorConfig {
    serde_yaml::from_str(yaml_cfg).unwrap()
}
