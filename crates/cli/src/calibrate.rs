//! `catchbench calibrate`: camera A from rendered checkerboard views (Section IV-A), or
//! any camera from photographs of a board (`--images`), written as CAMERA.toml, OpenCV's
//! YAML or ROS's camera_info.

use std::path::PathBuf;

use anyhow::Context as _;
use catchbench_recorded::calibration::{FitFlags, FitModel};
use catchbench_render::GpuContext;
use catchbench_scene::Scene;
use clap::{Args, ValueEnum};

use crate::common::{Failure, SceneArgs, backend, bad_flag, load};

/// The lens models `--model` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ModelArg {
    /// OpenCV's default: k1, k2, p1, p2, k3, fx and fy apart (ROS plumb_bob).
    Opencv,
    /// The rational model: k1..k6, p1, p2 (ROS rational_polynomial).
    Rational,
    /// Kannala-Brandt: k1..k4 (cv::fisheye, ROS equidistant).
    Fisheye,
    /// OpenCV's default model restricted to k1 and k2 (p1 = p2 = k3 = 0).
    K1k2,
}

/// `catchbench calibrate`'s flags.
#[derive(Args, Debug)]
pub(crate) struct CalibrateArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Where to write the calibrated camera; point `cameras.a.calibration` at it.
    /// `.yml`/`.yaml`: OpenCV's FileStorage YAML (camera_matrix,
    /// distortion_coefficients, image_width, image_height); else CAMERA.toml.
    #[arg(long)]
    out: PathBuf,
    /// Format of --out: toml, opencv or ros (ROS's camera_info YAML). Default: by the
    /// extension of --out.
    #[arg(long, value_name = "FORMAT")]
    format: Option<String>,
    /// Calibrate from these images (PNG, JPEG or PGM, 8- or 16-bit, all of one size,
    /// any camera) instead of rendered views; a directory stands for its .png, .pgm
    /// and .jpg files, sorted by name. Each image left out is named with the reason.
    #[arg(long, num_args = 1.., value_name = "DIR|FILES")]
    images: Vec<PathBuf>,
    /// With --images: the sensor's pixel pitch, um. Without it the camera is written
    /// in pixels (all that projection needs).
    #[arg(long, value_name = "UM", requires = "images")]
    pixel_pitch_um: Option<f64>,
    /// With --images: the board's inner corners, COLSxROWS (default 9x6, the rendered
    /// procedure's 10 x 7-square board).
    #[arg(long, value_name = "COLSxROWS", requires = "images")]
    board: Option<String>,
    /// With --images: the side of a square, mm (default 60).
    #[arg(long, requires = "images")]
    square_mm: Option<f64>,
    /// With --images: CSV of the views whose board lay at a measured world pose
    /// (`file,origin_x_m,origin_y_m,origin_z_m,x_axis_x,...,y_axis_z`: the outer corner
    /// of black square (0, 0) and the board's x and y axes in the world frame); they
    /// anchor the camera's world pose. Without it only the intrinsics are written.
    #[arg(long, value_name = "CSV", requires = "images")]
    world_views: Option<PathBuf>,
    /// With --images: the lens model to fit.
    #[arg(long, value_enum, default_value_t = ModelArg::Opencv, requires = "images")]
    model: ModelArg,
    /// With --images: hold k3 at zero (OpenCV's CALIB_FIX_K3; the fisheye's k3 too).
    #[arg(long, requires = "images")]
    fix_k3: bool,
    /// With --images: fx = fy (OpenCV's CALIB_FIX_ASPECT_RATIO from a ratio of 1).
    #[arg(long, requires = "images")]
    fix_aspect: bool,
    /// With --images: hold p1 and p2 at zero (OpenCV's CALIB_ZERO_TANGENT_DIST; not with
    /// the fisheye, which has none).
    #[arg(long, requires = "images")]
    zero_tangent: bool,
    /// With --images: write the camera even when the fitted distortion is not monotonic
    /// inside the image (its radial map turns back before the image's corners, so
    /// pixels there have two rays); without it such a calibration is reported, not
    /// written.
    #[arg(long, requires = "images")]
    accept_non_monotonic: bool,
    /// Also write the rendered views to DIR (view_NN.png, and world_views.csv for the
    /// views at known world poses), for `--images DIR --world-views DIR/world_views.csv`.
    #[arg(long, value_name = "DIR", conflicts_with = "images")]
    save_views: Option<PathBuf>,
    /// wgpu backend: auto, vulkan or gl.
    #[arg(long)]
    backend: Option<String>,
}

