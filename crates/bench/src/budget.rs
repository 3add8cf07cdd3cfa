//! The error budget (`catchbench budget`): for each noise source, the same throws are
//! rerun with only that source switched off (what it costs from the full scene) and
//! with only it switched on (what it costs alone, from the ideal scene). Common random
//! numbers make the comparisons paired: throw i has the same seed in every run, so a
//! difference in catches is the source's doing, and its interval is the paired one.

use std::path::{Path, PathBuf};

use catchbench_render::GpuContext;
use catchbench_scene::{Device, LaunchModel, Override, Scene, parse_override};
use catchbench_study::stats::ErrorStats as AxisStats;
use catchbench_study::{
    RunOptions, StudySpec, ThrowRow, run_study, summarize, sweep_points, wilson_interval,
};
use serde::Serialize;

use crate::BenchError;
use crate::study::{BenchRunner, scene_digest};
use catchbench_recorded::RecordedError;

/// A noise source and the `--set` overrides that switch it off.
#[derive(Clone, Debug)]
pub struct Source {
    /// Its name in the table.
    pub name: &'static str,
    /// Overrides that switch it off.
    pub off: Vec<String>,
}

/// The budget's sources for this scene (the launch scatter depends on the device).
pub fn sources(scene: &Scene) -> Vec<Source> {
    let l = &scene.launcher;
    let launch: Vec<&str> = match (l.model, l.device) {
        (LaunchModel::Spring, Device::A) => vec![
            "launcher.device_a.spring_energy_sd_rel=0",
            "launcher.device_a.release_timing_sd_s=0",
            "launcher.device_a.lateral_wobble_sd_rad=0",
        ],
        (LaunchModel::Spring, Device::B) => vec![
            "launcher.device_b.latch_jitter_sd_s=0",
            "launcher.device_b.spring_energy_sd_rel=0",
            "launcher.device_b.ram_face_offset_sd_m=0",
            "launcher.device_b.rail_play_sd_rad=0",
        ],
        (LaunchModel::Simple, _) => vec![
            "launcher.speed_sd_m_s=0",
            "launcher.elevation_sd_rad=0",
            "launcher.azimuth_sd_rad=0",
            "launcher.release_time_sd_s=0",
        ],
    };
    let own = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
    let mut sources = vec![
        Source {
            name: "launch scatter",
            off: own(&launch),
        },
        Source {
            name: "drag scatter",
            off: own(&["air.drag_coefficient_sd=0"]),
        },
        Source {
            name: "turbulence",
            off: own(&["air.turbulence=false"]),
        },
        Source {
            name: "barrier timing",
            off: own(&[
                "barriers.timer_jitter_sd_s=0",
                "barriers.fault_probability=0",
            ]),
        },
        Source {
            name: "pixel noise",
            off: own(&["cameras.a.sensor.noise=false"]),
        },
        Source {
            name: "calibration error",
            off: own(&["cameras.a.calibration=\"ground_truth\""]),
        },
        Source {
            name: "processing latency",
            off: own(&["predictor.processing_latency_s=0"]),
        },
    ];
    // The real images' centre error and camera A's faults exist only where a scene sets
    // them (a fitted one, a fault study).
    let set = |v: Option<f64>| v.is_some_and(|x| x > 0.0);
    let a = &scene.cameras.a;
    let bumped = a.bump_deg.is_some_and(|d| d != [0.0; 3])
        || a.bump_mm.is_some_and(|d| d != [0.0; 3])
        || set(a.bump_sd_deg)
        || set(a.bump_sd_mm);
    let optional: [(&'static str, bool, &[&str]); 6] = [
        (
            "centre error",
            set(scene.tracker.centre_noise_px),
            &["tracker.centre_noise_px=0"],
        ),
        (
            "dropped frames",
            set(a.drop_probability),
            &["cameras.a.drop_probability=0"],
        ),
        (
            "timestamp jitter",
            set(a.timestamp_jitter_sd_s),
            &["cameras.a.timestamp_jitter_sd_s=0"],
        ),
        (
            "camera bumped",
            bumped,
            &[
                "cameras.a.bump_deg=[0.0, 0.0, 0.0]",
                "cameras.a.bump_mm=[0.0, 0.0, 0.0]",
                "cameras.a.bump_sd_deg=0",
                "cameras.a.bump_sd_mm=0",
            ],
        ),
        (
            "lighting",
            crate::faults::lighting_fault_set(a),
            &[
                "cameras.a.light_step_probability=0",
                "cameras.a.light_flicker_amplitude=0",
            ],
        ),
        (
            "late barrier edges",
            set(scene.barriers.late_edge_probability),
            &["barriers.late_edge_probability=0"],
        ),
    ];
    for (name, on, off) in optional {
        if on {
            sources.push(Source {
                name,
                off: own(off),
            });
        }
    }
    sources
}

/// A paired comparison of catches: this configuration against a reference.
#[derive(Clone, Debug, Serialize)]
pub struct Paired {
    /// Catches here.
    pub caught: u64,
    /// Catch rate and its Wilson 95 % interval.
    pub catch_rate: f64,
    /// Wilson 95 % interval of the catch rate.
    pub catch_rate_ci95: [f64; 2],
    /// Catches here minus catches in the reference (same throws).
    pub delta_caught: i64,
    /// 95 % interval of the paired difference in catch rate (Wald, on discordant pairs).
    pub delta_rate_ci95: [f64; 2],
    /// The prediction's errors against the true passage in this configuration: which
    /// axis a source costs (catches alone mix the two axes and the gantry's reach).
    pub errors: PredictionErrors,
}

/// The prediction error (predicted minus true passage) of one configuration, from the
/// study's own summary of its throws ([`catchbench_study::summarize`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PredictionErrors {
    /// Throws with both prediction errors defined.
    pub predicted: u64,
    /// RMS horizontal error, m.
    pub rms_y_m: f64,
    /// RMS vertical error, m.
    pub rms_z_m: f64,
    /// Share of the configuration's throws within 12.5 mm horizontally (summary.json's
    /// `within_12_5mm_y_rate`).
    pub within_12_5mm_y: f64,
    /// Share of the configuration's throws within 12.5 mm vertically.
    pub within_12_5mm_z: f64,
}

