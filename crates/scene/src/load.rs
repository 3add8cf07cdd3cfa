//! Strict loading with positions: file syntax and type errors come from `toml` with
//! their byte span; validation errors carry a dotted path that is looked up in the
//! file's spanned tree. Values set on the command line are blamed on their flag.

use std::fmt;
use std::path::{Path, PathBuf};

use toml::de::{DeTable, DeValue};

use crate::Scene;

/// One `--set dotted.path=value` override.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// Dotted field path, e.g. `cameras.a.fps`.
    pub path: String,
    /// The value, parsed as TOML (a bare word that is not TOML becomes a string).
    pub value: toml::Value,
    /// The flag as the user wrote it, for error messages.
    pub raw: String,
    /// Where a scene that inherits (`base`) set the value; none: the flag `raw`.
    pub origin: Option<Location>,
}

impl Override {
    /// Where the value was set: its line in a scene file, else its flag.
    pub fn location(&self) -> Location {
        self.origin.clone().unwrap_or_else(|| Location::Flag {
            raw: self.raw.clone(),
        })
    }
}

/// Parses the argument of `--set` (`dotted.path=value`).
pub fn parse_override(raw: &str) -> Result<Override, SceneError> {
    let bad = |message: &str| SceneError::BadOverride {
        flag: raw.to_owned(),
        message: message.to_owned(),
    };
    let (path, value) = raw
        .split_once('=')
        .ok_or_else(|| bad("expected dotted.path=value"))?;
    let path = path.trim();
    if path.is_empty() || path.split('.').any(|k| k.trim().is_empty()) {
        return Err(bad("the field path is empty or has an empty segment"));
    }
    let value = value.trim();
    let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_owned()));
    Ok(Override {
        path: path.to_owned(),
        value: parsed,
        raw: raw.to_owned(),
        origin: None,
    })
}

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

/// Loads, overrides and validates a scene file.
pub fn load_scene(path: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
    let bytes = std::fs::read(path).map_err(|source| SceneError::Io {
        path: path.to_owned(),
        source,
    })?;
    let text = scene_text(&bytes, path)?;
    load_scene_str(text, path, overrides)
}

/// The file's bytes as text; invalid UTF-8 is an issue at the first bad byte's line and
/// column (counted in the characters before it), with that line's valid beginning.
pub(crate) fn scene_text<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str, SceneError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = e.valid_up_to();
        // The prefix is valid UTF-8 by construction; the bad line's text is shown up to
        // the bad byte, so position() sees the right line.
        let before = std::str::from_utf8(&bytes[..good]).unwrap_or_default();
        let line_end = bytes[good..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| good + i);
        let bad: Vec<String> = bytes[good..line_end.min(good + 4)]
            .iter()
            .take(e.error_len().unwrap_or(line_end - good).max(1))
            .map(|b| format!("0x{b:02x}"))
            .collect();
        SceneError::Invalid {
            path: path.to_owned(),
            issues: vec![SceneIssue {
                field: None,
                message: format!(
                    "the file is not valid UTF-8: byte {} ({}) cannot start or continue a character",
                    good,
                    bad.join(" ")
                ),
                location: position(before, good),
            }],
        }
    })
}

/// Loads, overrides and validates a scene from text; `path` is used in messages.
pub fn load_scene_str(
    text: &str,
    path: &Path,
    overrides: &[Override],
) -> Result<Scene, SceneError> {
    let invalid = |issues| SceneError::Invalid {
        path: path.to_owned(),
        issues,
    };
    // 0. The chain of `base` files, from the whole scene at its end to this file.
    let crate::inherit::Chain { root, layers } = crate::inherit::base_chain(text, path)?;
    let root_text = root.text.as_str();
    // 1. The whole scene alone: syntax, unknown keys and types, with its positions.
    let (tree, mut scene) = parse_file::<Scene>(root_text, &root.path)?;
    // 2. Each inheriting file's values, then each flag, in turn, so that an error names
    //    the line or the flag that caused it.
    let mut all = Vec::new();
    for layer in &layers {
        all.extend(crate::inherit::layer_values(layer, path)?);
    }
    all.extend_from_slice(overrides);
    let mut table: Option<toml::Table> = None;
    let mut apply = |scene: &mut Scene, values: &[Override]| -> Result<(), SceneError> {
        if values.is_empty() {
            return Ok(());
        }
        let table = match &mut table {
            Some(t) => t,
            None => table.insert(
                toml::from_str(root_text)
                    .map_err(|e| invalid(vec![file_issue(root_text, None, &e)]))?,
            ),
        };
        for o in values {
            let blame = |message| {
                invalid(vec![SceneIssue {
                    field: Some(o.path.clone()),
                    message,
                    location: o.location(),
                }])
            };
            set_path(table, &o.path, o.value.clone()).map_err(blame)?;
            *scene = Scene::deserialize_from(table).map_err(blame)?;
        }
        Ok(())
    };
    apply(&mut scene, &all)?;
    // 2b. The installation's draws (`[fleet]`), applied like flags after all the values
    //     they draw about.
    let drawn = crate::fleet::installation_overrides(&scene).map_err(|(field, message)| {
        invalid(vec![SceneIssue {
            field: Some(field),
            message,
            location: Location::Whole,
        }])
    })?;
    apply(&mut scene, &drawn)?;
    if !drawn.is_empty()
        && let Some(f) = scene.fleet.as_mut()
    {
        f.resolved_installation = Some(scene.installation);
    }
    all.extend(drawn);
    // 3. Physical ranges and geometry.
    let source = Source {
        text: root_text,
        path: &root.path,
        tree: &tree,
        scene_path: path,
    };
    range_issues(&source, &all, crate::validate::validate(&scene))?;
    Ok(scene)
}

