//! One flight through the rapier world, from release to the gate.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Ground-truth state of the object at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Sim time, s.
    pub t_s: f64,
    /// Centre position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Acceleration, m/s^2 (used for in-step interpolation).
    pub acceleration_m_s2: [f64; 3],
    /// Orientation as a unit quaternion (x, y, z, w).
    pub rotation_xyzw: [f64; 4],
    /// Angular velocity, rad/s.
    pub angvel_rad_s: [f64; 3],
}

/// Where and when the centre crossed the gate plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GatePass {
    /// Crossing time, s.
    pub t_s: f64,
    /// Centre position at the crossing, m.
    pub position_m: [f64; 3],
    /// Velocity at the crossing, m/s.
    pub velocity_m_s: [f64; 3],
}

/// How a flight ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    /// It crossed the gate plane (and was followed a little further).
    PassedGate,
    /// It touched the floor before the gate.
    Landed,
    /// The time limit passed.
    TimedOut,
}

/// A simulated flight: states at every physics step and the gate passage.
#[derive(Clone, Debug, PartialEq)]
pub struct Flight {
    states: Vec<State>,
    gate: Option<GatePass>,
    termination: Termination,
    /// The flown object's radius (a sphere's; a cylinder's face), m.
    object_radius_m: f64,
}

impl Flight {
    pub(crate) fn from_parts(
        states: Vec<State>,
        gate: Option<GatePass>,
        termination: Termination,
        object_radius_m: f64,
    ) -> Self {
        Self {
            states,
            gate,
            termination,
            object_radius_m,
        }
    }

    /// The flown object's radius, m: what a camera sees of it (a throw of a ball set
    /// flies its own ball, whatever the nominal object).
    pub fn object_radius_m(&self) -> f64 {
        self.object_radius_m
    }

    /// States at every physics step, release first.
    pub fn states(&self) -> &[State] {
        &self.states
    }

    /// The gate passage, if any.
    pub fn gate(&self) -> Option<GatePass> {
        self.gate
    }

    /// How the flight ended.
    pub fn termination(&self) -> Termination {
        self.termination
    }

    /// The state at any time, by cubic Hermite interpolation between steps (positions),
    /// linear interpolation of velocity, and slerp of orientation. Clamped to the
    /// simulated interval.
    pub fn state_at(&self, t_s: f64) -> State {
        let Some(first) = self.states.first() else {
            return zero_state(t_s);
        };
        if t_s <= first.t_s {
            return *first;
        }
        let h = self
            .states
            .get(1)
            .map_or(1.0, |s| s.t_s - first.t_s)
            .max(f64::MIN_POSITIVE);
        let i = (((t_s - first.t_s) / h).floor() as usize).min(self.states.len().saturating_sub(2));
        let (Some(a), Some(b)) = (self.states.get(i), self.states.get(i + 1)) else {
            return *self.states.last().unwrap_or(first);
        };
        if t_s >= b.t_s && i + 2 >= self.states.len() {
            return *b;
        }
        interpolate(a, b, t_s)
    }
}

fn zero_state(t_s: f64) -> State {
    State {
        t_s,
        position_m: [0.0; 3],
        velocity_m_s: [0.0; 3],
        acceleration_m_s2: [0.0; 3],
        rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        angvel_rad_s: [0.0; 3],
    }
}

/// Cubic Hermite interpolation of position (with the end velocities), linear of
/// velocity and acceleration, slerp of orientation.
// Index loops over the three axes read five arrays at once; iterators would obscure it.
#[allow(clippy::needless_range_loop)]
fn interpolate(a: &State, b: &State, t_s: f64) -> State {
    let h = b.t_s - a.t_s;
    let s = ((t_s - a.t_s) / h).clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    let mut p = [0.0; 3];
    let mut v = [0.0; 3];
    let mut acc = [0.0; 3];
    for k in 0..3 {
        p[k] = h00 * a.position_m[k]
            + h10 * h * a.velocity_m_s[k]
            + h01 * b.position_m[k]
            + h11 * h * b.velocity_m_s[k];
        // Velocity from the derivative of the Hermite polynomial.
        let dh00 = (6.0 * s2 - 6.0 * s) / h;
        let dh10 = 3.0 * s2 - 4.0 * s + 1.0;
        let dh01 = (-6.0 * s2 + 6.0 * s) / h;
        let dh11 = 3.0 * s2 - 2.0 * s;
        v[k] = dh00 * a.position_m[k]
            + dh10 * a.velocity_m_s[k]
            + dh01 * b.position_m[k]
            + dh11 * b.velocity_m_s[k];
        acc[k] = a.acceleration_m_s2[k] + s * (b.acceleration_m_s2[k] - a.acceleration_m_s2[k]);
    }
    let qa = quat(a.rotation_xyzw);
    let qb = quat(b.rotation_xyzw);
    let q = qa.try_slerp(&qb, s, 1e-12).unwrap_or(qa);
    let mut w = [0.0; 3];
    for k in 0..3 {
        w[k] = a.angvel_rad_s[k] + s * (b.angvel_rad_s[k] - a.angvel_rad_s[k]);
    }
    State {
        t_s,
        position_m: p,
        velocity_m_s: v,
        acceleration_m_s2: acc,
        rotation_xyzw: [q.i, q.j, q.k, q.w],
        angvel_rad_s: w,
    }
}

fn quat(xyzw: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]))
}

// Conversions at the one boundary between nalgebra (ours) and glam (rapier 0.36).
pub(crate) fn to_glam(v: &Vector3<f64>) -> rapier3d_f64::math::Vector {
    rapier3d_f64::math::Vector::new(v.x, v.y, v.z)
}
pub(crate) fn from_glam(v: rapier3d_f64::math::Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Locates the gate crossing within a step by bisection on the Hermite interpolant.
pub(crate) fn gate_crossing(a: &State, b: &State, gate_x_m: f64) -> GatePass {
    let (mut lo, mut hi) = (a.t_s, b.t_s);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if interpolate(a, b, mid).position_m[0] < gate_x_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = interpolate(a, b, 0.5 * (lo + hi));
    GatePass {
        t_s: s.t_s,
        position_m: s.position_m,
        velocity_m_s: s.velocity_m_s,
    }
}
