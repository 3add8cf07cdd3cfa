//! `catchbench study`: a Monte Carlo study of closed-loop throws, with its summary, its
//! report and its `--require` conditions.

use std::path::PathBuf;

use anyhow::Context as _;
use catchbench_render::GpuContext;
use clap::Args;

use crate::common::{
    CacheArgs, Failure, SceneArgs, WorkerArgs, backend, bad_flag, needs_rerun, overrides,
    print_summary, provenance, worker_threads,
};

/// `catchbench study`'s flags.
#[derive(Args, Debug)]
pub(crate) struct StudyArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    /// Throws in the study (all shards together).
    #[arg(long)]
    pub(crate) throws: u64,
    /// Output directory.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Study seed; throw i uses a seed derived from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    #[command(flatten)]
    pub(crate) workers: WorkerArgs,
    /// Sweep a field: k=v1,v2,... or k=a:b:step (repeatable: cartesian product).
    #[arg(long = "sweep", value_name = "K=VALUES")]
    pub(crate) sweep: Vec<String>,
    /// Run N installations of the scene's fleet ([fleet]: per-installation quantities
    /// drawn once per installation), each with the same --throws throws: a sweep of
    /// `installation` over 0..N (the last sweep); summary.json gives the spread across them.
    #[arg(long, value_name = "N")]
    pub(crate) installations: Option<u32>,
    /// Estimators to evaluate on the same throws, comma-separated (paper, lsq, ekf).
    #[arg(long, value_delimiter = ',', default_value = "paper")]
    pub(crate) estimators: Vec<String>,
    /// Run only shard K of N (throws i with i % N == K).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    /// Continue a killed run in --out.
    #[arg(long)]
    pub(crate) resume: bool,
    /// With --resume: continue a study begun by another commit or on another GPU
    /// adapter (refused otherwise); study.json records it.
    #[arg(long, requires = "resume")]
    pub(crate) allow_mixed: bool,
    /// wgpu backend: auto, vulkan or gl.
    #[arg(long)]
    pub(crate) backend: Option<String>,
    #[command(flatten)]
    pub(crate) cache: CacheArgs,
    /// No progress on stderr (neither the bar on a terminal nor the plain lines off one).
    #[arg(long)]
    pub(crate) quiet: bool,
    /// Print the summary (summary.json's text) on stdout instead of the table.
    #[arg(long)]
    pub(crate) json: bool,
    /// Off a terminal, print the plain progress line every S seconds.
    #[arg(long, value_name = "S", default_value_t = catchbench_study::PROGRESS_LINE_EVERY.as_secs_f64())]
    pub(crate) progress_every: f64,
    /// Require a rate of the summary, judged on its 95 % Wilson bound that makes it
    /// hardest to pass: [ESTIMATOR:]METRIC(>=|>|<=|<)RATE, METRIC one of catch_rate,
    /// catch_rate_in_reach, within_y, within_z, within_both, over_20mm; RATE in [0, 1]
    /// or a percentage (repeatable). Exit status 4 when one fails.
    #[arg(long = "require", value_name = "COND")]
    pub(crate) require: Vec<String>,
    /// Replay the first N throws (in study order) that an estimator missed and write
    /// their throw.png, throw.gif and files into DIR/misses/, shown in the report.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub(crate) keep_misses: usize,
    /// Write what the estimators saw, per throw, and the truth into DIR/measurements/
    /// (measurements.jsonl, truth.jsonl, setup.json with the calibrated camera, the
    /// resolved scenes), for `catchbench score`.
    #[arg(long)]
    pub(crate) save_measurements: bool,
    /// With --keep-misses N: also write each kept miss's Rerun recording into DIR
    /// (throw_TTTTTT_pP.rrd). Needs the cargo feature `rerun`.
    #[arg(long, value_name = "DIR")]
    pub(crate) rerun_misses: Option<PathBuf>,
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

/// `--installations N`: the sweep of `installation` over 0..N, refused where it would
/// run N copies of one cell (no `[fleet]`) or sweeps the key twice.
fn installation_sweep(
    n: u32,
    sweeps: &[catchbench_study::Sweep],
    scene: &crate::common::SceneArgs,
) -> Result<catchbench_study::Sweep, Failure> {
    let key = catchbench_study::INSTALLATION_KEY;
    if n == 0 {
        return Err(bad_flag("--installations", "must be at least 1"));
    }
    if sweeps.iter().any(|s| s.key == key) {
        return Err(bad_flag(
            "--installations",
            format!("--sweep {key}=... sweeps the installations already"),
        ));
    }
    let base = catchbench_scene::load_scene(&scene.scene, &overrides(&scene.set)?)?;
    if base.fleet.as_ref().is_none_or(|f| f.spread_sd.is_empty()) {
        return Err(bad_flag(
            "--installations",
            format!(
                "{} declares no per-installation quantity ([fleet] spread_sd), so every \
                 installation would be the same cell",
                scene.scene.display()
            ),
        ));
    }
    Ok(catchbench_study::Sweep {
        key: key.to_owned(),
        values: (0..n).map(|k| k.to_string()).collect(),
    })
}

