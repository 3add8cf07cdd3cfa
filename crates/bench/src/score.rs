//! `catchbench score`: predictions made elsewhere, scored on a study's saved
//! measurements (the `measurements` module) as the built-in ones are.
//!
//! `score` judges each prediction under the scene's `paper` gantry policy, the way the
//! loop judges a built-in estimator's: one move from home at the deadline, the verdict on
//! the gripper at the true passage (the same functions).

use std::collections::BTreeMap;
use std::path::Path;

use catchbench_physics::GatePass;
use catchbench_predict::{PredictError, Prediction};
use catchbench_recorded::RecordedError;
use catchbench_recorded::user_csv::UserCsv;
use catchbench_scene::{GantryPolicy, Scene, load_scene};
use catchbench_study::{StudyManifest, Summary, SweepPoint, ThrowRow, sweep_points};

use crate::BenchError;
use crate::measurements::{
    Lines, MEASUREMENTS_FILE, SavedMeasurements, SavedTruth, TRUTH_FILE, scene_file,
};
use crate::study::{row, scene_digest};
use crate::throw::{ThrowRecord, measured_error, one_move, verdict};

/// A prediction made elsewhere: the passage [y, z] at the gripper plane, or none.
type External = Option<[f64; 2]>;

/// The predictions by (throw, sweep point, estimator).
type Predictions = BTreeMap<(u64, u32, String), External>;

/// `catchbench score DIR PREDICTIONS.csv --out OUT`: the study in `dir` (saved with
/// `--save-measurements`) with the rows of the estimators named in `predictions`
/// added, judged as the loop judges its own, into `out` (summary.json, the report when
/// `report`). The CSV has a header naming `throw`, `estimator`, `y_m` and `z_m`
/// (`sweep_point` too when the study has several); an empty `y_m`/`z_m` is no estimate.
pub fn score(
    dir: &Path,
    predictions: &Path,
    out: &Path,
    report: bool,
) -> Result<Summary, BenchError> {
    let manifest = StudyManifest::read(dir)?;
    let points = sweep_points(&manifest.spec.sweeps)?;
    let scenes = saved_scenes(dir, &points, &manifest)?;
    let (names, table) = read_predictions(predictions, points.len())?;
    check_complete(
        predictions,
        &names,
        &table,
        manifest.spec.throws,
        points.len(),
    )?;
    let mut truths = Lines::<SavedTruth>::open(&dir.join(TRUTH_FILE))?;
    let mut measured = Lines::<SavedMeasurements>::open(&dir.join(MEASUREMENTS_FILE))?;
    let summary = catchbench_study::with_estimators(dir, out, &names, report, |rows| {
        let (i, p) = (rows[0].throw, rows[0].sweep_point);
        let truth = truths.next_of(i, p)?;
        let m = measured.next_of(i, p)?;
        let scene = &scenes[p as usize];
        names
            .iter()
            .map(|name| {
                let guess = table.get(&(i, p, name.clone())).ok_or_else(|| {
                    format!(
                        "{} has no prediction of `{name}` for throw {i} sweep point {p}",
                        predictions.display()
                    )
                })?;
                Ok(judged(scene, name, *guess, &m, &truth))
            })
            .collect()
    })?;
    Ok(summary)
}

/// The study's resolved scenes, one per sweep point, checked against its digest; the
/// policy must be `paper`.
fn saved_scenes(
    dir: &Path,
    points: &[SweepPoint],
    manifest: &StudyManifest,
) -> Result<Vec<Scene>, BenchError> {
    let scenes = points
        .iter()
        .map(|p| load_scene(&dir.join(scene_file(p.index)), &[]))
        .collect::<Result<Vec<_>, _>>()?;
    let digest = scene_digest(&scenes)?;
    let bad = |reason: String| {
        BenchError::from(RecordedError::Input {
            what: dir.join("measurements").display().to_string(),
            reason,
        })
    };
    if digest != manifest.spec.scene_digest {
        return Err(bad(format!(
            "its scenes are not the study's (digest {digest}, study.json {})",
            manifest.spec.scene_digest
        )));
    }
    if let Some(k) = scenes
        .iter()
        .position(|s| s.gantry.policy != GantryPolicy::Paper)
    {
        return Err(bad(format!(
            "sweep point {k} uses gantry.policy = {:?}: score judges the paper policy only \
             (one move at the deadline)",
            scenes[k].gantry.policy
        )));
    }
    Ok(scenes)
}

