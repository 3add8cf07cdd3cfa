//! An extended Kalman filter (`"ekf"`): updates at every frame, gives a covariance.
//!
//! - State: position, velocity, a vertical acceleration bias (the Magnus lift of a
//!   ball with topspin, which the drag model lacks) and the turbulent side acceleration
//!   across the flight, `x = (p, v, b, a_y, a_z)` in m, m/s, m/s^2.
//! - Prior at the launch time: the known launch point W (SD `launch_point_sigma_m`), v_x
//!   from the barrier speed carried back to the launch (the barriers read the mean v_x
//!   between the beams: eq. 2 under 1-D drag), v_y = v_z = 0 with SD
//!   `velocity_prior_sigma_m_s`, and the bias at 0 with SD `bias_sigma_m_s2`.
//! - Process: RK4 of 3-D drag and gravity plus `(0, a_y, b + a_z)` ([`Flight3d`])
//!   between frames, with a central-difference transition Jacobian. The turbulence is
//!   the world's kind of force, an Ornstein–Uhlenbeck (Singer) acceleration: `a_y`, `a_z`
//!   decay as `exp(-t / tau)` and are driven with variance `sigma_a^2 (1 - exp(-2 dt /
//!   tau))` per step, so the filter carries the side push it has seen on past the
//!   deadline, decaying (`turbulence_states`; off, the turbulence is white acceleration
//!   noise of density `2 sigma_a^2 tau` on y and z, the OU force's low-frequency limit).
//!   Along x it is always the white noise: the side force is across the flight.
//! - Measurement: the detection pixel through the calibrated camera (`Camera::project`,
//!   central-difference Jacobian), iterated (Gauss-Newton) `update_iterations` times.
//! - At the last detection the state and covariance are propagated to the gripper plane;
//!   the sigmas are the covariance of (y, z) in that plane, with the crossing-time
//!   uncertainty folded in (`dy_plane = dy - (v_y / v_x) dx`).

use catchbench_camera::Camera;
use nalgebra::{Point3, SMatrix, SVector, Vector3};

use crate::flight3d::{Flight3d, State};
use crate::geometry::Geometry;
use crate::lsq::DEFAULT_LIFT_SIGMA_M_S2;
use crate::model::MAX_FLIGHT_S;
use crate::paper::DEFAULT_PIXEL_SIGMA_PX;
use crate::{
    Estimator, Measurements, Memo, PixelObservation, PositionEstimate, PredictError, Prediction,
    Seen, check_finite, checked_inputs,
};

/// Detections the filter needs (as the other estimators: the prior alone says little).
pub const EKF_MIN_DETECTIONS: usize = 2;
/// Default SD of the launch point, m (the launch point is known to the device's
/// repeatability, about a millimetre).
pub const DEFAULT_LAUNCH_POINT_SIGMA_M: f64 = 1e-3;
/// Default prior SD of the launch v_y and v_z, m/s (uninformative for a 10 m/s throw).
pub const DEFAULT_VELOCITY_PRIOR_SIGMA_M_S: f64 = 5.0;
/// Default turbulence acceleration RMS, m/s^2 (the world's side-force coefficient RMS
/// 0.13 at Re 43 000, i.e. 10 m/s, times q A / m = 0.46 m/s^2).
pub const DEFAULT_TURBULENCE_ACCEL_SD_M_S2: f64 = 0.46;
/// Default turbulence correlation time, s (the world's OU process: 0.1 s).
pub const DEFAULT_TURBULENCE_CORRELATION_S: f64 = 0.1;
/// Default iterations of the measurement update (1: the plain EKF).
pub const DEFAULT_UPDATE_ITERATIONS: usize = 3;
/// Relative finite-difference step of the Jacobians.
const JACOBIAN_STEP: f64 = 1e-6;

/// Parameters of the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EkfParams {
    /// The set-up: the model, the launch point, the gripper plane, the barriers.
    pub geometry: Geometry,
    /// SD of the launch point, m.
    pub launch_point_sigma_m: f64,
    /// Detection noise (SD per pixel coordinate), px.
    pub pixel_sigma_px: f64,
    /// Prior SD of the launch v_y and v_z, m/s.
    pub velocity_prior_sigma_m_s: f64,
    /// Estimate the vertical acceleration bias (false: held at 0).
    pub estimate_bias: bool,
    /// Prior SD of the vertical acceleration bias, m/s^2.
    pub bias_sigma_m_s2: f64,
    /// Turbulence acceleration RMS per axis, m/s^2 (0: no process noise).
    pub turbulence_accel_sd_m_s2: f64,
    /// Turbulence correlation time, s.
    pub turbulence_correlation_s: f64,
    /// Carry the turbulent side acceleration (y, z) as filter states (Singer model);
    /// false: white acceleration noise.
    pub turbulence_states: bool,
    /// Gauss-Newton iterations of each measurement update (>= 1).
    pub update_iterations: usize,
}

