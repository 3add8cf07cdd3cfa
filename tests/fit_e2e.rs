//! `catchbench fit` through the binary on the real loop (camera A calibrated by the
//! ground truth, so that no run waits for the checkerboard): the likelihood of every grid
//! point and of every Nelder–Mead evaluation against the beta-binomial predictive
//! integrated numerically here from the studies' own counts, the points on common random
//! numbers, the fitted scene loading as its base with the fitted value, a resumed search
//! giving the same fit.json; bad observations, parameter ranges, methods and budgets
//! refused before any throw runs, and a parameter that cannot move an observation
//! refused after the grid. `tracker.centre_noise_px` moves camera A's detected centres
//! by its SD and nothing else.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{catchbench, made_dir, paper_scene};
const GT: &str = "cameras.a.calibration=\"ground_truth\"";
fn text(o: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// An OBS.toml of one fitted vertical rate and one checked horizontal rate.
fn observations(d: &Path, k_z: u64) -> PathBuf {
    let p = d.join("obs.toml");
    std::fs::write(
        &p,
        format!(
            "[[observation]]\nname = \"z\"\nstatistic = \"within_z\"\nk = {k_z}\nn = 8\nuse = \"fit\"\n\n\
             [[observation]]\nname = \"y\"\nstatistic = \"within_y\"\nk = 6\nn = 8\nuse = \"check\"\n"
        ),
    )
    .unwrap();
    p
}

/// B(a, b) = ∫₀^{π/2} 2 sin^{2a−1}θ cos^{2b−1}θ dθ (p = sin²θ), by Simpson's rule: for
/// a, b = m + ½ the integrand is a polynomial in sin θ and cos θ, smooth at both ends.
fn beta_integral(a: f64, b: f64) -> f64 {
    let n = 4000;
    let h = std::f64::consts::FRAC_PI_2 / f64::from(n);
    let f = |t: f64| 2.0 * t.sin().powf(2.0 * a - 1.0) * t.cos().powf(2.0 * b - 1.0);
    let inner: f64 = (1..n)
        .map(|i| f64::from(if i % 2 == 1 { 4 } else { 2 }) * f(f64::from(i) * h))
        .sum();
    (f(0.0) + inner + f(std::f64::consts::FRAC_PI_2)) * h / 3.0
}

/// ln P(K = k) of the observed count given `count` of `sim_n` simulated: the binomial
/// averaged over Jeffreys' posterior Beta(count + ½, sim_n − count + ½) of the rate,
/// C(n, k) B(k + α, n − k + β) / B(α, β), the Beta functions integrated numerically.
fn predictive_log_likelihood(k: u64, n: u64, count: u64, sim_n: u64) -> f64 {
    let (a, b) = (count as f64 + 0.5, (sim_n - count) as f64 + 0.5);
    let ln_fact = |m: u64| (1..=m).map(|i| (i as f64).ln()).sum::<f64>();
    ln_fact(n) - ln_fact(k) - ln_fact(n - k)
        + (beta_integral(k as f64 + a, (n - k) as f64 + b) / beta_integral(a, b)).ln()
}

/// The fitted scene `out` loads as the paper scene calibrated by the ground truth with
/// the fitted centre noise of `fit` (fit.json).
fn assert_fitted_scene_holds_the_fit(out: &Path, fit: &serde_json::Value) {
    let value = fit["params"][0]["value"].as_str().unwrap();
    let fitted = catchbench(&["check", s(out)]);
    assert!(fitted.status.success(), "{}", text(&fitted));
    let expected = catchbench(&[
        "check",
        s(&paper_scene()),
        "--set",
        GT,
        "--set",
        &format!("tracker.centre_noise_px={value}"),
    ]);
    assert_eq!(fitted.stdout, expected.stdout);
}

/// `catchbench fit` of [`observations`] (3 of 8 within 12.5 mm vertically) on the paper
/// scene calibrated by the ground truth.
fn fit_ground_truth(d: &Path, params: &str, grid: &str, throws: &str, out: &Path) -> Output {
    let obs = observations(d, 3);
    catchbench(&[
        "fit",
        s(&paper_scene()),
        "--set",
        GT,
        "--observed",
        s(&obs),
        "--params",
        params,
        "--grid",
        grid,
        "--throws",
        throws,
        "--threads",
        "2",
        "--quiet",
        "--out",
        s(out),
    ])
}

#[test]
fn the_fit_maximises_the_predictive_likelihood_of_the_counts_on_common_throws() {
    let d = made_dir("fit_e2e", "fit");
    let out = d.join("fitted.toml");
    let o = fit_ground_truth(&d, "tracker.centre_noise_px=0:0.8", "3", "8", &out);
    assert!(o.status.success(), "{}", text(&o));
    let work = d.join("fitted.fit");
    let fit: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("fit.json")).unwrap()).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("study/summary.json")).unwrap())
            .unwrap();
    // Each grid point's log-likelihood is the predictive's of its simulated count.
    let grid = fit["grid"].as_array().unwrap();
    assert_eq!(grid.len(), 3);
    let groups = summary["groups"].as_array().unwrap();
    let mut counts = Vec::new();
    for g in grid {
        let point = g["sweep_point"].as_u64().unwrap();
        let group = groups
            .iter()
            .find(|x| x["sweep_point"].as_u64() == Some(point))
            .unwrap();
        let count = group["within_12_5mm_z"].as_u64().unwrap();
        let throws = group["throws"].as_u64().unwrap();
        assert_eq!(throws, 8);
        counts.push(count);
        let expected = predictive_log_likelihood(3, 8, count, throws);
        let got = g["log_likelihood"].as_f64().unwrap();
        assert!(
            (got - expected).abs() < 1e-9,
            "point {point}: {got} vs {expected}"
        );
    }
    assert!(
        counts.windows(2).any(|w| w[0] != w[1]),
        "the centre noise moved nothing: {counts:?}"
    );
    // The best point is the grid's maximum.
    let best = fit["best"]["log_likelihood"].as_f64().unwrap();
    assert!(
        grid.iter()
            .all(|g| g["log_likelihood"].as_f64().unwrap() <= best)
    );
    // Common random numbers: every point flew the same throws.
    let csv = std::fs::read_to_string(work.join("study/throws.csv")).unwrap();
    let mut passages: Vec<Vec<String>> = vec![Vec::new(); 3];
    for line in csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let point: usize = cells[2].parse().unwrap();
        passages[point].push(format!("{} {} {}", cells[0], cells[8], cells[9]));
    }
    assert_eq!(passages[0], passages[1]);
    assert_eq!(passages[0], passages[2]);
    // The fitted scene is its base with the given and the fitted values.
    assert_fitted_scene_holds_the_fit(&out, &fit);
    // The check is reported, not fitted; the figures are written.
    let checks: Vec<&serde_json::Value> = fit["observations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["observation"]["use"] == "check")
        .collect();
    assert_eq!(checks.len(), 1);
    assert!(work.join("fit-rates.png").exists());
}

