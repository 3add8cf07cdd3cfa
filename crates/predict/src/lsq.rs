//! A least-squares estimator (`"lsq"`): fits the launch velocity to every pixel.
//!
//! The unknowns are the launch velocity `(v_x, v_y, v_z)` at the known launch point and
//! time. The model is full 3-D drag, `m a = -k |v| v - m g e_z` (k from eq. 4), by
//! fixed-step RK4. The residuals are the reprojection errors of all detections through
//! the calibrated camera, divided by `pixel_sigma_px`, plus the barrier speed as a prior
//! on `v_x`, divided by `v0_sigma_m_s`. Levenberg-Marquardt with a central-difference
//! Jacobian minimises them; the sigmas propagate the fit's covariance `(J^T J)^-1` to
//! the crossing through the crossing's Jacobian. Like the paper's sigmas they leave out
//! model error.

use catchbench_camera::Camera;
use nalgebra::{Matrix3, Point3, Vector3};

use crate::model::{DEFAULT_RK4_STEP_S, FlightModel, MAX_FLIGHT_S, PaperFlight};
use crate::paper::{DEFAULT_GRIPPER_PLANE_X_M, DEFAULT_PIXEL_SIGMA_PX};
use crate::spatial::spatial_position;
use crate::{
    Estimator, Measurements, PositionEstimate, PredictError, Prediction, check_detections,
    check_finite, launch_speed,
};

/// Default prior SD of the barrier speed, m/s (0.1 m over ~10 ms: a 50 us timing error).
pub const DEFAULT_V0_SIGMA_M_S: f64 = 0.05;
/// Default Levenberg-Marquardt iteration limit.
pub const DEFAULT_MAX_ITERATIONS: usize = 50;
/// Detections the fit needs (5 residuals for 3 unknowns).
pub const LSQ_MIN_DETECTIONS: usize = 2;
/// Relative parameter step below which the fit has converged.
const STEP_TOLERANCE: f64 = 1e-12;
/// Relative finite-difference step of the Jacobians.
const JACOBIAN_STEP: f64 = 1e-6;
/// Starting Levenberg-Marquardt damping.
const LM_LAMBDA_START: f64 = 1e-3;
/// Damping at which no step can reduce the cost any more: converged.
const LM_LAMBDA_MAX: f64 = 1e12;
/// Newton iterations allowed when locating the plane crossing inside a step.
const CROSSING_MAX_ITERATIONS: usize = 50;
/// Tolerance on x when locating the crossing, m.
const CROSSING_TOLERANCE_M: f64 = 1e-12;

/// Parameters of the least-squares estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsqParams {
    /// The object and the air.
    pub model: FlightModel,
    /// RK4 step, s.
    pub rk4_step_s: f64,
    /// The launch point W, m.
    pub launch_point_m: [f64; 3],
    /// X of the gripper plane, m.
    pub gripper_plane_x_m: f64,
    /// Detection noise (SD per pixel coordinate), px: the residuals' weight.
    pub pixel_sigma_px: f64,
    /// SD of the barrier speed, m/s: the prior's weight.
    pub v0_sigma_m_s: f64,
    /// Levenberg-Marquardt iteration limit.
    pub max_iterations: usize,
}

impl Default for LsqParams {
    fn default() -> Self {
        Self {
            model: FlightModel::paper_tennis_ball(),
            rk4_step_s: DEFAULT_RK4_STEP_S,
            launch_point_m: [0.0; 3],
            gripper_plane_x_m: DEFAULT_GRIPPER_PLANE_X_M,
            pixel_sigma_px: DEFAULT_PIXEL_SIGMA_PX,
            v0_sigma_m_s: DEFAULT_V0_SIGMA_M_S,
            max_iterations: DEFAULT_MAX_ITERATIONS,
        }
    }
}

