//! Shared fixtures: the device, cameras, requests.

use catchbench_camera::{Camera, Intrinsics, Pose, Roi};
use catchbench_render::{BallExposure, BallSample, FrameRequest, GpuContext, SensorModel};
use std::sync::OnceLock;

/// The device for all tests; a missing adapter panics with `RenderError::NoAdapter`'s
/// message (which names the package to install), so the test fails rather than skips.
pub fn ctx() -> GpuContext {
    static CTX: OnceLock<Result<GpuContext, String>> = OnceLock::new();
    match CTX.get_or_init(|| GpuContext::from_env_blocking().map_err(|e| e.to_string())) {
        Ok(c) => c.clone(),
        Err(e) => panic!("{e}"),
    }
}

/// The paper's camera A: frontal, 8 mm lens, focal point at (6, 0, 1.4), facing -X.
pub fn camera_a(pitch_rad: f64) -> Camera {
    Camera {
        intrinsics: Intrinsics::ueye(8e-3),
        pose: Pose {
            position_m: [6.0, 0.0, 1.4],
            yaw_rad: std::f64::consts::PI,
            pitch_rad,
            roll_rad: 0.0,
        },
    }
}

/// The identity rotation.
pub const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

/// A request with noise off unless the sensor says otherwise, the ball averaged over
/// `samples` (none: no ball).
pub fn request(
    camera: Camera,
    roi: Roi,
    samples: Vec<BallSample>,
    sensor: SensorModel,
) -> FrameRequest {
    FrameRequest {
        camera_name: "a".to_owned(),
        camera,
        roi,
        t_mid_s: 0.0,
        ball: BallExposure::Sampled(samples),
        gripper_center_m: None,
        sensor,
        noise_seed: 1,
    }
}

/// The default sensor without noise.
pub fn quiet_sensor() -> SensorModel {
    SensorModel {
        noise: false,
        ..SensorModel::default()
    }
}

/// A static ball at `center_m`.
pub fn ball_at(center_m: [f64; 3]) -> Vec<BallSample> {
    vec![BallSample {
        center_m,
        rotation_xyzw: IDENTITY,
        radius_m: catchbench_render::TENNIS_BALL_RADIUS_M,
    }]
}
