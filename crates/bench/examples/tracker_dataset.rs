//! The tracker's dataset: camera A's frames of throws of a scene at its default
//! noise, rendered exactly as the closed loop requests them, with the renderer's ground
//! truth, and our tracker's answers on every frame.
//!
//! ```text
//! cargo run --release -p catchbench-bench --example tracker_dataset -- \
//!     --scene scenes/paper-device-a.toml --throws 20 --out out/tracker-dataset
//! ```
//!
//! Options: `--first-seed S` (default 1; throw i has seed S + i), `--no-ball K` (no-ball
//! frames per throw, default: as many as the throw has ball frames), `--reps R` (timed
//! repetitions of each detection, the fastest counts; default 3).
//!
//! For throw seed `s` it writes (full 752×480 8-bit grey PNG):
//! - `sNNN-bg.png`: the loop's background frame (no ball, the throw's first sensor seed);
//! - `sNNN-fKK.png`: frame K of the throw, from the first exposure after release until the
//!   ball crosses the gate: the same times, ball poses over the exposure (motion blur),
//!   gripper at home and noise seeds as `run_throw` with full frames;
//! - `sNNN-nKK.png`: a no-ball frame at frame K's time (the same scene without the ball,
//!   noise seeds from a stream of their own).
//!
//! `truth.csv`:
//! `file,throw,t_s,in_view,u_px,v_px,radius_px,kind,background,hint_radius_px,occluded`.
//! `u_px, v_px, radius_px` are the renderer's ground truth, the same numbers as
//! `catchbench render`'s sidecar (`Camera::project` and `apparent_radius_px` of the true
//! camera at the exposure mid-time); empty for no-ball frames. `in_view`: the ball's disc
//! lies fully inside the frame (centre at least radius + 1 px inside the border) and is
//! not `occluded`; false for no-ball frames. `occluded`: the gripper disc, waiting at home
//! in the gate plane between the camera and the ball, covers part of the ball's disc
//! (the last few frames before the gate). `kind`: `ball` or `no_ball`. `hint_radius_px`: the radius both
//! trackers are given: the true radius at that time, as a stand-in for the predictor's
//! (in the loop it comes from the predictor's estimate of the distance); a no-ball
//! frame gets its paired ball frame's.
//!
//! `ours.csv` (`file,detected,u_px,v_px,confidence,ms`) holds our tracker at the scene's
//! parameters on the whole frame with the radius hint only; `ours-MODE.csv` the other
//! modes (see [`modes`]). `ms` is the fastest of `--reps` runs of `Tracker::detect` on
//! this thread. The summary (also `summary.txt`) gives, per mode, the centre error among
//! in-view frames, the detection rate among them, false detections among no-ball
//! frames and the mean ms per frame.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use catchbench_bench::{ball_exposure, frame_times, physics_throw, render_geometry, sensor_model};
use catchbench_camera::{Camera, Frame, Point3, Roi};
use catchbench_recorded::params::tracker_params;
use catchbench_render::{
    BackendChoice, FrameRequest, GpuContext, Renderer, SensorModel, write_png_grey,
};
use catchbench_scene::{Scene, load_scene};
use catchbench_study::{Stream, stream};
use catchbench_vision::{Hint, Refine, Tracker, TrackerParams, VoteMode};
use rand::RngExt;

/// Keys the no-ball frames' noise stream apart from every throw's sensor stream.
const NO_BALL_KEY: u64 = 1 << 63;

/// The ROI mode's centre hint is the true centre moved by this much, px, in a seeded
/// random direction: a stand-in for the predictor's error.
const ROI_HINT_OFFSET_PX: f64 = 3.0;

/// The ball counts as fully in view when its centre is this much more than its radius
/// inside the frame's border, and its disc this much clear of the gripper's, px.
const IN_VIEW_EXTRA_MARGIN_PX: f64 = 1.0;

