//! Flight models and estimators: the paper's monocular predictor (eq. 3-13) and better ones.
//!
//! - [`model`]: the paper's decoupled flight model (eq. 3, 4, 13) by fixed-step RK4.
//! - [`spatial`]: a pixel and the flight distance to a spatial position (eq. 5-12).
//! - [`Geometry`]: what every estimator knows of the set-up (the model, the launch
//!   point, the gripper plane, the barriers), embedded by each one's parameters.
//! - [`PaperEstimator`] (`"paper"`): Section IV-D's prediction, exactly.
//! - [`LsqEstimator`] (`"lsq"`): a Levenberg-Marquardt fit of the launch velocity to all
//!   pixel observations under full 3-D drag, with the barrier speed as a prior, and
//!   optionally the lift, a side acceleration and the drag.
//! - [`EkfEstimator`] (`"ekf"`): an extended Kalman filter over position, velocity and a
//!   vertical acceleration bias, updated at every frame.
//!
//! Estimators see only measurements (barrier speed, detection pixels and times) and the
//! *calibrated* camera; never the world state.

mod ekf;
mod error;
mod flight3d;
mod geometry;
mod lsq;
pub mod model;
mod paper;
pub mod spatial;

use catchbench_camera::Camera;

pub use ekf::{EKF_MIN_DETECTIONS, EkfEstimator, EkfParams};
pub use error::PredictError;
pub use flight3d::Flight3d;
pub use geometry::{
    DEFAULT_BARRIER_FIRST_M, DEFAULT_BARRIER_SPACING_M, DEFAULT_GRIPPER_PLANE_X_M,
    DEFAULT_V0_SIGMA_M_S, Geometry,
};
pub use lsq::{
    DEFAULT_DRAG_REL_SIGMA, DEFAULT_LIFT_SIGMA_M_S2, DEFAULT_MAX_ITERATIONS,
    DEFAULT_SIDE_SIGMA_M_S2, Drag3d, LSQ_MIN_DETECTIONS, LsqEstimator, LsqFit, LsqParams,
};
pub use model::{FlightModel, PaperFlight};
pub use paper::{
    AngleFit, DEFAULT_PIXEL_SIGMA_PX, MIN_DOWNRANGE_M, PAPER_MIN_DETECTIONS, PaperEstimator,
    PaperParams, VerticalInit,
};

/// One detection of the ball: its image centre at a sim time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelObservation {
    /// Sim time of the frame (mid-exposure), s.
    pub t_s: f64,
    /// Column of the circle centre, pixels (OpenCV convention).
    pub u_px: f64,
    /// Row of the circle centre, pixels.
    pub v_px: f64,
}

/// What an estimator is given for one throw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurements<'a> {
    /// Launch time (known in the production setting), s.
    pub t_launch_s: f64,
    /// Launch speed along X from the light barriers (eq. 2), m/s.
    pub v0_m_s: Option<f64>,
    /// Detections in increasing time order.
    pub detections: &'a [PixelObservation],
    /// The light barriers' readings (first, second), s, when both fired. `lsq` and
    /// `ekf` anchor the launch on the first one ([`Measurements::anchored_on_barrier`]);
    /// `paper` uses the known launch time, as printed.
    pub barrier_times_s: Option<[f64; 2]>,
}

