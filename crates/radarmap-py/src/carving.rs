//! Python bindings of the `arc-carving` front end (targets from raw IF or from
//! profiles) and of its evidence grid. Detections travel as flat arrays with
//! per-measurement offsets (CSR): measurement i owns entries offsets[i]..offsets[i+1].

use std::collections::BTreeMap;

use crate::errors::input_error;
use numpy::ndarray::{Array1, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use radarmap_core::dsp::{detect_targets, NoiseModel, ProfileGeometry, Target, TargetDetector, TargetParams};
use radarmap_grid::carving::{CarvingStats, CARVING_KEYS};
use radarmap_grid::{CarvingMapper, CarvingParams, Echo, Look, ORIENTATION_BINS};

use crate::config::PySensorConfig;
use crate::grid::{contiguous, pairs_to_dict, to_value, value_error};

/// Targets of many measurements as a dict of flat arrays + offsets.
fn targets_dict<'py>(py: Python<'py>, per_meas: Vec<Vec<Target>>) -> PyResult<Bound<'py, PyDict>> {
    let mut offsets = Vec::with_capacity(per_meas.len() + 1);
    offsets.push(0i64);
    let (mut r, mut s, mut a, mut q) = (vec![], vec![], vec![], vec![]);
    for ts in &per_meas {
        for t in ts {
            r.push(t.range_m);
            s.push(t.sigma_m);
            a.push(t.amplitude);
            q.push(t.snr);
        }
        offsets.push(r.len() as i64);
    }
    let d = PyDict::new(py);
    d.set_item("offsets", Array1::from(offsets).into_pyarray(py))?;
    d.set_item("range_m", Array1::from(r).into_pyarray(py))?;
    d.set_item("sigma_m", Array1::from(s).into_pyarray(py))?;
    d.set_item("amplitude", Array1::from(a).into_pyarray(py))?;
    d.set_item("snr", Array1::from(q).into_pyarray(py))?;
    Ok(d)
}

fn target_params(pfa: f64, padding: u32, guard_bins: usize, training_bins: usize, rank_fraction: f64) -> TargetParams {
    TargetParams { pfa, padding, guard_bins, training_bins, rank_fraction }
}

/// Raw saw blocks (n, samples) int16 → targets (comb-free per-ramp spectra,
/// OS-CFAR at `pfa`, sub-bin range, σ from SNR and bandwidth). Also returns
/// the searched range window and the range resolution.
#[pyfunction]
#[pyo3(signature = (config, blocks, *, pfa=1e-4, padding=4, guard_bins=2, training_bins=8, rank_fraction=0.75))]
#[allow(clippy::too_many_arguments)]
fn detect_targets_raw<'py>(
    py: Python<'py>,
    config: &PySensorConfig,
    blocks: PyReadonlyArray2<'py, i16>,
    pfa: f64,
    padding: u32,
    guard_bins: usize,
    training_bins: usize,
    rank_fraction: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let p = target_params(pfa, padding, guard_bins, training_bins, rank_fraction);
    let mut det = TargetDetector::new(&config.inner, p).map_err(|e| input_error(e.to_string()))?;
    let samples = config.inner.samples as usize;
    if blocks.shape()[1] != samples {
        return Err(input_error(format!(
            "blocks: {} samples per row is invalid (expected {samples}, the configuration's samples)",
            blocks.shape()[1]
        )));
    }
    let flat = blocks.as_slice().map_err(|_| contiguous("blocks"))?;
    let per_meas: Vec<Vec<Target>> = py.detach(|| flat.chunks_exact(samples).map(|b| det.detect(b)).collect());
    let g = *det.geometry();
    let d = targets_dict(py, per_meas)?;
    d.set_item("min_range_m", g.min_range_m)?;
    d.set_item("max_range_m", g.max_range_m)?;
    d.set_item("resolution_m", g.resolution_m)?;
    Ok(d)
}

/// Ready profiles (n, bins) float32 → targets, with the profile's geometry
/// (bin spacing, padding, resolution, looks) and its noise model
/// ("amplitude": linear magnitude; "log-power": value · db_per_unit dB).
#[pyfunction]
#[pyo3(signature = (profiles, *, range_bin_m, resolution_m, min_range_m, max_range_m, padding=1, looks=1.0,
                    noise="amplitude", db_per_unit=1.0, pfa=1e-4, guard_bins=2, training_bins=8, rank_fraction=0.75))]
