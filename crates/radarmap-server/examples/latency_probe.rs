//! Acquisition → client latency of a running radarmap-server, measured by N concurrent gRPC clients written in
//! Rust, so the figure is the server's and the transport's, not a client interpreter's.
//!
//!     cargo run --release -p radarmap-server --example latency_probe -- ADDR [CLIENTS] [FRAMES] [WARMUP]
//!
//! Each client streams profiles and records `now − FrameHeader.acquired_unix_ns` (one host clock) for every
//! frame after WARMUP; gaps in `seq` are counted as lost. Prints one JSON object.

use radarmap_server::proto;
use radarmap_server::proto::radar_sensor_client::RadarSensorClient;
use std::time::{SystemTime, UNIX_EPOCH};

fn unix_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

struct ClientResult {
    latencies_ms: Vec<f64>,
    lost: u64,
}

async fn one_client(url: String, frames: usize, warmup: usize) -> Result<ClientResult, String> {
    let mut c = RadarSensorClient::connect(url.clone()).await.map_err(|e| format!("connect {url}: {e}"))?;
    let req = proto::StreamRequest { kind: proto::FrameKind::Profile as i32, queue_capacity: 64 };
    let mut stream = c.stream(req).await.map_err(|e| format!("stream: {e}"))?.into_inner();
    let mut out = ClientResult { latencies_ms: Vec::with_capacity(frames), lost: 0 };
    let mut last_seq: Option<u64> = None;
    let mut seen = 0usize;
    while out.latencies_ms.len() < frames {
        let Some(frame) = stream.message().await.map_err(|e| format!("stream: {e}"))? else { break };
        let now = unix_ns();
        let Some(h) = frame.header else { continue };
        if let Some(prev) = last_seq {
            out.lost += h.seq.saturating_sub(prev + 1);
        }
        last_seq = Some(h.seq);
        seen += 1;
        if seen > warmup {
            out.latencies_ms.push(now.saturating_sub(h.acquired_unix_ns) as f64 * 1e-6);
        }
    }
    Ok(out)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

fn arg<T: std::str::FromStr>(args: &[String], i: usize, default: T, name: &str) -> T {
    match args.get(i) {
        None => default,
        Some(s) => s.parse().unwrap_or_else(|_| {
            eprintln!("latency_probe: {name}: {s:?} is invalid (expected a non-negative integer)");
            std::process::exit(2)
        }),
    }
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(addr) = args.get(1) else {
        eprintln!("usage: latency_probe ADDR [CLIENTS] [FRAMES] [WARMUP]");
        std::process::exit(2)
    };
    let clients: usize = arg(&args, 2, 8, "CLIENTS");
    let frames: usize = arg(&args, 3, 2000, "FRAMES");
    let warmup: usize = arg(&args, 4, 50, "WARMUP");
    let url = format!("http://{addr}");
    let tasks: Vec<_> = (0..clients).map(|_| tokio::spawn(one_client(url.clone(), frames, warmup))).collect();
    let mut all = Vec::new();
    let mut lost = 0;
    for t in tasks {
        match t.await {
            Ok(Ok(r)) => {
                all.extend(r.latencies_ms);
                lost += r.lost;
            }
            Ok(Err(e)) => {
                eprintln!("latency_probe: {e}");
                std::process::exit(1)
            }
            Err(e) => {
                eprintln!("latency_probe: client task failed: {e}");
                std::process::exit(1)
            }
        }
    }
    all.sort_by(|a, b| a.total_cmp(b));
    println!(
        "{{\"clients\": {clients}, \"frames\": {}, \"lost\": {lost}, \"p50_ms\": {:.4}, \"p99_ms\": {:.4}, \
         \"p999_ms\": {:.4}, \"max_ms\": {:.4}}}",
        all.len(),
        percentile(&all, 0.5),
        percentile(&all, 0.99),
        percentile(&all, 0.999),
        all.last().copied().unwrap_or(f64::NAN)
    );
}
