//! catchbench in Python: the `catchbench._native` extension module.
//!
//! - [`scene`]: `Scene.load(path, set=...)`, a bad scene raised as `SceneError` with the
//!   file, line, column and field of each problem.
//! - [`estimator`]: what an estimator sees (`Measurements`, the calibrated `Camera`,
//!   the set-up's `Geometry`) and gives (`Prediction`); a Python object with a
//!   `predict(m)` method as a Rust [`catchbench_predict::Estimator`] in the closed loop;
//!   the built-in estimators callable from Python (`Builtin`).
//! - [`study`]: `study(...)`, a Monte Carlo study as a `pyarrow.Table` of throws.csv's
//!   columns.
//! - [`throw`]: `Scene.throw(seed, ...)`, one closed-loop throw with its records,
//!   trajectory, observations and, if asked, camera A's frames.
//!
//! The GIL is released while Rust works and taken for each call into Python only.

mod estimator;
mod scene;
mod study;
mod throw;

use std::sync::OnceLock;

use catchbench_render::{BackendChoice, GpuContext};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

pyo3::create_exception!(
    _native,
    SceneError,
    pyo3::exceptions::PyValueError,
    "A scene that does not load: `path`, `line`, `column` and `field` of its first problem, `issues` all of them."
);
pyo3::create_exception!(
    _native,
    StudyError,
    pyo3::exceptions::PyRuntimeError,
    "A study or a throw that could not run (not a Python estimator's exception: that is raised as itself)."
);

/// The one GPU context of the process, made on first use (`CATCHBENCH_WGPU_BACKEND`
/// picks the backend, as for the CLI).
fn gpu() -> PyResult<GpuContext> {
    static CTX: OnceLock<Result<GpuContext, String>> = OnceLock::new();
    CTX.get_or_init(|| {
        let choice = BackendChoice::from_env().map_err(|e| e.to_string())?;
        GpuContext::new_blocking(choice).map_err(|e| e.to_string())
    })
    .clone()
    .map_err(PyRuntimeError::new_err)
}

/// Tells the calibration cache which file this build is: the cache tells builds apart
/// by the executable's hash, which in Python is the interpreter's; the module's own file
/// is what a rebuild changes.
fn identify_build(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let file: String = m.getattr("__file__")?.extract()?;
    catchbench_bench::calib_cache::identify_build_by(file.into());
    Ok(())
}

/// Adds `note` to the exception `err` (`BaseException.add_note`, Python >= 3.11; on 3.10
/// the note is left out, and the exception is raised as it is).
fn add_note(py: Python<'_>, err: &PyErr, note: String) {
    let _ = err.value(py).call_method1("add_note", (note,));
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    identify_build(m)?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("StudyError", m.py().get_type::<StudyError>())?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<estimator::PyCamera>()?;
    m.add_class::<estimator::PyGeometry>()?;
    m.add_class::<estimator::PyMeasurements>()?;
    m.add_class::<estimator::PyPrediction>()?;
    m.add_class::<estimator::PyBuiltin>()?;
    m.add_class::<throw::PyThrow>()?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    m.add(
        "COLUMNS",
        catchbench_study::COLUMNS
            .iter()
            .map(|c| c.name)
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}
