//! A least-squares estimator (`"lsq"`): fits the launch velocity, and optionally the
//! lift, a side acceleration and the drag, to every pixel and the barrier speed.
//!
//! The unknowns are the launch velocity `(v_x, v_y, v_z)` at the known launch point and
//! time and, switched by [`LsqParams`], a constant vertical acceleration `a_lift` (the
//! Magnus drop of a ball thrown with topspin is nearly constant over the flight), a
//! constant horizontal acceleration `a_side` along Y, and a relative drag deviation
//! `delta` (`k = k_model (1 + delta)`). The model is full 3-D drag,
//! `a = -(k/m) |v| v - g e_z + (0, a_side, a_lift)`, by fixed-step RK4 ([`Flight3d`]).
//! The residuals are the reprojection errors of all detections through the calibrated
//! camera, divided by `pixel_sigma_px`; the barrier speed, divided by `v0_sigma_m_s`; and
//! a zero-mean Gaussian prior on each optional parameter. The barrier residual compares
//! the measured speed with what the barriers would read on the model's trajectory (the
//! mean v_x between the two beams, eq. 2), not with v_x(0).
//! Levenberg-Marquardt with a central-difference Jacobian minimises them; the sigmas
//! propagate the fit's covariance `(J^T J)^-1` to the crossing through the crossing's
//! Jacobian. They leave out model error beyond the fitted parameters (turbulence).

use catchbench_camera::Camera;
use nalgebra::{DMatrix, DVector, Point3};

use crate::flight3d::Flight3d;
use crate::geometry::Geometry;
use crate::model::{FlightModel, MAX_FLIGHT_S, PaperFlight};
use crate::paper::DEFAULT_PIXEL_SIGMA_PX;
use crate::spatial::spatial_position;
use crate::{
    Estimator, Measurements, Memo, PositionEstimate, PredictError, Prediction, Seen, check_finite,
    checked_inputs,
};

/// Default Levenberg-Marquardt iteration limit.
pub const DEFAULT_MAX_ITERATIONS: usize = 50;
/// Detections the fit needs (5 residuals for 3 unknowns; the optional parameters have
/// priors, so the fit stays determined).
pub const LSQ_MIN_DETECTIONS: usize = 2;
/// Default prior SD of the lift acceleration, m/s^2: the Magnus lift of a tennis ball
/// at 10 m/s is 1/2 rho C_L A v^2 / m with C_L = S / (2.022 S + 0.981), S = r omega / v:
/// 0.33 m/s^2 for device A's ~33 rad/s topspin, 0.5 m/s^2 for 50 rad/s, the most a
/// spring device of this kind gives. (2 m/s^2, the first choice, let 13 frames of pixel
/// noise move the lift freely: the EKF's z scattered 6.1 mm instead of 5.3 mm at 0.1 px,
/// `crates/bench/examples/estimator_floor.rs`.)
pub const DEFAULT_LIFT_SIGMA_M_S2: f64 = 0.5;
/// Default prior SD of the side acceleration, m/s^2 (the world's turbulent side force at
/// 10 m/s: coefficient RMS 0.13 times q A / m = 0.46 m/s^2).
pub const DEFAULT_SIDE_SIGMA_M_S2: f64 = 0.5;
/// Default prior SD of the relative drag deviation (the world's c_w 0.55 +- 0.024 and
/// rho 1.204 against the model's 1.294: k is 7 % low, +- 4 %).
pub const DEFAULT_DRAG_REL_SIGMA: f64 = 0.1;
/// Relative parameter step below which the fit has converged.
const STEP_TOLERANCE: f64 = 1e-12;
/// Relative finite-difference step of the Jacobians.
const JACOBIAN_STEP: f64 = 1e-6;
/// Starting Levenberg-Marquardt damping.
const LM_LAMBDA_START: f64 = 1e-3;
/// Damping at which no step can reduce the cost any more: converged.
const LM_LAMBDA_MAX: f64 = 1e12;

