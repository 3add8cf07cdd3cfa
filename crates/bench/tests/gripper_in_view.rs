//! Under the `replan` policy the gantry moves while the ball approaches, and camera A
//! sees its gripper where the gantry has it in each frame (not at home): the pixels a
//! late frame of the loop has where the same frame without the gripper differs are the
//! gripper's disc, centred on the projection of the gantry's position then
//! (`gantry.csv`'s trace, interpolated), away from its home. The frames counted as the
//! ball behind the gripper (`fault_events.frames_hidden`) are those in which the pixel
//! at the ball's true centre shows the gripper instead of the ball.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_bench::{
    ThrowOptions, ball_exposure, physics_throw, render_geometry, run_throw, run_throw_estimators,
    sensor_model,
};
use catchbench_camera::Point3;
use catchbench_recorded::params::estimator_of;
use catchbench_render::{BackendChoice, FrameRequest, GpuContext, Renderer};
use catchbench_scene::EstimatorKind;

mod common;
use common::{gripper_at, paper_scene};

#[test]
fn the_gripper_is_drawn_where_the_gantry_is() {
    let scene = paper_scene(&[
        ("gantry.policy", "\"replan\""),
        ("predictor.estimator", "\"ekf\""),
        ("cameras.a.calibration", "\"ground_truth\""),
        // Without noise the frames can be compared pixel by pixel.
        ("cameras.a.sensor.noise", "false"),
    ]);
    let ctx = GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap();
    let mut renderer = Renderer::new(&ctx, &render_geometry(&scene)).unwrap();
    let seed = 1;
    let opts = ThrowOptions {
        keep_frames: true,
        ..ThrowOptions::default()
    };
    let out = run_throw(&scene, seed, &mut renderer, opts).unwrap();
    let physics = physics_throw(&scene, seed).unwrap();
    let cam = scene.cameras.a.camera();
    let sensor = sensor_model(&scene.cameras.a.sensor);
    let home = [
        scene.gate.x_m,
        scene.gantry.center_m[0],
        scene.gantry.center_m[1],
    ];
    // The last frame of camera A before the passage: the gantry has long left home.
    let frame = out
        .frames
        .iter()
        .rfind(|f| f.camera == "a" && f.roi.len() == 752 * 480)
        .expect("camera A's frames");
    let t = frame.t_mid_s;
    let gripper = Point3::from(gripper_at(&scene, &out.gantry, t));
    let mut without_gripper = |t: f64| {
        renderer
            .render(&[FrameRequest {
                camera_name: "a".to_owned(),
                camera: cam,
                roi: frame.roi,
                t_mid_s: t,
                ball: ball_exposure(&physics.flight, t, &scene.cameras.a.sensor),
                gripper_center_m: None,
                sensor,
                noise_seed: 0,
            }])
            .unwrap()
            .pop()
            .unwrap()
    };
    let without = without_gripper(t);
    let changed: Vec<(f64, f64)> = (0..frame.pixels.len())
        .filter(|&i| frame.pixels[i] != without.pixels[i])
        .map(|i| ((i % 752) as f64, (i / 752) as f64))
        .collect();
    assert!(
        changed.len() > 100,
        "{} pixels show the gripper",
        changed.len()
    );
    let n = changed.len() as f64;
    let (mu, mv) = changed
        .iter()
        .fold((0.0, 0.0), |(p, q), (x, y)| (p + x / n, q + y / n));
    let [u, v] = cam.project(&gripper).unwrap();
    let [uh, vh] = cam.project(&Point3::from(home)).unwrap();
    // The trace is sampled every millisecond: at the gantry's few m/s, a millimetre or
    // two, about 2 px here; the ball the gripper hides shifts the centroid a little too.
    assert!(
        (mu - u).hypot(mv - v) < 3.0,
        "the gripper's pixels centre on ({mu:.1}, {mv:.1}), the gantry's position projects to ({u:.1}, {v:.1})"
    );
    assert!(
        (u - uh).hypot(v - vh) > 10.0,
        "the gantry has not left home by t = {t} s: ({u:.1}, {v:.1}) against ({uh:.1}, {vh:.1})"
    );
    // The ball behind the gripper: the pixel at its true centre differs from the frame
    // without the gripper exactly in the frames counted.
    let mut hidden_px = 0;
    for f in out
        .frames
        .iter()
        .filter(|f| f.camera == "a" && f.roi.len() == 752 * 480)
    {
        let c = Point3::from(physics.flight.state_at(f.t_mid_s).position_m);
        let [u, v] = cam.project(&c).unwrap();
        let i = v.round() as usize * 752 + u.round() as usize;
        let bare = without_gripper(f.t_mid_s);
        hidden_px += usize::from(f.pixels[i] != bare.pixels[i]);
    }
    let counted = out.record().unwrap().fault_events.frames_hidden;
    assert!(
        counted > 0,
        "the ball is never behind the gripper at seed {seed}"
    );
    assert_eq!(
        counted, hidden_px,
        "frames counted hidden against frames whose centre pixel shows the gripper"
    );
}

/// Under `replan` the estimators are tracked in lockstep, each with its own frames (its
/// own gripper) rendered in one submission with the others': an estimator's record is
/// the same whether it runs alone or beside another.
#[test]
fn an_estimator_s_replanned_throw_does_not_depend_on_the_others() {
    let scene = paper_scene(&[
        ("gantry.policy", "\"replan\""),
        ("cameras.a.calibration", "\"ground_truth\""),
    ]);
    let ctx = GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap();
    let mut renderer = Renderer::new(&ctx, &render_geometry(&scene)).unwrap();
    let opts = ThrowOptions::STUDY;
    let of = |kind| estimator_of(&scene, kind);
    for seed in [1, 2] {
        let alone =
            run_throw_estimators(&scene, seed, &mut renderer, opts, &[of(EstimatorKind::Ekf)])
                .unwrap();
        let beside = run_throw_estimators(
            &scene,
            seed,
            &mut renderer,
            opts,
            &[of(EstimatorKind::Paper), of(EstimatorKind::Ekf)],
        )
        .unwrap();
        assert_eq!(alone.records[0], beside.records[1], "seed {seed}");
        assert!(beside.records[0].gantry_target_m != beside.records[1].gantry_target_m);
    }
}
