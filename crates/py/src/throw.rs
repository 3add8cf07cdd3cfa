//! `Scene.throw(seed, ...)`: one closed-loop throw, as `catchbench throw` runs it, with
//! its records (throw.json's), the ground-truth trajectory, camera A's observations and,
//! if asked, its rendered frames, as numpy arrays.

use catchbench_bench::{
    GANTRY_HEADER, OBSERVATION_CAMERA, OBSERVATIONS_HEADER, TRAJECTORY_HEADER, ThrowOptions,
    ThrowOutcome, observation_cells, render_geometry, run_throw_estimators,
};
use catchbench_recorded::params::estimator_of;
use catchbench_recorded::registry::EstimatorRegistry;
use catchbench_render::Renderer;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::StudyError;
use crate::estimator::{PySpec, RAISED};
use crate::scene::PyScene;

/// One throw's results.
#[pyclass(name = "Throw", module = "catchbench", frozen)]
#[derive(Debug)]
pub struct PyThrow {
    /// One record per estimator (throw.json's fields), in the order asked for.
    #[pyo3(get)]
    records: Py<PyList>,
    /// The ground truth at every physics step: trajectory.csv's columns, a dict of
    /// float64 arrays (`t_s`, `x_m`, ..., `vz_m_s`).
    #[pyo3(get)]
    trajectory: Py<PyDict>,
    /// One row per camera frame, as the tracker saw it: observations.csv's columns, a
    /// dict of equal-length arrays (NaN for an empty cell; `camera` a list of str,
    /// `detected` bool).
    #[pyo3(get)]
    observations: Py<PyDict>,
    /// The gantry's trace: gantry.csv's columns, a dict of float64 arrays.
    #[pyo3(get)]
    gantry: Py<PyDict>,
    /// With `frames=True`: camera A's rendered frames, each a (height, width) uint8
    /// array of the whole sensor (the renderer's 8-bit grey values); else empty.
    #[pyo3(get)]
    frames: Py<PyList>,
    /// The frames' exposure mid-times, s.
    #[pyo3(get)]
    frame_times_s: Py<PyAny>,
    /// Where the throw's wall-clock time went, s per stage (`catchbench bench`'s
    /// stages: physics_s, render_a_s, render_b_s, readback_s, tracker_s, estimators_s,
    /// control_s); no record depends on it.
    #[pyo3(get)]
    times: Py<PyAny>,
}

/// `Scene.throw`'s body (see its docs in `scene.rs`).
pub(crate) fn throw_of(
    this: &PyScene,
    py: Python<'_>,
    seed: u64,
    estimators: Option<&Bound<'_, PyAny>>,
    frames: bool,
) -> PyResult<PyThrow> {
    let scene = &this.scene;
    let ests = match estimators {
        None => vec![estimator_of(scene, scene.predictor.estimator)],
        Some(list) => {
            let mut registry = EstimatorRegistry::builtin();
            let mut names = Vec::new();
            if list.is_instance_of::<PyString>() {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "estimators=: a list of names and estimator objects, not one str",
                ));
            }
            for item in list.try_iter()? {
                let item = item?;
                match item.extract::<String>() {
                    Ok(name) => names.push(name),
                    Err(_) => {
                        let spec = std::sync::Arc::new(PySpec::of(&item)?);
                        names.push(spec.name.to_owned());
                        registry.register(spec.name, move |s| spec.estimator(s));
                    }
                }
            }
            registry
                .make(&names, scene)
                .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("estimators=: {e}")))?
        }
    };
    let ctx = crate::gpu()?;
    let opts = ThrowOptions {
        keep_frames: frames,
        render_roi: !frames,
        ..ThrowOptions::default()
    };
    let outcome = py.detach(|| {
        let mut renderer =
            Renderer::new(&ctx, &render_geometry(scene)).map_err(|e| e.to_string())?;
        let outcome = run_throw_estimators(scene, seed, &mut renderer, opts, &ests)
            .map_err(|e| e.to_string());
        Ok::<_, String>((outcome, RAISED.with(|r| r.borrow_mut().take())))
    });
    match outcome {
        Err(e) => Err(StudyError::new_err(e)),
        Ok((_, Some((estimator, error)))) => {
            crate::add_note(
                py,
                &error,
                format!("raised by estimator `{estimator}` in the throw of seed {seed}"),
            );
            Err(error)
        }
        Ok((Err(e), None)) => Err(StudyError::new_err(e)),
        Ok((Ok(o), None)) => PyThrow::of(py, &o),
    }
}

