//! What an estimator sees and gives, in Python, and a Python estimator in the loop.
//!
//! A Python estimator is any object with a `name` (str) and a `predict(m)` method that
//! takes a [`PyMeasurements`] and returns a [`PyPrediction`] or `None` (no prediction
//! yet); an optional `moves_on_nominal_first` (bool) says, as the Rust trait's method
//! does, whether the re-planning gantry may move on the barrier speed before its first
//! prediction. It is called like a Rust [`Estimator`]'s `predict`: with all the throw's
//! detections so far, once at the deadline under the paper's policy, at every detection
//! under re-planning. Each call takes the GIL for itself only.
//!
//! A Python exception in `predict` is kept (per worker thread, in [`RAISED`]) and the
//! estimator gives no more predictions on that thread until the study's runner has
//! taken it (`crate::study`), which stops the study and raises it, naming the throw.

use std::cell::RefCell;
use std::collections::HashSet;
use std::sync::{Mutex, OnceLock};

use catchbench_camera::Camera;
use catchbench_predict::{
    Estimator, Geometry, Measurements, PixelObservation, PredictError, Prediction,
};
use catchbench_scene::{EstimatorKind, Scene};
use nalgebra::Point3;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

thread_local! {
    /// The first exception a Python estimator raised on this thread and the estimator's
    /// name, until the runner takes it.
    pub(crate) static RAISED: RefCell<Option<(String, PyErr)>> = const { RefCell::new(None) };
}

/// The calibrated camera A, as the estimators get it (pixel centres at integer
/// coordinates, x right, y down, z forward: ARCHITECTURE.md's camera conventions).
#[pyclass(name = "Camera", module = "catchbench", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyCamera(pub(crate) Camera);

#[pymethods]
impl PyCamera {
    /// The pixel `(u, v)` of the world point `p` (m), with lens distortion; raises
    /// `ValueError` for a point behind the camera.
    fn project(&self, p: [f64; 3]) -> PyResult<(f64, f64)> {
        let [u, v] = self
            .0
            .project(&Point3::from(p))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((u, v))
    }

    /// The ray through pixel `(u, v)`: its origin (the focal point) and unit direction,
    /// in world coordinates.
    fn pixel_to_ray(&self, u: f64, v: f64) -> ([f64; 3], [f64; 3]) {
        let r = self.0.pixel_to_ray(u, v);
        (r.origin.coords.into(), r.dir.into_inner().into())
    }

    /// The world point `p` (m) in the camera frame.
    fn world_to_camera(&self, p: [f64; 3]) -> [f64; 3] {
        self.0.world_to_camera(&Point3::from(p)).into()
    }

    /// The focal point in world coordinates, m.
    #[getter]
    fn center_m(&self) -> [f64; 3] {
        self.0.pose.center().coords.into()
    }

    /// The focal length in pixels.
    #[getter]
    fn focal_px(&self) -> f64 {
        self.0.intrinsics.focal_px()
    }

    /// The principal point `(u, v)`, pixels.
    #[getter]
    fn principal_point_px(&self) -> [f64; 2] {
        self.0.intrinsics.principal_point()
    }

    /// The image size `(width, height)`, pixels.
    #[getter]
    fn size_px(&self) -> (u32, u32) {
        (self.0.intrinsics.width_px, self.0.intrinsics.height_px)
    }

    fn __repr__(&self) -> String {
        format!("Camera({:?})", self.0)
    }
}

/// What every estimator knows of the set-up: the flight model (eq. 3, 4, 13), the
/// launch point, the gripper plane and the light barriers (crates/predict's `Geometry`).
#[pyclass(name = "Geometry", module = "catchbench", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyGeometry(pub(crate) Geometry);

