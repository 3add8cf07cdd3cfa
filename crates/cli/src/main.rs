//! `catchbench`: the command-line front end. Its exit statuses are [`EXIT_STATUS`]
//! (`--help` shows them); docs/cli.md is this command line as `help-markdown` prints it.

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

mod bench;
mod budget;
mod calibrate;
mod check;
mod common;
mod fit;
mod help_markdown;
mod merge;
mod range;
mod render;
mod report;
mod score;
mod study;
mod throw;
mod track;

use common::{Failure, one_line};

/// What each exit status means, for every command.
const EXIT_STATUS: &str = "Exit status:
- 0: success.
- 1: a failure at run time.
- 2: bad input: a scene file, `CAMERA.toml`, a `--times` CSV, `fit`'s `OBS.toml` or a \
flag (the message names the file, line, column and field, or the flag); a `fit` whose \
parameters cannot move a fitted observation; or a study folder that `--resume` or \
`merge` cannot take: a study.json or throws.csv that does not parse or does not fit, \
another study, shard, commit or adapter (the message names the file and line).
- 3: no GPU adapter, neither Vulkan nor OpenGL (the message says what to install).
- 4: a `study --require` condition failed (the message names it; the study's files are \
written).";

#[derive(Parser, Debug)]
#[command(
    name = "catchbench",
    version,
    about = "Test bench for transport by throwing: throw, see, predict, catch.",
    after_long_help = EXIT_STATUS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The commands, each in a module of its own: its flags (`XArgs`) and its `run`.
#[derive(Subcommand, Debug)]
enum Command {
    /// Run one closed-loop throw.
    Throw(throw::ThrowArgs),
    /// Validate a scene and print its resolved values.
    Check(check::CheckArgs),
    /// Run a Monte Carlo study of closed-loop throws, with summary and report.
    Study(study::StudyArgs),
    /// Fit scene parameters to what a real set-up measured: a grid study on common
    /// random numbers, the binomial likelihood of the observed counts, profile
    /// intervals, the held-out checks; writes the fitted scene (docs/fit.md).
    Fit(fit::FitArgs),
    /// Render one camera frame of a throw at a sim time, with its ground truth as F.json.
    Render(render::RenderArgs),
    /// Calibrate camera A from rendered checkerboard views (Section IV-A), or any camera
    /// from your photographs of a board (--images), and write CAMERA.toml, OpenCV's YAML
    /// or ROS's camera_info.
    Calibrate(calibrate::CalibrateArgs),
    /// Track the ball in recorded frames (PNG or PGM, 8- or 16-bit grey) against a background
    /// frame, and write DIR/detections.csv (frame,t_s,detected,u_px,v_px,confidence).
    ///
    /// A frame that is unreadable, truncated or not the background's size is reported on
    /// stderr by name and skipped; the exit status is 0 as long as one frame was tracked,
    /// 2 when none could be (or the background, the camera or a time is unusable).
    Track(track::TrackArgs),
    /// The range experiment (Section II): N throws through the gate, no catching.
    Range(range::RangeArgs),
    /// Measure the throughput of each stage against a baseline in the same run.
    Bench(bench::BenchArgs),
    /// The error budget: how many catches each noise source costs, with paired CIs.
    Budget(budget::BudgetArgs),
    /// Merge the shards of a study into one directory.
    Merge(merge::MergeArgs),
    /// Score predictions made elsewhere on a study saved with --save-measurements:
    /// the study's rows with theirs, judged as the built-in estimators' are, into --out
    /// (throws.csv, summary.json, the report).
    Score(score::ScoreArgs),
    /// (Re)write the figures and index.html of a study directory.
    Report(report::ReportArgs),
    /// Print this command line as Markdown: docs/cli.md (tests/cli_doc.rs compares them).
    #[command(hide = true)]
    HelpMarkdown,
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Throw(a) => throw::run(a),
        Command::Check(a) => check::run(a),
        Command::Study(a) => study::run(a).map(|_| ()),
        Command::Fit(a) => fit::fit(a),
        Command::Render(a) => render::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Track(a) => track::run(a),
        Command::Range(a) => range::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Budget(a) => budget::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Score(a) => score::run(a),
        Command::Report(a) => report::run(a),
        Command::HelpMarkdown => {
            print!("{}", help_markdown::markdown(Cli::command()));
            Ok(())
        }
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
