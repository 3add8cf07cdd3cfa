//! `merge DIR... --out DIR`: shards back into one study, byte-identical to a single run.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use crate::csvio::ThrowsReader;
use crate::engine::{MANIFEST_FILE, THROWS_FILE, validate};
use crate::error::io_err;
use crate::manifest::{StudyManifest, sync_dir};
use crate::{Shard, StudyError, Summary, throw_seed};

/// Merges the shard folders `dirs` (any order) into `out`: study.json (as a whole
/// study's), throws.csv in throw order, summary.json and, with `report`, the report.
///
/// Every shard K/N of one study must be there exactly once and complete: a missing,
/// duplicated, foreign or unfinished shard is a [`StudyError::ShardMismatch`].
pub fn merge(dirs: &[PathBuf], out: &Path, report: bool) -> Result<Summary, StudyError> {
    let bad = |message: String| StudyError::ShardMismatch { message };
    if dirs.is_empty() {
        return Err(bad("no shard folders given".to_owned()));
    }
    let manifests = dirs
        .iter()
        .map(|d| StudyManifest::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    let first = &manifests[0];
    let n = first.shard.count;
    for (m, d) in manifests.iter().zip(dirs).skip(1) {
        let mut diff = StudyManifest {
            shard: first.shard,
            ..m.clone()
        }
        .differences(first);
        if m.shard.count != n {
            diff.push(format!("{} shards vs {n}", m.shard.count));
        }
        if !diff.is_empty() {
            return Err(bad(format!(
                "{} is not a shard of the same study as {} ({})",
                d.display(),
                dirs[0].display(),
                diff.join("; ")
            )));
        }
    }
    let mut by_index: Vec<Option<usize>> = vec![None; usize::try_from(n).unwrap_or(0)];
    for (k, m) in manifests.iter().enumerate() {
        let Some(slot) = by_index.get_mut(m.shard.index as usize) else {
            return Err(bad(format!(
                "{} claims shard {}/{n}, which does not exist",
                dirs[k].display(),
                m.shard.index
            )));
        };
        if let Some(j) = *slot {
            return Err(bad(format!(
                "shard {}/{n} is given twice: {} and {}",
                m.shard.index,
                dirs[j].display(),
                dirs[k].display()
            )));
        }
        *slot = Some(k);
    }
    let missing: Vec<String> = by_index
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!("shard {} missing", missing.join(", "))));
    }
    let order: Vec<usize> = by_index.into_iter().flatten().collect();
    let spec = first.spec.clone();
    let points = validate(&spec)?;
    let rows_per_throw = (points.len() * spec.estimators.len()) as u64;

    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let out_csv = out.join(THROWS_FILE);
    if out_csv.exists() || out.join(MANIFEST_FILE).exists() {
        return Err(StudyError::OutputExists {
            path: out.to_owned(),
        });
    }
    let mut readers = order
        .iter()
        .map(|&k| ThrowsReader::open(&dirs[k].join(THROWS_FILE)))
        .collect::<Result<Vec<_>, _>>()?;
    let header = readers[0].header.clone();
    for (r, &k) in readers.iter().zip(&order) {
        if r.header != header {
            return Err(bad(format!("{} has another header", dirs[k].display())));
        }
    }
    StudyManifest::new(&spec, Shard::WHOLE).write(out)?;
    let tmp = out.join("throws.csv.tmp");
    let mut w = BufWriter::new(File::create(&tmp).map_err(io_err(&tmp))?);
    w.write_all(header.as_bytes()).map_err(io_err(&tmp))?;
    for i in 0..spec.throws {
        let k = (i % n) as usize;
        let seed = throw_seed(spec.seed, i);
        for _ in 0..rows_per_throw {
            let dir = &dirs[order[k]];
            let line = readers[k].next_line()?.ok_or_else(|| {
                bad(format!(
                    "shard {k}/{n} ({}) is incomplete: it ends before throw {i} (resume it first)",
                    dir.display()
                ))
            })?;
            if line.row.throw != i || line.row.seed != seed {
                return Err(bad(format!(
                    "{} line {}: throw {} where throw {i} was expected",
                    dir.display(),
                    readers[k].line_no(),
                    line.row.throw
                )));
            }
            w.write_all(line.raw.as_bytes()).map_err(io_err(&tmp))?;
        }
    }
    for (r, &k) in readers.iter_mut().zip(&order) {
        if r.next_line()?.is_some() || r.torn {
            return Err(bad(format!(
                "{} has rows past the study's end",
                dirs[k].display()
            )));
        }
    }
    let f = w.into_inner().map_err(|e| StudyError::Io {
        path: tmp.clone(),
        source: e.into_error(),
    })?;
    f.sync_all().map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, &out_csv).map_err(io_err(&out_csv))?;
    sync_dir(&out_csv);
    crate::report::finish_dir(out, report)
}
