//! Range processing exposed to Python over numpy arrays.

use crate::config::PySensorConfig;
use crate::errors::input_error;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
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
        return Err(input_error(format!(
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
        return Err(input_error(format!(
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
    register_detect(m)
}

// ---------------------------------------------------------------------------
// Detection and triangle processing.

use numpy::PyReadonlyArray1;
use pyo3::types::PyDict;
use radarmap_core::dsp::detect::{ca_cfar_alpha, interpolate_peak, os_cfar_alpha, os_rank};
use radarmap_core::dsp::triangle::{split_ramps, Combine};
use radarmap_core::dsp::{
    CfarParams, DetectOptions, Detector, Interpolation, OsCfarParams, TriangleOptions, TriangleProcessor,
};
use radarmap_core::Window;

fn parse_interpolation(s: &str) -> PyResult<Interpolation> {
    match s {
        "none" => Ok(Interpolation::None),
        "parabolic" => Ok(Interpolation::Parabolic),
        "gaussian" => Ok(Interpolation::Gaussian),
        other => {
            Err(input_error(format!("interpolation: '{other}' is invalid (expected one of none, parabolic, gaussian)")))
        }
    }
}

fn check_pfa(pfa: f64) -> PyResult<()> {
    if !(pfa > 0.0 && pfa < 1.0) {
        return Err(input_error(format!("pfa: {pfa} is invalid (expected a probability in (0, 1))")));
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn parse_detector(
    method: &str,
    pfa: f64,
    guard_cells: usize,
    training_cells: usize,
    rank_fraction: f64,
    threshold: Option<f64>,
) -> PyResult<Detector> {
    let cfar = || -> PyResult<CfarParams> {
        check_pfa(pfa)?;
        if training_cells == 0 {
            return Err(input_error("training_cells: 0 is invalid (expected at least 1)"));
        }
        Ok(CfarParams { guard_cells, training_cells, pfa })
    };
    match method {
        "max" | "max-response" => Ok(Detector::MaxResponse),
        "fixed" => match threshold {
            Some(t) if t.is_finite() => Ok(Detector::Fixed { threshold: t }),
            other => Err(input_error(format!(
                "threshold: {other:?} is invalid (expected a finite amplitude for method 'fixed')"
            ))),
        },
        "ca-cfar" => Ok(Detector::CaCfar(cfar()?)),
        "os-cfar" => {
            if !(rank_fraction > 0.0 && rank_fraction <= 1.0) {
                return Err(input_error(format!(
                    "rank_fraction: {rank_fraction} is invalid (expected a fraction in (0, 1])"
                )));
            }
            Ok(Detector::OsCfar(OsCfarParams { cfar: cfar()?, rank_fraction }))
        }
        other => Err(input_error(format!(
            "method: '{other}' is invalid (expected one of max-response, fixed, ca-cfar, os-cfar)"
        ))),
    }
}

fn detect_options(
    config: Option<&PySensorConfig>,
    range_bin_m: Option<f64>,
    min_range_m: Option<f64>,
    max_range_m: Option<f64>,
    peaks_only: bool,
    interpolation: &str,
) -> PyResult<DetectOptions> {
    let base = match config {
        Some(c) => DetectOptions::for_config(&c.inner),
        None => DetectOptions {
            range_bin_m: range_bin_m.ok_or_else(|| {
                input_error("range_bin_m: None is invalid (expected a bin size in metres when no config is given)")
            })?,
            min_range_m: 0.0,
            max_range_m: f64::INFINITY,
            peaks_only,
            interpolation: Interpolation::Gaussian,
        },
    };
    let opts = DetectOptions {
        range_bin_m: range_bin_m.unwrap_or(base.range_bin_m),
        min_range_m: min_range_m.unwrap_or(base.min_range_m),
        max_range_m: max_range_m.unwrap_or(base.max_range_m),
        peaks_only,
        interpolation: parse_interpolation(interpolation)?,
    };
    if !(opts.range_bin_m > 0.0 && opts.range_bin_m.is_finite()) {
        return Err(input_error(format!(
            "range_bin_m: {} is invalid (expected a positive number of metres)",
            opts.range_bin_m
        )));
    }
    Ok(opts)
}

/// Detections in one profile. Returns a dict of numpy arrays: bin (int64),
/// bin_frac, range_m, amplitude, detection_threshold (float64, one per
/// detection) and threshold (float64 per profile bin, NaN where not searched).
#[pyfunction]
#[pyo3(signature = (profile, config=None, *, method="os-cfar", pfa=1e-3, guard_cells=2, training_cells=8,
    rank_fraction=0.75, threshold=None, range_bin_m=None, min_range_m=None, max_range_m=None,
    peaks_only=true, interpolation="gaussian"))]
#[allow(clippy::too_many_arguments)]
fn detect<'py>(
    py: Python<'py>,
    profile: PyReadonlyArray1<'py, f32>,
    config: Option<&PySensorConfig>,
    method: &str,
    pfa: f64,
    guard_cells: usize,
    training_cells: usize,
    rank_fraction: f64,
    threshold: Option<f64>,
    range_bin_m: Option<f64>,
    min_range_m: Option<f64>,
    max_range_m: Option<f64>,
    peaks_only: bool,
    interpolation: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let det = parse_detector(method, pfa, guard_cells, training_cells, rank_fraction, threshold)?;
    let opts = detect_options(config, range_bin_m, min_range_m, max_range_m, peaks_only, interpolation)?;
    let prof: Vec<f32> = profile.as_array().iter().copied().collect();
    let r = py.detach(|| det.run(&prof, &opts));
    let d = PyDict::new(py);
    let col = |f: fn(&radarmap_core::dsp::Detection) -> f64| -> Vec<f64> { r.detections.iter().map(f).collect() };
    d.set_item("bin", r.detections.iter().map(|x| x.bin as i64).collect::<Vec<_>>().into_pyarray(py))?;
    d.set_item("bin_frac", col(|x| x.bin_frac).into_pyarray(py))?;
    d.set_item("range_m", col(|x| x.range_m).into_pyarray(py))?;
    d.set_item("amplitude", col(|x| x.amplitude).into_pyarray(py))?;
    d.set_item("detection_threshold", col(|x| x.threshold).into_pyarray(py))?;
    d.set_item("threshold", r.threshold.into_pyarray(py))?;
    Ok(d)
}

/// CFAR scale factor α on power for N training cells at a design Pfa.
#[pyfunction]
#[pyo3(signature = (method, n_training, pfa, rank_fraction=0.75))]
fn cfar_alpha(method: &str, n_training: usize, pfa: f64, rank_fraction: f64) -> PyResult<f64> {
    check_pfa(pfa)?;
    if n_training == 0 {
        return Err(input_error("n_training: 0 is invalid (expected at least 1)"));
    }
    match method {
        "ca-cfar" => Ok(ca_cfar_alpha(n_training, pfa)),
        "os-cfar" => Ok(os_cfar_alpha(n_training, os_rank(n_training, rank_fraction), pfa)),
        other => Err(input_error(format!("method: '{other}' is invalid (expected ca-cfar or os-cfar)"))),
    }
}

/// (offset in bins, peak amplitude) of the peak at `bin` from its neighbours.
#[pyfunction]
#[pyo3(signature = (profile, bin, interpolation="gaussian"))]
fn interpolate_peak_bin(profile: PyReadonlyArray1<'_, f32>, bin: usize, interpolation: &str) -> PyResult<(f64, f64)> {
    let method = parse_interpolation(interpolation)?;
    let prof = profile.as_slice()?;
    if bin >= prof.len() {
        return Err(input_error(format!("bin: {bin} is invalid (expected < {} = profile length)", prof.len())));
    }
    Ok(interpolate_peak(prof, bin, method))
}

fn parse_window(window: &str) -> PyResult<Window> {
    match window {
        "none" => Ok(Window::None),
        "hann" => Ok(Window::Hann),
        other => Err(input_error(format!("window: '{other}' is invalid (expected none or hann)"))),
    }
}

fn triangle_processor(
    config: &PySensorConfig,
    padding: u32,
    window: &str,
    combine: &str,
) -> PyResult<TriangleProcessor> {
    let window = parse_window(window)?;
    let combine = match combine {
        "concatenate" => Combine::Concatenate,
        "mean" => Combine::MeanMagnitude,
        other => return Err(input_error(format!("combine: '{other}' is invalid (expected concatenate or mean)"))),
    };
    TriangleProcessor::new(&config.inner, &TriangleOptions { padding, window, combine })
        .map_err(|e| input_error(e.to_string()))
}

fn check_block_len(n: usize, config: &PySensorConfig) -> PyResult<()> {
    if n != config.inner.samples as usize {
        return Err(input_error(format!(
            "block: {n} samples is invalid (expected {} = config.samples)",
            config.inner.samples
        )));
    }
    Ok(())
}

/// (start, stop) sample index pairs of whole ramps.
type RampList = Vec<(usize, usize)>;

/// Sample index ranges [(start, stop), ...] of the whole rising and falling ramps.
#[pyfunction]
fn triangle_ramps(config: &PySensorConfig) -> (RampList, RampList) {
    let s = split_ramps(&config.inner);
    let f = |v: &[std::ops::Range<usize>]| v.iter().map(|r| (r.start, r.end)).collect();
    (f(&s.up), f(&s.down))
}

/// Rising- and falling-ramp profiles of one triangle block: dict with up, down
/// (float32) and up_range_bin_m, down_range_bin_m.
#[pyfunction]
#[pyo3(signature = (config, block, *, padding=16, window="hann", combine="concatenate"))]
fn triangle_profiles<'py>(
    py: Python<'py>,
    config: &PySensorConfig,
    block: PyReadonlyArray1<'py, i16>,
    padding: u32,
    window: &str,
    combine: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let mut proc = triangle_processor(config, padding, window, combine)?;
    let block = block.as_array();
    check_block_len(block.len(), config)?;
    let v: Vec<i16> = block.iter().copied().collect();
    let p = proc.profiles(&v);
    let d = PyDict::new(py);
    d.set_item("up", p.up.into_pyarray(py))?;
    d.set_item("down", p.down.into_pyarray(py))?;
    d.set_item("up_range_bin_m", p.up_range_bin_m)?;
    d.set_item("down_range_bin_m", p.down_range_bin_m)?;
    Ok(d)
}

/// Range and range rate (positive receding) of the strongest target in each
/// triangle block (shape (n, samples)). Dict of float64 arrays of length n:
/// range_m, range_rate_mps, up_range_m, down_range_m (NaN when nothing found).
#[pyfunction]
#[pyo3(signature = (config, blocks, *, padding=16, window="hann", combine="concatenate",
    min_range_m=None, max_range_m=None, interpolation="gaussian"))]
