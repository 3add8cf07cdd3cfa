//! Synthetic throws with known truth, shared by the integration tests.
// Test helpers: each test binary uses a subset, and a failed set-up should panic.
#![allow(dead_code, clippy::unwrap_used)]

pub mod world;

use catchbench_camera::{Camera, Intrinsics, Pose};
use catchbench_predict::{Drag3d, FlightModel, PaperFlight, PixelObservation};
use nalgebra::Point3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Launch point W, m.
pub const W: [f64; 3] = [0.0, 0.0, 1.0];
/// Gripper plane, m.
pub const X_G: f64 = 3.0;
/// Launch time, s.
pub const T_LAUNCH: f64 = 0.25;
/// Launch speed along X, m/s.
pub const V0: f64 = 10.0;
/// Launch vertical speed, m/s.
pub const VZ0: f64 = 1.6;
/// Horizontal slope dy/dx of the XY line.
pub const SLOPE_Y: f64 = 0.03;
/// Camera A's frame rate, Hz.
pub const FPS: f64 = 87.0;
/// The deadline after launch (Section V: 160 ms), s.
pub const DEADLINE_S: f64 = 0.16;
/// Time after launch of the first frame, s.
pub const FIRST_FRAME_S: f64 = 0.01;
/// Truth integration step, s (100x finer than the default).
pub const TRUTH_STEP_S: f64 = 5e-6;

/// Camera A, frontal, 3.5 m beyond the gripper plane, slightly tilted and distorted.
pub fn camera() -> Camera {
    let mut intrinsics = Intrinsics::ueye(8e-3);
    intrinsics.distortion.k1 = -0.08;
    intrinsics.distortion.p1 = 2e-4;
    intrinsics.principal_point_px = Some([380.2, 236.7]);
    Camera {
        intrinsics,
        pose: Pose {
            position_m: [6.5, 0.08, 1.25],
            yaw_rad: std::f64::consts::PI + 0.01,
            pitch_rad: 0.03,
            roll_rad: 0.004,
        },
    }
}

pub fn model() -> FlightModel {
    FlightModel::paper_tennis_ball()
}

/// Frame times (absolute) up to the deadline.
pub fn frame_times() -> Vec<f64> {
    (0..)
        .map(|i| T_LAUNCH + FIRST_FRAME_S + f64::from(i) / FPS)
        .take_while(|&t| t <= T_LAUNCH + DEADLINE_S + 1e-12)
        .collect()
}

/// Closed form of eq. 3: flight distance at dt.
pub fn s_closed(model: &FlightModel, v0: f64, dt: f64) -> f64 {
    let c = model.k_over_m();
    (1.0 + c * v0 * dt).ln() / c
}

/// Closed form of eq. 3 inverted.
pub fn t_closed(model: &FlightModel, v0: f64, s: f64) -> f64 {
    let c = model.k_over_m();
    ((c * s).exp() - 1.0) / (c * v0)
}

/// The predictor's own model: x by eq. 3, y on the straight XY line, z by eq. 13.
pub fn paper_truth(model: &FlightModel, t: f64) -> [f64; 3] {
    let dt = t - T_LAUNCH;
    let s = s_closed(model, V0, dt);
    let fine = PaperFlight::new(*model, TRUTH_STEP_S);
    let (z, _) = fine.vertical_at(W[2], VZ0, T_LAUNCH, t);
    [W[0] + s, W[1] + SLOPE_Y * s, z]
}

/// The paper model's crossing of the gripper plane: (y, z, t_g).
pub fn paper_truth_crossing(model: &FlightModel) -> (f64, f64, f64) {
    let t_g = T_LAUNCH + t_closed(model, V0, X_G - W[0]);
    let p = paper_truth(model, t_g);
    (p[1], p[2], t_g)
}

/// Full 3-D drag truth with launch velocity (V0, V0 * SLOPE_Y, VZ0).
pub fn drag3d_velocity() -> [f64; 3] {
    [V0, V0 * SLOPE_Y, VZ0]
}

pub fn drag3d_truth(model: &FlightModel, ts: &[f64]) -> Vec<[f64; 3]> {
    let dts: Vec<f64> = ts.iter().map(|t| t - T_LAUNCH).collect();
    Drag3d::new(model, TRUTH_STEP_S).positions_at(W, drag3d_velocity(), &dts)
}

pub fn drag3d_truth_crossing(model: &FlightModel) -> (f64, f64, f64) {
    let (y, z, dt) = Drag3d::new(model, TRUTH_STEP_S)
        .crossing(W, drag3d_velocity(), X_G)
        .unwrap();
    (y, z, T_LAUNCH + dt)
}

/// Projects truth positions to pixel observations.
pub fn observe(camera: &Camera, ts: &[f64], ps: &[[f64; 3]]) -> Vec<PixelObservation> {
    ts.iter()
        .zip(ps)
        .map(|(&t_s, p)| {
            let [u_px, v_px] = camera.project(&Point3::from(*p)).unwrap();
            assert!(camera.in_view([u_px, v_px], 0.0), "truth out of view");
            PixelObservation { t_s, u_px, v_px }
        })
        .collect()
}

/// Seeded Gaussian pixel noise.
pub struct Noise(ChaCha8Rng);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(ChaCha8Rng::seed_from_u64(seed))
    }

    /// A standard normal sample (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1: f64 = 1.0 - self.0.random::<f64>();
        let u2: f64 = self.0.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    pub fn perturb(&mut self, obs: &[PixelObservation], sigma_px: f64) -> Vec<PixelObservation> {
        obs.iter()
            .map(|o| PixelObservation {
                t_s: o.t_s,
                u_px: o.u_px + sigma_px * self.normal(),
                v_px: o.v_px + sigma_px * self.normal(),
            })
            .collect()
    }
}

/// Sample standard deviation about the mean.
pub fn sd(xs: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Root mean square.
pub fn rms(xs: &[f64]) -> f64 {
    (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt()
}
