//! Every lens model `calibrate --model` fits, against OpenCV on the very same corners
//! (no Python needed: `tools/lens-compare` wrote the peer's figures).
//!
//! - OpenCV's sample photographs (`assets/opencv-left/`): OpenCV's own corners (in
//!   `opencv.json`) calibrated by our solver under each setting, against
//!   `cv2.calibrateCameraExtended` with the same flags (`lens-models.json`): RMS at most
//!   1.1x OpenCV's, fx and fy within 0.5 %, the principal point within 5 px, and, where
//!   both reach the same minimum, each intrinsic's standard deviation within 10 % of
//!   OpenCV's.
//! - A Kannala–Brandt lens of 187 degrees across the image (`fisheye-synthetic.json`:
//!   exact projection plus 0.1 px noise, corners up to 87 degrees off the axis): the fit
//!   gives back fx, fy, the principal point and k1..k4 within 3 of their standard
//!   deviations of the truth, and RMS at most 1.1x `cv2.fisheye.calibrate`'s.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_recorded::calibration::{FitFlags, FitModel};
use catchbench_vision::calib::{self, Board, Calibration, SensorGeometry, View};
use serde_json::Value;

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("no {key} in {v}"))
}

fn nums(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no {key}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn views(list: &[Value]) -> Vec<View> {
    list.iter()
        .map(|v| View {
            image_points_px: v
                .as_array()
                .unwrap()
                .iter()
                .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
                .collect(),
        })
        .collect()
}

/// `opencv --fix-k3` and the like: the model and its flags.
fn setting(name: &str) -> (FitModel, FitFlags) {
    let mut words = name.split_whitespace();
    let model = match words.next() {
        Some("opencv") => FitModel::OpenCv,
        Some("rational") => FitModel::Rational,
        Some("k1k2") => FitModel::K1k2,
        Some("fisheye") => FitModel::Fisheye,
        other => panic!("unknown model {other:?}"),
    };
    let mut flags = FitFlags::default();
    for w in words {
        match w {
            "--fix-k3" => flags.fix_k3 = true,
            "--fix-aspect" => flags.fix_aspect = true,
            "--zero-tangent" => flags.zero_tangent = true,
            other => panic!("unknown flag {other}"),
        }
    }
    (model, flags)
}

fn calibrate(views: &[View], board: &Board, size: (u32, u32), name: &str) -> Calibration {
    let (model, flags) = setting(name);
    let sensor = SensorGeometry {
        width_px: size.0,
        height_px: size.1,
        pixel_pitch_m: 1.0,
    };
    calib::calibrate(views, board, &sensor, &[], &model.options(flags).unwrap())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// fx, fy, cx, cy and the coefficients of a JSON record, its keys prefixed by `prefix`.
fn intrinsics_list(v: &Value, prefix: &str) -> Vec<f64> {
    let mut out: Vec<f64> = ["fx_px", "fy_px", "cx_px", "cy_px"]
        .iter()
        .map(|k| num(v, &format!("{prefix}{k}")))
        .collect();
    out.extend(nums(v, &format!("{prefix}coefficients")));
    out
}

/// Our standard deviations in the order of [`intrinsics_list`].
fn sd_list(cal: &Calibration) -> Vec<f64> {
    let mut out = vec![cal.sd.fx_px, cal.sd.fy_px];
    out.extend(cal.sd.principal_point_px);
    out.extend(&cal.sd.coefficients);
    out
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn every_model_calibrates_opencvs_corners_as_opencv_does() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/opencv-left");
    let corners = json(&dir.join("opencv.json"));
    let peer = json(&dir.join("lens-models.json"));
    let found: Vec<Value> = corners["images"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|i| i["found"] == true)
        .map(|i| i["corners_px"].clone())
        .collect();
    let views = views(&found);
    let board = Board::new(10, 7, 0.025).unwrap();
    let settings = peer["settings"].as_object().unwrap();
    assert_eq!(settings.len(), 7);
    let mut same_minimum = 0;
    for (name, cv) in settings {
        let cal = calibrate(&views, &board, (640, 480), name);
        let k = &cal.lens;
        let [cx, cy] = k.principal_point_px;
        let rms_ratio = cal.rms_px / num(cv, "rms_px");
        let (dfx, dfy) = (
            rel(k.fx_px, num(cv, "fx_px")),
            rel(k.fy_px, num(cv, "fy_px")),
        );
        let dc = (cx - num(cv, "cx_px")).hypot(cy - num(cv, "cy_px"));
        let ours_sd = sd_list(&cal);
        let cv_sd = intrinsics_list(cv, "sd_");
        assert_eq!(ours_sd.len(), cv_sd.len(), "{name}");
        // A parameter held fixed has 0 in both (fy's follows fx's under --fix-aspect in
        // ours; OpenCV gives it 0).
        let worst_sd = ours_sd
            .iter()
            .zip(&cv_sd)
            .filter(|(_, c)| **c > 0.0)
            .map(|(o, c)| rel(*o, *c))
            .fold(0.0, f64::max);
        eprintln!(
            "{name:22} RMS {:.4} px = {rms_ratio:.4} x OpenCV's; fx {:+.4} %, fy {:+.4} %, c {dc:.3} px \
             off; worst SD {:.2} % off OpenCV's; coefficients {:?} (OpenCV {:?})",
            cal.rms_px,
            100.0 * (k.fx_px / num(cv, "fx_px") - 1.0),
            100.0 * (k.fy_px / num(cv, "fy_px") - 1.0),
            100.0 * worst_sd,
            k.model.coefficients(),
            nums(cv, "coefficients"),
        );
        assert!(rms_ratio <= 1.1, "{name}: RMS {rms_ratio} x OpenCV's");
        assert!(dfx <= 0.005 && dfy <= 0.005, "{name}: f {dfx} {dfy}");
        assert!(dc <= 5.0, "{name}: principal point {dc} px off");
        // The standard deviations are compared where both solvers reach the same minimum
        // (RMS within 0.1 %): the rational model's coefficients are ill-conditioned on
        // these nine views (k2 ≈ 157), and ours reaches a lower minimum than OpenCV's.
        if (rms_ratio - 1.0).abs() < 1e-3 {
            assert!(
                worst_sd <= 0.1,
                "{name}: SD {worst_sd} off: {ours_sd:?} vs {cv_sd:?}"
            );
            same_minimum += 1;
        } else {
            assert!(rms_ratio < 1.0, "{name}: another minimum, and a worse one");
        }
    }
    assert_eq!(
        same_minimum, 6,
        "every setting but the rational one meets OpenCV's minimum"
    );
}

#[test]
fn a_wide_fisheye_comes_back_within_its_standard_deviations() {
    let g = json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fisheye-synthetic.json"));
    let [cols, rows] = [0, 1].map(|i| g["board_inner_corners"][i].as_u64().unwrap() as u32);
    let board = Board::new(cols + 1, rows + 1, num(&g, "square_m")).unwrap();
    let size = [0, 1].map(|i| g["image_size_px"][i].as_u64().unwrap() as u32);
    let views = views(g["views"].as_array().unwrap());
    let cal = calibrate(&views, &board, (size[0], size[1]), "fisheye");
    let (t, cv) = (&g["truth"], &g["opencv"]);
    let k = &cal.lens;
    let mut est = vec![
        k.fx_px,
        k.fy_px,
        k.principal_point_px[0],
        k.principal_point_px[1],
    ];
    est.extend(k.model.coefficients());
    let truth = intrinsics_list(t, "");
    let sd = sd_list(&cal);
    let names = ["fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"];
    let rms_ratio = cal.rms_px / num(cv, "rms_px");
    eprintln!(
        "fisheye, corners up to {:.1} deg: RMS {:.4} px = {rms_ratio:.4} x cv2.fisheye's {:.4}",
        num(&g, "max_angle_deg"),
        cal.rms_px,
        num(cv, "rms_px")
    );
    for (((n, e), tr), s) in names.iter().zip(&est).zip(&truth).zip(&sd) {
        eprintln!(
            "  {n}: {e:.6} ± {s:.6}, truth {tr:.6}: {:.2} SD off",
            (e - tr).abs() / s
        );
        assert!((e - tr).abs() <= 3.0 * s, "{n}: {e} ± {s}, truth {tr}");
    }
    assert!(rms_ratio <= 1.1, "RMS {rms_ratio} x OpenCV's");
    assert!(cal.lens.monotonic_in_image());
}
