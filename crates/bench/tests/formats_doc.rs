//! docs/formats.md documents every CSV the binary writes: each of its column tables must
//! name the columns the code writes, in their order, so that the page cannot drift from
//! the files (a column added, dropped or moved without the page fails here).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

/// The first-column names (between backticks) of the table under the `### \`FILE\``
/// heading of docs/formats.md.
fn documented_columns(doc: &str, file: &str) -> Vec<String> {
    let heading = format!("### `{file}`");
    let start = doc
        .find(&heading)
        .unwrap_or_else(|| panic!("docs/formats.md has no section {heading}"));
    let section = &doc[start + heading.len()..];
    let section = &section[..section.find("\n#").unwrap_or(section.len())];
    section
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| l[3..].split('`').next().unwrap().to_owned())
        .collect()
}

fn columns(header: &str) -> Vec<String> {
    header.split(',').map(str::to_owned).collect()
}

#[test]
fn formats_doc_matches_the_files() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/formats.md"),
    )
    .expect("docs/formats.md");
    let passages = format!(
        "{},{}",
        catchbench_bench::PASSAGES_HEADER,
        catchbench_bench::PASSAGES_OBSERVED_HEADER
    );
    let detections = catchbench_bench::detections_csv(&[]);
    let throws: Vec<String> = catchbench_study::CSV_COLUMNS
        .iter()
        .map(|c| (*c).to_owned())
        .collect();
    for (file, want) in [
        (
            "trajectory.csv",
            columns(catchbench_bench::TRAJECTORY_HEADER),
        ),
        (
            "observations.csv",
            columns(catchbench_bench::OBSERVATIONS_HEADER),
        ),
        ("gantry.csv", columns(catchbench_bench::GANTRY_HEADER)),
        ("throws.csv", throws),
        ("passages.csv", columns(&passages)),
        ("detections.csv", columns(detections.trim_end())),
        (
            "world_views.csv",
            catchbench_bench::WORLD_VIEWS_COLUMNS
                .iter()
                .map(|c| c.to_string())
                .collect(),
        ),
    ] {
        assert_eq!(documented_columns(&doc, file), want, "{file}");
    }
}
