//! Range processing exposed to Python over numpy arrays.

use crate::config::PySensorConfig;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use radarmap_core::dsp::RangeProcessor;

/// Range profiles (float32, shape (n, n_bins)) of sample blocks (shape (n, samples)).
#[pyfunction]
fn range_profiles<'py>(
    py: Python<'py>,
    config: &PySensorConfig,
    blocks: PyReadonlyArray2<'py, i16>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let shape = blocks.shape();
    let samples = config.inner.samples as usize;
    if shape[1] != samples {
        return Err(PyValueError::new_err(format!(
            "blocks: {} samples per row is invalid (expected {} = config.samples)",
            shape[1], samples
        )));
    }
    let blocks = blocks.as_array();
    let mut proc = RangeProcessor::new(&config.inner);
    let n_bins = proc.n_bins();
    let mut out = numpy::ndarray::Array2::<f32>::zeros((shape[0], n_bins));
    let mut row_buf = vec![0i16; samples];
    for (i, row) in blocks.rows().into_iter().enumerate() {
        for (d, s) in row_buf.iter_mut().zip(row.iter()) {
            *d = *s;
        }
        let mut out_row = out.row_mut(i);
        let slice = out_row.as_slice_mut().expect("row-major output");
        proc.process_into(&row_buf, slice);
    }
    Ok(out.into_pyarray(py))
}

/// Range profile (float32, n_bins) of one sample block.
#[pyfunction]
fn range_profile<'py>(
    py: Python<'py>,
    config: &PySensorConfig,
    block: numpy::PyReadonlyArray1<'py, i16>,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let block = block.as_array();
    let samples = config.inner.samples as usize;
    if block.len() != samples {
        return Err(PyValueError::new_err(format!(
            "block: {} samples is invalid (expected {} = config.samples)",
            block.len(),
            samples
        )));
    }
    let v: Vec<i16> = block.iter().copied().collect();
    Ok(RangeProcessor::new(&config.inner).process(&v).into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(range_profiles, m)?)?;
    m.add_function(wrap_pyfunction!(range_profile, m)?)?;
    Ok(())
}
