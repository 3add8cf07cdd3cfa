//! `catchbench`: the command-line front end.
//!
//! Exit status: 0 success, 1 runtime failure, 2 bad input (scene file or flag),
//! 3 no GPU adapter for rendering.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use catchbench_bench::{BenchError, ThrowOptions, run_throw, write_outputs};
use catchbench_render::{BackendChoice, GpuContext, RenderError, Renderer};
use catchbench_scene::{Override, Scene, SceneError, load_scene, parse_override};
use clap::{Args, Parser, Subcommand};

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

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one closed-loop throw.
    Throw {
        #[command(flatten)]
        scene: SceneArgs,
        /// Seed of the throw.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Directory for throw.json, trajectory.csv, observations.csv, gantry.csv.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the rendered frames as PNG (needs --out).
        #[arg(long)]
        frames: bool,
        /// wgpu backend: auto, vulkan or gl (default: $CATCHBENCH_WGPU_BACKEND or auto).
        #[arg(long)]
        backend: Option<String>,
    },
    /// Validate a scene and print its resolved values.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// Run a Monte Carlo study of closed-loop throws, with summary and report.
    Study {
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
        /// wgpu backend: auto, vulkan or gl.
        #[arg(long)]
        backend: Option<String>,
    },
    /// Render one camera frame of a throw at a sim time, with its ground truth as F.json.
    Render {
        #[command(flatten)]
        scene: SceneArgs,
        /// Camera (only `a` so far).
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
    /// Calibrate camera A from rendered checkerboard views (Section IV-A) and write CAMERA.toml.
    Calibrate {
        #[command(flatten)]
        scene: SceneArgs,
        /// Where to write the calibrated camera (TOML); point `cameras.a.calibration` at it.
        #[arg(long)]
        out: PathBuf,
        /// wgpu backend: auto, vulkan or gl.
        #[arg(long)]
        backend: Option<String>,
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
    },
    /// Merge the shards of a study into one directory.
    Merge {
        /// Shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// (Re)write the figures and index.html of a study directory.
    Report {
        /// Study directory.
        dir: PathBuf,
    },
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
                Some(BenchError::SceneFile(_))
            )
            || matches!(
                error.downcast_ref::<catchbench_study::StudyError>(),
                Some(
                    catchbench_study::StudyError::BadSweep { .. }
                        | catchbench_study::StudyError::BadShard { .. }
                )
            ) {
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
    match cli.command {
        Command::Study {
            scene,
            throws,
            out,
            seed,
            threads,
            sweep,
            estimators,
            shard,
            resume,
            backend,
        } => study(
            scene, throws, out, seed, threads, sweep, estimators, shard, resume, backend,
        )?,
        Command::Render {
            scene,
            camera,
            time,
            seed,
            out,
            backend: backend_flag,
        } => {
            if camera != "a" {
                return Err(bad_flag(
                    "--camera",
                    format!("`{camera}`: only camera `a` is modelled so far"),
                ));
            }
            if !time.is_finite() || time < 0.0 {
                return Err(bad_flag("--time", format!("{time}: must be a time >= 0 s")));
            }
            let s = load(&scene)?;
            let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
            let mut renderer = Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?;
            let t = catchbench_bench::render_snapshot(&s, seed, time, &mut renderer, &out)?;
            println!(
                "{}: camera a at t = {} s: object at ({:.4}, {:.4}, {:.4}) m, pixel {:?}, radius {:?} px",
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
            backend: backend_flag,
        } => {
            let s = load(&scene)?;
            let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
            let (cal, r) = catchbench_bench::calibrate_camera_a(&s, &ctx)?;
            let cam = cal
                .camera()
                .ok_or_else(|| anyhow::anyhow!("the calibration gave no world pose"))?;
            let text = format!(
                "# Camera A of {}, calibrated by `catchbench calibrate` from {} rendered checkerboard views.\n\
                 # RMS reprojection {:.4} px.\n{}",
                s.name,
                r.views,
                r.rms_px,
                toml::to_string_pretty(&cam)?
            );
            std::fs::write(&out, text).with_context(|| format!("writing {}", out.display()))?;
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
            eprintln!("wrote {}", out.display());
        }
        Command::Range {
            scene,
            throws,
            seed,
            out,
        } => {
            if throws == 0 {
                return Err(bad_flag("--throws", "must be at least 1"));
            }
            let s = load(&scene)?;
            let started = std::time::Instant::now();
            let (passages, summary) = catchbench_bench::range_experiment(&s, throws, seed)?;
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
        } => {
            if throws == 0 {
                return Err(bad_flag("--throws", "must be at least 1"));
            }
            if catchbench_bench::estimator_kind(&estimator).is_none() {
                return Err(bad_flag(
                    "--estimator",
                    format!("unknown estimator `{estimator}` (known: paper, lsq, ekf)"),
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
            println!("budget: {}", out.join("budget.json").display());
        }
        Command::Merge { dirs, out } => {
            let summary = catchbench_study::merge(&dirs, &out, true)?;
            print_summary(&summary);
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
            print!("{}", s.to_toml()?);
            eprintln!("{}: ok", scene.scene.display());
        }
        Command::Throw {
            scene,
            seed,
            out,
            frames,
            backend: backend_flag,
        } => {
            let s = load(&scene)?;
            if frames && out.is_none() {
                return Err(Failure {
                    status: 2,
                    error: anyhow::anyhow!("--frames needs --out DIR"),
                });
            }
            let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
            let mut renderer = Renderer::new(&ctx, &catchbench_bench::render_geometry(&s))?;
            let outcome = run_throw(
                &s,
                seed,
                &mut renderer,
                ThrowOptions {
                    keep_frames: frames,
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
            if let Some(dir) = out {
                write_outputs(&outcome, &dir)
                    .with_context(|| format!("writing {}", dir.display()))?;
                eprintln!("wrote {}", dir.display());
            }
        }
    }
    Ok(())
}

fn bad_flag(flag: &str, e: impl std::fmt::Display) -> Failure {
    Failure {
        status: 2,
        error: anyhow::anyhow!("{flag}: {e}"),
    }
}

#[allow(clippy::too_many_arguments)]
fn study(
    scene: SceneArgs,
    throws: u64,
    out: PathBuf,
    seed: u64,
    threads: Option<usize>,
    sweep: Vec<String>,
    estimators: Vec<String>,
    shard: Option<String>,
    resume: bool,
    backend_flag: Option<String>,
) -> Result<(), Failure> {
    use catchbench_study as st;
    if throws == 0 {
        return Err(bad_flag("--throws", "must be at least 1"));
    }
    for e in &estimators {
        if catchbench_bench::estimator_kind(e).is_none() {
            return Err(bad_flag(
                "--estimators",
                format!("unknown estimator `{e}` (known: paper, lsq, ekf)"),
            ));
        }
    }
    let sweeps = sweep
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
    let shard = match shard {
        Some(s) => st::Shard::parse(&s).map_err(|e| Failure {
            status: 2,
            error: e.into(),
        })?,
        None => st::Shard::WHOLE,
    };
    let overrides: Vec<Override> = scene
        .set
        .iter()
        .map(|s| parse_override(s))
        .collect::<Result<_, _>>()?;
    let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
    let runner =
        catchbench_bench::BenchRunner::new(ctx, &scene.scene, &overrides, scene.ideal, &points)?;
    let spec = st::StudySpec {
        seed,
        throws,
        sweeps,
        estimators,
        scene_digest: catchbench_bench::scene_digest(runner.scenes())?,
        code_version: env!("CARGO_PKG_VERSION").to_owned(),
    };
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let opts = st::RunOptions {
        threads,
        shard,
        resume,
        ..st::RunOptions::default()
    };
    let started = std::time::Instant::now();
    let outcome = st::run_study(&spec, &opts, &out, &runner)?;
    let secs = started.elapsed().as_secs_f64();
    eprintln!(
        "{} throw units in {secs:.1} s ({:.2} units/s, {threads} threads); {} resumed",
        outcome.units_run,
        outcome.units_run as f64 / secs.max(1e-9),
        outcome.units_resumed
    );
    print_summary(&outcome.summary);
    println!(
        "summary: {}",
        out.join(catchbench_study::SUMMARY_FILE).display()
    );
    println!(
        "report:  {}",
        catchbench_bench::report_index(&out).display()
    );
    Ok(())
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
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.status)
        }
    }
}
