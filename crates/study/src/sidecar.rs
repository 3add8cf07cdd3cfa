//! Sidecar files: one JSON object per unit (throw × sweep point), beside throws.csv and
//! in the same order, written, synced, resumed and merged with it.
//!
//! A runner returns each unit's sidecar objects with its rows ([`crate::UnitOutput`]);
//! the engine writes each one as a line that starts with the unit's key, which it owns
//! as it owns the rows' `throw`, `seed` and `sweep_point`:
//! `{"throw":I,"seed":S,"sweep_point":P,` followed by the runner's fields. Resume and
//! merge check every kept line's key against the unit expected at its place.

use std::fs::File;
use std::io::{BufRead as _, BufReader, BufWriter, Write as _};
use std::path::{Path, PathBuf};

use crate::error::io_err;
use crate::manifest::finish_tmp;
use crate::{StudyError, SweepPoint};

/// The start of the line of unit (throw, seed, sweep point), up to its first field.
fn key(throw: u64, seed: u64, point: u32) -> String {
    format!("{{\"throw\":{throw},\"seed\":{seed},\"sweep_point\":{point}")
}

/// The sidecar line of a unit (with its `\n`): the key, then the fields of `object`, a
/// JSON object on one line.
pub(crate) fn line(throw: u64, seed: u64, point: u32, object: &str) -> Result<String, String> {
    let inner = object
        .strip_prefix('{')
        .and_then(|o| o.strip_suffix('}'))
        .filter(|_| !object.contains(['\n', '\r']))
        .ok_or_else(|| "a sidecar entry is not a JSON object on one line".to_owned())?;
    let sep = if inner.trim().is_empty() { "" } else { "," };
    Ok(format!("{}{sep}{inner}}}\n", key(throw, seed, point)))
}

/// Whether `text` is the line of unit (throw, seed, sweep point).
fn is_unit(text: &str, throw: u64, seed: u64, point: u32) -> bool {
    let k = key(throw, seed, point);
    text.strip_prefix(&k)
        .is_some_and(|rest| rest.starts_with([',', '}']))
}

/// Reads a sidecar's complete lines in order.
pub(crate) struct SidecarReader {
    path: PathBuf,
    reader: BufReader<File>,
    /// Bytes read so far (the end of the last complete line).
    pub(crate) offset: u64,
    line_no: u64,
}

impl SidecarReader {
    pub(crate) fn open(path: &Path) -> Result<Self, StudyError> {
        let file = File::open(path).map_err(io_err(path))?;
        Ok(Self {
            path: path.to_owned(),
            reader: BufReader::new(file),
            offset: 0,
            line_no: 0,
        })
    }

    /// The next complete line (with its `\n`); none at the end or at a torn last line.
    pub(crate) fn next_line(&mut self) -> Result<Option<String>, StudyError> {
        let mut buf = Vec::new();
        let n = self
            .reader
            .read_until(b'\n', &mut buf)
            .map_err(io_err(&self.path))?;
        if n == 0 || buf.last() != Some(&b'\n') {
            return Ok(None);
        }
        self.offset += n as u64;
        self.line_no += 1;
        String::from_utf8(buf)
            .map(Some)
            .map_err(|_| self.mismatch(format!("line {} is not UTF-8", self.line_no)))
    }

    fn mismatch(&self, message: String) -> StudyError {
        StudyError::ResumeMismatch {
            path: self.path.clone(),
            message,
        }
    }

    /// Reads the line of unit (throw, seed, point); none at the end (or a torn line).
    /// A line of another unit is an error naming both.
    pub(crate) fn expect(
        &mut self,
        throw: u64,
        seed: u64,
        point: u32,
    ) -> Result<Option<String>, StudyError> {
        let Some(text) = self.next_line()? else {
            return Ok(None);
        };
        if is_unit(&text, throw, seed, point) {
            Ok(Some(text))
        } else {
            let shown: String = text.chars().take(60).collect();
            Err(self.mismatch(format!(
                "line {} is `{shown}...`, where throw {throw} seed {seed} sweep point {point} \
                 was expected",
                self.line_no
            )))
        }
    }
}

/// On resume: how many of `units` (the expected keys in order) the sidecar at `path`
/// holds complete, and the byte length they take.
pub(crate) fn scan(
    path: &Path,
    units: impl Iterator<Item = (u64, u64, u32)>,
) -> Result<(u64, u64), StudyError> {
    let mut reader = SidecarReader::open(path)?;
    let mut count = 0;
    for (throw, seed, point) in units {
        if reader.expect(throw, seed, point)?.is_none() {
            break;
        }
        count += 1;
    }
    Ok((reader.offset, count))
}

/// Interleaves the shards' copies of the sidecar `name` into `out/name`: unit by unit
/// in the whole study's order, throw i from shard `i % n` (`dirs` in shard order).
pub(crate) fn merge(
    name: &str,
    dirs: &[&Path],
    units: impl Iterator<Item = (u64, u64, u32)>,
    out: &Path,
) -> Result<(), StudyError> {
    let n = dirs.len() as u64;
    let mut readers = dirs
        .iter()
        .map(|d| SidecarReader::open(&d.join(name)))
        .collect::<Result<Vec<_>, _>>()?;
    let target = out.join(name);
    if let Some(parent) = target.parent() {
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
    }
    let tmp = target.with_extension("tmp");
    let mut w = BufWriter::new(File::create(&tmp).map_err(io_err(&tmp))?);
    for (throw, seed, point) in units {
        let k = (throw % n) as usize;
        let text =
            readers[k]
                .expect(throw, seed, point)?
                .ok_or_else(|| StudyError::ShardMismatch {
                    message: format!(
                        "{} ends before throw {throw} sweep point {point} (resume the shard first)",
                        dirs[k].join(name).display()
                    ),
                })?;
        w.write_all(text.as_bytes()).map_err(io_err(&tmp))?;
    }
    for (r, d) in readers.iter_mut().zip(dirs) {
        if r.next_line()?.is_some() {
            return Err(StudyError::ShardMismatch {
                message: format!("{} has units past the study's end", d.join(name).display()),
            });
        }
    }
    finish_tmp(w, &tmp, &target)
}

/// The units of a whole study in order: (throw, seed, sweep point index).
pub(crate) fn whole_units<'a>(
    throws: u64,
    seed: u64,
    points: &'a [SweepPoint],
) -> impl Iterator<Item = (u64, u64, u32)> + 'a {
    (0..throws).flat_map(move |i| {
        let s = crate::throw_seed(seed, i);
        points.iter().map(move |p| (i, s, p.index))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_starts_with_its_unit_key_and_keeps_the_fields() {
        let l = line(3, 99, 1, r#"{"a":1,"b":[2,3]}"#).unwrap();
        assert_eq!(
            l,
            "{\"throw\":3,\"seed\":99,\"sweep_point\":1,\"a\":1,\"b\":[2,3]}\n"
        );
        let v: serde_json::Value = serde_json::from_str(&l).unwrap();
        assert_eq!(v["b"][1], 3);
        assert_eq!(
            line(0, 1, 0, "{}").unwrap(),
            "{\"throw\":0,\"seed\":1,\"sweep_point\":0}\n"
        );
        assert!(line(0, 1, 0, "[1]").is_err());
        assert!(line(0, 1, 0, "{\"a\":\n1}").is_err());
        assert!(is_unit(&l, 3, 99, 1));
        assert!(!is_unit(&l, 3, 99, 0));
        assert!(!is_unit("{\"throw\":31,\"seed\":99", 3, 99, 1));
    }
}
