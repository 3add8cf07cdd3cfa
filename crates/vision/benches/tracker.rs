//! divan benches of the tracker in ms per frame on a committed rendered frame of the
//! paper scene (`assets/frames/`, no GPU needed): the whole 752×480 frame with a fixed
//! guess of the radius and no position, the whole frame with the predictor's radius,
//! and the search window (ROI) around the predicted position; each with one- and
//! two-sided votes. The `step_*` benches time the pipeline's steps on the same frame,
//! to see where a frame's time goes. Run: `cargo bench -p catchbench-vision`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::OnceLock;

use catchbench_camera::Frame;
use catchbench_vision::steps::{self, AccGeometry, LogKernel, Rect};
use catchbench_vision::{Hint, Tracker, TrackerParams, VoteMode};

mod common;
use common as rendered;

fn main() {
    divan::main();
}

fn data() -> &'static rendered::Rendered {
    static D: OnceLock<rendered::Rendered> = OnceLock::new();
    D.get_or_init(rendered::load)
}

const VOTES: [&str; 2] = ["one-sided", "two-sided"];

fn vote_mode(name: &str) -> VoteMode {
    if name == "two-sided" {
        VoteMode::TwoSided
    } else {
        VoteMode::OneSided
    }
}

/// A guess of the radius without the predictor: the middle of the flight's 7–14 px.
const FIXED_RADIUS_PX: f64 = 10.0;

fn bench_detect(b: divan::Bencher, vote: &str, radius_px: f64, centre: bool) {
    let d = data();
    let params = TrackerParams {
        vote: vote_mode(vote),
        roi_half_size_px: if centre { Some(64) } else { None },
        ..TrackerParams::default()
    };
    let mut tracker = Tracker::new(d.frame.roi.width, d.frame.roi.height, params);
    let hint = Hint {
        radius_px,
        center_px: centre.then_some(d.hint_centre_px),
    };
    b.bench_local(|| {
        tracker
            .detect(&d.frame, &d.background, &hint, d.truth.tracker_seed)
            .unwrap()
    });
}

/// The whole frame, a fixed radius guess, no position.
#[divan::bench(args = VOTES)]
fn full_frame_no_hint(b: divan::Bencher, vote: &str) {
    bench_detect(b, vote, FIXED_RADIUS_PX, false);
}

/// The whole frame with the predictor's radius (here the true radius as its stand-in).
#[divan::bench(args = VOTES)]
fn full_frame_radius_hint(b: divan::Bencher, vote: &str) {
    bench_detect(b, vote, data().truth.radius_px, false);
}

/// The 129×129 search window around the predicted centre (3 px off the true one).
#[divan::bench(args = VOTES)]
fn roi_hint(b: divan::Bencher, vote: &str) {
    bench_detect(b, vote, data().truth.radius_px, true);
}

/// The paper's pipeline as printed (whole-pixel maximum), whole frame, radius hint.
#[divan::bench(args = VOTES)]
fn paper_full_frame_radius_hint(b: divan::Bencher, vote: &str) {
    let d = data();
    let params = TrackerParams {
        vote: vote_mode(vote),
        roi_half_size_px: None,
        ..TrackerParams::paper()
    };
    let mut tracker = Tracker::new(d.frame.roi.width, d.frame.roi.height, params);
    let hint = Hint {
        radius_px: d.truth.radius_px,
        center_px: None,
    };
    b.bench_local(|| {
        tracker
            .detect(&d.frame, &d.background, &hint, d.truth.tracker_seed)
            .unwrap()
    });
}

// Per-step benches on the whole frame (the default parameters' steps, in order).

fn whole(f: &Frame) -> Rect {
    Rect {
        x0: 0,
        y0: 0,
        width: f.roi.width,
        height: f.roi.height,
    }
}

struct Stepped {
    diff: Vec<f32>,
    mask: Vec<u8>,
    work: Rect,
    kernel: LogKernel,
    log: Vec<f32>,
    points: Vec<[u32; 2]>,
    sampled: usize,
    geom: AccGeometry,
    acc: Vec<u32>,
}

/// Runs steps 1–5 once, to give each step's bench its inputs.
fn stepped() -> &'static Stepped {
    static S: OnceLock<Stepped> = OnceLock::new();
    S.get_or_init(|| {
        let d = data();
        let p = TrackerParams::default();
        let region = whole(&d.frame);
        let n = region.len();
        let (w, h) = (region.width as usize, region.height as usize);
        let mut diff = vec![0.0; n];
        let mut mask = vec![0; n];
        steps::motion(
            &d.frame,
            &d.background,
            region,
            0,
            p.motion_threshold_dn as f32,
            &mut diff,
            &mut mask,
        )
        .unwrap();
        let (bbox, _) = steps::motion_bbox(&mask, w, h).unwrap().unwrap();
        let kernel = LogKernel::new(p.log_sigma_px).unwrap();
        let margin = (kernel.radius() + steps::EDGE_MASK_BOUNDARY_RADIUS_PX + 2) as u32;
        let work = bbox.grown_within(margin, region.width, region.height);
        let tw = steps::log_tmp_width(work, w, &kernel);
        let mut ta = vec![0.0; tw * work.height as usize];
        let mut tb = ta.clone();
        let mut log = vec![0.0; work.len()];
        steps::laplacian_of_gaussian(&diff, w, h, work, &kernel, &mut ta, &mut tb, &mut log)
            .unwrap();
        let mut edges = vec![0; work.len()];
        let (mut points, mut crossings) = (Vec::new(), Vec::new());
        steps::zero_crossings(
            &log,
            work,
            p.edge_threshold_dn as f32,
            &mask,
            w,
            h,
            &mut edges,
            &mut points,
            &mut crossings,
        )
        .unwrap();
        let sampled = steps::sample_points(&mut points, p.sample_fraction, 1);
        let pad = d.truth.radius_px.ceil() as usize + 3;
        let geom = AccGeometry {
            width: work.width as usize + 2 * pad,
            height: work.height as usize + 2 * pad,
            pad,
            origin: [work.x0 as usize, work.y0 as usize],
        };
        let mut acc = vec![0; geom.width * geom.height];
        steps::vote(
            &points[..sampled],
            &diff,
            w,
            h,
            d.truth.radius_px,
            VoteMode::OneSided,
            &mut acc,
            geom,
        )
        .unwrap();
        Stepped {
            diff,
            mask,
            work,
            kernel,
            log,
            points,
            sampled,
            geom,
            acc,
        }
    })
}

