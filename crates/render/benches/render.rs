//! divan benches of the renderer on lavapipe/llvmpipe (or whatever `CATCHBENCH_WGPU_BACKEND`
//! picks): camera A's full 752x480 frame and a 128x128 ROI around the ball, of the
//! paper-like scene and of a trivial one-disc scene (the floor: no floor, walls or boxes,
//! only the gripper disc and the ball), in batches of 1 and 8, on one thread and on two
//! threads that share one `GpuContext` (each with its own `Renderer`).
//!
//! Run: `cargo bench -p catchbench-render --bench render`. With `CATCHBENCH_RENDER_PROFILE=1`
//! it first prints the split of one batch's wall time (CPU preparation, upload and
//! submit, GPU wait, readback) from [`Renderer::last_timings`], then runs the benches.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_camera::{Camera, Distortion, Intrinsics, Point3, Pose, Roi};
use catchbench_render::{
    BallExposure, BallMotion, BallSample, FrameRequest, GpuContext, RenderTimings, Renderer,
    SceneGeometry, SensorModel,
};
use std::sync::OnceLock;

fn main() {
    if std::env::var_os("CATCHBENCH_RENDER_PROFILE").is_some() {
        profile();
    }
    divan::main();
}

fn ctx() -> &'static GpuContext {
    static C: OnceLock<GpuContext> = OnceLock::new();
    C.get_or_init(|| GpuContext::from_env_blocking().unwrap())
}

/// Camera A of the paper scene: frontal at x = 6 m, 8 mm lens, mild barrel distortion.
fn camera() -> Camera {
    let mut intrinsics = Intrinsics::ueye(8e-3);
    intrinsics.distortion = Distortion {
        k1: -0.05,
        ..Distortion::default()
    };
    Camera {
        intrinsics,
        pose: Pose {
            position_m: [6.0, 0.0, 1.4],
            yaw_rad: std::f64::consts::PI,
            pitch_rad: 0.06,
            roll_rad: 0.0,
        },
    }
}

/// The ball at (1.5, 0, 1.15) m flying at (6, 0, 1.5) m/s, spinning at 50 rev/s: 8
/// samples over the 0.5 ms exposure.
fn samples() -> Vec<BallSample> {
    let exposure_s = 0.5e-3;
    (0..8)
        .map(|k| {
            let dt = (f64::from(k) + 0.5) / 8.0 * exposure_s - exposure_s / 2.0;
            let angle = 2.0 * std::f64::consts::PI * 50.0 * dt + 0.7;
            BallSample {
                center_m: [1.5 + 6.0 * dt, 0.0, 1.15 + 1.5 * dt],
                rotation_xyzw: [0.0, (angle / 2.0).sin(), 0.0, (angle / 2.0).cos()],
                radius_m: catchbench_render::TENNIS_BALL_RADIUS_M,
            }
        })
        .collect()
}

fn sensor() -> SensorModel {
    SensorModel {
        exposure_s: 0.5e-3,
        read_noise_e: 20.0,
        gain_dn_per_e: 0.0255,
        black_level_dn: 4.0,
        radiance_scale: 1.57e7,
        vignetting: 0.3,
        ..SensorModel::default()
    }
}

/// A 128x128 ROI centred on the ball.
fn roi_128() -> Roi {
    let cam = camera();
    let uv = cam.project(&Point3::new(1.5, 0.0, 1.15)).unwrap();
    Roi {
        x0: (uv[0] - 64.0).clamp(0.0, 752.0 - 128.0) as u32,
        y0: (uv[1] - 64.0).clamp(0.0, 480.0 - 128.0) as u32,
        width: 128,
        height: 128,
    }
}

fn requests(roi: Roi, n: u64) -> Vec<FrameRequest> {
    (0..n)
        .map(|k| FrameRequest {
            camera_name: "a".to_owned(),
            camera: camera(),
            roi,
            t_mid_s: 0.25,
            ball: BallExposure::Sampled(samples()),
            gripper_center_m: Some([3.0, 0.0, 1.0]),
            sensor: sensor(),
            noise_seed: 1000 + k,
        })
        .collect()
}

fn geometry(one_disc: bool) -> SceneGeometry {
    if one_disc {
        SceneGeometry {
            floor_z_m: None,
            back_wall_x_m: None,
            boxes: Vec::new(),
            ..SceneGeometry::default()
        }
    } else {
        SceneGeometry::paper_like(3.0)
    }
}

const SCENES: [&str; 2] = ["one-disc", "paper"];

fn roi_for(what: &str) -> Roi {
    if what == "full" {
        Roi::full(752, 480)
    } else {
        roi_128()
    }
}

