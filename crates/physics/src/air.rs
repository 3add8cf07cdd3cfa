//! The air: quadratic drag (eq. 3-4, applied in 3-D) and a turbulent side force.

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Quadratic drag and the object's frontal area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirModel {
    /// Air density, kg/m^3.
    pub density_kg_m3: f64,
    /// Drag coefficient c_w of this throw.
    pub drag_coefficient: f64,
    /// Frontal area A, m^2.
    pub frontal_area_m2: f64,
}

impl AirModel {
    /// The k of eq. 4: c_w * rho * A / 2, in kg/m.
    pub fn k(&self) -> f64 {
        0.5 * self.drag_coefficient * self.density_kg_m3 * self.frontal_area_m2
    }
}

/// Drag force F = -k |v| v (the 3-D form of eq. 3), N.
pub fn drag_force(air: &AirModel, v: &Vector3<f64>) -> Vector3<f64> {
    -air.k() * v.norm() * v
}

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

    /// The side force for velocity `v`, N.
    pub fn force(&self, air: &AirModel, v: &Vector3<f64>) -> Vector3<f64> {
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
        let q = 0.5 * air.density_kg_m3 * speed * speed;
        (e1 * self.state[0] + e2 * self.state[1]) * q * air.frontal_area_m2
    }
}
