//! `catchbench`: the command-line front end.
//!
//! Exit status: 0 success, 1 runtime failure, 2 bad input (scene file or flag),
//! 3 no GPU adapter for rendering, 4 a `study --require` condition failed.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use catchbench_bench::{BenchError, ThrowOptions, run_throw, write_outputs, write_throw_views};
use catchbench_render::{BackendChoice, GpuContext, RenderError, Renderer};
use catchbench_scene::{Override, Scene, SceneError, load_scene, parse_override};
use clap::{Args, Parser, Subcommand};

mod fit;

#[derive(Parser, Debug)]
#[command(
    name = "catchbench",
    version,
    about = "Test bench for transport by throwing: throw, see, predict, catch."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Debug, Clone)]
struct SceneArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Switch every stochastic source off (launch scatter, turbulence, c_w scatter,
    /// timer jitter, sensor noise); quantisation stays.
    #[arg(long)]
    ideal: bool,
    /// Override a scene field: --set dotted.path=value (repeatable).
    #[arg(long = "set", value_name = "K=V")]
    set: Vec<String>,
}

/// Where camera A's checkerboard calibration is cached between processes.
#[derive(Args, Debug, Clone)]
struct CacheArgs {
    /// Cache camera A's checkerboard calibration in DIR (default: $CATCHBENCH_CACHE, else
    /// $XDG_CACHE_HOME/catchbench, else ~/.cache/catchbench).
    #[arg(long, value_name = "DIR", conflicts_with = "no_cache")]
    cache_dir: Option<PathBuf>,
    /// Calibrate again, neither reading nor writing the calibration cache.
    #[arg(long)]
    no_cache: bool,
}

