//! `catchbench report`: (re)writes the figures and index.html of a study directory.

use std::path::PathBuf;

use clap::Args;

use crate::common::Failure;

/// `catchbench report`'s flags.
#[derive(Args, Debug)]
pub(crate) struct ReportArgs {
    /// Study directory.
    dir: PathBuf,
}

/// Runs `catchbench report`.
pub(crate) fn run(args: ReportArgs) -> Result<(), Failure> {
    let ReportArgs { dir } = args;
    let index = catchbench_study::report(&dir)?;
    println!("report: {}", index.display());
    Ok(())
}
