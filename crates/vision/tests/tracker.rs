//! The tracker against ground truth it never sees: synthetic anti-aliased discs at known
//! sub-pixel centres (see `common`). The bounds come from the task: ≤ 0.1 px centre error
//! noise-free and ≤ 0.3 px RMS at σ = 2.5–3 DN with refinement, ~0.7 px for the paper's
//! whole-pixel maximum, ≥ 99.5 % detections and ≤ 0.1 % false detections.

#![allow(clippy::unwrap_used)] // test helpers outside #[test]: a failure should panic

mod common;

use catchbench_camera::{Frame, Roi};
use catchbench_vision::synthetic::{self, Bar, Disc, Scene, Texture, crop};
use catchbench_vision::{
    EDGE_PX_PER_RADIUS, Hint, Refine, Tracker, TrackerParams, VisionError, VoteMode,
};
use common::{CaseSpec, SIZE, case, run};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn noisy(sigma: f64) -> CaseSpec {
    CaseSpec {
        noise_sigma_dn: sigma,
        ..CaseSpec::default()
    }
}

fn with(refine: Refine, vote: VoteMode) -> TrackerParams {
    TrackerParams {
        refine,
        vote,
        ..TrackerParams::default()
    }
}

/// Noise-free anti-aliased discs: the circle fit finds the centre to 0.1 px, each frame.
#[test]
fn circle_fit_noise_free_within_a_tenth_of_a_pixel() {
    for vote in [VoteMode::OneSided, VoteMode::TwoSided] {
        let s = run(with(Refine::CircleFit, vote), CaseSpec::default(), 100);
        println!("CircleFit {vote:?} noise-free: {s:?}");
        assert_eq!(s.detected, 100);
        assert!(s.max_px <= 0.1, "{s:?}");
    }
}

/// σ = 2.5 and 3 DN noise in both frame and background: ≤ 0.3 px RMS over 100 frames.
#[test]
fn circle_fit_noisy_rms_below_three_tenths() {
    for sigma in [2.5, 3.0] {
        let s = run(TrackerParams::default(), noisy(sigma), 100);
        println!("default, sigma {sigma} DN: {s:?}");
        assert_eq!(s.detected, 100);
        assert!(s.rms_px <= 0.3, "{s:?}");
    }
}

/// The paper's pipeline (whole-pixel maximum of the box-filtered accumulator) is within
/// about 0.7 px; the parabolic fit is no worse.
#[test]
fn paper_and_parabolic_modes_within_seven_tenths() {
    for refine in [Refine::None, Refine::Parabolic] {
        for vote in [VoteMode::OneSided, VoteMode::TwoSided] {
            let s = run(with(refine, vote), noisy(2.5), 100);
            println!("{refine:?} {vote:?} sigma 2.5: {s:?}");
            assert_eq!(s.detected, 100);
            assert!(s.rms_px <= 0.7, "{s:?}");
            assert!(s.max_px <= 1.5, "{s:?}");
        }
    }
}

/// With no hint centre the tracker searches the motion mask's bounding box over the
/// whole frame: ≥ 99.5 % of 400 noisy in-view balls are found.
#[test]
fn detection_rate_without_hint_centre() {
    let mut tracker = Tracker::new(SIZE, SIZE, TrackerParams::default());
    let n = 400;
    let mut found = 0;
    for i in 0..n {
        let c = case(noisy(3.0), 1000 + i);
        let hint = Hint {
            radius_px: c.disc.radius_px,
            center_px: None,
        };
        if let Some(d) = tracker.detect(&c.frame, &c.background, &hint, i).unwrap() {
            let e = (d.u_px - c.disc.center_px[0]).hypot(d.v_px - c.disc.center_px[1]);
            if e < 1.0 {
                found += 1;
            }
        }
    }
    println!("detected {found}/{n}");
    assert!(found as f64 >= 0.995 * n as f64, "{found}/{n}");
}

/// A radius hint 10 % off still finds the ball, and the fit reports the true radius.
#[test]
fn radius_hint_ten_percent_off() {
    let mut tracker = Tracker::new(SIZE, SIZE, TrackerParams::default());
    for i in 0..50 {
        let c = case(noisy(2.5), 2000 + i);
        let factor = if i % 2 == 0 { 1.1 } else { 0.9 };
        let hint = Hint {
            radius_px: c.disc.radius_px * factor,
            center_px: None,
        };
        let d = tracker
            .detect(&c.frame, &c.background, &hint, i)
            .unwrap()
            .unwrap();
        let e = (d.u_px - c.disc.center_px[0]).hypot(d.v_px - c.disc.center_px[1]);
        assert!(e < 0.3, "case {i}: error {e}");
        assert!(
            (d.radius_px - c.disc.radius_px).abs() < 0.5,
            "{d:?} {:?}",
            c.disc
        );
    }
}