impl Measurements<'_> {
    /// These measurements with the launch time moved to where the first barrier's
    /// reading puts it: `t1` minus the time the nominal 1-D drag flight (eq. 3,
    /// `k_over_m`) takes from the launch point to the first break, `dx1_m` along X at
    /// the launch speed `vx_launch_m_s`: `(exp(c dx1) - 1) / (c vx)`. A device releases
    /// with a timing scatter (device A: ~1 ms from the spring-energy scatter) that a
    /// known nominal launch time does not have; the barrier sees the actual one.
    /// Unchanged without readings, or when the anchor would not precede every detection.
    pub fn anchored_on_barrier(&self, k_over_m: f64, vx_launch_m_s: f64, dx1_m: f64) -> Self {
        let Some([t1, _]) = self.barrier_times_s else {
            return *self;
        };
        let c = k_over_m;
        let tau = if c > 0.0 {
            (c * dx1_m).exp_m1() / (c * vx_launch_m_s)
        } else {
            dx1_m / vx_launch_m_s
        };
        let t = t1 - tau;
        let first = self.detections.first().map_or(f64::INFINITY, |d| d.t_s);
        if t.is_finite() && tau >= 0.0 && t <= first {
            Measurements {
                t_launch_s: t,
                ..*self
            }
        } else {
            *self
        }
    }
}

/// A spatial position estimate of the ball at a detection time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionEstimate {
    /// Time, s.
    pub t_s: f64,
    /// Position in world coordinates, m.
    pub p_m: [f64; 3],
}

/// The predicted interception with the gripper plane x = x_g.
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// Predicted horizontal crossing position, m.
    pub y_m: f64,
    /// Predicted vertical crossing position, m.
    pub z_m: f64,
    /// Predicted crossing time, s (sim time).
    pub t_g_s: f64,
    /// Standard deviation of `y_m` from pixel noise, m (see each estimator's docs).
    pub sigma_y_m: f64,
    /// Standard deviation of `z_m` from pixel noise, m.
    pub sigma_z_m: f64,
    /// Spatial positions the estimate rests on, one per detection.
    pub positions: Vec<PositionEstimate>,
}

/// What an estimator kept of its last prediction of a throw, for the next one with more
/// detections ([`Estimator::predict_again`]); empty before a throw's first. Each estimator
/// keeps its own kind, and checks it against the measurements before it uses it.
#[derive(Default)]
pub struct Memo(Option<Box<dyn std::any::Any + Send>>);

impl std::fmt::Debug for Memo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Memo(kept)"
        } else {
            "Memo(empty)"
        })
    }
}

impl Memo {
    /// What was kept, if it is an `M`.
    pub(crate) fn get<M: 'static>(&self) -> Option<&M> {
        self.0.as_ref().and_then(|m| m.downcast_ref())
    }

    /// Keeps `m` in place of what was kept.
    pub(crate) fn keep<M: Send + 'static>(&mut self, m: M) {
        self.0 = Some(Box::new(m));
    }
}

/// The measurements of a throw that an estimator kept something of (in a [`Memo`]):
/// later measurements continue them when they are the same throw's (camera, barrier
/// speed, launch time) with the same detections first.
#[derive(Clone, Debug)]
pub(crate) struct Seen {
    camera: Camera,
    v0_m_s: Option<f64>,
    t_launch_s: f64,
    detections: Vec<PixelObservation>,
}

impl Seen {
    /// `m`'s throw, with none of its detections yet.
    pub(crate) fn throw_of(camera: &Camera, m: &Measurements) -> Self {
        Self {
            camera: *camera,
            v0_m_s: m.v0_m_s,
            t_launch_s: m.t_launch_s,
            detections: Vec::with_capacity(m.detections.len()),
        }
    }

    /// `m` as seen: its throw and all its detections.
    pub(crate) fn all_of(camera: &Camera, m: &Measurements) -> Self {
        Self {
            detections: m.detections.to_vec(),
            ..Self::throw_of(camera, m)
        }
    }

    /// Whether `m` is this throw's, with these detections first.
    pub(crate) fn continued_by(&self, camera: &Camera, m: &Measurements) -> bool {
        self.camera == *camera
            && self.v0_m_s.map(f64::to_bits) == m.v0_m_s.map(f64::to_bits)
            && self.t_launch_s.to_bits() == m.t_launch_s.to_bits()
            && m.detections.starts_with(&self.detections)
    }

    /// How many detections were seen.
    pub(crate) fn len(&self) -> usize {
        self.detections.len()
    }