/// Runs `catchbench calibrate`.
pub(crate) fn run(args: CalibrateArgs) -> Result<(), Failure> {
    let CalibrateArgs {
        scene,
        out,
        format,
        images,
        pixel_pitch_um,
        board,
        square_mm,
        world_views,
        save_views,
        backend: backend_flag,
        model,
        fix_k3,
        fix_aspect,
        zero_tangent,
        accept_non_monotonic,
    } = args;
    let s = load(&scene)?;
    let format = catchbench_recorded::camera_file::CameraFormat::choose(format.as_deref(), &out)
        .map_err(|e| bad_flag("--format", e))?;
    if images.is_empty() {
        calibrate_rendered(
            &s,
            &out,
            format,
            save_views.as_deref(),
            backend_flag.as_deref(),
        )?;
    } else {
        let mut spec = catchbench_recorded::calibration::BoardSpec::default();
        if let Some(b) = &board {
            (spec.inner_cols, spec.inner_rows) =
                catchbench_recorded::calibration::BoardSpec::parse_size(b)
                    .map_err(|e| bad_flag("--board", e))?;
        }
        if let Some(mm) = square_mm {
            if !(mm.is_finite() && mm > 0.0) {
                return Err(bad_flag("--square-mm", format!("{mm}: must be > 0 mm")));
            }
            spec.square_m = mm * 1e-3;
        }
        let fit = FitModel::from(model).options(FitFlags {
            fix_k3,
            fix_aspect,
            zero_tangent,
        })?;
        let r = catchbench_recorded::calibration::calibrate_from_images(
            &s,
            &images,
            &spec,
            world_views.as_deref(),
            pixel_pitch_um.map(|um| um * 1e-6),
            &fit,
        )?;
        calibrate_images(&s, &r, format, &out, accept_non_monotonic)?;
    }
    Ok(())
}

impl From<ModelArg> for FitModel {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Opencv => Self::OpenCv,
            ModelArg::Rational => Self::Rational,
            ModelArg::Fisheye => Self::Fisheye,
            ModelArg::K1k2 => Self::K1k2,
        }
    }
}

