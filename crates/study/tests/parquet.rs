//! `throws.parquet` (cargo feature `parquet`): read back with the parquet crate's own
//! reader, it holds exactly the rows of throws.csv, typed; its bytes do not depend on
//! the thread count. Run with `cargo test -p catchbench-study --features parquet`.
#![cfg(feature = "parquet")]
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use std::fs::File;

use catchbench_study::parquet::file::reader::{FileReader, SerializedFileReader};
use catchbench_study::parquet::record::Field;
use catchbench_study::{COLUMNS, CSV_COLUMNS, ColumnValue, PARQUET_FILE, ThrowRow, run_study};
use common::*;

fn opt_f64(f: &Field) -> Option<f64> {
    match f {
        Field::Double(x) => Some(*x),
        Field::Null => None,
        other => panic!("expected a double or null, got {other:?}"),
    }
}

/// The Parquet field a fixed column's cell should read back as: unsigned whole numbers,
/// text, booleans, doubles; an empty cell a null.
fn field(cell: Option<ColumnValue<'_>>) -> Field {
    match cell {
        Some(ColumnValue::U64(x)) => Field::ULong(x),
        Some(ColumnValue::U32(x)) => Field::UInt(x),
        Some(ColumnValue::Str(s)) => Field::Str(s.to_owned()),
        Some(ColumnValue::Bool(b)) => Field::Bool(b),
        Some(ColumnValue::F64(x)) => Field::Double(x),
        None => Field::Null,
    }
}

#[test]
fn parquet_rows_equal_the_csv_rows_for_any_thread_count() {
    // 520 throws × 4 sweep points × 2 estimators = 4,160 rows: row groups of 4,096 and 64.
    let spec = spec(520);
    let a = scratch("parquet_1");
    let b = scratch("parquet_3");
    run_study(&spec, &opts(1), &a, &runner(true)).unwrap();
    run_study(&spec, &opts(3), &b, &runner(true)).unwrap();
    assert_eq!(read(&a.join(PARQUET_FILE)), read(&b.join(PARQUET_FILE)));

    let text = std::fs::read_to_string(a.join("throws.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keys: Vec<String> = header[CSV_COLUMNS.len()..]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    let csv_rows: Vec<ThrowRow> = lines
        .map(|l| ThrowRow::from_csv_line(l, &keys).unwrap())
        .collect();
    assert_eq!(csv_rows.len(), 4_160);

    let reader = SerializedFileReader::new(File::open(a.join(PARQUET_FILE)).unwrap()).unwrap();
    let meta = reader.metadata();
    assert_eq!(meta.file_metadata().num_rows(), 4_160);
    assert_eq!(meta.num_row_groups(), 2);
    let names: Vec<String> = meta
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_owned())
        .collect();
    assert_eq!(names, header);

    let mut n = 0;
    for (row, want) in reader.get_row_iter(None).unwrap().zip(&csv_rows) {
        let row = row.unwrap();
        let f: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        for (k, c) in COLUMNS.iter().enumerate() {
            assert_eq!(f[k], &field(c.value(want)), "column {}", c.name);
        }
        // The swept values are numbers, so they are typed as doubles.
        for (k, (_, v)) in want.swept.iter().enumerate() {
            let at = COLUMNS.len() + k;
            assert_eq!(opt_f64(f[at]), Some(v.parse::<f64>().unwrap()));
        }
        n += 1;
    }
    assert_eq!(n, 4_160);
}
