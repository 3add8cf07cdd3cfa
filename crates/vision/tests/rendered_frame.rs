//! The tracker on a committed rendered frame of the paper scene (`assets/frames/`, a
//! camera A frame at default noise and its background, from
//! `crates/bench/examples/tracker_dataset.rs`) against the renderer's ground truth
//! committed next to it: a regression test of the whole pipeline on real renderer
//! output (the synthetic discs of `tracker.rs` are idealised), within the tracker's 0.3 px target.

#![allow(clippy::unwrap_used)]

#[path = "../benches/common/mod.rs"]
mod rendered;

use catchbench_vision::{Hint, Refine, Tracker, TrackerParams, VoteMode};

fn error_px(params: TrackerParams, centre_hint: bool) -> f64 {
    let d = rendered::load();
    let mut tracker = Tracker::new(d.frame.roi.width, d.frame.roi.height, params);
    let hint = Hint {
        radius_px: d.truth.radius_px,
        center_px: centre_hint.then_some(d.hint_centre_px),
    };
    let det = tracker
        .detect(&d.frame, &d.background, &hint, d.truth.tracker_seed)
        .unwrap()
        .unwrap_or_else(|| panic!("{params:?}: no detection"));
    let e = (det.u_px - d.truth.u_px).hypot(det.v_px - d.truth.v_px);
    println!(
        "{:?}, {:?}, window {:?}: ({:.3}, {:.3}) px, error {e:.3} px",
        params.refine, params.vote, params.roi_half_size_px, det.u_px, det.v_px
    );
    e
}

/// Our pipeline (circle fit), whole frame and search window, one- and two-sided votes:
/// the centre within 0.3 px of the truth.
#[test]
fn circle_fit_finds_the_rendered_ball_within_three_tenths() {
    for vote in [VoteMode::OneSided, VoteMode::TwoSided] {
        for (roi, centre) in [(None, false), (Some(64), true)] {
            let p = TrackerParams {
                vote,
                roi_half_size_px: roi,
                ..TrackerParams::default()
            };
            assert!(error_px(p, centre) <= 0.3);
        }
    }
}

/// The paper's whole-pixel maximum: within a pixel (its quantisation, ±0.5 px per axis,
/// plus the vote's scatter).
#[test]
fn paper_pipeline_finds_the_rendered_ball_within_a_pixel() {
    let p = TrackerParams {
        roi_half_size_px: None,
        ..TrackerParams::paper()
    };
    assert!(error_px(p, false) <= 1.0);
    let p = TrackerParams {
        refine: Refine::Parabolic,
        ..p
    };
    assert!(error_px(p, false) <= 1.0);
}

/// The background as the frame: no motion, no ball.
#[test]
fn background_alone_gives_no_detection() {
    let d = rendered::load();
    let mut tracker = Tracker::new(
        d.frame.roi.width,
        d.frame.roi.height,
        TrackerParams {
            roi_half_size_px: None,
            ..TrackerParams::default()
        },
    );
    let hint = Hint {
        radius_px: d.truth.radius_px,
        center_px: None,
    };
    let det = tracker
        .detect(&d.background, &d.background, &hint, 1)
        .unwrap();
    assert_eq!(det, None);
}
