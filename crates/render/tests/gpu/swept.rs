//! The swept (closed-form) exposure against the sampled one as its reference: with 256
//! poses over the exposure (the most a request may carry; 64 would do, the issue's
//! floor), the sampled average is the exposure integral to ~1/256 of a sub-ray's
//! coverage, and the swept ball must agree with it within 1 DN on at least 99.9 % of
//! the pixels and within 2 DN everywhere: on the golden frame (`golden::paper_request`'s
//! ball, noise on, so that the comparison is of what the tracker sees) and on frames at
//! the fastest blur a bench camera sees (camera B, 0.25 m from a ball crossing at
//! 12 m/s, spinning at 100 rev/s), with and without lens distortion, the ball partly
//! behind the gripper disc. Both methods trace the same 16 sub-rays per pixel, so this
//! holds the time integral (coverage and shading) and nothing else.

use crate::common::ctx;
use crate::golden::paper_request;
use catchbench_camera::{Camera, Distortion, Frame, Intrinsics, Pose, Roi};
use catchbench_render::{
    BallExposure, BallMotion, BallSample, FrameRequest, Renderer, SceneGeometry, SensorModel,
    TENNIS_BALL_RADIUS_M,
};
use nalgebra::{UnitQuaternion, Vector3};

/// Poses of the sampled reference.
const REFERENCE_SAMPLES: u32 = 256;

/// The ball's state at mid-exposure: centre, velocity, orientation and world spin.
struct Motion {
    center_m: [f64; 3],
    velocity_m_s: [f64; 3],
    rotation: UnitQuaternion<f64>,
    omega_rad_s: [f64; 3],
}

impl Motion {
    fn pose_at(&self, dt: f64) -> BallSample {
        let w = Vector3::from(self.omega_rad_s);
        let q = UnitQuaternion::from_scaled_axis(w * dt) * self.rotation;
        let c = self.center_m;
        let v = self.velocity_m_s;
        BallSample {
            center_m: [c[0] + v[0] * dt, c[1] + v[1] * dt, c[2] + v[2] * dt],
            rotation_xyzw: [q.i, q.j, q.k, q.w],
            radius_m: TENNIS_BALL_RADIUS_M,
        }
    }

    fn swept(&self) -> BallExposure {
        BallExposure::Swept(BallMotion {
            pose: self.pose_at(0.0),
            velocity_m_s: self.velocity_m_s,
            angular_velocity_rad_s: self.omega_rad_s,
        })
    }

    /// Poses at the midpoints of `n` equal parts of `exposure_s`.
    fn sampled(&self, n: u32, exposure_s: f64) -> BallExposure {
        BallExposure::Sampled(
            (0..n)
                .map(|k| self.pose_at(((f64::from(k) + 0.5) / f64::from(n) - 0.5) * exposure_s))
                .collect(),
        )
    }
}

/// Pixels differing by more than 1 DN (fraction) and the largest difference, DN.
fn differences(a: &Frame, b: &Frame) -> (f64, u8) {
    let d: Vec<u8> = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(&x, &y)| x.abs_diff(y))
        .collect();
    let over = d.iter().filter(|&&x| x > 1).count() as f64 / d.len() as f64;
    (over, d.iter().copied().max().unwrap_or(0))
}

/// Renders `base` with the swept ball, the reference and (for the record) the sampled
/// ball at 8 poses, and holds the swept against the reference.
fn check_against_reference(renderer: &mut Renderer, base: &FrameRequest, m: &Motion, what: &str) {
    let exposure_s = base.sensor.exposure_s;
    let with = |ball: BallExposure| FrameRequest {
        ball,
        ..base.clone()
    };
    let frames = renderer
        .render(&[
            with(m.swept()),
            with(m.sampled(REFERENCE_SAMPLES, exposure_s)),
            with(m.sampled(8, exposure_s)),
            with(BallExposure::Absent),
        ])
        .unwrap();
    let moved = frames[1]
        .pixels
        .iter()
        .zip(&frames[3].pixels)
        .filter(|(a, b)| a.abs_diff(**b) > 8)
        .count();
    let (over, max) = differences(&frames[0], &frames[1]);
    let (over8, max8) = differences(&frames[2], &frames[1]);
    eprintln!(
        "{what}: the ball changes {moved} px; swept vs {REFERENCE_SAMPLES} samples: {:.4} % \
         of pixels > 1 DN, max {max} DN; 8 samples vs the reference: {:.4} %, max {max8} DN",
        over * 100.0,
        over8 * 100.0
    );
    assert!(
        moved > 200,
        "{what}: the ball is not in the frame ({moved} px)"
    );
    assert!(
        over <= 1e-3,
        "{what}: {:.4} % of pixels > 1 DN",
        over * 100.0
    );
    assert!(max <= 2, "{what}: a pixel {max} DN off");
}

#[test]
fn swept_matches_many_samples_on_the_golden_frame() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &SceneGeometry::paper_like(3.0)).unwrap();
    // golden::paper_request's ball: (1.5, 0, 1.15) m at mid-exposure, (6, 0, 1.5) m/s,
    // turned 0.7 rad about Y and spinning at 50 rev/s about Y.
    let m = Motion {
        center_m: [1.5, 0.0, 1.15],
        velocity_m_s: [6.0, 0.0, 1.5],
        rotation: UnitQuaternion::from_scaled_axis(Vector3::y() * 0.7),
        omega_rad_s: [0.0, 2.0 * std::f64::consts::PI * 50.0, 0.0],
    };
    let base = paper_request();
    check_against_reference(&mut renderer, &base, &m, "golden frame");
}

/// Camera B's place: beside the gate, 0.25 m from the path, looking across it, with the
/// gripper disc in the view.
fn camera_b(distortion: Distortion) -> Camera {
    let mut intrinsics = Intrinsics::ueye(3.5e-3);
    intrinsics.distortion = distortion;
    Camera {
        intrinsics,
        pose: Pose {
            position_m: [3.0, -0.25, 1.2],
            yaw_rad: std::f64::consts::FRAC_PI_2,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        },
    }
}

#[test]
fn swept_matches_many_samples_at_the_fastest_blur() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &SceneGeometry::paper_like(3.0)).unwrap();
    for (distortion, what) in [
        (Distortion::default(), "fastest blur, pinhole"),
        (
            Distortion {
                k1: -0.12,
                k2: 0.02,
                p1: 1e-3,
                ..Distortion::default()
            },
            "fastest blur, barrel distortion",
        ),
    ] {
        let cam = camera_b(distortion);
        let m = Motion {
            // Crossing the view at 12 m/s, rising, spinning at 100 rev/s about a
            // tilted axis; part of it in front of the gripper disc at the gate.
            center_m: [2.98, 0.0, 1.21],
            velocity_m_s: [12.0, 0.3, 1.0],
            rotation: UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.5)),
            omega_rad_s: [150.0, 500.0, -300.0],
        };
        let base = FrameRequest {
            camera_name: "b".to_owned(),
            camera: cam,
            roi: Roi {
                x0: 0,
                y0: 176,
                width: 752,
                height: 128,
            },
            t_mid_s: 0.0,
            ball: BallExposure::Absent,
            gripper_center_m: Some([3.03, 0.0, 1.25]),
            sensor: SensorModel::default(),
            noise_seed: 7,
        };
        check_against_reference(&mut renderer, &base, &m, what);
    }
}
