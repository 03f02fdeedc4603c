//! Throughput measurement of the mapper on synthetic Table 4.1 profiles, so
//! cell updates/s and bytes per update can be computed (`radarmap bench`).

use crate::mapper::{Algorithm, Mapper, Measurement};
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Throughput {
    pub measurements: u64,
    pub cells_updated: u64,
    pub seconds: f64,
    /// CPU time of the measuring thread (Linux schedstat), when available:
    /// on a shared machine, n / cpu_seconds is the rate an idle core would give.
    pub cpu_seconds: Option<f64>,
    pub measurements_per_s: f64,
    pub cell_updates_per_s: f64,
    /// Layer bytes read + written per cell update (`Mapper::bytes_touched_per_cell_update`).
    pub bytes_touched_per_cell_update: usize,
    pub bytes_read_per_cell_update: usize,
    pub bytes_written_per_cell_update: usize,
}

/// A Table 4.1 profile: 145 bins of 0.2 m, noise floor ≈ 1 with a
/// deterministic ripple, and a target of amplitude 100 at `target_m`
/// (None = no target: open space to the maximum range).
pub fn synthetic_profile(target_m: Option<f64>, seed: u32) -> (Vec<f64>, Vec<f32>) {
    let range: Vec<f64> = (0..145).map(|i| i as f64 * 0.2).collect();
    let mut x = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
    let profile = range
        .iter()
        .map(|&r| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            let noise = 0.5 + (x as f32 / u32::MAX as f32);
            match target_m {
                Some(t) if (r - t).abs() < 0.1 => 100.0,
                _ => noise,
            }
        })
        .collect();
    (range, profile)
}

/// Integrate `n` measurements of a robot turning on the spot at the origin
/// while its radar sees a target at `target_m` (or nothing), and time it.
pub fn measure_throughput(algo: Algorithm, resolution_m: f64, target_m: Option<f64>, n: u64) -> Throughput {
    let mut mapper = Mapper::new(resolution_m, algo).expect("valid resolution");
    let profiles: Vec<_> = (0..16).map(|s| synthetic_profile(target_m, s)).collect();
    let start = Instant::now();
    let cpu0 = thread_cpu_ns();
    let mut cells = 0u64;
    for i in 0..n {
        let (range, profile) = &profiles[(i % 16) as usize];
        let m = Measurement {
            sensor_xyz_m: [0.01 * (i % 100) as f64, 0.0, 0.5],
            bearing_rad: i as f64 * 0.037,
            beamwidth_rad: 26f64.to_radians(),
            range_m: range,
            profile,
        };
        cells += mapper.integrate(&m).unwrap_or(0);
    }
    let seconds = start.elapsed().as_secs_f64().max(1e-9);
    let cpu_seconds = match (cpu0, thread_cpu_ns()) {
        (Some(a), Some(b)) if b > a => Some((b - a) as f64 * 1e-9),
        _ => None,
    };
    Throughput {
        measurements: n,
        cells_updated: cells,
        seconds,
        cpu_seconds,
        measurements_per_s: n as f64 / seconds,
        cell_updates_per_s: cells as f64 / seconds,
        bytes_touched_per_cell_update: mapper.bytes_touched_per_cell_update(),
        bytes_read_per_cell_update: mapper.bytes_read_per_cell_update(),
        bytes_written_per_cell_update: mapper.bytes_written_per_cell_update(),
    }
}

/// Nanoseconds this thread has run on a CPU (first field of schedstat).
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}
