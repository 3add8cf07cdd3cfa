//! divan benches of the stages of a throw on the paper scene: physics only (launch to
//! gate), a camera A frame (full and 128x128 window) on the paper scene and on a one-disc
//! scene as the floor, the tracker with and without the predictor's hint, and the
//! closed loop, one throw at a time and in lockstep batches. Run: `cargo bench -p catchbench-bench`. (`catchbench bench` prints the
//! same figures as ratios from one process.)

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::OnceLock;

use catchbench_bench::{
    ThrowOptions, ball_exposure, physics_throw, render_geometry, run_throw, run_throw_batch,
    sensor_model,
};
use catchbench_camera::{Point3, Roi};
use catchbench_recorded::params::{estimator_of, tracker_params};
use catchbench_render::{
    BackendChoice, BallExposure, FrameRequest, GpuContext, Renderer, SceneGeometry,
};
use catchbench_scene::{EstimatorKind, Scene, load_scene};
use catchbench_vision::{Hint, Tracker};

fn main() {
    divan::main();
}

fn scene() -> &'static Scene {
    static S: OnceLock<Scene> = OnceLock::new();
    S.get_or_init(|| {
        load_scene(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-device-a.toml"),
            &[],
        )
        .unwrap()
    })
}

fn ctx() -> &'static GpuContext {
    static C: OnceLock<GpuContext> = OnceLock::new();
    C.get_or_init(|| GpuContext::new_blocking(BackendChoice::from_env().unwrap()).unwrap())
}

#[divan::bench]
fn physics_only_throw(b: divan::Bencher) {
    let mut seed = 0;
    b.bench_local(|| {
        seed += 1;
        physics_throw(scene(), seed).unwrap()
    });
}

fn frame_request(roi: Option<Roi>) -> FrameRequest {
    let s = scene();
    let cam = s.cameras.a.camera();
    let flight = physics_throw(s, 1).unwrap().flight;
    let st = flight.state_at(0.144);
    let uv = cam.project(&Point3::from(st.position_m)).unwrap();
    let full = Roi::full(cam.intrinsics.width_px, cam.intrinsics.height_px);
    let roi = roi.map(|r| Roi {
        x0: (uv[0] - 64.0).max(0.0) as u32,
        y0: (uv[1] - 64.0).max(0.0) as u32,
        ..r
    });
    FrameRequest {
        camera_name: "a".into(),
        camera: cam,
        roi: roi.unwrap_or(full),
        t_mid_s: 0.144,
        ball: ball_exposure(&flight, 0.144, &s.cameras.a.sensor),
        gripper_center_m: Some([s.gate.x_m, 0.0, 1.0]),
        sensor: sensor_model(&s.cameras.a.sensor),
        noise_seed: 3,
    }
}

const WINDOW: Roi = Roi {
    x0: 0,
    y0: 0,
    width: 128,
    height: 128,
};

#[divan::bench(args = [false, true])]
fn render_full_frame(b: divan::Bencher, one_disc: bool) {
    let geometry = if one_disc {
        SceneGeometry {
            floor_z_m: None,
            back_wall_x_m: None,
            ..SceneGeometry::default()
        }
    } else {
        render_geometry(scene())
    };
    let mut r = Renderer::new(ctx(), &geometry).unwrap();
    let req = [frame_request(None)];
    b.bench_local(|| r.render(&req).unwrap());
}

#[divan::bench(args = [false, true])]
fn render_128_window(b: divan::Bencher, one_disc: bool) {
    let geometry = if one_disc {
        SceneGeometry {
            floor_z_m: None,
            back_wall_x_m: None,
            ..SceneGeometry::default()
        }
    } else {
        render_geometry(scene())
    };
    let mut r = Renderer::new(ctx(), &geometry).unwrap();
    let req = [frame_request(Some(WINDOW))];
    b.bench_local(|| r.render(&req).unwrap());
}

#[divan::bench(args = [false, true])]
fn tracker_full_frame(b: divan::Bencher, with_hint: bool) {
    let s = scene();
    let mut r = Renderer::new(ctx(), &render_geometry(s)).unwrap();
    let mut bg = frame_request(None);
    bg.ball = BallExposure::Absent;
    let frames = r.render(&[bg, frame_request(None)]).unwrap();
    let cam = s.cameras.a.camera();
    let st = physics_throw(s, 1).unwrap().flight.state_at(0.144);
    let c = Point3::from(st.position_m);
    let hint = Hint {
        radius_px: cam.apparent_radius_px(&c, s.object.radius_m).unwrap(),
        center_px: with_hint.then(|| cam.project(&c).unwrap()),
    };
    let mut params = tracker_params(s);
    if !with_hint {
        params.roi_half_size_px = None;
    }
    let mut t = Tracker::new(cam.intrinsics.width_px, cam.intrinsics.height_px, params);
    b.bench_local(|| t.detect(&frames[1], &frames[0], &hint, 1).unwrap());
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn closed_loop_throw(b: divan::Bencher) {
    let mut r = Renderer::new(ctx(), &render_geometry(scene())).unwrap();
    let opts = ThrowOptions::STUDY;
    let mut seed = 0;
    b.bench_local(|| {
        seed += 1;
        run_throw(scene(), seed, &mut r, opts).unwrap()
    });
}

/// Throws as a study runs them (paper, lsq, ekf on the tracker's windows), one at a time
/// (`batch` 1) or in lockstep batches; each sample is 16 throws.
#[divan::bench(args = [1, 4, 16], sample_count = 3, sample_size = 1)]
fn closed_loop_throws_in_batches(b: divan::Bencher, batch: usize) {
    let scene = scene();
    let mut r = Renderer::new(ctx(), &render_geometry(scene)).unwrap();
    let opts = ThrowOptions::STUDY;
    let ests: Vec<_> = [EstimatorKind::Paper, EstimatorKind::Lsq, EstimatorKind::Ekf]
        .into_iter()
        .map(|k| estimator_of(scene, k))
        .collect();
    let mut first = 0_u64;
    b.bench_local(|| {
        let seeds: Vec<u64> = (first..first + 16).collect();
        first += 16;
        for chunk in seeds.chunks(batch) {
            run_throw_batch(scene, chunk, &mut r, opts, &ests).unwrap();
        }
    });
}