#[allow(clippy::too_many_arguments)]
fn triangle_range_rate<'py>(
    py: Python<'py>,
    config: &PySensorConfig,
    blocks: PyReadonlyArray2<'py, i16>,
    padding: u32,
    window: &str,
    combine: &str,
    min_range_m: Option<f64>,
    max_range_m: Option<f64>,
    interpolation: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let mut proc = triangle_processor(config, padding, window, combine)?;
    check_block_len(blocks.shape()[1], config)?;
    let opts = detect_options(Some(config), None, min_range_m, max_range_m, true, interpolation)?;
    let blocks = blocks.as_array();
    let n = blocks.nrows();
    let mut cols = [vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]];
    let mut row_buf = vec![0i16; blocks.ncols()];
    for (i, row) in blocks.rows().into_iter().enumerate() {
        row_buf.iter_mut().zip(row.iter()).for_each(|(d, s)| *d = *s);
        if let Some(e) = proc.estimate(&row_buf, &opts) {
            cols[0][i] = e.range_m;
            cols[1][i] = e.range_rate_mps;
            cols[2][i] = e.up.range_m;
            cols[3][i] = e.down.range_m;
        }
    }
    let d = PyDict::new(py);
    let [a, b, c, e] = cols;
    d.set_item("range_m", a.into_pyarray(py))?;
    d.set_item("range_rate_mps", b.into_pyarray(py))?;
    d.set_item("up_range_m", c.into_pyarray(py))?;
    d.set_item("down_range_m", e.into_pyarray(py))?;
    Ok(d)
}

