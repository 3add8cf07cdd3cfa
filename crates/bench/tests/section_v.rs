//! Section V's sources in the closed loop, each against ground truth or a closed form:
//! the observer measures the true gripper error when its picture is taken at the crossing
//! and nothing is clicked off; the gantry's registration moves the gripper by exactly its
//! offset and leaves the estimators' predictions alone; a ball set of the nominal ball
//! is the nominal throw, and another ball flies its own drag with the throw's own
//! scatter; a barrier set further apart reads a speed lower by the spacing's ratio.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_bench::{ThrowOptions, ThrowOutcome, render_geometry, run_throw_estimators};
use catchbench_recorded::params::estimator_of;
use catchbench_render::{BackendChoice, GpuContext, Renderer};
use catchbench_scene::{EstimatorKind, Scene};

mod common;
use common::paper_scene;

/// The loop's settings for these comparisons: camera A as calibrated is the truth, the
/// gripper out of its view (so that where the gantry stands hides no frame), no camera B.
const QUIET: [(&str, &str); 3] = [
    ("cameras.a.calibration", "\"ground_truth\""),
    ("cameras.a.sees_gripper", "false"),
    ("cameras.b.observe_passage", "false"),
];

fn scene(sets: &[(&str, &str)]) -> Scene {
    let all: Vec<(&str, &str)> = QUIET.iter().chain(sets).copied().collect();
    paper_scene(&all)
}

fn throw(ctx: &GpuContext, scene: &Scene, seed: u64) -> ThrowOutcome {
    let mut renderer = Renderer::new(ctx, &render_geometry(scene)).unwrap();
    let ests: Vec<_> = [EstimatorKind::Paper, EstimatorKind::Ekf]
        .into_iter()
        .map(|k| estimator_of(scene, k))
        .collect();
    run_throw_estimators(scene, seed, &mut renderer, ThrowOptions::STUDY, &ests).unwrap()
}

fn ctx() -> GpuContext {
    GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap()
}

const OBSERVER: &str = "{ position_m = [4.5, 0.0, 1.0], frame_interval_s = 0.010, \
    focal_length_m = 0.008, pixel_pitch_m = 6.0e-6, width_px = 752, height_px = 480, \
    click_sd_px = 1.0 }";

#[test]
fn the_observer_measures_the_true_gripper_error_at_the_crossing() {
    let ctx = ctx();
    let exact = OBSERVER
        .replace("0.010", "1.0e-7")
        .replace("click_sd_px = 1.0", "click_sd_px = 0.0");
    for seed in [1, 2] {
        let at_crossing = throw(&ctx, &scene(&[("observer", &exact)]), seed);
        let real = throw(&ctx, &scene(&[("observer", OBSERVER)]), seed);
        for (r, real) in at_crossing.records.iter().zip(&real.records) {
            let (g, o) = (r.gripper_err_m.unwrap(), r.obs_err_m.unwrap());
            // A picture within 0.05 us of the crossing: the ball is 0.5 um off the plane.
            assert!(
                (g[0] - o[0]).abs() < 1e-5 && (g[1] - o[1]).abs() < 1e-5,
                "{g:?} {o:?}"
            );
            // At 10 ms a picture, the picture is up to 5 ms from the crossing: the ball's
            // height has changed by up to |vz| * 5 ms (vz is about -1.8 m/s at the gate),
            // and two clicks of 1 px (1.1 mm at 1.5 m) move it further.
            let d = real.obs_err_m.unwrap();
            assert!((d[1] - g[1]).abs() < 0.0125, "{d:?} against {g:?}");
            assert_ne!(
                d, o,
                "the picture's timing and the clicks change the measurement"
            );
            // The observer measures; it decides nothing.
            assert_eq!(r.caught, real.caught);
        }
    }
}