/// Status 2, the message containing every `needle`, and no study begun.
fn refused(args: &[String], work: &Path, needles: &[&str]) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = catchbench(&args);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    for n in needles {
        assert!(t.contains(n), "`{n}` not in: {t}");
    }
    assert!(!work.join("study").exists(), "a study ran: {t}");
    assert!(!work.join("evals").exists(), "a search ran: {t}");
}

#[test]
fn bad_observations_and_ranges_are_refused_before_any_throw() {
    let d = made_dir("fit_e2e", "bad");
    let out = d.join("fitted.toml");
    let work = d.join("fitted.fit");
    let run = |obs: &Path, params: &str| {
        vec![
            "fit".to_owned(),
            s(&paper_scene()).to_owned(),
            "--observed".to_owned(),
            s(obs).to_owned(),
            "--params".to_owned(),
            params.to_owned(),
            "--throws".to_owned(),
            "4".to_owned(),
            "--out".to_owned(),
            s(&out).to_owned(),
        ]
    };
    let write = |name: &str, t: &str| {
        let p = d.join(name);
        std::fs::write(&p, t).unwrap();
        p
    };
    let unknown = write(
        "unknown.toml",
        "[[observation]]\nname = \"a\"\nstatistic = \"within_x\"\nk = 1\nn = 4\nuse = \"fit\"\n",
    );
    let v = run(&unknown, "tracker.centre_noise_px=0:0.5");
    refused(
        &v,
        &work,
        &["unknown.toml:3:13", "observation.0.statistic", "within_x"],
    );
    let too_many = write(
        "too_many.toml",
        "[[observation]]\nname = \"a\"\nstatistic = \"within_z\"\nk = 9\nn = 4\nuse = \"fit\"\n",
    );
    let v = run(&too_many, "tracker.centre_noise_px=0:0.5");
    refused(&v, &work, &["too_many.toml:4:5", "observation.0.k", "9"]);
    let good = observations(&d, 2);
    let v = run(&good, "tracker.centre_noise_px=0:9");
    refused(&v, &work, &["--params", "tracker.centre_noise_px", "9"]);
    let v = run(&good, "tracker.no_such_field=0:1");
    refused(&v, &work, &["--params", "no_such_field"]);
    let method = |extra: &[&str]| {
        let mut v = run(
            &good,
            "tracker.centre_noise_px=0:0.5,air.turbulence_coefficient_rms=0.1:0.3",
        );
        v.extend(extra.iter().map(|x| (*x).to_owned()));
        v
    };
    refused(
        &method(&["--method", "simplex"]),
        &work,
        &["--method", "simplex"],
    );
    // Two parameters: the simplex's 3 and the surface's 6.
    refused(
        &method(&["--method", "nelder-mead", "--budget", "8"]),
        &work,
        &[
            "--budget",
            "8",
            "at least 9 evaluations (the simplex's 3 and",
        ],
    );
    refused(
        &method(&["--budget", "20"]),
        &work,
        &["--budget", "nelder-mead"],
    );
    refused(
        &method(&[
            "--method",
            "nelder-mead",
            "--start",
            "tracker.centre_noise_px=0.9",
        ]),
        &work,
        &["--start", "outside"],
    );
    refused(
        &method(&["--method", "nelder-mead", "--grid", "3"]),
        &work,
        &["--grid", "nelder-mead"],
    );
}