impl LsqParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), PredictError> {
        PaperFlight::new(self.model, self.rk4_step_s).validate()?;
        check_finite(&self.launch_point_m, "launch_point_m")?;
        check_finite(&[self.gripper_plane_x_m], "gripper_plane_x_m")?;
        if !(self.pixel_sigma_px.is_finite() && self.pixel_sigma_px > 0.0) {
            return Err(PredictError::InvalidParameter {
                what: "pixel_sigma_px",
            });
        }
        if !(self.v0_sigma_m_s.is_finite() && self.v0_sigma_m_s > 0.0) {
            return Err(PredictError::InvalidParameter {
                what: "v0_sigma_m_s",
            });
        }
        Ok(())
    }
}

/// The 3-D drag trajectory integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag3d {
    /// k / m, 1/m.
    pub k_over_m: f64,
    /// g, m/s^2.
    pub gravity_m_s2: f64,
    /// RK4 step, s.
    pub rk4_step_s: f64,
}

type State = (Vector3<f64>, Vector3<f64>);

impl Drag3d {
    /// The integrator for a model and step.
    pub fn new(model: &FlightModel, rk4_step_s: f64) -> Self {
        Self {
            k_over_m: model.k_over_m(),
            gravity_m_s2: model.gravity_m_s2,
            rk4_step_s,
        }
    }

    fn accel(&self, v: &Vector3<f64>) -> Vector3<f64> {
        -self.k_over_m * v.norm() * v - Vector3::new(0.0, 0.0, self.gravity_m_s2)
    }

    fn step(&self, (p, v): &State, h: f64) -> State {
        let k1v = self.accel(v);
        let k1p = *v;
        let v2 = v + 0.5 * h * k1v;
        let k2v = self.accel(&v2);
        let v3 = v + 0.5 * h * k2v;
        let k3v = self.accel(&v3);
        let v4 = v + h * k3v;
        let k4v = self.accel(&v4);
        (
            p + h / 6.0 * (k1p + 2.0 * v2 + 2.0 * v3 + v4),
            v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
        )
    }

    /// Positions at `dts` (times after launch, increasing) from `p0` with velocity `v0`.
    /// Steps stay on the grid `i h`; each output takes one partial step off it.
    pub fn positions_at(&self, p0: [f64; 3], v0: [f64; 3], dts: &[f64]) -> Vec<[f64; 3]> {
        let h = self.rk4_step_s;
        let mut state: State = (Vector3::from(p0), Vector3::from(v0));
        let mut t = 0.0;
        let mut i: u64 = 0;
        dts.iter()
            .map(|&dt| {
                while (i + 1) as f64 * h <= dt {
                    state = self.step(&state, h);
                    i += 1;
                    t = i as f64 * h;
                }
                let (p, _) = self.step(&state, dt - t);
                [p.x, p.y, p.z]
            })
            .collect()
    }

    /// Where and when (after launch) the trajectory crosses the plane x = `x_plane`:
    /// `(y, z, dt)`, or `None` within [`MAX_FLIGHT_S`].
    pub fn crossing(&self, p0: [f64; 3], v0: [f64; 3], x_plane: f64) -> Option<(f64, f64, f64)> {
        let h = self.rk4_step_s;
        let mut state: State = (Vector3::from(p0), Vector3::from(v0));
        if state.0.x >= x_plane {
            return (state.0.x == x_plane).then_some((state.0.y, state.0.z, 0.0));
        }
        let max_steps = (MAX_FLIGHT_S / h).ceil() as u64;
        for i in 0..max_steps {
            let next = self.step(&state, h);
            if next.0.x >= x_plane {
                let mut tau = if state.1.x > 0.0 {
                    ((x_plane - state.0.x) / state.1.x).clamp(0.0, h)
                } else {
                    h / 2.0
                };
                for _ in 0..CROSSING_MAX_ITERATIONS {
                    let (p, v) = self.step(&state, tau);
                    let err = p.x - x_plane;
                    if err.abs() < CROSSING_TOLERANCE_M || v.x.is_nan() || v.x <= 0.0 {
                        break;
                    }
                    tau = (tau - err / v.x).clamp(0.0, h);
                }
                let (p, _) = self.step(&state, tau);
                return Some((p.y, p.z, i as f64 * h + tau));
            }
            state = next;
        }
        None
    }
}

