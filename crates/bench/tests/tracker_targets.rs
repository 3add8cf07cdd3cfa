//! The tracker's accuracy targets on rendered frames of the paper scene at default noise,
//! against the renderer's ground truth (the same numbers as `catchbench render`'s
//! sidecar: the true camera's projection of the ball's centre and apparent radius at the
//! exposure mid-time):
//! - centre error ≤ 0.3 px RMS on frames with the ball fully in view;
//! - detection in ≥ 99.5 % of those frames;
//! - ≤ 0.1 % false detections on frames with no ball.
//!
//! The ball frames are the closed loop's own: `run_throw` with the tracker's search
//! windows rendered (`ThrowOptions::render_roi`, byte-identical to full frames, see
//! `roi_equivalence.rs`), the tracker at the scene's parameters, the predictor's hints
//! from the calibrated camera. "Fully in view": the ball's disc lies inside the frame
//! and the gripper disc, waiting at home in the gate plane between the camera and the
//! ball, covers no part of it (it does on the last few frames before the gate).
//!
//! The no-ball frames: at every frame time of each throw, the same scene without the
//! ball (fresh noise seeds), a window around where the ball would be, the loop's
//! background crop, and the tracker given the ball's true radius and centre as hint
//! (the predictor's stand-in: it would point there).
//!
//! Sample size: `THROWS` = 40 throws give ~1050 in-view frames and ~1090 no-ball
//! frames (the figures are printed; ~8 s per 12 throws in the dev profile here). With
//! ~1050 in-view frames, 99.5 % allows five misses; with ~1090 no-ball frames, 0.1 %
//! allows one false detection, and zero of ~1090 bounds the true rate below 0.28 %
//! (95 %, one-sided, rule of three): the test enforces the targets as point estimates
//! on this sample, it cannot prove a rate of 0.1 %. `crates/bench/examples/
//! tracker_dataset.rs` and `docs/tracker-vs-hough.md` give the same on full frames.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_bench::{
    ThrowOptions, frame_times, physics_throw, render_geometry, run_throw, sensor_model,
};
use catchbench_camera::{Camera, Point3, Roi};
use catchbench_recorded::params::tracker_params;
use catchbench_render::{BackendChoice, FrameRequest, GpuContext, Renderer, SensorModel};
use catchbench_scene::{Scene, load_scene};
use catchbench_study::{Stream, stream};
use catchbench_vision::{Hint, Tracker};
use rand::RngExt;

mod common;
use common::gripper_at;

/// Throws rendered (each ~27 frames from release to the gate, ~26 fully in view).
const THROWS: u64 = 40;

/// Margin of "fully in view" beyond the ball's radius, px.
const MARGIN_PX: f64 = 1.0;

/// Keys the no-ball frames' noise apart from every throw's sensor stream.
const NO_BALL_KEY: u64 = 1 << 63;

fn point(p: [f64; 3]) -> Point3<f64> {
    Point3::new(p[0], p[1], p[2])
}

/// The ball's true pixel centre and radius, if its disc is fully in view.
fn fully_in_view(
    cam: &Camera,
    ball: [f64; 3],
    ball_radius_m: f64,
    gripper: [f64; 3],
    gripper_radius_m: f64,
) -> Option<([f64; 2], f64)> {
    let b = point(ball);
    let uv = cam.project(&b).ok()?;
    let r = cam.apparent_radius_px(&b, ball_radius_m).ok()?;
    if !cam.in_view(uv, r + MARGIN_PX) {
        return None;
    }
    let g = point(gripper);
    let g_uv = cam.project(&g).ok()?;
    let g_r = cam.apparent_radius_px(&g, gripper_radius_m).ok()?;
    let covered = cam.depth(&b) > cam.depth(&g)
        && (uv[0] - g_uv[0]).hypot(uv[1] - g_uv[1]) < r + g_r + MARGIN_PX;
    (!covered).then_some((uv, r))
}

/// The counts the targets are judged on.
#[derive(Default)]
struct Tally {
    /// Squared centre errors of the detected in-view frames, px².
    errs_sq: Vec<f64>,
    in_view: usize,
    detected: usize,
    no_ball: usize,
    false_det: usize,
    /// The largest centre error, px, its throw and its time, s.
    worst: (f64, u64, f64),
}

/// What every frame of the test shares: the paper scene, its camera A, the renderer, the
/// tracker at the scene's parameters and camera A's sensor.
struct Bench {
    scene: Scene,
    cam: Camera,
    renderer: Renderer,
    tracker: Tracker,
    /// The tracker's search window's half-size, px.
    half: u32,
    sensor: SensorModel,
}