/// Whether the gripper disc (waiting at home in the gate plane, between camera A and the
/// ball on the last ~0.5 m of the flight) covers part of the ball's disc `uv`, `r_px`.
fn gripper_covers(
    cam: &Camera,
    ball: &Point3<f64>,
    uv: [f64; 2],
    r_px: f64,
    gripper: &Point3<f64>,
    gripper_radius_m: f64,
) -> bool {
    let (Ok(g_uv), Ok(g_r)) = (
        cam.project(gripper),
        cam.apparent_radius_px(gripper, gripper_radius_m),
    ) else {
        return false;
    };
    cam.depth(ball) > cam.depth(gripper)
        && (uv[0] - g_uv[0]).hypot(uv[1] - g_uv[1]) < r_px + g_r + IN_VIEW_EXTRA_MARGIN_PX
}

struct Args {
    scene: PathBuf,
    throws: u64,
    first_seed: u64,
    out: PathBuf,
    no_ball: Option<usize>,
    reps: usize,
}

fn parse_args() -> Result<Args, String> {
    let mut scene = None;
    let mut throws = 10;
    let mut first_seed = 1;
    let mut out = None;
    let mut no_ball = None;
    let mut reps = 3;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .ok_or_else(|| format!("{flag} needs a value (see the example's doc comment)"))
        };
        let num = |v: String, flag: &str| -> Result<u64, String> {
            v.parse::<u64>()
                .map_err(|e| format!("{flag} {v}: not a non-negative integer ({e})"))
        };
        match flag.as_str() {
            "--scene" => scene = Some(PathBuf::from(value()?)),
            "--out" => out = Some(PathBuf::from(value()?)),
            "--throws" => throws = num(value()?, "--throws")?,
            "--first-seed" => first_seed = num(value()?, "--first-seed")?,
            "--no-ball" => no_ball = Some(num(value()?, "--no-ball")? as usize),
            "--reps" => reps = num(value()?, "--reps")?.max(1) as usize,
            other => {
                return Err(format!(
                    "unknown argument `{other}`; usage: --scene SCENE.toml --throws N --out DIR \
                     [--first-seed S] [--no-ball K] [--reps R]"
                ));
            }
        }
    }
    Ok(Args {
        scene: scene.ok_or("--scene SCENE.toml is required")?,
        throws,
        first_seed,
        out: out.ok_or("--out DIR is required")?,
        no_ball,
        reps,
    })
}

/// A tracker configuration run on every frame.
struct Mode {
    name: &'static str,
    params: TrackerParams,
    /// Give the tracker a centre hint (the ROI mode) or only the radius.
    centre_hint: bool,
}

/// The configurations: `ours` (the scene's parameters, whole frame, radius hint only),
/// the paper's pipeline as printed (whole-pixel maximum, no brightness compensation),
/// both also with two-sided votes, and `ours` with a centre hint (its search window).
fn modes(scene: &Scene) -> Vec<Mode> {
    let whole = |p: TrackerParams| TrackerParams {
        roi_half_size_px: None,
        ..p
    };
    let ours = tracker_params(scene);
    let paper = TrackerParams {
        sample_fraction: ours.sample_fraction,
        motion_threshold_dn: ours.motion_threshold_dn,
        min_confidence: ours.min_confidence,
        ..TrackerParams::paper()
    };
    let two = |p: TrackerParams| TrackerParams {
        vote: VoteMode::TwoSided,
        ..p
    };
    vec![
        Mode {
            name: "ours",
            params: whole(ours),
            centre_hint: false,
        },
        Mode {
            name: "paper",
            params: whole(TrackerParams {
                refine: Refine::None,
                vote: VoteMode::OneSided,
                ..paper
            }),
            centre_hint: false,
        },
        Mode {
            name: "paper-two-sided",
            params: whole(two(TrackerParams {
                refine: Refine::None,
                ..paper
            })),
            centre_hint: false,
        },
        Mode {
            name: "two-sided",
            params: whole(two(ours)),
            centre_hint: false,
        },
        Mode {
            name: "roi",
            params: TrackerParams {
                roi_half_size_px: ours.roi_half_size_px.or(Some(64)),
                ..ours
            },
            centre_hint: true,
        },
    ]
}