    /// One more detection seen.
    pub(crate) fn push(&mut self, d: PixelObservation) {
        self.detections.push(d);
    }
}

/// A predictor of the gripper-plane crossing.
pub trait Estimator: Send + Sync {
    /// Short name used in records (`"paper"`, `"lsq"`, `"ekf"`).
    fn name(&self) -> &'static str;
    /// Predicts the crossing from the measurements so far, with the calibrated camera.
    fn predict(&self, camera: &Camera, m: &Measurements) -> Result<Prediction, PredictError>;

    /// [`Self::predict`] again for a throw whose earlier detections this estimator has
    /// predicted from, with `memo` what it kept then: the re-planning policy predicts at
    /// every detection, each time with one more. The default predicts afresh. The EKF
    /// carries its filter on from the last call (the same prediction as afresh, to the
    /// bit); the least-squares fit starts from its last solution.
    fn predict_again(
        &self,
        camera: &Camera,
        m: &Measurements,
        memo: &mut Memo,
    ) -> Result<Prediction, PredictError> {
        let _ = memo;
        self.predict(camera, m)
    }

    /// Whether a gantry that starts early may move before this estimator's first
    /// estimate, to the passage the barrier speed and the nominal direction give (true
    /// for `lsq` and `ekf`, which start from the barrier speed); false for one whose
    /// first estimate is its first move (the paper's, from its second detection).
    fn moves_on_nominal_first(&self) -> bool {
        false
    }
}

/// Checks the launch speed.
pub(crate) fn launch_speed(m: &Measurements) -> Result<f64, PredictError> {
    let v0 = m.v0_m_s.ok_or(PredictError::NoSpeed)?;
    if v0.is_finite() && v0 > 0.0 {
        Ok(v0)
    } else {
        Err(PredictError::InvalidSpeed { v0_m_s: v0 })
    }
}

/// The checks every estimator's `predict` starts with: the barrier speed (returned), the
/// launch time and the detections, and at least `min_detections` of them.
pub(crate) fn checked_inputs(m: &Measurements, min_detections: usize) -> Result<f64, PredictError> {
    let v0 = launch_speed(m)?;
    check_detections(m)?;
    if m.detections.len() < min_detections {
        return Err(PredictError::TooFewDetections {
            required: min_detections,
            actual: m.detections.len(),
        });
    }
    Ok(v0)
}

/// Checks the launch time and the detections: finite, after the launch, increasing.
pub(crate) fn check_detections(m: &Measurements) -> Result<(), PredictError> {
    if !m.t_launch_s.is_finite() {
        return Err(PredictError::NonFinite { what: "t_launch_s" });
    }
    let mut prev: Option<f64> = None;
    for (index, d) in m.detections.iter().enumerate() {
        if !d.t_s.is_finite() {
            return Err(PredictError::NonFinite {
                what: "detection time",
            });
        }
        if !(d.u_px.is_finite() && d.v_px.is_finite()) {
            return Err(PredictError::NonFinite { what: "pixel" });
        }
        if d.t_s < m.t_launch_s {
            return Err(PredictError::DetectionBeforeLaunch {
                t_s: d.t_s,
                t_launch_s: m.t_launch_s,
            });
        }
        if prev.is_some_and(|p| d.t_s <= p) {
            return Err(PredictError::UnorderedDetections { index, t_s: d.t_s });
        }
        prev = Some(d.t_s);
    }
    Ok(())
}

/// Checks a launch point / plane parameter for finiteness.
/// The first of a parameter check's `problems` as its error.
pub(crate) fn first_problem(problems: Vec<PredictError>) -> Result<(), PredictError> {
    problems.into_iter().next().map_or(Ok(()), Err)
}

pub(crate) fn check_finite(values: &[f64], what: &'static str) -> Result<(), PredictError> {
    if values.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PredictError::NonFinite { what })
    }
}
