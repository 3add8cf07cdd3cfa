//! `catchbench merge`: merge the shards of a study into one directory.

use std::path::PathBuf;

use clap::Args;

use crate::common::{Failure, print_summary};

/// `catchbench merge`'s flags.
#[derive(Args, Debug)]
pub(crate) struct MergeArgs {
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
}

/// Runs `catchbench merge`.
pub(crate) fn run(args: MergeArgs) -> Result<(), Failure> {
    let MergeArgs {
        dirs,
        out,
        allow_mixed,
    } = args;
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
    Ok(())
}
