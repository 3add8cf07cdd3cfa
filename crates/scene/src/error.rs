//! What goes wrong loading a scene, and where: [`SceneError`], its [`SceneIssue`]s and
//! their [`Location`]s (a line of a scene file or of a base, a `--set` flag, the file as
//! a whole), and how they are printed.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem at one place of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneIssue {
    /// Dotted path of the field, if known.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
    /// Where: a file position, or the `--set` flag.
    pub location: Location,
}

/// Where a scene problem is.
#[derive(Clone, Debug, PartialEq)]
pub enum Location {
    /// A position in the scene file (1-based), with the offending line's text.
    File {
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based, in characters.
        column: usize,
        /// The line's text.
        text: String,
    },
    /// A position in a scene that the scene file inherits from (its `base`, or the
    /// base's base), 1-based like [`Location::File`].
    Base {
        /// The base scene file.
        path: PathBuf,
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based, in characters.
        column: usize,
        /// The line's text.
        text: String,
    },
    /// A command-line override.
    Flag {
        /// The flag's argument as written.
        raw: String,
    },
    /// The file as a whole (a field that is missing, say).
    Whole,
}

/// Errors loading a scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{path}: cannot read scene file: {source}")]
    Io {
        /// The scene file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML, has an unknown key or a wrong type, or fails validation.
    #[error("{}", render_issues(path, issues))]
    Invalid {
        /// The scene file.
        path: PathBuf,
        /// Every problem found.
        issues: Vec<SceneIssue>,
    },
    /// A `--set` argument is malformed.
    #[error("--set {flag}: {message}")]
    BadOverride {
        /// The flag's argument.
        flag: String,
        /// What is wrong.
        message: String,
    },
    /// The scene could not be written back as TOML.
    #[error("cannot serialise the scene: {message}")]
    Serialize {
        /// The cause.
        message: String,
    },
}

fn render_issues(path: &Path, issues: &[SceneIssue]) -> String {
    let mut out = String::new();
    for (i, issue) in issues.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let field = issue
            .field
            .as_deref()
            .map(|f| format!("field `{f}`: "))
            .unwrap_or_default();
        let at_line = |file: &Path, line: &usize, column: &usize, text: &str| {
            format!(
                "{}:{line}:{column}: {field}{}\n  {line:>4} | {text}\n       | {:>width$}",
                file.display(),
                issue.message,
                "^",
                width = column
            )
        };
        let _ = match &issue.location {
            Location::File { line, column, text } => fmt::write(
                &mut out,
                format_args!("{}", at_line(path, line, column, text)),
            ),
            Location::Base {
                path: base,
                line,
                column,
                text,
            } => fmt::write(
                &mut out,
                format_args!("{}", at_line(base, line, column, text)),
            ),
            Location::Flag { raw } => fmt::write(
                &mut out,
                format_args!("--set {raw}: {field}{}", issue.message),
            ),
            Location::Whole => fmt::write(
                &mut out,
                format_args!("{}: {field}{}", path.display(), issue.message),
            ),
        };
    }
    out
}