/// `calibrate` from rendered views: writes CAMERA.toml and prints the errors against the
/// ground truth.
fn calibrate_rendered(
    s: &Scene,
    out: &std::path::Path,
    format: catchbench_recorded::camera_file::CameraFormat,
    save_views: Option<&std::path::Path>,
    backend_flag: Option<&str>,
) -> Result<(), Failure> {
    let ctx = GpuContext::new_blocking(backend(backend_flag)?)?;
    let (cal, r) = catchbench_bench::calibrate_camera_a_with(s, &ctx, save_views)?;
    if cal.camera()?.is_none() {
        return Err(anyhow::anyhow!("the calibration gave no world pose").into());
    }
    let text = catchbench_recorded::camera_file::camera_file_text(
        &cal,
        true,
        format,
        &format!(
            "Camera A of {}, calibrated by `catchbench calibrate` from {} rendered checkerboard views.\n\
             RMS reprojection {:.4} px.",
            s.name, r.views, r.rms_px
        ),
    )?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "{} views: RMS reprojection {:.3} px; against the ground truth: corners {:.3} px RMS, \
         focal length {:+.3} px, principal point ({:+.3}, {:+.3}) px, position {:.3} mm, \
         yaw/pitch/roll {:.4}/{:.4}/{:.4} deg",
        r.views,
        r.rms_px,
        r.corner_rms_px,
        r.focal_error_px,
        r.principal_point_error_px[0],
        r.principal_point_error_px[1],
        1e3 * r.position_error_m,
        r.angle_errors_deg[0],
        r.angle_errors_deg[1],
        r.angle_errors_deg[2]
    );
    if let Some(d) = save_views {
        eprintln!("wrote the views to {}", d.display());
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// `calibrate --images`: writes the camera file (intrinsics only without world views)
/// and prints the fit, and the differences from the scene's camera A when the images are
/// its size.
fn calibrate_images(
    s: &Scene,
    r: &catchbench_recorded::calibration::ImageCalibration,
    format: catchbench_recorded::camera_file::CameraFormat,
    out: &std::path::Path,
    accept_non_monotonic: bool,
) -> Result<(), Failure> {
    for (_, why) in &r.skipped {
        eprintln!("warning: skipped: {why}");
    }
    let cal = &r.calibration;
    let (w, h) = r.image_size_px;
    print_fit(r);
    let monotonic = cal.lens.monotonic_in_image();
    if !monotonic {
        eprintln!(
            "warning: the fitted distortion is not monotonic inside the image: its radial \
             map turns back at normalised radius {:.4}, short of the image's corners at \
             {:.4} (pixels there have two rays; a known failure of fits with many radial \
             terms, k3 and rational ones above all, whose corners do not reach the image's \
             corners)",
            cal.lens.valid_radius(),
            cal.lens.image_radius()
        );
        if !accept_non_monotonic {
            return Err(bad_flag(
                "--accept-non-monotonic",
                format!(
                    "not given: {} not written (fit another --model, add --fix-k3, or \
                     take more views reaching the image's corners)",
                    out.display()
                ),
            ));
        }
    }
    let text = catchbench_recorded::camera_file::camera_file_text(
        cal,
        r.pixel_pitch_m.is_some(),
        format,
        &format!(
            "Calibrated by `catchbench calibrate --images` from {} images of {w}x{h} px \
             ({} at known world poses), lens model {}.\nRMS reprojection {:.4} px.{}",
            r.used.len(),
            r.world_views.len(),
            cal.lens.model_name(),
            cal.rms_px,
            if monotonic {
                ""
            } else {
                "\nThe distortion is not monotonic inside the image (--accept-non-monotonic)."
            }
        ),
    )?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    if s.cameras.a.intrinsics.width_px != w || s.cameras.a.intrinsics.height_px != h {
        eprintln!(
            "note: the images are {w}x{h} px, the scene's camera A is {}x{} px",
            s.cameras.a.intrinsics.width_px, s.cameras.a.intrinsics.height_px
        );
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// Prints a calibration from images: the fit, each intrinsic with its standard
/// deviation, the RMS of each image, and the differences from the scene's camera A when
/// the images are its size.
fn print_fit(r: &catchbench_recorded::calibration::ImageCalibration) {
    let cal = &r.calibration;
    let (w, h) = r.image_size_px;
    let vs = |d: &catchbench_recorded::calibration::CameraDifference| {
        format!(
            " ({:+.3} px against the scene's camera A; principal point ({:+.3}, {:+.3}) px off)",
            d.focal_error_px, d.principal_point_error_px[0], d.principal_point_error_px[1]
        )
    };
    let pose = match &cal.pose {
        Some(p) => {
            let against = match r
                .vs_scene
                .and_then(|d| d.position_error_m.zip(d.angle_errors_deg))
            {
                Some((dp, a)) => format!(
                    "; against the scene's camera A: position {:.3} mm, angles \
                     {:.4}/{:.4}/{:.4} deg",
                    1e3 * dp,
                    a[0],
                    a[1],
                    a[2]
                ),
                None => String::new(),
            };
            format!(
                "position ({:.4}, {:.4}, {:.4}) m, yaw/pitch/roll {:.4}/{:.4}/{:.4} deg{against}",
                p.position_m[0],
                p.position_m[1],
                p.position_m[2],
                p.yaw_rad.to_degrees(),
                p.pitch_rad.to_degrees(),
                p.roll_rad.to_degrees(),
            )
        }
        None => "world pose unknown (no --world-views view): intrinsics only".to_owned(),
    };
    let k = &cal.lens;
    let sd = &cal.sd;
    let [cx, cy] = k.principal_point_px;
    println!(
        "{} of {} images ({} skipped, {} at known world poses), {w}x{h} px, lens model {}: \
         RMS reprojection {:.3} px; fx {:.3} ± {:.3} px, fy {:.3} ± {:.3} px{}; principal \
         point ({cx:.3} ± {:.3}, {cy:.3} ± {:.3}) px; {pose}",
        r.used.len(),
        r.used.len() + r.skipped.len(),
        r.skipped.len(),
        r.world_views.len(),
        k.model_name(),
        cal.rms_px,
        k.fx_px,
        sd.fx_px,
        k.fy_px,
        sd.fy_px,
        r.vs_scene.as_ref().map(vs).unwrap_or_default(),
        sd.principal_point_px[0],
        sd.principal_point_px[1],
    );
    let names = k.model.coefficient_names();
    let coeffs: Vec<String> = names
        .iter()
        .zip(k.model.coefficients())
        .zip(&sd.coefficients)
        .map(|((n, v), s)| format!("{n} {v:.6} ± {s:.6}"))
        .collect();
    println!("distortion: {}", coeffs.join(", "));
    for (f, rms) in r.used.iter().zip(&cal.per_view_rms_px) {
        println!("  {}: RMS {rms:.3} px", f.display());
    }
}
