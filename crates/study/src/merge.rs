//! `merge DIR... --out DIR`: shards back into one study, byte-identical to a single run.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::engine::validate;
use crate::error::io_err;
use crate::manifest::{MANIFEST_FILE, StudyManifest, finish_tmp};
use crate::sidecar;
use crate::{Shard, StudyError, StudySpec, Summary, SweepPoint, throw_seed};

/// How to merge.
#[derive(Clone, Debug, Default)]
pub struct MergeOptions {
    /// Write the report too.
    pub report: bool,
    /// Merge shards made by other code or on other devices (study.json's `mixed`
    /// records them); without it that is a [`StudyError::ShardMismatch`].
    pub allow_mixed: bool,
    /// Sidecar files (paths inside each shard folder) to interleave too, as throws.csv.
    pub sidecars: Vec<String>,
}

/// [`merge_with`] refusing mixed provenance.
pub fn merge(dirs: &[PathBuf], out: &Path, report: bool) -> Result<Summary, StudyError> {
    merge_with(
        dirs,
        out,
        MergeOptions {
            report,
            ..MergeOptions::default()
        },
    )
}

/// Merges the shard folders `dirs` (any order) into `out`: study.json (as a whole
/// study's), throws.csv in throw order, summary.json and, with `report`, the report.
///
/// Every shard K/N of one study must be there exactly once and complete: a missing,
/// duplicated, foreign or unfinished shard is a [`StudyError::ShardMismatch`], and so
/// is a shard of other code or another device than the first, unless `allow_mixed`.
pub fn merge_with(dirs: &[PathBuf], out: &Path, opts: MergeOptions) -> Result<Summary, StudyError> {
    if dirs.is_empty() {
        return Err(mismatch("no shard folders given".to_owned()));
    }
    let manifests = dirs
        .iter()
        .map(|d| StudyManifest::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    check_same_study(dirs, &manifests)?;
    let order = shard_order(dirs, &manifests)?;
    let merged = merged_manifest(dirs, &manifests, &order, opts.allow_mixed)?;
    let spec = &merged.spec;
    let points = validate(spec)?;

    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let out_csv = out.join(THROWS_FILE);
    if out_csv.exists() || out.join(MANIFEST_FILE).exists() {
        return Err(StudyError::OutputExists {
            path: out.to_owned(),
        });
    }
    let shard_dirs: Vec<&Path> = order.iter().map(|&k| dirs[k].as_path()).collect();
    let mut readers = open_shards(&shard_dirs)?;
    merged.write(out)?;
    let tmp = out.join("throws.csv.tmp");
    let mut w = BufWriter::new(File::create(&tmp).map_err(io_err(&tmp))?);
    w.write_all(readers[0].header.as_bytes())
        .map_err(io_err(&tmp))?;
    interleave(spec, &points, &shard_dirs, &mut readers, &mut w, &tmp)?;
    finish_tmp(w, &tmp, &out_csv)?;
    for name in &opts.sidecars {
        let units = sidecar::whole_units(spec.throws, spec.seed, &points);
        sidecar::merge(name, &shard_dirs, units, out)?;
    }
    copy_kept_misses(&shard_dirs, out)?;
    crate::report::finish_dir(out, opts.report)
}

fn mismatch(message: String) -> StudyError {
    StudyError::ShardMismatch { message }
}

/// Every shard's study.json is the first one's but for the shard index.
fn check_same_study(dirs: &[PathBuf], manifests: &[StudyManifest]) -> Result<(), StudyError> {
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
            return Err(mismatch(format!(
                "{} is not a shard of the same study as {} ({})",
                d.display(),
                dirs[0].display(),
                diff.join("; ")
            )));
        }
    }
    Ok(())
}

