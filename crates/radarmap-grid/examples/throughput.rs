//! Quick throughput check: `cargo run -p radarmap-grid --release --example throughput`.
use radarmap_grid::bench::measure_throughput;
use radarmap_grid::{Algorithm, BayesParams, ThesisParams};

fn main() {
    let only: Option<String> = std::env::args().nth(1);
    for (name, algo, target, n) in [
        ("thesis indoor 6 m", Algorithm::Thesis(ThesisParams::default()), Some(6.0), 20000),
        ("thesis open 25 m", Algorithm::Thesis(ThesisParams::default()), None, 2000),
        ("bayes open 25 m", Algorithm::Bayes(BayesParams::default()), None, 2000),
    ] {
        if let Some(o) = &only {
            if !name.contains(o.as_str()) {
                continue;
            }
        }
        let t = (0..3)
            .map(|_| measure_throughput(algo.clone(), 0.05, target, n))
            .max_by(|a, b| a.measurements_per_s.total_cmp(&b.measurements_per_s))
            .unwrap();
        let cpu = t.cpu_seconds.unwrap_or(t.seconds);
        println!(
            "{name}: {:.0} meas/s/CPU-s ({:.1}× real time), {:.1} M cells/CPU-s, {} cells/meas",
            t.measurements as f64 / cpu,
            t.measurements as f64 / cpu / 256.08,
            t.cells_updated as f64 / cpu / 1e6,
            t.cells_updated / t.measurements
        );
    }
}
