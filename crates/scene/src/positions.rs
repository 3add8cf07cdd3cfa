//! Positions in a scene's text: a byte offset as a line and column ([`Location`]), the
//! dotted field path at an offset and the offset of a dotted path in the file's spanned
//! tree, the text itself (UTF-8, checked), and a TOML error as an issue at its position.

use std::path::Path;

use toml::de::{DeTable, DeValue};

use crate::error::{Location, SceneError, SceneIssue};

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
pub(crate) fn missing_field(message: &str) -> Option<String> {
    let rest = message.split("missing field `").nth(1)?;
    rest.split('`').next().map(str::to_owned)
}

/// The dotted path of the deepest key or value whose span contains `offset`.
pub(crate) fn path_at_span(table: &DeTable<'_>, offset: usize) -> Option<String> {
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
