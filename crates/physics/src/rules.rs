//! What the physics refuses of its parameters, as lists: each problem is the parameter's
//! name and why. The launches and the flight refuse the first problem
//! ([`PhysicsError::InvalidParameter`]); a scene's validator reports them all, each at
//! the scene's key for it. None of this needs the rapier world.

use crate::PhysicsError;
use crate::air::TurbulenceModel;

/// One parameter the physics refuses: its name and why.
pub type Problem = (&'static str, String);

/// The values of `positive` that are not finite and > 0, then those of `non_negative`
/// that are not finite and >= 0.
pub(crate) fn sign_problems(
    positive: &[(&'static str, f64)],
    non_negative: &[(&'static str, f64)],
) -> Vec<Problem> {
    let not_positive = positive
        .iter()
        .filter(|(_, v)| !(v.is_finite() && *v > 0.0))
        .map(|&(name, v)| (name, format!("must be a positive number, got {v}")));
    let negative = non_negative
        .iter()
        .filter(|(_, v)| !(v.is_finite() && *v >= 0.0))
        .map(|&(name, v)| (name, format!("must be a non-negative number, got {v}")));
    not_positive.chain(negative).collect()
}

/// The first of `problems` as the stage's error.
pub(crate) fn refuse_first(problems: Vec<Problem>) -> Result<(), PhysicsError> {
    match problems.into_iter().next() {
        Some((name, reason)) => Err(PhysicsError::InvalidParameter { name, reason }),
        None => Ok(()),
    }
}

/// What a launch refuses of the gravity (`gravity_m_s2`, along -Z): a negative one.
pub fn gravity_problems(gravity_m_s2: f64) -> Vec<Problem> {
    sign_problems(&[], &[("gravity_m_s2", gravity_m_s2)])
}

/// What the flight (`simulate_object_flight`) refuses of its step, its time limit and its
/// turbulence before it looks at the release: `dt_s`, `max_flight_s`,
/// `turbulence.correlation_s`.
pub fn flight_problems(
    dt_s: f64,
    max_flight_s: f64,
    turbulence: Option<&TurbulenceModel>,
) -> Vec<Problem> {
    let mut out = sign_problems(&[("dt_s", dt_s), ("max_flight_s", max_flight_s)], &[]);
    if let Some(t) = turbulence {
        out.extend(sign_problems(
            &[("turbulence.correlation_s", t.correlation_s)],
            &[],
        ));
    }
    out
}
