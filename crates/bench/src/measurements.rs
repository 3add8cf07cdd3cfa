//! `study --save-measurements` and `catchbench score`: what the estimators saw, written
//! per throw, and predictions made elsewhere scored on it as the built-in ones are.
//!
//! A study folder then holds `measurements/`:
//! - `measurements.jsonl`: per unit (throw × sweep point), exactly what every estimator
//!   was given: the light barriers' readings and speed, camera A's detections with the
//!   time each reached the estimator;
//! - `truth.jsonl`: per unit, the truth they are scored against (the passage, the true
//!   launch speed, whether the passage could be reached);
//! - `setup.json`: per sweep point, the calibrated camera A the estimators use and the
//!   set-up geometry; `scene-K.toml`: sweep point K's resolved scene.
//!
//! `score` judges each prediction under the scene's `paper` gantry policy, the way the
//! loop judges a built-in estimator's: one move from home at the deadline, the verdict on
//! the gripper at the true passage (the same functions).

use std::collections::BTreeMap;
use std::io::BufRead as _;
use std::path::{Path, PathBuf};

use catchbench_camera::Camera;
use catchbench_physics::GatePass;
use catchbench_predict::{PredictError, Prediction};
use catchbench_scene::{GantryPolicy, Scene, load_scene};
use catchbench_study::{StudyManifest, Summary, SweepPoint, ThrowRow, sweep_points};
use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::calibration::camera_a_for_loop;
use crate::study::{BenchRunner, row, scene_digest};
use crate::throw::{
    ThrowOutcome, ThrowRecord, measured_error, nominal_direction, one_move, verdict,
};
use crate::user_csv::UserCsv;

/// The per-unit measurements, inside a study folder.
pub const MEASUREMENTS_FILE: &str = "measurements/measurements.jsonl";
/// The per-unit truth, inside a study folder.
pub const TRUTH_FILE: &str = "measurements/truth.jsonl";
/// The per-sweep-point set-up, inside a study folder.
pub const SETUP_FILE: &str = "measurements/setup.json";

/// The sidecar files `--save-measurements` adds to a study, in the order a unit
/// returns them.
pub fn measurement_sidecars() -> Vec<String> {
    vec![MEASUREMENTS_FILE.to_owned(), TRUTH_FILE.to_owned()]
}

/// With the cargo feature `parquet`: `measurements.jsonl`'s scalars, one row per unit.
pub const MEASUREMENTS_PARQUET: &str = "measurements/measurements.parquet";
/// With the cargo feature `parquet`: `measurements.jsonl`'s detections, one row each.
pub const DETECTIONS_PARQUET: &str = "measurements/detections.parquet";
/// With the cargo feature `parquet`: `truth.jsonl`, one row per unit.
pub const TRUTH_PARQUET: &str = "measurements/truth.parquet";

/// Sweep point `k`'s resolved scene, inside a study folder.
pub fn scene_file(k: u32) -> String {
    format!("measurements/scene-{k}.toml")
}

/// One detection as the estimators got it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SavedDetection {
    /// The frame's time as the PC stamped it, s: its exposure mid-time, off by the
    /// scene's `cameras.a.timestamp_jitter_sd_s` where it has one.
    pub t_s: f64,
    /// Column of the ball's centre, px.
    pub u_px: f64,
    /// Row of the ball's centre, px.
    pub v_px: f64,
    /// When it reached the estimator, s: `t_s` plus camera A's latency.
    pub t_arrival_s: f64,
}

/// One line of `measurements.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SavedMeasurements {
    /// The study's throw index (written by the study engine).
    #[serde(skip_serializing, default)]
    pub throw: u64,
    /// The throw's seed (written by the study engine).
    #[serde(skip_serializing, default)]
    pub seed: u64,
    /// The sweep point (written by the study engine).
    #[serde(skip_serializing, default)]
    pub sweep_point: u32,
    /// The known launch time, s.
    pub t_launch_s: f64,
    /// The barrier speed (eq. 2), m/s; none when a barrier did not fire.
    pub v0_m_s: Option<f64>,
    /// The two barriers' timer readings, s, when both fired.
    pub barrier_times_s: Option<[f64; 2]>,
    /// Camera A's detections in time order.
    pub detections: Vec<SavedDetection>,
}

