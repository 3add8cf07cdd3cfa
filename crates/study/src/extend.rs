//! A study with more estimators' rows: `catchbench score` adds the rows of predictions
//! made elsewhere to a finished study's, throw by throw, so that the summary, the report
//! and the paired comparison take them as they take the built-in estimators'.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;

use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::engine::validate;
use crate::error::io_err;
use crate::manifest::{MANIFEST_FILE, StudyManifest, finish_tmp};
use crate::{Shard, StudyError, Summary, ThrowRow, throw_seed};

/// Writes into `out` the whole study in `src` with, for each unit (throw × sweep point),
/// the rows `more` gives for it (one per name in `names`, in that order) after the
/// study's own: study.json (its estimators followed by `names`), throws.csv,
/// summary.json and, with `report`, the report. `more` gets the unit's rows; the engine's
/// columns (`throw`, `seed`, `sweep_point`, the swept values) are filled in from them.
pub fn with_estimators(
    src: &Path,
    out: &Path,
    names: &[String],
    report: bool,
    mut more: impl FnMut(&[ThrowRow]) -> Result<Vec<ThrowRow>, String>,
) -> Result<Summary, StudyError> {
    let bad = |message: String| StudyError::BadConfig { message };
    let manifest = StudyManifest::read(src)?;
    let spec = &manifest.spec;
    if manifest.shard != Shard::WHOLE {
        return Err(bad(format!(
            "{} holds shard {}/{} of a study: merge the shards first",
            src.display(),
            manifest.shard.index,
            manifest.shard.count
        )));
    }
    check_names(names, &spec.estimators).map_err(bad)?;
    let points = validate(spec)?;
    let src_csv = src.join(THROWS_FILE);
    let mut reader = ThrowsReader::open(&src_csv)?;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let out_csv = out.join(THROWS_FILE);
    if out_csv.exists() || out.join(MANIFEST_FILE).exists() {
        return Err(StudyError::OutputExists {
            path: out.to_owned(),
        });
    }
    let tmp = out.join("throws.csv.tmp");
    let mut w = BufWriter::new(File::create(&tmp).map_err(io_err(&tmp))?);
    w.write_all(reader.header.as_bytes())
        .map_err(io_err(&tmp))?;
    let unit_error = |i: u64, point: u32, m: String| StudyError::Runner {
        throw: i,
        sweep_point: point,
        message: m,
    };
    for i in 0..spec.throws {
        let seed = throw_seed(spec.seed, i);
        for p in &points {
            let mut rows = Vec::with_capacity(spec.estimators.len());
            let mut raw = String::new();
            for e in &spec.estimators {
                let line = reader.next_line()?.ok_or_else(|| {
                    bad(format!(
                        "{} ends before throw {i} sweep point {} (resume the study first)",
                        src_csv.display(),
                        p.index
                    ))
                })?;
                let r = &line.row;
                if r.throw != i || r.seed != seed || r.sweep_point != p.index || r.estimator != *e {
                    return Err(StudyError::BadCsv {
                        path: src_csv.clone(),
                        line: reader.line_no(),
                        message: format!(
                            "throw {} sweep point {} estimator {} where throw {i} sweep point \
                             {} estimator {e} was expected",
                            r.throw, r.sweep_point, r.estimator, p.index
                        ),
                    });
                }
                raw += &line.raw;
                rows.push(line.row);
            }
            let added = more(&rows).map_err(|m| unit_error(i, p.index, m))?;
            if added.len() != names.len() || added.iter().zip(names).any(|(r, n)| r.estimator != *n)
            {
                return Err(unit_error(
                    i,
                    p.index,
                    format!("expected one row for each of [{}]", names.join(",")),
                ));
            }
            w.write_all(raw.as_bytes()).map_err(io_err(&tmp))?;
            for mut r in added {
                r.throw = i;
                r.seed = seed;
                r.sweep_point = p.index;
                r.swept.clone_from(&p.overrides);
                w.write_all(r.to_csv_line().as_bytes())
                    .map_err(io_err(&tmp))?;
            }
        }
    }
    if reader.next_line()?.is_some() {
        return Err(bad(format!(
            "{} has rows past the study's end",
            src_csv.display()
        )));
    }
    let mut extended = manifest.clone();
    extended.spec.estimators.extend(names.iter().cloned());
    extended.write(out)?;
    finish_tmp(w, &tmp, &out_csv)?;
    crate::report::finish_dir(out, report)
}

/// The added estimators' names: at least one, each once, none of the study's own.
fn check_names(names: &[String], own: &[String]) -> Result<(), String> {
    if names.is_empty() {
        return Err("no estimator to add".to_owned());
    }
    for (k, n) in names.iter().enumerate() {
        if n.is_empty() || n.contains([',', '"', '\n', '\r']) {
            return Err(format!(
                "estimator name `{n}`: empty or holds , \" or a line break"
            ));
        }
        if own.contains(n) {
            return Err(format!("estimator `{n}` is already one of the study's"));
        }
        if names[..k].contains(n) {
            return Err(format!("estimator `{n}` is given twice"));
        }
    }
    Ok(())
}
