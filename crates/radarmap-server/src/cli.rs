//! The `radarmap-server` command line: parse arguments, build the front end and pan source, run the engine and
//! the gRPC server until SIGINT/SIGTERM. Lives in the library so that the same server runs from the standalone
//! binary (the board) and from the Python extension module (`python -m radarmap.server_main`, what a
//! `pip install`ed radarmap starts: no Rust toolchain needed).
//!
//! radarmap-server --scene FILE --bind HOST:PORT [--as-fast-as-possible]
//!                 [--frontend sim|spidev|tone] [--token T] [--tls-cert F --tls-key F]
//!
//! Prints "radarmap-server listening on ADDR" on stdout once it accepts
//! connections (with --bind HOST:0 the port is the one the OS chose).

use crate::engine::{Engine, EngineOptions};
use crate::frontend::spi::SpiFrontEnd;
use crate::frontend::tone::ToneFrontEnd;
use crate::frontend::FrontEnd;
use crate::pan::{EmulatedStepper, PanSource, SerialLink, SerialPortLink, SerialSweeper, SimulatedSweeper};
use crate::server::{check_bind, serve, ServeOptions};
use clap::{Parser, ValueEnum};
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum FrontEndKind {
    /// The radarmap-sim simulator running the scene.
    Sim,
    /// Orion hardware over Linux SPI (not yet run on hardware).
    Spidev,
    /// A tone generator (pipeline tests; no scene needed).
    Tone,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum PanKind {
    /// Simulated sweeper (amplitude/period from the scene or SetSweep).
    Sim,
    /// Stepper controller on --serial-port.
    Serial,
    /// The serial sweeper driver talking to an emulated stepper controller
    /// (exercises the serial path without hardware).
    Emulated,
}

#[derive(Parser, Debug)]
#[command(name = "radarmap-server", version, about = "IGEP Radar Lambda sensor server (gRPC radarmap.v1.RadarSensor)")]
struct Cli {
    /// Scene file (YAML, SPEC §4) for the sim front end.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Address to listen on. Non-loopback addresses require --token.
    #[arg(long, default_value = "127.0.0.1:50051")]
    bind: SocketAddr,
    /// Do not pace in real time: acquire as fast as possible.
    #[arg(long)]
    as_fast_as_possible: bool,
    #[arg(long, value_enum, default_value = "sim")]
    frontend: FrontEndKind,
    /// Bearer token clients must send ("authorization: Bearer T"); also RADARMAP_TOKEN.
    #[arg(long, env = "RADARMAP_TOKEN", hide_env_values = true)]
    token: Option<String>,
    /// TLS certificate chain (PEM); needs --tls-key.
    #[arg(long, requires = "tls_key")]
    tls_cert: Option<PathBuf>,
    /// TLS private key (PEM); needs --tls-cert.
    #[arg(long, requires = "tls_cert")]
    tls_key: Option<PathBuf>,
    /// Pacing rate override (measurements/s).
    #[arg(long)]
    rate_hz: Option<f64>,
    /// Simulator seed override.
    #[arg(long)]
    seed: Option<u64>,
    /// Default per-client queue length (frames).
    #[arg(long, default_value_t = 64)]
    queue: usize,
    /// Largest number of simultaneous clients.
    #[arg(long, default_value_t = 64)]
    max_clients: usize,
    /// spidev node of the DDS.
    #[arg(long, default_value = "/dev/spidev1.0")]
    spi_dds: String,
    /// spidev node of the ADC.
    #[arg(long, default_value = "/dev/spidev1.1")]
    spi_adc: String,
    #[arg(long, value_enum, default_value = "sim")]
    pan: PanKind,
    /// Serial port of the stepper controller (--pan serial).
    #[arg(long, default_value = "/dev/ttyUSB0")]
    serial_port: String,
}

fn fail(msg: impl std::fmt::Display) -> ! {
    eprintln!("radarmap-server: error: {msg}");
    std::process::exit(2)
}

fn build_frontend(cli: &Cli) -> Box<dyn FrontEnd> {
    match cli.frontend {
        FrontEndKind::Tone => Box::new(ToneFrontEnd::default()),
        FrontEndKind::Sim => {
            let Some(path) = &cli.scene else { fail("--scene FILE is required for --frontend sim") };
            match crate::frontend::sim::SimFrontEnd::from_file(path, cli.seed) {
                Ok(f) => Box::new(f),
                Err(e) => fail(format!("scene: {}: {e}", path.display())),
            }
        }
        FrontEndKind::Spidev => {
            #[cfg(target_os = "linux")]
            {
                match SpiFrontEnd::open(&cli.spi_dds, &cli.spi_adc) {
                    Ok(f) => Box::new(f),
                    Err(e) => fail(format!("spidev: {} / {}: {e}", cli.spi_dds, cli.spi_adc)),
                }
            }
            #[cfg(not(target_os = "linux"))]
            {
                let _ = SpiFrontEnd::new;
                fail("--frontend spidev needs Linux")
            }
        }
    }
}

async fn wait_for_signal() {
    #[cfg(unix)]
    {
        let mut term =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
        tokio::select! { _ = tokio::signal::ctrl_c() => {}, _ = term.recv() => {} }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// Runs the server with `args` (the first is the program name, as in `std::env::args`). Returns the exit code;
/// usage errors, `--help` and fatal errors exit the process as a command line does.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = Cli::parse_from(args);
    if let Err(e) = check_bind(&cli.bind, cli.token.as_deref()) {
        fail(e);
    }
    if cli.queue == 0 {
        fail("queue: 0 is invalid (expected an integer ≥ 1)");
    }
    let frontend = build_frontend(&cli);
    let pan: Box<dyn PanSource> = match cli.pan {
        PanKind::Sim => {
            let (a, p) = frontend.initial_sweep().unwrap_or((0.0, 0.0));
            Box::new(SimulatedSweeper::new(a, p))
        }
        PanKind::Serial | PanKind::Emulated => {
            let (link, name): (Box<dyn SerialLink>, &str) = if matches!(cli.pan, PanKind::Emulated) {
                (Box::new(EmulatedStepper::host_clock()), "emulated")
            } else {
                let link = SerialPortLink::open(&cli.serial_port)
                    .unwrap_or_else(|e| fail(format!("serial-port: {}: {e}", cli.serial_port)));
                (Box::new(link), &cli.serial_port)
            };
            let mut s = SerialSweeper::new(link, name)
                .unwrap_or_else(|e| fail(format!("serial-port: {}: {e}", cli.serial_port)));
            if let Some((a, p)) = frontend.initial_sweep() {
                if a > 0.0 {
                    s.set_sweep(a, p, 0.0).unwrap_or_else(|e| fail(e));
                }
            }
            Box::new(s)
        }
    };
    let options = EngineOptions {
        as_fast_as_possible: cli.as_fast_as_possible,
        rate_hz: cli.rate_hz,
        max_clients: cli.max_clients,
    };
    if let Some(r) = cli.rate_hz {
        if !(r.is_finite() && r > 0.0 && r <= 100_000.0) {
            fail(format!("rate-hz: {r} is invalid (expected a number in (0, 100000])"));
        }
    }
    let mut engine = Engine::start(frontend, pan, options);
    let serve_opts = ServeOptions {
        token: cli.token.clone(),
        tls: cli.tls_cert.clone().zip(cli.tls_key.clone()),
        default_queue: cli.queue,
    };
    let rt =
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap_or_else(|e| fail(e));
    let shared = engine.shared.clone();
    let result = rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(cli.bind).await.map_err(|e| format!("bind: {}: {e}", cli.bind))?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;
        println!("radarmap-server listening on {addr}");
        let _ = std::io::stdout().flush();
        let stop = std::sync::Arc::new(tokio::sync::Notify::new());
        let stop_rx = stop.clone();
        let hub = shared.hub.clone();
        tokio::spawn(async move {
            wait_for_signal().await;
            // End every stream so graceful draining completes, then serve() returns.
            hub.close_all();
            stop.notify_waiters();
            stop.notify_one();
        });
        let shutdown = {
            let s = stop_rx.clone();
            async move { s.notified().await }
        };
        let served = serve(shared, listener, serve_opts, shutdown);
        tokio::pin!(served);
        tokio::select! {
            r = &mut served => r.map_err(|e| e.to_string()),
            _ = async {
                stop_rx.notified().await;
                tokio::time::sleep(std::time::Duration::from_secs(3)).await;
            } => Ok(()), // connections that do not drain within 3 s are dropped
        }
    });
    engine.stop();
    if let Err(e) = result {
        fail(e);
    }
    0
}
