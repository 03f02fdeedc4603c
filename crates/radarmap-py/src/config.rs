//! SensorConfig exposed to Python as a validated, immutable object.

use crate::errors::input_error;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use radarmap_core::{Pattern, SensorConfig, Window};

/// The Lambda's configuration (thesis Table 4.1 defaults) and its derived physics.
#[pyclass(name = "SensorConfig", module = "radarmap._core", frozen)]
#[derive(Clone)]
pub struct PySensorConfig {
    pub inner: SensorConfig,
}

fn parse_pattern(s: &str) -> PyResult<Pattern> {
    match s {
        "saw" => Ok(Pattern::Saw),
        "triangle" => Ok(Pattern::Triangle),
        other => Err(input_error(format!("pattern: '{other}' is invalid (expected one of saw, triangle)"))),
    }
}

fn parse_window(s: &str) -> PyResult<Window> {
    match s {
        "none" => Ok(Window::None),
        "hann" => Ok(Window::Hann),
        other => Err(input_error(format!("window: '{other}' is invalid (expected one of none, hann)"))),
    }
}

#[pymethods]
impl PySensorConfig {
    #[new]
    #[pyo3(signature = (*, pattern="saw", fstart=1920, slope=128, nincr=512, bw_mhz=250.0, divisor=8, samples=288, padding=1, window="none"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        pattern: &str,
        fstart: i64,
        slope: i64,
        nincr: i64,
        bw_mhz: f64,
        divisor: i64,
        samples: i64,
        padding: i64,
        window: &str,
    ) -> PyResult<Self> {
        // Negative or huge integers are reported like any other out-of-range value.
        let reg = |name: &str, v: i64| -> PyResult<u32> {
            u32::try_from(v)
                .map_err(|_| input_error(format!("{name}: {v} is invalid (expected a non-negative integer)")))
        };
        let inner = SensorConfig {
            pattern: parse_pattern(pattern)?,
            fstart: reg("fstart", fstart)?,
            slope: reg("slope", slope)?,
            nincr: reg("nincr", nincr)?,
            bw_mhz,
            divisor: reg("divisor", divisor)?,
            samples: reg("samples", samples)?,
            padding: reg("padding", padding)?,
            window: parse_window(window)?,
        };
        inner.validate().map_err(|e| input_error(e.to_string()))?;
        Ok(PySensorConfig { inner })
    }

    #[getter]
    fn pattern(&self) -> &'static str {
        match self.inner.pattern {
            Pattern::Saw => "saw",
            Pattern::Triangle => "triangle",
        }
    }
    #[getter]
    fn window(&self) -> &'static str {
        match self.inner.window {
            Window::None => "none",
            Window::Hann => "hann",
        }
    }
    #[getter]
    fn fstart(&self) -> u32 {
        self.inner.fstart
    }
    #[getter]
    fn slope(&self) -> u32 {
        self.inner.slope
    }
    #[getter]
    fn nincr(&self) -> u32 {
        self.inner.nincr
    }
    #[getter]
    fn bw_mhz(&self) -> f64 {
        self.inner.bw_mhz
    }
    #[getter]
    fn divisor(&self) -> u32 {
        self.inner.divisor
    }
    #[getter]
    fn samples(&self) -> u32 {
        self.inner.samples
    }
    #[getter]
    fn padding(&self) -> u32 {
        self.inner.padding
    }
    #[getter]
    fn sweep_duration_s(&self) -> f64 {
        self.inner.sweep_duration_s()
    }
    #[getter]
    fn start_frequency_hz(&self) -> f64 {
        self.inner.start_frequency_hz()
    }
    #[getter]
    fn center_frequency_hz(&self) -> f64 {
        self.inner.center_frequency_hz()
    }
    #[getter]
    fn wavelength_m(&self) -> f64 {
        self.inner.wavelength_m()
    }
    #[getter]
    fn step_register(&self) -> u32 {
        self.inner.step_register()
    }
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.inner.sample_rate_hz()
    }
    #[getter]
    fn range_per_beat_hz_m(&self) -> f64 {
        self.inner.range_per_beat_hz_m()
    }
    #[getter]
    fn fft_len(&self) -> usize {
        self.inner.fft_len()
    }
    #[getter]
    fn n_bins(&self) -> usize {
        self.inner.n_bins()
    }
    #[getter]
    fn range_bin_m(&self) -> f64 {
        self.inner.range_bin_m()
    }
    #[getter]
    fn min_range_m(&self) -> f64 {
        self.inner.min_range_m()
    }
    #[getter]
    fn max_range_m(&self) -> f64 {
        self.inner.max_range_m()
    }
    #[getter]
    fn max_unambiguous_range_m(&self) -> f64 {
        self.inner.max_unambiguous_range_m()
    }
    #[getter]
    fn doppler_range_shift_m_per_mps(&self) -> f64 {
        self.inner.doppler_range_shift_m_per_mps()
    }
    #[getter]
    fn measurement_duration_s(&self) -> f64 {
        self.inner.measurement_duration_s()
    }
    #[getter]
    fn max_measurement_rate_hz(&self) -> f64 {
        self.inner.max_measurement_rate_hz()
    }
    #[getter]
    fn ramps_per_measurement(&self) -> f64 {
        self.inner.ramps_per_measurement()
    }

    /// Range of every profile bin (m), float64 array of length n_bins.
    fn range_axis_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.range_axis_m().into_pyarray(py)
    }

    /// The user-settable parameters as a plain dict (scene-file field names).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        d.set_item("pattern", self.pattern())?;
        d.set_item("fstart", self.inner.fstart)?;
        d.set_item("slope", self.inner.slope)?;
        d.set_item("nincr", self.inner.nincr)?;
        d.set_item("bw_mhz", self.inner.bw_mhz)?;
        d.set_item("divisor", self.inner.divisor)?;
        d.set_item("samples", self.inner.samples)?;
        d.set_item("padding", self.inner.padding)?;
        d.set_item("window", self.window())?;
        Ok(d)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    /// Pickling (process pools, caches): rebuilt from its settable parameters.
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, pyo3::types::PyTuple>, Bound<'py, pyo3::types::PyDict>)> {
        Ok((pyo3::types::PyTuple::empty(py), self.to_dict(py)?))
    }

    fn __repr__(&self) -> String {
        format!(
            "SensorConfig(pattern='{}', fstart={}, slope={}, nincr={}, bw_mhz={}, divisor={}, samples={}, padding={}, window='{}')",
            self.pattern(), self.inner.fstart, self.inner.slope, self.inner.nincr, self.inner.bw_mhz,
            self.inner.divisor, self.inner.samples, self.inner.padding, self.window()
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySensorConfig>()?;
    Ok(())
}