/// The file that positions are looked up in: the whole scene at the end of the `base`
/// chain (the scene file itself when it has no `base`).
struct Source<'s, 'a> {
    text: &'s str,
    path: &'s Path,
    tree: &'s toml::Spanned<DeTable<'a>>,
    /// The scene file named by the user, whose positions are [`Location::File`].
    scene_path: &'s Path,
}

impl Source<'_, '_> {
    fn position(&self, offset: usize) -> Location {
        in_file(self.path, self.scene_path, self.text, offset)
    }
}

/// The position of `offset` in `text`: a [`Location::File`] in the scene file itself,
/// a [`Location::Base`] in a file it inherits from.
pub(crate) fn in_file(file: &Path, scene_path: &Path, text: &str, offset: usize) -> Location {
    match position(text, offset) {
        Location::File { line, column, text } if file != scene_path => Location::Base {
            path: file.to_owned(),
            line,
            column,
            text,
        },
        other => other,
    }
}

/// The file alone, parsed into its spanned tree (for positions) and into `T`: syntax,
/// unknown keys and wrong types are issues at the file's line and column, with the field.
fn parse_file<'a, T: serde::de::DeserializeOwned>(
    text: &'a str,
    path: &Path,
) -> Result<(toml::Spanned<DeTable<'a>>, T), SceneError> {
    let invalid = |issue| SceneError::Invalid {
        path: path.to_owned(),
        issues: vec![issue],
    };
    let tree = DeTable::parse(text).map_err(|e| {
        let field = e.span().and_then(|s| syntax_context(text, s.start));
        invalid(file_issue(text, field, &e))
    })?;
    let value = toml::from_str(text).map_err(|e| {
        let field = e
            .span()
            .and_then(|s| path_at_span(tree.get_ref(), s.start))
            .or_else(|| missing_field(e.message()));
        invalid(file_issue(text, field, &e))
    })?;
    Ok((tree, value))
}

/// The validation's `(field, message)` problems as issues located in the file (or on
/// the flag that set the field); none is `Ok`.
fn range_issues(
    source: &Source<'_, '_>,
    overrides: &[Override],
    problems: Vec<(String, String)>,
) -> Result<(), SceneError> {
    if problems.is_empty() {
        return Ok(());
    }
    Err(SceneError::Invalid {
        path: source.scene_path.to_owned(),
        issues: problems
            .into_iter()
            .map(|(field, message)| locate(source, overrides, field, message))
            .collect(),
    })
}

/// Reads a camera (intrinsics and world pose, as `catchbench calibrate` writes it in
/// `CAMERA.toml`) from `bytes`, with the scene's strictness: syntax, type and range
/// problems name `path`, the line, the column and the field.
pub fn load_camera(bytes: &[u8], path: &Path) -> Result<catchbench_camera::Camera, SceneError> {
    load_checked(bytes, path, crate::validate::validate_camera)
}

/// Reads any TOML file of type `T` with the scene's strictness: syntax, unknown keys and
/// wrong types, then `check`'s `(dotted field, message)` problems (array items by index,
/// `observation.2.k`), each named with the file, line, column and field.
pub fn load_checked<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    path: &Path,
    check: impl Fn(&T) -> Vec<(String, String)>,
) -> Result<T, SceneError> {
    let text = scene_text(bytes, path)?;
    let (tree, value) = parse_file::<T>(text, path)?;
    let source = Source {
        text,
        path,
        tree: &tree,
        scene_path: path,
    };
    range_issues(&source, &[], check(&value))?;
    Ok(value)
}

impl Scene {
    fn deserialize_from(table: &toml::Table) -> Result<Scene, String> {
        use serde::Deserialize;
        Scene::deserialize(toml::Value::Table(table.clone())).map_err(|e| e.message().to_owned())
    }
}

