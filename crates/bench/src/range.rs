//! The range experiment of Section II: N throws through the gate, no catching; where
//! they pass (eq. 1's ranges). Throw i of a range run with seed S is physically the
//! same throw as throw i of a study with seed S.

use std::fmt::Write as _;
use std::path::Path;

use catchbench_camera::Point3;
use catchbench_predict::spatial;
use catchbench_render::Renderer;
use catchbench_scene::Scene;
use catchbench_study::throw_seed;
use catchbench_vision::strip::find_trigger;
use catchbench_vision::{Hint, Tracker};
use serde::Serialize;

use crate::BenchError;
use crate::calibration::camera_a_for_loop;
use crate::camera_b::{
    BSeeds, b_frame_times, b_requests, detect_b, expected_passage_s, plane_line,
    widen_until_trigger,
};
use crate::throw::{CameraAShots, PhysicsThrow, camera_a_seeds, physics_throw};
use catchbench_recorded::RecordedError;
use catchbench_recorded::params::tracker_params;

/// One passage through the gate plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Passage {
    /// Throw index.
    pub throw: u64,
    /// Crossing time, s.
    pub t_pass_s: f64,
    /// Horizontal crossing position, m.
    pub y_m: f64,
    /// Vertical crossing position, m.
    pub z_m: f64,
    /// True launch speed along X, m/s.
    pub v0_true_m_s: f64,
    /// What cameras B and A measured (`--observe` only).
    pub observed: Option<ObservedPassage>,
}

/// One passage as camera B's trigger and camera A's triggered shot measured it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ObservedPassage {
    /// Exposure mid-time of the B frame that fired the trigger, s (none: B never saw
    /// the ball's centre reach the plane).
    pub t_trigger_s: Option<f64>,
    /// Exposure mid-time of camera A's triggered shot, s.
    pub t_shot_a_s: Option<f64>,
    /// Crossing time from B's frames, s.
    pub t_pass_meas_s: Option<f64>,
    /// Measured horizontal passage (A's calibrated ray met with the gate plane), m.
    pub y_meas_m: Option<f64>,
    /// Measured vertical passage, m.
    pub z_meas_m: Option<f64>,
}

/// Mean and standard deviation (n - 1) of some values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanSd {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for fewer than 2 values).
    pub sd: f64,
    /// Number of values.
    pub n: u64,
}

impl MeanSd {
    fn of(v: impl Iterator<Item = f64> + Clone) -> Self {
        let n = v.clone().count();
        let mean = v.clone().sum::<f64>() / n.max(1) as f64;
        let ss: f64 = v.map(|x| (x - mean).powi(2)).sum();
        Self {
            mean,
            sd: if n > 1 {
                (ss / (n - 1) as f64).sqrt()
            } else {
                0.0
            },
            n: n as u64,
        }
    }
}

/// The measurement's error against the truth (`range.json`'s `measurement`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeasurementSummary {
    /// Passages camera B triggered on.
    pub triggered: u64,
    /// Passages measured (the triggered shot's detection met the plane).
    pub measured: u64,
    /// Measured minus true passage, horizontal, m.
    pub err_y_m: MeanSd,
    /// Measured minus true passage, vertical, m.
    pub err_z_m: MeanSd,
    /// Trigger frame's mid-time minus the true crossing, s.
    pub trigger_delay_s: MeanSd,
    /// B's crossing time minus the true crossing, s.
    pub err_t_pass_s: MeanSd,
    /// Eq. 1's horizontal range of the measured passages, m.
    pub range_y_meas_m: f64,
    /// Eq. 1's vertical range of the measured passages, m.
    pub range_z_meas_m: f64,
}

/// Eq. 1's ranges and the mean passage (`range.json`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RangeSummary {
    /// Mean horizontal passage, m.
    pub mean_y_m: f64,
    /// Mean vertical passage, m.
    pub mean_z_m: f64,
    /// |max(Y) - min(Y)|, m (eq. 1).
    pub range_y_m: f64,
    /// |max(Z) - min(Z)|, m (eq. 1).
    pub range_z_m: f64,
    /// Throws that crossed the gate.
    pub throws: u64,
    /// Throws that did not (landed first).
    pub lost: u64,
    /// The measurement's error (`--observe` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measurement: Option<MeasurementSummary>,
}

