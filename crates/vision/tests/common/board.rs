//! A checkerboard rendered on the CPU with a known truth, shared by the corner finder's
//! and the calibration's tests (`calib_corners.rs`, `calib_wide_angle.rs`): each pixel's
//! SS x SS jittered samples are cast through the lens onto the board plane (black
//! squares 0.04, white 0.9, a white margin of one square, 0.3 beyond), then 2 DN noise.
#![allow(dead_code, clippy::unwrap_used)] // test helpers: a failure should panic

use catchbench_vision::calib::Board;
use nalgebra::{Rotation3, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// A standard normal draw (Box–Muller).
pub fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The board turned by `(ax, ay, az)` with its centre at `centre` (camera frame, m):
/// `p_camera = r p_board + t`.
pub fn pose(
    ax: f64,
    ay: f64,
    az: f64,
    centre: [f64; 3],
    b: &Board,
) -> (Rotation3<f64>, Vector3<f64>) {
    let r = Rotation3::from_euler_angles(ax, ay, az);
    let c = Vector3::new(
        0.5 * f64::from(b.cols) * b.square_m,
        0.5 * f64::from(b.rows) * b.square_m,
        0.0,
    );
    (r, Vector3::from(centre) - r * c)
}

/// Albedo of the board plane at `(a, bb)` squares from its origin.
fn albedo(b: &Board, a: f64, bb: f64) -> f64 {
    let (cols, rows) = (f64::from(b.cols), f64::from(b.rows));
    if a >= 0.0 && a < cols && bb >= 0.0 && bb < rows {
        if (a.floor() as i64 + bb.floor() as i64) % 2 == 0 {
            0.04
        } else {
            0.9
        }
    } else if a >= -1.0 && a <= cols + 1.0 && bb >= -1.0 && bb <= rows + 1.0 {
        0.9
    } else {
        0.3
    }
}

/// How a board image is sampled: the image size, the samples per pixel side, the ray
/// (camera frame, z = 1) through a pixel position, the sub-pixel jitter in [0, 1).
pub struct Sampling<'a> {
    pub width: usize,
    pub height: usize,
    pub samples: usize,
    pub ray: &'a dyn Fn(f64, f64) -> Vector3<f64>,
    pub jitter: &'a mut dyn FnMut() -> f64,
}

/// Renders the board at `p_camera = r p_board + t`, noise from `noise`.
pub fn render(
    b: &Board,
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
    s: Sampling,
    noise: &mut ChaCha8Rng,
) -> Vec<u8> {
    let n = r * Vector3::z();
    let r_inv = r.inverse();
    let ss = s.samples;
    let mut img = vec![0u8; s.width * s.height];
    for v in 0..s.height {
        for u in 0..s.width {
            let mut acc = 0.0;
            for sy in 0..ss {
                for sx in 0..ss {
                    let pu = u as f64 - 0.5 + (sx as f64 + (s.jitter)()) / ss as f64;
                    let pv = v as f64 - 0.5 + (sy as f64 + (s.jitter)()) / ss as f64;
                    let d = (s.ray)(pu, pv);
                    let k = n.dot(t) / n.dot(&d);
                    let q = r_inv * (d * k - t);
                    acc += albedo(b, q.x / b.square_m, q.y / b.square_m);
                }
            }
            let dn = 8.0 + 200.0 * acc / (ss * ss) as f64 + 2.0 * gauss(noise);
            img[v * s.width + u] = dn.round().clamp(0.0, 255.0) as u8;
        }
    }
    img
}