/// Camera B's place: beside the gate, 0.25 m from the path, a 3.5 mm lens with barrel
/// distortion, looking across the flight.
fn camera_b() -> Camera {
    let mut intrinsics = Intrinsics::ueye(3.5e-3);
    intrinsics.distortion = Distortion {
        k1: -0.12,
        ..Distortion::default()
    };
    Camera {
        intrinsics,
        pose: Pose {
            position_m: [3.0, -0.25, 1.2],
            yaw_rad: std::f64::consts::FRAC_PI_2,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        },
    }
}

/// The ball crossing camera B's strip at 9.4 m/s, spinning at 390 rad/s (the paper
/// scene's fastest spin), as the bench renders it: swept, or sampled at 8 poses.
fn strip_ball(blur: &str) -> BallExposure {
    let v = [9.4, 0.0, 0.5];
    let omega = [0.0, 390.0, 0.0];
    let pose = |dt: f64| {
        let angle = omega[1] * dt;
        BallSample {
            center_m: [3.0 + v[0] * dt, 0.0, 1.2 + v[2] * dt],
            rotation_xyzw: [0.0, (angle / 2.0).sin(), 0.0, (angle / 2.0).cos()],
            radius_m: catchbench_render::TENNIS_BALL_RADIUS_M,
        }
    };
    if blur == "absent" {
        BallExposure::Absent
    } else if blur == "swept" {
        BallExposure::Swept(BallMotion {
            pose: pose(0.0),
            velocity_m_s: v,
            angular_velocity_rad_s: omega,
        })
    } else {
        let exposure_s = sensor().exposure_s;
        BallExposure::Sampled(
            (0..8)
                .map(|k| pose(((f64::from(k) + 0.5) / 8.0 - 0.5) * exposure_s))
                .collect(),
        )
    }
}

/// Camera B's strip (752x128) with the ball in it, batches of 8, the ball's exposure
/// swept or sampled at 8 poses (or absent: the strip's cost without the ball pass): the
/// ball pass at its largest (the ball ~130 px across).
#[divan::bench(args = ["absent", "sampled", "swept"])]
fn camera_b_strip(b: divan::Bencher, blur: &str) {
    let mut r = Renderer::new(ctx(), &geometry(false)).unwrap();
    let reqs: Vec<FrameRequest> = (0..8)
        .map(|k| FrameRequest {
            camera_name: "b".to_owned(),
            camera: camera_b(),
            roi: Roi {
                x0: 0,
                y0: 176,
                width: 752,
                height: 128,
            },
            t_mid_s: 0.0,
            ball: strip_ball(blur),
            gripper_center_m: None,
            sensor: sensor(),
            noise_seed: 2000 + k,
        })
        .collect();
    r.render(&reqs).unwrap();
    b.bench_local(|| r.render(&reqs).unwrap());
}

/// Full frames, batches of 1 and 8, both scenes. Divan's time is per batch.
#[divan::bench(args = SCENES, consts = [1, 8])]
fn full_frame<const N: u64>(b: divan::Bencher, scene: &str) {
    let mut r = Renderer::new(ctx(), &geometry(scene == "one-disc")).unwrap();
    let reqs = requests(roi_for("full"), N);
    r.render(&reqs).unwrap();
    b.counter(divan::counter::ItemsCount::new(N as usize))
        .bench_local(|| r.render(&reqs).unwrap());
}

/// 128x128 ROIs around the ball, batches of 1 and 8, both scenes.
#[divan::bench(args = SCENES, consts = [1, 8])]
fn roi_128x128<const N: u64>(b: divan::Bencher, scene: &str) {
    let mut r = Renderer::new(ctx(), &geometry(scene == "one-disc")).unwrap();
    let reqs = requests(roi_for("roi"), N);
    r.render(&reqs).unwrap();
    b.counter(divan::counter::ItemsCount::new(N as usize))
        .bench_local(|| r.render(&reqs).unwrap());
}

/// Two threads sharing one context, each with its own renderer (made and warmed up
/// first, one after the other), each rendering `reps` batches of 8: frames per second
/// over both.
fn two_threads(scene: &str, roi: Roi, reps: usize) -> f64 {
    let geometry = geometry(scene == "one-disc");
    let reqs = requests(roi, 8);
    let renderers: Vec<Renderer> = (0..2)
        .map(|_| {
            let mut r = Renderer::new(ctx(), &geometry).unwrap();
            r.render(&reqs).unwrap();
            r
        })
        .collect();
    let t0 = std::time::Instant::now();
    std::thread::scope(|s| {
        for mut r in renderers {
            let reqs = &reqs;
            s.spawn(move || {
                for _ in 0..reps {
                    r.render(reqs).unwrap();
                }
            });
        }
    });
    (2 * reps * reqs.len()) as f64 / t0.elapsed().as_secs_f64()
}