/// One line of `truth.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SavedTruth {
    /// The study's throw index (written by the study engine).
    #[serde(skip_serializing, default)]
    pub throw: u64,
    /// The throw's seed (written by the study engine).
    #[serde(skip_serializing, default)]
    pub seed: u64,
    /// The sweep point (written by the study engine).
    #[serde(skip_serializing, default)]
    pub sweep_point: u32,
    /// When the ball's centre crossed the gripper plane, s (none: it never did).
    pub t_pass_s: Option<f64>,
    /// Where, m (x is the plane's).
    pub pass_m: Option<[f64; 3]>,
    /// The true launch speed along X, m/s.
    pub v0_true_m_s: f64,
    /// Whether the passage could be reached under the scene's policy.
    pub in_reach: bool,
    /// Camera A's frames with a detection (throws.csv's `frames_detected`).
    pub frames_detected: usize,
    /// The passage as measured the paper's way (camera B triggers camera A), [y, z], m.
    pub pass_meas_m: Option<[f64; 2]>,
}

/// One sweep point's entry of `setup.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SavedSetup {
    /// The sweep point.
    pub sweep_point: u32,
    /// Its swept values.
    pub swept: BTreeMap<String, String>,
    /// Its resolved scene, relative to the study folder.
    pub scene: String,
    /// Camera A as calibrated: what the estimators use (never the renderer's truth).
    pub camera_a: Camera,
    /// The known launch time, s.
    pub t_launch_s: f64,
    /// The release point, m.
    pub release_point_m: [f64; 3],
    /// The nominal launch direction, a unit vector.
    pub nominal_direction: [f64; 3],
    /// The light barriers: the first's distance from the release along X and the
    /// spacing, m.
    pub barriers_m: [f64; 2],
    /// The gripper plane x = this, m.
    pub gripper_plane_x_m: f64,
    /// When the gantry is commanded (the `paper` policy's deadline), s.
    pub deadline_s: f64,
    /// The fewest detections the gantry acts on.
    pub min_detections: usize,
}

/// The two sidecar objects of a throw: its measurements and its truth.
pub(crate) fn unit_sidecars(outcome: &ThrowOutcome) -> Result<Vec<String>, String> {
    let inputs = &outcome.inputs;
    let record = outcome.record().ok_or("the throw has no record")?;
    let measured = SavedMeasurements {
        throw: 0,
        seed: 0,
        sweep_point: 0,
        t_launch_s: inputs.t_launch_s,
        v0_m_s: inputs.v0_m_s,
        barrier_times_s: inputs.barrier_times_s,
        detections: inputs
            .detections
            .iter()
            .map(|d| SavedDetection {
                t_s: d.t_s,
                u_px: d.u_px,
                v_px: d.v_px,
                t_arrival_s: d.t_s + inputs.latency_s,
            })
            .collect(),
    };
    let truth = SavedTruth {
        throw: 0,
        seed: 0,
        sweep_point: 0,
        t_pass_s: record.t_pass_s,
        pass_m: record.pass_true_m,
        v0_true_m_s: record.v0_true_m_s,
        in_reach: record.in_reach,
        frames_detected: record.frames_detected,
        pass_meas_m: record
            .pass_meas_y_m
            .zip(record.pass_meas_z_m)
            .map(|(y, z)| [y, z]),
    };
    Ok(vec![one_line(&measured)?, one_line(&truth)?])
}

/// A value as JSON on one line.
fn one_line<T: Serialize>(v: &T) -> Result<String, String> {
    serde_json::to_string(v).map_err(|e| e.to_string())
}

/// Writes `measurements/scene-K.toml` and `setup.json` for a study saving its
/// measurements (the calibrated camera is the loop's, so this calibrates if needed).
pub fn write_measurement_setup(
    runner: &BenchRunner,
    points: &[SweepPoint],
    dir: &Path,
) -> Result<(), BenchError> {
    let folder = dir.join("measurements");
    let io = |p: &Path, e: std::io::Error| BenchError::Io {
        path: p.to_owned(),
        source: e,
    };
    std::fs::create_dir_all(&folder).map_err(|e| io(&folder, e))?;
    let mut setups = Vec::with_capacity(points.len());
    for (p, scene) in points.iter().zip(runner.scenes()) {
        let name = scene_file(p.index);
        let path = dir.join(&name);
        let text = scene.to_toml()?;
        std::fs::write(&path, text).map_err(|e| io(&path, e))?;
        setups.push(SavedSetup {
            sweep_point: p.index,
            swept: p.overrides.iter().cloned().collect(),
            scene: name,
            camera_a: camera_a_for_loop(scene, runner.context())?,
            t_launch_s: scene.launcher.release_time_s,
            release_point_m: scene.launcher.release_point_m,
            nominal_direction: nominal_direction(scene),
            barriers_m: [
                scene.barriers.first_after_release_m,
                scene.barriers.spacing_m,
            ],
            gripper_plane_x_m: scene.gate.x_m,
            deadline_s: scene.launcher.release_time_s + scene.gantry.deadline_s,
            min_detections: scene.predictor.min_detections,
        });
    }
    let path = dir.join(SETUP_FILE);
    let text = serde_json::to_string_pretty(&setups).map_err(|source| BenchError::Json {
        what: "setup.json",
        source,
    })?;
    std::fs::write(&path, text + "\n").map_err(|e| io(&path, e))?;
    finish_measurements(dir)
}

