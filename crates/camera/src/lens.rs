//! Lens models in OpenCV's conventions, behind one interface ([`Lens`]): OpenCV's
//! default (k1, k2, p1, p2, k3: [`Distortion`], the renderer's model), the rational
//! model with the thin prism ([`Rational`]: k1..k6, p1, p2, s1..s4) and the
//! Kannala–Brandt fisheye ([`Fisheye`]: k1..k4, as `cv::fisheye` and ROS's
//! `equidistant`). [`LensModel`] is one of them; [`LensIntrinsics`] adds the camera
//! matrix (fx and fy apart) and the image size, in pixels.
//!
//! A lens maps a camera-frame direction to distorted normalised image coordinates
//! ([`Lens::project`]) and back ([`Lens::unproject`]). The inverse is iterative: it
//! checks that it converged and refuses a point outside the model's valid radius (where
//! the radial map stops rising, so two rays would meet in one pixel) with an error.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::{Distortion, Intrinsics};

/// Errors of a lens model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LensError {
    /// A pinhole lens images only points in front of its focal plane.
    #[error("point at camera depth {depth} is not in front of the camera")]
    BehindCamera {
        /// Depth along the optical axis (the direction's z).
        depth: f64,
    },
    /// The distorted point lies beyond the radius the model's rising branch reaches.
    #[error(
        "distorted radius {radius:.6} (normalised) is outside the lens model's valid \
         radius {max:.6}: no ray of the model's rising branch projects there"
    )]
    OutsideValidRadius {
        /// The point's distorted normalised radius.
        radius: f64,
        /// The largest distorted radius of the rising branch.
        max: f64,
    },
    /// The iterative inverse did not converge.
    #[error("undistortion did not converge in {iterations} iterations (residual {residual:e})")]
    NoConvergence {
        /// Iterations run.
        iterations: usize,
        /// The last residual, normalised units.
        residual: f64,
    },
    /// The renderer and the predictor carry only OpenCV's default model with fx = fy.
    #[error("{0}")]
    NotRenderable(String),
}

/// One lens model: a camera-frame direction to distorted normalised image coordinates
/// and back, in OpenCV's conventions.
pub trait Lens {
    /// Distorted normalised image coordinates of the camera-frame direction `p` (any
    /// length), by the model's formula wherever it is defined (as OpenCV projects): a
    /// pinhole model needs `p.z > 0`, the fisheye takes any ray.
    fn project(&self, p: &Vector3<f64>) -> Result<[f64; 2], LensError>;
    /// The unit camera-frame direction that projects to `(xd, yd)`.
    fn unproject(&self, xd: f64, yd: f64) -> Result<Vector3<f64>, LensError>;
    /// The largest distorted normalised radius that the model's rising branch reaches
    /// (infinite where the branch rises without end).
    fn valid_distorted_radius(&self) -> f64;
}

/// OpenCV's rational model with the thin prism (`CALIB_RATIONAL_MODEL`,
/// `CALIB_THIN_PRISM_MODEL`): coefficients in OpenCV's order k1, k2, p1, p2, k3, k4,
/// k5, k6, s1, s2, s3, s4.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // each field is the OpenCV coefficient of its name
pub struct Rational {
    #[serde(default)]
    pub k1: f64,
    #[serde(default)]
    pub k2: f64,
    #[serde(default)]
    pub p1: f64,
    #[serde(default)]
    pub p2: f64,
    #[serde(default)]
    pub k3: f64,
    #[serde(default)]
    pub k4: f64,
    #[serde(default)]
    pub k5: f64,
    #[serde(default)]
    pub k6: f64,
    #[serde(default)]
    pub s1: f64,
    #[serde(default)]
    pub s2: f64,
    #[serde(default)]
    pub s3: f64,
    #[serde(default)]
    pub s4: f64,
}