impl CacheArgs {
    fn configure(&self) {
        use catchbench_bench::calib_cache::{CacheConfig, configure_calibration_cache};
        configure_calibration_cache(match (&self.cache_dir, self.no_cache) {
            (_, true) => CacheConfig::Off,
            (Some(d), false) => CacheConfig::Dir(d.clone()),
            (None, false) => CacheConfig::UserDefault,
        });
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one closed-loop throw.
    Throw {
        #[command(flatten)]
        scene: SceneArgs,
        /// Seed of the throw.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Directory for throw.json, trajectory.csv, observations.csv, gantry.csv,
        /// throw.png/svg (the flight from above and from the side, the gate plane) and
        /// throw.gif (camera A's annotated frames, 10x slow motion).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the rendered frames as PNG (needs --out).
        #[arg(long)]
        frames: bool,
        /// Write a Rerun recording of the throw (the flight, true and estimated, the
        /// gantry, camera A's and B's frames with the detections, the prediction over
        /// time with its 1-sigma band, the verdict). Needs the cargo feature `rerun`.
        #[arg(long, value_name = "FILE.rrd")]
        rerun: Option<PathBuf>,
        /// wgpu backend: auto, vulkan or gl (default: $CATCHBENCH_WGPU_BACKEND or auto).
        #[arg(long)]
        backend: Option<String>,
        #[command(flatten)]
        cache: CacheArgs,
    },
    /// Validate a scene and print its resolved values.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// Run a Monte Carlo study of closed-loop throws, with summary and report.
    Study(StudyArgs),
    /// Fit scene parameters to what a real set-up measured: a grid study on common
    /// random numbers, the binomial likelihood of the observed counts, profile
    /// intervals, the held-out checks; writes the fitted scene (docs/fit.md).
    Fit(fit::FitArgs),
    /// Render one camera frame of a throw at a sim time, with its ground truth as F.json.
    Render {
        #[command(flatten)]
        scene: SceneArgs,
        /// Camera: `a` (frontal, full frame) or `b` (lateral, its ROI).
        #[arg(long, default_value = "a")]
        camera: String,
        /// Exposure mid-time on the sim clock, s.
        #[arg(long)]
        time: f64,
        /// Throw seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output PNG; the sidecar goes next to it with `.json`.
        #[arg(long)]
        out: PathBuf,
        /// wgpu backend: auto, vulkan or gl.
        #[arg(long)]
        backend: Option<String>,
    },
    /// Calibrate camera A from rendered checkerboard views (Section IV-A), or any camera
    /// from your photographs of a board (--images), and write CAMERA.toml, OpenCV's YAML
    /// or ROS's camera_info.
    Calibrate {
        #[command(flatten)]
        scene: SceneArgs,
        /// Where to write the calibrated camera; point `cameras.a.calibration` at it.
        /// `.yml`/`.yaml`: OpenCV's FileStorage YAML (camera_matrix,
        /// distortion_coefficients, image_width, image_height); else CAMERA.toml.
        #[arg(long)]
        out: PathBuf,
        /// Format of --out: toml, opencv or ros (ROS's camera_info YAML). Default: by the
        /// extension of --out.
        #[arg(long, value_name = "FORMAT")]
        format: Option<String>,
        /// Calibrate from these images (PNG, JPEG or PGM, 8- or 16-bit, all of one size,
        /// any camera) instead of rendered views; a directory stands for its .png, .pgm
        /// and .jpg files, sorted by name. Each image left out is named with the reason.
        #[arg(long, num_args = 1.., value_name = "DIR|FILES")]
        images: Vec<PathBuf>,
        /// With --images: the sensor's pixel pitch, um. Without it the camera is written
        /// in pixels (all that projection needs).
        #[arg(long, value_name = "UM", requires = "images")]
        pixel_pitch_um: Option<f64>,
        /// With --images: the board's inner corners, COLSxROWS (default 9x6, the rendered
        /// procedure's 10 x 7-square board).
        #[arg(long, value_name = "COLSxROWS", requires = "images")]
        board: Option<String>,
        /// With --images: the side of a square, mm (default 60).
        #[arg(long, requires = "images")]
        square_mm: Option<f64>,
        /// With --images: CSV of the views whose board lay at a measured world pose
        /// (`file,origin_x_m,origin_y_m,origin_z_m,x_axis_x,...,y_axis_z`: the outer corner
        /// of black square (0, 0) and the board's x and y axes in the world frame); they
        /// anchor the camera's world pose. Without it only the intrinsics are written.
        #[arg(long, value_name = "CSV", requires = "images")]
        world_views: Option<PathBuf>,
        /// Also write the rendered views to DIR (view_NN.png, and world_views.csv for the
        /// views at known world poses), for `--images DIR --world-views DIR/world_views.csv`.
        #[arg(long, value_name = "DIR", conflicts_with = "images")]
        save_views: Option<PathBuf>,
        /// wgpu backend: auto, vulkan or gl.
        #[arg(long)]
        backend: Option<String>,
    },
    /// Track the ball in recorded frames (PNG or PGM, 8-bit grey) against a background
    /// frame, and write DIR/detections.csv (frame,t_s,detected,u_px,v_px,confidence).
    ///
    /// A frame that is unreadable, truncated or not the background's size is reported on
    /// stderr by name and skipped; the exit status is 0 as long as one frame was tracked,
    /// 2 when none could be (or the background, the camera or a time is unusable).
    Track {
        /// Frames, tracked in the order given. Each frame's time comes from --times, else
        /// from its file name, which must end, before the extension, in a decimal number
        /// and a unit (s, ms or us), standing alone or after a `t`:
        /// `frame_0012_t0.1379s.png`, `a_0012_123.4ms.pgm`, `shot-t=87us.png`.
        #[arg(required = true, value_name = "FRAMES")]
        frames: Vec<PathBuf>,
        /// The background: a frame of the same camera without the ball (PNG or PGM).
        #[arg(long, value_name = "BG")]
        background: PathBuf,
        /// The ball's radius in the frames, px (a fixed hint for every frame). Without it
        /// and without --camera, each frame's hint is measured from its pixels: the radius
        /// of the disc of its moving area (|frame - background| above the tracker's motion
        /// threshold); a frame with less than a 2 px disc of motion shows no ball.
        #[arg(long, conflicts_with = "camera")]
        radius_px: Option<f64>,
        /// The calibrated camera (a CAMERA.toml with its world pose, or OpenCV/ROS YAML with
        /// the pose of the scene's camera A): with --scene, each
        /// frame's radius hint is the ball's apparent radius at its position on the scene's
        /// nominal flight at the frame's time.
        #[arg(long, value_name = "CAMERA.toml", requires = "scene")]
        camera: Option<PathBuf>,
        /// The scene of the recording (launch point and release time, nominal launch, ball
        /// radius, the predictor's drag model, the tracker's settings). Frame times are on
        /// its clock: the release is at launcher.release_time_s.
        #[arg(long, requires = "camera")]
        scene: Option<PathBuf>,
        /// Override a field of --scene: --set dotted.path=value (repeatable).
        #[arg(long = "set", value_name = "K=V", requires = "scene")]
        set: Vec<String>,
        /// CSV of the frames' times: a header `file,t_s`, then one line per frame (the
        /// file as given, or its name; seconds). Wins over the times in the file names.
        #[arg(long, value_name = "TIMES.csv")]
        times: Option<PathBuf>,
        /// Directory for detections.csv.
        #[arg(long, default_value = ".")]
        out: PathBuf,
        /// Search window: after a frame with a detection, look only within N px (half-size
        /// of a square) of the position extrapolated from the last detections; after one
        /// without, the whole frame. Default: always the whole frame.
        #[arg(long, value_name = "N")]
        roi_px: Option<u32>,
        /// Seed of the tracker's random 20 % of edge points (same seed, same bytes).
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// The range experiment (Section II): N throws through the gate, no catching.
    Range {
        #[command(flatten)]
        scene: SceneArgs,
        /// Throws.
        #[arg(long)]
        throws: u64,
        /// Seed; throw i is physically throw i of a study with the same seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Directory for passages.csv, range.json and range.png/svg.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also measure each passage the paper's way: camera B triggers camera A, whose
        /// calibrated ray meets the gate plane (extra columns in passages.csv, the
        /// measurement's error in range.json).
        #[arg(long)]
        observe: bool,
        /// wgpu backend (with --observe): auto, vulkan or gl.
        #[arg(long)]
        backend: Option<String>,
        #[command(flatten)]
        cache: CacheArgs,
    },
    /// Measure the throughput of each stage against a baseline in the same run.
    Bench {
        #[command(flatten)]
        scene: SceneArgs,
        /// Multiply the repetition counts (1: a quick run of some seconds).
        #[arg(long, default_value_t = 1)]
        scale: usize,
        /// Also write the figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// wgpu backend: auto, vulkan or gl.
        #[arg(long)]
        backend: Option<String>,
        #[command(flatten)]
        cache: CacheArgs,
    },
    /// The error budget: how many catches each noise source costs, with paired CIs.
    Budget {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Throws per configuration (2 + 2 x 7 configurations).
        #[arg(long)]
        throws: u64,
        /// Override a scene field (repeatable).
        #[arg(long = "set", value_name = "K=V")]
        set: Vec<String>,
        /// Study seed (the same throws in every configuration).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Worker threads (default: available cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Estimator to evaluate (paper, lsq, ekf).
        #[arg(long, default_value = "paper")]
        estimator: String,
        /// Output directory (one study per configuration, and budget.json).
        #[arg(long, default_value = "out/budget")]
        out: PathBuf,
        /// wgpu backend: auto, vulkan or gl.
        #[arg(long)]
        backend: Option<String>,
        #[command(flatten)]
        cache: CacheArgs,
    },
    /// Merge the shards of a study into one directory.
    Merge {
        /// Shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Merge shards made by different commits or GPU adapters (refused otherwise);
        /// study.json records it.
        #[arg(long)]
        allow_mixed: bool,
    },
    /// Score predictions made elsewhere on a study saved with --save-measurements:
    /// the study's rows with theirs, judged as the built-in estimators' are, into --out
    /// (throws.csv, summary.json, the report).
    Score {
        /// The study directory.
        dir: PathBuf,
        /// The predictions: a CSV whose header names throw, estimator, y_m and z_m
        /// (sweep_point too when the study has several); empty y_m, z_m: no estimate.
        predictions: PathBuf,
        /// Output directory (a new study directory).
        #[arg(long)]
        out: PathBuf,
    },
    /// (Re)write the figures and index.html of a study directory.
    Report {
        /// Study directory.
        dir: PathBuf,
    },
}

/// `catchbench study`'s flags.
#[derive(Args, Debug)]
struct StudyArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Throws in the study (all shards together).
    #[arg(long)]
    throws: u64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Study seed; throw i uses a seed derived from (seed, i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: available cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Sweep a field: k=v1,v2,... or k=a:b:step (repeatable: cartesian product).
    #[arg(long = "sweep", value_name = "K=VALUES")]
    sweep: Vec<String>,
    /// Estimators to evaluate on the same throws, comma-separated (paper, lsq, ekf).
    #[arg(long, value_delimiter = ',', default_value = "paper")]
    estimators: Vec<String>,
    /// Run only shard K of N (throws i with i % N == K).
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Continue a killed run in --out.
    #[arg(long)]
    resume: bool,
    /// With --resume: continue a study begun by another commit or on another GPU
    /// adapter (refused otherwise); study.json records it.
    #[arg(long, requires = "resume")]
    allow_mixed: bool,
    /// wgpu backend: auto, vulkan or gl.
    #[arg(long)]
    backend: Option<String>,
    #[command(flatten)]
    cache: CacheArgs,
    /// No progress on stderr (neither the bar on a terminal nor the plain lines off one).
    #[arg(long)]
    quiet: bool,
    /// Print the summary (summary.json's text) on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Off a terminal, print the plain progress line every S seconds.
    #[arg(long, value_name = "S", default_value_t = catchbench_study::PROGRESS_LINE_EVERY.as_secs_f64())]
    progress_every: f64,
    /// Require a rate of the summary, judged on its 95 % Wilson bound that makes it
    /// hardest to pass: [ESTIMATOR:]METRIC(>=|>|<=|<)RATE, METRIC one of catch_rate,
    /// catch_rate_in_reach, within_y, within_z, within_both, over_20mm; RATE in [0, 1]
    /// or a percentage (repeatable). Exit status 4 when one fails.
    #[arg(long = "require", value_name = "COND")]
    require: Vec<String>,
    /// Replay the first N throws (in study order) that an estimator missed and write
    /// their throw.png, throw.gif and files into DIR/misses/, shown in the report.
    #[arg(long, value_name = "N", default_value_t = 0)]
    keep_misses: usize,
    /// Write what the estimators saw, per throw, and the truth into DIR/measurements/
    /// (measurements.jsonl, truth.jsonl, setup.json with the calibrated camera, the
    /// resolved scenes), for `catchbench score`.
    #[arg(long)]
    save_measurements: bool,
    /// With --keep-misses N: also write each kept miss's Rerun recording into DIR
    /// (throw_TTTTTT_pP.rrd). Needs the cargo feature `rerun`.
    #[arg(long, value_name = "DIR")]
    rerun_misses: Option<PathBuf>,
}

/// An error with the exit status it maps to.
struct Failure {
    status: u8,
    error: anyhow::Error,
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        let error: anyhow::Error = e.into();
        let status = if error.downcast_ref::<SceneError>().is_some()
            || matches!(
                error.downcast_ref::<BenchError>(),
                Some(BenchError::SceneFile(_) | BenchError::Input { .. })
            )
            || error
                .downcast_ref::<catchbench_study::StudyError>()
                .is_some_and(study_input_error)
        {
            2
        } else if matches!(
            error.downcast_ref::<RenderError>(),
            Some(RenderError::NoAdapter { .. })
        ) || matches!(
            error.downcast_ref::<BenchError>(),
            Some(BenchError::Render(RenderError::NoAdapter { .. }))
        ) {
            3
        } else {
            1
        };
        Failure { status, error }
    }
}

fn load(args: &SceneArgs) -> Result<Scene, Failure> {
    let overrides: Vec<Override> = args
        .set
        .iter()
        .map(|s| parse_override(s))
        .collect::<Result<_, _>>()?;
    let mut scene = load_scene(&args.scene, &overrides)?;
    if args.ideal {
        scene.idealize();
    }
    Ok(scene)
}

fn backend(flag: Option<&str>) -> Result<BackendChoice, Failure> {
    Ok(match flag {
        Some(b) => BackendChoice::parse(b)
            .map_err(|e| anyhow::anyhow!("--backend {b}: {e}"))
            .map_err(|error| Failure { status: 2, error })?,
        None => BackendChoice::from_env()?,
    })
}

fn run(cli: Cli) -> Result<(), Failure> {
    if let Command::Throw { cache, .. }
    | Command::Study(StudyArgs { cache, .. })
    | Command::Fit(fit::FitArgs { cache, .. })
    | Command::Range { cache, .. }
    | Command::Bench { cache, .. }
    | Command::Budget { cache, .. } = &cli.command
    {
        cache.configure();
    }
    match cli.command {
        Command::Study(args) => {
            study(args)?;
        }
        Command::Fit(args) => fit::fit(args)?,
        Command::Render {
            scene,
            camera,
            time,
            seed,
            out,
            backend: backend_flag,
        } => {
            let camera_id = match camera.as_str() {
                "a" => catchbench_bench::CameraId::A,
                "b" => catchbench_bench::CameraId::B,
                _ => {
                    return Err(bad_flag(
                        "--camera",
                        format!("`{camera}`: expected `a` or `b`"),
                    ));
                }
            };
            if !time.is_finite() || time < 0.0 {
                return Err(bad_flag("--time", format!("{time}: must be a time >= 0 s")));
            }
            let s = load(&scene)?;
            if camera_id == catchbench_bench::CameraId::B && s.cameras.b.is_none() {
                return Err(bad_flag(
                    "--camera",
                    format!("`b`: {} has no [cameras.b]", scene.scene.display()),
                ));
            }
            let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
            let mut renderer = Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?;
            let t =
                catchbench_bench::render_snapshot(&s, seed, camera_id, time, &mut renderer, &out)?;
            println!(
                "{}: camera {camera} at t = {} s: object at ({:.4}, {:.4}, {:.4}) m, pixel {:?}, radius {:?} px",
                out.display(),
                t.t_mid_s,
                t.object_position_m[0],
                t.object_position_m[1],
                t.object_position_m[2],
                t.center_px,
                t.radius_px
            );
        }
        Command::Calibrate {
            scene,
            out,
            format,
            images,
            pixel_pitch_um,
            board,
            square_mm,
            world_views,
            save_views,
            backend: backend_flag,
        } => {
            let s = load(&scene)?;
            let format = catchbench_bench::CameraFormat::choose(format.as_deref(), &out)
                .map_err(|e| bad_flag("--format", e))?;
            if images.is_empty() {
                calibrate_rendered(
                    &s,
                    &out,
                    format,
                    save_views.as_deref(),
                    backend_flag.as_deref(),
                )?;
            } else {
                let mut spec = catchbench_bench::BoardSpec::default();
                if let Some(b) = &board {
                    (spec.inner_cols, spec.inner_rows) = catchbench_bench::BoardSpec::parse_size(b)
                        .map_err(|e| bad_flag("--board", e))?;
                }
                if let Some(mm) = square_mm {
                    if !(mm.is_finite() && mm > 0.0) {
                        return Err(bad_flag("--square-mm", format!("{mm}: must be > 0 mm")));
                    }
                    spec.square_m = mm * 1e-3;
                }
                let r = catchbench_bench::calibrate_from_images(
                    &s,
                    &images,
                    &spec,
                    world_views.as_deref(),
                    pixel_pitch_um.map(|um| um * 1e-6),
                )?;
                calibrate_images(&s, &r, format, &out)?;
            }
        }
        Command::Track {
            frames,
            background,
            radius_px,
            camera,
            scene,
            set,
            times,
            out,
            roi_px,
            seed,
        } => track(
            &frames,
            &background,
            radius_px,
            camera.zip(scene),
            &set,
            times.as_deref(),
            &out,
            roi_px,
            seed,
        )?,
        Command::Range {
            scene,
            throws,
            seed,
            out,
            observe,
            backend: backend_flag,
            ..
        } => {
            if throws == 0 {
                return Err(bad_flag("--throws", "must be at least 1"));
            }
            let s = load(&scene)?;
            if observe && s.cameras.b.is_none() {
                return Err(bad_flag(
                    "--observe",
                    format!("{} has no [cameras.b]", scene.scene.display()),
                ));
            }
            if observe && !s.object.kind.is_sphere() {
                return Err(bad_flag(
                    "--observe",
                    format!(
                        "the renderer and the tracker handle spheres only, not a {:?}",
                        s.object.kind
                    ),
                ));
            }
            let mut renderer = if observe {
                let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
                Some(Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?)
            } else {
                None
            };
            let started = std::time::Instant::now();
            let (passages, summary) =
                catchbench_bench::range_experiment(&s, throws, seed, renderer.as_mut())?;
            let secs = started.elapsed().as_secs_f64();
            println!(
                "{}: {} passages ({} lost); mean (y, z) = ({:.1}, {:.1}) mm; range_y {:.1} mm, range_z {:.1} mm (eq. 1); {:.0} throws/s",
                s.name,
                summary.throws,
                summary.lost,
                1e3 * summary.mean_y_m,
                1e3 * summary.mean_z_m,
                1e3 * summary.range_y_m,
                1e3 * summary.range_z_m,
                throws as f64 / secs.max(1e-9)
            );
            if let Some(m) = &summary.measurement {
                println!(
                    "measured (B's trigger, A's shot): {} of {} triggered, {} measured; error y {:+.1} +- {:.1} mm, z {:+.1} +- {:.1} mm; trigger {:+.2} +- {:.2} ms after the crossing; B's crossing time {:+.3} +- {:.3} ms",
                    m.triggered,
                    summary.throws,
                    m.measured,
                    1e3 * m.err_y_m.mean,
                    1e3 * m.err_y_m.sd,
                    1e3 * m.err_z_m.mean,
                    1e3 * m.err_z_m.sd,
                    1e3 * m.trigger_delay_s.mean,
                    1e3 * m.trigger_delay_s.sd,
                    1e3 * m.err_t_pass_s.mean,
                    1e3 * m.err_t_pass_s.sd
                );
            }
            if let Some(dir) = out {
                catchbench_bench::write_range(&dir, &s, &passages, &summary)?;
                eprintln!("wrote {}", dir.display());
            }
        }
        Command::Bench {
            scene,
            scale,
            json,
            backend: backend_flag,
            ..
        } => {
            let s = load(&scene)?;
            let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
            let report = catchbench_bench::run_perf(&s, &ctx, scale)?;
            println!("adapter: {}", report.adapter);
            for f in &report.figures {
                let vs =
                    f.vs.as_ref()
                        .map(|(b, r)| format!("  ({r:.2}x {b})"))
                        .unwrap_or_default();
                println!(
                    "{:<70} {:>10.1} /s {:>9.3} ms{vs}",
                    f.name, f.per_s, f.ms_each
                );
            }
            let st = &report.stages_per_throw;
            println!("closed loop as in a study, 1 thread, ms per throw:");
            for (stage, secs) in [
                ("physics", st.physics_s),
                ("render A", st.render_a_s),
                ("render B (and its strip detector)", st.render_b_s),
                ("  of the renders: readback", st.readback_s),
                ("tracker", st.tracker_s),
                ("estimators (hints and predictions)", st.estimators_s),
                ("control and verdict", st.control_s),
                ("all stages", st.total_s()),
            ] {
                println!("  {stage:<40} {:>9.3}", 1e3 * secs);
            }
            if let Some(mib) = report.peak_rss_mib {
                println!("peak resident memory: {mib:.0} MiB");
            }
            if let Some(p) = json {
                std::fs::write(&p, serde_json::to_string_pretty(&report)? + "\n")
                    .with_context(|| format!("writing {}", p.display()))?;
            }
        }
        Command::Budget {
            scene,
            throws,
            set,
            seed,
            threads,
            estimator,
            out,
            backend: backend_flag,
            ..
        } => {
            if throws == 0 {
                return Err(bad_flag("--throws", "must be at least 1"));
            }
            let known = catchbench_bench::EstimatorRegistry::builtin();
            if !known.contains(&estimator) {
                return Err(bad_flag(
                    "--estimator",
                    format!(
                        "unknown estimator `{estimator}` (known: {})",
                        known.names().join(", ")
                    ),
                ));
            }
            let overrides: Vec<Override> = set
                .iter()
                .map(|s| parse_override(s))
                .collect::<Result<_, _>>()?;
            let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
                .max(1);
            let b = catchbench_bench::run_budget(
                &ctx, &scene, &overrides, throws, seed, threads, &estimator, &out,
            )?;
            let pct = |p: &catchbench_bench::Paired| {
                format!(
                    "{:5.1} % [{:4.1}, {:5.1}]",
                    100.0 * p.catch_rate,
                    100.0 * p.catch_rate_ci95[0],
                    100.0 * p.catch_rate_ci95[1]
                )
            };
            let delta = |p: &catchbench_bench::Paired| {
                format!(
                    "{:+4} ({:+5.1}, {:+5.1}) %",
                    p.delta_caught,
                    100.0 * p.delta_rate_ci95[0],
                    100.0 * p.delta_rate_ci95[1]
                )
            };
            println!(
                "{} throws per configuration, estimator {}",
                b.throws, b.estimator
            );
            println!("every source on:  caught {}", pct(&b.all_on));
            println!(
                "every source off: caught {}  (vs all on: {})",
                pct(&b.all_off),
                delta(&b.all_off)
            );
            println!(
                "{:<18}  {:<24} {:<24}  {:<24} {:<24}",
                "source",
                "only it off: caught",
                "  catches vs all on",
                "only it on: caught",
                "  catches vs all off"
            );
            for r in &b.rows {
                println!(
                    "{:<18}  {:<24} {:<24}  {:<24} {:<24}",
                    r.source,
                    pct(&r.only_off),
                    delta(&r.only_off),
                    pct(&r.only_on),
                    delta(&r.only_on)
                );
            }
            // The prediction's errors per axis: which axis each source costs.
            let err = |e: &catchbench_bench::PredictionErrors| {
                format!(
                    "{:5.1} {:5.1} mm  {:5.1} {:5.1} %",
                    1e3 * e.rms_y_m,
                    1e3 * e.rms_z_m,
                    100.0 * e.within_12_5mm_y,
                    100.0 * e.within_12_5mm_z
                )
            };
            println!("prediction error against the true passage: RMS y, z and within 12.5 mm y, z");
            println!("{:<18}  {}", "every source on", err(&b.all_on.errors));
            println!("{:<18}  {}", "every source off", err(&b.all_off.errors));
            println!(
                "{:<18}  {:<26}  {:<26}",
                "source", "only it off", "only it on"
            );
            for r in &b.rows {
                println!(
                    "{:<18}  {:<26}  {:<26}",
                    r.source,
                    err(&r.only_off.errors),
                    err(&r.only_on.errors)
                );
            }
            println!("budget: {}", out.join("budget.json").display());
        }
        Command::Merge {
            dirs,
            out,
            allow_mixed,
        } => {
            let saved = dirs
                .first()
                .is_some_and(|d| d.join(catchbench_bench::MEASUREMENTS_FILE).exists());
            let opts = catchbench_study::MergeOptions {
                report: true,
                allow_mixed,
                sidecars: if saved {
                    catchbench_bench::measurement_sidecars()
                } else {
                    Vec::new()
                },
            };
            let summary = catchbench_study::merge_with(&dirs, &out, opts)?;
            if saved {
                catchbench_bench::copy_measurement_setup(&dirs[0], &out)?;
            }
            print_summary(&summary);
            println!(
                "report:  {}",
                catchbench_bench::report_index(&out).display()
            );
        }
        Command::Score {
            dir,
            predictions,
            out,
        } => {
            let summary = catchbench_bench::score(&dir, &predictions, &out, true)?;
            print_summary(&summary);
            println!(
                "summary: {}",
                out.join(catchbench_study::SUMMARY_FILE).display()
            );
            println!(
                "report:  {}",
                catchbench_bench::report_index(&out).display()
            );
        }
        Command::Report { dir } => {
            let index = catchbench_study::report(&dir)?;
            println!("report: {}", index.display());
        }
        Command::Check { scene } => {
            let s = load(&scene)?;
            catchbench_bench::dry_run(&s).map_err(|e| Failure {
                status: 2,
                error: anyhow::anyhow!(
                    "{}: every value is in range, but {e}",
                    scene.scene.display()
                ),
            })?;
            print!("{}", s.to_toml()?);
            eprintln!("{}: ok", scene.scene.display());
        }
        Command::Throw {
            scene,
            seed,
            out,
            frames,
            rerun,
            backend: backend_flag,
            ..
        } => {
            if rerun.is_some() {
                needs_rerun("--rerun")?;
            }
            let s = load(&scene)?;
            if frames && out.is_none() {
                return Err(Failure {
                    status: 2,
                    error: anyhow::anyhow!("--frames needs --out DIR"),
                });
            }
            let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
            let mut renderer = Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?;
            // throw.gif needs the frames whenever there is an --out.
            let mut outcome = run_throw(
                &s,
                seed,
                &mut renderer,
                ThrowOptions {
                    keep_frames: out.is_some() || rerun.is_some(),
                    // Without --out only the tracker's windows are rendered: the same
                    // records and detections (the window is an exact crop), much sooner;
                    // throw.gif, --frames and the Rerun recording want whole frames.
                    render_roi: out.is_none() && rerun.is_none(),
                    ..ThrowOptions::default()
                },
            )?;
            let r = outcome
                .record()
                .ok_or_else(|| anyhow::anyhow!("the throw produced no record"))?;
            let mm = |v: Option<f64>| {
                v.map_or_else(|| "n/a".to_owned(), |x| format!("{:+.1} mm", x * 1e3))
            };
            let verdict = if r.caught {
                "CAUGHT".to_owned()
            } else {
                format!(
                    "MISSED ({})",
                    r.miss_reason.map_or("unknown", |m| m.as_str())
                )
            };
            println!(
                "{} seed {}: {verdict}; prediction error y {}, z {}; {} of {} frames detected",
                s.name,
                seed,
                mm(r.err_y_m),
                mm(r.err_z_m),
                r.frames_detected,
                r.frames_rendered
            );
            #[cfg(feature = "rerun")]
            if let Some(path) = &rerun {
                catchbench_bench::write_rerun(path, &s, &outcome, &ctx)
                    .with_context(|| format!("writing {}", path.display()))?;
                eprintln!("wrote {}", path.display());
            }
            if let Some(dir) = out {
                write_throw_views(&outcome, &s, &dir)
                    .with_context(|| format!("writing {}", dir.display()))?;
                if !frames {
                    outcome.frames.clear();
                    outcome.background = None;
                }
                write_outputs(&outcome, &dir, &provenance(&ctx))
                    .with_context(|| format!("writing {}", dir.display()))?;
                eprintln!("wrote {}", dir.display());
            }
        }
    }
    Ok(())
}

/// `calibrate` from rendered views: writes CAMERA.toml and prints the errors against the
/// ground truth.
fn calibrate_rendered(
    s: &Scene,
    out: &std::path::Path,
    format: catchbench_bench::CameraFormat,
    save_views: Option<&std::path::Path>,
    backend_flag: Option<&str>,
) -> Result<(), Failure> {
    let ctx = GpuContext::new_blocking(backend(backend_flag)?)?;
    let (cal, r) = catchbench_bench::calibrate_camera_a_with(s, &ctx, save_views)?;
    if cal.camera().is_none() {
        return Err(anyhow::anyhow!("the calibration gave no world pose").into());
    }
    let text = catchbench_bench::camera_file_text(
        &cal,
        true,
        format,
        &format!(
            "Camera A of {}, calibrated by `catchbench calibrate` from {} rendered checkerboard views.\n\
             RMS reprojection {:.4} px.",
            s.name, r.views, r.rms_px
        ),
    )?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "{} views: RMS reprojection {:.3} px; against the ground truth: corners {:.3} px RMS, \
         focal length {:+.3} px, principal point ({:+.3}, {:+.3}) px, position {:.3} mm, \
         yaw/pitch/roll {:.4}/{:.4}/{:.4} deg",
        r.views,
        r.rms_px,
        r.corner_rms_px,
        r.focal_error_px,
        r.principal_point_error_px[0],
        r.principal_point_error_px[1],
        1e3 * r.position_error_m,
        r.angle_errors_deg[0],
        r.angle_errors_deg[1],
        r.angle_errors_deg[2]
    );
    if let Some(d) = save_views {
        eprintln!("wrote the views to {}", d.display());
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// `calibrate --images`: writes the camera file (intrinsics only without world views)
/// and prints the fit, and the differences from the scene's camera A when the images are
/// its size.
fn calibrate_images(
    s: &Scene,
    r: &catchbench_bench::ImageCalibration,
    format: catchbench_bench::CameraFormat,
    out: &std::path::Path,
) -> Result<(), Failure> {
    for (_, why) in &r.skipped {
        eprintln!("warning: skipped: {why}");
    }
    let cal = &r.calibration;
    let (w, h) = r.image_size_px;
    let text = catchbench_bench::camera_file_text(
        cal,
        r.pixel_pitch_m.is_some(),
        format,
        &format!(
            "Calibrated by `catchbench calibrate --images` from {} images of {w}x{h} px \
             ({} at known world poses).\nRMS reprojection {:.4} px.",
            r.used.len(),
            r.world_views.len(),
            cal.rms_px
        ),
    )?;
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    let vs = |d: &catchbench_bench::CameraDifference| {
        format!(
            " ({:+.3} px against the scene's camera A; principal point ({:+.3}, {:+.3}) px off)",
            d.focal_error_px, d.principal_point_error_px[0], d.principal_point_error_px[1]
        )
    };
    let pose = match &cal.pose {
        Some(p) => {
            let against = match r
                .vs_scene
                .and_then(|d| d.position_error_m.zip(d.angle_errors_deg))
            {
                Some((dp, a)) => format!(
                    "; against the scene's camera A: position {:.3} mm, angles \
                     {:.4}/{:.4}/{:.4} deg",
                    1e3 * dp,
                    a[0],
                    a[1],
                    a[2]
                ),
                None => String::new(),
            };
            format!(
                "position ({:.4}, {:.4}, {:.4}) m, yaw/pitch/roll {:.4}/{:.4}/{:.4} deg{against}",
                p.position_m[0],
                p.position_m[1],
                p.position_m[2],
                p.yaw_rad.to_degrees(),
                p.pitch_rad.to_degrees(),
                p.roll_rad.to_degrees(),
            )
        }
        None => "world pose unknown (no --world-views view): intrinsics only".to_owned(),
    };
    let [cx, cy] = cal.intrinsics.principal_point();
    let d = &cal.intrinsics.distortion;
    println!(
        "{} of {} images ({} skipped, {} at known world poses), {w}x{h} px: RMS reprojection \
         {:.3} px; focal length {:.3} px{}; principal point ({cx:.3}, {cy:.3}) px; k1 {:.4}, \
         k2 {:.4}, k3 {:.4}, p1 {:.5}, p2 {:.5}; {pose}",
        r.used.len(),
        r.used.len() + r.skipped.len(),
        r.skipped.len(),
        r.world_views.len(),
        cal.rms_px,
        cal.intrinsics.focal_px(),
        r.vs_scene.as_ref().map(vs).unwrap_or_default(),
        d.k1,
        d.k2,
        d.k3,
        d.p1,
        d.p2,
    );
    if s.cameras.a.intrinsics.width_px != w || s.cameras.a.intrinsics.height_px != h {
        eprintln!(
            "note: the images are {w}x{h} px, the scene's camera A is {}x{} px",
            s.cameras.a.intrinsics.width_px, s.cameras.a.intrinsics.height_px
        );
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// `track`: the tracker on recorded frames; writes DIR/detections.csv.
#[allow(clippy::too_many_arguments)]
fn track(
    frames: &[PathBuf],
    background: &std::path::Path,
    radius_px: Option<f64>,
    camera_scene: Option<(PathBuf, PathBuf)>,
    set: &[String],
    times: Option<&std::path::Path>,
    out: &std::path::Path,
    roi_px: Option<u32>,
    seed: u64,
) -> Result<(), Failure> {
    use catchbench_bench::{RadiusHint, TrackOptions};
    if roi_px == Some(0) {
        return Err(bad_flag("--roi-px", "must be at least 1 px"));
    }
    let radius = match (radius_px, camera_scene) {
        (Some(r), _) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(bad_flag("--radius-px", format!("{r}: must be > 0 px")));
            }
            RadiusHint::Fixed(r)
        }
        (None, Some((camera, scene))) => {
            let s = load(&SceneArgs {
                scene,
                ideal: false,
                set: set.to_vec(),
            })?;
            let cam = catchbench_bench::read_camera_file(&camera, &s.cameras.a)?;
            RadiusHint::Nominal {
                scene: Box::new(s),
                camera: cam,
            }
        }
        (None, None) => RadiusHint::FromMotion,
    };
    let times = times.map(catchbench_bench::read_times_csv).transpose()?;
    let (files, not_frames) = catchbench_bench::frame_files(frames, times.as_ref(), background)?;
    let opts = TrackOptions {
        radius,
        tracker: None,
        roi_half_px: roi_px,
        seed,
    };
    let outcome = catchbench_bench::track_frames(&files, background, &opts)?;
    for s in not_frames.iter().chain(&outcome.skipped) {
        eprintln!("warning: skipped: {}", s.reason);
    }
    if outcome.rows.is_empty() {
        return Err(Failure {
            status: 2,
            error: anyhow::anyhow!(
                "no frame could be tracked: all {} frames were skipped",
                files.len()
            ),
        });
    }
    let path = catchbench_bench::write_detections(out, &outcome.rows)?;
    let detected = outcome
        .rows
        .iter()
        .filter(|r| r.detection.is_some())
        .count();
    let bits = outcome
        .source_bits
        .iter()
        .map(|b| match b {
            8 => "8-bit".to_owned(),
            b => format!("{b}-bit (scaled to 8 bits for the tracker)"),
        })
        .collect::<Vec<_>>()
        .join(" and ");
    eprintln!(
        "{} frames tracked ({detected} with the ball), {} skipped; frames read as {bits}; \
         tracker {:.3} ms per frame",
        outcome.rows.len(),
        outcome.skipped.len() + not_frames.len(),
        1e3 * outcome.detect_s / outcome.rows.len() as f64
    );
    println!("{}", path.display());
    Ok(())
}

fn bad_flag(flag: &str, e: impl std::fmt::Display) -> Failure {
    Failure {
        status: 2,
        error: anyhow::anyhow!("{flag}: {e}"),
    }
}

/// The `--require` conditions, checked before the study runs: each parses, and an
/// estimator it names is one of the study's.
fn requirements(
    texts: &[String],
    estimators: &[String],
) -> Result<Vec<catchbench_study::Requirement>, Failure> {
    texts
        .iter()
        .map(|t| {
            let r =
                catchbench_study::Requirement::parse(t).map_err(|e| bad_flag("--require", e))?;
            match &r.estimator {
                Some(e) if !estimators.contains(e) => Err(bad_flag(
                    "--require",
                    format!(
                        "`{t}`: estimator `{e}` is not in the study (--estimators {})",
                        estimators.join(",")
                    ),
                )),
                _ => Ok(r),
            }
        })
        .collect()
}

/// Prints each judgement on stderr; exit status 4 naming the failed conditions.
fn enforce(
    reqs: &[catchbench_study::Requirement],
    summary: &catchbench_study::Summary,
) -> Result<(), Failure> {
    let judged = catchbench_study::judge(reqs, &summary.groups);
    for j in &judged {
        eprintln!("require: {j}");
    }
    let failed: Vec<String> = judged
        .iter()
        .filter(|j| !j.passed)
        .map(|j| format!("{} for {}", j.requirement, j.estimator))
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure {
            status: 4,
            error: anyhow::anyhow!(
                "{} of {} requirements failed: {}",
                failed.len(),
                judged.len(),
                failed.join("; ")
            ),
        })
    }
}