#[pymethods]
impl PyGeometry {
    /// The object's mass, kg.
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.0.model.mass_kg
    }
    /// The drag coefficient c_w (eq. 4).
    #[getter]
    fn drag_coefficient(&self) -> f64 {
        self.0.model.drag_coefficient
    }
    /// The air density, kg/m^3.
    #[getter]
    fn air_density_kg_m3(&self) -> f64 {
        self.0.model.air_density_kg_m3
    }
    /// The frontal area, m^2.
    #[getter]
    fn frontal_area_m2(&self) -> f64 {
        self.0.model.frontal_area_m2
    }
    /// Gravity, m/s^2.
    #[getter]
    fn gravity_m_s2(&self) -> f64 {
        self.0.model.gravity_m_s2
    }
    /// The drag per mass k/m = rho c_w A / (2 m), 1/m.
    #[getter]
    fn k_over_m(&self) -> f64 {
        self.0.model.k_over_m()
    }
    /// The launch point, world coordinates, m.
    #[getter]
    fn launch_point_m(&self) -> [f64; 3] {
        self.0.launch_point_m
    }
    /// X of the gripper plane, m.
    #[getter]
    fn gripper_plane_x_m(&self) -> f64 {
        self.0.gripper_plane_x_m
    }
    /// The object's radius, m.
    #[getter]
    fn object_radius_m(&self) -> f64 {
        self.0.object_radius_m
    }
    /// X of the ball's centre at the two barrier breaks, m.
    #[getter]
    fn barrier_x_m(&self) -> (f64, f64) {
        self.0.barrier_x()
    }
    /// The SD of the barrier speed, m/s.
    #[getter]
    fn v0_sigma_m_s(&self) -> f64 {
        self.0.v0_sigma_m_s
    }
    /// The launch v_x for the barrier speed `v0` (m/s): the mean between the beams
    /// carried back to the launch under the model's drag where the scene says the
    /// barrier speed is that mean, else `v0`.
    fn launch_vx(&self, v0_m_s: f64) -> f64 {
        self.0.launch_vx(v0_m_s)
    }

    fn __repr__(&self) -> String {
        format!("Geometry({:?})", self.0)
    }
}

/// What an estimator is given for one throw so far: the launch, the barriers' readings
/// and speed, camera A's detections, the calibrated camera and the set-up's geometry.
#[pyclass(name = "Measurements", module = "catchbench", frozen)]
#[derive(Debug)]
pub struct PyMeasurements {
    /// The known launch time, s.
    #[pyo3(get)]
    t_launch_s: f64,
    /// The barrier speed (eq. 2), m/s; `None` when a barrier did not fire.
    #[pyo3(get)]
    v0_m_s: Option<f64>,
    /// The two barriers' readings, s, when both fired.
    #[pyo3(get)]
    barrier_times_s: Option<(f64, f64)>,
    /// The calibrated camera A.
    #[pyo3(get)]
    camera: Py<PyCamera>,
    /// The set-up's geometry.
    #[pyo3(get)]
    geometry: Py<PyGeometry>,
    detections: Vec<PixelObservation>,
}

impl PyMeasurements {
    fn new(
        py: Python<'_>,
        m: &Measurements<'_>,
        camera: &Py<PyCamera>,
        geometry: &Py<PyGeometry>,
    ) -> Self {
        Self {
            t_launch_s: m.t_launch_s,
            v0_m_s: m.v0_m_s,
            barrier_times_s: m.barrier_times_s.map(|[a, b]| (a, b)),
            camera: camera.clone_ref(py),
            geometry: geometry.clone_ref(py),
            detections: m.detections.to_vec(),
        }
    }

    /// These measurements as the Rust estimators take them.
    fn as_rust(&self) -> Measurements<'_> {
        Measurements {
            t_launch_s: self.t_launch_s,
            v0_m_s: self.v0_m_s,
            detections: &self.detections,
            barrier_times_s: self.barrier_times_s.map(|(a, b)| [a, b]),
        }
    }
}

#[pymethods]
impl PyMeasurements {
    /// The detections, an (N, 3) float64 array of rows (t_s, u_px, v_px) in time order.
    #[getter]
    fn detections<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = self
            .detections
            .iter()
            .flat_map(|d| [d.t_s, d.u_px, d.v_px])
            .collect();
        Ok(PyArray1::from_vec(py, flat)
            .reshape([self.detections.len(), 3])?
            .into_any())
    }

    /// The launch time anchored on the first barrier's reading (as `lsq` and `ekf`
    /// anchor it when the scene says so), else the known one, s.
    fn anchored_launch_s(&self) -> f64 {
        let m = self.as_rust();
        match m.v0_m_s {
            Some(v0) if v0.is_finite() && v0 > 0.0 => {
                self.geometry.get().0.anchored(&m, v0).t_launch_s
            }
            _ => m.t_launch_s,
        }
    }

    fn __len__(&self) -> usize {
        self.detections.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Measurements(t_launch_s={}, v0_m_s={:?}, {} detections)",
            self.t_launch_s,
            self.v0_m_s,
            self.detections.len()
        )
    }
}

