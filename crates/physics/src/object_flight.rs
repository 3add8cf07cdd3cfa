//! The flight of any Table I object: drag on its orientation-dependent frontal area,
//! Magnus lift from its spin, a Reynolds-scaled turbulent side force and a spin-decay
//! torque, each switchable on its own. The one flight integrator, as the crate's
//! documentation describes it (leapfrog start, forces reset each step, de-staggered
//! velocities, Hermite crossing); tests/flight_accuracy.rs and object_flight_accuracy.rs
//! hold it to an independent RK4 and to the closed-form parabola.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::Rng;
use rapier3d_f64::prelude::{PhysicsWorld, RigidBodyBuilder};

use crate::PhysicsError;
use crate::air::{Turbulence, TurbulenceModel, magnus_force, side_force};
use crate::flight::{Flight, GatePass, State, Termination, from_glam, gate_crossing, to_glam};
use crate::object::ObjectParams;
use crate::rules::{flight_problems, refuse_first};

/// The state an object leaves a device with, at the acceleration endpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Release {
    /// Release time on the sim clock, s.
    pub t_s: f64,
    /// Centre position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Angular velocity, rad/s.
    pub spin_rad_s: [f64; 3],
    /// Orientation (body to world) as a unit quaternion (x, y, z, w).
    pub rotation_xyzw: [f64; 4],
}

/// Which air effects act; each can be switched off on its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirEffects {
    /// Quadratic drag F = -1/2 rho c_w A(orientation) |v| v.
    pub drag: bool,
    /// Magnus lift from the spin (Stepanek's C_L(S)).
    pub magnus: bool,
    /// Turbulent side force (`None`: off).
    pub turbulence: Option<TurbulenceModel>,
    /// Spin-decay torque coefficient C_M: tau = -1/2 rho A r^2 C_M |v| omega (`None`: off).
    pub spin_decay: Option<f64>,
}

impl Default for AirEffects {
    fn default() -> Self {
        Self {
            drag: true,
            magnus: true,
            turbulence: Some(TurbulenceModel::default()),
            spin_decay: Some(DEFAULT_SPIN_DECAY),
        }
    }
}

impl AirEffects {
    /// Every stochastic source off (drag and Magnus stay: they are deterministic).
    pub fn deterministic() -> Self {
        Self {
            turbulence: None,
            ..Self::default()
        }
    }

    /// Vacuum: nothing but gravity.
    pub fn none() -> Self {
        Self {
            drag: false,
            magnus: false,
            turbulence: None,
            spin_decay: None,
        }
    }
}

/// Spin-decay torque coefficient C_M. A tennis ball's spin decays by a few per cent over
/// a 0.3 s flight at 10 m/s (Goodwill & Haake 2004 report ~ 1-2 %/100 ms at 20-30 m/s);
/// with tau = -1/2 rho A r^2 C_M |v| omega this is C_M ~ 0.01 (ours).
pub const DEFAULT_SPIN_DECAY: f64 = 0.01;

/// Everything one object's flight needs (already drawn for this throw).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectFlightParams {
    /// Gravitational acceleration (along -Z), m/s^2.
    pub gravity_m_s2: f64,
    /// Physics step, s.
    pub dt_s: f64,
    /// Flight time after which the simulation stops regardless, s.
    pub max_flight_s: f64,
    /// The object.
    pub object: ObjectParams,
    /// Air density, kg/m^3.
    pub density_kg_m3: f64,
    /// This throw's drag coefficient (already scattered).
    pub drag_coefficient: f64,
    /// Which air effects act.
    pub effects: AirEffects,
    /// The state at release.
    pub release: Release,
    /// X of the gate plane, m.
    pub gate_x_m: f64,
    /// Height of the floor, m.
    pub floor_z_m: f64,
    /// Time simulated after the gate passage, s.
    pub after_gate_s: f64,
}

