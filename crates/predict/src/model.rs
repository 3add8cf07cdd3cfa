//! The paper's flight model: eq. 3 along X, eq. 13 along Z, integrated by fixed-step RK4.

use crate::{PredictError, first_problem};

/// The paper's air density, as printed (Section IV-C: "1.294 kg/m^3 at 20 C"); real air
/// at 20 C is about 1.204 kg/m^3. The mismatch is deliberate (docs/paper-readings.md).
pub const PAPER_AIR_DENSITY_KG_M3: f64 = 1.294;
/// Default tennis-ball drag coefficient (docs/paper-readings.md: published values 0.51-0.7).
pub const DEFAULT_DRAG_COEFFICIENT: f64 = 0.55;
/// Tennis-ball mass (Table I: 56 g), kg.
pub const TENNIS_BALL_MASS_KG: f64 = 0.056;
/// Tennis-ball radius (Section IV-B: 32.5 mm), m.
pub const TENNIS_BALL_RADIUS_M: f64 = 0.0325;
/// Acceleration of gravity, m/s^2.
pub const GRAVITY_M_S2: f64 = 9.81;
/// Default RK4 step, s (5 ms: against the closed form of eq. 3 the error is below 2e-12 m
/// over a 0.5 s flight, and a 100x finer step agrees to 1e-9 m).
pub const DEFAULT_RK4_STEP_S: f64 = 5e-3;
/// Longest flight integrated when searching for a plane crossing, s.
pub const MAX_FLIGHT_S: f64 = 10.0;
/// Tolerance on distance when locating a crossing inside an RK4 step, m.
const CROSSING_TOLERANCE_M: f64 = 1e-12;
/// Newton iterations allowed when locating a crossing inside an RK4 step.
const CROSSING_MAX_ITERATIONS: usize = 50;

/// Aerodynamic and inertial parameters of the thrown object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightModel {
    /// Mass m, kg.
    pub mass_kg: f64,
    /// Drag coefficient c_w (eq. 4).
    pub drag_coefficient: f64,
    /// Air density rho (eq. 4), kg/m^3.
    pub air_density_kg_m3: f64,
    /// Frontal area A (eq. 4), m^2.
    pub frontal_area_m2: f64,
    /// Acceleration of gravity g (eq. 13), m/s^2.
    pub gravity_m_s2: f64,
}

impl Default for FlightModel {
    /// The paper's predictor for a tennis ball: see [`FlightModel::paper_tennis_ball`].
    fn default() -> Self {
        Self::paper_tennis_ball()
    }
}

impl FlightModel {
    /// The paper's predictor for the tennis ball: m = 56 g, r = 32.5 mm, rho = 1.294
    /// (as printed), c_w = 0.55 (docs/paper-readings.md), g = 9.81.
    pub fn paper_tennis_ball() -> Self {
        Self {
            mass_kg: TENNIS_BALL_MASS_KG,
            drag_coefficient: DEFAULT_DRAG_COEFFICIENT,
            air_density_kg_m3: PAPER_AIR_DENSITY_KG_M3,
            frontal_area_m2: std::f64::consts::PI * TENNIS_BALL_RADIUS_M * TENNIS_BALL_RADIUS_M,
            gravity_m_s2: GRAVITY_M_S2,
        }
    }

    /// k = c_w rho A / 2 (eq. 4), kg/m.
    pub fn k(&self) -> f64 {
        self.drag_coefficient * self.air_density_kg_m3 * self.frontal_area_m2 / 2.0
    }

    /// k / m, 1/m.
    pub fn k_over_m(&self) -> f64 {
        self.k() / self.mass_kg
    }

    /// Checks the parameters are finite, the mass positive and the rest non-negative:
    /// the first of [`FlightModel::problems`].
    pub fn validate(&self) -> Result<(), PredictError> {
        first_problem(self.problems())
    }

    /// What the estimators refuse of the model, each a [`PredictError::InvalidParameter`]
    /// naming its field; none when it can be integrated.
    pub fn problems(&self) -> Vec<PredictError> {
        let checks = [
            ("mass_kg", self.mass_kg.is_finite() && self.mass_kg > 0.0),
            (
                "drag_coefficient",
                self.drag_coefficient.is_finite() && self.drag_coefficient >= 0.0,
            ),
            (
                "air_density_kg_m3",
                self.air_density_kg_m3.is_finite() && self.air_density_kg_m3 >= 0.0,
            ),
            (
                "frontal_area_m2",
                self.frontal_area_m2.is_finite() && self.frontal_area_m2 >= 0.0,
            ),
            ("gravity_m_s2", self.gravity_m_s2.is_finite()),
        ];
        checks
            .into_iter()
            .filter(|&(_, ok)| !ok)
            .map(|(what, _)| PredictError::InvalidParameter { what })
            .collect()
    }
}

/// Fixed-step RK4 integrators of the paper's decoupled model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperFlight {
    /// The object and the air.
    pub model: FlightModel,
    /// RK4 step, s.
    pub rk4_step_s: f64,
}

/// One RK4 step of length `h` for a 2-state system `(p, v)` with `p' = v`, `v' = f(v)`.
fn rk4_pv(p: f64, v: f64, h: f64, f: impl Fn(f64) -> f64) -> (f64, f64) {
    let k1v = f(v);
    let k1p = v;
    let v2 = v + 0.5 * h * k1v;
    let k2v = f(v2);
    let k2p = v2;
    let v3 = v + 0.5 * h * k2v;
    let k3v = f(v3);
    let k3p = v3;
    let v4 = v + h * k3v;
    let k4v = f(v4);
    let k4p = v4;
    (
        p + h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p),
        v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )
}

