//! `catchbench render`: one camera A frame of throw `seed` at sim time `t`, and its
//! ground truth as a sidecar (`F.json`): the object's world position, the true camera's
//! intrinsics and pose, the true pixel centre and the apparent radius.

use std::path::Path;

use catchbench_camera::{Camera, Point3, Roi};
use catchbench_render::{FrameRequest, Renderer};
use catchbench_scene::Scene;
use serde::Serialize;

use crate::BenchError;
use crate::rng::{Stream, stream};
use crate::setup::sensor_model;
use crate::throw::{ball_samples, physics_throw};

/// The sidecar of a rendered frame: the ground truth behind it.
#[derive(Clone, Debug, Serialize)]
pub struct FrameTruth {
    /// Scene name.
    pub scene: String,
    /// Throw seed.
    pub seed: u64,
    /// Camera name.
    pub camera: String,
    /// Exposure mid-time, s.
    pub t_mid_s: f64,
    /// The object's centre at the mid-time, world m.
    pub object_position_m: [f64; 3],
    /// The object's radius, m.
    pub object_radius_m: f64,
    /// The true camera (intrinsics with distortion, and pose).
    pub camera_true: Camera,
    /// Projection of the centre through the true camera, px (none: behind it).
    pub center_px: Option<[f64; 2]>,
    /// Apparent radius (minor semi-axis of the silhouette), px.
    pub radius_px: Option<f64>,
    /// Whether the centre projects onto the sensor.
    pub in_view: bool,
}

/// Renders camera A at `t_s` of throw `seed` (full frame, the scene's sensor model),
/// writes `out` (8-bit grey PNG) and the sidecar next to it (`out` with `.json`).
pub fn render_snapshot(
    scene: &Scene,
    seed: u64,
    t_s: f64,
    renderer: &mut Renderer,
    out: &Path,
) -> Result<FrameTruth, BenchError> {
    let flight = physics_throw(scene, seed)?.flight;
    let cam = scene.cameras.a.camera();
    let sensor = sensor_model(&scene.cameras.a.sensor);
    let ball_samples = ball_samples(
        &flight,
        t_s,
        sensor.exposure_s,
        scene.cameras.a.sensor.blur_samples,
    );
    // A noise seed of its own, from the throw's sensor stream keyed by the time, so
    // that a render of one throw at one time is reproducible.
    let noise_seed: u64 = rand::RngExt::random(&mut stream(seed ^ t_s.to_bits(), Stream::Sensor));
    let frame = renderer
        .render(&[FrameRequest {
            camera_name: "a".to_owned(),
            camera: cam,
            roi: Roi::full(cam.intrinsics.width_px, cam.intrinsics.height_px),
            t_mid_s: t_s,
            ball_samples,
            gripper_center_m: Some([
                scene.gate.x_m,
                scene.gantry.center_m[0],
                scene.gantry.center_m[1],
            ]),
            sensor,
            noise_seed,
        }])?
        .pop()
        .ok_or_else(|| BenchError::Scene {
            scene: scene.name.clone(),
            reason: "the renderer returned no frame".to_owned(),
        })?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| BenchError::Io {
            path: dir.to_owned(),
            source,
        })?;
    }
    catchbench_render::write_png_grey(&frame, out)?;
    let p = flight.state_at(t_s).position_m;
    let c = Point3::new(p[0], p[1], p[2]);
    let center_px = cam.project(&c).ok();
    let truth = FrameTruth {
        scene: scene.name.clone(),
        seed,
        camera: "a".to_owned(),
        t_mid_s: t_s,
        object_position_m: p,
        object_radius_m: scene.object.radius_m,
        camera_true: cam,
        center_px,
        radius_px: cam.apparent_radius_px(&c, scene.object.radius_m).ok(),
        in_view: center_px.is_some_and(|uv| cam.in_view(uv, 0.0)),
    };
    let json = serde_json::to_string_pretty(&truth).map_err(|source| BenchError::Json {
        what: "frame sidecar",
        source,
    })?;
    let side = out.with_extension("json");
    std::fs::write(&side, json + "\n").map_err(|source| BenchError::Io { path: side, source })?;
    Ok(truth)
}
