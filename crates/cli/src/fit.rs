//! `catchbench fit SCENE --observed OBS.toml --params P1,P2 --out FITTED.toml`: one swept
//! study over the parameters' grid (common random numbers), then the likelihood fit of
//! `catchbench_study::fit`, the fitted scene, `fit.json` and the figures.

use std::path::{Path, PathBuf};

use catchbench_scene::{load_checked, load_scene, parse_override};
use catchbench_study::fit::{FitResult, Observed, Role, check_observed};
use catchbench_study::{Sweep, parse_sweep};
use clap::Args;

use crate::common::{CacheArgs, Failure, SceneArgs, WorkerArgs, bad_flag, overrides};
use crate::study::StudyArgs;

/// `catchbench fit`'s flags.
#[derive(Args, Debug)]
pub(crate) struct FitArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// What the real set-up measured (docs/fit.md): rates with their counts and spans,
    /// each `use = "fit"` or `use = "check"`.
    #[arg(long, value_name = "OBS.toml")]
    observed: PathBuf,
    /// The scene fields to fit, each with its range: KEY=LO:HI (--grid values) or
    /// KEY=LO:HI:STEP, comma-separated.
    #[arg(long, value_delimiter = ',', required = true, value_name = "K=LO:HI")]
    params: Vec<String>,
    /// Grid values of a KEY=LO:HI range, ends included.
    #[arg(long, default_value_t = 5)]
    grid: usize,
    /// The fitted scene to write (TOML, `base =` the scene).
    #[arg(long, value_name = "FITTED.toml")]
    out: PathBuf,
    /// Folder of the grid study, fit.json and the figures (default: FITTED's name with
    /// `.fit` instead of `.toml`, beside it).
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
    /// Throws at each grid point (the same throws at every point).
    #[arg(long, default_value_t = 200)]
    throws: u64,
    /// Study seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    workers: WorkerArgs,
    /// Continue a killed fit: its grid study resumes from what it wrote.
    #[arg(long)]
    resume: bool,
    /// wgpu backend: auto, vulkan or gl.
    #[arg(long)]
    backend: Option<String>,
    #[command(flatten)]
    pub cache: CacheArgs,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
}

/// The fit's grid: one sweep per parameter, each value checked against the scene.
fn grid(a: &FitArgs) -> Result<Vec<Sweep>, Failure> {
    if a.grid < 2 {
        return Err(bad_flag(
            "--grid",
            format!("{}: needs at least 2 values", a.grid),
        ));
    }
    let sweeps = a
        .params
        .iter()
        .map(|p| param_sweep(p, a.grid))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, s) in sweeps.iter().enumerate() {
        if sweeps[..i].iter().any(|t| t.key == s.key) {
            return Err(bad_flag("--params", format!("`{}` is given twice", s.key)));
        }
        if s.values.len() < 2 {
            return Err(bad_flag(
                "--params",
                format!("`{}` has one value: a fit needs a range", s.key),
            ));
        }
        check_values(&a.scene, s)?;
    }
    Ok(sweeps)
}

/// `KEY=LO:HI` as `n` evenly spaced values, ends included; `KEY=LO:HI:STEP` as the
/// study's `--sweep` range.
fn param_sweep(flag: &str, n: usize) -> Result<Sweep, Failure> {
    let bad = |m: String| bad_flag("--params", format!("`{flag}`: {m}"));
    let (key, range) = flag
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=LO:HI or KEY=LO:HI:STEP".to_owned()))?;
    let parts: Vec<&str> = range.split(':').map(str::trim).collect();
    if parts.len() == 3 {
        return parse_sweep(flag).map_err(|e| bad(e.to_string()));
    }
    let [lo, hi] = parts[..] else {
        return Err(bad("expected KEY=LO:HI or KEY=LO:HI:STEP".to_owned()));
    };
    let num = |t: &str| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("`{t}` is not a number")))
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if lo >= hi {
        return Err(bad("LO must be below HI".to_owned()));
    }
    let values = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .map(|v| {
            // Six significant digits; always with a point, so that TOML reads a float.
            let s = format!("{}", (v * 1e6).round() / 1e6);
            if s.contains(['.', 'e', 'E']) {
                s
            } else {
                format!("{s}.0")
            }
        })
        .collect();
    Ok(Sweep {
        key: key.trim().to_owned(),
        values,
    })
}

