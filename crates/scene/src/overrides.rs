//! `--set dotted.path=value` overrides: the [`Override`] type (also what an inheriting
//! scene file's values become), its parser, and how one is set into a TOML table.

use crate::error::{Location, SceneError};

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
