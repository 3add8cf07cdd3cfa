//! Camera B against the ground truth (the paper's Section II-A procedure).
//!
//! - B's trigger frame is the first whose exposure mid-time is at or after the ball's
//!   true crossing: it lies in [t_cross, t_cross + 1/215 s), widened by
//!   `TRIGGER_SLACK_S` for B's detection error (3 px of centre error at 0.63 mm/px and
//!   9.4 m/s is 0.2 ms); camera A shoots exactly `trigger_latency_s` after it.
//! - B's crossing time, interpolated between the frames either side of the plane, is
//!   within `CROSSING_TOL_S` of the truth: the path is straight to 5 um over 4.65 ms
//!   (drag decelerates it by ~1.7 m/s^2), so only the centre rows' error counts (1 px
//!   = 0.07 ms).
//! - The measured passage (A's calibrated ray through the ball in the triggered shot,
//!   met with the gate plane) is where that ray geometry says it must be: the ball is
//!   delta = v_x (t_shot - t_cross) past the plane (up to 9.4 m/s * (4.65 + 4) ms =
//!   81 mm), so the ray from A at distance D = 3 m beyond the gate meets the plane off
//!   the ball's own (y, z) by (p - p_A) delta / (D - delta), and the ball itself has
//!   moved by v_yz (t_shot - t_cross) since the crossing. Computed from the true ball at
//!   t_shot, that expected point must match the measurement within `SHOT_TOL_M` (A's
//!   detection, ~0.3 px = 0.7 mm at 3 m, and the calibration); and the measurement's
//!   error against the true passage must stay inside the geometric bound.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use catchbench_bench::{ThrowOptions, physics_throw, range_experiment, render_geometry, run_throw};
use catchbench_render::{BackendChoice, GpuContext, Renderer};
use catchbench_scene::{Scene, load_scene};
use catchbench_study::throw_seed;

/// B's detection error as time, s (see the module's text).
const TRIGGER_SLACK_S: f64 = 2e-4;
/// B's interpolated crossing time against the truth, s.
const CROSSING_TOL_S: f64 = 1.5e-4;
/// The measured passage against the ray geometry of the true ball at the shot, m.
const SHOT_TOL_M: f64 = 2e-3;

fn scene(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    load_scene(&p, &[]).unwrap()
}

fn renderer(scene: &Scene) -> Renderer {
    let ctx = GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap();
    Renderer::new(&ctx, &render_geometry(scene)).unwrap()
}

#[test]
fn trigger_crossing_and_measured_passage_against_the_truth() {
    let scene = scene("paper-device-a.toml");
    let b = scene.cameras.b.clone().unwrap();
    let period = 1.0 / b.fps;
    let a_pos = scene.cameras.a.pose.position_m;
    let mut r = renderer(&scene);
    let seed = 7;
    let throws = 8;
    let (passages, summary) = range_experiment(&scene, throws, seed, Some(&mut r)).unwrap();
    let m = summary.measurement.unwrap();
    assert_eq!(m.triggered, throws, "{m:?}");
    assert_eq!(m.measured, throws, "{m:?}");
    let mut worst = [0.0f64; 3];
    for p in &passages {
        let o = p.observed.unwrap();
        let t_trig = o.t_trigger_s.unwrap();
        let delay = t_trig - p.t_pass_s;
        assert!(
            (-TRIGGER_SLACK_S..period + TRIGGER_SLACK_S).contains(&delay),
            "throw {}: trigger {delay} s after the crossing",
            p.throw
        );
        let t_shot = o.t_shot_a_s.unwrap();
        assert!((t_shot - t_trig - b.trigger_latency_s).abs() < 1e-12);
        let dt_cross = o.t_pass_meas_s.unwrap() - p.t_pass_s;
        assert!(
            dt_cross.abs() <= CROSSING_TOL_S,
            "throw {}: B's crossing {dt_cross} s off",
            p.throw
        );
        // The ray geometry of the true ball at the shot.
        let flight = physics_throw(&scene, throw_seed(seed, p.throw))
            .unwrap()
            .flight;
        let ball = flight.state_at(t_shot);
        let [x, y, z] = ball.position_m;
        let s = (a_pos[0] - scene.gate.x_m) / (a_pos[0] - x);
        let expect_y = a_pos[1] + s * (y - a_pos[1]);
        let expect_z = a_pos[2] + s * (z - a_pos[2]);
        let (my, mz) = (o.y_meas_m.unwrap(), o.z_meas_m.unwrap());
        assert!(
            (my - expect_y).abs() <= SHOT_TOL_M && (mz - expect_z).abs() <= SHOT_TOL_M,
            "throw {}: measured ({my}, {mz}), the ray geometry says ({expect_y}, {expect_z})",
            p.throw
        );
        // The geometric bound on the error against the true passage.
        let dt = t_shot - p.t_pass_s;
        let delta = x - scene.gate.x_m;
        let depth = a_pos[0] - x;
        let [_, vy, vz] = ball.velocity_m_s;
        let bound_y = vy.abs() * dt + (y - a_pos[1]).abs() * delta / depth + SHOT_TOL_M;
        let bound_z = vz.abs() * dt + (z - a_pos[2]).abs() * delta / depth + SHOT_TOL_M;
        assert!(
            delta > 0.0 && delta < 0.09,
            "throw {}: {delta} m past",
            p.throw
        );
        assert!(
            (my - p.y_m).abs() <= bound_y && (mz - p.z_m).abs() <= bound_z,
            "throw {}: error ({}, {}) beyond ({bound_y}, {bound_z})",
            p.throw,
            my - p.y_m,
            mz - p.z_m
        );
        worst[0] = worst[0].max((my - expect_y).abs().max((mz - expect_z).abs()));
        worst[1] = worst[1].max(dt_cross.abs());
        worst[2] = worst[2].max(delta);
    }
    eprintln!(
        "worst: shot vs ray geometry {:.2} mm, B's crossing {:.3} ms, ball past the plane {:.1} mm; \
         error y {:+.2} +- {:.2} mm, z {:+.2} +- {:.2} mm",
        1e3 * worst[0],
        1e3 * worst[1],
        1e3 * worst[2],
        1e3 * m.err_y_m.mean,
        1e3 * m.err_y_m.sd,
        1e3 * m.err_z_m.mean,
        1e3 * m.err_z_m.sd
    );
}