impl Default for EkfParams {
    fn default() -> Self {
        Self {
            geometry: Geometry::default(),
            launch_point_sigma_m: DEFAULT_LAUNCH_POINT_SIGMA_M,
            pixel_sigma_px: DEFAULT_PIXEL_SIGMA_PX,
            velocity_prior_sigma_m_s: DEFAULT_VELOCITY_PRIOR_SIGMA_M_S,
            estimate_bias: true,
            bias_sigma_m_s2: DEFAULT_LIFT_SIGMA_M_S2,
            turbulence_accel_sd_m_s2: DEFAULT_TURBULENCE_ACCEL_SD_M_S2,
            turbulence_correlation_s: DEFAULT_TURBULENCE_CORRELATION_S,
            turbulence_states: true,
            update_iterations: DEFAULT_UPDATE_ITERATIONS,
        }
    }
}

impl EkfParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), PredictError> {
        self.geometry.validate()?;
        let positive = [
            ("launch_point_sigma_m", self.launch_point_sigma_m),
            ("pixel_sigma_px", self.pixel_sigma_px),
            ("velocity_prior_sigma_m_s", self.velocity_prior_sigma_m_s),
            ("bias_sigma_m_s2", self.bias_sigma_m_s2),
            ("turbulence_correlation_s", self.turbulence_correlation_s),
        ];
        if let Some((what, _)) = positive.iter().find(|(_, x)| !(x.is_finite() && *x > 0.0)) {
            return Err(PredictError::InvalidParameter { what });
        }
        if !(self.turbulence_accel_sd_m_s2.is_finite() && self.turbulence_accel_sd_m_s2 >= 0.0) {
            return Err(PredictError::InvalidParameter {
                what: "turbulence_accel_sd_m_s2",
            });
        }
        if self.update_iterations == 0 {
            return Err(PredictError::InvalidParameter {
                what: "update_iterations",
            });
        }
        Ok(())
    }
}

/// Filter state `(p, v, b, a_y, a_z)`.
type X = SVector<f64, N>;
/// Its covariance.
type P = SMatrix<f64, N, N>;
/// The state's dimension.
const N: usize = 9;
/// Longest sub-step over which the decaying side acceleration is held constant, s.
const TURBULENCE_SUBSTEP_S: f64 = 0.005;

/// The extended Kalman filter (`"ekf"`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EkfEstimator {
    /// Its parameters.
    pub params: EkfParams,
}

impl EkfEstimator {
    /// The filter with these parameters.
    pub fn new(params: EkfParams) -> Self {
        Self { params }
    }

    fn flight(&self, extra: [f64; 3]) -> Flight3d {
        Flight3d {
            k_over_m: self.params.geometry.model.k_over_m(),
            gravity_m_s2: self.params.geometry.model.gravity_m_s2,
            extra_accel_m_s2: extra,
            rk4_step_s: self.params.geometry.rk4_step_s,
        }
    }

    fn split(x: &X) -> State {
        (
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        )
    }

    fn join((p, v): &State, rest: &[f64; 3]) -> X {
        X::from_column_slice(&[p.x, p.y, p.z, v.x, v.y, v.z, rest[0], rest[1], rest[2]])
    }

    /// The state `dt` later: the side acceleration decays with the correlation time,
    /// held at its mid-value over sub-steps of at most [`TURBULENCE_SUBSTEP_S`].
    fn propagate(&self, x: &X, dt: f64) -> X {
        let tau = self.params.turbulence_correlation_s;
        let (b, mut ay, mut az) = (x[6], x[7], x[8]);
        if dt <= 0.0 {
            return *x;
        }
        let mut s = Self::split(x);
        let n = (dt / TURBULENCE_SUBSTEP_S).ceil().max(1.0);
        let h = dt / n;
        let (mid, end) = ((-0.5 * h / tau).exp(), (-h / tau).exp());
        for _ in 0..n as u64 {
            s = self.flight([0.0, ay * mid, b + az * mid]).propagate(&s, h);
            ay *= end;
            az *= end;
        }
        Self::join(&s, &[b, ay, az])
    }

    /// The time from `x` until the centre reaches the plane x = `x_plane`, s.
    fn time_to_plane(&self, x: &X, x_plane: f64) -> Option<f64> {
        // A first guess with the side acceleration held, then Newton on the decaying one.
        let (_, mut dt) = self
            .flight([0.0, x[7], x[6] + x[8]])
            .crossing_state(&Self::split(x), x_plane)?;
        for _ in 0..4 {
            let xc = self.propagate(x, dt);
            if !(xc[3].is_finite() && xc[3] > 0.0) {
                return None;
            }
            let err = xc[0] - x_plane;
            dt -= err / xc[3];
            if err.abs() < 1e-9 {
                break;
            }
        }
        (dt.is_finite() && dt >= 0.0).then_some(dt)
    }

