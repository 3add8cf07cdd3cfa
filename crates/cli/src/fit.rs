//! `catchbench fit SCENE --observed OBS.toml --params P1,P2 --out FITTED.toml`: one swept
//! study over the parameters' grid, or one study per point of a Nelder–Mead search
//! (common random numbers either way), then the likelihood fit of
//! `catchbench_study::fit`, the fitted scene, `fit.json` and the figures.

use std::path::{Path, PathBuf};
use std::time::Instant;

use catchbench_scene::{load_checked, load_scene, parse_override};
use catchbench_study::fit::{
    EVALS_DIR, Evaluation, FitResult, Observed, ParamRange, Role, SearchSpec, check_observed,
    default_budget, min_budget,
};
use catchbench_study::{Sweep, parse_sweep};
use clap::{Args, ValueEnum};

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
    /// The scene fields to fit, each with its range: KEY=LO:HI (--grid values, or the
    /// box Nelder–Mead searches) or KEY=LO:HI:STEP (grid only), comma-separated.
    #[arg(long, value_delimiter = ',', required = true, value_name = "K=LO:HI")]
    params: Vec<String>,
    /// How the parameter points are chosen: a grid (one study over their cartesian
    /// product) or a Nelder–Mead search in their box (one study per point).
    #[arg(long, value_enum, default_value_t = Method::Grid)]
    method: Method,
    /// Grid values of a KEY=LO:HI range, ends included (grid only; default 5).
    #[arg(long)]
    grid: Option<usize>,
    /// Evaluations (studies) Nelder–Mead may run, its search and its response surface
    /// together (nelder-mead only; default 10 (k + 1) + (k + 1)(k + 2)/2 for k
    /// parameters; at least k + 1 + (k + 1)(k + 2)/2).
    #[arg(long)]
    budget: Option<usize>,
    /// Where Nelder–Mead starts, KEY=VALUE for any of the parameters, comma-separated
    /// (nelder-mead only; default the centre of each range).
    #[arg(long, value_delimiter = ',', value_name = "K=V")]
    start: Vec<String>,
    /// The fitted scene to write (TOML, `base =` the scene).
    #[arg(long, value_name = "FITTED.toml")]
    out: PathBuf,
    /// Folder of the grid study, fit.json and the figures (default: FITTED's name with
    /// `.fit` instead of `.toml`, beside it).
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
    /// Throws at each point (the same throws at every point).
    #[arg(long, default_value_t = 200)]
    throws: u64,
    /// Study seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    workers: WorkerArgs,
    /// Continue a killed fit: its grid study resumes from what it wrote, or its
    /// search reuses the evaluations it finished (the same path, given the same results).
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

/// How `fit` chooses its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum Method {
    /// One study over the cartesian product of the parameters' values.
    Grid,
    /// Nelder–Mead in the parameters' box, one study per point.
    NelderMead,
}

/// Grid values of a range when `--grid` is not given.
const DEFAULT_GRID: usize = 5;

/// The fit's grid: one sweep per parameter, each value checked against the scene.
fn grid(a: &FitArgs) -> Result<Vec<Sweep>, Failure> {
    let n = a.grid.unwrap_or(DEFAULT_GRID);
    if n < 2 {
        return Err(bad_flag("--grid", format!("{n}: needs at least 2 values")));
    }
    let sweeps = a
        .params
        .iter()
        .map(|p| param_sweep(p, n))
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
    let started = Instant::now();
    let work = work_dir(&a);
    let (mut result, units_run) = match a.method {
        Method::Grid => {
            refuse_for_grid(&a)?;
            let sweeps = grid(&a)?;
            create_dir(&work)?;
            grid_fit(&a, &work, &obs, &estimators, &sweeps)?
        }
        Method::NelderMead => {
            if a.grid.is_some() {
                return Err(bad_flag(
                    "--grid",
                    "is for --method grid: nelder-mead searches each KEY=LO:HI box",
                ));
            }
            let spec = search_spec(&a)?;
            create_dir(&work)?;
            nelder_mead_fit(&a, &work, &obs, &estimators, &spec)?
        }
    };
    result.wall_s = started.elapsed().as_secs_f64();
    write_results(&a, &work, &result)?;
    print_result(&result, units_run);
    println!("fitted scene: {}", a.out.display());
    println!("fit:          {}", work.join("fit.json").display());
    Ok(())
}

