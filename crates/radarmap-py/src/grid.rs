//! Python bindings for radarmap-grid: the thesis and bayes mappers over numpy
//! arrays. Parameters travel as a dict of name → number / string / None.

use crate::errors::input_error;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radarmap_grid::bench::measure_throughput;
use radarmap_grid::params::{BAYES_KEYS, INTERPRET_KEYS, THESIS_KEYS};
use radarmap_grid::{Algorithm, BayesParams, Mapper, Measurement, ParamValue, RangeAxes, SkipReason, ThesisParams};

/// The error for an array argument that is not C-contiguous.
/// A refused parameter, mapper or batch, as Python's ValueError with its message.
pub(crate) fn value_error(e: radarmap_grid::Error) -> PyErr {
    input_error(e.to_string())
}

pub(crate) fn contiguous(name: &str) -> PyErr {
    input_error(format!("{name}: non-contiguous array (expected C-contiguous)"))
}

pub(crate) fn to_value(v: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    if v.is_none() {
        return Ok(ParamValue::Null);
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(ParamValue::Text(s));
    }
    // before the number: a Python bool is also an int; the parameter says which it takes
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Ok(ParamValue::Bool(v.is_truthy()?));
    }
    match v.extract::<f64>() {
        Ok(x) => Ok(ParamValue::Num(x)),
        Err(_) => Err(input_error(format!("parameter: {v} is invalid (expected a number or a string)"))),
    }
}

fn build_algorithm(algorithm: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Algorithm> {
    let mut algo = match algorithm {
        "thesis" => Algorithm::Thesis(ThesisParams::default()),
        "bayes" => Algorithm::Bayes(BayesParams::default()),
        other => return Err(input_error(format!("algorithm: '{other}' is invalid (expected one of thesis, bayes)"))),
    };
    if let Some(d) = params {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let value = to_value(&v)?;
            let r = match &mut algo {
                Algorithm::Thesis(p) => p.set(&name, &value),
                Algorithm::Bayes(p) => p.set(&name, &value),
            };
            r.map_err(value_error)?;
        }
    }
    Ok(algo)
}

pub(crate) fn pairs_to_dict<'py>(
    py: Python<'py>,
    pairs: Vec<(&'static str, ParamValue)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in pairs {
        match v {
            ParamValue::Num(x) => {
                if x.fract() == 0.0 && matches!(k, "sharpen_bins" | "normal_exponent" | "direction_bins") {
                    d.set_item(k, x as i64)?
                } else {
                    d.set_item(k, x)?
                }
            }
            ParamValue::Bool(b) => d.set_item(k, b)?,
            ParamValue::Text(s) => d.set_item(k, s)?,
            ParamValue::Null => d.set_item(k, py.None())?,
        }
    }
    Ok(d)
}

fn algorithm_pairs(a: &Algorithm) -> Vec<(&'static str, ParamValue)> {
    match a {
        Algorithm::Thesis(p) => p.pairs(),
        Algorithm::Bayes(p) => p.pairs(),
    }
}

/// Occupancy-grid mapper (thesis chapter 5 or a log-odds baseline).
#[pyclass(name = "GridMapper", module = "radarmap._core")]
pub struct PyGridMapper {
    inner: Mapper,
}

#[pymethods]
impl PyGridMapper {
    #[new]
    #[pyo3(signature = (resolution_m=0.05, algorithm="thesis", params=None))]
    fn new(resolution_m: f64, algorithm: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let algo = build_algorithm(algorithm, params)?;
        let inner = Mapper::new(resolution_m, algo).map_err(value_error)?;
        Ok(PyGridMapper { inner })
    }