impl PyThrow {
    fn of(py: Python<'_>, o: &ThrowOutcome) -> PyResult<Self> {
        let json = serde_json::to_string(&o.records)
            .map_err(|e| StudyError::new_err(format!("the records: {e}")))?;
        let json_mod = py.import("json")?;
        let records = json_mod
            .call_method1("loads", (json,))?
            .cast_into::<PyList>()?
            .unbind();
        let times = serde_json::to_string(&o.times)
            .map_err(|e| StudyError::new_err(format!("the stage times: {e}")))?;
        let times = json_mod.call_method1("loads", (times,))?.unbind();
        let trajectory = float_columns(
            py,
            TRAJECTORY_HEADER,
            o.trajectory.iter().map(|s| {
                let [x, y, z] = s.position_m;
                let [vx, vy, vz] = s.velocity_m_s;
                vec![s.t_s, x, y, z, vx, vy, vz]
            }),
        )?;
        let gantry = float_columns(
            py,
            GANTRY_HEADER,
            o.gantry.iter().map(|r| {
                let s = &r.state;
                vec![
                    r.t_s, s.y_m, s.z_m, s.vy_m_s, s.vz_m_s, s.ay_m_s2, s.az_m_s2,
                ]
            }),
        )?;
        let observations = observation_columns(py, &o.observations)?;
        let frames = PyList::empty(py);
        let mut frame_times = Vec::new();
        for f in o.frames.iter().filter(|f| f.camera == "a") {
            let (h, w) = (f.roi.height as usize, f.roi.width as usize);
            frames.append(PyArray1::from_vec(py, f.pixels.clone()).reshape([h, w])?)?;
            frame_times.push(f.t_mid_s);
        }
        Ok(Self {
            records,
            trajectory,
            observations,
            gantry,
            frames: frames.unbind(),
            frame_times_s: PyArray1::from_vec(py, frame_times).into_any().unbind(),
            times,
        })
    }
}

/// Rows of floats as a dict of float64 arrays named by the CSV `header`'s columns.
fn float_columns(
    py: Python<'_>,
    header: &str,
    rows: impl Iterator<Item = Vec<f64>>,
) -> PyResult<Py<PyDict>> {
    let names: Vec<&str> = header.split(',').collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for row in rows {
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
    }
    let d = PyDict::new(py);
    for (name, c) in names.into_iter().zip(cols) {
        d.set_item(name, PyArray1::from_vec(py, c))?;
    }
    Ok(d.unbind())
}

/// observations.csv's columns, named by its header: `camera` a list of str, `detected`
/// a bool array, the others float64 arrays with NaN for an empty cell.
fn observation_columns(
    py: Python<'_>,
    rows: &[catchbench_bench::ObservationRow],
) -> PyResult<Py<PyDict>> {
    let floats = float_columns(
        py,
        OBSERVATIONS_HEADER,
        rows.iter().map(|o| {
            observation_cells(o)
                .iter()
                .map(|c| c.unwrap_or(f64::NAN))
                .collect()
        }),
    )?;
    let d = floats.bind(py);
    let names: Vec<&str> = OBSERVATIONS_HEADER.split(',').collect();
    d.set_item(
        names[OBSERVATION_CAMERA],
        rows.iter().map(|o| o.camera).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "detected",
        PyArray1::from_vec(py, rows.iter().map(|o| o.detected).collect()),
    )?;
    Ok(floats)
}
