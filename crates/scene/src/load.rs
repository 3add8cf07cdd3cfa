//! Strict loading with positions: file syntax and type errors come from `toml` with
//! their byte span; validation errors carry a dotted path that is looked up in the
//! file's spanned tree. Values set on the command line are blamed on their flag.

use std::path::Path;

use toml::de::DeTable;

use crate::Scene;
use crate::error::{Location, SceneError, SceneIssue};
use crate::overrides::{Override, set_path};
use crate::positions::{
    file_issue, in_file, missing_field, path_at_span, scene_text, span_of_path, syntax_context,
};

/// Loads, overrides and validates a scene file.
pub fn load_scene(path: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
    let bytes = std::fs::read(path).map_err(|source| SceneError::Io {
        path: path.to_owned(),
        source,
    })?;
    let text = scene_text(&bytes, path)?;
    load_scene_str(text, path, overrides)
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
