//! Full 3-D flight by fixed-step RK4: quadratic drag, gravity and a constant acceleration
//! offset (the fitted Magnus lift and side force of [`crate::LsqEstimator`] and the bias
//! state of [`crate::EkfEstimator`]).
//!
//! `a = -(k/m) |v| v - g e_z + a_extra`. With `a_extra = 0` this is [`crate::Drag3d`].

use nalgebra::Vector3;

use crate::model::MAX_FLIGHT_S;

/// Newton iterations allowed when locating a plane crossing inside a step.
const CROSSING_MAX_ITERATIONS: usize = 50;
/// Tolerance on x when locating a crossing, m.
const CROSSING_TOLERANCE_M: f64 = 1e-12;

/// Position and velocity, m and m/s.
pub(crate) type State = (Vector3<f64>, Vector3<f64>);

/// The 3-D flight integrator with a constant acceleration offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flight3d {
    /// k / m (eq. 4 over the mass), 1/m.
    pub k_over_m: f64,
    /// g, m/s^2.
    pub gravity_m_s2: f64,
    /// Constant acceleration added to drag and gravity (world axes), m/s^2.
    pub extra_accel_m_s2: [f64; 3],
    /// RK4 step, s.
    pub rk4_step_s: f64,
}

impl Flight3d {
    fn accel(&self, v: &Vector3<f64>) -> Vector3<f64> {
        -self.k_over_m * v.norm() * v - Vector3::new(0.0, 0.0, self.gravity_m_s2)
            + Vector3::from(self.extra_accel_m_s2)
    }

    /// One RK4 step of length `h` (any sign).
    pub(crate) fn step(&self, (p, v): &State, h: f64) -> State {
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

    /// The state `dt_s` (>= 0) later: full steps, then one partial step.
    pub(crate) fn propagate(&self, state: &State, dt_s: f64) -> State {
        let h = self.rk4_step_s;
        let full = (dt_s.max(0.0) / h).floor();
        let mut s = *state;
        for _ in 0..full as u64 {
            s = self.step(&s, h);
        }
        let rest = dt_s - h * full;
        if rest > 0.0 { self.step(&s, rest) } else { s }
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

    /// The state where the trajectory from `state` crosses the plane x = `x_plane`, and
    /// the time to it, s; `None` within [`MAX_FLIGHT_S`].
    pub(crate) fn crossing_state(&self, state: &State, x_plane: f64) -> Option<(State, f64)> {
        let h = self.rk4_step_s;
        let mut state = *state;
        if state.0.x >= x_plane {
            return (state.0.x == x_plane).then_some((state, 0.0));
        }
        let max_steps = (MAX_FLIGHT_S / h).ceil() as u64;
        for i in 0..max_steps {
            let next = self.step(&state, h);
            if !next.0.x.is_finite() {
                return None;
            }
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
                return Some((self.step(&state, tau), i as f64 * h + tau));
            }
            state = next;
        }
        None
    }

    /// Where and when (after launch) the trajectory crosses the plane x = `x_plane`:
    /// `(y, z, dt)`, or `None` within [`MAX_FLIGHT_S`].
    pub fn crossing(&self, p0: [f64; 3], v0: [f64; 3], x_plane: f64) -> Option<(f64, f64, f64)> {
        self.crossing_state(&(Vector3::from(p0), Vector3::from(v0)), x_plane)
            .map(|((p, _), dt)| (p.y, p.z, dt))
    }

    /// What the light barriers of eq. 2 would read: `(x2 - x1) / (t2 - t1)` with `t_i`
    /// the times the centre reaches x = `x1_m`, `x2_m` (`x1 < x2`), m/s; the mean of v_x
    /// over the distance between them.
    pub fn barrier_speed(&self, p0: [f64; 3], v0: [f64; 3], x1_m: f64, x2_m: f64) -> Option<f64> {
        let (_, _, t1) = self.crossing(p0, v0, x1_m)?;
        let (_, _, t2) = self.crossing(p0, v0, x2_m)?;
        (t2 > t1).then(|| (x2_m - x1_m) / (t2 - t1))
    }
}