impl Rational {
    /// The coefficients in OpenCV's order (12).
    pub fn coefficients(&self) -> [f64; 12] {
        [
            self.k1, self.k2, self.p1, self.p2, self.k3, self.k4, self.k5, self.k6, self.s1,
            self.s2, self.s3, self.s4,
        ]
    }

    /// From OpenCV's order (8 or 12 values; missing ones are zero).
    pub fn from_coefficients(c: &[f64]) -> Self {
        let at = |i: usize| c.get(i).copied().unwrap_or(0.0);
        Self {
            k1: at(0),
            k2: at(1),
            p1: at(2),
            p2: at(3),
            k3: at(4),
            k4: at(5),
            k5: at(6),
            k6: at(7),
            s1: at(8),
            s2: at(9),
            s3: at(10),
            s4: at(11),
        }
    }

    /// True if the thin-prism coefficients are all zero.
    pub fn has_no_prism(&self) -> bool {
        self.s1 == 0.0 && self.s2 == 0.0 && self.s3 == 0.0 && self.s4 == 0.0
    }

    /// Maps undistorted normalised coordinates to distorted ones (OpenCV's
    /// `projectPoints` without the tilt).
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let r4 = r2 * r2;
        let r6 = r4 * r2;
        let cdist = 1.0 + self.k1 * r2 + self.k2 * r4 + self.k3 * r6;
        let icdist = 1.0 / (1.0 + self.k4 * r2 + self.k5 * r4 + self.k6 * r6);
        let (a1, a2, a3) = (2.0 * x * y, r2 + 2.0 * x * x, r2 + 2.0 * y * y);
        let xd = x * cdist * icdist + self.p1 * a1 + self.p2 * a2 + self.s1 * r2 + self.s2 * r4;
        let yd = y * cdist * icdist + self.p1 * a3 + self.p2 * a1 + self.s3 * r2 + self.s4 * r4;
        (xd, yd)
    }

    /// Jacobian of [`Rational::distort`] by central differences (the inverse's Newton
    /// steps need no more: it checks its residual).
    fn jacobian(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        /// Step of the differences, normalised units.
        const H: f64 = 1e-7;
        let (xp, yp) = self.distort(x + H, y);
        let (xm, ym) = self.distort(x - H, y);
        let (xq, yq) = self.distort(x, y + H);
        let (xn, yn) = self.distort(x, y - H);
        [
            [(xp - xm) / (2.0 * H), (xq - xn) / (2.0 * H)],
            [(yp - ym) / (2.0 * H), (yq - yn) / (2.0 * H)],
        ]
    }
}

/// The Kannala–Brandt fisheye of `cv::fisheye` and ROS's `equidistant`: a ray at angle
/// θ off the axis lands at distorted radius θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸).
/// θ is taken with `atan2`, so rays past 90° stay valid (OpenCV's `atan(r)` folds them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // each field is the OpenCV coefficient of its name
pub struct Fisheye {
    #[serde(default)]
    pub k1: f64,
    #[serde(default)]
    pub k2: f64,
    #[serde(default)]
    pub k3: f64,
    #[serde(default)]
    pub k4: f64,
}

impl Fisheye {
    /// The coefficients in OpenCV's order (4).
    pub fn coefficients(&self) -> [f64; 4] {
        [self.k1, self.k2, self.k3, self.k4]
    }

    /// θ_d(θ) and its derivative.
    fn theta_d(&self, t: f64) -> (f64, f64) {
        let t2 = t * t;
        let poly = 1.0 + t2 * (self.k1 + t2 * (self.k2 + t2 * (self.k3 + t2 * self.k4)));
        let dpoly = 1.0
            + t2 * (3.0 * self.k1
                + t2 * (5.0 * self.k2 + t2 * (7.0 * self.k3 + t2 * 9.0 * self.k4)));
        (t * poly, dpoly)
    }

    /// The angle up to which θ_d rises (at most π).
    pub fn valid_angle(&self) -> f64 {
        first_fall(0.0, std::f64::consts::PI, |t| self.theta_d(t).1 > 0.0)
    }
}