/// `catchbench study`; returns the throw units this run ran (not those resumed).
pub(crate) fn run(a: StudyArgs) -> Result<u64, Failure> {
    a.cache.configure();
    use catchbench_study as st;
    let reqs = check_flags(&a)?;
    let (sweeps, points, shard) = sweeps_and_shard(&a)?;
    let overrides = overrides(&a.scene.set)?;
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
    let opts = run_options(&a, shard, &provenance);
    let started = std::time::Instant::now();
    let outcome = st::run_study(&spec, &opts, &a.out, &runner)?;
    if a.save_measurements {
        catchbench_bench::write_measurement_setup(&runner, &points, &a.out)?;
    }
    let secs = started.elapsed().as_secs_f64();
    if !a.quiet {
        eprintln!(
            "{} throw units in {secs:.1} s ({:.2} units/s, {} threads); {} resumed",
            outcome.units_run,
            outcome.units_run as f64 / secs.max(1e-9),
            opts.threads,
            outcome.units_resumed
        );
    }
    if a.keep_misses > 0 {
        keep_misses(&a, &runner, &provenance)?;
    }
    print_outcome(&a, &outcome.summary)?;
    enforce(&reqs, &outcome.summary)?;
    Ok(outcome.units_run)
}

/// The flags checked before anything runs: throws, estimators, the progress interval,
/// `--rerun-misses`; returns the `--require` conditions.
fn check_flags(a: &StudyArgs) -> Result<Vec<catchbench_study::Requirement>, Failure> {
    if a.throws == 0 {
        return Err(bad_flag("--throws", "must be at least 1"));
    }
    let known = catchbench_recorded::registry::EstimatorRegistry::builtin();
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
    Ok(reqs)
}

/// The sweeps (`--sweep`, then `--installations`), their points and the shard.
fn sweeps_and_shard(
    a: &StudyArgs,
) -> Result<
    (
        Vec<catchbench_study::Sweep>,
        Vec<catchbench_study::SweepPoint>,
        catchbench_study::Shard,
    ),
    Failure,
> {
    use catchbench_study as st;
    let mut sweeps = a
        .sweep
        .iter()
        .map(|f| st::parse_sweep(f))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Failure {
            status: 2,
            error: e.into(),
        })?;
    if let Some(n) = a.installations {
        sweeps.push(installation_sweep(n, &sweeps, &a.scene)?);
    }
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
    Ok((sweeps, points, shard))
}

/// How the engine runs the study: threads, batches, shard, resume, progress, the
/// report and the sidecars.
fn run_options(
    a: &StudyArgs,
    shard: catchbench_study::Shard,
    provenance: &catchbench_study::Provenance,
) -> catchbench_study::RunOptions {
    catchbench_study::RunOptions {
        threads: worker_threads(a.workers.threads),
        batch: a.workers.batch as usize,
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
        ..catchbench_study::RunOptions::default()
    }
}

/// `--keep-misses N`: replays the first missed throws into DIR/misses/, then writes the
/// report with their gallery.
fn keep_misses(
    a: &StudyArgs,
    runner: &catchbench_bench::BenchRunner,
    provenance: &catchbench_study::Provenance,
) -> Result<(), Failure> {
    use catchbench_study as st;
    let kept = catchbench_bench::keep_misses(
        runner,
        &a.estimators,
        &a.out,
        a.keep_misses,
        provenance,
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
    Ok(())
}

/// The summary on stdout: summary.json's text with `--json`, else the table and where
/// the summary and the report are.
fn print_outcome(a: &StudyArgs, summary: &catchbench_study::Summary) -> Result<(), Failure> {
    use catchbench_study as st;
    if a.json {
        // summary.json's very text (with its format and provenance), not a second
        // serialisation of the summary.
        let path = a.out.join(st::SUMMARY_FILE);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        print!("{text}");
    } else {
        print_summary(summary);
        println!("summary: {}", a.out.join(st::SUMMARY_FILE).display());
        println!(
            "report:  {}",
            catchbench_bench::report_index(&a.out).display()
        );
    }
    Ok(())
}
