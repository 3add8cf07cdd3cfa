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
use catchbench_recorded::RecordedError;

/// Replays the first `n` units of the study in `dir` in which an estimator missed, and
/// writes each one's files (throw.json, the CSVs, throw.png/svg, throw.gif) into
/// `dir/misses/throw_TTTTTT_pP/`; returns those folders. With `rerun_dir` (cargo
/// feature `rerun`) each one's Rerun recording goes there too, as `throw_TTTTTT_pP.rrd`.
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
    rerun_dir: Option<&Path>,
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
        // The ball study throw `throw` flew (a set thrown in turn).
        let scene = &crate::ball_set::scene_of_study_throw(scene, throw);
        let ests = runner
            .registry()
            .make(estimators, scene)
            .map_err(|reason| {
                BenchError::from(RecordedError::Input {
                    what: "--estimators".to_owned(),
                    reason,
                })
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
        if let Some(rr) = rerun_dir {
            record_miss(rr, &miss_dir_name(throw, point), scene, &outcome, runner)?;
        }
        outcome.frames.clear();
        outcome.background = None;
        write_outputs(&outcome, &out, provenance)?;
        written.push(out);
    }
    Ok(written)
}

/// Writes `dir/NAME.rrd`, the miss's Rerun recording.
#[cfg(feature = "rerun")]
fn record_miss(
    dir: &Path,
    name: &str,
    scene: &catchbench_scene::Scene,
    outcome: &crate::ThrowOutcome,
    runner: &BenchRunner,
) -> Result<(), BenchError> {
    std::fs::create_dir_all(dir).map_err(|source| {
        BenchError::from(RecordedError::Io {
            path: dir.to_owned(),
            source,
        })
    })?;
    crate::rerun_log::write_rerun(
        &dir.join(format!("{name}.rrd")),
        scene,
        outcome,
        runner.context(),
    )
}

/// Without the `rerun` feature there is no recording to write.
#[cfg(not(feature = "rerun"))]
fn record_miss(
    dir: &Path,
    _name: &str,
    _scene: &catchbench_scene::Scene,
    _outcome: &crate::ThrowOutcome,
    _runner: &BenchRunner,
) -> Result<(), BenchError> {
    Err(BenchError::from(RecordedError::Input {
        what: dir.display().to_string(),
        reason: "this build has no Rerun support (cargo feature `rerun`)".to_owned(),
    }))
}

/// The rows of throws.csv that belong to `units` (throw, seed, sweep point).
fn rows_of(dir: &Path, units: &[(u64, u64, u32)]) -> Result<Vec<ThrowRow>, BenchError> {
    let path = dir.join(catchbench_study::THROWS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| {
        BenchError::from(RecordedError::Io {
            path: path.clone(),
            source,
        })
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
