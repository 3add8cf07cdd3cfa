//! The physical world of one throw, simulated with rapier (f64).
//!
//! A [`Flight`] is computed once per throw, from release until the object's centre has
//! crossed the gate plane (or it lands, or the time limit passes). Downstream stages see
//! the world only through [`Flight::state_at`] (the renderer) and the sensor readings
//! of the light barriers; the ball's flight does not depend on anything downstream.
//!
//! # Integration
//! rapier integrates with symplectic Euler: `v += h a(x_n); x += h v`. Started from
//! `v_{-1/2} = v0 - h/2 a0`, that scheme *is* the leapfrog (Störmer-Verlet) method:
//! second order in positions, and exact for constant gravity, which removes the
//! `g t h / 2` position bias of a naive start. The drag force depends on the velocity,
//! which leapfrog needs at the whole step; it is extrapolated as
//! `v_n = v_{n-1/2} + h/2 a_{n-1}`, keeping the scheme second order. States are recorded
//! with de-staggered velocities, and crossings are interpolated within the step with
//! cubic Hermite polynomials (fourth-order accurate).

mod air;
#[cfg(feature = "world")]
mod barrier;
mod device_a;
mod device_b;
#[cfg(feature = "world")]
mod flight;
mod object;
#[cfg(feature = "world")]
mod object_flight;
mod rules;
mod throwing;

pub use air::{AIR_VISCOSITY_PA_S, Turbulence, TurbulenceModel, lift_coefficient, magnus_force};
#[cfg(feature = "world")]
pub use barrier::{BarrierReading, BarrierSensor, LightBarrier};
#[cfg(feature = "world")]
pub use device_a::launch_device_a;
pub use device_a::{DeviceA, DeviceAParams};
#[cfg(feature = "world")]
pub use device_b::launch_device_b;
pub use device_b::{DeviceB, DeviceBParams};
#[cfg(feature = "world")]
pub use flight::{Flight, GatePass, State, Termination};
pub use object::{ObjectKind, ObjectParams, TENNIS_WALL_M};
#[cfg(feature = "world")]
pub use object_flight::{
    AirEffects, DEFAULT_SPIN_DECAY, ObjectFlightParams, Release, aero_force, simulate_object_flight,
};
pub use rules::{Problem, flight_problems, gravity_problems};
pub use throwing::Throwing;

/// Errors of the physics stage.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PhysicsError {
    /// A parameter is out of its physical range.
    #[error("invalid physics parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// A throwing device did not release its object within its time limit.
    #[error("device {device} did not release the object by t = {t_s} s")]
    DeviceStalled {
        /// Which device.
        device: &'static str,
        /// Sim time at which it gave up.
        t_s: f64,
    },
    /// The simulation produced a non-finite state.
    #[error("the flight became non-finite at t = {t_s} s")]
    NonFinite {
        /// Sim time of the failure.
        t_s: f64,
    },
}
