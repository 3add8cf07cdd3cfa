//! The committed rendered frame of the paper scene (`assets/frames/`): a camera A frame
//! of a throw at default noise, its background, and the renderer's ground truth, written
//! by `crates/bench/examples/tracker_dataset.rs` (see `assets/frames/truth.toml`).
//! Shared by the tracker's benches and `tests/rendered_frame.rs`.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)] // test helper: panic on failure

use std::path::{Path, PathBuf};

use catchbench_camera::{Frame, Roi};
use serde::Deserialize;

/// `assets/frames/truth.toml`.
#[derive(Clone, Debug, Deserialize)]
pub struct Truth {
    /// Frame file, relative to `assets/frames/`.
    pub frame: String,
    /// Background file.
    pub background: String,
    /// Scene and throw the frame comes from.
    pub scene: String,
    pub throw_seed: u64,
    /// Exposure mid-time, s.
    pub t_s: f64,
    /// True centre (projection through the true camera), px, OpenCV convention.
    pub u_px: f64,
    pub v_px: f64,
    /// True apparent radius, px.
    pub radius_px: f64,
    /// The closed loop's tracker seed for this frame.
    pub tracker_seed: u64,
    /// A centre hint for the ROI benches: the truth moved 3 px, as the predictor's error.
    pub hint_u_px: f64,
    pub hint_v_px: f64,
}

/// The frame, its background and the truth.
pub struct Rendered {
    pub frame: Frame,
    pub background: Frame,
    pub truth: Truth,
    pub hint_centre_px: [f64; 2],
}

pub fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/frames")
}

fn png(path: &Path, t_s: f64) -> Frame {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_luma8();
    let (w, h) = img.dimensions();
    Frame::new("a", t_s, Roi::full(w, h), img.into_raw()).unwrap()
}

pub fn load() -> Rendered {
    let d = dir();
    let text = std::fs::read_to_string(d.join("truth.toml")).unwrap();
    let truth: Truth = toml::from_str(&text).unwrap();
    Rendered {
        frame: png(&d.join(&truth.frame), truth.t_s),
        background: png(&d.join(&truth.background), 0.0),
        hint_centre_px: [truth.hint_u_px, truth.hint_v_px],
        truth,
    }
}