/// Angle steps of the scan for where a radial map stops rising.
const SCAN_STEPS: usize = 1800;
/// Bisection steps that locate it within the step found.
const BISECTIONS: usize = 60;

/// The first `t` in `(lo, hi]` where `rising` turns false, by a scan and bisection; `hi`
/// if it never does.
fn first_fall(lo: f64, hi: f64, rising: impl Fn(f64) -> bool) -> f64 {
    let step = (hi - lo) / SCAN_STEPS as f64;
    let mut prev = lo;
    for i in 1..=SCAN_STEPS {
        let t = lo + step * i as f64;
        if !rising(t) {
            let (mut a, mut b) = (prev, t);
            for _ in 0..BISECTIONS {
                let m = 0.5 * (a + b);
                if rising(m) { a = m } else { b = m }
            }
            return a;
        }
        prev = t;
    }
    hi
}

/// Largest angle off the axis a pinhole lens is asked about (tan of it bounds the scan
/// of the undistorted radius).
const PINHOLE_MAX_ANGLE: f64 = 89.5 * std::f64::consts::PI / 180.0;

/// Where a pinhole model's radial map r ↦ r·f(r²) stops rising (or its factor's
/// denominator reaches zero), as an undistorted radius; with `f` the factor and its
/// derivative in r², `None` at a pole.
fn pinhole_valid_radius(f: impl Fn(f64) -> Option<(f64, f64)>) -> f64 {
    let rising = |angle: f64| {
        let r = angle.tan();
        let r2 = r * r;
        f(r2).is_some_and(|(v, dv)| v > 0.0 && v + 2.0 * r2 * dv > 0.0)
    };
    first_fall(0.0, PINHOLE_MAX_ANGLE, rising).tan()
}

/// The distorted radius of the rising branch's end, for a radial factor.
fn pinhole_reach(f: impl Fn(f64) -> Option<(f64, f64)> + Copy) -> f64 {
    let r = pinhole_valid_radius(f);
    if r >= PINHOLE_MAX_ANGLE.tan() {
        return f64::INFINITY;
    }
    f(r * r).map_or(0.0, |(v, _)| r * v)
}

/// Newton iterations allowed when undoing lens distortion (the renderer's model keeps
/// its own count, [`crate::Distortion::undistort`]).
const CHECKED_MAX_ITERATIONS: usize = 50;
/// Residual, normalised units, at which the inverse has converged.
const TOLERANCE: f64 = 1e-12;

/// Newton's method on `distort(x, y) = (xd, yd)` from `start` with the 2x2 `jacobian`:
/// the last iterate and whether it met `tolerance` within `max_iterations`.
pub(crate) fn newton_2d(
    distort: impl Fn(f64, f64) -> (f64, f64),
    jacobian: impl Fn(f64, f64) -> [[f64; 2]; 2],
    target: (f64, f64),
    start: (f64, f64),
    max_iterations: usize,
    tolerance: f64,
) -> (f64, f64, bool) {
    let (xd, yd) = target;
    let (mut x, mut y) = start;
    for _ in 0..max_iterations {
        let (fx, fy) = distort(x, y);
        let (ex, ey) = (fx - xd, fy - yd);
        if ex.abs() < tolerance && ey.abs() < tolerance {
            return (x, y, true);
        }
        let [[a, b], [c, d]] = jacobian(x, y);
        let det = a * d - b * c;
        if det.abs() < 1e-12 {
            return (x, y, false);
        }
        x -= (d * ex - b * ey) / det;
        y -= (-c * ex + a * ey) / det;
    }
    let (fx, fy) = distort(x, y);
    let converged = (fx - xd).abs() < tolerance && (fy - yd).abs() < tolerance;
    (x, y, converged)
}

