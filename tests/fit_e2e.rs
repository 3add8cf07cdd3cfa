//! `catchbench fit` through the binary on the real loop (camera A calibrated by the
//! ground truth, so that no run waits for the checkerboard): the likelihood of every grid
//! point against the closed form recomputed here from the study's own counts, the grid
//! on common random numbers, the fitted scene loading as its base with the fitted value;
//! bad observations and parameter ranges refused before any throw runs, and a parameter
//! that cannot move an observation refused after the grid. `tracker.centre_noise_px`
//! moves camera A's detected centres by its SD and nothing else.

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

/// ln P(K = k | n, p) with p the Jeffreys-smoothed simulated rate, written out here.
fn binomial_log_likelihood(k: u64, n: u64, count: u64, sim_n: u64) -> f64 {
    let p = (count as f64 + 0.5) / (sim_n as f64 + 1.0);
    let ln_fact = |m: u64| (1..=m).map(|i| (i as f64).ln()).sum::<f64>();
    ln_fact(n) - ln_fact(k) - ln_fact(n - k) + k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln()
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
fn the_fit_maximises_the_binomial_likelihood_of_the_counts_on_common_throws() {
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
    // Each grid point's log-likelihood is the closed form of its simulated count.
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
        let expected = binomial_log_likelihood(3, 8, count, throws);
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
    let value = fit["params"][0]["value"].as_str().unwrap();
    let fitted = catchbench(&["check", s(&out)]);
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
