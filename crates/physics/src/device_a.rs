//! Throwing device A (Section II-A): a torsion-spring arm.
//!
//! In rapier: a fixed base and an arm on a revolute joint about Y, so the arm swings in
//! the XZ plane (the flight plane; a sideways arm about Z would throw sideways, and
//! the paper's device throws along X). The arm's angle theta is measured from +Z
//! towards +X (rotation about +Y); the cup's centre sits at `arm_length_m` along the
//! arm. The torsion spring is a torque applied each step,
//! tau = k (1 + eps) (theta_free - theta), with theta_free = theta_stop + preload (a
//! joint motor would hide the spring inside the solver's implicit motor model, and the
//! energy balance could not be read off; an explicit torque keeps it plain). A constant
//! bearing friction torque opposes the swing. The object is carried in the cup as a
//! compound collider of the arm body (its own mass and inertia), so the arm and object
//! are one rigid body until the release. The arm is arrested by the joint's upper
//! limit (the hard stop) `stop_overtravel_rad` beyond the nominal release angle.
//!
//! The object leaves the cup by inertia as the arm reaches the stop. When exactly
//! depends on the cup's friction and the bumper's contact; we model the instant as the
//! arm's passage through theta_stop plus a release-timing jitter, which turns into
//! an elevation error omega * dt. The arm's plane is yawed by a small random angle
//! about the vertical through the pivot (bearing play and the arm's torsional
//! flex), which spreads the throws horizontally, as the paper says A does. Since the
//! yaw is about the vertical, gravity is unchanged by it, and rotating the release
//! state about the pivot's vertical is exact.
//!
//! Scatter sources (each zero to switch it off): `spring_energy_sd_rel`,
//! `release_timing_sd_s`, `lateral_wobble_sd_rad`.

use crate::PhysicsError;
use crate::rules::{Problem, gravity_problems, refuse_first, sign_problems};
use crate::throwing::Throwing;

/// Half the side of the arm's square cross-section, m (a 20 x 20 mm aluminium bar).
pub(crate) const ARM_HALF_WIDTH_M: f64 = 0.01;

/// Device A: a torsion-spring arm, as a scene writes it under `[launcher.device_a]`: the device's own
/// geometry, spring and scatter. SI units throughout.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct DeviceA {
    /// Pivot to cup centre, m.
    pub arm_length_m: f64,
    /// Length of the arm bar from the pivot, m.
    pub arm_bar_length_m: f64,
    /// Mass of the arm bar (and cup), kg.
    pub arm_mass_kg: f64,
    /// Elevation of the release velocity at the nominal stop, rad (the arm then leans
    /// back from vertical by this angle).
    pub release_elevation_rad: f64,
    /// Angle through which the arm swings from cocked to the nominal stop, rad.
    pub sweep_rad: f64,
    /// Torsion spring stiffness k_theta, N m/rad.
    pub spring_stiffness_n_m_rad: f64,
    /// Wind-up the spring still has at the nominal stop (preload), rad.
    pub spring_preload_rad: f64,
    /// Constant bearing friction torque, N m.
    pub bearing_friction_n_m: f64,
    /// Where the hard stop arrests the arm, beyond the nominal release angle, rad.
    pub stop_overtravel_rad: f64,
    /// Relative SD of the spring energy (cocking position and preload scatter).
    pub spring_energy_sd_rel: f64,
    /// SD of the release instant around the arm's passage through the stop angle, s
    /// (cup friction and bumper contact).
    pub release_timing_sd_s: f64,
    /// SD of the yaw of the arm's plane about the vertical at release, rad.
    pub lateral_wobble_sd_rad: f64,
    /// Physics step of the swing, s.
    pub dt_s: f64,
}

impl DeviceA {
    /// The same device with every scatter source off (`--ideal`, and the nominal
    /// trigger-to-release time).
    pub fn without_scatter(self) -> Self {
        Self {
            spring_energy_sd_rel: 0.0,
            release_timing_sd_s: 0.0,
            lateral_wobble_sd_rad: 0.0,
            ..self
        }
    }
}

