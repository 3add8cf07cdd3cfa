//! A small driver for instruction-count profiling of one tracker path on the committed
//! rendered frame (`assets/frames/`): `valgrind --tool=callgrind
//! target/release/examples/profile_detect [default|paper|roi] [REPS]`. Prints the
//! detection, so the answer can be compared across changes.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a tool: panic on bad input

use catchbench_camera::{Frame, Roi};
use catchbench_vision::{Hint, Tracker, TrackerParams};
use std::path::Path;

fn png(path: &Path) -> Frame {
    let img = image::open(path).expect("frame").to_luma8();
    let (w, h) = img.dimensions();
    Frame::new("a", 0.0, Roi::full(w, h), img.into_raw()).unwrap()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "default".into());
    let reps: usize = args.next().map_or(20, |s| s.parse().unwrap());
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/frames");
    let frame = png(&dir.join("throw1-frame12.png"));
    let background = png(&dir.join("throw1-background.png"));
    let (params, centre) = match which.as_str() {
        "paper" => (
            TrackerParams {
                roi_half_size_px: None,
                ..TrackerParams::paper()
            },
            None,
        ),
        "roi" => (
            TrackerParams::default(),
            Some([367.39195584877467, 232.88813300986178]),
        ),
        _ => (
            TrackerParams {
                roi_half_size_px: None,
                ..TrackerParams::default()
            },
            None,
        ),
    };
    let mut tracker = Tracker::new(frame.roi.width, frame.roi.height, params);
    let hint = Hint {
        radius_px: 9.286392309317037,
        center_px: centre,
    };
    let mut last = None;
    for _ in 0..reps {
        last = tracker.detect(&frame, &background, &hint, 12).unwrap();
    }
    println!("{which}: {last:?}");
}
