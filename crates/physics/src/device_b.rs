//! Throwing device B (Section II-A): a spring ram on a guide rail, held by a solenoid.
//!
//! In rapier, built in the rail's frame (X along the rail, Y lateral, Z normal to the
//! rail) with gravity rotated into it, then mapped rigidly into the world: the rail
//! is inclined by `rail_elevation_rad` about Y and ends at `release_point_m`.
//! - The ram is a body on a prismatic joint along X whose limits are the latch
//!   position and the end stop. Its face is a slightly crowned sphere cap (a ball
//!   collider of radius `ram_face_radius_m`) whose centre is offset from the rail axis
//!   by a random (dy, dz): the ram hits off-centre. The spring pushes the ram with
//!   F = k (1 + eps) (compression - travel), applied each step.
//! - The solenoid latch holds the ram until `latch_delay_s` + jitter after the trigger.
//! - The object rests in front of the ram on the rail's floor (a fixed cuboid,
//!   friction `rail_friction`) and is held laterally by the rail's walls (a joint
//!   locking only its lateral translation). The ram drives it by contact (friction
//!   `ram_face_friction`): an off-centre hit tilts the contact normal of a sphere,
//!   which lifts it off the floor (a vertical angle error, upwards only, since the
//!   floor takes the downward part) and the face's friction gives it spin; a flat-faced
//!   cube or a lying cylinder is pushed off its centre line and tumbles. The walls take
//!   the lateral part of the push: the horizontal spread stays small.
//! - The ram stops at the end stop; the object runs on and leaves the rail at its end.
//!   The rail's lateral play lets it leave with a small random yaw
//!   (`rail_play_sd_rad`).
//!
//! Scatter sources (each zero to switch it off): `spring_energy_sd_rel`,
//! `latch_jitter_sd_s`, `ram_face_offset_sd_m`, `rail_play_sd_rad`.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, GenericJointBuilder, Group, InteractionGroups,
    InteractionTestMode, JointAxesMask, PhysicsWorld, PrismaticJointBuilder, RigidBodyBuilder,
};

use crate::PhysicsError;
use crate::object::{ObjectKind, ObjectParams};
use crate::object_flight::Release;
use crate::throwing::Throwing;

/// Longest simulated push before the device is declared stalled, s.
const MAX_PUSH_S: f64 = 0.5;
/// Half-width and half-thickness of the rail's floor, m.
const RAIL_HALF_WIDTH_M: f64 = 0.04;
const RAIL_HALF_THICKNESS_M: f64 = 0.005;
/// The rail's floor starts this far behind the object's rest position, m.
const RAIL_BEHIND_M: f64 = 0.05;
/// Gap left between ram face and object at rest, m (avoids an initial overlap).
const REST_GAP_M: f64 = 1.0e-5;

/// Device B: a spring ram on a guide rail, as a scene writes it under `[launcher.device_b]`: the device's own
/// geometry, spring and scatter. SI units throughout.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct DeviceB {
    /// Inclination of the rail above the horizontal, rad.
    pub rail_elevation_rad: f64,
    /// Ram mass (moving parts of ram and spring), kg.
    pub ram_mass_kg: f64,
    /// Spring stiffness, N/m.
    pub spring_stiffness_n_m: f64,
    /// Spring compression at the latch, m.
    pub spring_compression_m: f64,
    /// Ram travel from the latch to the end stop, m.
    pub stroke_m: f64,
    /// Rail length beyond the object's position at the end stop, m.
    pub rail_run_out_m: f64,
    /// Radius of the crowned ram face, m.
    pub ram_face_radius_m: f64,
    /// Friction coefficient of the ram face on the object.
    pub ram_face_friction: f64,
    /// Friction coefficient of the rail's floor on the object.
    pub rail_friction: f64,
    /// Solenoid release delay after the trigger, s.
    pub latch_delay_s: f64,
    /// SD of the solenoid's release delay, s.
    pub latch_jitter_sd_s: f64,
    /// Relative SD of the spring energy (compression and spring-rate scatter).
    pub spring_energy_sd_rel: f64,
    /// SD of each of the lateral and vertical offsets of the ram face's centre from the
    /// rail axis, m.
    pub ram_face_offset_sd_m: f64,
    /// SD of the yaw the rail's lateral play allows at the exit, rad.
    pub rail_play_sd_rad: f64,
    /// Physics step of the push, s.
    pub dt_s: f64,
}

