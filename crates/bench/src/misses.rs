//! `study --keep-misses N`: a study's first N missed throws replayed with their frames
//! kept, and their views written for the report's gallery.

use std::path::{Path, PathBuf};

use catchbench_render::Renderer;
use catchbench_study::{
    MISSES_DIR, Provenance, StudyManifest, ThrowRow, first_missed, miss_dir_name,
};

use crate::BenchError;
use crate::output::{write_outputs, write_throw_views};
use crate::setup::render_geometry;
use crate::study::{BenchRunner, row};
use crate::throw::{ThrowOptions, run_throw_estimators};

/// Replays the first `n` units of the study in `dir` in which an estimator missed, and
/// writes each one's files (throw.json, the CSVs, throw.png/svg, throw.gif) into
/// `dir/misses/throw_TTTTTT_pP/`; returns those folders.
///
/// A replay renders full frames (the study renders only the tracker's windows, which
/// gives the same detections) and must give the study's very rows: it is checked, and
/// a difference is an error.
pub fn keep_misses(
    runner: &BenchRunner,
    estimators: &[String],
    dir: &Path,
    n: usize,
    provenance: &Provenance,
) -> Result<Vec<PathBuf>, BenchError> {
    let units = first_missed(dir, n)?;
    let study_rows = rows_of(dir, &units)?;
    let mut written = Vec::new();
    let mut renderers: Vec<(u32, Renderer)> = Vec::new();
    for (throw, seed, point) in units {
        let scene = runner
            .scenes()
            .get(point as usize)
            .ok_or_else(|| BenchError::Scene {
                scene: dir.display().to_string(),
                reason: format!("throws.csv names sweep point {point}, which the study lacks"),
            })?;
        let k = match renderers.iter().position(|(p, _)| *p == point) {
            Some(k) => k,
            None => {
                let r = Renderer::new(runner.context(), &render_geometry(scene))?;
                renderers.push((point, r));
                renderers.len() - 1
            }
        };
        let opts = ThrowOptions {
            keep_frames: true,
            // As in the study: the frames up to the deadline, which the prediction used.
            frames_until_pass: false,
            render_roi: false,
        };
        let ests = runner
            .registry()
            .make(estimators, scene)
            .map_err(|reason| BenchError::Input {
                what: "--estimators".to_owned(),
                reason,
            })?;
        let mut outcome = run_throw_estimators(scene, seed, &mut renderers[k].1, opts, &ests)?;
        let study: Vec<&ThrowRow> = study_rows
            .iter()
            .filter(|r| r.throw == throw && r.sweep_point == point)
            .collect();
        if !same_rows(&study, &outcome.records) {
            return Err(BenchError::Scene {
                scene: dir.display().to_string(),
                reason: format!(
                    "the replay of throw {throw} at sweep point {point} differs from its rows in throws.csv"
                ),
            });
        }
        let out = dir.join(MISSES_DIR).join(miss_dir_name(throw, point));
        write_throw_views(&outcome, scene, &out)?;
        outcome.frames.clear();
        outcome.background = None;
        write_outputs(&outcome, &out, provenance)?;
        written.push(out);
    }
    Ok(written)
}

/// The rows of throws.csv that belong to `units` (throw, seed, sweep point).
fn rows_of(dir: &Path, units: &[(u64, u64, u32)]) -> Result<Vec<ThrowRow>, BenchError> {
    let path = dir.join(catchbench_study::THROWS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| BenchError::Io {
        path: path.clone(),
        source,
    })?;
    let keys: Vec<String> = StudyManifest::read(dir)?
        .spec
        .sweeps
        .iter()
        .map(|s| s.key.clone())
        .collect();
    let mut out = Vec::new();
    for line in text.lines().skip(1) {
        let r = ThrowRow::from_csv_line(line, &keys).map_err(|reason| BenchError::Scene {
            scene: path.display().to_string(),
            reason,
        })?;
        if units.iter().any(|u| (u.0, u.2) == (r.throw, r.sweep_point)) {
            out.push(r);
        }
    }
    Ok(out)
}

/// Whether a replay's records are the study's rows of that unit (the engine's own
/// fields aside).
fn same_rows(study: &[&ThrowRow], records: &[crate::ThrowRecord]) -> bool {
    study.len() == records.len()
        && study.iter().zip(records).all(|(s, r)| {
            let mut replay = row(r);
            replay.throw = s.throw;
            replay.seed = s.seed;
            replay.sweep_point = s.sweep_point;
            replay.swept.clone_from(&s.swept);
            replay == **s
        })
}
