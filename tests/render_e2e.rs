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