/// The closed loop runs camera B too: its record carries the same trigger as the range
/// experiment's (the same B frames on the same seeds), a measured passage within a
/// millimetre of it (the loop's tracker searches its window around the predictor's
/// hint, the range's the whole frame), and the prediction's error against it.
#[test]
fn the_loop_records_the_trigger_and_the_measured_passage() {
    let scene = scene("paper-device-a.toml");
    let mut r = renderer(&scene);
    let seed = 5;
    let (passages, _) = range_experiment(&scene, 1, seed, Some(&mut r)).unwrap();
    let o = passages[0].observed.unwrap();
    let opts = ThrowOptions::STUDY;
    let out = run_throw(&scene, throw_seed(seed, 0), &mut r, opts).unwrap();
    let rec = out.record().unwrap();
    // B renders only until its trigger: the frame before it and the trigger frame at
    // least (the whole window is rendered in range's experiment, the same trigger).
    assert!(rec.frames_b_rendered >= 2, "{rec:?}");
    assert!(rec.frames_b_detected >= 1, "{rec:?}");
    assert_eq!(rec.t_trigger_s, o.t_trigger_s);
    assert_eq!(rec.t_pass_meas_s, o.t_pass_meas_s);
    let (y, z) = (rec.pass_meas_y_m.unwrap(), rec.pass_meas_z_m.unwrap());
    assert!(
        (y - o.y_meas_m.unwrap()).abs() < 1e-3 && (z - o.z_meas_m.unwrap()).abs() < 1e-3,
        "loop ({y}, {z}) vs range {o:?}"
    );
    let pred = rec.pass_pred_m.unwrap();
    assert!((rec.err_meas_y_m.unwrap() - (pred[1] - y)).abs() < 1e-12);
    assert!((rec.err_meas_z_m.unwrap() - (pred[2] - z)).abs() < 1e-12);
    // B's rows are in the observations, after camera A's, then the shot's.
    let b_rows = out.observations.iter().filter(|o| o.camera == "b").count();
    assert_eq!(b_rows, rec.frames_b_rendered);
    let last_b = out
        .observations
        .iter()
        .filter(|o| o.camera == "b")
        .map(|o| o.t_s)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(
        Some(last_b),
        rec.t_trigger_s,
        "the trigger is the last B frame"
    );
    assert_eq!(
        out.observations
            .iter()
            .filter(|o| o.camera == "a_shot")
            .count(),
        1
    );
}

/// A scene without `[cameras.b]` (written before camera B existed) still loads and
/// runs: no B frames, no trigger, no measured passage.
#[test]
fn a_scene_without_camera_b_runs_without_it() {
    let mut scene = scene("paper-device-a.toml");
    scene.cameras.b = None;
    let mut r = renderer(&scene);
    let opts = ThrowOptions::STUDY;
    let out = run_throw(&scene, 3, &mut r, opts).unwrap();
    let rec = out.record().unwrap();
    assert_eq!(rec.frames_b_rendered, 0);
    assert_eq!(rec.t_trigger_s, None);
    assert_eq!(rec.pass_meas_y_m, None);
    assert!(out.observations.iter().all(|o| o.camera == "a"));
}

/// A window that misses the passage is widened until it holds the trigger with a
/// frame before it: with a window of one frame (2 ms) the trigger and the measured
/// passage are those of the scene's 12 ms window, byte for byte (the same B frames on
/// the same seeds, keyed by their index on B's clock).
#[test]
fn a_narrow_window_is_widened_to_the_same_trigger() {
    let scene = scene("paper-device-a.toml");
    let mut narrow = scene.clone();
    if let Some(b) = narrow.cameras.b.as_mut() {
        b.window_s = 0.002;
    }
    let mut r = renderer(&scene);
    let (wide, _) = range_experiment(&scene, 3, 11, Some(&mut r)).unwrap();
    let (thin, _) = range_experiment(&narrow, 3, 11, Some(&mut r)).unwrap();
    for (w, t) in wide.iter().zip(&thin) {
        let p = physics_throw(&scene, throw_seed(11, w.throw)).unwrap();
        let v0 = p.barriers.speed_m_s(scene.barriers.spacing_m);
        let expected = catchbench_bench::expected_passage_s(&scene, v0).unwrap();
        eprintln!(
            "throw {}: passage {:.4} s, expected {:.4} s ({:+.2} ms)",
            w.throw,
            w.t_pass_s,
            expected,
            1e3 * (expected - w.t_pass_s)
        );
        assert!(w.observed.unwrap().t_trigger_s.is_some());
        assert_eq!(w.observed, t.observed, "throw {}", w.throw);
    }
}