/// One frame of the dataset and what the trackers are told about it.
#[derive(Clone)]
struct Row {
    file: String,
    background: String,
    throw: u64,
    t_s: f64,
    truth: Option<([f64; 2], f64)>,
    in_view: bool,
    occluded: bool,
    hint_radius_px: f64,
    hint_centre_px: [f64; 2],
    tracker_seed: u64,
}

/// One tracker answer.
#[derive(Clone, Copy)]
struct Answer {
    uv: Option<([f64; 2], f64)>,
    ms: f64,
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| x.to_string())
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn stats_line(name: &str, rows: &[Row], answers: &[Answer]) -> String {
    let mut errs: Vec<f64> = Vec::new();
    let (mut in_view, mut detected, mut no_ball, mut false_det) = (0, 0, 0, 0);
    let (mut partial, mut partial_det) = (0, 0);
    for (r, a) in rows.iter().zip(answers) {
        match (r.truth, r.in_view) {
            (Some((uv, _)), true) => {
                in_view += 1;
                if let Some((d, _)) = a.uv {
                    detected += 1;
                    errs.push((d[0] - uv[0]).hypot(d[1] - uv[1]));
                }
            }
            (Some(_), false) => {
                partial += 1;
                partial_det += usize::from(a.uv.is_some());
            }
            (None, _) => {
                no_ball += 1;
                false_det += usize::from(a.uv.is_some());
            }
        }
    }
    errs.sort_by(f64::total_cmp);
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len().max(1) as f64).sqrt();
    let q = |p: f64| {
        errs.get(((p * errs.len() as f64).ceil() as usize).saturating_sub(1))
            .copied()
            .unwrap_or(f64::NAN)
    };
    let ms = answers.iter().map(|a| a.ms).sum::<f64>() / answers.len().max(1) as f64;
    format!(
        "{name:>16}: in view {detected}/{in_view} detected ({:.2} %), centre error RMS {rms:.3} px, \
         median {:.3}, p95 {:.3}, max {:.3}; no-ball false detections {false_det}/{no_ball}; \
         partly out of view detected {partial_det}/{partial}; {ms:.3} ms/frame (1 thread)",
        100.0 * detected as f64 / in_view.max(1) as f64,
        q(0.5),
        q(0.95),
        errs.last().copied().unwrap_or(f64::NAN),
    )
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    let scene = load_scene(&args.scene, &[]).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create {}: {e}", args.out.display()))?;
    let backend = BackendChoice::from_env().map_err(|e| e.to_string())?;
    let ctx = GpuContext::new_blocking(backend).map_err(|e| e.to_string())?;
    let mut renderer = Renderer::new(&ctx, &render_geometry(&scene)).map_err(|e| e.to_string())?;
    eprintln!("adapter: {}", ctx.describe());

    let mut data = Dataset::new(args, scene);
    let t_render = Instant::now();
    let mut rendered = 0usize;
    for i in 0..data.args.throws {
        rendered += data.throw(&mut renderer, data.args.first_seed + i)?;
    }
    eprintln!(
        "rendered {rendered} frames in {:.1} s",
        t_render.elapsed().as_secs_f64()
    );
    data.write_truth()?;
    data.write_answers()
}

/// The truth of one ball frame: the ball's pixel centre and radius (where it projects),
/// the direction of the ROI mode's hint offset, and whether the gripper covers it.
#[derive(Clone, Copy, Default)]
struct FrameTruth {
    uv: Option<[f64; 2]>,
    r: Option<f64>,
    angle: f64,
    occluded: bool,
}

/// The dataset being written: what every throw shares, and the rows and answers so far.
struct Dataset {
    args: Args,
    scene: Scene,
    cam: Camera,
    sensor: SensorModel,
    /// The gripper at home, in the gate plane.
    gripper_home: [f64; 3],
    modes: Vec<Mode>,
    /// One per mode.
    trackers: Vec<Tracker>,
    rows: Vec<Row>,
    /// Per mode, one per row.
    answers: Vec<Vec<Answer>>,
}