/// Parameters of the least-squares estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsqParams {
    /// The set-up: the model, the launch point, the gripper plane, the barriers.
    pub geometry: Geometry,
    /// Detection noise (SD per pixel coordinate), px: the residuals' weight.
    pub pixel_sigma_px: f64,
    /// Levenberg-Marquardt iteration limit.
    pub max_iterations: usize,
    /// Fit a constant vertical acceleration `a_lift` (Magnus lift), with prior SD
    /// `lift_sigma_m_s2` about 0.
    pub fit_lift: bool,
    /// Prior SD of `a_lift`, m/s^2.
    pub lift_sigma_m_s2: f64,
    /// Fit a constant horizontal acceleration along Y, with prior SD `side_sigma_m_s2`.
    /// On by default: under the world's turbulence it brings the share within 12.5 mm
    /// from 72 % to 82 % (tests/lift_ekf.rs), at the cost of y precision without it
    /// (RMS 0.8 mm to 3.7 mm at 0.2 px).
    pub fit_side_accel: bool,
    /// Prior SD of the side acceleration, m/s^2.
    pub side_sigma_m_s2: f64,
    /// Fit the relative drag deviation `delta` (`k = k_model (1 + delta)`).
    pub fit_drag: bool,
    /// Prior SD of `delta`.
    pub drag_rel_sigma: f64,
}

impl Default for LsqParams {
    fn default() -> Self {
        Self {
            geometry: Geometry::default(),
            pixel_sigma_px: DEFAULT_PIXEL_SIGMA_PX,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            fit_lift: true,
            lift_sigma_m_s2: DEFAULT_LIFT_SIGMA_M_S2,
            fit_side_accel: true,
            side_sigma_m_s2: DEFAULT_SIDE_SIGMA_M_S2,
            fit_drag: true,
            drag_rel_sigma: DEFAULT_DRAG_REL_SIGMA,
        }
    }
}

impl LsqParams {
    /// The 3-D drag fit of the first version: no lift, no side force, fixed drag, the
    /// barrier speed read as v_x(0).
    pub fn drag_only() -> Self {
        Self {
            fit_lift: false,
            fit_side_accel: false,
            fit_drag: false,
            geometry: Geometry {
                v0_is_barrier_mean: false,
                ..Geometry::default()
            },
            ..Self::default()
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), PredictError> {
        self.geometry.validate()?;
        let positive = [
            ("pixel_sigma_px", self.pixel_sigma_px),
            ("lift_sigma_m_s2", self.lift_sigma_m_s2),
            ("side_sigma_m_s2", self.side_sigma_m_s2),
            ("drag_rel_sigma", self.drag_rel_sigma),
        ];
        match positive.iter().find(|(_, x)| !(x.is_finite() && *x > 0.0)) {
            Some((what, _)) => Err(PredictError::InvalidParameter { what }),
            None => Ok(()),
        }
    }

    /// Where the parameters sit in the fitted vector.
    fn layout(&self) -> Layout {
        let mut n = 3;
        let mut next = |on: bool| {
            on.then(|| {
                n += 1;
                n - 1
            })
        };
        let lift = next(self.fit_lift);
        let side = next(self.fit_side_accel);
        let drag = next(self.fit_drag);
        Layout {
            lift,
            side,
            drag,
            n,
        }
    }
}

/// Indices of the optional parameters in the fitted vector; `n` is its length.
#[derive(Clone, Copy, Debug)]
struct Layout {
    lift: Option<usize>,
    side: Option<usize>,
    drag: Option<usize>,
    n: usize,
}

/// The fitted parameters and their covariance.
#[derive(Clone, Debug, PartialEq)]
pub struct LsqFit {
    /// Launch velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Fitted vertical acceleration offset, m/s^2 (0 when not fitted).
    pub lift_m_s2: f64,
    /// Fitted horizontal (Y) acceleration offset, m/s^2 (0 when not fitted).
    pub side_m_s2: f64,
    /// Fitted relative drag deviation (0 when not fitted).
    pub drag_rel: f64,
    /// Covariance of the fitted vector (velocity, then the fitted options in the order
    /// lift, side, drag).
    pub covariance: Vec<Vec<f64>>,
    /// Weighted cost (sum of squared residuals) at the solution.
    pub cost: f64,
    /// Levenberg-Marquardt iterations.
    pub iterations: usize,
}

/// The 3-D drag trajectory integrator (no lift): [`Flight3d`] with no offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag3d {
    /// k / m, 1/m.
    pub k_over_m: f64,
    /// g, m/s^2.
    pub gravity_m_s2: f64,
    /// RK4 step, s.
    pub rk4_step_s: f64,
}

