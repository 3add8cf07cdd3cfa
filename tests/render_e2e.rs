//! `catchbench render` writes a frame and its ground-truth sidecar; the ball in the
//! rendered pixels sits where the sidecar says: the centroid of the ball's blob (the
//! frame minus the frame of the same throw 130 ms later, when the ball has moved away)
//! is within 0.5 px of the sidecar's true pixel centre (the renderer's own tests bound
//! it by 0.3 px; 0.5 leaves room for the textured background under the blob's edge).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn render(t: f64, out: &Path) -> serde_json::Value {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .arg("render")
        .arg(scene)
        .args(["--ideal", "--seed", "2", "--time", &t.to_string(), "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.with_extension("json")).unwrap()).unwrap()
}

#[test]
fn rendered_ball_sits_at_the_sidecars_pixel() {
    let dir: PathBuf = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_e2e");
    let _ = std::fs::remove_dir_all(&dir);
    let a = render(0.12, &dir.join("a.png"));
    let b = render(0.25, &dir.join("b.png"));
    for k in ["object_position_m", "camera_true", "center_px", "radius_px"] {
        assert!(!a[k].is_null(), "sidecar lacks {k}: {a}");
    }
    assert_eq!(a["in_view"], true);
    let (pa, w, h) = catchbench_render::read_png_grey(dir.join("a.png")).unwrap();
    let (pb, _, _) = catchbench_render::read_png_grey(dir.join("b.png")).unwrap();
    assert_eq!((w, h), (752, 480));
    let c = [
        a["center_px"][0].as_f64().unwrap(),
        a["center_px"][1].as_f64().unwrap(),
    ];
    let r = a["radius_px"].as_f64().unwrap();
    let cb = [
        b["center_px"][0].as_f64().unwrap(),
        b["center_px"][1].as_f64().unwrap(),
    ];
    assert!(
        (c[0] - cb[0]).hypot(c[1] - cb[1]) > 3.0 * r,
        "the ball must have moved away: {c:?} {cb:?}"
    );
    // Difference-weighted centroid within 2 radii of the sidecar's centre.
    let (mut sw, mut su, mut sv) = (0.0, 0.0, 0.0);
    for y in 0..h as usize {
        for x in 0..w as usize {
            let (u, v) = (x as f64, y as f64);
            if (u - c[0]).hypot(v - c[1]) > 2.0 * r {
                continue;
            }
            let d = (f64::from(pa[y * w as usize + x]) - f64::from(pb[y * w as usize + x])).abs();
            // Ignore the faint texture differences below the threshold.
            if d > 8.0 {
                sw += d;
                su += d * u;
                sv += d * v;
            }
        }
    }
    let centroid = [su / sw, sv / sw];
    let err = (centroid[0] - c[0]).hypot(centroid[1] - c[1]);
    eprintln!("sidecar {c:?}, rendered centroid {centroid:?}, error {err:.3} px, radius {r:.2} px");
    assert!(
        err < 0.5,
        "rendered ball {err} px from the sidecar's centre"
    );
}

fn run(args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// `catchbench render --camera b` writes camera B's strip (its ROI, 752 x 128) and a
/// sidecar with both cameras; at the ideal throw's crossing time the ball's centre is
/// on the gate plane's row, and camera B's own detector (chords of the strip minus a
/// strip without the ball: edge points at half the local contrast, a circle through
/// them) finds it where the sidecar says: within 1 px (B's ball is ~50 px in radius,
/// its far side in the key light's shadow, smeared by 8 px of motion blur across the
/// rows, and its silhouette at 0.37 m is not quite a circle), its radius within 1.5 px.
#[test]
fn camera_b_strip_shows_the_ball_at_the_sidecars_pixel() {
    let dir: PathBuf = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_e2e_b");
    let _ = std::fs::remove_dir_all(&dir);
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let scene = scene.to_str().unwrap();
    // The ideal throw is the same for every seed: its crossing time from `range`.
    let range_dir = dir.join("range");
    run(&[
        "range",
        scene,
        "--ideal",
        "--throws",
        "1",
        "--out",
        range_dir.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(range_dir.join("passages.csv")).unwrap();
    let t_pass: f64 = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let render_b = |t: f64, name: &str| -> serde_json::Value {
        let out = dir.join(name);
        run(&[
            "render",
            scene,
            "--ideal",
            "--camera",
            "b",
            "--time",
            &t.to_string(),
            "--out",
            out.to_str().unwrap(),
        ]);
        serde_json::from_str(&std::fs::read_to_string(out.with_extension("json")).unwrap()).unwrap()
    };
    let at = render_b(t_pass, "b.png");
    let later = render_b(t_pass + 0.03, "b-later.png");
    assert_eq!(at["camera"], "b");
    assert_eq!(at["in_roi"], true, "{at}");
    assert_eq!(later["in_roi"], false, "{later}");
    for k in ["camera_a_true", "camera_b_true", "camera_true", "roi"] {
        assert!(!at[k].is_null(), "sidecar lacks {k}: {at}");
    }
    assert_eq!(at["camera_true"], at["camera_b_true"]);
    let roi = &at["roi"];
    let (x0, y0) = (
        roi["x_px"].as_u64().unwrap() as u32,
        roi["y_px"].as_u64().unwrap() as u32,
    );
    let (pa, w, h) = catchbench_render::read_png_grey(dir.join("b.png")).unwrap();
    let (pb, _, _) = catchbench_render::read_png_grey(dir.join("b-later.png")).unwrap();
    assert_eq!(
        (w, h),
        (
            roi["width_px"].as_u64().unwrap() as u32,
            roi["height_px"].as_u64().unwrap() as u32
        )
    );
    let r = catchbench_camera::Roi {
        x0,
        y0,
        width: w,
        height: h,
    };
    let frame = catchbench_camera::Frame::new("b", t_pass, r, pa).unwrap();
    let background = catchbench_camera::Frame::new("b", t_pass, r, pb).unwrap();
    let d = catchbench_vision::strip::detect_in_strip(&frame, &background, 8.0)
        .expect("B sees the ball");
    let c = [
        at["center_px"][0].as_f64().unwrap(),
        at["center_px"][1].as_f64().unwrap(),
    ];
    let radius = at["radius_px"].as_f64().unwrap();
    let err = (d.u_px - c[0]).hypot(d.v_px - c[1]);
    eprintln!(
        "camera B: sidecar {c:?} r {radius:.2} px; detector ({:.2}, {:.2}) r {:.2} px from {} edge points; error {err:.2} px",
        d.u_px, d.v_px, d.radius_px, d.points
    );
    assert!(err < 1.0, "B's ball {err} px from the sidecar's centre");
    assert!(
        (d.radius_px - radius).abs() < 1.5,
        "radius {} vs {radius}",
        d.radius_px
    );
}

/// Frames do not depend on the backend: Mesa's lavapipe (Vulkan) and llvmpipe
/// (OpenGL) render the same frames byte for byte, so the shards of a study may run on
/// either. The frames of the report (seed 5: camera A at 0.12 s, the ball near the
/// image centre, with sensor noise on; camera B's strip at 0.30 s, the ball in it) once
/// differed in 3 and 4 pixels by 1 DN, from built-ins the two lower differently (see the
/// top of the shader). Both backends must be installed (tools/setup); a missing one fails.
#[test]
fn vulkan_and_gl_render_byte_identical_frames() {
    let dir: PathBuf = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_e2e_backends");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let scene = scene.to_str().unwrap();
    for (camera, time) in [("a", "0.12"), ("b", "0.30")] {
        let frame = |backend: &str| {
            let out = dir.join(format!("{camera}-{backend}.png"));
            run(&[
                "render",
                scene,
                "--seed",
                "5",
                "--camera",
                camera,
                "--time",
                time,
                "--backend",
                backend,
                "--out",
                out.to_str().unwrap(),
            ]);
            catchbench_render::read_png_grey(&out).unwrap()
        };
        let (vk, w, h) = frame("vulkan");
        let (gl, w_gl, h_gl) = frame("gl");
        assert_eq!((w, h), (w_gl, h_gl), "camera {camera}");
        let differing = vk.iter().zip(&gl).filter(|(a, b)| a != b).count();
        assert_eq!(
            differing,
            0,
            "camera {camera} at {time} s: {differing} of {} pixels differ between Vulkan and GL",
            vk.len()
        );
    }
}