/// Background against background with fresh noise (σ = 3 DN), 1000 frames, with and
/// without a hint centre: at most one false detection (0.1 %).
#[test]
fn false_detections_on_no_ball_frames() {
    let mut tracker = Tracker::new(SIZE, SIZE, TrackerParams::default());
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let texture = Texture::new(SIZE, SIZE, 90.0, 25.0, &mut rng);
    let scene = Scene {
        noise_sigma_dn: 3.0,
        ..Scene::default()
    };
    let mut false_hits = 0;
    for i in 0..1000u64 {
        let bg = synthetic::frame(&texture, &scene, &mut rng);
        let fr = synthetic::frame(&texture, &scene, &mut rng);
        let hint = Hint {
            radius_px: 6.0 + (i % 10) as f64,
            center_px: (i % 2 == 0).then_some([64.0, 64.0]),
        };
        if tracker.detect(&fr, &bg, &hint, i).unwrap().is_some() {
            false_hits += 1;
        }
    }
    assert!(false_hits <= 1, "{false_hits} false detections in 1000");
}

/// A dark ball on a bright background: `|I − B|` makes it the bright side of the
/// difference image, so both vote modes find it.
#[test]
fn dark_ball_on_bright_background() {
    let spec = CaseSpec {
        dark: true,
        noise_sigma_dn: 2.5,
        ..CaseSpec::default()
    };
    for vote in [VoteMode::OneSided, VoteMode::TwoSided] {
        for refine in [Refine::None, Refine::CircleFit] {
            let s = run(with(refine, vote), spec, 50);
            println!("dark {refine:?} {vote:?}: {s:?}");
            assert_eq!(s.detected, 50);
            let bound = if refine == Refine::None { 0.7 } else { 0.3 };
            assert!(s.rms_px <= bound, "{s:?}");
        }
    }
}

/// A shading gradient of ±30 DN across the disc (lit from one side) moves the fitted
/// centre by less than 0.3 px RMS.
#[test]
fn shaded_ball() {
    let spec = CaseSpec {
        shading_dn: 30.0,
        noise_sigma_dn: 2.5,
        ..CaseSpec::default()
    };
    let s = run(TrackerParams::default(), spec, 50);
    println!("shaded: {s:?}");
    assert_eq!(s.detected, 50);
    assert!(s.rms_px <= 0.3, "{s:?}");
}

fn render_pair(
    texture: &Texture,
    disc: Disc,
    bar: Option<Bar>,
    offset_dn: f64,
    seed: u64,
) -> (Frame, Frame) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bg = synthetic::frame(
        texture,
        &Scene {
            bar,
            noise_sigma_dn: 2.5,
            ..Scene::default()
        },
        &mut rng,
    );
    let fr = synthetic::frame(
        texture,
        &Scene {
            disc: Some(disc),
            bar,
            offset_dn,
            noise_sigma_dn: 2.5,
        },
        &mut rng,
    );
    (fr, bg)
}

fn texture(seed: u64) -> Texture {
    Texture::new(SIZE, SIZE, 90.0, 25.0, &mut ChaCha8Rng::seed_from_u64(seed))
}

/// A ball with about 30 % of its disc beyond the frame's left edge is still found, to
/// half a pixel, with a lower confidence than in full view.
#[test]
fn ball_partly_outside_the_frame() {
    let t = texture(5);
    let mut tracker = Tracker::new(SIZE, SIZE, TrackerParams::default());
    let mut full_conf = 0.0;
    for (cx, seed) in [(60.3, 1), (3.4, 2)] {
        let disc = Disc {
            center_px: [cx, 70.6],
            radius_px: 10.0,
            dn: 190.0,
            shading_dn: 0.0,
        };
        let (fr, bg) = render_pair(&t, disc, None, 0.0, seed);
        let hint = Hint {
            radius_px: 10.0,
            center_px: Some([cx + 2.0, 70.0]),
        };
        let d = tracker.detect(&fr, &bg, &hint, 3).unwrap().unwrap();
        let e = (d.u_px - cx).hypot(d.v_px - 70.6);
        println!("centre u = {cx}: {d:?}, error {e:.3} px");
        assert!(e < 0.5, "error {e}");
        if seed == 1 {
            full_conf = d.confidence;
        } else {
            assert!(d.confidence < full_conf, "{} vs {full_conf}", d.confidence);
        }
    }
}

