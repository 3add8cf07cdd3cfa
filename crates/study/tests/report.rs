//! The report: every figure exists as a decodable PNG and a well-formed SVG, and
//! index.html shows them with the summary table.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use catchbench_study::{RunOptions, report, run_study};
use common::*;

/// Runs `spec` on the fake runner (2 threads) into a fresh folder `name`, with the report.
fn study_with_report(name: &str, spec: &catchbench_study::StudySpec) -> std::path::PathBuf {
    let dir = scratch(name);
    let o = RunOptions {
        report: true,
        ..opts(2)
    };
    run_study(spec, &o, &dir, &runner(false)).unwrap();
    dir
}

#[test]
fn report_files_exist_decode_and_are_referenced() {
    let mut s = spec(200);
    s.sweeps.truncate(1);
    let dir = study_with_report("report_study", &s);
    let rdir = dir.join("report");
    let index = std::fs::read_to_string(rdir.join("index.html")).unwrap();
    assert!(index.contains("<table>") && index.contains("catch rate"));
    // A numeric sweep (noise.scale = 0.5, 1.0) is also drawn as catch rate against it.
    let mut stems = vec![
        "catch_rate_by_sweep".to_owned(),
        "catch_rate_vs_noise_scale".to_owned(),
    ];
    for p in 0..2 {
        for e in ["paper", "lsq"] {
            for f in ["fig7a", "fig7b", "fig7c", "tolerance"] {
                stems.push(format!("{f}_p{p}_{e}"));
            }
        }
        stems.push(format!("estimators_p{p}"));
    }
    for stem in &stems {
        let png = rdir.join(format!("{stem}.png"));
        let img = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert_eq!((img.width(), img.height()), (1600, 1040), "{stem}");
        let svg = std::fs::read_to_string(rdir.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{stem}"
        );
        assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
        assert!(
            index.contains(&format!("src=\"{stem}.png\"")),
            "{stem} not in index.html"
        );
        assert!(
            index.contains(&format!("href=\"{stem}.svg\"")),
            "{stem} svg not linked"
        );
    }
    // `report` alone rewrites the same summary.
    let before = read(&dir.join("summary.json"));
    let index_path = report(&dir).unwrap();
    assert_eq!(index_path, rdir.join("index.html"));
    assert_eq!(read(&dir.join("summary.json")), before);
}

/// Two numeric sweeps: each is drawn against its values, one line per estimator and
/// value of the other sweep (2 estimators x 2 values), named in the legend.
#[test]
fn numeric_sweeps_are_drawn_against_their_values() {
    let dir = study_with_report("report_numeric_sweeps", &spec(60));
    let rdir = dir.join("report");
    for (stem, other) in [
        ("catch_rate_vs_noise_scale", "fps=87"),
        ("catch_rate_vs_camera_a_fps", "scale=0.5"),
    ] {
        let svg = std::fs::read_to_string(rdir.join(format!("{stem}.svg"))).unwrap();
        for e in ["paper", "lsq"] {
            let name = format!("{e}, {other}");
            assert!(svg.contains(&name), "{stem}: no line {name}");
        }
        // One line per estimator and other value: 4 curves, each with its band.
        assert!(svg.matches("<polygon").count() >= 4, "{stem}");
    }
}