/// Study errors that are bad input (exit 2): a flag, or a study folder, study.json or
/// throws.csv that does not fit (the message names the file, and the line where
/// there is one).
fn study_input_error(e: &catchbench_study::StudyError) -> bool {
    use catchbench_study::StudyError as E;
    matches!(
        e,
        E::BadSweep { .. }
            | E::BadFit { .. }
            | E::BadShard { .. }
            | E::BadCsv { .. }
            | E::Json { .. }
            | E::OutputExists { .. }
            | E::ResumeMismatch { .. }
            | E::ShardMismatch { .. }
    )
}

/// Which code and which GPU adapter make this run's results.
fn provenance(ctx: &GpuContext) -> catchbench_study::Provenance {
    catchbench_study::Provenance {
        git_commit: env!("CATCHBENCH_GIT_COMMIT").to_owned(),
        git_dirty: env!("CATCHBENCH_GIT_DIRTY") == "true",
        rustc: env!("CATCHBENCH_RUSTC_VERSION").to_owned(),
        adapter: ctx.info.name.clone(),
        backend: ctx.backend_name(),
        driver: ctx.driver(),
    }
}

/// An error and its causes as one line, each cause once: many errors here already
/// print their cause in their own message.
fn one_line(e: &anyhow::Error) -> String {
    let mut s = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if !s.contains(&c) {
            if !s.is_empty() {
                s.push_str(": ");
            }
            s.push_str(&c);
        }
    }
    s
}

