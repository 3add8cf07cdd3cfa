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

/// The ball's state at the exposure's mid-time: its pose and its velocities, which carry
/// it over the exposure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallMotion {
    /// The pose at mid-exposure.
    pub pose: BallSample,
    /// Velocity of the centre, world m/s.
    pub velocity_m_s: [f64; 3],
    /// Angular velocity, world rad/s.
    pub angular_velocity_rad_s: [f64; 3],
}

/// How the ball appears in a frame, and how its motion blur is computed.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum BallExposure {
    /// No ball (a background frame).
    #[default]
    Absent,
    /// The ball swept over the whole exposure from its mid-exposure state, at constant
    /// velocity and spin (over a 0.5 ms exposure gravity and drag bend the path by less
    /// than a micrometre). Each sub-ray's time under the ball is solved exactly (the
    /// squared distance from the moving centre to the ray is a quadratic in time); its
    /// shading is integrated by Gauss–Legendre panels along the pixel's path over the
    /// ball's texture. The default of the bench.
    Swept(BallMotion),
    /// Ball poses at sub-frame times spread over the exposure; radiance is averaged over
    /// them. The reference the swept exposure is held against (with many samples).
    Sampled(Vec<BallSample>),
}

impl BallExposure {
    /// No ball in the frame.
    pub fn is_absent(&self) -> bool {
        match self {
            Self::Absent => true,
            Self::Swept(_) => false,
            Self::Sampled(s) => s.is_empty(),
        }
    }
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
    /// The ball over the exposure (its motion blur); [`BallExposure::Absent`]: none.
    pub ball: BallExposure,
    /// Gripper disc centre, world metres; `None` hides it.
    pub gripper_center_m: Option<[f64; 3]>,
    /// The sensor.
    pub sensor: SensorModel,
    /// Seed of the frame's noise (same request and seed: same bytes).
    pub noise_seed: u64,
}
