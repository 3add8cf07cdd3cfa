//! Calibration from real photographs against OpenCV on the very same files.
//!
//! `assets/opencv-left/` holds OpenCV's own sample photographs `left01.jpg` ...
//! `left09.jpg` (640 x 480 JPEG, a 9 x 6-corner board of 25 mm squares, a wide-angle lens
//! with k1 about -0.28) and `opencv.json`, OpenCV's figures for them
//! (`tools/calib-compare`: findChessboardCorners, cornerSubPix, calibrateCamera with
//! CALIB_FIX_ASPECT_RATIO, which is our camera model: square pixels, no skew, k1 k2 p1
//! p2 k3). The images path of `catchbench calibrate` must reach the targets:
//! boards found >= 90 % of OpenCV's, focal length within 1 % of OpenCV's, principal
//! point within 5 px, RMS reprojection <= 1.25x OpenCV's. At least 97 % of our corners
//! must also lie within 1 px of one of OpenCV's (the same corners, found by other means;
//! OpenCV's own few outliers aside).
//!
//! The camera files OpenCV writes (`opencv_camera.yml`, by cv2.FileStorage) and the ROS
//! `camera_info` layout (`ros_camera.yaml`) must read back as OpenCV's numbers, and ours
//! must read back as what we wrote; OpenCV must read our YAML as we do. No Python is
//! needed: the files are committed.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use catchbench_camera::{LensIntrinsics, LensModel};
use catchbench_recorded::calibration::{BoardSpec, FitFlags, FitModel, calibrate_from_images};
use catchbench_recorded::camera_file::parse_camera_yaml;
use serde_json::Value;

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/opencv-left")
}

fn golden() -> Value {
    serde_json::from_str(&std::fs::read_to_string(assets().join("opencv.json")).unwrap()).unwrap()
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("opencv.json: no {key}"))
}