/// The rising branch's inverse of a pinhole model: the radial part first (bisection on
/// the radius, safe at any distortion), then Newton for the tangential terms; refused
/// outside the valid radius, an error if Newton does not converge.
fn pinhole_unproject(
    distort: impl Fn(f64, f64) -> (f64, f64),
    jacobian: impl Fn(f64, f64) -> [[f64; 2]; 2],
    radial: impl Fn(f64) -> Option<(f64, f64)> + Copy,
    xd: f64,
    yd: f64,
) -> Result<Vector3<f64>, LensError> {
    let rd = xd.hypot(yd);
    let r_valid = pinhole_valid_radius(radial);
    let reach = pinhole_reach(radial);
    if rd > reach {
        return Err(LensError::OutsideValidRadius {
            radius: rd,
            max: reach,
        });
    }
    // r·f(r²) = rd on [0, r_valid], where it rises.
    let g = |r: f64| radial(r * r).map_or(f64::INFINITY, |(v, _)| r * v);
    let (mut lo, mut hi) = (0.0, r_valid.min(PINHOLE_MAX_ANGLE.tan()));
    for _ in 0..BISECTIONS {
        let m = 0.5 * (lo + hi);
        if g(m) < rd { lo = m } else { hi = m }
    }
    let r0 = 0.5 * (lo + hi);
    let start = if rd > 0.0 {
        (xd * r0 / rd, yd * r0 / rd)
    } else {
        (0.0, 0.0)
    };
    let (x, y, converged) = newton_2d(
        &distort,
        jacobian,
        (xd, yd),
        start,
        CHECKED_MAX_ITERATIONS,
        TOLERANCE,
    );
    if !converged {
        let (fx, fy) = distort(x, y);
        return Err(LensError::NoConvergence {
            iterations: CHECKED_MAX_ITERATIONS,
            residual: (fx - xd).hypot(fy - yd),
        });
    }
    if x.hypot(y) > r_valid {
        return Err(LensError::OutsideValidRadius {
            radius: rd,
            max: reach,
        });
    }
    Ok(Vector3::new(x, y, 1.0).normalize())
}

/// `(x/z, y/z)` of a pinhole model's direction.
fn pinhole_normalised(p: &Vector3<f64>) -> Result<(f64, f64), LensError> {
    if p.z <= 0.0 {
        return Err(LensError::BehindCamera { depth: p.z });
    }
    Ok((p.x / p.z, p.y / p.z))
}

/// A pinhole model: its distortion of normalised coordinates, that map's Jacobian and
/// its radial factor (with the derivative in r²; `None` at a pole), from which
/// [`Lens`] follows.
trait Pinhole {
    fn distort_xy(&self, x: f64, y: f64) -> (f64, f64);
    fn jacobian_xy(&self, x: f64, y: f64) -> [[f64; 2]; 2];
    fn radial_factor(&self, r2: f64) -> Option<(f64, f64)>;
}

impl Pinhole for Distortion {
    fn distort_xy(&self, x: f64, y: f64) -> (f64, f64) {
        self.distort(x, y)
    }
    fn jacobian_xy(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        self.jacobian(x, y)
    }
    /// The radial factor `1 + k1 r² + k2 r⁴ + k3 r⁶` and its derivative in r².
    fn radial_factor(&self, r2: f64) -> Option<(f64, f64)> {
        Some((
            1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3)),
            self.k1 + r2 * (2.0 * self.k2 + 3.0 * self.k3 * r2),
        ))
    }
}

impl Pinhole for Rational {
    fn distort_xy(&self, x: f64, y: f64) -> (f64, f64) {
        self.distort(x, y)
    }
    fn jacobian_xy(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        self.jacobian(x, y)
    }
    /// The radial factor `(1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)` and
    /// its derivative in r²; `None` where the denominator is not positive (a pole).
    fn radial_factor(&self, r2: f64) -> Option<(f64, f64)> {
        let n = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let dn = self.k1 + r2 * (2.0 * self.k2 + 3.0 * self.k3 * r2);
        let d = 1.0 + r2 * (self.k4 + r2 * (self.k5 + r2 * self.k6));
        let dd = self.k4 + r2 * (2.0 * self.k5 + 3.0 * self.k6 * r2);
        (d > 0.0).then(|| (n / d, (dn * d - n * dd) / (d * d)))
    }
}

