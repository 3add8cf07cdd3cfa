//! `catchbench budget`: the error budget, how many catches each noise source costs, with
//! paired confidence intervals.

use std::path::PathBuf;

use catchbench_render::GpuContext;
use clap::Args;

use crate::common::{CacheArgs, Failure, WorkerArgs, backend, bad_flag, overrides, worker_threads};

/// `catchbench budget`'s flags.
#[derive(Args, Debug)]
pub(crate) struct BudgetArgs {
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
    #[command(flatten)]
    workers: WorkerArgs,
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
}

/// Runs `catchbench budget`.
pub(crate) fn run(args: BudgetArgs) -> Result<(), Failure> {
    args.cache.configure();
    let BudgetArgs {
        scene,
        throws,
        set,
        seed,
        workers,
        estimator,
        out,
        backend: backend_flag,
        ..
    } = args;
    if throws == 0 {
        return Err(bad_flag("--throws", "must be at least 1"));
    }
    let known = catchbench_recorded::registry::EstimatorRegistry::builtin();
    if !known.contains(&estimator) {
        return Err(bad_flag(
            "--estimator",
            format!(
                "unknown estimator `{estimator}` (known: {})",
                known.names().join(", ")
            ),
        ));
    }
    let overrides = overrides(&set)?;
    let ctx = GpuContext::new_blocking(backend(backend_flag.as_deref())?)?;
    let workers = catchbench_study::RunOptions {
        threads: worker_threads(workers.threads),
        batch: workers.batch as usize,
        ..catchbench_study::RunOptions::default()
    };
    let b = catchbench_bench::run_budget(
        &ctx, &scene, &overrides, throws, seed, &workers, &estimator, &out,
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
    Ok(())
}