impl Drag3d {
    /// The integrator for a model and step.
    pub fn new(model: &FlightModel, rk4_step_s: f64) -> Self {
        Self {
            k_over_m: model.k_over_m(),
            gravity_m_s2: model.gravity_m_s2,
            rk4_step_s,
        }
    }

    /// The same integrator as a [`Flight3d`] with no acceleration offset.
    pub fn flight(&self) -> Flight3d {
        Flight3d {
            k_over_m: self.k_over_m,
            gravity_m_s2: self.gravity_m_s2,
            extra_accel_m_s2: [0.0; 3],
            rk4_step_s: self.rk4_step_s,
        }
    }

    /// Positions at `dts` (times after launch, increasing) from `p0` with velocity `v0`.
    /// Steps stay on the grid `i h`; each output takes one partial step off it.
    pub fn positions_at(&self, p0: [f64; 3], v0: [f64; 3], dts: &[f64]) -> Vec<[f64; 3]> {
        self.flight().positions_at(p0, v0, dts)
    }

    /// Where and when (after launch) the trajectory crosses the plane x = `x_plane`:
    /// `(y, z, dt)`, or `None` within [`MAX_FLIGHT_S`].
    pub fn crossing(&self, p0: [f64; 3], v0: [f64; 3], x_plane: f64) -> Option<(f64, f64, f64)> {
        self.flight().crossing(p0, v0, x_plane)
    }
}

/// The least-squares estimator (`"lsq"`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LsqEstimator {
    /// Its parameters.
    pub params: LsqParams,
}

type Theta = DVector<f64>;

impl LsqEstimator {
    /// The estimator with these parameters.
    pub fn new(params: LsqParams) -> Self {
        Self { params }
    }

    /// The flight model for a parameter vector.
    fn flight(&self, lay: &Layout, theta: &Theta) -> Flight3d {
        let get = |i: Option<usize>| i.map_or(0.0, |i| theta[i]);
        Flight3d {
            k_over_m: self.params.geometry.model.k_over_m() * (1.0 + get(lay.drag)),
            gravity_m_s2: self.params.geometry.model.gravity_m_s2,
            extra_accel_m_s2: [0.0, get(lay.side), get(lay.lift)],
            rk4_step_s: self.params.geometry.rk4_step_s,
        }
    }

    fn velocity(theta: &Theta) -> [f64; 3] {
        [theta[0], theta[1], theta[2]]
    }

    /// Weighted residuals: reprojection errors / sigma_px, the speed prior, the priors of
    /// the optional parameters.
    fn residuals(
        &self,
        camera: &Camera,
        m: &Measurements,
        lay: &Layout,
        v0_meas: f64,
        theta: &Theta,
    ) -> Result<Vec<f64>, PredictError> {
        let p = &self.params;
        let flight = self.flight(lay, theta);
        let dts: Vec<f64> = m.detections.iter().map(|d| d.t_s - m.t_launch_s).collect();
        let ps = flight.positions_at(p.geometry.launch_point_m, Self::velocity(theta), &dts);
        let mut r = Vec::with_capacity(2 * ps.len() + 1 + lay.n - 3);
        for (d, pos) in m.detections.iter().zip(&ps) {
            let uv = camera
                .project(&Point3::from(*pos))
                .map_err(|_| PredictError::BehindCamera { lambda: 0.0 })?;
            r.push((uv[0] - d.u_px) / p.pixel_sigma_px);
            r.push((uv[1] - d.v_px) / p.pixel_sigma_px);
        }
        let v_model = if p.geometry.v0_is_barrier_mean {
            let (x1, x2) = p.geometry.barrier_x();
            flight
                .barrier_speed(p.geometry.launch_point_m, Self::velocity(theta), x1, x2)
                .ok_or(PredictError::NonFinite {
                    what: "barrier speed",
                })?
        } else {
            theta[0]
        };
        r.push((v_model - v0_meas) / p.geometry.v0_sigma_m_s);
        let priors = [
            (lay.lift, p.lift_sigma_m_s2),
            (lay.side, p.side_sigma_m_s2),
            (lay.drag, p.drag_rel_sigma),
        ];
        for (i, sigma) in priors {
            if let Some(i) = i {
                r.push(theta[i] / sigma);
            }
        }
        if r.iter().all(|x| x.is_finite()) {
            Ok(r)
        } else {
            Err(PredictError::NonFinite { what: "residuals" })
        }
    }

