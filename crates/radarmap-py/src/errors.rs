//! Bad input raises the project's own exception classes (`radarmap.errors`), not a bare ValueError, so Python
//! callers catch one type for every bad file, parameter or request (both subclass ValueError).

use pyo3::PyErr;

pyo3::import_exception!(radarmap.errors, InputError);
pyo3::import_exception!(radarmap.errors, SceneError);

/// A bad parameter or array: the message names the field, the value and what was expected.
pub fn input_error(msg: impl Into<String>) -> PyErr {
    InputError::new_err(msg.into())
}

/// A scene file that does not follow the scene format (SPEC §4).
pub fn scene_error(msg: impl Into<String>) -> PyErr {
    SceneError::new_err(msg.into())
}