impl<T: Pinhole> Lens for T {
    fn project(&self, p: &Vector3<f64>) -> Result<[f64; 2], LensError> {
        let (x, y) = pinhole_normalised(p)?;
        let (xd, yd) = self.distort_xy(x, y);
        Ok([xd, yd])
    }
    fn unproject(&self, xd: f64, yd: f64) -> Result<Vector3<f64>, LensError> {
        pinhole_unproject(
            |x, y| self.distort_xy(x, y),
            |x, y| self.jacobian_xy(x, y),
            |r2| self.radial_factor(r2),
            xd,
            yd,
        )
    }
    fn valid_distorted_radius(&self) -> f64 {
        pinhole_reach(|r2| self.radial_factor(r2))
    }
}

/// Below this radius off the axis (relative to the depth) the fisheye is the pinhole
/// (OpenCV's 1e-8).
const FISHEYE_AXIS: f64 = 1e-8;

impl Lens for Fisheye {
    fn project(&self, p: &Vector3<f64>) -> Result<[f64; 2], LensError> {
        let rho = p.x.hypot(p.y);
        if p.z > 0.0 && rho < FISHEYE_AXIS * p.z {
            return Ok([p.x / p.z, p.y / p.z]);
        }
        let theta = rho.atan2(p.z);
        let s = self.theta_d(theta).0 / rho;
        Ok([p.x * s, p.y * s])
    }
    fn unproject(&self, xd: f64, yd: f64) -> Result<Vector3<f64>, LensError> {
        let rd = xd.hypot(yd);
        let t_max = self.valid_angle();
        let reach = self.theta_d(t_max).0;
        if rd > reach {
            return Err(LensError::OutsideValidRadius {
                radius: rd,
                max: reach,
            });
        }
        if rd == 0.0 {
            return Ok(Vector3::z());
        }
        // Newton kept inside the bracket [lo, hi] where θ_d − rd changes sign.
        let (mut lo, mut hi) = (0.0, t_max);
        let mut t = rd.min(t_max);
        let mut residual = f64::INFINITY;
        for _ in 0..CHECKED_MAX_ITERATIONS {
            let (v, dv) = self.theta_d(t);
            residual = v - rd;
            if residual.abs() < TOLERANCE {
                let s = t.sin() / rd;
                return Ok(Vector3::new(xd * s, yd * s, t.cos()));
            }
            if residual < 0.0 {
                lo = t
            } else {
                hi = t
            }
            let next = t - residual / dv;
            t = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
        }
        Err(LensError::NoConvergence {
            iterations: CHECKED_MAX_ITERATIONS,
            residual: residual.abs(),
        })
    }
    fn valid_distorted_radius(&self) -> f64 {
        self.theta_d(self.valid_angle()).0
    }
}

/// One of the lens models, with its coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum LensModel {
    /// OpenCV's default, k1, k2, p1, p2, k3 (ROS `plumb_bob`): the renderer's model.
    OpenCv(Distortion),
    /// The rational model with the thin prism (ROS `rational_polynomial` without it).
    Rational(Rational),
    /// Kannala–Brandt (ROS `equidistant`, `cv::fisheye`).
    Fisheye(Fisheye),
}

impl Default for LensModel {
    fn default() -> Self {
        Self::OpenCv(Distortion::default())
    }
}

impl LensModel {
    fn lens(&self) -> &dyn Lens {
        match self {
            Self::OpenCv(d) => d,
            Self::Rational(r) => r,
            Self::Fisheye(f) => f,
        }
    }