/// The positions in `dirs` of shards 0/N, 1/N, …: each shard exactly once.
fn shard_order(dirs: &[PathBuf], manifests: &[StudyManifest]) -> Result<Vec<usize>, StudyError> {
    let n = manifests[0].shard.count;
    let mut by_index: Vec<Option<usize>> = vec![None; usize::try_from(n).unwrap_or(0)];
    for (k, m) in manifests.iter().enumerate() {
        let Some(slot) = by_index.get_mut(m.shard.index as usize) else {
            return Err(mismatch(format!(
                "{} claims shard {}/{n}, which does not exist",
                dirs[k].display(),
                m.shard.index
            )));
        };
        if let Some(j) = *slot {
            return Err(mismatch(format!(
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
        return Err(mismatch(format!("shard {} missing", missing.join(", "))));
    }
    Ok(by_index.into_iter().flatten().collect())
}

/// The whole study's study.json: the first shard's, with every shard's provenance
/// admitted (in shard order).
fn merged_manifest(
    dirs: &[PathBuf],
    manifests: &[StudyManifest],
    order: &[usize],
    allow_mixed: bool,
) -> Result<StudyManifest, StudyError> {
    let mut merged = StudyManifest {
        shard: Shard::WHOLE,
        ..manifests[0].clone()
    };
    for &k in order {
        merged
            .admit(manifests[k].provenances(), allow_mixed)
            .map_err(|diff| {
                mismatch(format!(
                    "{} was made by other code or on another device than {} ({}); pass \
                     --allow-mixed to merge them anyway (study.json records it)",
                    dirs[k].display(),
                    dirs[0].display(),
                    diff.join("; ")
                ))
            })?;
    }
    Ok(merged)
}

/// Each shard's throws.csv, in shard order; all with one header.
fn open_shards(shard_dirs: &[&Path]) -> Result<Vec<ThrowsReader>, StudyError> {
    let readers = shard_dirs
        .iter()
        .map(|d| ThrowsReader::open(&d.join(THROWS_FILE)))
        .collect::<Result<Vec<_>, _>>()?;
    for (r, d) in readers.iter().zip(shard_dirs) {
        if r.header != readers[0].header {
            return Err(mismatch(format!("{} has another header", d.display())));
        }
    }
    Ok(readers)
}

/// Writes the shards' rows to `w` in throw order (throw i is in shard i mod N), each
/// checked to be the row the study expects there, and checks that no shard has more.
fn interleave(
    spec: &StudySpec,
    points: &[SweepPoint],
    shard_dirs: &[&Path],
    readers: &mut [ThrowsReader],
    w: &mut BufWriter<File>,
    tmp: &Path,
) -> Result<(), StudyError> {
    let n = readers.len() as u64;
    let e_count = spec.estimators.len() as u64;
    let rows_per_throw = points.len() as u64 * e_count;
    for i in 0..spec.throws {
        let k = (i % n) as usize;
        let seed = throw_seed(spec.seed, i);
        for r in 0..rows_per_throw {
            let dir = shard_dirs[k];
            let point = points[(r / e_count) as usize].index;
            let estimator = &spec.estimators[(r % e_count) as usize];
            let line = readers[k].next_line()?.ok_or_else(|| {
                mismatch(format!(
                    "shard {k}/{n} ({}) is incomplete: it ends before throw {i} (resume it first)",
                    dir.display()
                ))
            })?;
            let row = &line.row;
            if row.throw != i
                || row.seed != seed
                || row.sweep_point != point
                || row.estimator != *estimator
            {
                return Err(mismatch(format!(
                    "{} line {}: throw {} seed {} sweep point {} estimator {} where throw {i} \
                     seed {seed} sweep point {point} estimator {estimator} was expected",
                    dir.join(THROWS_FILE).display(),
                    readers[k].line_no(),
                    row.throw,
                    row.seed,
                    row.sweep_point,
                    row.estimator
                )));
            }
            w.write_all(line.raw.as_bytes()).map_err(io_err(tmp))?;
        }
    }
    for (r, d) in readers.iter_mut().zip(shard_dirs) {
        if r.next_line()?.is_some() || r.torn {
            return Err(mismatch(format!(
                "{} has rows past the study's end",
                d.display()
            )));
        }
    }
    Ok(())
}

/// Copies the missed throws each shard kept (`study --keep-misses`: `misses/throw_…/`,
/// named by throw and sweep point, so no two shards share one) into the merged study,
/// for its report's gallery.
fn copy_kept_misses(shards: &[&Path], out: &Path) -> Result<(), StudyError> {
    for shard in shards {
        let from = shard.join(crate::report::MISSES_DIR);
        let Ok(entries) = std::fs::read_dir(&from) else {
            continue;
        };
        for entry in entries {
            let entry = entry.map_err(io_err(&from))?;
            if entry.path().is_dir() {
                copy_dir(
                    &entry.path(),
                    &out.join(crate::report::MISSES_DIR).join(entry.file_name()),
                )?;
            }
        }
    }
    Ok(())
}

/// Copies the folder `from` (its files and subfolders) to `to`.
fn copy_dir(from: &Path, to: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(to).map_err(io_err(to))?;
    for entry in std::fs::read_dir(from).map_err(io_err(from))? {
        let entry = entry.map_err(io_err(from))?;
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if src.is_dir() {
            copy_dir(&src, &dst)?;
        } else {
            std::fs::copy(&src, &dst).map_err(io_err(&dst))?;
        }
    }
    Ok(())
}
