//! One flight through the rapier world, from release to the gate.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::Rng;
use rapier3d_f64::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder};

use crate::PhysicsError;
use crate::air::{AirModel, Turbulence, drag_force};

/// Everything the world needs for one flight (already drawn for this throw).
#[derive(Clone, Debug, PartialEq)]
pub struct FlightParams {
    /// Gravitational acceleration (along -Z), m/s^2.
    pub gravity_m_s2: f64,
    /// Physics step, s.
    pub dt_s: f64,
    /// Flight time after which the simulation stops regardless, s.
    pub max_flight_s: f64,
    /// Object mass, kg.
    pub mass_kg: f64,
    /// Object radius, m.
    pub radius_m: f64,
    /// Drag of this throw (c_w already scattered).
    pub air: AirModel,
    /// Whether drag acts at all.
    pub drag: bool,
    /// Turbulent side force: (coefficient RMS, correlation time s), or none.
    pub turbulence: Option<(f64, f64)>,
    /// Release position, m.
    pub release_point_m: [f64; 3],
    /// Release time on the sim clock, s.
    pub release_time_s: f64,
    /// Velocity at release, m/s.
    pub launch_velocity_m_s: [f64; 3],
    /// Angular velocity at release, rad/s.
    pub launch_spin_rad_s: [f64; 3],
    /// X of the gate plane, m.
    pub gate_x_m: f64,
    /// Height of the floor, m (the flight ends when the object touches it).
    pub floor_z_m: f64,
    /// Time simulated after the gate passage (for records), s.
    pub after_gate_s: f64,
}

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
}

impl Flight {
    pub(crate) fn from_parts(
        states: Vec<State>,
        gate: Option<GatePass>,
        termination: Termination,
    ) -> Self {
        Self {
            states,
            gate,
            termination,
        }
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

fn check(p: &FlightParams) -> Result<(), PhysicsError> {
    let bad = |name, reason: &str| {
        Err(PhysicsError::InvalidParameter {
            name,
            reason: reason.to_owned(),
        })
    };
    if !(p.dt_s.is_finite() && p.dt_s > 0.0) {
        return bad("dt_s", "must be a positive number");
    }
    if !(p.mass_kg.is_finite() && p.mass_kg > 0.0) {
        return bad("mass_kg", "must be a positive number");
    }
    if !(p.radius_m.is_finite() && p.radius_m > 0.0) {
        return bad("radius_m", "must be a positive number");
    }
    if !(p.max_flight_s.is_finite() && p.max_flight_s > 0.0) {
        return bad("max_flight_s", "must be a positive number");
    }
    if p.launch_velocity_m_s.iter().any(|v| !v.is_finite()) {
        return bad("launch_velocity_m_s", "must be finite");
    }
    Ok(())
}

/// Simulates one flight in a rapier world.
///
/// `rng` drives the turbulence only; every other random draw of the throw is made by
/// the caller before (the launch), so that switching turbulence off leaves the other
/// draws unchanged.
pub fn simulate_flight<R: Rng + ?Sized>(
    p: &FlightParams,
    rng: &mut R,
) -> Result<Flight, PhysicsError> {
    check(p)?;
    let h = p.dt_s;
    let gravity = Vector3::new(0.0, 0.0, -p.gravity_m_s2);
    let mut world = PhysicsWorld::new();
    world.gravity = to_glam(&gravity);
    world.integration_parameters.dt = h;
    // Free flight, no contacts: one substep keeps rapier's integrator plain symplectic
    // Euler at step h (its default 4 substeps would integrate at h/4 with the force
    // held constant over the step).
    world.integration_parameters.num_solver_iterations = 1;

    let x0 = Vector3::from(p.release_point_m);
    let v0 = Vector3::from(p.launch_velocity_m_s);
    let mut turbulence = p
        .turbulence
        .map(|(rms, tau)| Turbulence::new(rms, tau, rng));
    let force_at = |v: &Vector3<f64>, turb: &Option<Turbulence>| -> Vector3<f64> {
        let mut f = Vector3::zeros();
        if p.drag {
            f += drag_force(&p.air, v);
        }
        if let Some(t) = turb {
            f += t.force(&p.air, v);
        }
        f
    };
    let mut a_n = gravity + force_at(&v0, &turbulence) / p.mass_kg;
    // Leapfrog start: rapier's stored velocity is the half-step velocity v_{n-1/2}.
    let v_half = v0 - a_n * (0.5 * h);
    let body = RigidBodyBuilder::dynamic()
        .translation(to_glam(&x0))
        .linvel(to_glam(&v_half))
        .angvel(to_glam(&Vector3::from(p.launch_spin_rad_s)))
        .can_sleep(false)
        .build();
    let collider = ColliderBuilder::ball(p.radius_m).mass(p.mass_kg).build();
    let (handle, _) = world.insert(body, collider);

    let max_steps = (p.max_flight_s / h).ceil() as usize + 1;
    let mut states: Vec<State> = Vec::with_capacity(max_steps.min(1 << 20));
    let mut gate: Option<GatePass> = None;
    let mut termination = Termination::TimedOut;
    let mut t_stop = f64::INFINITY;
    for n in 0..max_steps {
        let t_n = p.release_time_s + n as f64 * h;
        let Some(rb) = world.bodies.get_mut(handle) else {
            return Err(PhysicsError::NonFinite { t_s: t_n });
        };
        let x_n = from_glam(rb.translation());
        let v_prev_half = from_glam(rb.linvel());
        if n > 0 {
            // v_n extrapolated from the half step with the last acceleration (O(h^2)).
            let v_est = v_prev_half + a_n * (0.5 * h);
            if let Some(t) = turbulence.as_mut() {
                t.advance(h, rng);
            }
            a_n = gravity + force_at(&v_est, &turbulence) / p.mass_kg;
        }
        let f_n = (a_n - gravity) * p.mass_kg;
        // Forces added with add_force persist across steps in rapier: reset each step.
        rb.reset_forces(false);
        rb.add_force(to_glam(&f_n), true);
        let rot = *rb.rotation();
        let w = from_glam(rb.angvel());
        let state = State {
            t_s: t_n,
            position_m: x_n.into(),
            velocity_m_s: (v_prev_half + a_n * (0.5 * h)).into(),
            acceleration_m_s2: a_n.into(),
            rotation_xyzw: [rot.x, rot.y, rot.z, rot.w],
            angvel_rad_s: w.into(),
        };
        if !x_n.iter().chain(v_prev_half.iter()).all(|c| c.is_finite()) {
            return Err(PhysicsError::NonFinite { t_s: t_n });
        }
        let landed = x_n.z - p.radius_m <= p.floor_z_m;
        states.push(state);
        world.step();
        // De-stagger the recorded velocity now that v_{n+1/2} is known.
        if let (Some(rb), Some(last)) = (world.bodies.get(handle), states.last_mut()) {
            last.velocity_m_s = ((v_prev_half + from_glam(rb.linvel())) * 0.5).into();
        }
        if gate.is_none()
            && let [.., prev, cur] = states.as_slice()
            && prev.position_m[0] < p.gate_x_m
            && cur.position_m[0] >= p.gate_x_m
        {
            gate = Some(gate_crossing(prev, cur, p.gate_x_m));
            termination = Termination::PassedGate;
            t_stop = t_n + p.after_gate_s;
        }
        if t_n >= t_stop {
            break;
        }
        if landed && gate.is_none() {
            termination = Termination::Landed;
            break;
        }
    }
    Ok(Flight {
        states,
        gate,
        termination,
    })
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
