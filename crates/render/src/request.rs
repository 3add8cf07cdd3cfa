//! What to render: one camera, one ROI, the ball over the exposure.

use crate::SensorModel;
use catchbench_camera::{Camera, Roi};

/// The ball's pose at one instant inside the exposure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallSample {
    /// Centre, world metres.
    pub center_m: [f64; 3],
    /// Orientation (body to world) as a unit quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
    /// The ball's radius, m (the flown ball's: a ball set's balls differ).
    pub radius_m: f64,
}

/// One frame to render.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameRequest {
    /// Camera name, copied to the frame ("a", "b").
    pub camera_name: String,
    /// Ground-truth camera.
    pub camera: Camera,
    /// Sensor region to render.
    pub roi: Roi,
    /// Exposure mid-time, seconds on the sim clock (copied to the frame).
    pub t_mid_s: f64,
    /// Ball poses at sub-frame times spread over the exposure; radiance is averaged over
    /// them (motion blur). Empty: no ball (e.g. a background frame).
    pub ball_samples: Vec<BallSample>,
    /// Gripper disc centre, world metres; `None` hides it.
    pub gripper_center_m: Option<[f64; 3]>,
    /// The sensor.
    pub sensor: SensorModel,
    /// Seed of the frame's noise (same request and seed: same bytes).
    pub noise_seed: u64,
}
