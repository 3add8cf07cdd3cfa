//! The air: a turbulent side force and Magnus lift (the quadratic drag of eq. 3-4, applied
//! in 3-D on the object's frontal area, is in `object_flight::aero_force`).

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// A turbulent side force: an Ornstein-Uhlenbeck coefficient vector `c` (two components
/// perpendicular to the velocity) times the dynamic pressure and the frontal area.
///
/// The paper (Section II-B) attributes the scatter of passages to turbulence; nothing
/// published models it for a tennis ball at 10 m/s, so this model and its parameters
/// are ours (see `docs/noise-model.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct Turbulence {
    /// RMS of each coefficient component.
    pub coefficient_rms: f64,
    /// Correlation time, s.
    pub correlation_s: f64,
    /// Current coefficients along two axes perpendicular to the velocity.
    state: [f64; 2],
}

impl Turbulence {
    /// A turbulence process started from its stationary distribution.
    pub fn new<R: Rng + ?Sized>(coefficient_rms: f64, correlation_s: f64, rng: &mut R) -> Self {
        let a: f64 = StandardNormal.sample(rng);
        let b: f64 = StandardNormal.sample(rng);
        Self {
            coefficient_rms,
            correlation_s,
            state: [a * coefficient_rms, b * coefficient_rms],
        }
    }

    /// Advances the coefficients by `dt_s` (exact OU update).
    pub fn advance<R: Rng + ?Sized>(&mut self, dt_s: f64, rng: &mut R) {
        let decay = (-dt_s / self.correlation_s).exp();
        let kick = self.coefficient_rms * (1.0 - decay * decay).max(0.0).sqrt();
        for c in &mut self.state {
            let n: f64 = StandardNormal.sample(rng);
            *c = *c * decay + kick * n;
        }
    }

    /// The current coefficients along the two axes perpendicular to the velocity.
    pub fn coefficients(&self) -> [f64; 2] {
        self.state
    }
}

/// The force of side-force coefficients `c` (horizontal, "up" perpendicular to `v`)
/// times the dynamic pressure and `area_m2`, N.
#[cfg(feature = "world")]
pub(crate) fn side_force(
    c: [f64; 2],
    density: f64,
    area_m2: f64,
    v: &Vector3<f64>,
) -> Vector3<f64> {
    let speed = v.norm();
    if speed < 1e-9 {
        return Vector3::zeros();
    }
    let dir = v / speed;
    // Two axes perpendicular to the flight: horizontal (e1) and "up" (e2).
    let e1 = {
        let h = Vector3::z().cross(&dir);
        if h.norm() < 1e-9 {
            Vector3::x()
        } else {
            h.normalize()
        }
    };
    let e2 = dir.cross(&e1);
    let q = 0.5 * density * speed * speed;
    (e1 * c[0] + e2 * c[1]) * q * area_m2
}

/// Dynamic viscosity of air at 20 C, Pa s (standard tables: 1.81e-5).
pub const AIR_VISCOSITY_PA_S: f64 = 1.81e-5;

/// Magnus lift coefficient of a spinning tennis ball from its spin ratio
/// S = r omega / |v|: C_L = S / (2.022 S + 0.981), i.e. 1 / (2.022 + 0.981 / S), the
/// fit of Stepanek (1988), "The aerodynamics of tennis balls: the topspin lob",
/// Am. J. Phys. 56, 138. Used for every object (for the others it is an assumption).
pub fn lift_coefficient(spin_ratio: f64) -> f64 {
    let s = spin_ratio.abs();
    if s < 1e-12 {
        0.0
    } else {
        s / (2.022 * s + 0.981)
    }
}

/// Magnus lift F = 1/2 rho A C_L(S) |v| (omega_hat x v), N.
pub fn magnus_force(
    density_kg_m3: f64,
    area_m2: f64,
    spin_radius_m: f64,
    v: &Vector3<f64>,
    omega: &Vector3<f64>,
) -> Vector3<f64> {
    let speed = v.norm();
    let w = omega.norm();
    if speed < 1e-9 || w < 1e-12 {
        return Vector3::zeros();
    }
    let cl = lift_coefficient(spin_radius_m * w / speed);
    (omega / w).cross(v) * (0.5 * density_kg_m3 * area_m2 * cl * speed)
}

/// The turbulent side force's strength and how it grows with the Reynolds number:
/// coefficient RMS sigma(Re) = `coefficient_rms_ref` (Re / `reynolds_ref`)^`reynolds_exponent`,
/// Re = rho |v| D / mu. The coefficients are a unit Ornstein-Uhlenbeck process with
/// correlation time `correlation_s`, scaled by sigma(Re) at every step. See
/// docs/noise-model.md for the fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurbulenceModel {
    /// Side-force coefficient RMS at `reynolds_ref`.
    pub coefficient_rms_ref: f64,
    /// Reference Reynolds number (a tennis ball at 10 m/s in air at 20 C: ~43 000).
    pub reynolds_ref: f64,
    /// Exponent p of the growth with Re.
    pub reynolds_exponent: f64,
    /// Correlation time of the coefficients, s.
    pub correlation_s: f64,
    /// Dynamic viscosity mu, Pa s.
    pub viscosity_pa_s: f64,
}

impl Default for TurbulenceModel {
    fn default() -> Self {
        Self {
            coefficient_rms_ref: 0.13,
            reynolds_ref: 43_000.0,
            reynolds_exponent: 2.0,
            correlation_s: 0.1,
            viscosity_pa_s: AIR_VISCOSITY_PA_S,
        }
    }
}

impl TurbulenceModel {
    /// Reynolds number rho |v| D / mu.
    pub fn reynolds(&self, density_kg_m3: f64, speed_m_s: f64, length_m: f64) -> f64 {
        density_kg_m3 * speed_m_s * length_m / self.viscosity_pa_s
    }

    /// Coefficient RMS at Reynolds number `re`.
    pub fn coefficient_rms(&self, re: f64) -> f64 {
        if self.reynolds_ref <= 0.0 {
            return self.coefficient_rms_ref;
        }
        self.coefficient_rms_ref * (re.max(0.0) / self.reynolds_ref).powf(self.reynolds_exponent)
    }
}