    /// The coefficients in OpenCV's order: 5 (k1 k2 p1 p2 k3), 8 (rational), 12
    /// (rational with a thin prism) or 4 (fisheye k1..k4).
    pub fn coefficients(&self) -> Vec<f64> {
        match self {
            Self::OpenCv(d) => vec![d.k1, d.k2, d.p1, d.p2, d.k3],
            Self::Rational(r) if r.has_no_prism() => r.coefficients()[..8].to_vec(),
            Self::Rational(r) => r.coefficients().to_vec(),
            Self::Fisheye(f) => f.coefficients().to_vec(),
        }
    }

    /// The names of [`LensModel::coefficients`], in their order.
    pub fn coefficient_names(&self) -> &'static [&'static str] {
        const PINHOLE: [&str; 12] = [
            "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4",
        ];
        match self {
            Self::Fisheye(_) => &["k1", "k2", "k3", "k4"],
            _ => &PINHOLE[..self.coefficients().len()],
        }
    }

    /// The name ROS's `distortion_model` gives it (the thin prism has none there).
    pub fn ros_name(&self) -> Option<&'static str> {
        match self {
            Self::OpenCv(_) => Some(PLUMB_BOB),
            Self::Rational(r) if r.has_no_prism() => Some(RATIONAL_POLYNOMIAL),
            Self::Rational(_) => None,
            Self::Fisheye(_) => Some(EQUIDISTANT),
        }
    }
}

/// ROS's name of OpenCV's default model.
pub const PLUMB_BOB: &str = "plumb_bob";
/// ROS's name of the rational model.
pub const RATIONAL_POLYNOMIAL: &str = "rational_polynomial";
/// ROS's name of the Kannala–Brandt fisheye.
pub const EQUIDISTANT: &str = "equidistant";

impl Lens for LensModel {
    fn project(&self, p: &Vector3<f64>) -> Result<[f64; 2], LensError> {
        self.lens().project(p)
    }
    fn unproject(&self, xd: f64, yd: f64) -> Result<Vector3<f64>, LensError> {
        self.lens().unproject(xd, yd)
    }
    fn valid_distorted_radius(&self) -> f64 {
        self.lens().valid_distorted_radius()
    }
}

/// A camera's intrinsics in pixels with any lens model: OpenCV's camera matrix (fx and
/// fy apart, no skew) and distortion, and the image size.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LensIntrinsics {
    /// Width, px.
    pub width_px: u32,
    /// Height, px.
    pub height_px: u32,
    /// Focal length along u, px.
    pub fx_px: f64,
    /// Focal length along v, px.
    pub fy_px: f64,
    /// Principal point, px (pixel centres at integers).
    pub principal_point_px: [f64; 2],
    /// The lens model and its coefficients.
    pub model: LensModel,
}

/// Relative difference of fx and fy that the renderer's model (one focal length) takes,
/// as their mean.
pub const MAX_ASPECT_DIFFERENCE: f64 = 0.01;

impl LensIntrinsics {
    /// The pixel form of the renderer's intrinsics (fx = fy, OpenCV's default model).
    pub fn of(k: &Intrinsics) -> Self {
        let f = k.focal_px();
        Self {
            width_px: k.width_px,
            height_px: k.height_px,
            fx_px: f,
            fy_px: f,
            principal_point_px: k.principal_point(),
            model: LensModel::OpenCv(k.distortion),
        }
    }

    /// The renderer's and the predictor's model on a sensor of pitch `pixel_pitch_m`:
    /// only OpenCV's default model, with fx and fy within [`MAX_ASPECT_DIFFERENCE`]
    /// (taken as their mean); any other model is refused, named.
    pub fn to_intrinsics(&self, pixel_pitch_m: f64) -> Result<Intrinsics, LensError> {
        let LensModel::OpenCv(distortion) = self.model else {
            return Err(LensError::NotRenderable(format!(
                "the `{}` lens model cannot be rendered or used by the predictor yet: they \
                 carry OpenCV's default model (plumb_bob: k1, k2, p1, p2, k3) only",
                self.model_name()
            )));
        };
        let (fx, fy) = (self.fx_px, self.fy_px);
        if (fx - fy).abs() > MAX_ASPECT_DIFFERENCE * fx.min(fy) {
            return Err(LensError::NotRenderable(format!(
                "fx = {fx} px and fy = {fy} px differ by more than {} %: the renderer and \
                 the predictor have square pixels (calibrate with --fix-aspect)",
                100.0 * MAX_ASPECT_DIFFERENCE
            )));
        }
        let f = if fx == fy { fx } else { 0.5 * (fx + fy) };
        Ok(Intrinsics {
            width_px: self.width_px,
            height_px: self.height_px,
            pixel_pitch_m,
            focal_length_m: f * pixel_pitch_m,
            principal_point_px: Some(self.principal_point_px),
            distortion,
        })
    }

