//! docs/formats.md documents every CSV the binary writes: each of its column tables must
//! name the columns the code writes, in their order, so that the page cannot drift from
//! the files (a column added, dropped or moved without the page fails here); throws.csv's
//! types and units, too.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

/// The table rows (lines starting with `` | ` ``) under the `### \`FILE\`` heading of
/// docs/formats.md.
fn table_rows<'a>(doc: &'a str, file: &str) -> Vec<&'a str> {
    let heading = format!("### `{file}`");
    let start = doc
        .find(&heading)
        .unwrap_or_else(|| panic!("docs/formats.md has no section {heading}"));
    let section = &doc[start + heading.len()..];
    let section = &section[..section.find("\n#").unwrap_or(section.len())];
    section.lines().filter(|l| l.starts_with("| `")).collect()
}

/// The first-column names (between backticks) of the table under the `### \`FILE\``
/// heading of docs/formats.md.
fn documented_columns(doc: &str, file: &str) -> Vec<String> {
    table_rows(doc, file)
        .into_iter()
        .map(|l| l[3..].split('`').next().unwrap().to_owned())
        .collect()
}

/// The name, type and unit cells of that table's rows (the name without its backticks).
fn documented_typed_columns(doc: &str, file: &str) -> Vec<[String; 3]> {
    table_rows(doc, file)
        .into_iter()
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            [cells[1].trim_matches('`'), cells[2], cells[3]].map(str::to_owned)
        })
        .collect()
}

#[test]
fn formats_doc_gives_the_throws_columns_types_and_units() {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/formats.md"),
    )
    .expect("docs/formats.md");
    let want: Vec<[String; 3]> = catchbench_study::COLUMNS
        .iter()
        .map(|c| {
            let unit = c.unit.unwrap_or_default().to_owned();
            [c.name.to_owned(), c.type_name(), unit]
        })
        .collect();
    assert_eq!(documented_typed_columns(&doc, "throws.csv"), want);
}

/// The fields a value serialises to, sorted (a JSON object's fields have no order).
fn fields(v: &impl serde::Serialize) -> Vec<String> {
    match serde_json::to_value(v).unwrap() {
        serde_json::Value::Object(m) => sorted(m.keys().cloned().collect()),
        other => panic!("not an object: {other}"),
    }
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

#[test]
fn formats_doc_names_the_saved_measurements_fields() {
    use catchbench_bench::{SavedMeasurements, SavedSetup, SavedTruth};
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/formats.md"),
    )
    .expect("docs/formats.md");
    let doc = doc.replace("#### `", "### `");
    let m = SavedMeasurements {
        throw: 0,
        seed: 0,
        sweep_point: 0,
        t_launch_s: 0.0,
        v0_m_s: None,
        barrier_times_s: None,
        detections: Vec::new(),
    };
    let t = SavedTruth {
        throw: 0,
        seed: 0,
        sweep_point: 0,
        t_pass_s: None,
        pass_m: None,
        v0_true_m_s: 0.0,
        in_reach: false,
        frames_detected: 0,
        pass_meas_m: None,
    };
    let cam = catchbench_camera::Camera {
        intrinsics: catchbench_camera::Intrinsics::ueye(0.006),
        pose: catchbench_camera::Pose {
            position_m: [0.0; 3],
            yaw_rad: 0.0,
            pitch_rad: 0.0,
            roll_rad: 0.0,
        },
    };
    let s = SavedSetup {
        sweep_point: 0,
        swept: Default::default(),
        scene: String::new(),
        camera_a: cam,
        t_launch_s: 0.0,
        release_point_m: [0.0; 3],
        nominal_direction: [1.0, 0.0, 0.0],
        barriers_m: [0.0; 2],
        gripper_plane_x_m: 0.0,
        deadline_s: 0.0,
        min_detections: 0,
    };
    for (file, want) in [
        ("measurements.jsonl", fields(&m)),
        ("truth.jsonl", fields(&t)),
        ("setup.json", fields(&s)),
    ] {
        assert_eq!(sorted(documented_columns(&doc, file)), want, "{file}");
    }
}