/// Every value of a parameter must give a valid scene: the range is refused, naming
/// the value and the scene's complaint, before any throw runs.
fn check_values(scene: &SceneArgs, s: &Sweep) -> Result<(), Failure> {
    let mut overrides = overrides(&scene.set)?;
    for v in &s.values {
        let flag = format!("{}={v}", s.key);
        overrides.push(parse_override(&flag)?);
        if let Err(e) = load_scene(&scene.scene, &overrides) {
            return Err(bad_flag(
                "--params",
                format!(
                    "{} from {} to {}: the value {v} is outside what the scene allows: {e}",
                    s.key,
                    s.values[0],
                    s.values[s.values.len() - 1]
                ),
            ));
        }
        overrides.pop();
    }
    Ok(())
}

/// The observations, strictly: file, line, column and field for every problem.
fn observed(path: &Path) -> Result<Observed, Failure> {
    let bytes = std::fs::read(path).map_err(|e| {
        bad_flag(
            "--observed",
            format!("{}: cannot read: {e}", path.display()),
        )
    })?;
    Ok(load_checked(&bytes, path, check_observed)?)
}

/// The estimators the observations are of, in the order they first appear.
fn estimators(o: &Observed) -> Result<Vec<String>, Failure> {
    let known = catchbench_recorded::registry::EstimatorRegistry::builtin();
    let mut names: Vec<String> = Vec::new();
    for x in &o.observation {
        if !known.contains(&x.estimator) {
            return Err(bad_flag(
                "--observed",
                format!(
                    "observation `{}`: unknown estimator `{}` (known: {})",
                    x.name,
                    x.estimator,
                    known.names().join(", ")
                ),
            ));
        }
        if !names.contains(&x.estimator) {
            names.push(x.estimator.clone());
        }
    }
    Ok(names)
}

/// The scene of the grid study: the user's, with camera B's passage measurement off.
/// No observation reads it (the fit scores against the true passage), and it changes no
/// estimator's input (camera B only measures the passage after the throw), so the grid
/// runs several times faster on the same throws.
fn grid_scene(scene: &SceneArgs) -> Result<SceneArgs, Failure> {
    let mut grid = scene.clone();
    if load_scene(&scene.scene, &[])?.cameras.b.is_some() {
        grid.set
            .insert(0, "cameras.b.observe_passage=false".to_owned());
    }
    Ok(grid)
}

fn work_dir(a: &FitArgs) -> PathBuf {
    a.work
        .clone()
        .unwrap_or_else(|| a.out.with_extension("fit"))
}