    /// Default parameters of an algorithm.
    #[staticmethod]
    fn default_params<'py>(py: Python<'py>, algorithm: &str) -> PyResult<Bound<'py, PyDict>> {
        pairs_to_dict(py, algorithm_pairs(&build_algorithm(algorithm, None)?))
    }

    /// Names an algorithm accepts.
    #[staticmethod]
    fn param_names(algorithm: &str) -> PyResult<Vec<&'static str>> {
        let extra = match algorithm {
            "thesis" => THESIS_KEYS,
            "bayes" => BAYES_KEYS,
            other => {
                return Err(input_error(format!("algorithm: '{other}' is invalid (expected one of thesis, bayes)")))
            }
        };
        Ok(INTERPRET_KEYS.iter().chain(extra.iter()).copied().collect())
    }

    #[getter]
    fn algorithm(&self) -> &'static str {
        self.inner.algorithm().name()
    }
    #[getter]
    fn resolution_m(&self) -> f64 {
        self.inner.resolution_m()
    }

    /// Effective parameters.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        pairs_to_dict(py, algorithm_pairs(self.inner.algorithm()))
    }

    /// Integrate one measurement. Returns (cells_updated, None) or (0, skip_reason).
    fn integrate(
        &mut self,
        sensor_xyz_m: (f64, f64, f64),
        bearing_rad: f64,
        beamwidth_rad: f64,
        range_m: PyReadonlyArray1<'_, f64>,
        profile: PyReadonlyArray1<'_, f32>,
    ) -> PyResult<(u64, Option<&'static str>)> {
        let r = range_m
            .as_slice()
            .map_err(|_| input_error("range_m: non-contiguous array (expected contiguous float64)"))?;
        let a = profile
            .as_slice()
            .map_err(|_| input_error("profile: non-contiguous array (expected contiguous float32)"))?;
        let m = Measurement {
            sensor_xyz_m: [sensor_xyz_m.0, sensor_xyz_m.1, sensor_xyz_m.2],
            bearing_rad,
            beamwidth_rad,
            range_m: r,
            profile: a,
        };
        Ok(match self.inner.integrate(&m) {
            Ok(c) => (c, None),
            Err(why) => (0, Some(why.name())),
        })
    }

    /// Integrate n measurements: sensor_xyz_m (n, 3), bearing_rad (n,),
    /// beamwidth_rad (n,), range_m (bins,) shared or (n, bins), profiles (n, bins).
    /// Returns (integrated, skipped, cells_updated).
    fn integrate_batch(
        &mut self,
        py: Python<'_>,
        sensor_xyz_m: PyReadonlyArray2<'_, f64>,
        bearing_rad: PyReadonlyArray1<'_, f64>,
        beamwidth_rad: PyReadonlyArray1<'_, f64>,
        range_m: PyReadonlyArrayDyn<'_, f64>,
        profiles: PyReadonlyArray2<'_, f32>,
    ) -> PyResult<(u64, u64, u64)> {
        let shape = sensor_xyz_m.shape();
        if shape[1] != 3 {
            return Err(input_error(format!(
                "sensor_xyz_m: shape ({}, {}) is invalid (expected (n, 3))",
                shape[0], shape[1]
            )));
        }
        let xyz_flat = sensor_xyz_m.as_slice().map_err(|_| contiguous("sensor_xyz_m"))?;
        let xyz: Vec<[f64; 3]> = xyz_flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let n_bins = profiles.shape()[1];
        let axes = match range_m.ndim() {
            1 => RangeAxes::Shared(range_m.as_slice().map_err(|_| contiguous("range_m"))?),
            2 => RangeAxes::PerRow(range_m.as_slice().map_err(|_| contiguous("range_m"))?),
            d => return Err(input_error(format!("range_m: {d} dimensions is invalid (expected 1 or 2)"))),
        };
        let b = bearing_rad.as_slice().map_err(|_| contiguous("bearing_rad"))?;
        let w = beamwidth_rad.as_slice().map_err(|_| contiguous("beamwidth_rad"))?;
        let p = profiles.as_slice().map_err(|_| contiguous("profiles"))?;
        let inner = &mut self.inner;
        let counts = py.detach(|| inner.integrate_batch(&xyz, b, w, axes, p, n_bins)).map_err(value_error)?;
        Ok((counts.integrated, counts.skipped, counts.cells_updated))
    }

    /// Visit only cells col0 ≤ col ≤ col1, row0 ≤ row ≤ row1 from now on (None: all);
    /// tile-parallel mapping gives each work unit's mapper its unit's box.
    #[pyo3(signature = (clip=None))]
    fn set_clip(&mut self, clip: Option<(i32, i32, i32, i32)>) -> PyResult<()> {
        let b = match clip {
            None => None,
            Some((c0, r0, c1, r1)) if c0 <= c1 && r0 <= r1 => {
                Some(radarmap_grid::tiles::CellBox { col_min: c0, row_min: r0, col_max: c1, row_max: r1 })
            }
            Some(b) => {
                return Err(input_error(format!("clip: {b:?} is invalid (expected col0 <= col1, row0 <= row1)")))
            }
        };
        self.inner.set_clip(b);
        Ok(())
    }

    /// Counters: integrated, no_information, cells_updated, skipped (dict by reason).
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.stats();
        let d = PyDict::new(py);
        d.set_item("integrated", s.integrated)?;
        d.set_item("no_information", s.no_information)?;
        d.set_item("cells_updated", s.cells_updated)?;
        let sk = PyDict::new(py);
        for r in SkipReason::ALL {
            sk.set_item(r.name(), s.skipped[r as usize])?;
        }
        d.set_item("skipped", sk)?;
        d.set_item("tiles", self.inner.grid().tile_count())?;
        d.set_item("bytes_allocated", self.inner.grid().bytes_allocated())?;
        d.set_item("bytes_touched_per_cell_update", self.inner.bytes_touched_per_cell_update())?;
        Ok(d)
    }

    /// Dense layers over the bounding box of touched cells, [row, col], row 0 at
    /// the bottom, plus origin_xy_m and resolution_m.
    fn export<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.inner.export();
        let (h, w) = (m.height, m.width);
        let d = PyDict::new(py);
        let shape_err = |e: numpy::ndarray::ShapeError| input_error(e.to_string());
        d.set_item("occupancy", Array2::from_shape_vec((h, w), m.p).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("normal_x", Array2::from_shape_vec((h, w), m.normal_x).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("normal_y", Array2::from_shape_vec((h, w), m.normal_y).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("a_max", Array2::from_shape_vec((h, w), m.a_max).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("direction_mask", Array2::from_shape_vec((h, w), m.dir_mask).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("p_min", Array2::from_shape_vec((h, w), m.p_min).map_err(shape_err)?.into_pyarray(py))?;
        let known: Vec<bool> = m.known.iter().map(|&k| k != 0).collect();
        d.set_item("known", Array2::from_shape_vec((h, w), known).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("origin_xy_m", m.origin_xy_m)?;
        d.set_item("resolution_m", m.resolution_m)?;
        Ok(d)
    }
}

/// Time the mapper on synthetic Table 4.1 profiles (target_m None = open space).
#[pyfunction]
#[pyo3(signature = (algorithm="thesis", resolution_m=0.05, target_m=Some(6.0), n=2000, params=None))]
fn grid_throughput<'py>(
    py: Python<'py>,
    algorithm: &str,
    resolution_m: f64,
    target_m: Option<f64>,
    n: u64,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let algo = build_algorithm(algorithm, params)?;
    let t = py.detach(|| measure_throughput(algo, resolution_m, target_m, n));
    let d = PyDict::new(py);
    d.set_item("measurements", t.measurements)?;
    d.set_item("cells_updated", t.cells_updated)?;
    d.set_item("seconds", t.seconds)?;
    d.set_item("measurements_per_s", t.measurements_per_s)?;
    d.set_item("cpu_seconds", t.cpu_seconds)?;
    d.set_item("cell_updates_per_s", t.cell_updates_per_s)?;
    d.set_item("bytes_touched_per_cell_update", t.bytes_touched_per_cell_update)?;
    d.set_item("bytes_read_per_cell_update", t.bytes_read_per_cell_update)?;
    d.set_item("bytes_written_per_cell_update", t.bytes_written_per_cell_update)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGridMapper>()?;
    m.add_function(wrap_pyfunction!(grid_throughput, m)?)?;
    Ok(())
}