/// fit.json without its wall time, which differs from run to run.
fn fit_json_without_wall_time(work: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("fit.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("wall_s");
    v
}

#[test]
fn nelder_mead_fits_on_common_throws_and_resumes_to_the_same_fit() {
    let d = made_dir("fit_e2e", "nelder_mead");
    let out = d.join("fitted.toml");
    let obs = observations(&d, 3);
    let scene = paper_scene();
    let args = |resume: bool| {
        let mut v = vec![
            "fit",
            s(&scene),
            "--set",
            GT,
            "--observed",
            s(&obs),
            "--params",
            "tracker.centre_noise_px=0:0.8",
            "--method",
            "nelder-mead",
            "--budget",
            "6",
            "--throws",
            "8",
            "--threads",
            "2",
            "--quiet",
            "--out",
            s(&out),
        ];
        if resume {
            v.push("--resume");
        }
        catchbench(&v)
    };
    let o = args(false);
    assert!(o.status.success(), "{}", text(&o));
    let work = d.join("fitted.fit");
    let fit = fit_json_without_wall_time(&work);
    assert_eq!(fit["search"], "nelder-mead");
    let path = fit["path"].as_array().unwrap();
    let n = fit["evaluations"].as_u64().unwrap();
    // Points met again (on 8 throws, plateaus are wide) are not run again.
    assert!(
        n as usize == path.len() && (2..=6).contains(&n),
        "{n} evaluations"
    );
    assert_eq!(fit["throws"].as_u64(), Some(8 * n));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(&format!(
            "fit: {n} evaluations × 8 throws = {} throws in",
            8 * n
        )),
        "{}",
        text(&o)
    );
    // Each evaluation's log-likelihood is the predictive's of its study's count, and
    // every evaluation flew the same throws (common random numbers).
    let mut passages = Vec::new();
    for e in path {
        let dir = work.join(format!("evals/{:04}", e["evaluation"].as_u64().unwrap()));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let group = &summary["groups"][0];
        let count = group["within_12_5mm_z"].as_u64().unwrap();
        let expected = predictive_log_likelihood(3, 8, count, group["throws"].as_u64().unwrap());
        let got = e["log_likelihood"].as_f64().unwrap();
        assert!((got - expected).abs() < 1e-9, "{e}: {got} vs {expected}");
        let csv = std::fs::read_to_string(dir.join("throws.csv")).unwrap();
        let throws: Vec<String> = csv
            .lines()
            .skip(1)
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                format!("{} {} {}", c[0], c[8], c[9])
            })
            .collect();
        passages.push(throws);
    }
    assert!(passages.windows(2).all(|w| w[0] == w[1]));
    let best = fit["best"]["log_likelihood"].as_f64().unwrap();
    assert!(
        path.iter()
            .all(|e| e["log_likelihood"].as_f64().unwrap() <= best)
    );
    assert!(work.join("fit-profiles.png").exists());
    // The fitted scene holds the best evaluation's value.
    assert_fitted_scene_holds_the_fit(&out, &fit);
    // Resumed, every evaluation is reused: the same fit.json.
    let o = args(true);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(fit_json_without_wall_time(&work), fit);
}