    /// The model's name: `distortion_model`'s for ROS, `thin_prism` for the rational
    /// model with a prism.
    pub fn model_name(&self) -> &'static str {
        self.model.ros_name().unwrap_or("thin_prism")
    }

    /// Projects a camera-frame point to pixels.
    pub fn project_camera_point(&self, p: &Vector3<f64>) -> Result<[f64; 2], LensError> {
        let [xd, yd] = self.model.project(p)?;
        let [cx, cy] = self.principal_point_px;
        Ok([self.fx_px * xd + cx, self.fy_px * yd + cy])
    }

    /// The unit camera-frame direction through a pixel (refused outside the valid
    /// radius, an error if the inverse does not converge).
    pub fn pixel_to_direction(&self, u: f64, v: f64) -> Result<Vector3<f64>, LensError> {
        let [cx, cy] = self.principal_point_px;
        self.model
            .unproject((u - cx) / self.fx_px, (v - cy) / self.fy_px)
    }

    /// The largest distorted normalised radius of the image: that of its farthest corner
    /// (the outer edge of the corner pixel) from the principal point.
    pub fn image_radius(&self) -> f64 {
        let [cx, cy] = self.principal_point_px;
        let (w, h) = (f64::from(self.width_px), f64::from(self.height_px));
        [
            (-0.5, -0.5),
            (w - 0.5, -0.5),
            (-0.5, h - 0.5),
            (w - 0.5, h - 0.5),
        ]
        .iter()
        .map(|&(u, v)| ((u - cx) / self.fx_px).hypot((v - cy) / self.fy_px))
        .fold(0.0, f64::max)
    }

    /// The largest distorted normalised radius of the model's rising branch
    /// ([`Lens::valid_distorted_radius`]).
    pub fn valid_radius(&self) -> f64 {
        self.model.valid_distorted_radius()
    }

    /// Whether the radial map rises over the whole image (every pixel has one ray on the
    /// rising branch): a fit whose distortion turns back inside the image (a known
    /// failure of k3 and rational fits at the corners) is not.
    pub fn monotonic_in_image(&self) -> bool {
        self.valid_radius() >= self.image_radius()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rational() -> Rational {
        Rational::from_coefficients(&[
            -0.3, 0.1, 1e-3, -5e-4, -0.01, 0.05, 0.01, 0.002, 1e-4, -2e-4, 3e-4, -1e-4,
        ])
    }

    /// Every model's inverse undoes its projection across its field, to 1e-10.
    #[test]
    fn unproject_inverts_project() {
        let d = Distortion {
            k1: -0.35,
            k2: 0.12,
            k3: -0.015,
            p1: 1e-3,
            p2: -5e-4,
        };
        let f = Fisheye {
            k1: -0.01,
            k2: 0.002,
            k3: -0.0005,
            k4: 0.0001,
        };
        let models = [LensModel::OpenCv(d), LensModel::Rational(rational())];
        for m in models {
            for &(x, y) in &[(0.0, 0.0), (0.5, 0.3), (-0.4, 0.35), (0.1, -0.6)] {
                let p = Vector3::new(x, y, 1.0);
                let [xd, yd] = m.project(&p).unwrap();
                let back = m.unproject(xd, yd).unwrap();
                assert!(
                    (back - p.normalize()).norm() < 1e-10,
                    "{m:?} {x},{y}: {back:?}"
                );
            }
        }
        // Rays up to 100 degrees off the axis (past 90: z < 0).
        for deg in [0.0f64, 10.0, 45.0, 89.0, 91.0, 100.0] {
            let t = deg.to_radians();
            let p = Vector3::new(t.sin() * 0.6, t.sin() * 0.8, t.cos());
            let [xd, yd] = f.project(&p).unwrap();
            let back = f.unproject(xd, yd).unwrap();
            assert!((back - p).norm() < 1e-10, "{deg}: {back:?}");
        }
    }

    /// Outside the rising branch the inverse refuses, with an error, not a wrong answer.
    #[test]
    fn outside_the_valid_radius_is_refused() {
        // 1 − 0.5 r²: r(1 − 0.5 r²) peaks at r = 1/√(1.5), distorted radius 0.5443.
        let d = Distortion {
            k1: -0.5,
            ..Distortion::default()
        };
        let reach = d.valid_distorted_radius();
        let peak = 1.0 / 1.5f64.sqrt();
        assert!(
            (reach - peak * (1.0 - 0.5 * peak * peak)).abs() < 1e-9,
            "{reach}"
        );
        assert!(d.unproject(0.5, 0.0).is_ok());
        assert!(matches!(
            d.unproject(0.56, 0.0),
            Err(LensError::OutsideValidRadius { .. })
        ));
        // A pinhole model cannot image behind the camera.
        assert!(matches!(
            d.project(&Vector3::new(0.0, 0.0, -1.0)),
            Err(LensError::BehindCamera { .. })
        ));
        // θ(1 − 0.1 θ²) rises up to θ = 1/√0.3 (105.4 deg).
        let f = Fisheye {
            k1: -0.1,
            ..Fisheye::default()
        };
        let t = 1.0 / 0.3f64.sqrt();
        assert!((f.valid_angle() - t).abs() < 1e-9);
        assert!(matches!(
            f.unproject(t * (1.0 - 0.1 * t * t) + 1e-3, 0.0),
            Err(LensError::OutsideValidRadius { .. })
        ));
    }

    /// The renderer's side refuses what it cannot render, naming it.
    #[test]
    fn only_the_renderers_model_converts() {
        let k = Intrinsics::ueye(8e-3);
        let l = LensIntrinsics::of(&k);
        assert_eq!(
            l.to_intrinsics(k.pixel_pitch_m).unwrap(),
            Intrinsics {
                principal_point_px: Some(k.principal_point()),
                ..k
            }
        );
        let fish = LensIntrinsics {
            model: LensModel::Fisheye(Fisheye::default()),
            ..l
        };
        let e = fish.to_intrinsics(6e-6).unwrap_err().to_string();
        assert!(e.contains("equidistant") && e.contains("plumb_bob"), "{e}");
        let wide = LensIntrinsics {
            fy_px: l.fx_px * 1.05,
            ..l
        };
        assert!(
            wide.to_intrinsics(6e-6)
                .unwrap_err()
                .to_string()
                .contains("--fix-aspect")
        );
    }

    /// A fit whose radial map turns back inside the image is flagged.
    #[test]
    fn monotonic_in_image() {
        let mut l = LensIntrinsics {
            width_px: 640,
            height_px: 480,
            fx_px: 500.0,
            fy_px: 500.0,
            principal_point_px: [319.5, 239.5],
            model: LensModel::OpenCv(Distortion {
                k1: -0.2,
                ..Distortion::default()
            }),
        };
        // Corner radius 0.8; r(1 − 0.2 r²) reaches 0.861 at r = 1.29.
        assert!(l.monotonic_in_image());
        l.model = LensModel::OpenCv(Distortion {
            k1: -0.5,
            ..Distortion::default()
        });
        assert!(!l.monotonic_in_image());
    }
}