impl PredictionErrors {
    fn of(rows: &[ThrowRow]) -> Self {
        let Some(g) = summarize(rows).groups.into_iter().next() else {
            return Self::default();
        };
        // RMS from the mean and the sample SD: sqrt(mean^2 + sd^2 (n - 1) / n).
        let rms = |e: &AxisStats| match (e.n, e.mean_m) {
            (n @ 1.., Some(mean)) => {
                let sd = e.sd_m.unwrap_or(0.0);
                (mean * mean + sd * sd * (n - 1) as f64 / n as f64).sqrt()
            }
            _ => 0.0,
        };
        Self {
            predicted: g.with_error,
            rms_y_m: rms(&g.err_y_m),
            rms_z_m: rms(&g.err_z_m),
            within_12_5mm_y: g.within_12_5mm_y_rate.rate,
            within_12_5mm_z: g.within_12_5mm_z_rate.rate,
        }
    }
}

/// One row of the budget.
#[derive(Clone, Debug, Serialize)]
pub struct BudgetRow {
    /// The source.
    pub source: String,
    /// With only this source off, against everything on: catches it costs.
    pub only_off: Paired,
    /// With only this source on, against everything off: catches it costs alone.
    pub only_on: Paired,
}

/// The whole budget (`budget.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Budget {
    /// Throws per configuration.
    pub throws: u64,
    /// Estimator evaluated.
    pub estimator: String,
    /// Catches with every source on (the scene as it is).
    pub all_on: Paired,
    /// Catches with every source of the table off (no scatter, no turbulence, no noise,
    /// a perfect calibration, no latency).
    pub all_off: Paired,
    /// One row per source.
    pub rows: Vec<BudgetRow>,
}

fn rows(dir: &Path, estimator: &str) -> Result<Vec<ThrowRow>, BenchError> {
    let path = dir.join(catchbench_study::THROWS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| {
        BenchError::from(RecordedError::Io {
            path: path.clone(),
            source,
        })
    })?;
    text.lines()
        .skip(1)
        .map(|l| ThrowRow::from_csv_line(l, &[]))
        .filter(|r| r.as_ref().map_or(true, |r| r.estimator == estimator))
        .map(|r| {
            r.map_err(|message| BenchError::Scene {
                scene: path.display().to_string(),
                reason: message,
            })
        })
        .collect()
}

fn paired(rows: &[ThrowRow], reference: &[ThrowRow]) -> Paired {
    let x: Vec<bool> = rows.iter().map(|r| r.caught).collect();
    let reference: Vec<bool> = reference.iter().map(|r| r.caught).collect();
    let n = x.len().min(reference.len()).max(1) as f64;
    let c = x.iter().filter(|v| **v).count() as u64;
    let (lo, hi) = wilson_interval(c, x.len() as u64, catchbench_study::stats::Z_95);
    let gained = x
        .iter()
        .zip(&reference)
        .filter(|(a, b)| **a && !**b)
        .count() as f64;
    let lost = x
        .iter()
        .zip(&reference)
        .filter(|(a, b)| !**a && **b)
        .count() as f64;
    let d = (gained - lost) / n;
    let var = ((gained + lost) / n - d * d).max(0.0) / n;
    let half = catchbench_study::stats::Z_95 * var.sqrt();
    Paired {
        caught: c,
        catch_rate: c as f64 / n,
        catch_rate_ci95: [lo, hi],
        delta_caught: (gained - lost) as i64,
        delta_rate_ci95: [d - half, d + half],
        errors: PredictionErrors::of(rows),
    }
}