impl Default for DeviceA {
    /// A 0.3 m arm that throws a tennis ball at ~10 m/s, 0.16 rad up; scatter fitted
    /// in docs/noise-model.md.
    fn default() -> Self {
        Self {
            arm_length_m: 0.30,
            arm_bar_length_m: 0.34,
            arm_mass_kg: 0.15,
            release_elevation_rad: 0.16,
            sweep_rad: 1.4,
            spring_stiffness_n_m_rad: 3.9,
            spring_preload_rad: 0.5,
            bearing_friction_n_m: 0.02,
            stop_overtravel_rad: 0.15,
            spring_energy_sd_rel: 0.02,
            release_timing_sd_s: 4.0e-4,
            lateral_wobble_sd_rad: 0.021,
            dt_s: 2.5e-4,
        }
    }
}

/// Device A throwing an object.
pub type DeviceAParams = Throwing<DeviceA>;

/// The nominal stop angle (arm leaning back by the elevation).
pub(crate) fn theta_stop(p: &DeviceAParams) -> f64 {
    -p.device.release_elevation_rad
}

impl DeviceAParams {
    /// Moment of inertia of arm plus object about the pivot axis (Y), kg m^2.
    pub fn inertia_about_pivot_kg_m2(&self) -> f64 {
        let l = self.device.arm_bar_length_m;
        let w = 2.0 * ARM_HALF_WIDTH_M;
        let bar = self.device.arm_mass_kg * (w * w + l * l) / 12.0
            + self.device.arm_mass_kg * (0.5 * l).powi(2);
        let [_, iy, _] = self.object.principal_inertia_kg_m2();
        bar + self.object.mass_kg * self.device.arm_length_m.powi(2) + iy
    }

    /// Spring energy released from the cocked angle to the nominal stop, J.
    pub fn spring_energy_j(&self) -> f64 {
        let t0 = self.device.spring_preload_rad;
        let t1 = t0 + self.device.sweep_rad;
        0.5 * self.device.spring_stiffness_n_m_rad * (t1 * t1 - t0 * t0)
    }

    /// The energy balance at the nominal stop: spring energy minus the arm's and the
    /// object's rise against gravity, minus bearing friction, equals the kinetic energy
    /// 1/2 I omega^2 of arm plus object. Returns the object's speed omega L, m/s.
    pub fn nominal_release_speed_m_s(&self) -> f64 {
        let ts = theta_stop(self);
        let t0 = ts - self.device.sweep_rad;
        let lever = self.device.arm_mass_kg * 0.5 * self.device.arm_bar_length_m
            + self.object.mass_kg * self.device.arm_length_m;
        let rise = lever * self.gravity_m_s2 * (ts.cos() - t0.cos());
        let friction = self.device.bearing_friction_n_m * self.device.sweep_rad;
        let ke = (self.spring_energy_j() - rise - friction).max(0.0);
        (2.0 * ke / self.inertia_about_pivot_kg_m2()).sqrt() * self.device.arm_length_m
    }

    /// Checks the object, the device and the gravity (the launch does so first).
    pub fn validate(&self) -> Result<(), PhysicsError> {
        self.object.validate()?;
        refuse_first(self.device.problems())?;
        refuse_first(gravity_problems(self.gravity_m_s2))
    }
}

impl DeviceA {
    /// What the swing (`launch_device_a`) refuses of the device's own parameters: each
    /// problem's field (`stop_overtravel_rad`, ...) and why; none when it can swing.
    pub fn problems(&self) -> Vec<Problem> {
        let positive = [
            ("arm_length_m", self.arm_length_m),
            ("arm_bar_length_m", self.arm_bar_length_m),
            ("arm_mass_kg", self.arm_mass_kg),
            ("sweep_rad", self.sweep_rad),
            ("spring_stiffness_n_m_rad", self.spring_stiffness_n_m_rad),
            ("stop_overtravel_rad", self.stop_overtravel_rad),
            ("dt_s", self.dt_s),
        ];
        let non_negative = [
            ("spring_preload_rad", self.spring_preload_rad),
            ("bearing_friction_n_m", self.bearing_friction_n_m),
            ("spring_energy_sd_rel", self.spring_energy_sd_rel),
            ("release_timing_sd_s", self.release_timing_sd_s),
            ("lateral_wobble_sd_rad", self.lateral_wobble_sd_rad),
        ];
        let mut out = sign_problems(&positive, &non_negative);
        if self.arm_length_m > self.arm_bar_length_m {
            out.push((
                "arm_length_m",
                "the cup must sit on the bar (arm_length_m <= arm_bar_length_m)".into(),
            ));
        }
        out
    }
}

#[cfg(feature = "world")]
mod swing;
#[cfg(feature = "world")]
pub use swing::launch_device_a;