/// What follows the JSON Lines once complete: with the cargo feature `parquet`, their
/// Parquet tables.
fn finish_measurements(dir: &Path) -> Result<(), BenchError> {
    #[cfg(feature = "parquet")]
    write_measurements_parquet(dir)?;
    #[cfg(not(feature = "parquet"))]
    let _ = dir;
    Ok(())
}

/// Copies a shard's `setup.json` and resolved scenes (every shard has the same: merge
/// checks their digest) into the merged study `to`.
pub fn copy_measurement_setup(from: &Path, to: &Path) -> Result<(), BenchError> {
    let io = |p: &Path, e: std::io::Error| BenchError::Io {
        path: p.to_owned(),
        source: e,
    };
    let setup = from.join(SETUP_FILE);
    let text = std::fs::read(&setup).map_err(|e| BenchError::Input {
        what: setup.display().to_string(),
        reason: format!("{e} (the shard did not finish)"),
    })?;
    let setups: Vec<SavedSetup> = serde_json::from_slice(&text).map_err(|e| BenchError::Input {
        what: setup.display().to_string(),
        reason: e.to_string(),
    })?;
    let target = to.join(SETUP_FILE);
    std::fs::write(&target, &text).map_err(|e| io(&target, e))?;
    for s in &setups {
        let (a, b) = (from.join(&s.scene), to.join(&s.scene));
        std::fs::copy(&a, &b).map_err(|e| io(&b, e))?;
    }
    finish_measurements(to)
}

