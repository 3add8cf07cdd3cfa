//! The saved measurements as Parquet (cargo feature `parquet`): read back with the
//! parquet crate's own reader, the three tables hold exactly the JSON Lines' values
//! (nulls where the JSON has null). Run with
//! `cargo test -p catchbench-bench --features parquet --test measurements_parquet`.
#![cfg(feature = "parquet")]
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::fs::File;
use std::path::Path;

use catchbench_bench::{
    DETECTIONS_PARQUET, MEASUREMENTS_FILE, MEASUREMENTS_PARQUET, SavedDetection, SavedMeasurements,
    SavedTruth, TRUTH_FILE, TRUTH_PARQUET, write_measurements_parquet,
};
use catchbench_study::parquet::file::reader::{FileReader, SerializedFileReader};
use catchbench_study::parquet::record::{Field, Row};

/// A sidecar line as the study engine writes it: the unit's key, then the fields.
fn line(throw: u64, seed: u64, point: u32, body: &impl serde::Serialize) -> String {
    let b = serde_json::to_string(body).unwrap();
    format!(
        "{{\"throw\":{throw},\"seed\":{seed},\"sweep_point\":{point},{}\n",
        &b[1..]
    )
}

fn rows(path: &Path) -> Vec<Row> {
    let r = SerializedFileReader::new(File::open(path).unwrap()).unwrap();
    r.get_row_iter(None).unwrap().map(Result::unwrap).collect()
}

fn cell(r: &Row, name: &str) -> Field {
    r.get_column_iter()
        .find(|(n, _)| n.as_str() == name)
        .map(|(_, f)| f.clone())
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn parquet_tables_hold_the_json_lines_values() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("measurements_parquet");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("measurements")).unwrap();
    let det = |k: f64| SavedDetection {
        t_s: 0.1 + k * 0.0115,
        u_px: 376.0 + k / 3.0,
        v_px: 240.0 - k * 0.1,
        t_arrival_s: 0.1122 + k * 0.0115,
    };
    // 5,000 units so that the per-unit tables have two row groups (4,096 rows each).
    let (mut m_text, mut t_text) = (String::new(), String::new());
    for i in 0..5_000u64 {
        let n = (i % 4) as usize; // some units without a detection
        let m = SavedMeasurements {
            throw: 0,
            seed: 0,
            sweep_point: 0,
            t_launch_s: 0.1,
            v0_m_s: (i % 7 != 0).then_some(4.0 + i as f64 * 1e-4),
            barrier_times_s: (i % 7 != 0).then_some([0.11, 0.135]),
            detections: (0..n).map(|k| det(k as f64)).collect(),
        };
        let t = SavedTruth {
            throw: 0,
            seed: 0,
            sweep_point: 0,
            t_pass_s: (i % 11 != 0).then_some(0.41),
            pass_m: (i % 11 != 0).then_some([3.0, 0.01 * (i % 5) as f64, 1.0 + 1e-17]),
            v0_true_m_s: 4.0 + i as f64 * 1e-4,
            in_reach: i % 3 == 0,
            frames_detected: n,
            pass_meas_m: (i % 2 == 0).then_some([0.0101, 0.99]),
        };
        m_text += &line(i / 2, 1000 + i / 2, (i % 2) as u32, &m);
        t_text += &line(i / 2, 1000 + i / 2, (i % 2) as u32, &t);
    }
    std::fs::write(dir.join(MEASUREMENTS_FILE), &m_text).unwrap();
    std::fs::write(dir.join(TRUTH_FILE), &t_text).unwrap();
    write_measurements_parquet(&dir).unwrap();

    let m_json: Vec<SavedMeasurements> = m_text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let t_json: Vec<SavedTruth> = t_text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let opt = |v: Option<f64>| v.map_or(Field::Null, Field::Double);

    let units = rows(&dir.join(MEASUREMENTS_PARQUET));
    assert_eq!(units.len(), 5_000);
    let mut want_detections = Vec::new();
    for (r, m) in units.iter().zip(&m_json) {
        assert_eq!(cell(r, "throw"), Field::ULong(m.throw));
        assert_eq!(cell(r, "seed"), Field::ULong(m.seed));
        assert_eq!(cell(r, "sweep_point"), Field::UInt(m.sweep_point));
        assert_eq!(cell(r, "t_launch_s"), Field::Double(m.t_launch_s));
        assert_eq!(cell(r, "v0_m_s"), opt(m.v0_m_s));
        assert_eq!(
            cell(r, "barrier_t2_s"),
            opt(m.barrier_times_s.map(|b| b[1]))
        );
        assert_eq!(
            cell(r, "detections"),
            Field::UInt(m.detections.len() as u32)
        );
        for (k, d) in m.detections.iter().enumerate() {
            want_detections.push((m.throw, m.sweep_point, k as u32, *d));
        }
    }
    let dets = rows(&dir.join(DETECTIONS_PARQUET));
    assert_eq!(dets.len(), want_detections.len());
    for (r, (throw, point, k, d)) in dets.iter().zip(&want_detections) {
        assert_eq!(cell(r, "throw"), Field::ULong(*throw));
        assert_eq!(cell(r, "sweep_point"), Field::UInt(*point));
        assert_eq!(cell(r, "index"), Field::UInt(*k));
        assert_eq!(cell(r, "u_px"), Field::Double(d.u_px));
        assert_eq!(cell(r, "t_arrival_s"), Field::Double(d.t_arrival_s));
    }
    let truth = rows(&dir.join(TRUTH_PARQUET));
    assert_eq!(truth.len(), 5_000);
    for (r, t) in truth.iter().zip(&t_json) {
        assert_eq!(cell(r, "t_pass_s"), opt(t.t_pass_s));
        assert_eq!(cell(r, "pass_z_m"), opt(t.pass_m.map(|p| p[2])));
        assert_eq!(cell(r, "in_reach"), Field::Bool(t.in_reach));
        assert_eq!(
            cell(r, "frames_detected"),
            Field::UInt(t.frames_detected as u32)
        );
        assert_eq!(cell(r, "pass_meas_y_m"), opt(t.pass_meas_m.map(|p| p[0])));
    }
    // A corrupt line is reported by file and line.
    std::fs::write(
        dir.join(TRUTH_FILE),
        "{\"throw\":0,\"seed\":1,\"sweep_point\":0,\"t_pass_s\":}\n",
    )
    .unwrap();
    let e = write_measurements_parquet(&dir).unwrap_err().to_string();
    assert!(e.contains("truth.jsonl:1"), "{e}");
}