impl Dataset {
    fn new(args: Args, scene: Scene) -> Self {
        let cam = scene.cameras.a.camera();
        let (width, height) = (cam.intrinsics.width_px, cam.intrinsics.height_px);
        let modes = modes(&scene);
        let trackers = modes
            .iter()
            .map(|m| Tracker::new(width, height, m.params))
            .collect();
        Self {
            sensor: sensor_model(&scene.cameras.a.sensor),
            gripper_home: [
                scene.gate.x_m,
                scene.gantry.center_m[0],
                scene.gantry.center_m[1],
            ],
            answers: vec![Vec::new(); modes.len()],
            args,
            scene,
            cam,
            modes,
            trackers,
            rows: Vec::new(),
        }
    }

    /// Renders throw `seed`'s frames, writes them, and runs every mode on each; returns
    /// the frames rendered.
    fn throw(&mut self, renderer: &mut Renderer, seed: u64) -> Result<usize, String> {
        let scene = &self.scene;
        let phys = physics_throw(scene, seed).map_err(|e| format!("throw {seed}: {e}"))?;
        let flight = &phys.flight;
        let t_end = flight
            .gate()
            .map(|g| g.t_s)
            .or_else(|| flight.states().last().map(|s| s.t_s))
            .unwrap_or(scene.launcher.release_time_s + scene.gantry.deadline_s);
        let times = frame_times(scene, t_end);
        // The loop's noise seeds: the background first, then one per frame.
        let mut sensor_rng = stream(seed, Stream::Sensor);
        let background_seed: u64 = sensor_rng.random();
        let frame_seeds: Vec<u64> = times.iter().map(|_| sensor_rng.random()).collect();
        let mut tracker_rng = stream(seed, Stream::Tracker);
        let tracker_seeds: Vec<u64> = times.iter().map(|_| tracker_rng.random()).collect();
        let mut no_ball_rng = stream(seed | NO_BALL_KEY, Stream::Sensor);
        let mut offset_rng = stream(seed | NO_BALL_KEY, Stream::Tracker);
        let n_no_ball = self.args.no_ball.unwrap_or(times.len()).min(times.len());

        let request = |t: f64, with_ball: bool, noise_seed: u64| {
            self.request(flight, t, with_ball, noise_seed)
        };
        let mut requests = vec![request(
            scene.launcher.release_time_s,
            false,
            background_seed,
        )];
        requests.extend(
            times
                .iter()
                .zip(&frame_seeds)
                .map(|(&t, &s)| request(t, true, s)),
        );
        requests.extend(
            times
                .iter()
                .take(n_no_ball)
                .map(|&t| request(t, false, no_ball_rng.random())),
        );
        let frames = renderer
            .render(&requests)
            .map_err(|e| format!("throw {seed}: {e}"))?;
        let Some((bg, rest)) = frames.split_first() else {
            return Err(format!("throw {seed}: the renderer returned no frame"));
        };
        let bg_name = format!("s{seed:03}-bg.png");
        write_png_grey(bg, self.args.out.join(&bg_name)).map_err(|e| e.to_string())?;

        let truths: Vec<FrameTruth> = times
            .iter()
            .map(|&t| self.truth(flight, t, &mut offset_rng))
            .collect();
        let (ball_frames, no_ball_frames) = rest.split_at(times.len().min(rest.len()));
        let mut new_rows = self.ball_rows(seed, &bg_name, ball_frames, &truths, &tracker_seeds);
        let no_ball = no_ball_rows(seed, &bg_name, no_ball_frames, &new_rows);
        new_rows.extend(no_ball);
        for (row, frame) in new_rows {
            write_png_grey(frame, self.args.out.join(&row.file)).map_err(|e| e.to_string())?;
            self.track(&row, frame, bg)?;
            self.rows.push(row);
        }
        eprintln!("throw {seed}: {} frames", frames.len());
        Ok(frames.len())
    }

