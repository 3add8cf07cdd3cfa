//! End-to-end throws of the paper scene through the binary, with every stage real
//! (rapier, wgpu on lavapipe, the tracker, the paper's predictor, the gantry).
//!
//! - With `--ideal` the nominal throw is caught, the prediction is within 5 mm
//!   horizontally and 7 mm vertically (simple launcher), and the ball crosses the gate
//!   where an independent RK4 integration of the same drag ODE says, to 0.1 mm.
//! - The gantry trace never exceeds its limits or its workspace.
//! - The same seed gives the same throw.json, byte for byte.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::path::{Path, PathBuf};
use std::process::Command;

use catchbench_scene::load_scene;

mod common;
use common::{fresh_dir, paper_scene};
fn throw(args: &[&str], out: &Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("throw")
        .arg(paper_scene())
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "throw failed ({:?}):\n{}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(out.join("throw.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// RK4 at 1 us of dv/dt = g - k/m |v| v from a release state: the gate crossing.
fn reference_pass(scene: &catchbench_scene::Scene, x0: [f64; 3], v0: [f64; 3]) -> [f64; 3] {
    let k =
        0.5 * scene.air.density_kg_m3 * scene.air.drag_coefficient * scene.object.frontal_area_m2()
            / scene.object.mass_kg;
    let g = scene.world.gravity_m_s2;
    let acc = |v: [f64; 3]| {
        let s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [-k * s * v[0], -k * s * v[1], -g - k * s * v[2]]
    };
    let (mut x, mut v) = (x0, v0);
    let h = 1e-6;
    let add =
        |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
    loop {
        let (k1v, k1x) = (acc(v), v);
        let (k2v, k2x) = (acc(add(v, k1v, h / 2.0)), add(v, k1v, h / 2.0));
        let (k3v, k3x) = (acc(add(v, k2v, h / 2.0)), add(v, k2v, h / 2.0));
        let (k4v, k4x) = (acc(add(v, k3v, h)), add(v, k3v, h));
        let mut xn = x;
        for i in 0..3 {
            xn[i] += h / 6.0 * (k1x[i] + 2.0 * k2x[i] + 2.0 * k3x[i] + k4x[i]);
            v[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        if xn[0] >= scene.gate.x_m {
            let s = (scene.gate.x_m - x[0]) / (xn[0] - x[0]);
            return [
                scene.gate.x_m,
                x[1] + s * (xn[1] - x[1]),
                x[2] + s * (xn[2] - x[2]),
            ];
        }
        x = xn;
    }
}

/// The first row of trajectory.csv: the release state (position, velocity).
fn release_state(out: &Path) -> ([f64; 3], [f64; 3]) {
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let row: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    ([row[1], row[2], row[3]], [row[4], row[5], row[6]])
}

/// The spine's promise, with its simple launcher (no spin): caught, the paper's
/// estimator within 5 mm horizontally and 7 mm vertically. The vertical bound was 5 mm
/// while camera A's detections reached the predictor 3 ms after the exposure; with the
/// latency of its full-frame readout (0.25 + 480 x 24 us + 0.5 = 12.2 ms) the last
/// frame before the 160 ms deadline is the one at 143 ms, not 154 ms, and the paper's
/// model extrapolates 11 ms further: -6.3 mm (-5.1 mm with the world's air density in
/// the model instead of the paper's 1.294, so the rest is eq. 13's own error over the
/// longer extrapolation). What the physics then gives, with 0.7 mm to spare.
#[test]
fn ideal_paper_throw_is_caught_within_5_and_7_mm() {
    let out = fresh_dir("throw_e2e", "ideal-simple");
    let r = throw(
        &["--ideal", "--seed", "1", "--set", "launcher.model=simple"],
        &out,
    );
    assert_eq!(r["caught"], serde_json::Value::Bool(true), "{r:#}");
    assert!(r["miss_reason"].is_null());
    let (ey, ez) = (f(&r["err_y_m"]), f(&r["err_z_m"]));
    assert!(
        ey.abs() < 5e-3 && ez.abs() < 7e-3,
        "prediction error y {ey} z {ez}"
    );
    // Every output file is there, with its header.
    for (file, header) in [
        ("trajectory.csv", "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s"),
        (
            "observations.csv",
            "t_s,camera,detected,u_px,v_px,u_true_px,v_true_px,x_est_m,y_est_m,z_est_m,x_true_m,y_true_m,z_true_m",
        ),
        ("gantry.csv", "t_s,y_m,z_m,vy_m_s,vz_m_s,ay_m_s2,az_m_s2"),
    ] {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        assert!(
            text.starts_with(header),
            "{file}: {}",
            text.lines().next().unwrap_or("")
        );
        assert!(text.lines().count() > 10, "{file} is nearly empty");
    }
    assert!(f(&r["frames_detected"]) >= 12.0, "{r:#}");
}

/// When the gripper first leaves its home in gantry.csv (t_s, y_m, z_m, ...), s after
/// the trace's start (the scene's release time), at the trace's 1 ms steps.
fn first_motion_s(out: &Path) -> f64 {
    let text = std::fs::read_to_string(out.join("gantry.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let home = (rows[0][1], rows[0][2]);
    rows.iter()
        .find(|r| (r[1], r[2]) != home)
        .map_or(f64::INFINITY, |r| r[0] - rows[0][0])
}

/// Throw 43 of the 1,000-throw study (seed 1) passes 138 mm to the side of the
/// gantry's centre: 2 sqrt(0.138 m / 15 m/s^2) = 192 ms of travel, more than the
/// ~140 ms left after the 160 ms deadline. The paper's policy misses it out of reach;
/// re-planning (the EKF, moving when the barrier speed is read) and the oracle (moving
/// at the launch, to the true passage: the gripper exactly on it) catch it. Each
/// policy's gripper first moves when it says it may.
#[test]
fn policies_move_when_they_may_and_replanning_reaches_what_the_deadline_cannot() {
    let seed = "12105408859821572018";
    let run = |policy: &str| {
        let out = fresh_dir("throw_e2e", &format!("policy-{policy}"));
        let r = throw(
            &[
                "--seed",
                seed,
                "--set",
                "predictor.estimator=ekf",
                "--set",
                "cameras.a.calibration=\"ground_truth\"",
                "--set",
                &format!("gantry.policy={policy}"),
            ],
            &out,
        );
        (r, first_motion_s(&out))
    };
    let (paper, moved) = run("paper");
    assert_eq!(paper["miss_reason"], "out_of_reach", "{paper:#}");
    assert_eq!(paper["in_reach"], false);
    assert!(
        (0.160..0.162).contains(&moved),
        "paper moved {moved} s after release"
    );
    let (replan, moved) = run("replan");
    assert_eq!(replan["caught"], true, "{replan:#}");
    assert_eq!(replan["in_reach"], true);
    // The barrier speed is read when the ball passes the second barrier, 0.3 m out:
    // ~31 ms after release at ~9.9 m/s.
    assert!(
        (0.028..0.036).contains(&moved),
        "replan moved {moved} s after release"
    );
    assert!(f(&replan["command_time_s"]) > f(&paper["command_time_s"]));
    let (oracle, moved) = run("oracle");
    assert_eq!(oracle["caught"], true, "{oracle:#}");
    assert!(
        (0.0005..0.0015).contains(&moved),
        "oracle moved {moved} s after release"
    );
    assert_eq!(oracle["gripper_err_m"], serde_json::json!([0.0, 0.0]));
}

/// With device A's spring arm, the ideal throw leaves with the arm's topspin; the
/// paper's model has no lift, so its prediction is biased by the Magnus drop (about
/// 12 mm at the gate) but the throw is still caught.
#[test]
fn ideal_device_a_throw_is_caught() {
    let out = fresh_dir("throw_e2e", "ideal-spring");
    let r = throw(&["--ideal", "--seed", "1"], &out);
    assert_eq!(r["caught"], serde_json::Value::Bool(true), "{r:#}");
    let (ey, ez) = (f(&r["err_y_m"]), f(&r["err_z_m"]));
    assert!(
        ey.abs() < 5e-3 && ez.abs() < 12.5e-3,
        "prediction error y {ey} z {ez}"
    );
}

/// The world's flight crosses the gate where an independent RK4 of the same drag ODE,
/// started from the recorded release state, says, to 0.1 mm (Magnus off: the reference
/// has no spin model).
#[test]
fn world_flight_matches_an_independent_integration() {
    let mut scene = load_scene(&paper_scene(), &[]).unwrap();
    scene.idealize();
    for (name, model) in [
        ("simple", "launcher.model=simple"),
        ("spring", "launcher.model=spring"),
    ] {
        let out = fresh_dir("throw_e2e", &format!("reference-{name}"));
        let r = throw(
            &["--ideal", "--set", "air.magnus=false", "--set", model],
            &out,
        );
        let (x0, v0) = release_state(&out);
        let reference = reference_pass(&scene, x0, v0);
        let pass: Vec<f64> = r["pass_true_m"].as_array().unwrap().iter().map(f).collect();
        for k in 1..3 {
            assert!(
                (pass[k] - reference[k]).abs() < 1e-4,
                "{name}: axis {k}: world {} vs reference {}",
                pass[k],
                reference[k]
            );
        }
    }
}

#[test]
fn gantry_trace_respects_its_limits() {
    let scene = load_scene(&paper_scene(), &[]).unwrap();
    let g = &scene.gantry;
    // Several seeds, so that some moves are long and some clamp at the workspace.
    for seed in [2_u64, 3, 4] {
        let out = fresh_dir("throw_e2e", &format!("limits-{seed}"));
        let _ = throw(&["--seed", &seed.to_string()], &out);
        let text = std::fs::read_to_string(out.join("gantry.csv")).unwrap();
        // 1e-9 absorbs the rounding of printed f64s.
        let eps = 1e-9;
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
            let (y, z, vy, vz, ay, az) = (v[1], v[2], v[3], v[4], v[5], v[6]);
            assert!(
                vy.abs() <= g.vel_max_y_m_s + eps && vz.abs() <= g.vel_max_z_m_s + eps,
                "{line}"
            );
            assert!(
                ay.abs() <= g.accel_max_y_m_s2 + eps && az.abs() <= g.accel_max_z_m_s2 + eps,
                "{line}"
            );
            assert!(
                (y - g.center_m[0]).abs() <= 0.5 * g.workspace_m[0] + eps,
                "{line}"
            );
            assert!(
                (z - g.center_m[1]).abs() <= 0.5 * g.workspace_m[1] + eps,
                "{line}"
            );
        }
    }
}

#[test]
fn same_seed_same_throw_json() {
    let a = fresh_dir("throw_e2e", "det-a");
    let b = fresh_dir("throw_e2e", "det-b");
    throw(&["--seed", "7"], &a);
    throw(&["--seed", "7"], &b);
    let ja = std::fs::read(a.join("throw.json")).unwrap();
    let jb = std::fs::read(b.join("throw.json")).unwrap();
    assert_eq!(ja, jb, "throw.json differs between two runs of seed 7");
    let oa = std::fs::read(a.join("observations.csv")).unwrap();
    let ob = std::fs::read(b.join("observations.csv")).unwrap();
    assert_eq!(oa, ob);
}

#[test]
fn no_adapter_is_a_clear_error_not_a_hang() {
    // No Vulkan driver visible to the loader, and only Vulkan allowed.
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("throw")
        .arg(paper_scene())
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("CATCHBENCH_WGPU_BACKEND", "vulkan")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("mesa-vulkan-drivers"),
        "the message must name the fix: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `throw --frames` writes camera A's background with the frames (what `track
/// --background` takes): the same size, and the same picture except where the ball is:
/// away from it the two differ only by their independent sensor noise.
#[test]
fn frames_come_with_their_background() {
    let out = fresh_dir("throw_e2e", "frames_background");
    throw(
        &[
            "--seed",
            "3",
            "--frames",
            "--set",
            "cameras.a.calibration=ground_truth",
        ],
        &out,
    );
    let (bg, bw, bh) =
        catchbench_render::read_png_grey(out.join("frames/a_background.png")).unwrap();
    let (fr, fw, fh) = catchbench_render::read_png_grey(out.join("frames/a_0005.png")).unwrap();
    assert_eq!((bw, bh), (fw, fh));
    assert_eq!((bw, bh), (752, 480));
    let far = bg
        .iter()
        .zip(&fr)
        .filter(|(b, f)| (i16::from(**b) - i16::from(**f)).abs() > 25)
        .count();
    // The ball's disc (radius ~20-50 px) is a fraction of a percent of the frame; noise
    // alone (a few DN) never differs by 25 DN.
    let share = far as f64 / bg.len() as f64;
    assert!(
        share > 1e-4 && share < 0.02,
        "{far} pixels differ by > 25 DN"
    );
    track_runs_on_the_frames(&out);
}

/// `catchbench track frames/a_*.png --background frames/a_background.png --times
/// frames/times.csv` on the throw's own output, unchanged, with the scene's camera A
/// given as OpenCV YAML (its pose from the scene): the background the glob also matches
/// is left out, every frame gets its time from times.csv, and each detection lies within
/// 0.5 px of the true centre in observations.csv (the throw's own tracker, on the same
/// pixels, is as close).
fn track_runs_on_the_frames(out: &Path) {
    let scene = load_scene(&paper_scene(), &[]).unwrap();
    let frames = out.join("frames");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            n.starts_with("a_") && n.ends_with(".png")
        })
        .collect();
    files.sort();
    let yml = out.join("camera_a.yml");
    let k = catchbench_camera::LensIntrinsics::of(&scene.cameras.a.intrinsics);
    std::fs::write(
        &yml,
        catchbench_recorded::camera_file::opencv_yaml(&k, "camera A"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("track")
        .args(&files)
        .arg("--background")
        .arg(frames.join("a_background.png"))
        .arg("--times")
        .arg(frames.join("times.csv"))
        .arg("--camera")
        .arg(&yml)
        .arg("--scene")
        .arg(paper_scene())
        .arg("--out")
        .arg(out.join("track"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("is the --background") && stderr.contains("8-bit"),
        "{stderr}"
    );
    // Truth per frame time, from observations.csv (camera A's rows).
    let obs = std::fs::read_to_string(out.join("observations.csv")).unwrap();
    let truth: Vec<(f64, f64, f64)> = obs
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[1] == "a" && !c[5].is_empty())
        .map(|c| {
            (
                c[0].parse().unwrap(),
                c[5].parse().unwrap(),
                c[6].parse().unwrap(),
            )
        })
        .collect();
    let det = std::fs::read_to_string(out.join("track/detections.csv")).unwrap();
    let rows: Vec<Vec<String>> = det
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(rows.len(), files.len() - 1, "{det}");
    let mut detected = 0;
    for c in &rows {
        let t: f64 = c[1].parse().unwrap();
        let &(_, u, v) = truth
            .iter()
            .find(|(tt, _, _)| (tt - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("{}: time {t} is no frame's", c[0]));
        if c[2] == "1" {
            let (du, dv) = (
                c[3].parse::<f64>().unwrap() - u,
                c[4].parse::<f64>().unwrap() - v,
            );
            assert!(du.hypot(dv) < 0.5, "{}: {du}, {dv} px from the truth", c[0]);
            detected += 1;
        }
    }
    assert!(detected >= 10, "{detected} frames detected:\n{det}");
    track_runs_with_nothing_but_the_frames(out, &files, &truth, detected);
}

/// The command as a user types it, with no radius and no camera: each frame's
/// radius hint is measured from its moving area. Every detection is within 0.5 px of the
/// truth, and it detects as many frames as the run with the calibrated camera (less
/// two at most: the frames where the ball only enters the view).
fn track_runs_with_nothing_but_the_frames(
    out: &Path,
    files: &[PathBuf],
    truth: &[(f64, f64, f64)],
    detected_with_camera: usize,
) {
    let frames = out.join("frames");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("track")
        .args(files)
        .arg("--background")
        .arg(frames.join("a_background.png"))
        .arg("--times")
        .arg(frames.join("times.csv"))
        .arg("--out")
        .arg(out.join("track-motion"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let det = std::fs::read_to_string(out.join("track-motion/detections.csv")).unwrap();
    let mut detected = 0;
    for l in det.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        if c[2] != "1" {
            continue;
        }
        let t: f64 = c[1].parse().unwrap();
        let &(_, u, v) = truth
            .iter()
            .find(|(tt, _, _)| (tt - t).abs() < 1e-9)
            .unwrap();
        let du = c[3].parse::<f64>().unwrap() - u;
        let dv = c[4].parse::<f64>().unwrap() - v;
        assert!(du.hypot(dv) < 0.5, "{}: {du}, {dv} px from the truth", c[0]);
        detected += 1;
    }
    assert!(
        detected + 2 >= detected_with_camera,
        "{detected} frames detected from the motion alone, {detected_with_camera} with the camera:\n{det}"
    );
}

/// Camera A's checkerboard calibration is cached on disk between processes: the first
/// start writes one file, and a later start finds it and gives the very same throw. A
/// truncated file is reported on stderr, not trusted, and rewritten.
#[test]
fn calibration_is_cached_between_processes_and_a_corrupt_cache_is_rewritten() {
    let cache = fresh_dir("throw_e2e", "calibration-cache");
    std::fs::create_dir_all(&cache).unwrap();
    let run = |seed: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
            .arg("throw")
            .arg(paper_scene())
            .args(["--ideal", "--seed", seed, "--cache-dir"])
            .arg(&cache)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let files = || {
        let mut v: Vec<PathBuf> = std::fs::read_dir(&cache)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v
    };
    let (first, _) = run("4");
    let written = files();
    assert_eq!(written.len(), 1, "{written:?}");
    let text = std::fs::read_to_string(&written[0]).unwrap();
    assert!(
        text.contains("checksum = ") && text.contains("[camera"),
        "{text}"
    );

    let (again, err) = run("4");
    assert_eq!(again, first);
    assert!(!err.contains("calibration cache"), "{err}");

    std::fs::write(&written[0], &text[..text.len() / 2]).unwrap();
    let (third, err) = run("4");
    assert_eq!(third, first);
    assert!(
        err.contains("calibration cache") && err.contains("corrupt"),
        "{err}"
    );
    assert_eq!(files(), written);
    assert_eq!(std::fs::read_to_string(&written[0]).unwrap(), text);
}

/// camera A's true centres (`u_true_px`, `v_true_px`) and detections of a throw.
fn camera_a_centres(out: &Path) -> Vec<[f64; 4]> {
    let csv = std::fs::read_to_string(out.join("observations.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (cam, ut, vt, u) = (
        col("camera"),
        col("u_true_px"),
        col("v_true_px"),
        col("u_px"),
    );
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[cam] == "a" && !c[ut].is_empty() && !c[u].is_empty())
        .map(|c| {
            let p = |i: usize| c[i].parse::<f64>().unwrap();
            [p(ut), p(vt), p(u), p(col("v_px"))]
        })
        .collect()
}

/// A camera bumped after calibration (`cameras.a.bump_deg`) takes its frames from the
/// bumped pose: a yaw of 0.5° moves every true centre and every detection by about
/// f / pitch × tan(0.5°) = 11.6 px sideways, and the estimators, which keep the
/// calibrated camera, do not know it.
#[test]
fn a_bumped_camera_sees_the_ball_where_its_new_pose_puts_it() {
    let gt = "cameras.a.calibration=\"ground_truth\"";
    let (a, b) = (
        fresh_dir("throw_e2e", "unbumped"),
        fresh_dir("throw_e2e", "bumped"),
    );
    // Without the gripper in view: after the deadline each run's gantry follows its own
    // prediction, which the bump changes, and the gripper would hide different frames.
    let no_gripper = "cameras.a.sees_gripper=false";
    throw(&["--seed", "6", "--set", gt, "--set", no_gripper], &a);
    throw(
        &[
            "--seed",
            "6",
            "--set",
            gt,
            "--set",
            no_gripper,
            "--set",
            "cameras.a.bump_deg=[0.5, 0.0, 0.0]",
        ],
        &b,
    );
    let (ca, cb) = (camera_a_centres(&a), camera_a_centres(&b));
    assert!(
        ca.len() >= 8 && ca.len() == cb.len(),
        "{} {}",
        ca.len(),
        cb.len()
    );
    let expected = 0.008 / 6.0e-6 * 0.5f64.to_radians().tan();
    for (p, q) in ca.iter().zip(&cb) {
        let du = (q[0] - p[0]).abs();
        assert!(
            (du - expected).abs() < 0.15 * expected,
            "true centre moved {du} px"
        );
        assert!(
            (q[1] - p[1]).abs() < 0.2 * expected,
            "and {} px up",
            q[1] - p[1]
        );
        assert!(
            ((q[2] - p[2]).abs() - du).abs() < 1.0,
            "the detection did not follow"
        );
    }
}

/// The mean grey level of a frame's top-left 64 × 64 pixels (the wall beside the gate,
/// which the ball never crosses in the paper scene's view).
fn corner_level(path: &Path) -> f64 {
    let img = image::open(path).unwrap().to_luma8();
    let sum: u64 = (0..64)
        .flat_map(|y| (0..64).map(move |x| (x, y)))
        .map(|(x, y)| u64::from(img.get_pixel(x, y).0[0]))
        .sum();
    sum as f64 / 4096.0
}

/// A step of the lighting (`cameras.a.light_step_probability = 1`, gain 0.5) halves the
/// light in every frame exposed after the step's time, which throw.json records; the
/// background frame, taken before the throw, and the frames before the step keep the old
/// level. The black level (5 DN) is not light: the signal above it halves.
#[test]
fn a_lighting_step_halves_the_light_from_its_time_on() {
    let out = fresh_dir("throw_e2e", "light-step");
    let v = throw(
        &[
            "--seed",
            "4",
            "--frames",
            "--set",
            "cameras.a.calibration=\"ground_truth\"",
            "--set",
            "cameras.b.observe_passage=false",
            "--set",
            "cameras.a.light_step_probability=1",
            "--set",
            "cameras.a.light_step_gain=0.5",
        ],
        &out,
    );
    let t_step = f(&v["fault_events"]["light_step_s"]);
    let frames = out.join("frames");
    let black = 5.0;
    let before = corner_level(&frames.join("a_background.png")) - black;
    assert!(before > 20.0, "the wall is lit: {before} DN");
    let times = std::fs::read_to_string(frames.join("times.csv")).unwrap();
    let exposure_s = 0.5e-3;
    let (mut seen_before, mut seen_after) = (0, 0);
    for line in times.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c[1] != "a" {
            continue;
        }
        let t: f64 = c[2].parse().unwrap();
        let level = corner_level(&frames.join(c[0])) - black;
        if t + exposure_s < t_step {
            seen_before += 1;
            assert!(
                (level - before).abs() < 0.3,
                "{t} s: {level} against {before}"
            );
        } else if t - exposure_s > t_step {
            seen_after += 1;
            let ratio = level / before;
            assert!((ratio - 0.5).abs() < 0.03, "{t} s: light {ratio} of before");
        }
    }
    assert!(
        seen_before > 0 && seen_after > 0,
        "{seen_before} {seen_after}"
    );
}

/// A miss is blamed on a fault event when the same throw without it is caught: with
/// nearly every frame of camera A lost (`drop_probability = 0.97`), throw 4 of the paper
/// scene, which is caught without losses, misses as `frames_lost`, the mechanism in its
/// detail.
#[test]
fn a_miss_the_lost_frames_caused_is_theirs() {
    let gt = "cameras.a.calibration=\"ground_truth\"";
    let b_off = "cameras.b.observe_passage=false";
    // The gripper out of camera A's view: the ball behind it would be an event too.
    let no_gripper = "cameras.a.sees_gripper=false";
    let common = [
        "--seed", "4", "--set", gt, "--set", b_off, "--set", no_gripper,
    ];
    let clean = throw(&common, &fresh_dir("throw_e2e", "drops-none"));
    assert_eq!(clean["caught"], true);
    assert!(clean.get("fault_events").is_none(), "no events, no field");
    let mut args = common.to_vec();
    args.extend(["--set", "cameras.a.drop_probability=0.97"]);
    let lossy = throw(&args, &fresh_dir("throw_e2e", "drops-most"));
    assert_eq!(lossy["caught"], false);
    assert_eq!(lossy["miss_reason"], "frames_lost");
    assert!(f(&lossy["fault_events"]["frames_lost"]) > 20.0);
    let detail = lossy["miss_detail"].as_str().unwrap();
    assert!(detail.contains("not_detected"), "{detail}");
}