    /// Central-difference Jacobian of `f` at `theta` (rows: outputs).
    fn jacobian(
        theta: &Theta,
        mut f: impl FnMut(&Theta) -> Result<Vec<f64>, PredictError>,
    ) -> Result<DMatrix<f64>, PredictError> {
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(theta.len());
        for i in 0..theta.len() {
            let h = JACOBIAN_STEP * theta[i].abs().max(1.0);
            let mut tp = theta.clone();
            tp[i] += h;
            let mut tm = theta.clone();
            tm[i] -= h;
            let (fp, fm) = (f(&tp)?, f(&tm)?);
            cols.push(
                fp.iter()
                    .zip(&fm)
                    .map(|(a, b)| (a - b) / (2.0 * h))
                    .collect(),
            );
        }
        let rows = cols.first().map_or(0, Vec::len);
        Ok(DMatrix::from_fn(rows, theta.len(), |r, c| cols[c][r]))
    }

    /// The starting guess: v_x from the barriers (carried back to the launch), v_y and
    /// v_z from the last detection's eq. 5-12 position (straight line in XY, drag-free
    /// parabola in Z); the optional parameters at their prior means.
    fn initial_guess(&self, camera: &Camera, m: &Measurements, lay: &Layout, v0: f64) -> Theta {
        let p = &self.params;
        let [wx, wy, wz] = p.geometry.launch_point_m;
        let vx0 = p.geometry.launch_vx(v0);
        let flight = PaperFlight::new(p.geometry.model, p.geometry.rk4_step_s);
        let guess = m.detections.last().and_then(|d| {
            let dt = d.t_s - m.t_launch_s;
            let (s, _) = flight.distance_at(vx0, dt);
            let pos = spatial_position(camera, d.u_px, d.v_px, wx + s).ok()?;
            (s > 0.0 && dt > 0.0).then(|| {
                let g = p.geometry.model.gravity_m_s2;
                [
                    vx0,
                    vx0 * (pos[1] - wy) / s,
                    (pos[2] - wz + 0.5 * g * dt * dt) / dt,
                ]
            })
        });
        let v = guess
            .filter(|g| g.iter().all(|x| x.is_finite()))
            .unwrap_or([vx0, 0.0, 0.0]);
        let mut theta = Theta::zeros(lay.n);
        theta.as_mut_slice()[..3].copy_from_slice(&v);
        theta
    }

    /// Fits the parameters to the measurements.
    pub fn fit(&self, camera: &Camera, m: &Measurements) -> Result<LsqFit, PredictError> {
        let (fit, _) = self.solve(camera, m, None)?;
        Ok(fit)
    }

