//! Monte Carlo studies of catchbench: many closed-loop throws, deterministic for any
//! thread count, shard split or resume, streamed to `throws.csv` in throw order and
//! turned into `summary.json` and a report (figures as PNG and SVG, and `index.html`).
//!
//! The crate knows nothing of how a throw is run: the caller passes a [`ThrowRunner`],
//! which makes one [`ThrowWorker`] per worker thread (see [`engine`] for threads,
//! ordering, durability and resume).
//!
//! A study folder holds:
//! - `study.json` ([`StudyManifest`]): seed, throws, shard, sweeps, estimators, scene
//!   digest, code version, and the [`Provenance`] of its rows (git commit and dirty flag,
//!   rustc, the wgpu adapter, backend and driver);
//! - `throws.csv`: one row per throw × sweep point × estimator ([`ThrowRow`]);
//! - `throws.parquet` (cargo feature `parquet`): the same rows, typed, written from
//!   throws.csv when the study, merge or report finishes;
//! - `summary.json` ([`Summary`]), computed from throws.csv, with study.json's format
//!   and provenance;
//! - `report/`: `index.html` and the figures.

mod csvio;
pub mod engine;
mod error;
mod extend;
pub mod fit;
mod manifest;
mod merge;
#[cfg(feature = "parquet")]
mod parquet_out;
#[cfg(feature = "parquet")]
pub mod parquet_table;
mod provenance;
pub mod report;
pub mod require;
mod row;
mod seed;
mod sidecar;
pub mod stats;
mod sweep;
pub mod table;

pub use csvio::THROWS_FILE;
pub use engine::{
    FnRunner, PROGRESS_LINE_EVERY, RunOptions, StudyOutcome, ThrowFn, ThrowRunner, ThrowWorker,
    Unit, UnitOutput, run_study,
};
pub use error::StudyError;
pub use extend::with_estimators;
pub use manifest::{FORMAT_VERSION, MANIFEST_FILE, StudyManifest, StudySpec};
pub use merge::{MergeOptions, merge, merge_with};
/// The parquet crate, for readers of `throws.parquet` (tests, tools).
#[cfg(feature = "parquet")]
pub use parquet;
#[cfg(feature = "parquet")]
pub use parquet_out::{PARQUET_FILE, write_throws_parquet};
pub use provenance::{Provenance, UNKNOWN};
pub use report::{
    MISSES_DIR, SUMMARY_FILE, ThrowFigure, first_missed, miss_dir_name, report, summarize_dir,
    write_passage_scatter, write_throw_figure,
};
pub use require::{Judgement, Requirement, judge};
pub use row::{COLUMNS, CSV_COLUMNS, Column, ColumnKind, ColumnValue, ThrowRow, csv_header};
pub use seed::{Stream, stream, throw_seed};
pub use stats::{
    FleetSpread, FleetSummary, GroupSummary, INSTALLATION_KEY, ScoredAgainst, Summary,
    scored_error_m, summarize, wilson_interval,
};
pub use sweep::{Shard, Sweep, SweepPoint, parse_sweep, sweep_points};