/// Runs `throws` physics-only throws of `scene`. With `observe` (a renderer of the
/// scene), each passage is also measured the paper's way: camera B's strip frames
/// around the passage, its trigger, camera A's triggered shot (a full frame, the
/// tracker searching all of it) and A's calibrated ray met with the gate plane.
pub fn range_experiment(
    scene: &Scene,
    throws: u64,
    seed: u64,
    mut observe: Option<&mut Renderer>,
) -> Result<(Vec<Passage>, RangeSummary), BenchError> {
    let mut passages = Vec::new();
    let mut lost = 0;
    for i in 0..throws {
        let s = throw_seed(seed, i);
        let p = physics_throw(scene, s)?;
        let observed = match observe.as_deref_mut() {
            Some(r) => Some(observe_passage(scene, s, &p, r)?),
            None => None,
        };
        match p.flight.gate() {
            Some(g) => passages.push(Passage {
                throw: i,
                t_pass_s: g.t_s,
                y_m: g.position_m[1],
                z_m: g.position_m[2],
                v0_true_m_s: p.flight.states().first().map_or(0.0, |s| s.velocity_m_s[0]),
                observed,
            }),
            None => lost += 1,
        }
    }
    let n = passages.len().max(1) as f64;
    let (mut y0, mut y1, mut z0, mut z1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in &passages {
        y0 = y0.min(p.y_m);
        y1 = y1.max(p.y_m);
        z0 = z0.min(p.z_m);
        z1 = z1.max(p.z_m);
    }
    let summary = RangeSummary {
        mean_y_m: passages.iter().map(|p| p.y_m).sum::<f64>() / n,
        mean_z_m: passages.iter().map(|p| p.z_m).sum::<f64>() / n,
        range_y_m: if passages.is_empty() {
            0.0
        } else {
            (y1 - y0).abs()
        },
        range_z_m: if passages.is_empty() {
            0.0
        } else {
            (z1 - z0).abs()
        },
        throws: passages.len() as u64,
        lost,
        measurement: observe.is_some().then(|| measurement_summary(&passages)),
    };
    Ok((passages, summary))
}

fn measurement_summary(passages: &[Passage]) -> MeasurementSummary {
    let obs = || passages.iter().filter_map(|p| p.observed.map(|o| (p, o)));
    let measured = || obs().filter_map(|(p, o)| o.y_meas_m.zip(o.z_meas_m).map(|m| (p, m)));
    let span = |v: Vec<f64>| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
        }
    };
    MeasurementSummary {
        triggered: obs().filter(|(_, o)| o.t_trigger_s.is_some()).count() as u64,
        measured: measured().count() as u64,
        err_y_m: MeanSd::of(measured().map(|(p, (y, _))| y - p.y_m)),
        err_z_m: MeanSd::of(measured().map(|(p, (_, z))| z - p.z_m)),
        trigger_delay_s: MeanSd::of(
            obs().filter_map(|(p, o)| o.t_trigger_s.map(|t| t - p.t_pass_s)),
        ),
        err_t_pass_s: MeanSd::of(
            obs().filter_map(|(p, o)| o.t_pass_meas_s.map(|t| t - p.t_pass_s)),
        ),
        range_y_meas_m: span(measured().map(|(_, (y, _))| y).collect()),
        range_z_meas_m: span(measured().map(|(_, (_, z))| z).collect()),
    }
}