/// A static 4 px bar across the ball's middle (in the background too) hides a band of
/// the disc; the ball is still found to half a pixel, with lower confidence.
#[test]
fn ball_behind_a_bar() {
    let t = texture(6);
    let mut tracker = Tracker::new(SIZE, SIZE, TrackerParams::default());
    for (i, r) in [7.0, 10.0, 13.0].into_iter().enumerate() {
        let disc = Disc {
            center_px: [64.3, 60.8],
            radius_px: r,
            dn: 190.0,
            shading_dn: 0.0,
        };
        let bar = Bar {
            x0_px: 62.0,
            x1_px: 66.0,
            dn: 40.0,
        };
        let (fr, bg) = render_pair(&t, disc, Some(bar), 0.0, 10 + i as u64);
        let hint = Hint {
            radius_px: r,
            center_px: Some([65.0, 61.0]),
        };
        let d = tracker.detect(&fr, &bg, &hint, 4).unwrap().unwrap();
        let e = (d.u_px - 64.3).hypot(d.v_px - 60.8);
        println!("bar, r = {r}: {d:?}, error {e:.3} px");
        assert!(e < 0.5, "r = {r}: error {e}");
        assert!(d.confidence < 0.95);
    }
}

/// A global brightness change between background and frame (the hall lights): with the
/// median offset removed, the ball is found as if nothing had changed. Without it, a
/// +25 DN change (just above the 20 DN threshold) leaves a ragged mask and a weaker
/// answer, and +40 DN makes the whole frame "motion", with no mask boundary: no ball.
#[test]
fn global_brightness_offset_is_compensated() {
    let t = texture(7);
    let disc = Disc {
        center_px: [50.7, 77.2],
        radius_px: 9.0,
        dn: 210.0,
        shading_dn: 0.0,
    };
    let hint = Hint {
        radius_px: 9.0,
        center_px: None,
    };
    let mut on = Tracker::new(SIZE, SIZE, TrackerParams::default());
    let (fr, bg) = render_pair(&t, disc, None, 40.0, 22);
    let d = on.detect(&fr, &bg, &hint, 1).unwrap().unwrap();
    let e = (d.u_px - 50.7).hypot(d.v_px - 77.2);
    assert!(e < 0.2, "compensated error {e} at +40 DN");
    let mut off = Tracker::new(
        SIZE,
        SIZE,
        TrackerParams {
            compensate_background_offset: false,
            ..TrackerParams::default()
        },
    );
    assert_eq!(off.detect(&fr, &bg, &hint, 1).unwrap(), None);

    let (fr, bg) = render_pair(&t, disc, None, 25.0, 21);
    let d = on.detect(&fr, &bg, &hint, 1).unwrap().unwrap();
    let e = (d.u_px - 50.7).hypot(d.v_px - 77.2);
    assert!(e < 0.2, "compensated error {e}");
    let mut off = Tracker::new(
        SIZE,
        SIZE,
        TrackerParams {
            compensate_background_offset: false,
            ..TrackerParams::default()
        },
    );
    let without = off.detect(&fr, &bg, &hint, 1).unwrap();
    println!("compensated {d:?}, uncompensated {without:?}");
    if let Some(w) = without {
        assert!(w.confidence < d.confidence);
    }
}

