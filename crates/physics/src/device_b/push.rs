//! Device B's push in rapier: the ram on its rail, from the solenoid's cut to the release.

use crate::PhysicsError;
use crate::object::{ObjectKind, ObjectParams};
use crate::object_flight::Release;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d_f64::math::{Rotation, Vector};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, GenericJointBuilder, Group, InteractionGroups,
    InteractionTestMode, JointAxesMask, PhysicsWorld, PrismaticJointBuilder, RigidBodyBuilder,
    RigidBodyHandle,
};

use super::DeviceBParams;

/// Longest simulated push before the device is declared stalled, s.
const MAX_PUSH_S: f64 = 0.5;
/// Half-width and half-thickness of the rail's floor, m.
const RAIL_HALF_WIDTH_M: f64 = 0.04;
const RAIL_HALF_THICKNESS_M: f64 = 0.005;
/// The rail's floor starts this far behind the object's rest position, m.
const RAIL_BEHIND_M: f64 = 0.05;
/// Gap left between ram face and object at rest, m (avoids an initial overlap).
const REST_GAP_M: f64 = 1.0e-5;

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
    let k = p.device.spring_stiffness_n_m * (1.0 + eps).max(0.0);
    let x_obj = contact_distance_m(o, p.device.ram_face_radius_m, dy, dz) + REST_GAP_M;
    let x_exit = x_obj + p.device.stroke_m + p.device.rail_run_out_m;
    let mut rail = Rail::build(p, x_obj, x_exit, dy, dz);
    let t0_s = p.trigger_time_s + latch;
    let (t_rel, x, v, w, q) = rail.push(p, k, x_exit, t0_s)?;

    // Rail frame -> world: the rail's incline about Y, then the rail play's yaw.
    let q_rail = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -p.device.rail_elevation_rad);
    let q_yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let to_world = q_yaw * q_rail;
    let rel = Vector3::new(x.x - x_exit, x.y, x.z);
    let pos = Vector3::from(p.release_point_m) + to_world * rel;
    let q_obj = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
    let q_world = to_world * q_obj;
    Ok(Release {
        t_s: t0_s + t_rel,
        position_m: pos.into(),
        velocity_m_s: (to_world * Vector3::new(v.x, v.y, v.z)).into(),
        spin_rad_s: (to_world * Vector3::new(w.x, w.y, w.z)).into(),
        rotation_xyzw: [q_world.i, q_world.j, q_world.k, q_world.w],
    })
}

/// The object's state in the rail's frame: time since the latch's release, position,
/// velocity, angular velocity and orientation.
type RailState = (f64, Vector, Vector, Vector, Rotation);

/// Device B's rapier world in the rail's frame: the rail's floor, the ram on its
/// prismatic joint, the object held laterally by the rail's walls.
struct Rail {
    world: PhysicsWorld,
    ram: RigidBodyHandle,
    obj: RigidBodyHandle,
}

impl Rail {
    /// The world with the object resting at `x_obj` and the rail ending at `x_exit`, the
    /// ram's face offset by (`dy`, `dz`).
    fn build(p: &DeviceBParams, x_obj: f64, x_exit: f64, dy: f64, dz: f64) -> Self {
        let o = &p.object;
        let (se, ce) = p.device.rail_elevation_rad.sin_cos();
        let g = p.gravity_m_s2;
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
        Self { world, ram, obj }
    }

    /// Pushes the ram with the spring of stiffness `k` until the object's centre passes
    /// `x_exit`; its state there, interpolated within the step. `t0_s` (the latch's
    /// release on the sim clock) only dates the errors.
    fn push(
        &mut self,
        p: &DeviceBParams,
        k: f64,
        x_exit: f64,
        t0_s: f64,
    ) -> Result<RailState, PhysicsError> {
        let max_steps = (MAX_PUSH_S / p.device.dt_s).ceil() as usize;
        let mut prev: Option<RailState> = None;
        for n in 0..max_steps {
            let t = n as f64 * p.device.dt_s;
            let Some(rb) = self.world.bodies.get(self.obj) else {
                return Err(PhysicsError::NonFinite { t_s: t });
            };
            let (x, v, w, q) = (rb.translation(), rb.linvel(), rb.angvel(), *rb.rotation());
            if !(x.is_finite() && v.is_finite()) {
                return Err(PhysicsError::NonFinite { t_s: t0_s + t });
            }
            if x.x >= x_exit {
                let (t0, x0, v0, w0, q0) = prev.unwrap_or((t, x, v, w, q));
                let s = if x.x > x0.x {
                    ((x_exit - x0.x) / (x.x - x0.x)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                return Ok((
                    t0 + s * (t - t0),
                    x0.lerp(x, s),
                    v0.lerp(v, s),
                    w0.lerp(w, s),
                    q0.slerp(q, s),
                ));
            }
            prev = Some((t, x, v, w, q));
            if let Some(rb) = self.world.bodies.get_mut(self.ram) {
                let travel = rb.translation().x;
                let force = k * (p.device.spring_compression_m - travel).max(0.0);
                rb.reset_forces(false);
                rb.add_force(Vector::new(force, 0.0, 0.0), true);
            }
            self.world.step();
        }
        Err(PhysicsError::DeviceStalled {
            device: "B",
            t_s: t0_s + MAX_PUSH_S,
        })
    }
}
