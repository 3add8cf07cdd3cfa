//! `study --save-measurements`: what the estimators saw, written per throw, which
//! `catchbench score` (the `score` module) scores predictions made elsewhere on.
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

use std::collections::BTreeMap;
use std::io::BufRead as _;
use std::path::{Path, PathBuf};

use catchbench_camera::Camera;
use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::throw::ThrowOutcome;
use catchbench_recorded::RecordedError;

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

/// What follows the JSON Lines once complete: with the cargo feature `parquet`, their
/// Parquet tables.
pub(crate) fn finish_measurements(dir: &Path) -> Result<(), BenchError> {
    #[cfg(feature = "parquet")]
    write_measurements_parquet(dir)?;
    #[cfg(not(feature = "parquet"))]
    let _ = dir;
    Ok(())
}

/// Copies a shard's `setup.json` and resolved scenes (every shard has the same: merge
/// checks their digest) into the merged study `to`.
pub fn copy_measurement_setup(from: &Path, to: &Path) -> Result<(), BenchError> {
    let io = |p: &Path, e: std::io::Error| {
        BenchError::from(RecordedError::Io {
            path: p.to_owned(),
            source: e,
        })
    };
    let setup = from.join(SETUP_FILE);
    let text = std::fs::read(&setup).map_err(|e| {
        BenchError::from(RecordedError::Input {
            what: setup.display().to_string(),
            reason: format!("{e} (the shard did not finish)"),
        })
    })?;
    let setups: Vec<SavedSetup> = serde_json::from_slice(&text).map_err(|e| {
        BenchError::from(RecordedError::Input {
            what: setup.display().to_string(),
            reason: e.to_string(),
        })
    })?;
    let target = to.join(SETUP_FILE);
    std::fs::write(&target, &text).map_err(|e| io(&target, e))?;
    for s in &setups {
        let (a, b) = (from.join(&s.scene), to.join(&s.scene));
        std::fs::copy(&a, &b).map_err(|e| io(&b, e))?;
    }
    finish_measurements(to)
}

/// A sidecar read line by line, in unit order.
pub(crate) struct Lines<T> {
    path: PathBuf,
    reader: std::io::BufReader<std::fs::File>,
    line: u64,
    _t: std::marker::PhantomData<T>,
}

/// The unit key every sidecar line carries.
pub(crate) trait Keyed {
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
    pub(crate) fn open(path: &Path) -> Result<Self, BenchError> {
        let file = std::fs::File::open(path).map_err(|e| {
            BenchError::from(RecordedError::Input {
                what: path.display().to_string(),
                reason: format!("{e} (was the study run with --save-measurements?)"),
            })
        })?;
        Ok(Self {
            path: path.to_owned(),
            reader: std::io::BufReader::new(file),
            line: 0,
            _t: std::marker::PhantomData,
        })
    }

    /// The next line, if any.
    pub(crate) fn next_any(&mut self) -> Result<Option<T>, String> {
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
    pub(crate) fn next_of(&mut self, throw: u64, point: u32) -> Result<T, String> {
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
    BenchError::from(RecordedError::Input {
        what: path.display().to_string(),
        reason,
    })
}