/// The least-squares estimator (`"lsq"`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LsqEstimator {
    /// Its parameters.
    pub params: LsqParams,
}

impl LsqEstimator {
    /// The estimator with these parameters.
    pub fn new(params: LsqParams) -> Self {
        Self { params }
    }

    fn drag(&self) -> Drag3d {
        Drag3d::new(&self.params.model, self.params.rk4_step_s)
    }

    /// Weighted residuals: reprojection errors / sigma_px, then the speed prior.
    fn residuals(
        &self,
        camera: &Camera,
        m: &Measurements,
        v0_meas: f64,
        theta: &Vector3<f64>,
    ) -> Result<Vec<f64>, PredictError> {
        let dts: Vec<f64> = m.detections.iter().map(|d| d.t_s - m.t_launch_s).collect();
        let ps = self
            .drag()
            .positions_at(self.params.launch_point_m, (*theta).into(), &dts);
        let mut r = Vec::with_capacity(2 * ps.len() + 1);
        for (d, p) in m.detections.iter().zip(&ps) {
            let uv = camera
                .project(&Point3::from(*p))
                .map_err(|_| PredictError::BehindCamera { lambda: 0.0 })?;
            r.push((uv[0] - d.u_px) / self.params.pixel_sigma_px);
            r.push((uv[1] - d.v_px) / self.params.pixel_sigma_px);
        }
        r.push((theta.x - v0_meas) / self.params.v0_sigma_m_s);
        if r.iter().all(|x| x.is_finite()) {
            Ok(r)
        } else {
            Err(PredictError::NonFinite { what: "residuals" })
        }
    }

    /// Central-difference Jacobian of `f` (n outputs) at `theta`.
    fn jacobian(
        theta: &Vector3<f64>,
        mut f: impl FnMut(&Vector3<f64>) -> Result<Vec<f64>, PredictError>,
    ) -> Result<Vec<[f64; 3]>, PredictError> {
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(3);
        for i in 0..3 {
            let h = JACOBIAN_STEP * theta[i].abs().max(1.0);
            let mut tp = *theta;
            tp[i] += h;
            let mut tm = *theta;
            tm[i] -= h;
            let (fp, fm) = (f(&tp)?, f(&tm)?);
            cols.push(
                fp.iter()
                    .zip(&fm)
                    .map(|(a, b)| (a - b) / (2.0 * h))
                    .collect(),
            );
        }
        let n = cols[0].len();
        Ok((0..n)
            .map(|r| [cols[0][r], cols[1][r], cols[2][r]])
            .collect())
    }

    fn normal_equations(j: &[[f64; 3]], r: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
        let mut a = Matrix3::zeros();
        let mut g = Vector3::zeros();
        for (row, &ri) in j.iter().zip(r) {
            let jr = Vector3::from(*row);
            a += jr * jr.transpose();
            g += jr * ri;
        }
        (a, g)
    }

    /// The starting guess: v_x from the barriers, v_y and v_z from the last detection's
    /// eq. 5-12 position (straight line in XY, drag-free parabola in Z).
    fn initial_guess(&self, camera: &Camera, m: &Measurements, v0: f64) -> Vector3<f64> {
        let [wx, wy, wz] = self.params.launch_point_m;
        let flight = PaperFlight::new(self.params.model, self.params.rk4_step_s);
        let guess = m.detections.last().and_then(|d| {
            let dt = d.t_s - m.t_launch_s;
            let (s, _) = flight.distance_at(v0, dt);
            let p = spatial_position(camera, d.u_px, d.v_px, wx + s).ok()?;
            (s > 0.0 && dt > 0.0).then(|| {
                let g = self.params.model.gravity_m_s2;
                Vector3::new(
                    v0,
                    v0 * (p[1] - wy) / s,
                    (p[2] - wz + 0.5 * g * dt * dt) / dt,
                )
            })
        });
        guess
            .filter(|g| g.iter().all(|x| x.is_finite()))
            .unwrap_or(Vector3::new(v0, 0.0, 0.0))
    }
}