/// Integrates `(p, v)` over `dt` (either sign) with steps of `h` and one partial last step.
fn integrate_pv(p: f64, v: f64, dt: f64, h: f64, f: impl Fn(f64) -> f64 + Copy) -> (f64, f64) {
    if dt == 0.0 || !dt.is_finite() {
        return (p, v);
    }
    let sign = dt.signum();
    // Full steps on the grid t0 + i h, then one partial step (possibly of a rounding-sized
    // negative length) to land on dt exactly.
    let full = (dt.abs() / h).floor();
    let n = full as u64;
    let (mut p, mut v) = (p, v);
    for _ in 0..n {
        (p, v) = rk4_pv(p, v, sign * h, f);
    }
    let rest = dt - sign * h * full;
    if rest != 0.0 {
        (p, v) = rk4_pv(p, v, rest, f);
    }
    (p, v)
}

impl PaperFlight {
    /// The paper's model with its step.
    pub fn new(model: FlightModel, rk4_step_s: f64) -> Self {
        Self { model, rk4_step_s }
    }

    /// Checks the model and the step: the first of [`PaperFlight::problems`].
    pub fn validate(&self) -> Result<(), PredictError> {
        first_problem(self.problems())
    }

    /// What the integrators refuse: the model's problems, then the step's.
    pub fn problems(&self) -> Vec<PredictError> {
        let mut out = self.model.problems();
        if !(self.rk4_step_s.is_finite() && self.rk4_step_s > 0.0) {
            out.push(PredictError::InvalidParameter { what: "rk4_step_s" });
        }
        out
    }

    fn x_accel(&self) -> impl Fn(f64) -> f64 + Copy {
        let c = self.model.k_over_m();
        move |v| -c * v * v
    }

    fn z_accel(&self) -> impl Fn(f64) -> f64 + Copy {
        let c = self.model.k_over_m();
        let g = self.model.gravity_m_s2;
        // Eq. 13 with r = -1 while rising and +1 while falling: drag opposes the motion.
        move |v| -c * v * v.abs() - g
    }

    /// Eq. 3: flight distance s (m) and speed v_x (m/s) `dt` seconds after launch at `v0`.
    pub fn distance_at(&self, v0_m_s: f64, dt_s: f64) -> (f64, f64) {
        integrate_pv(0.0, v0_m_s, dt_s, self.rk4_step_s, self.x_accel())
    }

    /// Eq. 3 inverted: the time after launch at which the flight distance reaches
    /// `s_target_m`, or `None` if it is negative, the speed is not positive, or it is not
    /// reached within [`MAX_FLIGHT_S`].
    ///
    /// Steps are taken on the same grid as [`PaperFlight::distance_at`]; inside the step
    /// that passes the target, the length of a partial RK4 step is solved for by Newton's
    /// method, so `distance_at(time_to_distance(s))` returns `s` to 1e-12 m.
    pub fn time_to_distance(&self, v0_m_s: f64, s_target_m: f64) -> Option<f64> {
        if !(v0_m_s.is_finite() && v0_m_s > 0.0 && s_target_m.is_finite() && s_target_m >= 0.0) {
            return None;
        }
        if s_target_m == 0.0 {
            return Some(0.0);
        }
        let h = self.rk4_step_s;
        let f = self.x_accel();
        let (mut s, mut v) = (0.0, v0_m_s);
        let max_steps = (MAX_FLIGHT_S / h).ceil() as u64;
        for i in 0..max_steps {
            let (s1, v1) = rk4_pv(s, v, h, f);
            if s1 >= s_target_m {
                let tau = solve_partial_step(s, v, h, s_target_m, f)?;
                return Some(i as f64 * h + tau);
            }
            (s, v) = (s1, v1);
        }
        None
    }

    /// Eq. 13: vertical position (m) and velocity (m/s) at `t1_s`, from `(z0, vz0)` at `t0_s`.
    pub fn vertical_at(&self, z0_m: f64, vz0_m_s: f64, t0_s: f64, t1_s: f64) -> (f64, f64) {
        integrate_pv(z0_m, vz0_m_s, t1_s - t0_s, self.rk4_step_s, self.z_accel())
    }
}

/// Solves for `tau` in `[0, h]` with a partial RK4 step of length `tau` from `(s, v)`
/// landing on `target` (the step of length `h` is known to reach it).
pub(crate) fn solve_partial_step(
    s: f64,
    v: f64,
    h: f64,
    target: f64,
    f: impl Fn(f64) -> f64 + Copy,
) -> Option<f64> {
    let mut tau = if v > 0.0 {
        ((target - s) / v).clamp(0.0, h)
    } else {
        h / 2.0
    };
    for _ in 0..CROSSING_MAX_ITERATIONS {
        let (st, vt) = rk4_pv(s, v, tau, f);
        let err = st - target;
        if err.abs() < CROSSING_TOLERANCE_M {
            return Some(tau);
        }
        if !(vt.is_finite() && vt > 0.0) {
            return None;
        }
        tau = (tau - err / vt).clamp(0.0, h);
    }
    tau.is_finite().then_some(tau)
}
