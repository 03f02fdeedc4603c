//! Speed of the simulator on one scene, one core:
//!
//!     cargo run --release -p radarmap-sim --example sim_bench -- SCENE.yaml [N]
//!
//! Prints measurements/s of the whole simulator (propagation + IF synthesis)
//! and of the propagation alone, over the first N measurements (default 2000).

use radarmap_sim::propagation::Propagator;
use radarmap_sim::{Scene, Simulator, Vec2};
use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = Path::new(args.get(1).expect("usage: sim_bench SCENE.yaml [N]"));
    let n: u64 = args.get(2).map(|s| s.parse().expect("N")).unwrap_or(2000);
    let text = std::fs::read_to_string(path).expect("scene file");
    let base = path.parent().unwrap().to_path_buf();
    let load = |name: &str| std::fs::read_to_string(base.join(name)).map_err(|e| e.to_string());
    let scene = Scene::from_yaml_str(&text, &load).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Simulator::new(scene.clone(), None, None).expect("scene runs");
    let n = n.min(sim.n_measurements());
    let t0 = Instant::now();
    let mut sensors = Vec::with_capacity(n as usize);
    for _ in 0..n {
        let m = sim.next_measurement();
        sensors.push((m.sensor, m.t_s));
    }
    let whole = t0.elapsed().as_secs_f64();
    let mut prop = Propagator::new(&scene);
    let mut rets = Vec::new();
    let mut n_ret = 0usize;
    let t1 = Instant::now();
    for (pose, t_s) in &sensors {
        prop.compute(&scene, pose, Vec2::new(0.1, 0.0), *t_s, &mut rets);
        n_ret += rets.len();
    }
    let prop_s = t1.elapsed().as_secs_f64();
    println!(
        "{}: {} segments, {n} measurements: simulator {:.0}/s, propagation alone {:.0}/s ({:.1} returns/measurement)",
        scene.name,
        scene.segments.len(),
        n as f64 / whole,
        n as f64 / prop_s,
        n_ret as f64 / n as f64
    );
}