/// Writes the Parquet tables of `dir`'s measurements and truth (cargo feature
/// `parquet`): `measurements.parquet` (per unit), `detections.parquet` (per detection)
/// and `truth.parquet` (per unit); docs/formats.md lists their columns.
#[cfg(feature = "parquet")]
pub fn write_measurements_parquet(dir: &Path) -> Result<(), BenchError> {
    use catchbench_study::parquet_table::{Cell, Kind, TableWriter};
    const KEY: [(&str, Kind); 3] = [
        ("throw", Kind::U64),
        ("seed", Kind::U64),
        ("sweep_point", Kind::U32),
    ];
    let key = |t: u64, s: u64, p: u32| [Cell::U64(t), Cell::U64(s), Cell::U32(p)];
    let with_key = |cols: &[(&'static str, Kind)]| -> Vec<(&'static str, Kind)> {
        KEY.iter().chain(cols).copied().collect()
    };
    let count = |n: usize| Cell::U32(u32::try_from(n).unwrap_or(u32::MAX));
    let mut units = TableWriter::create(
        &dir.join(MEASUREMENTS_PARQUET),
        &with_key(&[
            ("t_launch_s", Kind::F64),
            ("v0_m_s", Kind::OptF64),
            ("barrier_t1_s", Kind::OptF64),
            ("barrier_t2_s", Kind::OptF64),
            ("detections", Kind::U32),
        ]),
    )?;
    let mut detections = TableWriter::create(
        &dir.join(DETECTIONS_PARQUET),
        &with_key(&[
            ("index", Kind::U32),
            ("t_s", Kind::F64),
            ("u_px", Kind::F64),
            ("v_px", Kind::F64),
            ("t_arrival_s", Kind::F64),
        ]),
    )?;
    let path = dir.join(MEASUREMENTS_FILE);
    let mut lines = Lines::<SavedMeasurements>::open(&path)?;
    while let Some(m) = lines.next_any().map_err(|r| input(&path, r))? {
        let k = key(m.throw, m.seed, m.sweep_point);
        let b = m.barrier_times_s;
        let scalars = [
            Cell::F64(m.t_launch_s),
            Cell::OptF64(m.v0_m_s),
            Cell::OptF64(b.map(|b| b[0])),
            Cell::OptF64(b.map(|b| b[1])),
            count(m.detections.len()),
        ];
        units.push(&[&k[..], &scalars].concat())?;
        for (i, d) in m.detections.iter().enumerate() {
            let cells = [
                count(i),
                Cell::F64(d.t_s),
                Cell::F64(d.u_px),
                Cell::F64(d.v_px),
                Cell::F64(d.t_arrival_s),
            ];
            detections.push(&[&k[..], &cells].concat())?;
        }
    }
    units.finish()?;
    detections.finish()?;
    let mut truth = TableWriter::create(
        &dir.join(TRUTH_PARQUET),
        &with_key(&[
            ("t_pass_s", Kind::OptF64),
            ("pass_x_m", Kind::OptF64),
            ("pass_y_m", Kind::OptF64),
            ("pass_z_m", Kind::OptF64),
            ("v0_true_m_s", Kind::F64),
            ("in_reach", Kind::Bool),
            ("frames_detected", Kind::U32),
            ("pass_meas_y_m", Kind::OptF64),
            ("pass_meas_z_m", Kind::OptF64),
        ]),
    )?;
    let path = dir.join(TRUTH_FILE);
    let mut lines = Lines::<SavedTruth>::open(&path)?;
    while let Some(t) = lines.next_any().map_err(|r| input(&path, r))? {
        let pass = |i: usize| Cell::OptF64(t.pass_m.map(|p| p[i]));
        let meas = |i: usize| Cell::OptF64(t.pass_meas_m.map(|p| p[i]));
        let cells = [
            Cell::OptF64(t.t_pass_s),
            pass(0),
            pass(1),
            pass(2),
            Cell::F64(t.v0_true_m_s),
            Cell::Bool(t.in_reach),
            count(t.frames_detected),
            meas(0),
            meas(1),
        ];
        truth.push(&[&key(t.throw, t.seed, t.sweep_point)[..], &cells].concat())?;
    }
    truth.finish()?;
    Ok(())
}

/// A user-facing error about the file at `path`.
#[cfg(feature = "parquet")]
fn input(path: &Path, reason: String) -> BenchError {
    BenchError::Input {
        what: path.display().to_string(),
        reason,
    }
}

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
    let bad = |reason: String| BenchError::Input {
        what: dir.join("measurements").display().to_string(),
        reason,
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
fn read_predictions(path: &Path, points: usize) -> Result<(Vec<String>, Predictions), BenchError> {
    let csv = UserCsv::read(path, &["throw", "estimator", "y_m", "z_m"])?;
    let mut names: Vec<String> = Vec::new();
    let mut table = BTreeMap::new();
    for r in csv.rows() {
        let whole = |column: &str| -> Result<u64, BenchError> {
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
        return Err(BenchError::Input {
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
    let bad = |reason: String| BenchError::Input {
        what: path.display().to_string(),
        reason,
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

/// A sidecar read line by line, in unit order.
struct Lines<T> {
    path: PathBuf,
    reader: std::io::BufReader<std::fs::File>,
    line: u64,
    _t: std::marker::PhantomData<T>,
}

/// The unit key every sidecar line carries.
trait Keyed {
    fn key(&self) -> (u64, u32);
}
impl Keyed for SavedTruth {
    fn key(&self) -> (u64, u32) {
        (self.throw, self.sweep_point)
    }
}
impl Keyed for SavedMeasurements {
    fn key(&self) -> (u64, u32) {
        (self.throw, self.sweep_point)
    }
}

impl<T: for<'de> Deserialize<'de> + Keyed> Lines<T> {
    fn open(path: &Path) -> Result<Self, BenchError> {
        let file = std::fs::File::open(path).map_err(|e| BenchError::Input {
            what: path.display().to_string(),
            reason: format!("{e} (was the study run with --save-measurements?)"),
        })?;
        Ok(Self {
            path: path.to_owned(),
            reader: std::io::BufReader::new(file),
            line: 0,
            _t: std::marker::PhantomData,
        })
    }

    /// The next line, if any.
    fn next_any(&mut self) -> Result<Option<T>, String> {
        let mut text = String::new();
        self.line += 1;
        let at = format!("{}:{}", self.path.display(), self.line);
        let n = self
            .reader
            .read_line(&mut text)
            .map_err(|e| format!("{at}: {e}"))?;
        if n == 0 {
            return Ok(None);
        }
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| format!("{at}: {e}"))
    }

    /// The next line, which must be unit (throw, sweep point).
    fn next_of(&mut self, throw: u64, point: u32) -> Result<T, String> {
        let at = format!("{}:{}", self.path.display(), self.line + 1);
        let v = self
            .next_any()?
            .ok_or_else(|| format!("{at}: ends before throw {throw} sweep point {point}"))?;
        if v.key() != (throw, point) {
            let (t, p) = v.key();
            return Err(format!(
                "{at}: throw {t} sweep point {p} where throw {throw} sweep point {point} was expected"
            ));
        }
        Ok(v)
    }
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
