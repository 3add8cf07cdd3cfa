//! `catchbench score`: predictions made elsewhere, scored on a study saved with
//! `--save-measurements` as the built-in estimators' are.

use std::path::PathBuf;

use clap::Args;

use crate::common::{Failure, print_summary};

/// `catchbench score`'s flags.
#[derive(Args, Debug)]
pub(crate) struct ScoreArgs {
    /// The study directory.
    dir: PathBuf,
    /// The predictions: a CSV whose header names throw, estimator, y_m and z_m
    /// (sweep_point too when the study has several); empty y_m, z_m: no estimate.
    predictions: PathBuf,
    /// Output directory (a new study directory).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `catchbench score`.
pub(crate) fn run(args: ScoreArgs) -> Result<(), Failure> {
    let ScoreArgs {
        dir,
        predictions,
        out,
    } = args;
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
    Ok(())
}
