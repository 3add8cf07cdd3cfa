//! The tracker's robustness, against ground truth the tracker never sees: synthetic frames
//! (`common/robust.rs`, σ = 2.5 DN noise, balls of 7-13 px radius, whole frame, radius
//! hint only) with a changed background, partial occlusion and a ball partly outside
//! the frame. Each test asserts ours (the defaults) on 100 frames, and where the
//! paper's pipeline as printed fails, that it does (so the switch is what helps).
//!
//! Bounds: the targets (≥ 99.5 % detected, ≤ 0.3 px RMS) where the whole ball
//! is visible; for occluded or cut balls, where fewer edge points remain, the measured
//! figures of `examples/robustness.rs` (200 frames) with a margin of about 1.5×.

#![allow(clippy::unwrap_used)]

#[path = "common/robust.rs"]
mod robust;

use robust::{Case, Score, ours, paper, score};

const N: u64 = 100;

fn check(case: Case, min_detected: usize, max_rms_px: f64) -> Score {
    let s = score(ours(), case, N);
    println!("{case:?}: ours {s:?}");
    assert!(s.detected - s.far >= min_detected, "{case:?}: {s:?}");
    assert!(s.far == 0, "{case:?}: {s:?}");
    assert!(s.rms_px <= max_rms_px, "{case:?}: {s:?}");
    s
}

/// The hall 12 DN brighter or 15 DN darker than in the background (below the 20 DN
/// threshold): the median offset removed, as accurate as with no change.
#[test]
fn brightness_change_below_the_threshold() {
    let clean = check(Case::Clean, 100, 0.1);
    for case in [Case::Brighter12, Case::Darker15] {
        let s = check(case, 100, 0.1);
        assert!(
            s.rms_px <= clean.rms_px + 0.01,
            "{case:?}: {s:?} vs {clean:?}"
        );
    }
}

/// The hall 30 DN brighter (above the threshold): every pixel is "motion" for the
/// paper's pipeline, which then finds (almost) nothing; ours removes the offset first.
#[test]
fn brightness_change_above_the_threshold() {
    check(Case::Brighter30, 100, 0.1);
    let p = score(paper(), Case::Brighter30, N);
    println!("paper: {p:?}");
    assert!(p.detected <= 5, "{p:?}");
}

/// An object that appeared in the hall since the background was taken: its motion
/// blob has no circle of the ball's radius, so the ball's peak still wins.
#[test]
fn new_object_in_the_background() {
    check(Case::NewObject, 100, 0.1);
}

/// A 5 px portal beam across the ball (measured: 199/200, 0.21 px RMS, 0.56 px max).
#[test]
fn portal_beam_across_the_ball() {
    check(Case::PortalBeam, 98, 0.3);
}

/// The gripper disc covering a crescent of about a quarter of the ball (measured
/// 200/200, 0.10 px RMS).
#[test]
fn gripper_in_front_of_the_ball() {
    check(Case::Gripper, 100, 0.15);
}

/// A ball 30-40 % outside the frame (measured 200/200, 0.09 px RMS).
#[test]
fn ball_partly_outside_the_frame() {
    check(Case::PartlyOutside, 100, 0.15);
}
