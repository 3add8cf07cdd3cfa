//! `catchbench render`: one camera frame of a throw at a sim time, with its ground truth
//! beside it as JSON.

use std::path::PathBuf;

use catchbench_bench::CameraId;
use catchbench_render::{GpuContext, Renderer};
use clap::{Args, ValueEnum};

use crate::common::{Failure, SceneArgs, backend, bad_flag, load};

/// `catchbench render`'s flags.
#[derive(Args, Debug)]
pub(crate) struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Camera: `a` (frontal, full frame) or `b` (lateral, its ROI).
    #[arg(long, value_enum, default_value_t = Camera::A)]
    camera: Camera,
    /// Exposure mid-time on the sim clock, s.
    #[arg(long)]
    time: f64,
    /// Throw seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output PNG; the sidecar goes next to it with `.json`.
    #[arg(long)]
    out: PathBuf,
    /// wgpu backend: auto, vulkan or gl.
    #[arg(long)]
    backend: Option<String>,
}

/// The cameras `--camera` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Camera {
    /// The frontal camera A.
    A,
    /// The lateral camera B.
    B,
}

impl Camera {
    fn id(self) -> CameraId {
        match self {
            Camera::A => CameraId::A,
            Camera::B => CameraId::B,
        }
    }
}

/// Runs `catchbench render`.
pub(crate) fn run(args: RenderArgs) -> Result<(), Failure> {
    let RenderArgs {
        scene,
        camera,
        time,
        seed,
        out,
        backend: backend_flag,
    } = args;
    let camera_id = camera.id();
    if !time.is_finite() || time < 0.0 {
        return Err(bad_flag("--time", format!("{time}: must be a time >= 0 s")));
    }
    let s = load(&scene)?;
    if camera_id == CameraId::B && s.cameras.b.is_none() {
        return Err(bad_flag(
            "--camera",
            format!("`b`: {} has no [cameras.b]", scene.scene.display()),
        ));
    }
    let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
    let mut renderer = Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?;
    let t = catchbench_bench::render_snapshot(&s, seed, camera_id, time, &mut renderer, &out)?;
    println!(
        "{}: camera {} at t = {} s: object at ({:.4}, {:.4}, {:.4}) m, pixel {:?}, radius {:?} px",
        out.display(),
        camera_id.name(),
        t.t_mid_s,
        t.object_position_m[0],
        t.object_position_m[1],
        t.object_position_m[2],
        t.center_px,
        t.radius_px
    );
    Ok(())
}