/// A predicted crossing of the gripper plane: where (y, z, m) and when (s).
#[pyclass(name = "Prediction", module = "catchbench", frozen)]
#[derive(Clone, Debug)]
pub struct PyPrediction {
    /// Horizontal crossing position, m.
    #[pyo3(get)]
    y_m: f64,
    /// Vertical crossing position, m.
    #[pyo3(get)]
    z_m: f64,
    /// Crossing time, s (sim time).
    #[pyo3(get)]
    t_g_s: f64,
    /// SD of `y_m`, m (NaN: not given).
    #[pyo3(get)]
    sigma_y_m: f64,
    /// SD of `z_m`, m (NaN: not given).
    #[pyo3(get)]
    sigma_z_m: f64,
}

#[pymethods]
impl PyPrediction {
    #[new]
    #[pyo3(signature = (y_m, z_m, t_g_s, sigma_y_m = f64::NAN, sigma_z_m = f64::NAN))]
    fn new(y_m: f64, z_m: f64, t_g_s: f64, sigma_y_m: f64, sigma_z_m: f64) -> Self {
        Self {
            y_m,
            z_m,
            t_g_s,
            sigma_y_m,
            sigma_z_m,
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Prediction(y_m={}, z_m={}, t_g_s={})",
            self.y_m, self.z_m, self.t_g_s
        )
    }
}

impl PyPrediction {
    fn of(p: &Prediction) -> Self {
        Self::new(p.y_m, p.z_m, p.t_g_s, p.sigma_y_m, p.sigma_z_m)
    }

    /// The prediction the loop takes; a non-finite position or time is refused, as the
    /// Rust estimators never give one.
    fn to_rust(&self, estimator: &str) -> Result<Prediction, PredictError> {
        if [self.y_m, self.z_m, self.t_g_s]
            .iter()
            .all(|x| x.is_finite())
        {
            Ok(Prediction {
                y_m: self.y_m,
                z_m: self.z_m,
                t_g_s: self.t_g_s,
                sigma_y_m: self.sigma_y_m,
                sigma_z_m: self.sigma_z_m,
                positions: Vec::new(),
            })
        } else {
            Err(PredictError::External {
                estimator: estimator.to_owned(),
                message: format!("a non-finite prediction ({self:?})"),
            })
        }
    }
}

/// A built-in estimator (`paper`, `lsq` or `ekf`) made for a scene, callable from Python
/// as a Python estimator is: `Builtin("ekf", scene).predict(m)`.
#[pyclass(name = "Builtin", module = "catchbench", frozen)]
pub struct PyBuiltin {
    estimator: Box<dyn Estimator>,
}

impl std::fmt::Debug for PyBuiltin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Builtin({})", self.estimator.name())
    }
}

#[pymethods]
impl PyBuiltin {
    #[new]
    fn new(name: &str, scene: &Bound<'_, crate::scene::PyScene>) -> PyResult<Self> {
        let kind = match name {
            "paper" => EstimatorKind::Paper,
            "lsq" => EstimatorKind::Lsq,
            "ekf" => EstimatorKind::Ekf,
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown built-in estimator `{other}` (known: paper, lsq, ekf)"
                )));
            }
        };
        Ok(Self {
            estimator: catchbench_recorded::params::estimator_of(&scene.get().scene, kind),
        })
    }

    /// The estimator's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.estimator.name()
    }

    /// Whether the re-planning gantry may move on the barrier speed before its first
    /// prediction.
    #[getter]
    fn moves_on_nominal_first(&self) -> bool {
        self.estimator.moves_on_nominal_first()
    }

    /// Its prediction from `m` (afresh), or `None` where it gives none.
    fn predict(&self, py: Python<'_>, m: &PyMeasurements) -> Option<PyPrediction> {
        let camera = m.camera.get().0;
        let rust = m.as_rust();
        py.detach(|| self.estimator.predict(&camera, &rust))
            .ok()
            .map(|p| PyPrediction::of(&p))
    }
}

/// A Python estimator as a Rust one.
pub(crate) struct PyEstimator {
    name: &'static str,
    object: Py<PyAny>,
    nominal_first: bool,
    /// The set-up's geometry, built once per estimator.
    geometry: Py<PyGeometry>,
}

impl std::fmt::Debug for PyEstimator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PyEstimator({})", self.name)
    }
}

