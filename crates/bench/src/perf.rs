//! `catchbench bench`: throughput of each stage, measured in this process, each next
//! to a baseline measured the same way in the same run (so the ratios, not the absolute
//! figures of a shared machine, are what to compare).

use std::time::Instant;

use catchbench_camera::{Camera, Roi};
use catchbench_render::{
    BallExposure, FrameRequest, GpuContext, Renderer, SceneGeometry, SensorModel,
};
use catchbench_scene::{EstimatorKind, Scene};
use catchbench_vision::{Hint, Tracker};
use serde::Serialize;

use crate::BenchError;
use crate::setup::{render_geometry, sensor_model};
use crate::study::STUDY_BATCH;
use crate::throw::{
    StageTimes, ThrowOptions, physics_throw, run_throw, run_throw_batch, run_throw_estimators,
};
use catchbench_recorded::params::{estimator_of, tracker_params};

/// One measured figure.
#[derive(Clone, Debug, Serialize)]
pub struct Figure {
    /// What was measured.
    pub name: String,
    /// Operations per second.
    pub per_s: f64,
    /// Milliseconds per operation.
    pub ms_each: f64,
    /// Operations timed.
    pub count: usize,
    /// The baseline it is compared with, and the ratio (this / baseline).
    pub vs: Option<(String, f64)>,
}

/// All figures of one `catchbench bench` run.
#[derive(Clone, Debug, Serialize)]
pub struct PerfReport {
    /// The adapter used.
    pub adapter: String,
    /// The figures.
    pub figures: Vec<Figure>,
    /// The closed loop as a study runs it, one worker thread in lockstep batches: the
    /// mean wall-clock time per throw in each stage, s (a batch's renders shared among
    /// its throws by their pixels).
    pub stages_per_throw: StageTimes,
    /// The process's peak resident memory, MiB (Linux's VmHWM), after every figure.
    pub peak_rss_mib: Option<f64>,
}

/// The study's estimators, evaluated on the same detections of every throw.
const STUDY_ESTIMATORS: [EstimatorKind; 3] =
    [EstimatorKind::Paper, EstimatorKind::Lsq, EstimatorKind::Ekf];