fn create_dir(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| Failure {
        status: 1,
        error: anyhow::anyhow!("{}: cannot create: {e}", dir.display()),
    })
}

/// `--budget` and `--start` belong to the search.
fn refuse_for_grid(a: &FitArgs) -> Result<(), Failure> {
    if a.budget.is_some() {
        return Err(bad_flag("--budget", "is for --method nelder-mead"));
    }
    if !a.start.is_empty() {
        return Err(bad_flag("--start", "is for --method nelder-mead"));
    }
    Ok(())
}

/// The study of a fit's points: the scene (camera B's passage off), seed, throws and
/// workers of the fit, at `sweep`, into `out`.
fn point_study(
    a: &FitArgs,
    estimators: &[String],
    sweep: Vec<String>,
    out: PathBuf,
    quiet: bool,
) -> Result<StudyArgs, Failure> {
    Ok(StudyArgs {
        scene: grid_scene(&a.scene)?,
        throws: a.throws,
        resume: a.resume && out.exists(),
        out,
        seed: a.seed,
        workers: a.workers.clone(),
        sweep,
        installations: None,
        estimators: estimators.to_vec(),
        shard: None,
        allow_mixed: false,
        backend: a.backend.clone(),
        cache: a.cache.clone(),
        quiet,
        json: false,
        progress_every: catchbench_study::PROGRESS_LINE_EVERY.as_secs_f64(),
        require: Vec::new(),
        keep_misses: 0,
        save_measurements: false,
        rerun_misses: None,
    })
}

/// The grid: one study over every point, then the fit on it.
fn grid_fit(
    a: &FitArgs,
    work: &Path,
    obs: &Observed,
    estimators: &[String],
    sweeps: &[Sweep],
) -> Result<(FitResult, u64), Failure> {
    let study_dir = work.join("study");
    let points: usize = sweeps.iter().map(|s| s.values.len()).product();
    if !a.quiet {
        eprintln!(
            "fit: {points} grid points × {} throws into {}",
            a.throws,
            study_dir.display()
        );
    }
    let sweep = sweeps
        .iter()
        .map(|s| format!("{}={}", s.key, s.values.join(",")))
        .collect();
    let units_run = crate::study::run(point_study(
        a,
        estimators,
        sweep,
        study_dir.clone(),
        a.quiet,
    )?)?;
    Ok((
        catchbench_study::fit::fit(&study_dir, obs, sweeps)?,
        units_run,
    ))
}