#[test]
fn a_parameter_that_cannot_move_an_observation_is_refused() {
    // The gripper's size changes what is caught, never the estimator's error.
    let d = made_dir("fit_e2e", "unmoved");
    let out = d.join("fitted.toml");
    let o = fit_ground_truth(&d, "gantry.gripper_tolerance_m=0.02:0.04", "2", "3", &out);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("cannot move observation `z`"), "{t}");
    assert!(!out.exists(), "a fitted scene was written: {t}");
}

/// The detected centres of camera A's frames in a throw's observations.csv.
fn detections(throw_dir: &Path) -> Vec<(f64, f64, f64)> {
    let csv = std::fs::read_to_string(throw_dir.join("observations.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, cam, u, v) = (col("t_s"), col("camera"), col("u_px"), col("v_px"));
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[cam] == "a" && !c[u].is_empty())
        .map(|c| {
            (
                c[t].parse().unwrap(),
                c[u].parse().unwrap(),
                c[v].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_centre_noise_moves_the_detections_by_its_sd() {
    let d = made_dir("fit_e2e", "noise");
    let throw = |name: &str, sd: &str| {
        let out = d.join(name);
        let o = catchbench(&[
            "throw",
            s(&paper_scene()),
            "--seed",
            "4",
            "--set",
            GT,
            "--set",
            &format!("tracker.centre_noise_px={sd}"),
            // After the deadline the gantry follows each run's own prediction; without
            // the gripper in view the two runs' frames are the same.
            "--set",
            "cameras.a.sees_gripper=false",
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        detections(&out)
    };
    let clean = throw("clean", "0.0");
    let noisy = throw("noisy", "0.5");
    assert_eq!(clean.len(), noisy.len());
    assert!(clean.len() >= 10, "{} detections", clean.len());
    let diffs: Vec<f64> = clean
        .iter()
        .zip(&noisy)
        .flat_map(|(a, b)| {
            assert_eq!(a.0, b.0);
            [b.1 - a.1, b.2 - a.2]
        })
        .collect();
    let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    // 2 × ~15 draws of N(0, 0.5²): the RMS lies within [0.3, 0.75] with overwhelming
    // probability; zero noise would give 0, a wrong scale 2× off.
    assert!(
        (0.3..0.75).contains(&rms),
        "rms {rms} px over {} values",
        diffs.len()
    );
}

/// The committed Section V fit (docs/fit-section-v/fit.json, docs/section-v.md): the
/// fitted scene is the Section V scene with the fit's best point and nothing else, and
/// every observation, fitted and held out, is consistent with the bench at it.
#[test]
fn the_committed_section_v_fit_is_the_fitted_scene_and_passes_its_checks() {
    let fit: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo("docs/fit-section-v/fit.json")).unwrap(),
    )
    .unwrap();
    let best: Vec<_> = fit["best"]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|kv| format!("{}={}", kv[0].as_str().unwrap(), kv[1].as_str().unwrap()))
        .collect();
    assert_eq!(best.len(), 3, "{best:?}");
    let overrides: Vec<_> = best
        .iter()
        .map(|s| catchbench_scene::parse_override(s).unwrap())
        .collect();
    let at_best = catchbench_scene::load_scene(
        &common::repo("scenes/paper-device-a-section-v.toml"),
        &overrides,
    )
    .unwrap();
    let fitted =
        catchbench_scene::load_scene(&common::repo("scenes/paper-device-a-fitted.toml"), &[])
            .unwrap();
    assert_eq!(fitted, at_best);
    let observations = fit["observations"].as_array().unwrap();
    assert_eq!(observations.len(), 5);
    for o in observations {
        let p = o["p_value"].as_f64().unwrap();
        assert!(p >= 0.05 && o["consistent"] == true, "{o}");
    }
    let held_out = observations
        .iter()
        .filter(|o| o["observation"]["use"] == "check")
        .count();
    assert_eq!(held_out, 3, "the tail and the two spans are held out");
}