/// The aerodynamic force on the object, N, for velocity `v`, spin `w`, orientation `q`
/// and turbulence coefficients `c` (already scaled). Public so that tests and
/// reference integrators use the same force law.
pub fn aero_force(
    p: &ObjectFlightParams,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
    q: &UnitQuaternion<f64>,
    c: Option<[f64; 2]>,
) -> Vector3<f64> {
    let o = &p.object;
    let area = o.frontal_area_m2(q, v);
    let mut f = Vector3::zeros();
    if p.effects.drag {
        f -= v * (0.5 * p.density_kg_m3 * p.drag_coefficient * area * v.norm());
    }
    if p.effects.magnus {
        f += magnus_force(p.density_kg_m3, area, o.spin_radius_m(), v, w);
    }
    if let Some(c) = c {
        f += side_force(c, p.density_kg_m3, area, v);
    }
    f
}

/// The largest rotation a flight step may take: rapier 0.36 clamps |omega| h to pi/4
/// (`MAX_ROTATION` in its island solver); we stop short of it, with a margin, rather
/// than let the clamp act.
const MAX_ROTATION_PER_STEP_RAD: f64 = 0.9 * std::f64::consts::FRAC_PI_4;

fn check(p: &ObjectFlightParams) -> Result<(), PhysicsError> {
    p.object.validate()?;
    refuse_first(flight_problems(
        p.dt_s,
        p.max_flight_s,
        p.effects.turbulence.as_ref(),
    ))?;
    let r = &p.release;
    if r.position_m
        .iter()
        .chain(&r.velocity_m_s)
        .chain(&r.spin_rad_s)
        .chain(&r.rotation_xyzw)
        .any(|x| !x.is_finite())
    {
        return Err(PhysicsError::InvalidParameter {
            name: "release",
            reason: "must be finite".to_owned(),
        });
    }
    // rapier caps a body's rotation per step at pi/4 (it clamps |omega| to
    // pi / (4 h)): refuse a step that would silently slow the spin (spin only decays
    // in flight, so the release spin is the largest).
    let [wx, wy, wz] = r.spin_rad_s;
    let spin = (wx * wx + wy * wy + wz * wz).sqrt();
    if spin * p.dt_s >= MAX_ROTATION_PER_STEP_RAD {
        return Err(PhysicsError::InvalidParameter {
            name: "dt_s",
            reason: format!(
                "{} s turns the release spin of {spin:.1} rad/s by {:.2} rad a step; rapier caps a step's \
                 rotation at pi/4, so the step must stay below {:.4} s",
                p.dt_s,
                spin * p.dt_s,
                MAX_ROTATION_PER_STEP_RAD / spin
            ),
        });
    }
    Ok(())
}

/// The turbulent side-force coefficients at velocity `v`: the unit process scaled by the
/// RMS at this Reynolds number (none without turbulence).
fn turbulence_coefficients(
    p: &ObjectFlightParams,
    turb: Option<&(TurbulenceModel, Turbulence)>,
    v: &Vector3<f64>,
) -> Option<[f64; 2]> {
    let length = p.object.characteristic_length_m();
    turb.map(|(model, unit)| {
        let re = model.reynolds(p.density_kg_m3, v.norm(), length);
        let s = model.coefficient_rms(re);
        let [a, b] = unit.coefficients();
        [a * s, b * s]
    })
}

/// The spin-decay torque at velocity `v` and spin `w` (zero without spin decay).
fn spin_decay_torque(p: &ObjectFlightParams, v: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    match p.effects.spin_decay {
        Some(cm) => {
            let r = p.object.spin_radius_m();
            -w * (0.5 * p.density_kg_m3 * p.object.reference_area_m2() * r * r * cm * v.norm())
        }
        None => Vector3::zeros(),
    }
}

