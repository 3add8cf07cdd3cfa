//! The closed-loop throw as a study runner: each worker thread owns a renderer on the
//! shared GPU context, and every sweep point's scene is resolved and validated before
//! the study starts.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use catchbench_render::{GpuContext, Renderer};
use catchbench_scene::{Override, Scene, SceneError, load_scene, parse_override};

use crate::ball_set::{in_turn_ball, scene_of_study_throw};
use catchbench_study::{SweepPoint, ThrowRow, ThrowRunner, ThrowWorker, Unit, UnitOutput};

use crate::BenchError;
use crate::calibration::camera_a_for_loop;
use crate::measurements::{SETUP_FILE, SavedSetup, finish_measurements, scene_file, unit_sidecars};
use crate::setup::render_geometry;
use crate::throw::nominal_direction;
use crate::throw::{ThrowOptions, ThrowRecord, run_throw_batch};
use catchbench_recorded::RecordedError;
use catchbench_recorded::registry::EstimatorRegistry;

/// The throws a study's worker runs together in lockstep unless told otherwise
/// (`study --batch`): on llvmpipe, 16 keep the renderer's threads busy where one
/// throw's small submissions leave them waiting (docs/throughput.md).
pub const STUDY_BATCH: usize = 16;

/// The bench's throw runner for `catchbench study`.
#[derive(Debug)]
pub struct BenchRunner {
    ctx: GpuContext,
    /// The resolved scene of each sweep point, by sweep-point index.
    scenes: Vec<Scene>,
    /// The estimators a study may name.
    registry: EstimatorRegistry,
    /// Whether each unit also returns what the estimators saw and the truth
    /// ([`crate::measurement_sidecars`]).
    save_measurements: bool,
}

impl BenchRunner {
    /// Resolves the scene of every sweep point (base overrides, then the point's own,
    /// then `--ideal`), validating each: a bad sweep value is an error before any throw.
    pub fn new(
        ctx: GpuContext,
        scene_path: &Path,
        overrides: &[Override],
        ideal: bool,
        points: &[SweepPoint],
    ) -> Result<Self, SceneError> {
        let mut scenes = Vec::with_capacity(points.len());
        for p in points {
            let mut all = overrides.to_vec();
            for (k, v) in &p.overrides {
                let mut o = parse_override(&format!("{k}={v}"))?;
                o.raw = format!("(--sweep) {k}={v}");
                all.push(o);
            }
            let mut scene = load_scene(scene_path, &all)?;
            if ideal {
                scene.idealize();
            }
            scenes.push(scene);
        }
        Ok(Self {
            ctx,
            scenes,
            registry: EstimatorRegistry::builtin(),
            save_measurements: false,
        })
    }

    /// The resolved scenes, one per sweep point.
    pub fn scenes(&self) -> &[Scene] {
        &self.scenes
    }

    /// These estimators instead of the built-in ones (`registry` may include them).
    pub fn with_registry(self, registry: EstimatorRegistry) -> Self {
        Self { registry, ..self }
    }

    /// Each unit also returns its measurements and truth, for the study's
    /// [`crate::measurement_sidecars`] (`study --save-measurements`).
    pub fn saving_measurements(self) -> Self {
        Self {
            save_measurements: true,
            ..self
        }
    }

    /// The estimators a study may name.
    pub fn registry(&self) -> &EstimatorRegistry {
        &self.registry
    }

    /// The GPU context the workers render on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }
}

/// FNV-1a 64 of the resolved scenes: a study's identity for resume and merge.
pub fn scene_digest(scenes: &[Scene]) -> Result<String, SceneError> {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for s in scenes {
        for b in s.to_toml()?.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    Ok(format!("fnv1a64:{h:016x}"))
}

struct BenchWorker<'a> {
    runner: &'a BenchRunner,
    /// One renderer per sweep point (its static geometry may differ).
    renderers: HashMap<u32, Renderer>,
}

impl ThrowRunner for BenchRunner {
    fn worker(&self) -> Result<Box<dyn ThrowWorker + '_>, String> {
        Ok(Box::new(BenchWorker {
            runner: self,
            renderers: HashMap::new(),
        }))
    }
}