/// Two threads (one renderer each, made and warmed up once, one shared context), each
/// rendering one batch of 8 per iteration: divan's time is that of 16 frames.
#[divan::bench(args = ["one-disc full", "paper full", "one-disc roi", "paper roi"])]
fn two_threads_x8(b: divan::Bencher, what: &str) {
    let (scene, kind) = what.split_once(' ').unwrap();
    let geometry = geometry(scene == "one-disc");
    let reqs = requests(roi_for(kind), 8);
    let mut renderers: Vec<Renderer> = (0..2)
        .map(|_| {
            let mut r = Renderer::new(ctx(), &geometry).unwrap();
            r.render(&reqs).unwrap();
            r
        })
        .collect();
    b.counter(divan::counter::ItemsCount::new(16_usize))
        .bench_local(|| {
            std::thread::scope(|s| {
                for r in renderers.iter_mut() {
                    let reqs = &reqs;
                    s.spawn(move || r.render(reqs).unwrap());
                }
            });
        });
}

fn mean_timings(r: &mut Renderer, reqs: &[FrameRequest], reps: usize) -> (RenderTimings, f64) {
    r.render(reqs).unwrap();
    let mut sum = RenderTimings::default();
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        r.render(reqs).unwrap();
        let t = r.last_timings();
        sum.prepare_s += t.prepare_s;
        sum.submit_s += t.submit_s;
        sum.wait_s += t.wait_s;
        sum.readback_s += t.readback_s;
    }
    let total = t0.elapsed().as_secs_f64();
    let k = reps as f64;
    (
        RenderTimings {
            prepare_s: sum.prepare_s / k,
            submit_s: sum.submit_s / k,
            wait_s: sum.wait_s / k,
            readback_s: sum.readback_s / k,
        },
        total / k,
    )
}

/// Prints the wall-time split of one batch per case, per frame, in milliseconds.
fn profile() {
    println!("adapter: {}", ctx().describe());
    println!(
        "{:<28} {:>5} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "case (ms per frame)",
        "batch",
        "prepare",
        "submit",
        "gpu wait",
        "readback",
        "total",
        "frames/s"
    );
    for scene in SCENES {
        let mut r = Renderer::new(ctx(), &geometry(scene == "one-disc")).unwrap();
        for what in ["full", "roi"] {
            for n in [1_u64, 8] {
                let reqs = requests(roi_for(what), n);
                let reps = if what == "full" { 4 } else { 20 };
                let (t, total) = mean_timings(&mut r, &reqs, reps);
                let per = |s: f64| 1e3 * s / n as f64;
                println!(
                    "{:<28} {:>5} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.1}",
                    format!("{scene} {what}"),
                    n,
                    per(t.prepare_s),
                    per(t.submit_s),
                    per(t.wait_s),
                    per(t.readback_s),
                    per(total),
                    n as f64 / total
                );
            }
        }
    }
    let t0 = std::time::Instant::now();
    let fresh = Renderer::new(ctx(), &geometry(false)).unwrap();
    let new_s = t0.elapsed().as_secs_f64();
    drop(fresh);
    println!(
        "Renderer::new (pipelines, scene and texture upload): {:.1} ms",
        1e3 * new_s
    );
    // A first full frame on a fresh renderer traces the static scene's cache too.
    let mut fresh = Renderer::new(ctx(), &geometry(false)).unwrap();
    let first = requests(roi_for("full"), 1);
    let t0 = std::time::Instant::now();
    fresh.render(&first).unwrap();
    let first_s = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    fresh.render(&first).unwrap();
    println!(
        "first full frame (with the background cache) {:.1} ms, then {:.1} ms",
        1e3 * first_s,
        1e3 * t0.elapsed().as_secs_f64()
    );
    // Attribution: the paper scene without noise, without the ball, without both.
    let mut r = Renderer::new(ctx(), &geometry(false)).unwrap();
    for what in ["full", "roi"] {
        for (variant, noise, ball) in [
            ("noise off", false, true),
            ("no ball", true, false),
            ("neither", false, false),
        ] {
            let mut reqs = requests(roi_for(what), 8);
            for q in &mut reqs {
                q.sensor.noise = noise;
                if !ball {
                    q.ball = BallExposure::Absent;
                }
            }
            let reps = if what == "full" { 4 } else { 20 };
            let (t, total) = mean_timings(&mut r, &reqs, reps);
            println!(
                "{:<28} {:>5} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.1}",
                format!("paper {what}, {variant}"),
                8,
                1e3 * t.prepare_s / 8.0,
                1e3 * t.submit_s / 8.0,
                1e3 * t.wait_s / 8.0,
                1e3 * t.readback_s / 8.0,
                1e3 * total / 8.0,
                8.0 / total
            );
        }
    }
    for scene in SCENES {
        for what in ["full", "roi"] {
            let reps = if what == "full" { 2 } else { 10 };
            println!(
                "{scene} {what}, two threads, batches of 8: {:.1} frames/s",
                two_threads(scene, roi_for(what), reps)
            );
        }
    }
}
