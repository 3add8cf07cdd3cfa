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
}

/// An error with the exit status it maps to.
struct Failure {
    status: u8,
    error: anyhow::Error,
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        let error: anyhow::Error = e.into();
        let status = if error.downcast_ref::<SceneError>().is_some() {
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