/// Sets `value` at a dotted path, refusing to replace a table by a scalar.
pub(crate) fn set_path(
    table: &mut toml::Table,
    path: &str,
    value: toml::Value,
) -> Result<(), String> {
    let mut keys: Vec<&str> = path.split('.').map(str::trim).collect();
    let last = keys.pop().ok_or_else(|| "empty field path".to_owned())?;
    let mut cur = table;
    for (i, k) in keys.iter().enumerate() {
        // `field.N` sets element N of an array (`cameras.a.bump_deg.0`).
        if i + 1 == keys.len()
            && let Ok(n) = last.parse::<usize>()
            && let Some(toml::Value::Array(a)) = cur.get_mut(*k)
        {
            let len = a.len();
            let slot = a.get_mut(n).ok_or_else(|| {
                format!(
                    "`{}` has {len} elements, not an element {n}",
                    keys.join(".")
                )
            })?;
            *slot = value;
            return Ok(());
        }
        let entry = cur
            .entry((*k).to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{}` is a value, not a table", keys[..=i].join(".")))?;
    }
    if cur.get(last).is_some_and(toml::Value::is_table) && !value.is_table() {
        return Err(format!("`{path}` is a table; set one of its fields"));
    }
    cur.insert(last.to_owned(), value);
    Ok(())
}

fn locate(
    source: &Source<'_, '_>,
    overrides: &[Override],
    field: String,
    message: String,
) -> SceneIssue {
    // The last override that set this field or one of its parents wins.
    if let Some(o) = overrides.iter().rev().find(|o| {
        field == o.path
            || field.starts_with(&format!("{}.", o.path))
            || o.path.starts_with(&format!("{field}."))
    }) {
        return SceneIssue {
            field: Some(field),
            message,
            location: o.location(),
        };
    }
    let location = span_of_path(source.tree.get_ref(), &field)
        .map(|start| source.position(start))
        .unwrap_or(Location::Whole);
    SceneIssue {
        field: Some(field),
        message,
        location,
    }
}

pub(crate) fn file_issue(text: &str, field: Option<String>, e: &toml::de::Error) -> SceneIssue {
    SceneIssue {
        field,
        message: e.message().trim().to_owned(),
        location: e
            .span()
            .map(|s| position(text, s.start))
            .unwrap_or(Location::Whole),
    }
}

/// Line and column (1-based, in characters) of a byte offset.
fn position(text: &str, offset: usize) -> Location {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text
        .get(line_start..offset)
        .map_or(1, |s| s.chars().count() + 1);
    let line_text = text
        .get(line_start..)
        .and_then(|s| s.lines().next())
        .unwrap_or("")
        .to_owned();
    Location::File {
        line,
        column,
        text: line_text,
    }
}

/// For a syntax error (no tree to walk): the enclosing `[table]` header and the line's key.
pub(crate) fn syntax_context(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset.min(text.len()))?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text.get(line_start..)?.lines().next().unwrap_or("");
    let table = before
        .get(..line_start)?
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
    let key = line
        .trim()
        .split(|c: char| c.is_whitespace() || c == '=')
        .next()
        .filter(|k| !k.is_empty() && !k.starts_with('#') && !k.starts_with('['))
        .map(str::to_owned);
    match (table, key) {
        (Some(t), Some(k)) => Some(format!("{t}.{k}")),
        (Some(t), None) => Some(t),
        (None, k) => k,
    }
}

/// `missing field `x`` errors carry no span in toml; at least name the field.
fn missing_field(message: &str) -> Option<String> {
    let rest = message.split("missing field `").nth(1)?;
    rest.split('`').next().map(str::to_owned)
}

/// The dotted path of the deepest key or value whose span contains `offset`.
fn path_at_span(table: &DeTable<'_>, offset: usize) -> Option<String> {
    let mut path = Vec::new();
    if walk_table(table, offset, &mut path) {
        Some(path.join("."))
    } else {
        None
    }
}

fn walk_table(table: &DeTable<'_>, offset: usize, path: &mut Vec<String>) -> bool {
    for (key, value) in table.iter() {
        let in_key = key.span().contains(&offset);
        let in_value = value.span().contains(&offset);
        if in_key || in_value {
            path.push(key.get_ref().to_string());
            if in_value {
                walk_value(value.get_ref(), offset, path);
            }
            return true;
        }
    }
    // Tables declared with headers: their value span may not cover their body, so
    // descend into any sub-table that contains the offset somewhere inside.
    for (key, value) in table.iter() {
        if let DeValue::Table(sub) = value.get_ref() {
            path.push(key.get_ref().to_string());
            if walk_table(sub, offset, path) {
                return true;
            }
            path.pop();
        }
    }
    false
}

fn walk_value(value: &DeValue<'_>, offset: usize, path: &mut Vec<String>) {
    match value {
        DeValue::Table(t) => {
            walk_table(t, offset, path);
        }
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                if item.span().contains(&offset) {
                    path.push(i.to_string());
                    walk_value(item.get_ref(), offset, path);
                    return;
                }
            }
        }
        _ => {}
    }
}

/// Byte offset of the value at a dotted path (array indices allowed), if the file has it.
pub(crate) fn span_of_path(table: &DeTable<'_>, dotted: &str) -> Option<usize> {
    let mut keys = dotted.split('.');
    let first = keys.next()?;
    let (_, mut cur) = table.iter().find(|(k, _)| k.get_ref().as_ref() == first)?;
    let mut best = cur.span().start;
    for k in keys {
        let next = match cur.get_ref() {
            DeValue::Table(t) => t
                .iter()
                .find(|(kk, _)| kk.get_ref().as_ref() == k)
                .map(|(_, v)| v),
            DeValue::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => None,
        };
        match next {
            Some(v) => {
                cur = v;
                best = v.span().start;
            }
            None => break,
        }
    }
    Some(best)
}
