//! The one error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong in a study, a merge or a report.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A file or folder could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A JSON file could not be read or written.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: serde_json::Error,
    },
    /// A PNG could not be encoded.
    #[error("{path}: {source}")]
    Png {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: image::ImageError,
    },
    /// A `--sweep` flag does not parse.
    #[error("bad --sweep `{flag}`: {message}")]
    BadSweep {
        /// The flag's text, as given.
        flag: String,
        /// What is wrong with it.
        message: String,
    },
    /// A `--shard` flag does not parse.
    #[error("bad --shard `{flag}`: {message}")]
    BadShard {
        /// The flag's text, as given.
        flag: String,
        /// What is wrong with it.
        message: String,
    },
    /// The study's parameters are inconsistent (no estimators, zero threads, ...).
    #[error("bad study configuration: {message}")]
    BadConfig {
        /// What is wrong.
        message: String,
    },
    /// The output folder already holds a study and `--resume` was not given.
    #[error("{path} already holds a study: pass --resume to continue it, or pick another --out")]
    OutputExists {
        /// The folder.
        path: PathBuf,
    },
    /// `--resume` found a study that is not the one asked for, or rows that are not the
    /// prefix the study expects.
    #[error("cannot resume {path}: {message}")]
    ResumeMismatch {
        /// The folder (or its throws.csv).
        path: PathBuf,
        /// What differs.
        message: String,
    },
    /// `catchbench fit` cannot fit these observations with these parameters.
    #[error("cannot fit: {message}")]
    BadFit {
        /// Why.
        message: String,
    },
    /// The shards given to `merge` do not make up one study.
    #[error("cannot merge: {message}")]
    ShardMismatch {
        /// What is missing, duplicated or inconsistent.
        message: String,
    },
    /// A throws.csv does not parse.
    #[error("{path}:{line}: {message}")]
    BadCsv {
        /// The file.
        path: PathBuf,
        /// The 1-based line number.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// The throw runner failed (or panicked) on one throw.
    #[error("throw {throw} (sweep point {sweep_point}) failed: {message}")]
    Runner {
        /// The throw index.
        throw: u64,
        /// The sweep point.
        sweep_point: u32,
        /// The runner's message.
        message: String,
    },
}

/// Shorthand for mapping an `std::io::Error` onto [`StudyError::Io`] with its path.
pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::Io {
        path: path.to_owned(),
        source,
    }
}