    /// Camera A's full frame at `t` as the loop requests it, the gripper at home, with
    /// the ball of `flight` or without.
    fn request(
        &self,
        flight: &catchbench_physics::Flight,
        t: f64,
        with_ball: bool,
        noise_seed: u64,
    ) -> FrameRequest {
        let cam = self.cam;
        FrameRequest {
            camera_name: "a".to_owned(),
            camera: cam,
            roi: Roi::full(cam.intrinsics.width_px, cam.intrinsics.height_px),
            t_mid_s: t,
            ball: if with_ball {
                ball_exposure(flight, t, &self.scene.cameras.a.sensor)
            } else {
                catchbench_render::BallExposure::Absent
            },
            gripper_center_m: Some(self.gripper_home),
            sensor: self.sensor,
            noise_seed,
        }
    }

    /// The truth of the ball frame at `t`, and its hint offset's direction drawn from
    /// `offset_rng`.
    fn truth(
        &self,
        flight: &catchbench_physics::Flight,
        t: f64,
        offset_rng: &mut impl RngExt,
    ) -> FrameTruth {
        let (cam, scene) = (&self.cam, &self.scene);
        let g = self.gripper_home;
        let gripper = Point3::new(g[0], g[1], g[2]);
        let p = flight.state_at(t).position_m;
        let c = Point3::new(p[0], p[1], p[2]);
        let uv = cam.project(&c).ok();
        let r = cam.apparent_radius_px(&c, scene.object.radius_m).ok();
        let angle: f64 = offset_rng.random::<f64>() * std::f64::consts::TAU;
        let occluded = uv.zip(r).is_some_and(|(uv, r)| {
            gripper_covers(cam, &c, uv, r, &gripper, scene.gantry.gripper_radius_m)
        });
        FrameTruth {
            uv,
            r,
            angle,
            occluded,
        }
    }

