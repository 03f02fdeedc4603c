//! Python binding of the correlative scan matcher's inner loop
//! (radarmap_grid::correlative), for python/radarmap/slam/matcher.py.

use crate::errors::input_error;
use crate::grid::value_error;
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use radarmap_grid::correlative::{correlative_scores as scores, LogField, Window};

/// Σ w·field(pose ⊕ point) for every (θ, x offset, y offset) of the window:
/// (nθ, nx offsets, ny offsets). `field` (nx, ny) on cells of `cell_m`;
/// `points_m` (n, 2); `weights` one per point, or one per arc of `group` points.
#[pyfunction]
#[pyo3(signature = (field, cell_m, points_m, weights, thetas_rad, offsets_x, offsets_y, group=1))]
#[allow(clippy::too_many_arguments)]
fn correlative_scores<'py>(
    py: Python<'py>,
    field: PyReadonlyArray2<'py, f64>,
    cell_m: f64,
    points_m: PyReadonlyArray2<'py, f64>,
    weights: PyReadonlyArray1<'py, f64>,
    thetas_rad: PyReadonlyArray1<'py, f64>,
    offsets_x: PyReadonlyArray1<'py, i64>,
    offsets_y: PyReadonlyArray1<'py, i64>,
    group: usize,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    if !(cell_m.is_finite() && cell_m > 0.0) {
        return Err(input_error(format!("cell_m: {cell_m} is invalid (expected a cell size > 0 m)")));
    }
    let (nx, ny) = (field.shape()[0], field.shape()[1]);
    if points_m.shape()[1] != 2 {
        return Err(input_error(format!("points_m: shape {:?} is invalid (expected (n, 2))", points_m.shape())));
    }
    let values = field.as_slice().map_err(|_| input_error("field: non-contiguous array (expected C-contiguous)"))?;
    let flat =
        points_m.as_slice().map_err(|_| input_error("points_m: non-contiguous array (expected C-contiguous)"))?;
    let pts: Vec<[f64; 2]> = flat.chunks_exact(2).map(|p| [p[0], p[1]]).collect();
    let (w, th, ox, oy) = (weights.as_array(), thetas_rad.as_array(), offsets_x.as_array(), offsets_y.as_array());
    let (w, th, ox, oy) = (w.to_vec(), th.to_vec(), ox.to_vec(), oy.to_vec());
    let shape = (th.len(), ox.len(), oy.len());
    let out = py.detach(|| {
        let f = LogField { values, nx, ny, cell_m };
        scores(&f, &pts, &w, &Window { thetas_rad: &th, offsets_x: &ox, offsets_y: &oy }, group)
    });
    let out = out.map_err(value_error)?;
    Ok(Array3::from_shape_vec(shape, out).expect("one score per pose").into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(correlative_scores, m)?)
}
