//! Device A's swing in rapier: the arm on its revolute joint, from the latch to the release.

use crate::PhysicsError;
use crate::object_flight::Release;
use nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    ColliderBuilder, PhysicsWorld, RevoluteJointBuilder, RigidBodyBuilder,
};

use super::{ARM_HALF_WIDTH_M, DeviceAParams, theta_stop};

/// Longest simulated swing before the device is declared stalled, s.
const MAX_SWING_S: f64 = 1.0;

fn gauss<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

/// The arm's angle about +Y (from +Z towards +X).
fn arm_angle(rot: &Rotation) -> f64 {
    let d = *rot * Vector::Z;
    d.x.atan2(d.z)
}

/// Swings the arm and releases the object; returns its state at the release.
///
/// Draws, in this order and always: the spring-energy scatter, the release-timing
/// jitter, the arm's yaw.
pub fn launch_device_a<R: Rng + ?Sized>(
    p: &DeviceAParams,
    rng: &mut R,
) -> Result<Release, PhysicsError> {
    p.validate()?;
    let eps = gauss(rng) * p.device.spring_energy_sd_rel;
    let dt_release = gauss(rng) * p.device.release_timing_sd_s;
    let yaw = gauss(rng) * p.device.lateral_wobble_sd_rad;

    let ts = theta_stop(p);
    let t_cocked = ts - p.device.sweep_rad;
    let theta_free = ts + p.device.spring_preload_rad;
    let k = p.device.spring_stiffness_n_m_rad * (1.0 + eps).max(0.0);
    let release = Vector3::from(p.release_point_m);
    let pivot = release - Vector3::new(ts.sin(), 0.0, ts.cos()) * p.device.arm_length_m;

    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -p.gravity_m_s2);
    world.integration_parameters.dt = p.device.dt_s;
    let pivot_g = Vector::new(pivot.x, pivot.y, pivot.z);
    let base = world.insert_body(RigidBodyBuilder::fixed().translation(pivot_g));
    let arm = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(
                pivot_g,
                Rotation::from_rotation_y(t_cocked),
            ))
            .can_sleep(false),
    );
    let half = 0.5 * p.device.arm_bar_length_m;
    world.insert_collider(
        ColliderBuilder::cuboid(ARM_HALF_WIDTH_M, ARM_HALF_WIDTH_M, half)
            .translation(Vector::new(0.0, 0.0, half))
            .mass(p.device.arm_mass_kg),
        Some(arm),
    );
    world.insert_collider(
        p.object
            .collider_builder()
            .translation(Vector::new(0.0, 0.0, p.device.arm_length_m)),
        Some(arm),
    );
    world.insert_impulse_joint(
        base,
        arm,
        RevoluteJointBuilder::new(Vector::Y)
            .limits([t_cocked - 0.5, ts + p.device.stop_overtravel_rad])
            .build(),
    );

    // (t, theta, omega) at every step; the release is interpolated between two of them.
    let mut history: Vec<(f64, f64, f64)> = Vec::with_capacity(1024);
    let mut t_pass: Option<f64> = None;
    let max_steps = (MAX_SWING_S / p.device.dt_s).ceil() as usize;
    for n in 0..max_steps {
        let t = n as f64 * p.device.dt_s;
        let Some(rb) = world.bodies.get_mut(arm) else {
            return Err(PhysicsError::NonFinite { t_s: t });
        };
        let theta = arm_angle(rb.rotation());
        let omega = rb.angvel().y;
        if !(theta.is_finite() && omega.is_finite()) {
            return Err(PhysicsError::NonFinite {
                t_s: p.trigger_time_s + t,
            });
        }
        if let Some(&(t0, th0, _)) = history.last()
            && t_pass.is_none()
            && th0 < ts
            && theta >= ts
        {
            t_pass = Some(t0 + (ts - th0) / (theta - th0) * (t - t0));
        }
        history.push((t, theta, omega));
        if t_pass.is_some_and(|tp| tp + dt_release <= t) {
            break;
        }
        let friction = if omega > 0.0 {
            p.device.bearing_friction_n_m
        } else {
            0.0
        };
        let torque = k * (theta_free - theta) - friction;
        rb.reset_torques(false);
        rb.add_torque(Vector::new(0.0, torque, 0.0), true);
        world.step();
    }
    let Some(tp) = t_pass else {
        return Err(PhysicsError::DeviceStalled {
            device: "A",
            t_s: p.trigger_time_s + MAX_SWING_S,
        });
    };
    let (t_rel, theta, omega) = interpolate_history(&history, tp + dt_release);

    // The cup's state on the rigid arm, then the yaw of the arm's plane about the
    // vertical through the pivot.
    let r = Vector3::new(theta.sin(), 0.0, theta.cos()) * p.device.arm_length_m;
    let v = Vector3::new(theta.cos(), 0.0, -theta.sin()) * (omega * p.device.arm_length_m);
    let w = Vector3::new(0.0, omega, 0.0);
    let q_yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let q_arm = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), theta);
    let q = q_yaw * q_arm;
    let pos = pivot + q_yaw * r;
    Ok(Release {
        t_s: p.trigger_time_s + t_rel,
        position_m: pos.into(),
        velocity_m_s: (q_yaw * v).into(),
        spin_rad_s: (q_yaw * w).into(),
        rotation_xyzw: [q.i, q.j, q.k, q.w],
    })
}

/// Linear interpolation of (t, theta, omega) samples at `t`, clamped to their span.
fn interpolate_history(h: &[(f64, f64, f64)], t: f64) -> (f64, f64, f64) {
    let i = h.partition_point(|s| s.0 <= t);
    match (i.checked_sub(1).and_then(|j| h.get(j)), h.get(i)) {
        (Some(&a), Some(&b)) => {
            let s = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
            (t, a.1 + s * (b.1 - a.1), a.2 + s * (b.2 - a.2))
        }
        (Some(&a), None) => a,
        (None, Some(&b)) => b,
        (None, None) => (t, 0.0, 0.0),
    }
}