#[test]
fn tracker_meets_its_targets_on_rendered_frames() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml");
    let scene = load_scene(&path, &[]).unwrap();
    let ctx = GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap();
    let renderer = Renderer::new(&ctx, &render_geometry(&scene)).unwrap();
    let cam = scene.cameras.a.camera();
    let params = tracker_params(&scene);
    let mut bench = Bench {
        cam,
        renderer,
        tracker: Tracker::new(cam.intrinsics.width_px, cam.intrinsics.height_px, params),
        half: params.roi_half_size_px.unwrap_or(64),
        sensor: sensor_model(&scene.cameras.a.sensor),
        scene,
    };
    let mut tally = Tally::default();
    for seed in 1..=THROWS {
        ball_frames_of_the_closed_loop(&mut bench, seed, &mut tally);
        no_ball_frames(&mut bench, seed, &mut tally);
    }
    let Tally {
        errs_sq,
        in_view,
        detected,
        no_ball,
        false_det,
        worst,
    } = tally;
    let rms = (errs_sq.iter().sum::<f64>() / errs_sq.len().max(1) as f64).sqrt();
    let rate = detected as f64 / in_view.max(1) as f64;
    let false_rate = false_det as f64 / no_ball.max(1) as f64;
    println!(
        "{THROWS} throws: ball fully in view in {in_view} frames, detected {detected} \
         ({:.2} %), centre error RMS {rms:.3} px (worst {:.3} px, throw {}, t {:.4} s); \
         no-ball frames {no_ball}, false detections {false_det} ({:.2} %)",
        100.0 * rate,
        worst.0,
        worst.1,
        worst.2,
        100.0 * false_rate
    );
    assert!(
        in_view >= 200,
        "too few in-view frames for the targets: {in_view}"
    );
    assert!(no_ball >= 200, "too few no-ball frames: {no_ball}");
    assert!(rms <= 0.3, "centre error RMS {rms:.3} px > 0.3 px");
    assert!(
        rate >= 0.995,
        "detected {detected} of {in_view} in-view frames ({:.2} % < 99.5 %)",
        100.0 * rate
    );
    assert!(
        false_rate <= 0.001,
        "{false_det} false detections in {no_ball} no-ball frames ({:.2} % > 0.1 %)",
        100.0 * false_rate
    );
}

/// Ball frames: throw `seed`'s closed-loop detections against the truth.
fn ball_frames_of_the_closed_loop(bench: &mut Bench, seed: u64, tally: &mut Tally) {
    let scene = &bench.scene;
    let opts = ThrowOptions {
        keep_frames: false,
        frames_until_pass: true,
        render_roi: true,
    };
    let out = run_throw(scene, seed, &mut bench.renderer, opts).unwrap();
    // Camera A's frames only (the records also hold camera B's frames and camera
    // A's triggered shot, when the scene observes the passage).
    for row in out.observations.iter().filter(|r| r.camera == "a") {
        let Some((uv, _r)) = fully_in_view(
            &bench.cam,
            row.true_m,
            scene.object.radius_m,
            // After the deadline the gripper moves to the prediction, where the ball comes.
            gripper_at(scene, &out.gantry, row.t_s),
            scene.gantry.gripper_radius_m,
        ) else {
            continue;
        };
        tally.in_view += 1;
        if let Some(d) = row.uv_px {
            tally.detected += 1;
            let e = (d[0] - uv[0]).hypot(d[1] - uv[1]);
            tally.errs_sq.push(e * e);
            if e > tally.worst.0 {
                tally.worst = (e, seed, row.t_s);
            }
        }
    }
}

/// No-ball frames at throw `seed`'s frame times, windows where the ball would be, the
/// tracker told the ball's true radius and centre.
fn no_ball_frames(bench: &mut Bench, seed: u64, tally: &mut Tally) {
    let (scene, cam, half) = (&bench.scene, bench.cam, bench.half);
    let (w, h) = (cam.intrinsics.width_px, cam.intrinsics.height_px);
    let gripper = [
        scene.gate.x_m,
        scene.gantry.center_m[0],
        scene.gantry.center_m[1],
    ];
    let flight = physics_throw(scene, seed).unwrap().flight;
    let t_end = flight.gate().map_or(0.3, |g| g.t_s);
    let times = frame_times(scene, t_end);
    let background_seed: u64 = stream(seed, Stream::Sensor).random();
    let mut noise = stream(seed | NO_BALL_KEY, Stream::Sensor);
    let mut tracker_rng = stream(seed | NO_BALL_KEY, Stream::Tracker);
    let mut requests = Vec::new();
    let mut hints = Vec::new();
    for &t in &times {
        let noise_seed: u64 = noise.random();
        let tracker_seed: u64 = tracker_rng.random();
        let p = point(flight.state_at(t).position_m);
        let (Ok(uv), Ok(r)) = (
            cam.project(&p),
            cam.apparent_radius_px(&p, scene.object.radius_m),
        ) else {
            continue;
        };
        let x0 = (uv[0] - f64::from(half) - 2.0).clamp(0.0, f64::from(w - 1)) as u32;
        let y0 = (uv[1] - f64::from(half) - 2.0).clamp(0.0, f64::from(h - 1)) as u32;
        let roi = Roi {
            x0,
            y0,
            width: (2 * half + 5).min(w - x0),
            height: (2 * half + 5).min(h - y0),
        };
        for (seed, t) in [
            (background_seed, scene.launcher.release_time_s),
            (noise_seed, t),
        ] {
            requests.push(FrameRequest {
                camera_name: "a".to_owned(),
                camera: cam,
                roi,
                t_mid_s: t,
                ball: catchbench_render::BallExposure::Absent,
                gripper_center_m: Some(gripper),
                sensor: bench.sensor,
                noise_seed: seed,
            });
        }
        hints.push((
            Hint {
                radius_px: r,
                center_px: Some(uv),
            },
            tracker_seed,
        ));
    }
    let frames = bench.renderer.render(&requests).unwrap();
    for (pair, (hint, tracker_seed)) in frames.chunks_exact(2).zip(&hints) {
        let [bg, frame] = pair else { unreachable!() };
        tally.no_ball += 1;
        if let Some(d) = bench
            .tracker
            .detect(frame, bg, hint, *tracker_seed)
            .unwrap()
        {
            tally.false_det += 1;
            println!(
                "false detection: throw {seed}, t {} s: {d:?}",
                frame.t_mid_s
            );
        }
    }
}