    /// Central-difference transition Jacobian over `dt`.
    fn transition(&self, x: &X, dt: f64) -> P {
        let mut f = P::zeros();
        for i in 0..N {
            let h = JACOBIAN_STEP * x[i].abs().max(1.0);
            let mut xp = *x;
            xp[i] += h;
            let mut xm = *x;
            xm[i] -= h;
            let col = (self.propagate(&xp, dt) - self.propagate(&xm, dt)) / (2.0 * h);
            f.set_column(i, &col);
        }
        f
    }

    /// Process noise over `dt`: white acceleration of density `2 sigma_a^2 tau` along x
    /// (and along y and z without `turbulence_states`); with them, the OU drive of
    /// `a_y`, `a_z`, `sigma_a^2 (1 - exp(-2 dt / tau))`.
    fn process_noise(&self, dt: f64) -> P {
        let sa = self.params.turbulence_accel_sd_m_s2;
        let tau = self.params.turbulence_correlation_s;
        let q = 2.0 * sa * sa * tau;
        let mut m = P::zeros();
        let white_axes = if self.params.turbulence_states { 1 } else { 3 };
        for a in 0..white_axes {
            m[(a, a)] = q * dt.powi(3) / 3.0;
            m[(a, a + 3)] = q * dt * dt / 2.0;
            m[(a + 3, a)] = q * dt * dt / 2.0;
            m[(a + 3, a + 3)] = q * dt;
        }
        if self.params.turbulence_states {
            let drive = sa * sa * (1.0 - (-2.0 * dt / tau).exp());
            m[(7, 7)] = drive;
            m[(8, 8)] = drive;
        }
        m
    }

    fn predict_step(&self, x: &X, p: &P, dt: f64) -> (X, P) {
        if dt <= 0.0 {
            return (*x, *p);
        }
        let f = self.transition(x, dt);
        let pn = f * p * f.transpose() + self.process_noise(dt);
        (self.propagate(x, dt), 0.5 * (pn + pn.transpose()))
    }

    fn project(camera: &Camera, x: &X) -> Result<[f64; 2], PredictError> {
        camera
            .project(&Point3::new(x[0], x[1], x[2]))
            .map_err(|_| PredictError::BehindCamera { lambda: 0.0 })
    }

    /// Iterated EKF update with one pixel.
    fn update(&self, camera: &Camera, x: &X, p: &P, uv: [f64; 2]) -> Result<(X, P), PredictError> {
        let s2 = self.params.pixel_sigma_px.powi(2);
        let r = SMatrix::<f64, 2, 2>::identity() * s2;
        let z = SVector::<f64, 2>::new(uv[0], uv[1]);
        let mut xi = *x;
        let mut gain = SMatrix::<f64, N, 2>::zeros();
        let mut hm = SMatrix::<f64, 2, N>::zeros();
        for _ in 0..self.params.update_iterations {
            let h0 = Self::project(camera, &xi)?;
            for i in 0..3 {
                let h = JACOBIAN_STEP * xi[i].abs().max(1.0);
                let mut xp = xi;
                xp[i] += h;
                let mut xm = xi;
                xm[i] -= h;
                let (a, b) = (Self::project(camera, &xp)?, Self::project(camera, &xm)?);
                hm[(0, i)] = (a[0] - b[0]) / (2.0 * h);
                hm[(1, i)] = (a[1] - b[1]) / (2.0 * h);
            }
            let s = hm * p * hm.transpose() + r;
            let s_inv = s
                .try_inverse()
                .ok_or(PredictError::NonFinite { what: "innovation" })?;
            gain = p * hm.transpose() * s_inv;
            let innov = z - SVector::<f64, 2>::new(h0[0], h0[1]) - hm * (x - xi);
            xi = x + gain * innov;
        }
        // Joseph form keeps the covariance symmetric and positive.
        let ikh = P::identity() - gain * hm;
        let pn = ikh * p * ikh.transpose() + gain * r * gain.transpose();
        Ok((xi, 0.5 * (pn + pn.transpose())))
    }

    /// The launch v_x from the barrier speed, and its SD.
    fn launch_vx(&self, v0: f64) -> (f64, f64) {
        let g = &self.params.geometry;
        let vx = g.launch_vx(v0);
        if g.v0_is_barrier_mean {
            (vx, g.v0_sigma_m_s * vx / v0)
        } else {
            (vx, g.v0_sigma_m_s)
        }
    }

