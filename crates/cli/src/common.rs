//! What the commands share: the scene and cache flags, the error with its exit status,
//! the scene's loading, the backend flag, the build's provenance, the summary table.

use std::path::PathBuf;

use catchbench_bench::BenchError;
use catchbench_recorded::RecordedError;
use catchbench_render::{BackendChoice, GpuContext, RenderError};
use catchbench_scene::{Override, Scene, SceneError, load_scene, parse_override};
use clap::Args;

#[derive(Args, Debug, Clone)]
pub(crate) struct SceneArgs {
    /// Scene file (TOML).
    pub(crate) scene: PathBuf,
    /// Switch every stochastic source off (launch scatter, turbulence, c_w scatter,
    /// timer jitter, sensor noise); quantisation stays.
    #[arg(long)]
    pub(crate) ideal: bool,
    /// Override a scene field: --set dotted.path=value (repeatable).
    #[arg(long = "set", value_name = "K=V")]
    pub(crate) set: Vec<String>,
}

/// How a study's throws are shared out: worker threads, and the throws each runs at once.
#[derive(Args, Debug, Clone)]
pub(crate) struct WorkerArgs {
    /// Worker threads (default: available cores).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Throws each worker runs together in lockstep: at each stage of the loop one render
    /// submission holds all of them (the results do not depend on it).
    #[arg(long, value_name = "K", default_value_t = catchbench_bench::STUDY_BATCH as u32,
          value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub(crate) batch: u32,
}

/// Where camera A's checkerboard calibration is cached between processes.
#[derive(Args, Debug, Clone)]
pub(crate) struct CacheArgs {
    /// Cache camera A's checkerboard calibration in DIR (default: $CATCHBENCH_CACHE, else
    /// $XDG_CACHE_HOME/catchbench, else ~/.cache/catchbench).
    #[arg(long, value_name = "DIR", conflicts_with = "no_cache")]
    pub(crate) cache_dir: Option<PathBuf>,
    /// Calibrate again, neither reading nor writing the calibration cache.
    #[arg(long)]
    pub(crate) no_cache: bool,
}

impl CacheArgs {
    pub(crate) fn configure(&self) {
        use catchbench_bench::calib_cache::{CacheConfig, configure_calibration_cache};
        configure_calibration_cache(match (&self.cache_dir, self.no_cache) {
            (_, true) => CacheConfig::Off,
            (Some(d), false) => CacheConfig::Dir(d.clone()),
            (None, false) => CacheConfig::UserDefault,
        });
    }
}

/// An error with the exit status it maps to.
pub(crate) struct Failure {
    pub(crate) status: u8,
    pub(crate) error: anyhow::Error,
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        let error: anyhow::Error = e.into();
        Failure {
            status: exit_status(&error),
            error,
        }
    }
}

/// The exit status of an error: 2 bad input (a scene, a flag, a file that does not
/// fit), 3 no GPU adapter, 1 anything else.
fn exit_status(error: &anyhow::Error) -> u8 {
    fn of<E: ExitStatus + std::fmt::Display + std::fmt::Debug + Send + Sync + 'static>(
        error: &anyhow::Error,
    ) -> Option<u8> {
        error.downcast_ref::<E>().and_then(E::exit_status)
    }
    of::<SceneError>(error)
        .or_else(|| of::<BenchError>(error))
        .or_else(|| of::<RecordedError>(error))
        .or_else(|| of::<catchbench_study::StudyError>(error))
        .or_else(|| of::<RenderError>(error))
        .unwrap_or(1)
}

/// The exit status a stage's error maps to, where it is not the runtime failure's 1.
trait ExitStatus {
    fn exit_status(&self) -> Option<u8>;
}

impl ExitStatus for SceneError {
    fn exit_status(&self) -> Option<u8> {
        Some(2)
    }
}

impl ExitStatus for BenchError {
    fn exit_status(&self) -> Option<u8> {
        match self {
            BenchError::Render(e) => e.exit_status(),
            BenchError::Recorded(e) => e.exit_status(),
            _ => None,
        }
    }
}

impl ExitStatus for RecordedError {
    fn exit_status(&self) -> Option<u8> {
        matches!(
            self,
            RecordedError::SceneFile(_) | RecordedError::Input { .. }
        )
        .then_some(2)
    }
}

impl ExitStatus for RenderError {
    fn exit_status(&self) -> Option<u8> {
        matches!(self, RenderError::NoAdapter { .. }).then_some(3)
    }
}

/// Study errors that are bad input (exit 2): a flag, or a study folder, study.json or
/// throws.csv that does not fit (the message names the file, and the line where
/// there is one).
impl ExitStatus for catchbench_study::StudyError {
    fn exit_status(&self) -> Option<u8> {
        use catchbench_study::StudyError as E;
        matches!(
            self,
            E::BadSweep { .. }
                | E::BadFit { .. }
                | E::BadShard { .. }
                | E::BadCsv { .. }
                | E::Json { .. }
                | E::OutputExists { .. }
                | E::ResumeMismatch { .. }
                | E::ShardMismatch { .. }
        )
        .then_some(2)
    }
}

/// The `--set K=V` flags, parsed (an error names the flag).
pub(crate) fn overrides(set: &[String]) -> Result<Vec<Override>, Failure> {
    Ok(set
        .iter()
        .map(|s| parse_override(s))
        .collect::<Result<_, _>>()?)
}

pub(crate) fn load(args: &SceneArgs) -> Result<Scene, Failure> {
    let mut scene = load_scene(&args.scene, &overrides(&args.set)?)?;
    if args.ideal {
        scene.idealize();
    }
    Ok(scene)
}

pub(crate) fn backend(flag: Option<&str>) -> Result<BackendChoice, Failure> {
    Ok(match flag {
        Some(b) => BackendChoice::parse(b)
            .map_err(|e| anyhow::anyhow!("--backend {b}: {e}"))
            .map_err(|error| Failure { status: 2, error })?,
        None => BackendChoice::from_env()?,
    })
}

pub(crate) fn bad_flag(flag: &str, e: impl std::fmt::Display) -> Failure {
    Failure {
        status: 2,
        error: anyhow::anyhow!("{flag}: {e}"),
    }
}

/// Which code and which GPU adapter make this run's results.
pub(crate) fn provenance(ctx: &GpuContext) -> catchbench_study::Provenance {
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
pub(crate) fn one_line(e: &anyhow::Error) -> String {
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

/// Refuses `flag` in a build without the cargo feature `rerun`.
pub(crate) fn needs_rerun(flag: &str) -> Result<(), Failure> {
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
pub(crate) fn print_summary(summary: &catchbench_study::Summary) {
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

/// Worker threads: the flag's, else the available cores.
pub(crate) fn worker_threads(flag: Option<usize>) -> usize {
    flag.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}