#[divan::bench]
fn step_background_offset(b: divan::Bencher) {
    let d = data();
    let region = whole(&d.frame);
    b.bench_local(|| steps::background_offset_dn(&d.frame, &d.background, region).unwrap());
}

/// Baseline for `step_motion_mask_and_diff`: step 1 over the whole frame, difference
/// image and mask (`steps::motion`, what the tracker ran before).
#[divan::bench]
fn baseline_step_motion(b: divan::Bencher) {
    let d = data();
    let region = whole(&d.frame);
    let mut diff = vec![0.0; region.len()];
    let mut mask = vec![0; region.len()];
    b.bench_local(|| {
        steps::motion(
            &d.frame,
            &d.background,
            region,
            0,
            20.0,
            &mut diff,
            &mut mask,
        )
        .unwrap()
    });
}

#[divan::bench]
fn step_motion_bbox(b: divan::Bencher) {
    let s = stepped();
    let r = whole(&data().frame);
    b.bench_local(|| steps::motion_bbox(&s.mask, r.width as usize, r.height as usize).unwrap());
}

#[divan::bench]
fn step_log_on_work_rect(b: divan::Bencher) {
    let s = stepped();
    let r = whole(&data().frame);
    let (w, h) = (r.width as usize, r.height as usize);
    let tw = steps::log_tmp_width(s.work, w, &s.kernel);
    let mut ta = vec![0.0; tw * s.work.height as usize];
    let mut tb = ta.clone();
    let mut log = vec![0.0; s.work.len()];
    b.bench_local(|| {
        steps::laplacian_of_gaussian(&s.diff, w, h, s.work, &s.kernel, &mut ta, &mut tb, &mut log)
            .unwrap()
    });
}

#[divan::bench]
fn step_zero_crossings(b: divan::Bencher) {
    let s = stepped();
    let r = whole(&data().frame);
    let (w, h) = (r.width as usize, r.height as usize);
    let mut edges = vec![0; s.work.len()];
    let (mut points, mut crossings) = (Vec::with_capacity(4096), Vec::with_capacity(8192));
    b.bench_local(|| {
        steps::zero_crossings(
            &s.log,
            s.work,
            2.0,
            &s.mask,
            w,
            h,
            &mut edges,
            &mut points,
            &mut crossings,
        )
        .unwrap()
    });
}

#[divan::bench]
fn step_vote(b: divan::Bencher) {
    let s = stepped();
    let r = whole(&data().frame);
    let mut acc = vec![0; s.geom.width * s.geom.height];
    b.bench_local(|| {
        steps::vote(
            &s.points[..s.sampled],
            &s.diff,
            r.width as usize,
            r.height as usize,
            data().truth.radius_px,
            VoteMode::OneSided,
            &mut acc,
            s.geom,
        )
        .unwrap()
    });
}

#[divan::bench]
fn step_box_filter_and_argmax(b: divan::Bencher) {
    let s = stepped();
    let (w, h) = (s.geom.width, s.geom.height);
    let mut tmp = vec![0; w * h];
    let mut dst = vec![0; w * h];
    b.bench_local(|| {
        steps::box_filter(&s.acc, w, h, 1, &mut tmp, &mut dst).unwrap();
        steps::argmax(&dst, w, h, 3)
    });
}

/// Baseline for `step_background_offset`: the full-frame histogram median the tracker
/// used before the subsampled candidate with an exact check (same answer).
#[divan::bench]
fn baseline_background_offset_full_histogram(b: divan::Bencher) {
    let d = data();
    b.bench_local(|| {
        let mut hist = [0u32; 511];
        for (&p, &q) in d.frame.pixels.iter().zip(&d.background.pixels) {
            let bin = (i32::from(p) - i32::from(q) + 255) as usize;
            if let Some(h) = hist.get_mut(bin) {
                *h += 1;
            }
        }
        let half = (d.frame.pixels.len() as u64).div_ceil(2);
        let mut acc = 0u64;
        hist.iter()
            .position(|&h| {
                acc += u64::from(h);
                acc >= half
            })
            .map(|bin| bin as i32 - 255)
    });
}

/// Step 1 as the tracker runs it now: the mask over the frame, the difference image
/// only around the motion (the same values as `baseline_step_motion`'s).
#[divan::bench]
fn step_motion_mask_and_diff(b: divan::Bencher) {
    let d = data();
    let s = stepped();
    let region = whole(&d.frame);
    let mut diff = vec![0.0; region.len()];
    let mut mask = vec![0; region.len()];
    let reach = s
        .work
        .grown_within(s.kernel.radius() as u32, region.width, region.height);
    b.bench_local(|| {
        steps::motion_mask(&d.frame, &d.background, region, 0, 20.0, &mut mask).unwrap();
        steps::abs_diff(&d.frame, &d.background, region, reach, 0, &mut diff).unwrap();
    });
}
