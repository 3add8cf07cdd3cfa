//! Scene inheritance: `base = "other.toml"` at the top of a scene file takes every value
//! of that scene (a path relative to the file that names it) and sets only what the file
//! itself writes. A base may have a base of its own; the file at the end of the chain is
//! a whole scene. Each inherited value is applied like a `--set` flag, in order from the
//! whole scene to the file named, so that an error points at the line that set it.
//! Tables merge key by key, with one exception: a file that names `object.kind`
//! describes its part whole, and its `[object]` replaces the base's.

use std::path::{Path, PathBuf};

use toml::de::{DeTable, DeValue};

use crate::error::{SceneError, SceneIssue};
use crate::overrides::Override;
use crate::positions::{in_file, scene_text, span_of_path, syntax_context};

/// Longest chain of `base` files followed before giving up.
const MAX_DEPTH: usize = 16;

/// One scene file of a chain, read.
#[derive(Debug)]
pub(crate) struct Layer {
    pub(crate) path: PathBuf,
    pub(crate) text: String,
}

/// A scene file and the files it inherits from.
#[derive(Debug)]
pub(crate) struct Chain {
    /// The whole scene at the end of the chain (the scene file itself without `base`).
    pub(crate) root: Layer,
    /// The files that inherit, the root's child first and the scene file named last.
    pub(crate) layers: Vec<Layer>,
}

/// Follows `base` from the scene file `path` (whose text is `text`) to a whole scene.
pub(crate) fn base_chain(text: &str, path: &Path) -> Result<Chain, SceneError> {
    let mut layers = Vec::new();
    let mut seen = vec![identity(path)];
    let mut current = Layer {
        path: path.to_owned(),
        text: text.to_owned(),
    };
    while let Some(base) = base_of(&current, path)? {
        let base_path = current
            .path
            .parent()
            .unwrap_or(Path::new(""))
            .join(&base.value);
        let here = |message: String| {
            issue_at(
                &current,
                path,
                base.offset,
                Some("base".to_owned()),
                message,
            )
        };
        if seen.len() > MAX_DEPTH {
            return Err(here(format!(
                "more than {MAX_DEPTH} scenes inherit from one another; is the chain a loop?"
            )));
        }
        let id = identity(&base_path);
        if seen.contains(&id) {
            return Err(here(format!(
                "`{}` inherits, directly or through its bases, from this file: a loop",
                base_path.display()
            )));
        }
        let bytes = std::fs::read(&base_path).map_err(|e| {
            here(format!(
                "cannot read the base scene `{}`: {e}",
                base_path.display()
            ))
        })?;
        let base_text = scene_text(&bytes, &base_path)?.to_owned();
        seen.push(id);
        layers.push(std::mem::replace(
            &mut current,
            Layer {
                path: base_path,
                text: base_text,
            },
        ));
    }
    layers.reverse();
    Ok(Chain {
        root: current,
        layers,
    })
}

/// The values an inheriting file sets, as overrides blamed on their lines.
pub(crate) fn layer_values(layer: &Layer, scene_path: &Path) -> Result<Vec<Override>, SceneError> {
    let invalid = |e: toml::de::Error| toml_issue(layer, scene_path, &e);
    let tree = DeTable::parse(&layer.text).map_err(invalid)?;
    let table: toml::Table = toml::from_str(&layer.text).map_err(invalid)?;
    let mut leaves = Vec::new();
    // A file that names the object's kind describes the part whole: a cube inherits no
    // shell wall from a tennis ball. Its `[object]` replaces the base's.
    let mut rest = table;
    if rest.get("object").and_then(|o| o.get("kind")).is_some()
        && let Some(object) = rest.remove("object")
    {
        leaves.push(("object".to_owned(), object));
    }
    // A ball set and an observer are described whole, each replacing the base's.
    for whole in WHOLE_TABLES {
        if let Some(t) = rest.remove(*whole) {
            leaves.push(((*whole).to_owned(), t));
        }
    }
    flatten(&rest, "", &mut leaves);
    Ok(leaves
        .into_iter()
        .filter(|(path, _)| path != "base")
        .map(|(path, value)| {
            let located = if path == "object" {
                "object.kind"
            } else {
                &path
            };
            let offset = span_of_path(tree.get_ref(), located).unwrap_or(0);
            let location = in_file(&layer.path, scene_path, &layer.text, offset);
            Override {
                raw: format!("{path}={value}"),
                path,
                value,
                origin: Some(location),
            }
        })
        .collect())
}

/// The optional tables an inheriting file gives whole (their fields only make sense
/// together): each replaces the base's.
const WHOLE_TABLES: &[&str] = &["balls", "observer"];

/// Every value that is not a table, with its dotted path (arrays are values).
fn flatten(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            // Its keys are dotted field names, not tables: it is inherited whole (an
            // inheriting file's `[fleet.spread_sd]` replaces the base's).
            toml::Value::Table(_) if path == "fleet.spread_sd" => out.push((path, value.clone())),
            toml::Value::Table(sub) => flatten(sub, &path, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// A `base` key's value and the byte offset of the value.
struct Base {
    value: String,
    offset: usize,
}

/// The file's `base`, if it has one: it must be a string.
fn base_of(layer: &Layer, scene_path: &Path) -> Result<Option<Base>, SceneError> {
    let tree = DeTable::parse(&layer.text).map_err(|e| toml_issue(layer, scene_path, &e))?;
    let Some((_, value)) = tree.get_ref().iter().find(|(k, _)| k.get_ref() == "base") else {
        return Ok(None);
    };
    let offset = value.span().start;
    match value.get_ref() {
        DeValue::String(s) if !s.trim().is_empty() => Ok(Some(Base {
            value: s.to_string(),
            offset,
        })),
        _ => Err(issue_at(
            layer,
            scene_path,
            offset,
            Some("base".to_owned()),
            "`base` must be a string: the path of the scene this file inherits from, \
             relative to this file"
                .to_owned(),
        )),
    }
}

/// A TOML error of one file of the chain, at its position, with the field around it.
fn toml_issue(layer: &Layer, scene_path: &Path, e: &toml::de::Error) -> SceneError {
    let offset = e.span().map_or(0, |s| s.start);
    let field = syntax_context(&layer.text, offset);
    issue_at(
        layer,
        scene_path,
        offset,
        field,
        e.message().trim().to_owned(),
    )
}

/// An issue at a byte offset of one file of the chain.
fn issue_at(
    layer: &Layer,
    scene_path: &Path,
    offset: usize,
    field: Option<String>,
    message: String,
) -> SceneError {
    SceneError::Invalid {
        path: scene_path.to_owned(),
        issues: vec![SceneIssue {
            field,
            message,
            location: in_file(&layer.path, scene_path, &layer.text, offset),
        }],
    }
}

/// What identifies a file for loop detection: its canonical path where it exists.
fn identity(path: &Path) -> PathBuf {
    path.canonicalize().unwrap_or_else(|_| path.to_owned())
}