    /// The rows of throw `seed`'s ball frames, with their truths and tracker seeds.
    fn ball_rows<'f>(
        &self,
        seed: u64,
        bg_name: &str,
        ball_frames: &'f [Frame],
        truths: &[FrameTruth],
        tracker_seeds: &[u64],
    ) -> Vec<(Row, &'f Frame)> {
        let cam = &self.cam;
        let (width, height) = (cam.intrinsics.width_px, cam.intrinsics.height_px);
        let mut rows = Vec::new();
        for (k, frame) in ball_frames.iter().enumerate() {
            let FrameTruth {
                uv,
                r,
                angle,
                occluded,
            } = truths.get(k).copied().unwrap_or_default();
            let truth = uv.zip(r);
            let in_view = !occluded
                && truth.is_some_and(|(uv, r)| cam.in_view(uv, r + IN_VIEW_EXTRA_MARGIN_PX));
            let (c, r) = truth.unwrap_or(([f64::from(width) / 2.0, f64::from(height) / 2.0], 8.0));
            rows.push((
                Row {
                    file: format!("s{seed:03}-f{k:02}.png"),
                    background: bg_name.to_owned(),
                    throw: seed,
                    t_s: frame.t_mid_s,
                    truth,
                    in_view,
                    occluded,
                    hint_radius_px: r,
                    hint_centre_px: [
                        c[0] + ROI_HINT_OFFSET_PX * angle.cos(),
                        c[1] + ROI_HINT_OFFSET_PX * angle.sin(),
                    ],
                    tracker_seed: tracker_seeds.get(k).copied().unwrap_or(0),
                },
                frame,
            ));
        }
        rows
    }

    /// Every mode's answer on `frame` (against `bg`), the fastest of `--reps` runs.
    fn track(&mut self, row: &Row, frame: &Frame, bg: &Frame) -> Result<(), String> {
        let reps = self.args.reps;
        for ((mode, tracker), out) in self
            .modes
            .iter()
            .zip(&mut self.trackers)
            .zip(&mut self.answers)
        {
            let hint = Hint {
                radius_px: row.hint_radius_px,
                center_px: mode.centre_hint.then_some(row.hint_centre_px),
            };
            let mut best = f64::INFINITY;
            let mut det = None;
            for _ in 0..reps {
                let t0 = Instant::now();
                det = tracker
                    .detect(frame, bg, &hint, row.tracker_seed)
                    .map_err(|e| format!("{}: {e}", row.file))?;
                best = best.min(t0.elapsed().as_secs_f64() * 1e3);
            }
            out.push(Answer {
                uv: det.map(|d| ([d.u_px, d.v_px], d.confidence)),
                ms: best,
            });
        }
        Ok(())
    }

    /// `truth.csv`.
    fn write_truth(&self) -> Result<(), String> {
        let mut truth = String::from(
            "file,throw,t_s,in_view,u_px,v_px,radius_px,kind,background,hint_radius_px,occluded\n",
        );
        for r in &self.rows {
            let _ = writeln!(
                truth,
                "{},{},{},{},{},{},{},{},{},{},{}",
                r.file,
                r.throw,
                r.t_s,
                r.in_view,
                opt(r.truth.map(|t| t.0[0])),
                opt(r.truth.map(|t| t.0[1])),
                opt(r.truth.map(|t| t.1)),
                if r.truth.is_some() { "ball" } else { "no_ball" },
                r.background,
                r.hint_radius_px,
                r.occluded,
            );
        }
        write_file(&self.args.out.join("truth.csv"), &truth)
    }

    /// Each mode's CSV, and the summary (printed and in `summary.txt`).
    fn write_answers(&self) -> Result<(), String> {
        let (args, rows) = (&self.args, &self.rows);
        let mut summary = format!(
            "{} throws of {} (seeds {}..={}), {} frames ({} with the ball fully in view, {} no-ball)\n",
            args.throws,
            self.scene.name,
            args.first_seed,
            args.first_seed + args.throws.saturating_sub(1),
            rows.len(),
            rows.iter().filter(|r| r.in_view).count(),
            rows.iter().filter(|r| r.truth.is_none()).count(),
        );
        for (mode, ans) in self.modes.iter().zip(&self.answers) {
            let mut csv = String::from("file,detected,u_px,v_px,confidence,ms\n");
            for (r, a) in rows.iter().zip(ans) {
                let _ = writeln!(
                    csv,
                    "{},{},{},{},{},{}",
                    r.file,
                    a.uv.is_some(),
                    opt(a.uv.map(|d| d.0[0])),
                    opt(a.uv.map(|d| d.0[1])),
                    opt(a.uv.map(|d| d.1)),
                    a.ms
                );
            }
            let name = if mode.name == "ours" {
                "ours.csv".to_owned()
            } else {
                format!("ours-{}.csv", mode.name)
            };
            write_file(&args.out.join(name), &csv)?;
            summary.push_str(&stats_line(mode.name, rows, ans));
            summary.push('\n');
        }
        print!("{summary}");
        write_file(&args.out.join("summary.txt"), &summary)
    }
}

/// The no-ball frames' rows: each a copy of its paired ball frame's row (same time,
/// hint and tracker seed), without the ball.
fn no_ball_rows<'f>(
    seed: u64,
    bg_name: &str,
    no_ball_frames: &'f [Frame],
    ball_rows: &[(Row, &Frame)],
) -> Vec<(Row, &'f Frame)> {
    let mut rows = Vec::new();
    for (k, frame) in no_ball_frames.iter().enumerate() {
        let Some((paired, _)) = ball_rows.get(k) else {
            break;
        };
        let row = Row {
            file: format!("s{seed:03}-n{k:02}.png"),
            truth: None,
            in_view: false,
            occluded: false,
            background: bg_name.to_owned(),
            ..paired.clone()
        };
        rows.push((row, frame));
    }
    rows
}

fn main() {
    if let Err(e) = run() {
        eprintln!("tracker_dataset: {e}");
        std::process::exit(2);
    }
}