/// The predictions by (throw, sweep point, estimator), and the estimators in the order
/// they first appear.
fn read_predictions(
    path: &Path,
    points: usize,
) -> Result<(Vec<String>, Predictions), RecordedError> {
    let csv = UserCsv::read(path, &["throw", "estimator", "y_m", "z_m"])?;
    let mut names: Vec<String> = Vec::new();
    let mut table = BTreeMap::new();
    for r in csv.rows() {
        let whole = |column: &str| -> Result<u64, RecordedError> {
            let s = r.text(column)?;
            s.parse()
                .map_err(|_| r.error(format!("`{column}` is `{s}`, not a whole number")))
        };
        let throw = whole("throw")?;
        let point = match r.optional_number("sweep_point")? {
            Some(_) => whole("sweep_point")?,
            None if points == 1 => 0,
            None => {
                return Err(r.error(format!(
                    "no sweep_point: the study has {points} sweep points"
                )));
            }
        };
        let point = u32::try_from(point)
            .ok()
            .filter(|&p| (p as usize) < points)
            .ok_or_else(|| r.error(format!("sweep point {point}: the study has {points}")))?;
        let name = r.text("estimator")?.to_owned();
        let guess = match (r.optional_number("y_m")?, r.optional_number("z_m")?) {
            (Some(y), Some(z)) => Some([y, z]),
            (None, None) => None,
            _ => return Err(r.error("`y_m` and `z_m`: one is empty, the other not")),
        };
        if !names.contains(&name) {
            names.push(name.clone());
        }
        if table.insert((throw, point, name.clone()), guess).is_some() {
            return Err(r.error(format!(
                "a second prediction of `{name}` for throw {throw} sweep point {point}"
            )));
        }
    }
    if names.is_empty() {
        return Err(RecordedError::Input {
            what: path.display().to_string(),
            reason: "no predictions".to_owned(),
        });
    }
    Ok((names, table))
}

/// Every estimator predicts every unit (an empty estimate says "none"), and no more.
fn check_complete(
    path: &Path,
    names: &[String],
    table: &Predictions,
    throws: u64,
    points: usize,
) -> Result<(), BenchError> {
    let bad = |reason: String| {
        BenchError::from(RecordedError::Input {
            what: path.display().to_string(),
            reason,
        })
    };
    if let Some((t, p, n)) = table.keys().find(|(t, _, _)| *t >= throws) {
        return Err(bad(format!(
            "a prediction of `{n}` for throw {t} sweep point {p}: the study has {throws} throws"
        )));
    }
    let expected = throws * points as u64 * names.len() as u64;
    if table.len() as u64 != expected {
        for t in 0..throws {
            for p in 0..points as u32 {
                if let Some(n) = names
                    .iter()
                    .find(|n| !table.contains_key(&(t, p, (*n).clone())))
                {
                    return Err(bad(format!(
                        "no prediction of `{n}` for throw {t} sweep point {p} (every throw \
                         needs a line per estimator; leave y_m and z_m empty for none)"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The record of a prediction made elsewhere, judged as the loop judges its own under
/// the `paper` policy: one move from home at the deadline, the verdict at the passage.
fn judged(
    scene: &Scene,
    estimator: &str,
    guess: External,
    m: &SavedMeasurements,
    truth: &SavedTruth,
) -> ThrowRow {
    let deadline_s = m.t_launch_s + scene.gantry.deadline_s;
    let arrived = m
        .detections
        .iter()
        .filter(|d| d.t_arrival_s <= deadline_s)
        .count();
    let prediction = match guess {
        Some([y, z]) => Ok(Prediction {
            y_m: y,
            z_m: z,
            // Not given, and the paper policy's verdict does not use it.
            t_g_s: f64::NAN,
            sigma_y_m: f64::NAN,
            sigma_z_m: f64::NAN,
            positions: Vec::new(),
        }),
        None if m.v0_m_s.is_none() => Err(PredictError::NoSpeed),
        None if arrived < scene.predictor.min_detections => Err(PredictError::TooFewDetections {
            required: scene.predictor.min_detections,
            actual: arrived,
        }),
        None => Err(PredictError::InvalidParameter {
            what: "no estimate given",
        }),
    };
    let gate = truth
        .t_pass_s
        .zip(truth.pass_m)
        .map(|(t_s, position_m)| GatePass {
            t_s,
            position_m,
            velocity_m_s: [f64::NAN; 3],
        });
    let command = prediction.as_ref().ok().map(|p| (p.y_m, p.z_m, deadline_s));
    let gantry = one_move(scene, m.t_launch_s, command);
    let p = prediction.as_ref().ok();
    let meas_err = measured_error(p, truth.pass_meas_m);
    let mut record = ThrowRecord {
        estimator: estimator.to_owned(),
        v0_true_m_s: truth.v0_true_m_s,
        v0_measured_m_s: m.v0_m_s,
        t_launch_s: m.t_launch_s,
        t_pass_s: truth.t_pass_s,
        pass_true_m: truth.pass_m,
        pass_pred_m: p.map(|p| [scene.gate.x_m, p.y_m, p.z_m]),
        in_reach: truth.in_reach,
        frames_detected: truth.frames_detected,
        detections_used: arrived,
        pass_meas_y_m: truth.pass_meas_m.map(|p| p[0]),
        pass_meas_z_m: truth.pass_meas_m.map(|p| p[1]),
        err_meas_y_m: meas_err.map(|e| e[0]),
        err_meas_z_m: meas_err.map(|e| e[1]),
        ..ThrowRecord::default()
    };
    verdict(
        &mut record,
        &prediction,
        gate,
        gantry.as_ref(),
        m.v0_m_s,
        scene,
    );
    row(&record)
}