/// An ROI frame of a 752 × 480 sensor reports full-sensor coordinates, with a full-frame
/// background and with a background cut to the same ROI, and agrees with the full frame.
#[test]
fn roi_frames_report_full_sensor_coordinates() {
    let (w, h) = (752, 480);
    let t = Texture::new(w, h, 90.0, 25.0, &mut ChaCha8Rng::seed_from_u64(8));
    let disc = Disc {
        center_px: [500.3, 300.6],
        radius_px: 8.0,
        dn: 190.0,
        shading_dn: 0.0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let bg = synthetic::frame(
        &t,
        &Scene {
            noise_sigma_dn: 2.0,
            ..Scene::default()
        },
        &mut rng,
    );
    let full = synthetic::frame(
        &t,
        &Scene {
            disc: Some(disc),
            noise_sigma_dn: 2.0,
            ..Scene::default()
        },
        &mut rng,
    );
    let roi = Roi {
        x0: 440,
        y0: 240,
        width: 128,
        height: 128,
    };
    let fr = crop(&full.pixels, w, roi, 0.0);
    let bg_roi = crop(&bg.pixels, w, roi, 0.0);
    let mut tracker = Tracker::new(w, h, TrackerParams::default());
    for center in [None, Some([498.0, 302.0])] {
        let hint = Hint {
            radius_px: 8.0,
            center_px: center,
        };
        let a = tracker.detect(&fr, &bg, &hint, 5).unwrap().unwrap();
        let b = tracker.detect(&fr, &bg_roi, &hint, 5).unwrap().unwrap();
        let c = tracker.detect(&full, &bg, &hint, 5).unwrap().unwrap();
        for d in [a, b, c] {
            let e = (d.u_px - 500.3).hypot(d.v_px - 300.6);
            assert!(e < 0.15, "{d:?}: error {e}");
        }
        assert_eq!(a, b);
    }
}

/// Wrong inputs are errors, never panics.
#[test]
fn bad_inputs_are_errors() {
    let c = case(CaseSpec::default(), 0);
    let hint = Hint {
        radius_px: 8.0,
        center_px: None,
    };
    let mut tracker = Tracker::new(SIZE, SIZE, TrackerParams::default());
    // A background that does not cover the frame.
    let small_bg = crop(
        &c.background.pixels,
        SIZE,
        Roi {
            x0: 0,
            y0: 0,
            width: 64,
            height: 64,
        },
        0.0,
    );
    assert!(matches!(
        tracker.detect(&c.frame, &small_bg, &hint, 0),
        Err(VisionError::BackgroundDoesNotCover { .. })
    ));
    // A background whose buffer does not match its ROI.
    let mut short = c.background.clone();
    short.pixels.truncate(100);
    assert!(matches!(
        tracker.detect(&c.frame, &short, &hint, 0),
        Err(VisionError::FrameSize {
            which: "background",
            ..
        })
    ));
    // A frame that does not fit the sensor.
    let mut small = Tracker::new(64, 64, TrackerParams::default());
    assert!(matches!(
        small.detect(&c.frame, &c.background, &hint, 0),
        Err(VisionError::FrameOutsideSensor { .. })
    ));
    // Radius and centre.
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e6] {
        let h = Hint {
            radius_px: r,
            center_px: None,
        };
        assert!(matches!(
            tracker.detect(&c.frame, &c.background, &h, 0),
            Err(VisionError::InvalidRadius { .. })
        ));
    }
    let h = Hint {
        radius_px: 8.0,
        center_px: Some([f64::NAN, 3.0]),
    };
    assert!(matches!(
        tracker.detect(&c.frame, &c.background, &h, 0),
        Err(VisionError::InvalidCenter { .. })
    ));
    // Parameters.
    for params in [
        TrackerParams {
            log_sigma_px: 0.0,
            ..TrackerParams::default()
        },
        TrackerParams {
            sample_fraction: 0.0,
            ..TrackerParams::default()
        },
        TrackerParams {
            motion_threshold_dn: f64::NAN,
            ..TrackerParams::default()
        },
    ] {
        let mut t = Tracker::new(SIZE, SIZE, params);
        assert!(matches!(
            t.detect(&c.frame, &c.background, &hint, 0),
            Err(VisionError::InvalidParam { .. })
        ));
    }
    // A hint centre far outside the frame: nothing to look at, no ball.
    let h = Hint {
        radius_px: 8.0,
        center_px: Some([-500.0, 40.0]),
    };
    assert!(
        tracker
            .detect(&c.frame, &c.background, &h, 0)
            .unwrap()
            .is_none()
    );
}

/// The same seed gives the same detection; the seed only picks the voting subset.
#[test]
fn deterministic_per_seed() {
    let c = case(noisy(2.5), 3);
    let hint = Hint {
        radius_px: c.disc.radius_px,
        center_px: None,
    };
    let mut a = Tracker::new(SIZE, SIZE, with(Refine::None, VoteMode::OneSided));
    let mut b = Tracker::new(SIZE, SIZE, with(Refine::None, VoteMode::OneSided));
    for seed in 0..10 {
        let da = a.detect(&c.frame, &c.background, &hint, seed).unwrap();
        let db = b.detect(&c.frame, &c.background, &hint, seed).unwrap();
        assert_eq!(da, db);
    }
}

/// `EDGE_PX_PER_RADIUS`, which scales the confidence, matches the edge pixels found on
/// clean discs to 10 %.
#[test]
fn edge_pixel_count_matches_constant() {
    let s = run(TrackerParams::default(), CaseSpec::default(), 50);
    println!("edges per px radius: {:.2}", s.edges_per_r);
    assert!(
        (s.edges_per_r / EDGE_PX_PER_RADIUS - 1.0).abs() < 0.1,
        "{s:?}"
    );
    assert!(s.mean_confidence > 0.9, "{s:?}");
}
