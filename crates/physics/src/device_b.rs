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

use crate::PhysicsError;
use crate::rules::{Problem, gravity_problems, refuse_first, sign_problems};
use crate::throwing::Throwing;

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

    /// Checks the object, the device and the gravity (the launch does so first).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        self.object.validate()?;
        refuse_first(self.device.problems())?;
        refuse_first(gravity_problems(self.gravity_m_s2))
    }
}

impl DeviceB {
    /// What the push (`launch_device_b`) refuses of the device's own parameters: each
    /// problem's field (`stroke_m`, ...) and why; none when it can push.
    pub fn problems(&self) -> Vec<Problem> {
        let positive = [
            ("ram_mass_kg", self.ram_mass_kg),
            ("spring_stiffness_n_m", self.spring_stiffness_n_m),
            ("spring_compression_m", self.spring_compression_m),
            ("stroke_m", self.stroke_m),
            ("ram_face_radius_m", self.ram_face_radius_m),
            ("dt_s", self.dt_s),
        ];
        let non_negative = [
            ("rail_run_out_m", self.rail_run_out_m),
            ("ram_face_friction", self.ram_face_friction),
            ("rail_friction", self.rail_friction),
            ("latch_delay_s", self.latch_delay_s),
            ("latch_jitter_sd_s", self.latch_jitter_sd_s),
            ("spring_energy_sd_rel", self.spring_energy_sd_rel),
            ("ram_face_offset_sd_m", self.ram_face_offset_sd_m),
            ("rail_play_sd_rad", self.rail_play_sd_rad),
        ];
        let mut out = sign_problems(&positive, &non_negative);
        if self.stroke_m > self.spring_compression_m {
            out.push((
                "stroke_m",
                "the spring must still push at the end stop (stroke <= compression)".into(),
            ));
        }
        out
    }
}

#[cfg(feature = "world")]
mod push;
#[cfg(feature = "world")]
pub use push::launch_device_b;
