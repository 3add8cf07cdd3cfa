//! `catchbench bench`: the throughput of each stage against a baseline in the same run.

use std::path::PathBuf;

use anyhow::Context as _;
use catchbench_render::GpuContext;
use clap::Args;

use crate::common::{CacheArgs, Failure, SceneArgs, backend, load};

/// `catchbench bench`'s flags.
#[derive(Args, Debug)]
pub(crate) struct BenchArgs {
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
}

/// Runs `catchbench bench`.
pub(crate) fn run(args: BenchArgs) -> Result<(), Failure> {
    args.cache.configure();
    let BenchArgs {
        scene,
        scale,
        json,
        backend: backend_flag,
        ..
    } = args;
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
    Ok(())
}