#[test]
fn photographs_calibrate_as_opencv_does() {
    let g = golden();
    let cv = &g["calibration_fixed_aspect"];
    let scene = catchbench_scene::load_scene(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml"),
        &[],
    )
    .unwrap();
    let board = BoardSpec {
        inner_cols: 9,
        inner_rows: 6,
        square_m: 0.025,
    };
    // OpenCV's default model with fx = fy, the flags of OpenCV's figures here.
    let fit = FitModel::OpenCv
        .options(FitFlags {
            fix_aspect: true,
            ..FitFlags::default()
        })
        .unwrap();
    let r = calibrate_from_images(&scene, &[assets()], &board, None, None, &fit).unwrap();
    for (f, why) in &r.skipped {
        eprintln!("skipped {}: {why}", f.display());
    }
    let images = g["images"].as_array().unwrap();
    let cv_found = images.iter().filter(|i| i["found"] == true).count();
    let cal = &r.calibration;
    let k = &cal.intrinsics().unwrap();
    let (f, [cx, cy]) = (k.focal_px(), k.principal_point());
    let (f_cv, cx_cv, cy_cv) = (num(cv, "fx_px"), num(cv, "cx_px"), num(cv, "cy_px"));
    let (rms_cv, k1_cv) = (num(cv, "rms_px"), num(cv, "k1"));
    let pp_px = ((cx - cx_cv).powi(2) + (cy - cy_cv).powi(2)).sqrt();
    eprintln!(
        "ours: {} of {} boards, f = {f:.3} px, c = ({cx:.3}, {cy:.3}) px, k1 = {:.4}, RMS {:.4} px",
        r.used.len(),
        images.len(),
        k.distortion.k1,
        cal.rms_px
    );
    eprintln!(
        "OpenCV {}: {cv_found} boards, f = {f_cv:.3} px, c = ({cx_cv:.3}, {cy_cv:.3}) px, \
         k1 = {k1_cv:.4}, RMS {rms_cv:.4} px",
        g["opencv_version"]
    );
    eprintln!(
        "targets: boards {:.1} % of OpenCV's (>= 90), focal {:+.3} % (within 1), principal \
         point {pp_px:.3} px off (within 5), RMS {:.3}x OpenCV's (<= 1.25)",
        100.0 * r.used.len() as f64 / cv_found as f64,
        100.0 * (f - f_cv) / f_cv,
        cal.rms_px / rms_cv
    );
    assert_eq!(r.image_size_px, (640, 480));
    assert!(r.pixel_pitch_m.is_none() && cal.pose.is_none());
    assert!(
        r.used.len() as f64 >= 0.9 * cv_found as f64,
        "{} boards, OpenCV {cv_found}",
        r.used.len()
    );
    assert!(
        (f - f_cv).abs() <= 0.01 * f_cv,
        "focal {f} px, OpenCV {f_cv} px"
    );
    assert!(pp_px <= 5.0, "principal point {pp_px} px from OpenCV's");
    assert!(
        cal.rms_px <= 1.25 * rms_cv,
        "RMS {} px, OpenCV {rms_cv} px",
        cal.rms_px
    );

    // The same corners as OpenCV's, image by image (OpenCV may order them from the
    // other end, so each of ours is matched to the nearest of OpenCV's).
    let mut worst = 0.0f64;
    let (mut se, mut n, mut far) = (0.0, 0usize, 0usize);
    for path in &r.used {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let entry = images.iter().find(|i| i["file"] == name.as_str()).unwrap();
        let theirs: Vec<[f64; 2]> = entry["corners_px"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
            .collect();
        let ours = catchbench_recorded::calibration::detect_corners_in(path, &board).unwrap();
        assert_eq!(ours.len(), theirs.len());
        let mut image_worst = (0.0f64, 0usize);
        for (k, p) in ours.iter().enumerate() {
            let d = theirs
                .iter()
                .map(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
            far += usize::from(d > 1.0);
            if d > image_worst.0 {
                image_worst = (d, k);
            }
            se += d * d;
            n += 1;
        }
        eprintln!(
            "{name}: worst corner {:.3} px from OpenCV's (corner {})",
            image_worst.0, image_worst.1
        );
    }
    eprintln!(
        "corners against OpenCV's: RMS {:.4} px, worst {worst:.4} px, {far} of {n} more \
         than 1 px apart",
        (se / n as f64).sqrt()
    );
    // OpenCV's own corner 45 of left02.jpg lies 4.7 px off OpenCV's own calibration (its
    // 11 x 11 cornerSubPix window reaches past the square): the few corners that differ
    // are OpenCV's outliers, not ours (see docs/calibration.md).
    assert!(
        100 * far <= 3 * n,
        "{far} of {n} corners more than 1 px from OpenCV's"
    );
}

fn opencv_camera() -> LensIntrinsics {
    let cv = &golden()["calibration_fixed_aspect"];
    LensIntrinsics {
        width_px: 640,
        height_px: 480,
        fx_px: num(cv, "fx_px"),
        fy_px: num(cv, "fy_px"),
        principal_point_px: [num(cv, "cx_px"), num(cv, "cy_px")],
        model: LensModel::OpenCv(catchbench_camera::Distortion {
            k1: num(cv, "k1"),
            k2: num(cv, "k2"),
            p1: num(cv, "p1"),
            p2: num(cv, "p2"),
            k3: num(cv, "k3"),
        }),
    }
}

fn close(a: &LensIntrinsics, b: &LensIntrinsics, rel: f64) -> bool {
    let c = |x: f64, y: f64| (x - y).abs() <= rel * x.abs().max(y.abs()).max(1e-12);
    let (da, db) = (a.model.coefficients(), b.model.coefficients());
    (a.width_px, a.height_px) == (b.width_px, b.height_px)
        && c(a.fx_px, b.fx_px)
        && c(a.fy_px, b.fy_px)
        && c(a.principal_point_px[0], b.principal_point_px[0])
        && c(a.principal_point_px[1], b.principal_point_px[1])
        && da.len() == db.len()
        && da.iter().zip(&db).all(|(&x, &y)| c(x, y))
}

#[test]
fn camera_files_written_by_opencv_and_in_ros_layout_read_back() {
    let want = opencv_camera();
    for file in ["opencv_camera.yml", "ros_camera.yaml"] {
        let text = std::fs::read_to_string(assets().join(file)).unwrap();
        let got = parse_camera_yaml(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
        // OpenCV writes 17 significant digits: equal to the JSON's doubles to ~1e-15.
        assert!(close(&got, &want, 1e-14), "{file}: {got:?} vs {want:?}");
    }
    // Ours, in both layouts, read back to the bit.
    for text in [
        catchbench_recorded::camera_file::opencv_yaml(&want, "note"),
        catchbench_recorded::camera_file::ros_yaml(&want, "camera_a", "note").unwrap(),
    ] {
        assert_eq!(parse_camera_yaml(&text).unwrap(), want, "{text}");
    }
}

/// `catchbench_camera.yml` is what `calibrate --images ... --out F.yml` wrote for these
/// photographs; `tools/calib-compare` read it with cv2.FileStorage into opencv.json. OpenCV
/// and our reader must read the same numbers from it, and our writer must still write
/// exactly that file (its comment lines aside).
#[test]
fn opencv_reads_our_yaml_as_we_do() {
    let text = std::fs::read_to_string(assets().join("catchbench_camera.yml")).unwrap();
    let ours = parse_camera_yaml(&text).unwrap();
    let cv = &golden()["catchbench_camera_yml_read_by_opencv"];
    let list = |key: &str| -> Vec<f64> {
        cv[key]
            .as_array()
            .unwrap_or_else(|| panic!("opencv.json: no {key}"))
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let [cx, cy] = ours.principal_point_px;
    let want_k = [ours.fx_px, 0.0, cx, 0.0, ours.fy_px, cy, 0.0, 0.0, 1.0];
    let want_d = ours.model.coefficients();
    let same = |a: &[f64], b: &[f64]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= 1e-15 * x.abs().max(y.abs()))
    };
    assert!(same(&list("camera_matrix"), &want_k), "{cv} vs {ours:?}");
    assert!(
        same(&list("distortion_coefficients"), &want_d),
        "{cv} vs {ours:?}"
    );
    assert_eq!(num(cv, "image_width"), f64::from(ours.width_px));
    assert_eq!(num(cv, "image_height"), f64::from(ours.height_px));
    let body = |t: &str| {
        t.lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        body(&catchbench_recorded::camera_file::opencv_yaml(&ours, "")),
        body(&text)
    );
}