/// Simulates one object's flight in a rapier world, from release to the gate.
///
/// `rng` drives the turbulence only (one unit OU process, drawn whether or not the
/// strength is zero, so the stream stays aligned).
pub fn simulate_object_flight<R: Rng + ?Sized>(
    p: &ObjectFlightParams,
    rng: &mut R,
) -> Result<Flight, PhysicsError> {
    check(p)?;
    let h = p.dt_s;
    let m = p.object.mass_kg;
    let gravity = Vector3::new(0.0, 0.0, -p.gravity_m_s2);
    let mut world = PhysicsWorld::new();
    world.gravity = to_glam(&gravity);
    world.integration_parameters.dt = h;
    // Free flight: one substep keeps rapier's integrator plain symplectic Euler at h.
    world.integration_parameters.num_solver_iterations = 1;

    let rel = &p.release;
    let x0 = Vector3::from(rel.position_m);
    let v0 = Vector3::from(rel.velocity_m_s);
    let w0 = Vector3::from(rel.spin_rad_s);
    let [qx, qy, qz, qw] = rel.rotation_xyzw;
    let q0 = UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz));

    let mut turbulence = p
        .effects
        .turbulence
        .map(|t| (t, Turbulence::new(1.0, t.correlation_s, rng)));
    let coeffs = |turb: &Option<(TurbulenceModel, Turbulence)>, v: &Vector3<f64>| {
        turbulence_coefficients(p, turb.as_ref(), v)
    };
    let torque_at = |v: &Vector3<f64>, w: &Vector3<f64>| spin_decay_torque(p, v, w);

    let mut a_n = gravity + aero_force(p, &v0, &w0, &q0, coeffs(&turbulence, &v0)) / m;
    let v_half = v0 - a_n * (0.5 * h);
    let rot0 = rapier3d_f64::math::Rotation::from_xyzw(qx, qy, qz, qw).normalize();
    let body = RigidBodyBuilder::dynamic()
        .pose(rapier3d_f64::math::Pose::from_parts(to_glam(&x0), rot0))
        .linvel(to_glam(&v_half))
        .angvel(to_glam(&w0))
        .additional_mass_properties(p.object.mass_properties())
        .can_sleep(false)
        .build();
    // No collider: nothing in the flight world collides (the barriers and the gate read
    // the states), so the body carries its mass properties itself and rapier's
    // broad phase, narrow phase and CCD have nothing to do at each step.
    let handle = world.insert_body(body);

    let max_steps = (p.max_flight_s / h).ceil() as usize + 1;
    let mut states: Vec<State> = Vec::with_capacity(max_steps.min(1 << 20));
    let mut gate: Option<GatePass> = None;
    let mut termination = Termination::TimedOut;
    let mut t_stop = f64::INFINITY;
    let floor_clearance = p.object.bounding_radius_m();
    for n in 0..max_steps {
        let t_n = rel.t_s + n as f64 * h;
        let Some(rb) = world.bodies.get_mut(handle) else {
            return Err(PhysicsError::NonFinite { t_s: t_n });
        };
        let x_n = from_glam(rb.translation());
        let v_prev_half = from_glam(rb.linvel());
        let rot = *rb.rotation();
        let q_n = UnitQuaternion::from_quaternion(Quaternion::new(rot.w, rot.x, rot.y, rot.z));
        let w_n = from_glam(rb.angvel());
        let mut v_est = v0;
        if n > 0 {
            v_est = v_prev_half + a_n * (0.5 * h);
            if let Some((_, unit)) = turbulence.as_mut() {
                unit.advance(h, rng);
            }
            a_n = gravity + aero_force(p, &v_est, &w_n, &q_n, coeffs(&turbulence, &v_est)) / m;
        }
        let f_n = (a_n - gravity) * m;
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force(to_glam(&f_n), true);
        rb.add_torque(to_glam(&torque_at(&v_est, &w_n)), true);
        if !x_n.iter().chain(v_prev_half.iter()).all(|c| c.is_finite()) {
            return Err(PhysicsError::NonFinite { t_s: t_n });
        }
        states.push(State {
            t_s: t_n,
            position_m: x_n.into(),
            velocity_m_s: (v_prev_half + a_n * (0.5 * h)).into(),
            acceleration_m_s2: a_n.into(),
            rotation_xyzw: [rot.x, rot.y, rot.z, rot.w],
            angvel_rad_s: w_n.into(),
        });
        let landed = x_n.z - floor_clearance <= p.floor_z_m;
        world.step();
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
    Ok(Flight::from_parts(
        states,
        gate,
        termination,
        p.object.radius_m,
    ))
}