    /// The prior at the launch.
    fn prior(&self, v0: f64) -> (X, P) {
        let pr = &self.params;
        let [wx, wy, wz] = pr.geometry.launch_point_m;
        let (vx, svx) = self.launch_vx(v0);
        let x = X::from_column_slice(&[wx, wy, wz, vx, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let sp = pr.launch_point_sigma_m.powi(2);
        let sv = pr.velocity_prior_sigma_m_s.powi(2);
        let sb = if pr.estimate_bias {
            pr.bias_sigma_m_s2.powi(2)
        } else {
            0.0
        };
        // The side acceleration starts from its stationary spread.
        let sa = if pr.turbulence_states {
            pr.turbulence_accel_sd_m_s2.powi(2)
        } else {
            0.0
        };
        let p = P::from_diagonal(&X::from_column_slice(&[
            sp,
            sp,
            sp,
            svx * svx,
            sv,
            sv,
            sb,
            sa,
            sa,
        ]));
        (x, p)
    }
}

impl Estimator for EkfEstimator {
    fn name(&self) -> &'static str {
        "ekf"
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
        self.params.validate()?;
        let v0 = checked_inputs(m, EKF_MIN_DETECTIONS)?;
        let m = &self.params.geometry.anchored(m, v0);
        let carried = memo
            .get::<Filtered>()
            .filter(|f| f.seen.continued_by(camera, m));
        let mut f = match carried {
            Some(f) => f.clone(),
            None => Filtered::prior(self, camera, m, v0),
        };
        for d in &m.detections[f.seen.len()..] {
            f.update(self, camera, d)?;
        }
        let prediction = self.crossing(&f);
        memo.keep(f);
        prediction
    }
}

/// The filter after the detections it has seen, from the prior at the launch: what the
/// EKF carries from one prediction of a throw to the next.
#[derive(Clone)]
struct Filtered {
    seen: Seen,
    x: X,
    p: P,
    /// The time of the state, s.
    t_s: f64,
    positions: Vec<PositionEstimate>,
}

impl Filtered {
    fn prior(ekf: &EkfEstimator, camera: &Camera, m: &Measurements, v0: f64) -> Self {
        let (x, p) = ekf.prior(v0);
        Self {
            seen: Seen::throw_of(camera, m),
            x,
            p,
            t_s: m.t_launch_s,
            positions: Vec::with_capacity(m.detections.len()),
        }
    }

    /// The filter after one more detection.
    fn update(
        &mut self,
        ekf: &EkfEstimator,
        camera: &Camera,
        d: &PixelObservation,
    ) -> Result<(), PredictError> {
        let (x, p) = ekf.predict_step(&self.x, &self.p, d.t_s - self.t_s);
        self.t_s = d.t_s;
        let (x, p) = ekf.update(camera, &x, &p, [d.u_px, d.v_px])?;
        if !(x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite())) {
            return Err(PredictError::NonFinite {
                what: "filter state",
            });
        }
        (self.x, self.p) = (x, p);
        self.seen.push(*d);
        self.positions.push(PositionEstimate {
            t_s: d.t_s,
            p_m: [x[0], x[1], x[2]],
        });
        Ok(())
    }
}

impl EkfEstimator {
    /// The crossing of the gripper plane that the filter `f` predicts.
    fn crossing(&self, f: &Filtered) -> Result<Prediction, PredictError> {
        let (x, p, t) = (&f.x, &f.p, f.t_s);
        let x_g = self.params.geometry.gripper_plane_x_m;
        let never = PredictError::NeverReachesGripper {
            distance_m: x_g - self.params.geometry.launch_point_m[0],
            max_flight_s: MAX_FLIGHT_S,
        };
        let dt_c = self.time_to_plane(x, x_g).ok_or(never)?;
        let (xc, pc) = self.predict_step(x, p, dt_c);
        if !(xc[3].is_finite() && xc[3] > 0.0) {
            return Err(PredictError::NonFinite {
                what: "crossing velocity",
            });
        }
        let mut hp = SMatrix::<f64, 2, N>::zeros();
        hp[(0, 0)] = -xc[4] / xc[3];
        hp[(0, 1)] = 1.0;
        hp[(1, 0)] = -xc[5] / xc[3];
        hp[(1, 2)] = 1.0;
        let s = hp * pc * hp.transpose();
        let (y, z) = (xc[1], xc[2]);
        let sigma_y = s[(0, 0)].max(0.0).sqrt();
        let sigma_z = s[(1, 1)].max(0.0).sqrt();
        let t_g = t + dt_c;
        check_finite(&[y, z, t_g, sigma_y, sigma_z], "prediction")?;
        Ok(Prediction {
            y_m: y,
            z_m: z,
            t_g_s: t_g,
            sigma_y_m: sigma_y,
            sigma_z_m: sigma_z,
            positions: f.positions.clone(),
        })
    }
}