/// Runs the budget: 2 + 2 x sources configurations of `throws` throws each, written
/// as studies under `out/<configuration>/`, and `out/budget.json`. Each study runs on
/// `workers.threads` threads in lockstep batches of `workers.batch` (the rest of
/// `workers` is the budget's: it resumes and writes no report).
#[allow(clippy::too_many_arguments)]
pub fn run_budget(
    ctx: &GpuContext,
    scene_path: &Path,
    base: &[Override],
    throws: u64,
    seed: u64,
    workers: &RunOptions,
    estimator: &str,
    out: &Path,
) -> Result<Budget, BenchError> {
    let scene = catchbench_scene::load_scene(scene_path, base)?;
    let sources = sources(&scene);
    let all_off: Vec<String> = sources.iter().flat_map(|s| s.off.clone()).collect();
    // Every configuration is the scene plus overrides: "all off" switches off every
    // source of the table, "only X on" all but X's.
    let mut configs: Vec<(String, Vec<String>)> =
        vec![("all-on".into(), vec![]), ("all-off".into(), all_off)];
    for (i, s) in sources.iter().enumerate() {
        configs.push((format!("only-off-{i}"), s.off.clone()));
        let others: Vec<String> = sources
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .flat_map(|(_, o)| o.off.clone())
            .collect();
        configs.push((format!("only-on-{i}"), others));
    }
    let points = sweep_points(&[])?;
    let mut results: Vec<Vec<ThrowRow>> = Vec::new();
    for (name, sets) in &configs {
        let mut overrides = base.to_vec();
        for s in sets {
            overrides.push(parse_override(s)?);
        }
        let runner = BenchRunner::new(ctx.clone(), scene_path, &overrides, false, &points)?;
        let spec = StudySpec {
            seed,
            throws,
            sweeps: Vec::new(),
            estimators: vec![estimator.to_owned()],
            scene_digest: scene_digest(runner.scenes())?,
            code_version: env!("CARGO_PKG_VERSION").to_owned(),
        };
        let dir: PathBuf = out.join(name);
        let opts = RunOptions {
            threads: workers.threads,
            batch: workers.batch,
            resume: true,
            report: false,
            ..RunOptions::default()
        };
        eprintln!("budget: {name} ({} overrides)", sets.len());
        run_study(&spec, &opts, &dir, &runner)?;
        results.push(rows(&dir, estimator)?);
    }
    let (on, off) = (&results[0], &results[1]);
    let rows = sources
        .iter()
        .enumerate()
        .map(|(i, s)| BudgetRow {
            source: s.name.to_owned(),
            only_off: paired(&results[2 + 2 * i], on),
            only_on: paired(&results[3 + 2 * i], off),
        })
        .collect();
    let budget = Budget {
        throws,
        estimator: estimator.to_owned(),
        all_on: paired(on, on),
        all_off: paired(off, on),
        rows,
    };
    let json = serde_json::to_string_pretty(&budget).map_err(|source| BenchError::Json {
        what: "budget.json",
        source,
    })?;
    let p = out.join("budget.json");
    std::fs::write(&p, json + "\n")
        .map_err(|source| BenchError::from(RecordedError::Io { path: p, source }))?;
    Ok(budget)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Scene {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes/paper-device-a.toml");
        catchbench_scene::load_scene(&path, &[]).expect("the paper scene")
    }

    fn named<'a>(sources: &'a [Source], name: &str) -> Option<&'a Source> {
        sources.iter().find(|s| s.name == name)
    }

    /// The lighting is a source only where a scene sets a step that changes the light or
    /// the level, or a flicker; switching it off names both fields.
    #[test]
    fn the_lighting_is_a_source_where_the_scene_sets_one() {
        let mut scene = paper();
        assert!(named(&sources(&scene), "lighting").is_none());
        scene.cameras.a.light_step_probability = Some(0.1);
        assert!(
            named(&sources(&scene), "lighting").is_none(),
            "a step of nothing"
        );
        scene.cameras.a.light_step_gain = Some(0.7);
        let all = sources(&scene);
        let lighting = named(&all, "lighting").expect("a step of the light");
        assert_eq!(
            lighting.off,
            [
                "cameras.a.light_step_probability=0",
                "cameras.a.light_flicker_amplitude=0"
            ]
        );
        let mut flicker = paper();
        flicker.cameras.a.light_flicker_amplitude = Some(0.3);
        assert!(named(&sources(&flicker), "lighting").is_some());
    }
}