impl DeviceB {
    /// The same device with every scatter source off (`--ideal`, and the nominal
    /// trigger-to-release time).
    pub fn without_scatter(self) -> Self {
        Self {
            latch_jitter_sd_s: 0.0,
            spring_energy_sd_rel: 0.0,
            ram_face_offset_sd_m: 0.0,
            rail_play_sd_rad: 0.0,
            ..self
        }
    }
}

impl Default for DeviceB {
    /// A 100 mm-stroke ram that throws a tennis ball at ~10 m/s, 0.16 rad up; scatter
    /// fitted in docs/noise-model.md.
    fn default() -> Self {
        Self {
            rail_elevation_rad: 0.16,
            ram_mass_kg: 0.10,
            spring_stiffness_n_m: 790.0,
            spring_compression_m: 0.15,
            stroke_m: 0.10,
            rail_run_out_m: 0.02,
            ram_face_radius_m: 0.20,
            ram_face_friction: 0.15,
            rail_friction: 0.1,
            latch_delay_s: 0.010,
            latch_jitter_sd_s: 0.002,
            spring_energy_sd_rel: 0.04,
            ram_face_offset_sd_m: 0.003,
            rail_play_sd_rad: 0.002,
            dt_s: 1.0e-4,
        }
    }
}

/// Device B throwing an object.
pub type DeviceBParams = Throwing<DeviceB>;

impl DeviceBParams {
    /// Spring energy released over the stroke, J.
    pub fn spring_energy_j(&self) -> f64 {
        let x0 = self.device.spring_compression_m;
        let x1 = x0 - self.device.stroke_m;
        0.5 * self.device.spring_stiffness_n_m * (x0 * x0 - x1 * x1)
    }

    /// The energy balance of a centred push: the spring energy, less the rise of ram
    /// and object along the incline and the rail's sliding friction on the object,
    /// is the kinetic energy 1/2 (m_ram + m) v^2 at the end stop; the object then runs
    /// out to the rail's end against gravity and friction. Returns its speed there, m/s.
    pub fn nominal_release_speed_m_s(&self) -> f64 {
        let (s, c) = self.device.rail_elevation_rad.sin_cos();
        let g = self.gravity_m_s2;
        let m = self.object.mass_kg;
        let mt = self.device.ram_mass_kg + m;
        let losses = mt * g * s * self.device.stroke_m
            + self.device.rail_friction * m * g * c * self.device.stroke_m;
        let v2 = 2.0 * (self.spring_energy_j() - losses).max(0.0) / mt;
        let decel = g * s + self.device.rail_friction * g * c;
        (v2 - 2.0 * decel * self.device.rail_run_out_m)
            .max(0.0)
            .sqrt()
    }

    fn validate(&self) -> Result<(), PhysicsError> {
        self.object.validate()?;
        let positive = [
            ("ram_mass_kg", self.device.ram_mass_kg),
            ("spring_stiffness_n_m", self.device.spring_stiffness_n_m),
            ("spring_compression_m", self.device.spring_compression_m),
            ("stroke_m", self.device.stroke_m),
            ("ram_face_radius_m", self.device.ram_face_radius_m),
            ("dt_s", self.device.dt_s),
        ];
        let non_negative = [
            ("rail_run_out_m", self.device.rail_run_out_m),
            ("ram_face_friction", self.device.ram_face_friction),
            ("rail_friction", self.device.rail_friction),
            ("latch_delay_s", self.device.latch_delay_s),
            ("latch_jitter_sd_s", self.device.latch_jitter_sd_s),
            ("spring_energy_sd_rel", self.device.spring_energy_sd_rel),
            ("ram_face_offset_sd_m", self.device.ram_face_offset_sd_m),
            ("rail_play_sd_rad", self.device.rail_play_sd_rad),
            ("gravity_m_s2", self.gravity_m_s2),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(PhysicsError::InvalidParameter {
                    name,
                    reason: format!("must be a positive number, got {v}"),
                });
            }
        }
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PhysicsError::InvalidParameter {
                    name,
                    reason: format!("must be a non-negative number, got {v}"),
                });
            }
        }
        if self.device.stroke_m > self.device.spring_compression_m {
            return Err(PhysicsError::InvalidParameter {
                name: "stroke_m",
                reason: "the spring must still push at the end stop (stroke <= compression)".into(),
            });
        }
        Ok(())
    }
}