#[allow(clippy::too_many_arguments)]
fn detect_targets_profiles<'py>(
    py: Python<'py>,
    profiles: PyReadonlyArray2<'py, f32>,
    range_bin_m: f64,
    resolution_m: f64,
    min_range_m: f64,
    max_range_m: f64,
    padding: usize,
    looks: f64,
    noise: &str,
    db_per_unit: f64,
    pfa: f64,
    guard_bins: usize,
    training_bins: usize,
    rank_fraction: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let noise = match noise {
        "amplitude" => NoiseModel::Amplitude,
        "log-power" => NoiseModel::LogPower { db_per_unit },
        other => {
            return Err(input_error(format!("noise: '{other}' is invalid (expected one of amplitude, log-power)")))
        }
    };
    if !(range_bin_m > 0.0 && resolution_m > 0.0 && pfa > 0.0 && pfa < 0.5 && padding >= 1) {
        return Err(input_error(format!(
            "profile geometry: range_bin_m {range_bin_m}, resolution_m {resolution_m}, pfa {pfa}, padding {padding} \
             is invalid (expected positive bins and resolution, 0 < pfa < 0.5, padding ≥ 1)"
        )));
    }
    let g = ProfileGeometry {
        range_bin_m,
        padding,
        resolution_m,
        looks,
        enbw_bins: 1.0,
        min_range_m,
        max_range_m,
        reliable_min_range_m: min_range_m,
    };
    let p = target_params(pfa, padding as u32, guard_bins, training_bins, rank_fraction);
    let bins = profiles.shape()[1];
    let flat = profiles.as_slice().map_err(|_| contiguous("profiles"))?;
    let per_meas: Vec<Vec<Target>> =
        py.detach(|| flat.chunks_exact(bins.max(1)).map(|row| detect_targets(row, &g, &p, noise)).collect());
    targets_dict(py, per_meas)
}

/// The evidence grid of `arc-carving`.
#[pyclass(name = "CarvingMapper", module = "radarmap._core")]
pub struct PyCarvingMapper {
    inner: CarvingMapper,
    skipped: BTreeMap<&'static str, u64>,
}

#[pymethods]
impl PyCarvingMapper {
    #[new]
    #[pyo3(signature = (resolution_m=0.05, params=None))]
    fn new(resolution_m: f64, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut p = CarvingParams::default();
        if let Some(d) = params {
            for (k, v) in d.iter() {
                let name: String = k.extract()?;
                p.set(&name, &to_value(&v)?).map_err(value_error)?;
            }
        }
        let inner = CarvingMapper::new(resolution_m, p).map_err(value_error)?;
        Ok(PyCarvingMapper { inner, skipped: BTreeMap::new() })
    }

