//! `Scene.load(path, set=...)`: a scene file with overrides, loaded and validated as the
//! CLI loads it; a bad one raises `SceneError` carrying where each problem is.

use std::path::PathBuf;

use catchbench_scene::{Location, Override, Scene, SceneError as RustSceneError};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

use crate::SceneError;

/// A scene loaded from its file and overrides.
#[pyclass(name = "Scene", module = "catchbench", frozen)]
#[derive(Debug)]
pub struct PyScene {
    /// The scene file.
    pub(crate) path: PathBuf,
    /// The overrides, as `--set` flags would give them.
    pub(crate) overrides: Vec<Override>,
    /// The loaded scene.
    pub(crate) scene: Scene,
}

#[pymethods]
impl PyScene {
    /// Loads `path` with the overrides `set` (`{"dotted.key": value}`, each applied like
    /// the CLI's `--set dotted.key=value`); raises `SceneError` naming the file, line,
    /// column and field of a bad value.
    #[staticmethod]
    #[pyo3(signature = (path, set = None))]
    fn load(py: Python<'_>, path: PathBuf, set: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let overrides = match set {
            Some(d) => overrides_of(d)?,
            None => Vec::new(),
        };
        let scene = py
            .detach(|| catchbench_scene::load_scene(&path, &overrides))
            .map_err(|e| scene_error(py, &e))?;
        Ok(Self {
            path,
            overrides,
            scene,
        })
    }

    /// The scene file.
    #[getter]
    fn path(&self) -> String {
        self.path.display().to_string()
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scene.name
    }

    /// The resolved scene as TOML text (every value, overrides applied).
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        self.scene.to_toml().map_err(|e| scene_error(py, &e))
    }

    /// Throws once with `seed` and evaluates `estimators` (built-in names and Python
    /// estimators; default: the scene's `predictor.estimator`) on the same detections,
    /// the first one's gantry moving; with `frames=True` camera A's frames are rendered
    /// whole and kept. A Python estimator's exception is raised, with a note naming the
    /// throw.
    #[pyo3(signature = (seed, estimators = None, frames = false))]
    fn throw(
        &self,
        py: Python<'_>,
        seed: u64,
        estimators: Option<&Bound<'_, PyAny>>,
        frames: bool,
    ) -> PyResult<crate::throw::PyThrow> {
        crate::throw::throw_of(self, py, seed, estimators, frames)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {} override(s))",
            self.path.display().to_string(),
            self.overrides.len()
        )
    }
}

/// `{"k": v}` as overrides `k=v`: a string as written after `--set k=` (a TOML literal,
/// or a bare word taken as a string), a bool, an int or a float as its literal.
pub(crate) fn overrides_of(d: &Bound<'_, PyDict>) -> PyResult<Vec<Override>> {
    let mut out = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("set=: every key is a dotted scene path (a str)"))?;
        let text = literal(&v).map_err(|e| PyTypeError::new_err(format!("set={key}: {e}")))?;
        out.push(
            catchbench_scene::parse_override(&format!("{key}={text}"))
                .map_err(|e| scene_error(d.py(), &e))?,
        );
    }
    Ok(out)
}

/// A Python value as the text the CLI's `--set` and `--sweep` take.
pub(crate) fn literal(v: &Bound<'_, PyAny>) -> Result<String, String> {
    if v.is_instance_of::<PyBool>() {
        Ok(if v.is_truthy().unwrap_or(false) {
            "true"
        } else {
            "false"
        }
        .to_owned())
    } else if v.is_instance_of::<PyString>()
        || v.is_instance_of::<PyInt>()
        || v.is_instance_of::<PyFloat>()
    {
        // A str as written; an int or a float as Python prints it (repr: round trip).
        v.str()
            .and_then(|s| s.extract::<String>())
            .map_err(|e| e.to_string())
    } else {
        Err(format!(
            "a value is a str, bool, int or float, not {}",
            v.get_type()
                .name()
                .map_or_else(|_| "?".to_owned(), |n| n.to_string())
        ))
    }
}

/// A scene error as `SceneError`, with the CLI's message and, as attributes, where its
/// first problem is (`path`, `line`, `column`, `field`) and every problem (`issues`, a
/// list of dicts with the same keys and `message`).
pub(crate) fn scene_error(py: Python<'_>, e: &RustSceneError) -> PyErr {
    let err = SceneError::new_err(e.to_string());
    if let Err(set) = set_location(py, &err, e) {
        return set;
    }
    err
}

fn set_location(py: Python<'_>, err: &PyErr, e: &RustSceneError) -> PyResult<()> {
    let value = err.value(py);
    let issues: Vec<Bound<'_, PyDict>> = match e {
        RustSceneError::Invalid { path, issues } => issues
            .iter()
            .map(|i| {
                let d = PyDict::new(py);
                let (file, line, column) = match &i.location {
                    Location::File { line, column, .. } => {
                        (Some(shown(path)), Some(*line), Some(*column))
                    }
                    Location::Base {
                        path, line, column, ..
                    } => (Some(shown(path)), Some(*line), Some(*column)),
                    Location::Flag { .. } => (None, None, None),
                    Location::Whole => (Some(shown(path)), None, None),
                };
                d.set_item("path", file)?;
                d.set_item("line", line)?;
                d.set_item("column", column)?;
                d.set_item("field", i.field.clone())?;
                d.set_item("message", i.message.clone())?;
                d.set_item(
                    "flag",
                    match &i.location {
                        Location::Flag { raw } => Some(raw.clone()),
                        _ => None,
                    },
                )?;
                Ok(d)
            })
            .collect::<PyResult<_>>()?,
        RustSceneError::Io { path, .. } => {
            let d = PyDict::new(py);
            d.set_item("path", shown(path))?;
            for k in ["line", "column", "field", "flag"] {
                d.set_item(k, py.None())?;
            }
            d.set_item("message", e.to_string())?;
            vec![d]
        }
        _ => Vec::new(),
    };
    for k in ["path", "line", "column", "field"] {
        let first = match issues.first() {
            Some(d) => d.get_item(k)?.map_or_else(|| py.None(), |v| v.unbind()),
            None => py.None(),
        };
        value.setattr(k, first)?;
    }
    value.setattr("issues", issues)?;
    Ok(())
}

/// A path as the messages show it.
fn shown(p: &std::path::Path) -> String {
    p.display().to_string()
}