/// A Python estimator's description: its name and whether it moves on the nominal
/// passage first, read once when the study or throw starts.
#[derive(Debug)]
pub(crate) struct PySpec {
    pub(crate) name: &'static str,
    pub(crate) object: Py<PyAny>,
    nominal_first: bool,
}

impl PySpec {
    /// Checks `object`: a `name` (str) and a callable `predict`.
    pub(crate) fn of(object: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name: String = object
            .getattr("name")
            .and_then(|n| n.extract())
            .map_err(|_| {
                PyTypeError::new_err(format!(
                    "estimators=: {} has no `name` (str): a Python estimator names its rows",
                    object
                        .repr()
                        .map_or_else(|_| "?".to_owned(), |r| r.to_string())
                ))
            })?;
        let callable = object
            .getattr("predict")
            .map(|p| p.is_callable())
            .unwrap_or(false);
        if !callable {
            return Err(PyTypeError::new_err(format!(
                "estimators=: estimator `{name}` has no predict(m) method"
            )));
        }
        let nominal_first = match object.getattr("moves_on_nominal_first") {
            Ok(v) => v.is_truthy()?,
            Err(_) => false,
        };
        Ok(Self {
            name: interned(&name),
            object: object.clone().unbind(),
            nominal_first,
        })
    }

    /// The estimator for `scene` (its geometry from the scene, as the built-ins').
    pub(crate) fn estimator(&self, scene: &Scene) -> Box<dyn Estimator> {
        let geometry = catchbench_recorded::params::predictor_geometry(scene);
        Python::attach(|py| {
            let geometry = Py::new(py, PyGeometry(geometry));
            match geometry {
                Ok(geometry) => Box::new(PyEstimator {
                    name: self.name,
                    object: self.object.clone_ref(py),
                    nominal_first: self.nominal_first,
                    geometry,
                }) as Box<dyn Estimator>,
                Err(e) => Box::new(Failed(self.name, e.to_string())) as Box<dyn Estimator>,
            }
        })
    }
}

/// An estimator that could not be made: it never predicts, and says why.
struct Failed(&'static str, String);

impl Estimator for Failed {
    fn name(&self) -> &'static str {
        self.0
    }
    fn predict(&self, _: &Camera, _: &Measurements) -> Result<Prediction, PredictError> {
        Err(PredictError::External {
            estimator: self.0.to_owned(),
            message: self.1.clone(),
        })
    }
}

/// `name` as a `&'static str` (the records' estimator names are): each distinct name
/// is kept once for the process.
fn interned(name: &str) -> &'static str {
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut names = NAMES
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    match names.get(name) {
        Some(n) => n,
        None => {
            let n: &'static str = Box::leak(name.to_owned().into_boxed_str());
            names.insert(n);
            n
        }
    }
}

impl Estimator for PyEstimator {
    fn name(&self) -> &'static str {
        self.name
    }

    fn predict(&self, camera: &Camera, m: &Measurements) -> Result<Prediction, PredictError> {
        let stopped = || PredictError::External {
            estimator: self.name.to_owned(),
            message: "raised an exception".to_owned(),
        };
        if RAISED.with(|r| r.borrow().is_some()) {
            return Err(stopped());
        }
        Python::attach(|py| {
            let result = Py::new(py, PyCamera(*camera)).and_then(|camera| {
                let measurements = PyMeasurements::new(py, m, &camera, &self.geometry);
                let out = self.object.bind(py).call_method1("predict", (measurements,))?;
                if out.is_none() {
                    Ok(None)
                } else {
                    out.cast::<PyPrediction>()
                        .map(|p| Some(p.get().clone()))
                        .map_err(|_| {
                            PyTypeError::new_err(format!(
                                "estimator `{}`: predict() returned {}, not a catchbench.Prediction or None",
                                self.name,
                                out.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string())
                            ))
                        })
                }
            });
            match result {
                Ok(Some(p)) => p.to_rust(self.name),
                Ok(None) => Err(PredictError::External {
                    estimator: self.name.to_owned(),
                    message: "gave no prediction".to_owned(),
                }),
                Err(e) => {
                    RAISED.with(|r| {
                        r.borrow_mut().get_or_insert((self.name.to_owned(), e));
                    });
                    Err(stopped())
                }
            }
        })
    }

    fn moves_on_nominal_first(&self) -> bool {
        self.nominal_first
    }
}