pub fn register_detect(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(detect, m)?)?;
    m.add_function(wrap_pyfunction!(cfar_alpha, m)?)?;
    m.add_function(wrap_pyfunction!(interpolate_peak_bin, m)?)?;
    m.add_function(wrap_pyfunction!(triangle_ramps, m)?)?;
    m.add_function(wrap_pyfunction!(triangle_profiles, m)?)?;
    m.add_function(wrap_pyfunction!(triangle_range_rate, m)?)?;
    m.add_function(wrap_pyfunction!(ramp_mean_profiles, m)?)?;
    Ok(())
}

/// Saw blocks (shape (n, samples)) -> the mean of their whole ramps' magnitude
/// spectra, shape (n, bins), and that profile's range bin (m). Removes the
/// ramp-restart comb, so the peak sits at the target (docs/processing.md).
#[pyfunction]
#[pyo3(signature = (config, blocks, *, padding=4, window="hann"))]
fn ramp_mean_profiles<'py>(
    py: Python<'py>,
    config: &PySensorConfig,
    blocks: PyReadonlyArray2<'py, i16>,
    padding: u32,
    window: &str,
) -> PyResult<(Bound<'py, PyArray2<f32>>, f64)> {
    let mut proc = radarmap_core::dsp::RampMeanProcessor::new(&config.inner, padding, parse_window(window)?)
        .map_err(|e| input_error(e.to_string()))?;
    check_block_len(blocks.shape()[1], config)?;
    let blocks = blocks.as_array();
    let mut out = numpy::ndarray::Array2::<f32>::zeros((blocks.shape()[0], proc.n_bins()));
    let mut row_buf = vec![0i16; config.inner.samples as usize];
    for (i, row) in blocks.rows().into_iter().enumerate() {
        row_buf.iter_mut().zip(row.iter()).for_each(|(d, s)| *d = *s);
        let prof = proc.process(&row_buf);
        out.row_mut(i).iter_mut().zip(prof).for_each(|(d, s)| *d = s);
    }
    Ok((out.into_pyarray(py), proc.range_bin_m()))
}