/// `catchbench study`; returns the throw units this run ran (not those resumed).
fn study(a: StudyArgs) -> Result<u64, Failure> {
    use catchbench_study as st;
    if a.throws == 0 {
        return Err(bad_flag("--throws", "must be at least 1"));
    }
    let known = catchbench_bench::EstimatorRegistry::builtin();
    for e in &a.estimators {
        if !known.contains(e) {
            return Err(bad_flag(
                "--estimators",
                format!(
                    "unknown estimator `{e}` (known: {})",
                    known.names().join(", ")
                ),
            ));
        }
    }
    if !(a.progress_every.is_finite() && a.progress_every >= 0.0) {
        return Err(bad_flag(
            "--progress-every",
            format!("{}: must be a time >= 0 s", a.progress_every),
        ));
    }
    let reqs = requirements(&a.require, &a.estimators)?;
    if a.rerun_misses.is_some() {
        needs_rerun("--rerun-misses")?;
        if a.keep_misses == 0 {
            return Err(bad_flag(
                "--rerun-misses",
                "needs --keep-misses N: the misses it records",
            ));
        }
    }
    let sweeps = a
        .sweep
        .iter()
        .map(|f| st::parse_sweep(f))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Failure {
            status: 2,
            error: e.into(),
        })?;
    let points = st::sweep_points(&sweeps).map_err(|e| Failure {
        status: 2,
        error: e.into(),
    })?;
    let shard = match &a.shard {
        Some(s) => st::Shard::parse(s).map_err(|e| Failure {
            status: 2,
            error: e.into(),
        })?,
        None => st::Shard::WHOLE,
    };
    let overrides: Vec<Override> = a
        .scene
        .set
        .iter()
        .map(|s| parse_override(s))
        .collect::<Result<_, _>>()?;
    let ctx = GpuContext::new_blocking(backend(a.backend.as_deref())?)?;
    let provenance = provenance(&ctx);
    let saved = a.out.join(catchbench_bench::MEASUREMENTS_FILE);
    if a.resume && !a.save_measurements && saved.exists() {
        return Err(bad_flag(
            "--save-measurements",
            format!(
                "{} was begun with it ({} exists): give it again to resume",
                a.out.display(),
                saved.display()
            ),
        ));
    }
    let runner = catchbench_bench::BenchRunner::new(
        ctx,
        &a.scene.scene,
        &overrides,
        a.scene.ideal,
        &points,
    )?;
    let runner = if a.save_measurements {
        runner.saving_measurements()
    } else {
        runner
    };
    let spec = st::StudySpec {
        seed: a.seed,
        throws: a.throws,
        sweeps,
        estimators: a.estimators.clone(),
        scene_digest: catchbench_bench::scene_digest(runner.scenes())?,
        code_version: env!("CARGO_PKG_VERSION").to_owned(),
    };
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let opts = st::RunOptions {
        threads,
        shard,
        resume: a.resume,
        provenance: provenance.clone(),
        allow_mixed: a.allow_mixed,
        progress: !a.quiet,
        progress_interval: std::time::Duration::from_secs_f64(a.progress_every),
        // With --keep-misses the report waits for the replays, its gallery.
        report: a.keep_misses == 0,
        sidecars: if a.save_measurements {
            catchbench_bench::measurement_sidecars()
        } else {
            Vec::new()
        },
        ..st::RunOptions::default()
    };
    let started = std::time::Instant::now();
    let outcome = st::run_study(&spec, &opts, &a.out, &runner)?;
    if a.save_measurements {
        catchbench_bench::write_measurement_setup(&runner, &points, &a.out)?;
    }
    let secs = started.elapsed().as_secs_f64();
    if !a.quiet {
        eprintln!(
            "{} throw units in {secs:.1} s ({:.2} units/s, {threads} threads); {} resumed",
            outcome.units_run,
            outcome.units_run as f64 / secs.max(1e-9),
            outcome.units_resumed
        );
    }
    if a.keep_misses > 0 {
        let kept = catchbench_bench::keep_misses(
            &runner,
            &a.estimators,
            &a.out,
            a.keep_misses,
            &provenance,
            a.rerun_misses.as_deref(),
        )?;
        st::report(&a.out)?;
        if !a.quiet {
            eprintln!(
                "kept {} missed throws in {}",
                kept.len(),
                a.out.join(st::MISSES_DIR).display()
            );
        }
    }
    if a.json {
        // summary.json's very text (with its format and provenance), not a second
        // serialisation of the summary.
        let path = a.out.join(st::SUMMARY_FILE);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        print!("{text}");
    } else {
        print_summary(&outcome.summary);
        println!("summary: {}", a.out.join(st::SUMMARY_FILE).display());
        println!(
            "report:  {}",
            catchbench_bench::report_index(&a.out).display()
        );
    }
    enforce(&reqs, &outcome.summary)?;
    Ok(outcome.units_run)
}