    /// The fit, started from `start` where it is given (a solution with the same
    /// parameters), else from [`Self::initial_guess`].
    fn solve(
        &self,
        camera: &Camera,
        m: &Measurements,
        start: Option<&Theta>,
    ) -> Result<(LsqFit, Theta), PredictError> {
        self.params.validate()?;
        let v0 = checked_inputs(m, LSQ_MIN_DETECTIONS)?;
        let lay = self.params.layout();
        let resid = |th: &Theta| self.residuals(camera, m, &lay, v0, th);
        let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
        let mut theta = match start.filter(|t| t.len() == lay.n) {
            Some(t) => t.clone(),
            None => self.initial_guess(camera, m, &lay, v0),
        };
        let mut r = resid(&theta)?;
        let mut c = cost(&r);
        let mut lambda = LM_LAMBDA_START;
        let mut converged = false;
        let mut iterations = 0;
        while iterations < self.params.max_iterations && !converged {
            iterations += 1;
            let j = Self::jacobian(&theta, resid)?;
            let a = j.transpose() * &j;
            let g = j.transpose() * DVector::from_column_slice(&r);
            loop {
                let damped = &a + lambda * DMatrix::from_diagonal(&a.diagonal());
                let step = damped.cholesky().map(|ch| -ch.solve(&g));
                let trial = step
                    .map(|s| (theta.clone() + &s, s))
                    .and_then(|(t, s)| resid(&t).ok().map(|rt| (s, t, cost(&rt), rt)));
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
        let j = Self::jacobian(&theta, resid)?;
        let cov = (j.transpose() * &j)
            .try_inverse()
            .filter(|c| c.iter().all(|x| x.is_finite()))
            .ok_or(PredictError::NoConvergence { iterations })?;
        let get = |i: Option<usize>| i.map_or(0.0, |i| theta[i]);
        let fit = LsqFit {
            velocity_m_s: Self::velocity(&theta),
            lift_m_s2: get(lay.lift),
            side_m_s2: get(lay.side),
            drag_rel: get(lay.drag),
            covariance: (0..lay.n)
                .map(|r| (0..lay.n).map(|c| cov[(r, c)]).collect())
                .collect(),
            cost: c,
            iterations,
        };
        Ok((fit, theta))
    }
}

impl LsqEstimator {
    /// `m` with the launch time anchored on the first barrier (`anchor_on_barrier`).
    fn anchored<'a>(&self, m: &Measurements<'a>) -> Measurements<'a> {
        match m.v0_m_s.filter(|v| v.is_finite() && *v > 0.0) {
            Some(v0) => self.params.geometry.anchored(m, v0),
            None => *m,
        }
    }
}

impl Estimator for LsqEstimator {
    fn name(&self) -> &'static str {
        "lsq"
    }

    fn moves_on_nominal_first(&self) -> bool {
        true
    }

    fn predict(&self, camera: &Camera, m: &Measurements) -> Result<Prediction, PredictError> {
        self.predict_again(camera, m, &mut Memo::default())
    }

    fn predict_again(
        &self,
        camera: &Camera,
        m: &Measurements,
        memo: &mut Memo,
    ) -> Result<Prediction, PredictError> {
        let m = &self.anchored(m);
        let start = memo
            .get::<LastFit>()
            .filter(|f| f.seen.continued_by(camera, m))
            .map(|f| &f.theta);
        let (fit, theta) = self.solve(camera, m, start)?;
        memo.keep(LastFit {
            seen: Seen::all_of(camera, m),
            theta: theta.clone(),
        });
        let lay = self.params.layout();
        let w = self.params.geometry.launch_point_m;
        let x_g = self.params.geometry.gripper_plane_x_m;
        let never = PredictError::NeverReachesGripper {
            distance_m: x_g - w[0],
            max_flight_s: MAX_FLIGHT_S,
        };
        let cross = |th: &Theta| {
            self.flight(&lay, th)
                .crossing(w, Self::velocity(th), x_g)
                .ok_or(never.clone())
        };
        let (y, z, dt_g) = cross(&theta)?;
        let g = Self::jacobian(&theta, |th| cross(th).map(|(y, z, _)| vec![y, z]))?;
        let cov = DMatrix::from_fn(lay.n, lay.n, |r, c| fit.covariance[r][c]);
        let s = &g * cov * g.transpose();
        let sigma_y = s[(0, 0)].max(0.0).sqrt();
        let sigma_z = s[(1, 1)].max(0.0).sqrt();
        let dts: Vec<f64> = m.detections.iter().map(|d| d.t_s - m.t_launch_s).collect();
        let positions = self
            .flight(&lay, &theta)
            .positions_at(w, Self::velocity(&theta), &dts)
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

/// The least-squares fit's last solution for a throw, where its next fit starts.
struct LastFit {
    seen: Seen,
    theta: Theta,
}