fn gauss<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

/// How far the object's centre sits above the rail's floor, m (the cylinder lies
/// across the rail, its axis lateral).
fn rest_height_m(o: &ObjectParams) -> f64 {
    match o.kind {
        ObjectKind::Cube => 0.5 * o.length_m,
        _ => o.radius_m,
    }
}

/// Distance along the rail from the ram face's nominal front to the object's centre
/// when they touch, for face offsets (dy, dz), m.
fn contact_distance_m(o: &ObjectParams, face_r: f64, dy: f64, dz: f64) -> f64 {
    match o.kind {
        // The face's frontmost point touches the cube's rear face.
        ObjectKind::Cube => 0.5 * o.length_m,
        // A lying cylinder is a circle in the XZ plane.
        ObjectKind::Cylinder => -face_r + ((face_r + o.radius_m).powi(2) - dz * dz).max(0.0).sqrt(),
        _ => {
            -face_r
                + ((face_r + o.radius_m).powi(2) - dy * dy - dz * dz)
                    .max(0.0)
                    .sqrt()
        }
    }
}

const RAM: Group = Group::GROUP_1;
const OBJECT: Group = Group::GROUP_2;
const RAIL: Group = Group::GROUP_3;

/// Releases the latch, pushes the object along the rail and returns its state as it
/// leaves the rail's end.
///
/// Draws, in this order and always: the spring-energy scatter, the latch jitter, the
/// face offsets dy and dz, the rail-play yaw.
pub fn launch_device_b<R: Rng + ?Sized>(
    p: &DeviceBParams,
    rng: &mut R,
) -> Result<Release, PhysicsError> {
    p.validate()?;
    let eps = gauss(rng) * p.device.spring_energy_sd_rel;
    let latch = (p.device.latch_delay_s + gauss(rng) * p.device.latch_jitter_sd_s).max(0.0);
    let dy = gauss(rng) * p.device.ram_face_offset_sd_m;
    let dz = gauss(rng) * p.device.ram_face_offset_sd_m;
    let yaw = gauss(rng) * p.device.rail_play_sd_rad;

    let o = &p.object;
    let (se, ce) = p.device.rail_elevation_rad.sin_cos();
    let g = p.gravity_m_s2;
    let k = p.device.spring_stiffness_n_m * (1.0 + eps).max(0.0);
    let x_obj = contact_distance_m(o, p.device.ram_face_radius_m, dy, dz) + REST_GAP_M;
    let x_exit = x_obj + p.device.stroke_m + p.device.rail_run_out_m;

    let mut world = PhysicsWorld::new();
    // Gravity in the rail's frame.
    world.gravity = Vector::new(-g * se, 0.0, -g * ce);
    world.integration_parameters.dt = p.device.dt_s;

    let ground = world.insert_body(RigidBodyBuilder::fixed());
    let floor_start = x_obj - RAIL_BEHIND_M;
    let half_len = 0.5 * (x_exit - floor_start);
    let floor_top = -rest_height_m(o);
    world.insert_collider(
        ColliderBuilder::cuboid(half_len, RAIL_HALF_WIDTH_M, RAIL_HALF_THICKNESS_M)
            .translation(Vector::new(
                floor_start + half_len,
                0.0,
                floor_top - RAIL_HALF_THICKNESS_M,
            ))
            .friction(p.device.rail_friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(InteractionGroups::new(
                RAIL,
                OBJECT,
                InteractionTestMode::And,
            )),
        Some(ground),
    );

    let ram = world.insert_body(RigidBodyBuilder::dynamic().can_sleep(false));
    world.insert_collider(
        ColliderBuilder::ball(p.device.ram_face_radius_m)
            .translation(Vector::new(-p.device.ram_face_radius_m, dy, dz))
            .mass(p.device.ram_mass_kg)
            .friction(p.device.ram_face_friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(InteractionGroups::new(
                RAM,
                OBJECT,
                InteractionTestMode::And,
            )),
        Some(ram),
    );
    world.insert_impulse_joint(
        ground,
        ram,
        PrismaticJointBuilder::new(Vector::X)
            .limits([0.0, p.device.stroke_m])
            .build(),
    );

    let obj = world.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(x_obj, 0.0, 0.0))
            .can_sleep(false),
    );
    world.insert_collider(
        o.collider_builder()
            .friction(p.device.ram_face_friction.max(p.device.rail_friction))
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(InteractionGroups::new(
                OBJECT,
                RAM | RAIL,
                InteractionTestMode::And,
            )),
        Some(obj),
    );
    // The rail's walls: only the object's lateral translation is locked.
    world.insert_impulse_joint(
        ground,
        obj,
        GenericJointBuilder::new(JointAxesMask::LIN_Y)
            .local_anchor1(Vector::new(x_obj, 0.0, 0.0))
            .build(),
    );

    let max_steps = (MAX_PUSH_S / p.device.dt_s).ceil() as usize;
    let mut prev: Option<(f64, Vector, Vector, Vector, rapier3d_f64::math::Rotation)> = None;
    let mut out = None;
    for n in 0..max_steps {
        let t = n as f64 * p.device.dt_s;
        let Some(rb) = world.bodies.get(obj) else {
            return Err(PhysicsError::NonFinite { t_s: t });
        };
        let (x, v, w, q) = (rb.translation(), rb.linvel(), rb.angvel(), *rb.rotation());
        if !(x.is_finite() && v.is_finite()) {
            return Err(PhysicsError::NonFinite {
                t_s: p.trigger_time_s + latch + t,
            });
        }
        if x.x >= x_exit {
            let (t0, x0, v0, w0, q0) = prev.unwrap_or((t, x, v, w, q));
            let s = if x.x > x0.x {
                ((x_exit - x0.x) / (x.x - x0.x)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            out = Some((
                t0 + s * (t - t0),
                x0.lerp(x, s),
                v0.lerp(v, s),
                w0.lerp(w, s),
                q0.slerp(q, s),
            ));
            break;
        }
        prev = Some((t, x, v, w, q));
        if let Some(rb) = world.bodies.get_mut(ram) {
            let travel = rb.translation().x;
            let force = k * (p.device.spring_compression_m - travel).max(0.0);
            rb.reset_forces(false);
            rb.add_force(Vector::new(force, 0.0, 0.0), true);
        }
        world.step();
    }
    let Some((t_rel, x, v, w, q)) = out else {
        return Err(PhysicsError::DeviceStalled {
            device: "B",
            t_s: p.trigger_time_s + latch + MAX_PUSH_S,
        });
    };

    // Rail frame -> world: the rail's incline about Y, then the rail play's yaw.
    let q_rail = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -p.device.rail_elevation_rad);
    let q_yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let to_world = q_yaw * q_rail;
    let rel = Vector3::new(x.x - x_exit, x.y, x.z);
    let pos = Vector3::from(p.release_point_m) + to_world * rel;
    let q_obj = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
    let q_world = to_world * q_obj;
    Ok(Release {
        t_s: p.trigger_time_s + latch + t_rel,
        position_m: pos.into(),
        velocity_m_s: (to_world * Vector3::new(v.x, v.y, v.z)).into(),
        spin_rad_s: (to_world * Vector3::new(w.x, w.y, w.z)).into(),
        rotation_xyzw: [q_world.i, q_world.j, q_world.k, q_world.w],
    })
}
