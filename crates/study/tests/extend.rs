//! `with_estimators` (what `catchbench score` writes): a finished study with another
//! estimator's rows added unit by unit; the summary treats them as a built-in one's.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use catchbench_study::{StudyError, StudyManifest, ThrowRow, run_study, with_estimators};
use common::*;

#[test]
fn added_rows_join_each_unit_and_the_summary() {
    let src = scratch("extend_src");
    run_study(&spec(6), &opts(2), &src, &runner(false)).unwrap();
    let out = scratch("extend_out");
    // The added estimator repeats `lsq`'s rows under another name.
    let names = vec!["copy".to_owned()];
    let summary = with_estimators(&src, &out, &names, false, |rows: &[ThrowRow]| {
        Ok(vec![ThrowRow {
            estimator: "copy".into(),
            ..rows[1].clone()
        }])
    })
    .unwrap();
    let text = String::from_utf8(read(&out.join("throws.csv"))).unwrap();
    let src_text = String::from_utf8(read(&src.join("throws.csv"))).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let src_lines: Vec<&str> = src_text.lines().collect();
    assert_eq!(lines.len() - 1, (src_lines.len() - 1) / 2 * 3);
    // Each unit: the study's two rows as they were, then the copy.
    for (u, chunk) in lines[1..].chunks(3).enumerate() {
        assert_eq!(chunk[..2], src_lines[1 + 2 * u..3 + 2 * u]);
        assert_eq!(chunk[2].replacen(",copy,", ",lsq,", 1), chunk[1]);
    }
    let m = StudyManifest::read(&out).unwrap();
    assert_eq!(m.spec.estimators, ["paper", "lsq", "copy"]);
    let by = |e: &str| {
        let mut g: Vec<_> = summary
            .groups
            .iter()
            .filter(|g| g.estimator == e)
            .map(|g| (g.sweep_point, g.caught, g.throws, g.with_error))
            .collect();
        g.sort_unstable();
        g
    };
    assert_eq!(by("copy"), by("lsq"));
    // A name the study has, or a study folder already written, is refused.
    let err = with_estimators(&src, &scratch("extend_dup"), &["lsq".into()], false, |_| {
        Ok(vec![])
    })
    .unwrap_err();
    assert!(err.to_string().contains("already one of"), "{err}");
    let err = with_estimators(&src, &out, &names, false, |_| Ok(vec![])).unwrap_err();
    assert!(matches!(err, StudyError::OutputExists { .. }), "{err}");
}