/// Camera B's frames around the passage, its trigger, and camera A's triggered shot.
fn observe_passage(
    scene: &Scene,
    seed: u64,
    p: &PhysicsThrow,
    renderer: &mut Renderer,
) -> Result<ObservedPassage, BenchError> {
    let mut out = ObservedPassage {
        t_trigger_s: None,
        t_shot_a_s: None,
        t_pass_meas_s: None,
        y_meas_m: None,
        z_meas_m: None,
    };
    let b = scene.cameras.b.as_ref().ok_or_else(|| BenchError::Scene {
        scene: scene.name.clone(),
        reason: "observing the passage needs a [cameras.b]".to_owned(),
    })?;
    if !scene.object.kind.is_sphere() {
        return Err(BenchError::Scene {
            scene: scene.name.clone(),
            reason: format!(
                "the renderer and the tracker handle spheres only, not a {:?}; run the range experiment without --observe",
                scene.object.kind
            ),
        });
    }
    let v0 = p.barriers.speed_m_s(scene.barriers.spacing_m);
    let t_nominal = scene.launcher.release_time_s;
    let seeds = BSeeds::new(seed);
    let Some(t_expected) = expected_passage_s(scene, v0) else {
        return Ok(out);
    };
    let times = b_frame_times(scene, b, t_expected);
    let frames = renderer.render(&b_requests(b, &p.flight, &times, &seeds, t_nominal))?;
    let frames = widen_until_trigger(renderer, scene, b, &p.flight, &seeds, t_expected, frames)?;
    let obs = detect_b(b, &frames);
    let Some(tr) = plane_line(&b.camera(), scene).and_then(|l| find_trigger(&obs, &l)) else {
        return Ok(out);
    };
    let t_shot = tr.t_frame_s + b.trigger_latency_s;
    out.t_trigger_s = Some(tr.t_frame_s);
    out.t_pass_meas_s = tr.t_cross_s;
    out.t_shot_a_s = Some(t_shot);
    // Camera A's shot and its background, full frames, on the loop's seeds. The range
    // experiment's gate has no gripper.
    let shots = CameraAShots::new(scene, &p.flight, None);
    let full = shots.full();
    let mut two = renderer
        .render(&[
            shots.request(t_nominal, false, camera_a_seeds(seed, 0).0, full),
            shots.request(t_shot, true, seeds.shot(), full),
        ])?
        .into_iter();
    let (Some(bg), Some(shot)) = (two.next(), two.next()) else {
        return Ok(out);
    };
    // The calibrated camera A (Section V: "camera calibration was performed"); the
    // tracker searches the whole frame at the radius the gate's depth gives.
    let cal = camera_a_for_loop(scene, renderer.context())?;
    let gate = Point3::new(
        scene.gate.x_m,
        scene.gantry.center_m[0],
        scene.gantry.center_m[1],
    );
    let Ok(radius_px) = cal.apparent_radius_px(&gate, scene.object.radius_m) else {
        return Ok(out);
    };
    let (w, h) = shots.size_px();
    let mut tracker = Tracker::new(w, h, tracker_params(scene));
    let hint = Hint {
        radius_px,
        center_px: None,
    };
    if let Some(d) = tracker.detect(&shot, &bg, &hint, seeds.shot_tracker())?
        && let Ok(m) = spatial::spatial_position(&cal, d.u_px, d.v_px, scene.gate.x_m)
    {
        out.y_meas_m = Some(m[1]);
        out.z_meas_m = Some(m[2]);
    }
    Ok(out)
}

/// The header of `passages.csv` (docs/formats.md).
pub const PASSAGES_HEADER: &str = "throw,t_pass_s,y_m,z_m,v0_true_m_s";
/// The columns `range --observe` appends to [`PASSAGES_HEADER`].
pub const PASSAGES_OBSERVED_HEADER: &str =
    "t_trigger_s,t_shot_a_s,t_pass_meas_s,y_meas_m,z_meas_m,err_y_meas_m,err_z_meas_m";

/// Writes passages.csv, range.json and the scatter plot (range.png, range.svg).
pub fn write_range(
    dir: &Path,
    scene: &Scene,
    passages: &[Passage],
    summary: &RangeSummary,
) -> Result<(), BenchError> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| BenchError::from(RecordedError::Io { path, source })
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let observed = summary.measurement.is_some();
    let mut csv = String::from(PASSAGES_HEADER);
    if observed {
        csv.push(',');
        csv.push_str(PASSAGES_OBSERVED_HEADER);
    }
    csv.push('\n');
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for p in passages {
        let _ = write!(
            csv,
            "{},{},{},{},{}",
            p.throw, p.t_pass_s, p.y_m, p.z_m, p.v0_true_m_s
        );
        if observed {
            let o = p.observed;
            let f = |g: fn(&ObservedPassage) -> Option<f64>| opt(o.as_ref().and_then(g));
            let _ = write!(
                csv,
                ",{},{},{},{},{},{},{}",
                f(|o| o.t_trigger_s),
                f(|o| o.t_shot_a_s),
                f(|o| o.t_pass_meas_s),
                f(|o| o.y_meas_m),
                f(|o| o.z_meas_m),
                opt(o.and_then(|o| o.y_meas_m).map(|y| y - p.y_m)),
                opt(o.and_then(|o| o.z_meas_m).map(|z| z - p.z_m)),
            );
        }
        csv.push('\n');
    }
    let p = dir.join("passages.csv");
    std::fs::write(&p, csv).map_err(io(&p))?;
    let json = serde_json::to_string_pretty(summary).map_err(|source| BenchError::Json {
        what: "range.json",
        source,
    })?;
    let p = dir.join("range.json");
    std::fs::write(&p, json + "\n").map_err(io(&p))?;
    let pts: Vec<(f64, f64)> = passages
        .iter()
        .map(|p| (1e3 * p.y_m, 1e3 * p.z_m))
        .collect();
    let title = format!(
        "{}: {} passages, range {:.0} x {:.0} mm",
        scene.name,
        summary.throws,
        1e3 * summary.range_y_m,
        1e3 * summary.range_z_m
    );
    catchbench_study::write_passage_scatter(dir, "range", &title, &pts).map_err(|e| {
        BenchError::from(RecordedError::Io {
            path: dir.join("range.png"),
            source: std::io::Error::other(e.to_string()),
        })
    })
}
