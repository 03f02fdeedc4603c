//! Thin PyO3 bindings: arrays in, arrays out; bad input raises radarmap.errors.InputError (SceneError for
//! scene files) with the message naming the field, value and what was expected.

use pyo3::prelude::*;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod carving;
mod config;
mod dsp;
mod errors;
mod grid;
mod matcher;
mod read;
mod server;
mod sim;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    config::register(m)?;
    dsp::register(m)?;
    sim::register(m)?;
    grid::register(m)?;
    carving::register(m)?;
    matcher::register(m)?;
    read::register(m)?;
    server::register(m)?;
    Ok(())
}