impl ThrowWorker for BenchWorker<'_> {
    fn run(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<Vec<ThrowRow>, String> {
        Ok(self.run_unit(index, seed, point, estimators)?.rows)
    }

    fn run_unit(
        &mut self,
        index: u64,
        seed: u64,
        point: &SweepPoint,
        estimators: &[String],
    ) -> Result<UnitOutput, String> {
        self.run_at_point(point, &[(index, seed)], estimators)?
            .pop()
            .ok_or_else(|| format!("no outcome for throw seed {seed}"))
    }

    /// The batch's throws at each of its sweep points in lockstep (a point's throws
    /// share its renderer).
    fn run_batch(
        &mut self,
        units: &[Unit<'_>],
        estimators: &[String],
    ) -> Vec<Result<UnitOutput, String>> {
        let mut out: Vec<Option<Result<UnitOutput, String>>> = units.iter().map(|_| None).collect();
        let mut points: Vec<&SweepPoint> = units.iter().map(|u| u.point).collect();
        points.sort_by_key(|p| p.index);
        points.dedup_by_key(|p| p.index);
        for point in points {
            let at: Vec<usize> = (0..units.len())
                .filter(|&k| units[k].point.index == point.index)
                .collect();
            let throws: Vec<(u64, u64)> = at
                .iter()
                .map(|&k| (units[k].index, units[k].seed))
                .collect();
            match self.run_at_point(point, &throws, estimators) {
                Ok(outputs) if outputs.len() == at.len() => {
                    for (&k, o) in at.iter().zip(outputs) {
                        out[k] = Some(Ok(o));
                    }
                }
                Ok(outputs) => {
                    let e = format!("{} outcomes for {} throws", outputs.len(), at.len());
                    for &k in &at {
                        out[k] = Some(Err(e.clone()));
                    }
                }
                Err(e) => {
                    for &k in &at {
                        out[k] = Some(Err(e.clone()));
                    }
                }
            }
        }
        out.into_iter()
            .map(|o| o.unwrap_or_else(|| Err("a unit of the batch was not run".to_owned())))
            .collect()
    }
}

impl BenchWorker<'_> {
    /// Throws `(index, seed)` at sweep point `point`, in lockstep on the point's
    /// renderer; under a ball set thrown in turn, the throws of each ball together, each
    /// on its ball (`balls.ball`, throw i's ball i mod n).
    fn run_at_point(
        &mut self,
        point: &SweepPoint,
        throws: &[(u64, u64)],
        estimators: &[String],
    ) -> Result<Vec<UnitOutput>, String> {
        let scene = self
            .runner
            .scenes
            .get(point.index as usize)
            .ok_or_else(|| format!("no scene for sweep point {}", point.index))?;
        let mut balls: Vec<Option<u32>> = throws.iter().map(|t| in_turn_ball(scene, t.0)).collect();
        balls.sort_unstable();
        balls.dedup();
        let mut out: Vec<Option<UnitOutput>> = throws.iter().map(|_| None).collect();
        for ball in balls {
            let at: Vec<usize> = (0..throws.len())
                .filter(|&k| in_turn_ball(scene, throws[k].0) == ball)
                .collect();
            let on_ball = scene_of_study_throw(scene, throws[at[0]].0);
            let seeds: Vec<u64> = at.iter().map(|&k| throws[k].1).collect();
            for (&k, o) in at
                .iter()
                .zip(self.run_seeds(point, on_ball, &seeds, estimators)?)
            {
                out[k] = Some(o);
            }
        }
        out.into_iter()
            .map(|o| o.ok_or_else(|| "a throw of the batch was not run".to_owned()))
            .collect()
    }

    /// Throws `seeds` of `scene` (sweep point `point`'s) in lockstep on the point's
    /// renderer.
    fn run_seeds(
        &mut self,
        point: &SweepPoint,
        scene: Scene,
        seeds: &[u64],
        estimators: &[String],
    ) -> Result<Vec<UnitOutput>, String> {
        let scene = &scene;
        let ests = self.runner.registry.make(estimators, scene)?;
        let renderer = match self.renderers.entry(point.index) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(
                Renderer::new(&self.runner.ctx, &render_geometry(scene))
                    .map_err(|e| e.to_string())?,
            ),
        };
        let opts = ThrowOptions::STUDY;
        let outcomes =
            run_throw_batch(scene, seeds, renderer, opts, &ests).map_err(|e| e.to_string())?;
        outcomes
            .iter()
            .map(|outcome| {
                let sidecars = if self.runner.save_measurements {
                    unit_sidecars(outcome)?
                } else {
                    Vec::new()
                };
                Ok(UnitOutput {
                    rows: outcome.records.iter().map(row).collect(),
                    sidecars,
                })
            })
            .collect()
    }
}

/// A study row from a throw record (the engine fills in throw, seed, point, swept).
pub fn row(r: &ThrowRecord) -> ThrowRow {
    ThrowRow {
        estimator: r.estimator.clone(),
        caught: r.caught,
        miss_reason: r.miss_reason.map(|m| m.as_str().to_owned()),
        err_y_m: r.err_y_m,
        err_z_m: r.err_z_m,
        pass_y_m: r.pass_true_m.map(|p| p[1]),
        pass_z_m: r.pass_true_m.map(|p| p[2]),
        pred_y_m: r.pass_pred_m.map(|p| p[1]),
        pred_z_m: r.pass_pred_m.map(|p| p[2]),
        v0_true_m_s: r.v0_true_m_s,
        v0_measured_m_s: r.v0_measured_m_s,
        frames_detected: u32::try_from(r.frames_detected).unwrap_or(u32::MAX),
        gripper_err_y_m: r.gripper_err_m.map(|g| g[0]),
        gripper_err_z_m: r.gripper_err_m.map(|g| g[1]),
        in_reach: r.in_reach,
        pass_meas_y_m: r.pass_meas_y_m,
        pass_meas_z_m: r.pass_meas_z_m,
        err_meas_y_m: r.err_meas_y_m,
        err_meas_z_m: r.err_meas_z_m,
        obs_err_y_m: r.obs_err_m.map(|e| e[0]),
        obs_err_z_m: r.obs_err_m.map(|e| e[1]),
        ..ThrowRow::default()
    }
}

/// Where a study's report ends up.
pub fn report_index(dir: &Path) -> PathBuf {
    dir.join("report").join("index.html")
}

/// Writes `measurements/scene-K.toml` and `setup.json` for a study saving its
/// measurements (the calibrated camera is the loop's, so this calibrates if needed).
pub fn write_measurement_setup(
    runner: &BenchRunner,
    points: &[SweepPoint],
    dir: &Path,
) -> Result<(), BenchError> {
    let folder = dir.join("measurements");
    let io = |p: &Path, e: std::io::Error| {
        BenchError::from(RecordedError::Io {
            path: p.to_owned(),
            source: e,
        })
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
