//! `catchbench render`: one frame of camera A or B of throw `seed` at sim time `t`, and
//! its ground truth as a sidecar (`F.json`): the object's world position, both cameras'
//! true intrinsics and pose, the true pixel centre and the apparent radius in the
//! rendered camera.

use std::path::Path;

use catchbench_camera::{Camera, Point3, Roi};
use catchbench_render::{FrameRequest, Renderer};
use catchbench_scene::{RoiSpec, Scene};
use serde::Serialize;

use crate::BenchError;
use crate::setup::ball_exposure;
use crate::setup::sensor_model;
use crate::throw::{gripper_home, physics_throw};
use catchbench_recorded::RecordedError;
use catchbench_study::{Stream, stream};

/// Which camera of the set-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraId {
    /// Camera A: frontal, full frame.
    A,
    /// Camera B: lateral, its ROI of a few rows.
    B,
}

impl CameraId {
    /// The camera's name in frames and records ("a", "b").
    pub fn name(self) -> &'static str {
        match self {
            CameraId::A => "a",
            CameraId::B => "b",
        }
    }
}

/// The sidecar of a rendered frame: the ground truth behind it.
#[derive(Clone, Debug, Serialize)]
pub struct FrameTruth {
    /// Scene name.
    pub scene: String,
    /// Throw seed.
    pub seed: u64,
    /// Camera name ("a" or "b").
    pub camera: String,
    /// Exposure mid-time, s.
    pub t_mid_s: f64,
    /// The object's centre at the mid-time, world m.
    pub object_position_m: [f64; 3],
    /// The object's radius, m.
    pub object_radius_m: f64,
    /// The rendered camera, true (intrinsics with distortion, and pose).
    pub camera_true: Camera,
    /// Camera A, true.
    pub camera_a_true: Camera,
    /// Camera B, true (none: the scene has no `[cameras.b]`).
    pub camera_b_true: Option<Camera>,
    /// The sensor region the PNG covers (B: its ROI; A: the full sensor). Pixel
    /// coordinates below are full-sensor; the PNG's pixel (i, j) is sensor pixel
    /// (x_px + i, y_px + j).
    pub roi: RoiSpec,
    /// Projection of the centre through the rendered camera, full-sensor px (none:
    /// behind it).
    pub center_px: Option<[f64; 2]>,
    /// Apparent radius (minor semi-axis of the silhouette), px.
    pub radius_px: Option<f64>,
    /// Whether the centre projects onto the sensor.
    pub in_view: bool,
    /// Whether the centre projects into `roi`.
    pub in_roi: bool,
}

/// Renders `camera` at `t_s` of throw `seed` (camera A: the full frame; camera B: its
/// ROI; the scene's sensor model), writes `out` (8-bit grey PNG) and the sidecar next
/// to it (`out` with `.json`).
pub fn render_snapshot(
    scene: &Scene,
    seed: u64,
    camera: CameraId,
    t_s: f64,
    renderer: &mut Renderer,
    out: &Path,
) -> Result<FrameTruth, BenchError> {
    let (cam, spec_sensor, roi) = match camera {
        CameraId::A => {
            let c = scene.cameras.a.camera();
            let roi = Roi::full(c.intrinsics.width_px, c.intrinsics.height_px);
            (c, &scene.cameras.a.sensor, roi)
        }
        CameraId::B => {
            let b = scene.cameras.b.as_ref().ok_or_else(|| BenchError::Scene {
                scene: scene.name.clone(),
                reason: "the scene has no [cameras.b]".to_owned(),
            })?;
            (b.camera(), &b.sensor, b.roi.roi())
        }
    };
    let flight = physics_throw(scene, seed)?.flight;
    let sensor = sensor_model(spec_sensor);
    let ball = ball_exposure(&flight, t_s, spec_sensor);
    // A noise seed of its own, from the throw's sensor stream keyed by the time (and
    // the camera), so that a render of one throw at one time is reproducible.
    let key = match camera {
        CameraId::A => t_s.to_bits(),
        CameraId::B => t_s.to_bits().rotate_left(1) ^ 0xB,
    };
    let noise_seed: u64 = rand::RngExt::random(&mut stream(seed ^ key, Stream::Sensor));
    let frame = renderer
        .render(&[FrameRequest {
            camera_name: camera.name().to_owned(),
            camera: cam,
            roi,
            t_mid_s: t_s,
            ball,
            // Camera A's frames show the gripper at home; camera B's the gate without
            // it, as in the loop and the range experiment.
            gripper_center_m: (camera == CameraId::A).then(|| gripper_home(scene)),
            sensor,
            noise_seed,
        }])?
        .pop()
        .ok_or_else(|| BenchError::Scene {
            scene: scene.name.clone(),
            reason: "the renderer returned no frame".to_owned(),
        })?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| {
            BenchError::from(RecordedError::Io {
                path: dir.to_owned(),
                source,
            })
        })?;
    }
    catchbench_render::write_png_grey(&frame, out)?;
    let p = flight.state_at(t_s).position_m;
    let c = Point3::new(p[0], p[1], p[2]);
    let center_px = cam.project(&c).ok();
    let in_roi = center_px.is_some_and(|[u, v]| {
        u >= f64::from(roi.x0) - 0.5
            && u <= f64::from(roi.x0) + f64::from(roi.width) - 0.5
            && v >= f64::from(roi.y0) - 0.5
            && v <= f64::from(roi.y0) + f64::from(roi.height) - 0.5
    });
    let truth = FrameTruth {
        scene: scene.name.clone(),
        seed,
        camera: camera.name().to_owned(),
        t_mid_s: t_s,
        object_position_m: p,
        object_radius_m: scene.object.radius_m,
        camera_true: cam,
        camera_a_true: scene.cameras.a.camera(),
        camera_b_true: scene.cameras.b.as_ref().map(|b| b.camera()),
        roi: RoiSpec {
            x_px: roi.x0,
            y_px: roi.y0,
            width_px: roi.width,
            height_px: roi.height,
        },
        center_px,
        radius_px: cam.apparent_radius_px(&c, scene.object.radius_m).ok(),
        in_view: center_px.is_some_and(|uv| cam.in_view(uv, 0.0)),
        in_roi,
    };
    let json = serde_json::to_string_pretty(&truth).map_err(|source| BenchError::Json {
        what: "frame sidecar",
        source,
    })?;
    let side = out.with_extension("json");
    std::fs::write(&side, json + "\n")
        .map_err(|source| BenchError::from(RecordedError::Io { path: side, source }))?;
    Ok(truth)
}
