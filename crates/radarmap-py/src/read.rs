//! Python binding of the evidence reading (radarmap_grid::carving::read),
//! for `radarmap.mapping.carving.interpret_evidence`.

use crate::errors::input_error;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radarmap_grid::carving::read::{read_evidence, ReadParams, KNOWN_MIN_EVIDENCE};

/// Evidence (rows, cols, bins) float32 → the map's layers (see
/// `interpret_evidence`): occupancy, known, normal_x, normal_y, hit_weight,
/// free_weight, each (rows, cols).
#[pyfunction]
#[pyo3(signature = (hit, free, *, prior, full_free_bins, p_free_floor, lam, lam_other, thin, miss_halfwidth_rad))]
#[allow(clippy::too_many_arguments)]
fn read_carving_evidence<'py>(
    py: Python<'py>,
    hit: PyReadonlyArray3<'py, f32>,
    free: PyReadonlyArray3<'py, f32>,
    prior: f64,
    full_free_bins: f64,
    p_free_floor: f64,
    lam: f64,
    lam_other: f64,
    thin: bool,
    miss_halfwidth_rad: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let shape = hit.shape().to_vec();
    if free.shape() != shape.as_slice() {
        return Err(input_error(format!("free: shape {:?} is invalid (expected hit's {shape:?})", free.shape())));
    }
    let (rows, cols, bins) = (shape[0], shape[1], shape[2]);
    if bins == 0 {
        return Err(input_error("hit: 0 orientation bins is invalid (expected at least 1)"));
    }
    let h = hit.as_slice().map_err(|_| input_error("hit: non-contiguous array (expected C-contiguous)"))?;
    let f = free.as_slice().map_err(|_| input_error("free: non-contiguous array (expected C-contiguous)"))?;
    let p = ReadParams { prior, full_free_bins, p_free_floor, lam, lam_other, thin, miss_halfwidth_rad };
    let l = py.detach(|| read_evidence(h, f, rows, cols, bins, &p));
    let d = PyDict::new(py);
    let grid = |v: Vec<f32>| Array2::from_shape_vec((rows, cols), v).expect("one value per cell");
    d.set_item("occupancy", grid(l.occupancy).into_pyarray(py))?;
    d.set_item("known", Array2::from_shape_vec((rows, cols), l.known).expect("one per cell").into_pyarray(py))?;
    d.set_item("normal_x", grid(l.normal_x).into_pyarray(py))?;
    d.set_item("normal_y", grid(l.normal_y).into_pyarray(py))?;
    d.set_item("hit_weight", grid(l.hit_weight).into_pyarray(py))?;
    d.set_item("free_weight", grid(l.free_weight).into_pyarray(py))?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CARVING_KNOWN_MIN_EVIDENCE", KNOWN_MIN_EVIDENCE as f64)?;
    m.add_function(wrap_pyfunction!(read_carving_evidence, m)?)
}