/// Closed-loop throws exactly as `catchbench study` runs them (the tracker's windows,
/// frames until the deadline, every estimator on the same detections), on `threads`
/// workers with a renderer each on the shared context, `per_thread` throws each, in
/// lockstep batches of `batch`, after one warm-up throw. Returns the seconds the timed
/// throws took and their stage times.
fn study_throws(
    scene: &Scene,
    ctx: &GpuContext,
    threads: usize,
    batch: usize,
    per_thread: usize,
) -> Result<(f64, StageTimes), BenchError> {
    let opts = ThrowOptions::STUDY;
    let geometry = render_geometry(scene);
    let mut renderers = (0..threads)
        .map(|_| Renderer::new(ctx, &geometry))
        .collect::<Result<Vec<_>, _>>()?;
    let ests: Vec<_> = STUDY_ESTIMATORS
        .iter()
        .map(|&kind| estimator_of(scene, kind))
        .collect();
    let ests = &ests;
    for (k, r) in renderers.iter_mut().enumerate() {
        run_throw_estimators(scene, 1000 + k as u64, r, opts, ests)?;
    }
    let t0 = Instant::now();
    let results: Vec<Result<StageTimes, BenchError>> = std::thread::scope(|s| {
        let handles: Vec<_> = renderers
            .iter_mut()
            .enumerate()
            .map(|(k, r)| {
                s.spawn(move || {
                    let mut sum = StageTimes::default();
                    let seeds: Vec<u64> = (0..per_thread)
                        .map(|i| 2000 + (k * per_thread + i) as u64)
                        .collect();
                    for seeds in seeds.chunks(batch.max(1)) {
                        for o in run_throw_batch(scene, seeds, r, opts, ests)? {
                            sum.add(&o.times);
                        }
                    }
                    Ok(sum)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    });
    let secs = t0.elapsed().as_secs_f64();
    let mut sum = StageTimes::default();
    for r in results {
        sum.add(&r?);
    }
    Ok((secs, sum))
}

/// The process's peak resident set, MiB, where the system says (Linux).
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn time<F: FnMut() -> Result<(), BenchError>>(count: usize, mut f: F) -> Result<f64, BenchError> {
    f()?; // warm-up: pipelines, buffers, caches
    let t0 = Instant::now();
    for _ in 0..count {
        f()?;
    }
    Ok(t0.elapsed().as_secs_f64())
}

fn figure(name: &str, count: usize, secs: f64) -> Figure {
    Figure {
        name: name.to_owned(),
        per_s: count as f64 / secs.max(1e-12),
        ms_each: 1e3 * secs / count.max(1) as f64,
        count,
        vs: None,
    }
}

fn versus(mut f: Figure, base: &Figure) -> Figure {
    f.vs = Some((base.name.clone(), f.per_s / base.per_s.max(1e-12)));
    f
}

/// Wall time for `threads` threads, each with its own renderer of `geometry` on `ctx`
/// (made and warmed up first, one after the other), to render `reqs` `reps` times each.
fn render_threads(
    ctx: &GpuContext,
    geometry: &SceneGeometry,
    reqs: &[FrameRequest],
    reps: usize,
    threads: usize,
) -> Result<f64, BenchError> {
    let mut renderers = Vec::with_capacity(threads);
    for _ in 0..threads {
        let mut r = Renderer::new(ctx, geometry)?;
        r.render(reqs)?;
        renderers.push(r);
    }
    let t0 = Instant::now();
    std::thread::scope(|s| {
        let workers: Vec<_> = renderers
            .into_iter()
            .map(|mut r| {
                s.spawn(move || -> Result<(), BenchError> {
                    for _ in 0..reps {
                        r.render(reqs)?;
                    }
                    Ok(())
                })
            })
            .collect();
        for w in workers {
            w.join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        }
        Ok::<(), BenchError>(())
    })?;
    Ok(t0.elapsed().as_secs_f64())
}

/// Measures physics-only throws, camera A frames (full and 128x128 ROI, on one and on
/// two threads sharing the context) against a one-disc render, the tracker per frame,
/// and closed-loop throws. `scale` multiplies the repetition counts (1 = a quick run of
/// a few seconds).
pub fn run_perf(scene: &Scene, ctx: &GpuContext, scale: usize) -> Result<PerfReport, BenchError> {
    let scale = scale.max(1);
    let mut figures = vec![physics_figure(scene, scale)?];
    let shot = PerfShot::new(scene)?;
    figures.extend(render_figures(scene, ctx, scale, &shot)?);
    figures.extend(tracker_figures(scene, ctx, scale, &shot)?);
    figures.extend(closed_loop_figures(scene, ctx, scale)?);
    let (study, stages) = study_figures(scene, ctx, scale)?;
    figures.extend(study);
    Ok(PerfReport {
        adapter: ctx.describe(),
        figures,
        stages_per_throw: stages.mean_over(STUDY_BATCH * scale),
        peak_rss_mib: peak_rss_mib(),
    })
}

/// Physics only: launch, rapier flight to the gate, barriers.
fn physics_figure(scene: &Scene, scale: usize) -> Result<Figure, BenchError> {
    let n = 200 * scale;
    let mut seed = 0_u64;
    let secs = time(n, || {
        seed += 1;
        physics_throw(scene, seed).map(|_| ())
    })?;
    Ok(figure(
        "physics-only throw (launch to gate, 1 thread)",
        n,
        secs,
    ))
}

/// The frame the render and tracker figures render: camera A at 90 % of the deadline of
/// throw 1, whole or in a 128x128 window around the ball, the gripper at home.
struct PerfShot {
    cam: Camera,
    sensor: SensorModel,
    t: f64,
    ball: BallExposure,
    full: Roi,
    roi: Roi,
    /// The ball's centre, px (a stand-in where it does not project).
    uv: [f64; 2],
    /// The ball's centre, m.
    position_m: [f64; 3],
    gripper_m: [f64; 3],
}

impl PerfShot {
    fn new(scene: &Scene) -> Result<Self, BenchError> {
        let cam = scene.cameras.a.camera();
        let sensor = sensor_model(&scene.cameras.a.sensor);
        let flight = physics_throw(scene, 1)?.flight;
        let t = scene.gantry.deadline_s * 0.9;
        let s = flight.state_at(t);
        let ball = crate::setup::ball_exposure(&flight, t, &scene.cameras.a.sensor);
        let full = Roi::full(cam.intrinsics.width_px, cam.intrinsics.height_px);
        let uv = cam
            .project(&catchbench_camera::Point3::from(s.position_m))
            .unwrap_or([375.5, 239.5]);
        let roi = Roi {
            x0: (uv[0] - 64.0).clamp(0.0, f64::from(full.width - 128)) as u32,
            y0: (uv[1] - 64.0).clamp(0.0, f64::from(full.height - 128)) as u32,
            width: 128,
            height: 128,
        };
        Ok(Self {
            cam,
            sensor,
            t,
            ball,
            full,
            roi,
            uv,
            position_m: s.position_m,
            gripper_m: [
                scene.gate.x_m,
                scene.gantry.center_m[0],
                scene.gantry.center_m[1],
            ],
        })
    }

    /// The request of the frame within `roi`, noise seed `k`.
    fn request(&self, roi: Roi, k: u64) -> FrameRequest {
        FrameRequest {
            camera_name: "a".to_owned(),
            camera: self.cam,
            roi,
            t_mid_s: self.t,
            ball: self.ball.clone(),
            gripper_center_m: Some(self.gripper_m),
            sensor: self.sensor,
            noise_seed: k,
        }
    }
}

/// Rendering: the paper scene vs a trivial one-disc scene, same camera and sensor, full
/// frames and windows. One thread: one renderer; two threads: one renderer each on the
/// shared context.
fn render_figures(
    scene: &Scene,
    ctx: &GpuContext,
    scale: usize,
    shot: &PerfShot,
) -> Result<Vec<Figure>, BenchError> {
    let mut figures = Vec::new();
    let trivial = SceneGeometry {
        floor_z_m: None,
        back_wall_x_m: None,
        boxes: Vec::new(),
        ..SceneGeometry::default()
    };
    let batch: usize = 8;
    let scenes = [
        ("one-disc scene", trivial),
        ("paper scene", render_geometry(scene)),
    ];
    let cases = [
        ("full 752x480 frame", shot.full, 10 * scale),
        ("128x128 ROI", shot.roi, 100 * scale),
    ];
    for threads in [1_usize, 2] {
        let mut floor: Vec<Figure> = Vec::new();
        for (s_index, (label, geometry)) in scenes.iter().enumerate() {
            for (c, &(what, roi, reps)) in cases.iter().enumerate() {
                let reqs: Vec<FrameRequest> =
                    (0..batch as u64).map(|k| shot.request(roi, k)).collect();
                let secs = render_threads(ctx, geometry, &reqs, reps, threads)?;
                let thread_s = if threads == 1 { "thread" } else { "threads" };
                let f = figure(
                    &format!("render {what}, {label} (batches of {batch}, {threads} {thread_s})"),
                    threads * reps * batch,
                    secs,
                );
                if s_index == 0 {
                    floor.push(f.clone());
                    figures.push(f);
                } else {
                    figures.push(versus(f, &floor[c]));
                }
            }
        }
    }
    Ok(figures)
}

/// The tracker on a rendered full frame: with the predictor's hint (its window) and
/// without (whole frame).
fn tracker_figures(
    scene: &Scene,
    ctx: &GpuContext,
    scale: usize,
    shot: &PerfShot,
) -> Result<Vec<Figure>, BenchError> {
    let mut figures = Vec::new();
    let mut r = Renderer::new(ctx, &render_geometry(scene))?;
    let mut bg_req = shot.request(shot.full, 99);
    bg_req.ball = BallExposure::Absent;
    let frames = r.render(&[bg_req, shot.request(shot.full, 7)])?;
    if let [bg, frame] = frames.as_slice() {
        let radius = shot
            .cam
            .apparent_radius_px(
                &catchbench_camera::Point3::from(shot.position_m),
                scene.object.radius_m,
            )
            .unwrap_or(8.0);
        let reps = 200 * scale;
        for (what, center) in [
            ("whole frame, no position hint", None),
            ("with the predictor's hint", Some(shot.uv)),
        ] {
            let hint = Hint {
                radius_px: radius,
                center_px: center,
            };
            let mut params = tracker_params(scene);
            if center.is_none() {
                params.roi_half_size_px = None;
            }
            let mut tracker = Tracker::new(shot.full.width, shot.full.height, params);
            let secs = time(reps, || {
                tracker
                    .detect(frame, bg, &hint, 1)
                    .map(|_| ())
                    .map_err(BenchError::from)
            })?;
            figures.push(figure(
                &format!("tracker, 752x480 frame, {what}"),
                reps,
                secs,
            ));
        }
    }
    Ok(figures)
}

/// The closed loop: full frames vs rendering only the tracker's window.
fn closed_loop_figures(
    scene: &Scene,
    ctx: &GpuContext,
    scale: usize,
) -> Result<Vec<Figure>, BenchError> {
    let mut r = Renderer::new(ctx, &render_geometry(scene))?;
    let reps = 3 * scale;
    let mut results = Vec::new();
    for (what, render_roi) in [("full frames", false), ("tracker windows only", true)] {
        let opts = ThrowOptions {
            keep_frames: false,
            frames_until_pass: false,
            render_roi,
        };
        let mut seed = 100_u64;
        let secs = time(reps, || {
            seed += 1;
            run_throw(scene, seed, &mut r, opts).map(|_| ())
        })?;
        results.push(figure(
            &format!("closed-loop throw, {what} (1 thread)"),
            reps,
            secs,
        ));
    }
    let mut figures = Vec::new();
    if let [a, b] = results.as_slice() {
        figures.push(a.clone());
        figures.push(versus(b.clone(), a));
    }
    Ok(figures)
}

/// The closed loop as a study runs it: one throw at a time on one worker thread, then
/// in lockstep batches on one and on two. Also returns the stage times of the batches
/// on one thread.
fn study_figures(
    scene: &Scene,
    ctx: &GpuContext,
    scale: usize,
) -> Result<(Vec<Figure>, StageTimes), BenchError> {
    let per_thread = STUDY_BATCH * scale;
    let name = |threads: usize, batch: usize| {
        let thread_s = if threads == 1 { "thread" } else { "threads" };
        format!(
            "closed-loop throw as in a study (paper, lsq, ekf; {threads} {thread_s}, batches of {batch})"
        )
    };
    let (secs, _) = study_throws(scene, ctx, 1, 1, per_thread)?;
    let alone = figure(&name(1, 1), per_thread, secs);
    let (secs, stages) = study_throws(scene, ctx, 1, STUDY_BATCH, per_thread)?;
    let one = figure(&name(1, STUDY_BATCH), per_thread, secs);
    let (secs, _) = study_throws(scene, ctx, 2, STUDY_BATCH, per_thread)?;
    let two = figure(&name(2, STUDY_BATCH), 2 * per_thread, secs);
    let figures = vec![
        alone.clone(),
        versus(one.clone(), &alone),
        versus(two, &one),
    ];
    Ok((figures, stages))
}