    #[staticmethod]
    fn default_params<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        pairs_to_dict(py, CarvingParams::default().pairs())
    }

    #[staticmethod]
    fn param_names() -> Vec<&'static str> {
        CARVING_KEYS.to_vec()
    }

    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        pairs_to_dict(py, self.inner.params.pairs())
    }

    /// n looks: sensor_xy_m (n, 2), bearing_rad, beamwidth_rad, min_range_m,
    /// max_range_m (n,), offsets (n + 1,) into range_m / sigma_m / weight (nearest first
    /// within a look); `view_weight` (n,): each look's evidence in views (None: 1).
    /// Returns (integrated, skipped, cells_updated).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (sensor_xy_m, bearing_rad, beamwidth_rad, min_range_m, max_range_m, offsets, range_m, sigma_m, weight, view_weight=None))]
    fn integrate_batch(
        &mut self,
        py: Python<'_>,
        sensor_xy_m: PyReadonlyArray2<'_, f64>,
        bearing_rad: PyReadonlyArray1<'_, f64>,
        beamwidth_rad: PyReadonlyArray1<'_, f64>,
        min_range_m: PyReadonlyArray1<'_, f64>,
        max_range_m: PyReadonlyArray1<'_, f64>,
        offsets: PyReadonlyArray1<'_, i64>,
        range_m: PyReadonlyArray1<'_, f64>,
        sigma_m: PyReadonlyArray1<'_, f64>,
        weight: PyReadonlyArray1<'_, f64>,
        view_weight: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<(u64, u64, u64)> {
        let n = bearing_rad.len();
        let xy = sensor_xy_m.as_slice().map_err(|_| contiguous("sensor_xy_m"))?;
        let slices = [
            ("bearing_rad", bearing_rad.as_slice()),
            ("beamwidth_rad", beamwidth_rad.as_slice()),
            ("min_range_m", min_range_m.as_slice()),
            ("max_range_m", max_range_m.as_slice()),
        ];
        let mut cols: Vec<&[f64]> = Vec::with_capacity(4);
        for (name, s) in slices {
            let s = s.map_err(|_| contiguous(name))?;
            if s.len() != n {
                return Err(input_error(format!("{name}: length {} is invalid (expected {n})", s.len())));
            }
            cols.push(s);
        }
        let off = offsets.as_slice().map_err(|_| contiguous("offsets"))?;
        let (r, s) = (
            range_m.as_slice().map_err(|_| contiguous("range_m"))?,
            sigma_m.as_slice().map_err(|_| contiguous("sigma_m"))?,
        );
        let w = weight.as_slice().map_err(|_| contiguous("weight"))?;
        if xy.len() != 2 * n || off.len() != n + 1 || r.len() != s.len() || w.len() != r.len() {
            return Err(input_error(format!(
                "batch: sensor_xy_m {} values, offsets {}, range_m {}, sigma_m {}, weight {} is invalid (expected {}, {}, \
                 equal lengths)",
                xy.len(), off.len(), r.len(), s.len(), w.len(), 2 * n, n + 1
            )));
        }
        if off[0] != 0 || off.windows(2).any(|w| w[1] < w[0]) || off[n] as usize != r.len() {
            return Err(input_error("offsets: not a non-decreasing 0 … len(range_m) sequence (expected CSR offsets)"));
        }
        let views = match &view_weight {
            Some(v) => {
                let v = v.as_slice().map_err(|_| contiguous("view_weight"))?;
                if v.len() != n {
                    return Err(input_error(format!("view_weight: length {} is invalid (expected {n})", v.len())));
                }
                v.to_vec()
            }
            None => vec![1.0; n],
        };
        let echoes: Vec<Echo> = (0..r.len()).map(|i| Echo { range_m: r[i], sigma_m: s[i], weight: w[i] }).collect();
        let (inner, skipped) = (&mut self.inner, &mut self.skipped);
        Ok(py.detach(|| {
            let (mut ok, mut bad, mut cells) = (0u64, 0u64, 0u64);
            for i in 0..n {
                let look = Look {
                    sensor_xy_m: (xy[2 * i], xy[2 * i + 1]),
                    bearing_rad: cols[0][i],
                    beamwidth_rad: cols[1][i],
                    min_range_m: cols[2][i],
                    max_range_m: cols[3][i],
                    echoes: &echoes[off[i] as usize..off[i + 1] as usize],
                    view_weight: views[i],
                };
                match inner.integrate(&look) {
                    Ok(c) => {
                        ok += 1;
                        cells += c;
                    }
                    Err(why) => {
                        bad += 1;
                        *skipped.entry(why).or_insert(0) += 1;
                    }
                }
            }
            (ok, bad, cells)
        }))
    }

    /// Evidence arrays hit and free, shape (rows, cols, ORIENTATION_BINS),
    /// row 0 at the bottom, and the lower-left cell's (col, row).
    fn export<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.inner.export();
        let shape = (e.rows, e.cols, ORIENTATION_BINS);
        let d = PyDict::new(py);
        let arr = |v: Vec<f32>| Array3::from_shape_vec(shape, v).map_err(|x| input_error(x.to_string()));
        d.set_item("hit", arr(e.hit)?.into_pyarray(py))?;
        d.set_item("free", arr(e.free)?.into_pyarray(py))?;
        d.set_item("col_min", e.col_min)?;
        d.set_item("row_min", e.row_min)?;
        Ok(d)
    }

    /// Test the second pass's later echoes against these reflector cells
    /// (col, row, orientation bin of the strongest evidence), world-anchored
    /// at this mapper's resolution, instead of the first pass's own; None:
    /// its own again. (A known floor plan's walls, or another run's.)
    #[pyo3(signature = (cells=None))]
    fn set_reflector_cells(&mut self, cells: Option<Vec<(i32, i32, u8)>>) {
        self.inner.set_solid_cells(cells.as_deref());
    }

    /// A new mapper with this one's kept looks and nothing painted (`passes` ≥ 2):
    /// its `refine` gives the two-pass map of the looks so far while this one
    /// goes on. Counts of skipped looks are carried.
    fn fork(&self, py: Python<'_>) -> PyCarvingMapper {
        let inner = &self.inner;
        let forked = py.detach(|| inner.fork());
        PyCarvingMapper { inner: forked, skipped: self.skipped.clone() }
    }

    /// Second pass (`passes` 2): replay every look against the finished map.
    fn refine(&mut self, py: Python<'_>) {
        let inner = &mut self.inner;
        py.detach(|| inner.refine());
    }

    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let CarvingStats { integrated, no_information, cells_updated, .. } = self.inner.stats;
        let d = PyDict::new(py);
        d.set_item("integrated", integrated)?;
        d.set_item("no_information", no_information)?;
        d.set_item("cells_updated", cells_updated)?;
        let sk = PyDict::new(py);
        for (k, v) in &self.skipped {
            sk.set_item(*k, *v)?;
        }
        d.set_item("skipped", sk)?;
        Ok(d)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(detect_targets_raw, m)?)?;
    m.add_function(wrap_pyfunction!(detect_targets_profiles, m)?)?;
    m.add_class::<PyCarvingMapper>()?;
    Ok(())
}