/// Each parameter's box from `KEY=LO:HI` (its ends checked against the scene), the
/// start and the budget, all before any throw runs.
fn search_spec(a: &FitArgs) -> Result<SearchSpec, Failure> {
    let mut ranges: Vec<ParamRange> = Vec::new();
    for p in &a.params {
        if p.split_once('=')
            .is_some_and(|(_, r)| r.split(':').count() == 3)
        {
            return Err(bad_flag(
                "--params",
                format!("`{p}`: nelder-mead searches a box KEY=LO:HI; a STEP is for --method grid"),
            ));
        }
        let s = param_sweep(p, 2)?;
        if ranges.iter().any(|r| r.key == s.key) {
            return Err(bad_flag("--params", format!("`{}` is given twice", s.key)));
        }
        check_values(&a.scene, &s)?;
        let num = |v: &str| v.parse::<f64>().unwrap_or(f64::NAN);
        ranges.push(ParamRange {
            key: s.key.clone(),
            lo: num(&s.values[0]),
            hi: num(&s.values[1]),
        });
    }
    let k = ranges.len();
    let budget = a.budget.unwrap_or_else(|| default_budget(k));
    if budget < min_budget(k) {
        return Err(bad_flag(
            "--budget",
            format!(
                "{budget}: nelder-mead over {k} parameter{} needs at least {} evaluations \
                 (the simplex's {} and the response surface's {})",
                if k == 1 { "" } else { "s" },
                min_budget(k),
                k + 1,
                min_budget(k) - k - 1
            ),
        ));
    }
    let mut start = vec![0.5; k];
    for flag in &a.start {
        let bad = |m: String| bad_flag("--start", format!("`{flag}`: {m}"));
        let (key, v) = flag
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=VALUE".to_owned()))?;
        let j = ranges
            .iter()
            .position(|r| r.key == key.trim())
            .ok_or_else(|| bad("not one of --params".to_owned()))?;
        let r = &ranges[j];
        let v: f64 = v
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| bad("not a number".to_owned()))?;
        if !(r.lo..=r.hi).contains(&v) {
            return Err(bad(format!(
                "outside the range searched, {}:{}",
                r.lo, r.hi
            )));
        }
        start[j] = r.unit(v);
    }
    Ok(SearchSpec {
        ranges,
        start,
        budget,
    })
}

/// Nelder–Mead: each evaluation one study in `WORK/evals/NNNN`, reused on `--resume`.
fn nelder_mead_fit(
    a: &FitArgs,
    work: &Path,
    obs: &Observed,
    estimators: &[String],
    spec: &SearchSpec,
) -> Result<(FitResult, u64), Failure> {
    if !a.quiet {
        eprintln!(
            "fit: nelder-mead over {} parameters, at most {} evaluations × {} throws into {}",
            spec.ranges.len(),
            spec.budget,
            a.throws,
            work.join(EVALS_DIR).display()
        );
    }
    let mut units_run = 0;
    let mut run = |dir: &Path, values: &[(String, String)]| -> Result<(), Failure> {
        let sweep = values.iter().map(|(k, v)| format!("{k}={v}")).collect();
        units_run += crate::study::run(point_study(a, estimators, sweep, dir.to_owned(), true)?)?;
        Ok(())
    };
    let quiet = a.quiet;
    let mut tell = |e: &Evaluation, best: f64| {
        if !quiet {
            let values: Vec<String> = e.values.iter().map(|(k, v)| format!("{k}={v}")).collect();
            eprintln!(
                "fit: evaluation {:04} ({}) {}: log-likelihood {:.3} (best {best:.3})",
                e.evaluation,
                e.step,
                values.join(" "),
                e.log_likelihood
            );
        }
    };
    let result = catchbench_study::fit::nelder_mead(work, obs, spec, &mut run, &mut tell)?;
    Ok((result, units_run))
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

fn print_result(r: &FitResult, units_run: u64) {
    let what = match r.search {
        catchbench_study::fit::Search::Grid => "grid points",
        catchbench_study::fit::Search::NelderMead => "evaluations",
    };
    println!(
        "fit: {} {what} × {} throws = {} throws in {:.1} s ({units_run} run now: {:.2} a second)",
        r.evaluations,
        r.throws_per_point,
        r.throws,
        r.wall_s,
        units_run as f64 / r.wall_s.max(1e-9)
    );
    if let Some(s) = &r.nelder_mead {
        println!(
            "nelder-mead: {} after {} restart{} (simplex {:.3} of each range); budget {}",
            s.stop,
            s.restarts,
            if s.restarts == 1 { "" } else { "s" },
            s.simplex_size,
            s.budget
        );
    }
    match r.search {
        catchbench_study::fit::Search::Grid => {
            println!("fitted (grid point {}):", r.best.sweep_point);
        }
        catchbench_study::fit::Search::NelderMead => {
            println!("fitted (evaluation {:04}):", r.best.sweep_point);
        }
    }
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
