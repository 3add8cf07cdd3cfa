//! Headless wgpu rendering of the cameras' synthetic monochrome frames: the ground
//! truth the tracker is tested against.
//!
//! # Rendering model
//! - **Geometry** is analytic and ray-cast per pixel in WGSL compute shaders (one
//!   submission and one readback per batch): the floor plane `z = floor_z_m` and the back
//!   wall `x = back_wall_x_m` (procedural tiles and value noise), axis-aligned boxes
//!   (launcher, gantry portal), the gripper disc (a short cylinder along X, centre per
//!   frame), an optional checkerboard target, and the ball: an exact sphere, textured
//!   with `assets/tennis_ball.png` (equirectangular, sampled through the ball's rotation
//!   quaternion, so the seam turns as it spins). World: metres, X flight direction, Z up.
//! - **Shading** is Lambert with one directional key light plus ambient, in radiance
//!   units (a white surface facing the key light has radiance `key + ambient`, 1 by
//!   default). No shadows, no inter-reflection.
//! - **Lens**: each pixel's ray goes through the [`catchbench_camera::Camera`]: the pixel
//!   centre (OpenCV convention, centres at integers) is undistorted by Newton iterations
//!   on the Brown–Conrady model, then rotated by the pose. Geometry is expressed relative
//!   to the focal point, with the ball's offset computed in f64 before the f32 GPU math.
//! - **Anti-aliasing and motion blur**: every pixel averages a stratified 2x2 grid of
//!   sub-pixel rays for the background; inside the ball's bounding box each of those
//!   cells is split 2x2 again (16 rays per pixel) and every ray is tested against every
//!   ball sample of the exposure (coverage, hidden where the cell's static surface is
//!   nearer); each sample is shaded once per pixel, at the centroid of the sub-rays that
//!   hit it (MSAA-style centroid sampling). So the ball's edge is anti-aliased and
//!   blurred along its path while static pixels stay bit-identical to a ball-free frame.
//!   That is [`BallExposure::Sampled`]. [`BallExposure::Swept`] computes the same
//!   integral in closed form from the ball's mid-exposure state: each sub-ray's time
//!   under the moving ball solved exactly (a quadratic in time), the shading integrated
//!   by 2-point Gauss–Legendre panels along each pixel's path over the texture, with
//!   the sampled method's centroid rule at each node; against 256 samples it is within
//!   1 DN everywhere where 8 samples are not (`tests/gpu/swept.rs`).
//! - **Passes** (see `renderer/`): the static scene's noise-free radiance (all but the
//!   ball and the gripper) is traced once per camera pose into a cache on the device
//!   (tiles of 8x8 pixels, as requests first need them); per frame, a gripper pass
//!   re-traces the gripper's bounding box with the gripper where the request puts it, a
//!   ball pass covers only the ball's bounding box, and the main pass applies the sensor
//!   model to every pixel. Separate
//!   passes, because llvmpipe/lavapipe run both sides of every branch (masked SIMD).
//! - **Sensor** ([`SensorModel`]): electrons `e = min(L v k t, full_well)` with `L` the
//!   pixel's mean radiance, `v` cos^4 vignetting, `k` electrons per radiance-second and
//!   `t` the exposure; with noise on, Gaussian shot noise (variance `e`) and read noise;
//!   then `DN = clamp(round(black + gain e), 0, 255)`. Noise comes from a PCG hash of
//!   (seed, sensor pixel index, component), so a request always gives the same bytes on
//!   one machine, and an ROI is exactly the crop of the full frame.
//!
//! # Accuracy
//! The rendered ball's centroid agrees with [`catchbench_camera::Camera::project`] to
//! < 0.1 px and its silhouette's minor semi-axis with the exact `f R / sqrt(Z^2 - R^2)`
//! (Z: depth) to < 0.25 px, at 2.5 to 6 m, with and without distortion (f32 math
//! contributes ~1e-4 px). `apparent_radius_px` equals that on the optical axis but is
//! `cos(theta)` smaller off it (it uses the distance, not the depth). Across drivers,
//! f32 transcendental functions may differ by an ulp, so goldens are compared with a
//! tolerance, not bytewise.

mod context;
mod error;
mod renderer;
mod request;
mod scene;
mod sensor;

pub use context::{BACKEND_ENV_VAR, BackendChoice, GpuContext, NO_ADAPTER_HINT};
pub use error::RenderError;
pub use renderer::{MAX_BALL_SAMPLES, MAX_BOXES, RenderTimings, Renderer, gripper_window};
pub use request::{BallExposure, BallMotion, BallSample, FrameRequest};
pub use scene::{
    BoxPrim, CHECKER_BLACK_ALBEDO, CHECKER_WHITE_ALBEDO, Checkerboard, Disc, Lighting,
    PlaneMaterial, SceneGeometry, TENNIS_BALL_RADIUS_M,
};
pub use sensor::SensorModel;

use catchbench_camera::Frame;
use std::path::Path;

/// Writes a frame as an 8-bit grey PNG of its ROI's size.
pub fn write_png_grey(frame: &Frame, path: impl AsRef<Path>) -> Result<(), RenderError> {
    let path = path.as_ref();
    image::save_buffer_with_format(
        path,
        &frame.pixels,
        frame.roi.width,
        frame.roi.height,
        image::ExtendedColorType::L8,
        image::ImageFormat::Png,
    )
    .map_err(|source| RenderError::Png {
        path: path.to_owned(),
        source,
    })
}

/// Reads a PNG as 8-bit grey: `(pixels, width, height)`, row-major.
pub fn read_png_grey(path: impl AsRef<Path>) -> Result<(Vec<u8>, u32, u32), RenderError> {
    let path = path.as_ref();
    let img = image::open(path)
        .map_err(|source| RenderError::Png {
            path: path.to_owned(),
            source,
        })?
        .to_luma8();
    let (w, h) = img.dimensions();
    Ok((img.into_raw(), w, h))
}