/// `catchbench fit`.
pub(crate) fn fit(a: FitArgs) -> Result<(), Failure> {
    if a.throws < 2 {
        return Err(bad_flag(
            "--throws",
            "a fit needs at least 2 throws a point",
        ));
    }
    if a.scene.ideal {
        return Err(bad_flag(
            "--ideal",
            "a fit to measured throws with every noise source off would fit nothing",
        ));
    }
    let obs = observed(&a.observed)?;
    let estimators = estimators(&obs)?;
    if let Some(n) = obs
        .observation
        .iter()
        .filter(|o| o.span_mm.is_some())
        .map(|o| o.n)
        .max()
        && a.throws <= n
    {
        return Err(bad_flag(
            "--throws",
            format!(
                "{}: a span of {n} throws is compared with spans of {n} of the simulated \
                 throws, so each point needs more than {n}",
                a.throws
            ),
        ));
    }
    let sweeps = grid(&a)?;
    let work = work_dir(&a);
    std::fs::create_dir_all(&work).map_err(|e| Failure {
        status: 1,
        error: anyhow::anyhow!("{}: cannot create: {e}", work.display()),
    })?;
    let study_dir = work.join("study");
    let points: usize = sweeps.iter().map(|s| s.values.len()).product();
    if !a.quiet {
        eprintln!(
            "fit: {points} grid points × {} throws into {}",
            a.throws,
            study_dir.display()
        );
    }
    let started = std::time::Instant::now();
    let units_run = crate::study::run(StudyArgs {
        scene: grid_scene(&a.scene)?,
        throws: a.throws,
        out: study_dir.clone(),
        seed: a.seed,
        workers: a.workers.clone(),
        sweep: sweeps
            .iter()
            .map(|s| format!("{}={}", s.key, s.values.join(",")))
            .collect(),
        installations: None,
        estimators,
        shard: None,
        resume: a.resume && study_dir.exists(),
        allow_mixed: false,
        backend: a.backend.clone(),
        cache: a.cache.clone(),
        quiet: a.quiet,
        json: false,
        progress_every: catchbench_study::PROGRESS_LINE_EVERY.as_secs_f64(),
        require: Vec::new(),
        keep_misses: 0,
        save_measurements: false,
        rerun_misses: None,
    })?;
    let secs = started.elapsed().as_secs_f64();
    let result = catchbench_study::fit::fit(&study_dir, &obs, &sweeps)?;
    write_results(&a, &work, &result)?;
    print_result(&result);
    if !a.quiet {
        eprintln!(
            "fit: the grid study ran {units_run} throws (throw × point) in {secs:.0} s: \
             {:.2} a second",
            units_run as f64 / secs.max(1e-9)
        );
    }
    println!("fitted scene: {}", a.out.display());
    println!("fit:          {}", work.join("fit.json").display());
    Ok(())
}

/// fit.json and the figures into the work folder; the fitted scene to `--out`, loaded
/// back to prove that it is a scene.
fn write_results(a: &FitArgs, work: &Path, result: &FitResult) -> Result<(), Failure> {
    let write = |path: &Path, text: &str| {
        std::fs::write(path, text).map_err(|e| Failure {
            status: 1,
            error: anyhow::anyhow!("{}: cannot write: {e}", path.display()),
        })
    };
    let json = serde_json::to_string_pretty(result).map_err(|e| Failure {
        status: 1,
        error: e.into(),
    })?;
    write(&work.join("fit.json"), &(json + "\n"))?;
    catchbench_study::report::write_fit_figures(result, work)?;
    let given: Vec<(String, String)> = a
        .scene
        .set
        .iter()
        .filter_map(|f| f.split_once('='))
        .map(|(k, v)| (k.trim().to_owned(), v.trim().to_owned()))
        .collect();
    let text = catchbench_study::fit::fitted_scene_toml(
        result,
        &a.scene.scene,
        &a.out,
        &a.observed,
        &given,
    );
    write(&a.out, &text)?;
    load_scene(&a.out, &[])?;
    Ok(())
}

fn print_result(r: &FitResult) {
    println!("fitted (grid point {}):", r.best.sweep_point);
    for p in &r.params {
        println!(
            "  {} = {}   {}",
            p.key,
            p.value,
            catchbench_study::fit::interval_text(p)
        );
    }
    for role in [Role::Fit, Role::Check] {
        println!(
            "{}:",
            if role == Role::Fit {
                "fitted to"
            } else {
                "checks"
            }
        );
        for c in r.observations.iter().filter(|c| c.observation.role == role) {
            let rate = c.observation.span_mm.is_none();
            let f = |v: f64| {
                if rate {
                    format!("{:.1} %", 100.0 * v)
                } else {
                    format!("{v:.0} mm")
                }
            };
            println!(
                "  {:<32} measured {:>8} [{}, {}]  bench {:>8} [{}, {}]  p = {:.3}{}",
                c.observation.name,
                f(c.observed),
                f(c.observed_ci95[0]),
                f(c.observed_ci95[1]),
                f(c.predicted),
                f(c.predicted_ci95[0]),
                f(c.predicted_ci95[1]),
                c.p_value,
                if c.consistent { "" } else { "  INCONSISTENT" }
            );
        }
    }
}
