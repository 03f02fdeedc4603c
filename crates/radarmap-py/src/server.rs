//! The sensor server inside the extension module: `python -m radarmap.server_main ARGS` runs exactly what the
//! `radarmap-server` binary runs, so a wheel needs no separate binary or Rust toolchain.

use pyo3::prelude::*;

/// Runs the server with the command line `argv` (argv[0] is the program name) until SIGINT/SIGTERM; returns the
/// exit code. Meant for a dedicated process: the server installs its own signal handlers and exits the process
/// on usage or fatal errors, as the binary does.
#[pyfunction]
fn run_server(py: Python<'_>, argv: Vec<String>) -> i32 {
    py.detach(|| radarmap_server::cli::run(argv))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_server, m)?)
}