#[test]
fn a_ball_stopped_by_the_disc_is_pictured_where_it_crossed() {
    let ctx = ctx();
    let unclicked = OBSERVER.replace("click_sd_px = 1.0", "click_sd_px = 0.0");
    let stops = unclicked.replace(" }", ", ball_stops_at_disc = true }");
    let mut hits = 0;
    for seed in [1, 2, 3] {
        let flies = throw(&ctx, &scene(&[("observer", &unclicked)]), seed);
        let stopped = throw(&ctx, &scene(&[("observer", &stops)]), seed);
        for (f, s) in flies.records.iter().zip(&stopped.records) {
            let (g, o) = (s.gripper_err_m.unwrap(), s.obs_err_m.unwrap());
            // A caught ball hit the disc, and the gantry that caught it rests where it
            // was at the crossing: the picture after the crossing measures the true
            // gripper error (the clicks are off).
            if s.caught {
                hits += 1;
                assert!(
                    (g[0] - o[0]).abs() < 1e-9 && (g[1] - o[1]).abs() < 1e-9,
                    "{g:?} {o:?}"
                );
                assert_ne!(f.obs_err_m, s.obs_err_m, "a ball in flight is elsewhere");
            }
            assert_eq!(f.err_y_m, s.err_y_m, "the observer decides nothing");
            assert_eq!(f.caught, s.caught);
        }
    }
    assert!(hits > 0, "some throws were caught");
}

#[test]
fn the_registration_moves_the_gripper_by_its_offset() {
    let ctx = ctx();
    let plain = throw(&ctx, &scene(&[]), 3);
    let off = throw(
        &ctx,
        &scene(&[
            ("gantry.registration_offset_y_m", "0.004"),
            ("gantry.registration_offset_z_m", "-0.003"),
        ]),
        3,
    );
    for (a, b) in plain.records.iter().zip(&off.records) {
        assert_eq!(a.err_y_m, b.err_y_m, "the estimators see no registration");
        assert_eq!(a.err_z_m, b.err_z_m);
        let (ga, gb) = (a.gripper_err_m.unwrap(), b.gripper_err_m.unwrap());
        assert!((gb[0] - ga[0] - 0.004).abs() < 1e-12, "{ga:?} {gb:?}");
        assert!((gb[1] - ga[1] + 0.003).abs() < 1e-12, "{ga:?} {gb:?}");
    }
}

#[test]
fn a_ball_flies_its_own_drag_and_the_nominal_ball_is_the_nominal_throw() {
    let ctx = ctx();
    let nominal = scene(&[]);
    let o = nominal.object;
    let one = |cd: f64| {
        format!(
            "{{ order = \"in_turn\", mass_kg = [{}], radius_m = [{}], drag_coefficient = [{cd}] }}",
            o.mass_kg, o.radius_m
        )
    };
    let plain = throw(&ctx, &nominal, 4);
    let same = throw(
        &ctx,
        &scene(&[("balls", &one(nominal.air.drag_coefficient))]),
        4,
    );
    assert_eq!(plain.records, same.records);
    assert_eq!(plain.observations, same.observations);
    let worn = throw(&ctx, &scene(&[("balls", &one(0.62))]), 4);
    let scatter = plain.records[0].drag_coefficient_true - nominal.air.drag_coefficient;
    let flown = worn.records[0].drag_coefficient_true - 0.62;
    assert!(
        (scatter - flown).abs() < 1e-12,
        "the same per-throw scatter on its own mean"
    );
    assert!(
        worn.records[0].t_pass_s > plain.records[0].t_pass_s,
        "more drag, later"
    );
}

#[test]
fn barriers_further_apart_read_a_lower_speed() {
    let ctx = ctx();
    let plain = throw(&ctx, &scene(&[]), 5);
    let apart = throw(&ctx, &scene(&[("barriers.spacing_error_m", "0.002")]), 5);
    let (v, w) = (
        plain.records[0].v0_measured_m_s.unwrap(),
        apart.records[0].v0_measured_m_s.unwrap(),
    );
    // The predictors divide the assumed 0.1 m by a time over 0.102 m: 2 % less, to the
    // 1 us timer and the slowing over the extra 2 mm.
    let ratio = w / v;
    assert!((ratio - 0.1 / 0.102).abs() < 2e-3, "{ratio}");
    assert_eq!(plain.records[0].v0_true_m_s, apart.records[0].v0_true_m_s);
}