/// Refuses `flag` in a build without the cargo feature `rerun`.
fn needs_rerun(flag: &str) -> Result<(), Failure> {
    if cfg!(feature = "rerun") {
        Ok(())
    } else {
        Err(bad_flag(
            flag,
            "this catchbench was built without Rerun support: build it with \
             `cargo build --release -p catchbench --features rerun`",
        ))
    }
}

/// One line per sweep point and estimator: the numbers a person reads first.
fn print_summary(summary: &catchbench_study::Summary) {
    let pct = |r: &catchbench_study::stats::Rate| {
        format!(
            "{:5.1} % [{:4.1}, {:5.1}]",
            100.0 * r.rate,
            100.0 * r.ci95[0],
            100.0 * r.ci95[1]
        )
    };
    println!(
        "{:<6} {:<10} {:>6}  {:<22}  {:<22}  {:<22}  {:<22}  swept",
        "point", "estimator", "throws", "caught", "|dy|<=12.5 mm", "|dz|<=12.5 mm", "off by >20 mm"
    );
    for g in &summary.groups {
        let caught = catchbench_study::stats::Rate {
            count: g.caught,
            rate: g.catch_rate,
            ci95: g.catch_rate_ci95,
        };
        let swept: Vec<String> = g.swept.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!(
            "{:<6} {:<10} {:>6}  {:<22}  {:<22}  {:<22}  {:<22}  {}",
            g.sweep_point,
            g.estimator,
            g.throws,
            pct(&caught),
            pct(&g.within_12_5mm_y_rate),
            pct(&g.within_12_5mm_z_rate),
            pct(&g.over_20mm_rate),
            swept.join(" ")
        );
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", one_line(&f.error));
            ExitCode::from(f.status)
        }
    }
}