impl Estimator for LsqEstimator {
    fn name(&self) -> &'static str {
        "lsq"
    }

    fn predict(&self, camera: &Camera, m: &Measurements) -> Result<Prediction, PredictError> {
        self.params.validate()?;
        let v0 = launch_speed(m)?;
        check_detections(m)?;
        if m.detections.len() < LSQ_MIN_DETECTIONS {
            return Err(PredictError::TooFewDetections {
                required: LSQ_MIN_DETECTIONS,
                actual: m.detections.len(),
            });
        }
        let resid = |th: &Vector3<f64>| self.residuals(camera, m, v0, th);
        let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
        let mut theta = self.initial_guess(camera, m, v0);
        let mut r = resid(&theta)?;
        let mut c = cost(&r);
        let mut lambda = LM_LAMBDA_START;
        let mut converged = false;
        let mut iterations = 0;
        while iterations < self.params.max_iterations && !converged {
            iterations += 1;
            let j = Self::jacobian(&theta, resid)?;
            let (a, g) = Self::normal_equations(&j, &r);
            loop {
                let damped = a + lambda * Matrix3::from_diagonal(&a.diagonal());
                let step = damped.try_inverse().map(|inv| -(inv * g));
                let trial = step
                    .map(|s| (s, theta + s))
                    .and_then(|(s, t)| resid(&t).ok().map(|rt| (s, t, cost(&rt), rt)));
                match trial {
                    Some((s, t, ct, rt)) if ct <= c => {
                        let small = s.norm() <= STEP_TOLERANCE * theta.norm().max(1.0);
                        theta = t;
                        r = rt;
                        c = ct;
                        lambda = (lambda / 10.0).max(1e-15);
                        converged = small;
                        break;
                    }
                    _ => {
                        lambda *= 10.0;
                        if lambda > LM_LAMBDA_MAX {
                            converged = true;
                            break;
                        }
                    }
                }
            }
        }
        if !theta.iter().all(|x| x.is_finite()) {
            return Err(PredictError::NoConvergence { iterations });
        }
        let drag = self.drag();
        let w = self.params.launch_point_m;
        let x_g = self.params.gripper_plane_x_m;
        let never = PredictError::NeverReachesGripper {
            distance_m: x_g - w[0],
            max_flight_s: MAX_FLIGHT_S,
        };
        let (y, z, dt_g) = drag.crossing(w, theta.into(), x_g).ok_or(never.clone())?;
        // Covariance of the fit and its image at the crossing.
        let j = Self::jacobian(&theta, resid)?;
        let (a, _) = Self::normal_equations(&j, &r);
        let cov = a
            .try_inverse()
            .ok_or(PredictError::NoConvergence { iterations })?;
        let gcross = Self::jacobian(&theta, |th| {
            drag.crossing(w, (*th).into(), x_g)
                .map(|(y, z, _)| vec![y, z])
                .ok_or(never.clone())
        })?;
        let gy = Vector3::from(gcross[0]);
        let gz = Vector3::from(gcross[1]);
        let sigma_y = (gy.transpose() * cov * gy)[0].max(0.0).sqrt();
        let sigma_z = (gz.transpose() * cov * gz)[0].max(0.0).sqrt();
        let dts: Vec<f64> = m.detections.iter().map(|d| d.t_s - m.t_launch_s).collect();
        let positions = drag
            .positions_at(w, theta.into(), &dts)
            .into_iter()
            .zip(m.detections)
            .map(|(p_m, d)| PositionEstimate { t_s: d.t_s, p_m })
            .collect();
        let t_g = m.t_launch_s + dt_g;
        check_finite(&[y, z, t_g, sigma_y, sigma_z], "prediction")?;
        Ok(Prediction {
            y_m: y,
            z_m: z,
            t_g_s: t_g,
            sigma_y_m: sigma_y,
            sigma_z_m: sigma_z,
            positions,
        })
    }
}
