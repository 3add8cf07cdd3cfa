//! An independent integrator of the world's force law (crates/physics, written again
//! here from its equations, not its code): quadratic drag `-1/2 rho c_w A |v| v`, Magnus
//! lift `1/2 rho A C_L |v| (omega_hat x v)` with `C_L = S / (2.022 S + 0.981)`,
//! `S = r |omega| / |v|` and a constant spin, gravity, and optionally the turbulent side
//! force: OU coefficients (two axes perpendicular to v: horizontal and "up") of RMS
//! `0.13 (Re / 43 000)^2`, correlation 0.1 s, times `1/2 rho |v|^2 A`.
//! RK4 at 10 us, with the side force held over each step; outputs by cubic Hermite
//! interpolation of the stored states (error ~h^4, far below a micrometre).

use nalgebra::Vector3;

use super::Noise;

/// World air density (20 C), kg/m^3.
pub const WORLD_RHO: f64 = 1.204;
/// Tennis ball mass, kg.
pub const MASS: f64 = 0.056;
/// Tennis ball radius, m.
pub const RADIUS: f64 = 0.0325;
/// g, m/s^2.
pub const G: f64 = 9.81;
/// Air viscosity, Pa s.
pub const MU: f64 = 1.81e-5;
/// Truth step, s.
pub const STEP: f64 = 1e-5;
/// Longest flight simulated, s.
pub const T_MAX: f64 = 0.6;

#[derive(Clone, Copy, Debug)]
pub struct World {
    pub rho: f64,
    pub c_w: f64,
    /// Spin vector, rad/s (constant).
    pub spin: [f64; 3],
    /// Turbulence on.
    pub turbulence: bool,
}

impl World {
    /// Ideal world: no turbulence, c_w 0.55, topspin `w` rad/s about the horizontal axis
    /// perpendicular to the launch heading `dir`.
    pub fn ideal(w: f64, dir: [f64; 3]) -> Self {
        let d = Vector3::from(dir);
        // Topspin: the top of the ball moves forward, omega x e_z along d, so
        // omega = (e_z x d_horizontal) w; the lift omega_hat x v then points down.
        let axis = Vector3::z().cross(&d).normalize();
        let s = axis * w;
        Self {
            rho: WORLD_RHO,
            c_w: 0.55,
            spin: [s.x, s.y, s.z],
            turbulence: false,
        }
    }
}

fn area() -> f64 {
    std::f64::consts::PI * RADIUS * RADIUS
}

fn accel(w: &World, v: &Vector3<f64>, turb: [f64; 2]) -> Vector3<f64> {
    let speed = v.norm();
    let q_a = 0.5 * w.rho * area();
    let mut f = -q_a * w.c_w * speed * v;
    let omega = Vector3::from(w.spin);
    let om = omega.norm();
    if om > 0.0 && speed > 0.0 {
        let s = RADIUS * om / speed;
        let cl = s / (2.022 * s + 0.981);
        f += q_a * cl * speed * (omega / om).cross(v);
    }
    if speed > 0.0 {
        let dir = v / speed;
        let e1 = Vector3::z().cross(&dir).normalize();
        let e2 = dir.cross(&e1);
        f += (e1 * turb[0] + e2 * turb[1]) * q_a * speed * speed;
    }
    f / MASS - Vector3::new(0.0, 0.0, G)
}

/// A simulated flight: states at `i STEP` after the launch.
pub struct Flight {
    p: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    a: Vec<Vector3<f64>>,
}

impl Flight {
    pub fn simulate(w: &World, p0: [f64; 3], v0: [f64; 3], noise: &mut Noise) -> Self {
        let n = (T_MAX / STEP) as usize;
        let (mut p, mut v) = (Vector3::from(p0), Vector3::from(v0));
        let tau = 0.1;
        let coeff_rms = |v: &Vector3<f64>| {
            let re = w.rho * v.norm() * 2.0 * RADIUS / MU;
            0.13 * (re / 43_000.0).powi(2)
        };
        let mut unit = if w.turbulence {
            [noise.normal(), noise.normal()]
        } else {
            [0.0, 0.0]
        };
        let mut out = Flight {
            p: Vec::with_capacity(n + 1),
            v: Vec::with_capacity(n + 1),
            a: Vec::with_capacity(n + 1),
        };
        let decay = (-STEP / tau).exp();
        let kick = (1.0 - decay * decay).sqrt();
        for _ in 0..=n {
            let c = coeff_rms(&v);
            let turb = [unit[0] * c, unit[1] * c];
            out.p.push(p);
            out.v.push(v);
            out.a.push(accel(w, &v, turb));
            let h = STEP;
            let k1 = accel(w, &v, turb);
            let v2 = v + 0.5 * h * k1;
            let k2 = accel(w, &v2, turb);
            let v3 = v + 0.5 * h * k2;
            let k3 = accel(w, &v3, turb);
            let v4 = v + h * k3;
            let k4 = accel(w, &v4, turb);
            p += h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
            v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            if w.turbulence {
                for u in &mut unit {
                    *u = *u * decay + kick * noise.normal();
                }
            }
        }
        out
    }

    /// Position `dt` after the launch (cubic Hermite between stored states).
    pub fn position(&self, dt: f64) -> [f64; 3] {
        let i = ((dt / STEP).floor() as usize).min(self.p.len() - 2);
        let s = (dt - i as f64 * STEP) / STEP;
        let (p0, p1, m0, m1) = (
            self.p[i],
            self.p[i + 1],
            self.v[i] * STEP,
            self.v[i + 1] * STEP,
        );
        let (s2, s3) = (s * s, s * s * s);
        let p = p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
            + m0 * (s3 - 2.0 * s2 + s)
            + p1 * (-2.0 * s3 + 3.0 * s2)
            + m1 * (s3 - s2);
        [p.x, p.y, p.z]
    }

    /// Time after launch when the centre reaches x = `x` (bisection on the interpolant).
    pub fn time_at_x(&self, x: f64) -> f64 {
        let i = self.p.iter().position(|p| p.x >= x);
        assert!(i.is_some(), "never reaches x = {x}");
        let i = i.unwrap_or(0);
        let (mut lo, mut hi) = ((i.max(1) - 1) as f64 * STEP, i as f64 * STEP);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.position(mid)[0] < x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// (y, z, dt) at the plane x.
    pub fn crossing(&self, x: f64) -> (f64, f64, f64) {
        let t = self.time_at_x(x);
        let p = self.position(t);
        (p[1], p[2], t)
    }

    /// What the barriers read (centre at x1 and x1 + spacing), m/s.
    pub fn barrier_speed(&self, x1: f64, spacing: f64) -> f64 {
        spacing / (self.time_at_x(x1 + spacing) - self.time_at_x(x1))
    }
}
