//! `throws.parquet` (cargo feature `parquet`): the rows of `throws.csv`, typed.
//!
//! throws.csv stays the durable, append-only record (a kill can tear its last line;
//! resume depends on that). A Parquet file cannot be appended that way, so it is written
//! from throws.csv when a study, a merge or a report finishes, in two streaming passes:
//! the first decides each swept column's type (DOUBLE when every value parses as a
//! finite number, else STRING), the second writes row groups of [`ROWS_PER_GROUP`] rows.
//! Memory stays flat in the number of throws.
//!
//! Columns: those of [`CSV_COLUMNS`] in their order, then one per swept key. Unsigned
//! integers carry Parquet's unsigned INTEGER annotation; an empty CSV cell is a null.
//! The file is written uncompressed (no codec crates in the build) and its bytes depend
//! only on throws.csv.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::Arc;

use parquet::basic::{LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int32Type, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::{SerializedColumnWriter, SerializedFileWriter};
use parquet::schema::types::Type;

use crate::csvio::ThrowsReader;
use crate::error::io_err;
use crate::{StudyError, THROWS_FILE, ThrowRow};

/// The file name, next to throws.csv.
pub const PARQUET_FILE: &str = "throws.parquet";

/// Rows per row group: about 0.5 MB of column buffers.
const ROWS_PER_GROUP: usize = 4_096;

/// One swept column's values in the current row group.
enum Swept {
    Number(Vec<f64>, Vec<i16>),
    Text(Vec<ByteArray>, Vec<i16>),
}

/// The current row group's columns (optional ones keep their definition levels).
#[derive(Default)]
struct Group {
    throw: Vec<i64>,
    seed: Vec<i64>,
    sweep_point: Vec<i32>,
    estimator: Vec<ByteArray>,
    caught: Vec<bool>,
    miss_reason: (Vec<ByteArray>, Vec<i16>),
    /// err_y, err_z, pass_y, pass_z, pred_y, pred_z.
    metres: [(Vec<f64>, Vec<i16>); 6],
    v0_true: Vec<f64>,
    v0_measured: (Vec<f64>, Vec<i16>),
    frames_detected: Vec<i32>,
    gripper: [(Vec<f64>, Vec<i16>); 2],
    in_reach: Vec<bool>,
    /// pass_meas_y, pass_meas_z, err_meas_y, err_meas_z.
    measured: [(Vec<f64>, Vec<i16>); 4],
    swept: Vec<Swept>,
    rows: usize,
}

fn push_opt<T>(col: &mut (Vec<T>, Vec<i16>), v: Option<T>) {
    match v {
        Some(v) => {
            col.0.push(v);
            col.1.push(1);
        }
        None => col.1.push(0),
    }
}

impl Group {
    fn new(numeric: &[bool]) -> Group {
        Group {
            swept: numeric
                .iter()
                .map(|&n| {
                    if n {
                        Swept::Number(Vec::new(), Vec::new())
                    } else {
                        Swept::Text(Vec::new(), Vec::new())
                    }
                })
                .collect(),
            ..Group::default()
        }
    }

    fn push(&mut self, r: &ThrowRow) {
        // Parquet stores UINT_64 in INT64's bits; readers that honour the annotation
        // read the u64 back.
        self.throw.push(r.throw as i64);
        self.seed.push(r.seed as i64);
        self.sweep_point.push(r.sweep_point as i32);
        self.estimator.push(ByteArray::from(r.estimator.as_str()));
        self.caught.push(r.caught);
        push_opt(
            &mut self.miss_reason,
            r.miss_reason.as_deref().map(ByteArray::from),
        );
        let metres = [
            r.err_y_m, r.err_z_m, r.pass_y_m, r.pass_z_m, r.pred_y_m, r.pred_z_m,
        ];
        for (col, v) in self.metres.iter_mut().zip(metres) {
            push_opt(col, v);
        }
        self.v0_true.push(r.v0_true_m_s);
        push_opt(&mut self.v0_measured, r.v0_measured_m_s);
        self.frames_detected.push(r.frames_detected as i32);
        for (col, v) in self
            .gripper
            .iter_mut()
            .zip([r.gripper_err_y_m, r.gripper_err_z_m])
        {
            push_opt(col, v);
        }
        self.in_reach.push(r.in_reach);
        let measured = [
            r.pass_meas_y_m,
            r.pass_meas_z_m,
            r.err_meas_y_m,
            r.err_meas_z_m,
        ];
        for (col, v) in self.measured.iter_mut().zip(measured) {
            push_opt(col, v);
        }
        for (col, (_, value)) in self.swept.iter_mut().zip(&r.swept) {
            match col {
                Swept::Number(v, d) => match parse_number(value) {
                    Some(x) => {
                        v.push(x);
                        d.push(1);
                    }
                    None => d.push(0),
                },
                Swept::Text(v, d) => {
                    if value.is_empty() {
                        d.push(0);
                    } else {
                        v.push(ByteArray::from(value.as_str()));
                        d.push(1);
                    }
                }
            }
        }
        self.rows += 1;
    }
}

fn parse_number(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

fn primitive(
    name: &str,
    physical: Physical,
    logical: Option<LogicalType>,
    optional: bool,
) -> parquet::errors::Result<Arc<Type>> {
    let repetition = if optional {
        Repetition::OPTIONAL
    } else {
        Repetition::REQUIRED
    };
    Type::primitive_type_builder(name, physical)
        .with_repetition(repetition)
        .with_logical_type(logical)
        .build()
        .map(Arc::new)
}

fn schema(keys: &[String], numeric: &[bool]) -> parquet::errors::Result<Type> {
    let unsigned = |bits| Some(LogicalType::integer(bits, false));
    let double = |name: &str, optional| primitive(name, Physical::DOUBLE, None, optional);
    let mut fields = vec![
        primitive("throw", Physical::INT64, unsigned(64), false)?,
        primitive("seed", Physical::INT64, unsigned(64), false)?,
        primitive("sweep_point", Physical::INT32, unsigned(32), false)?,
        primitive(
            "estimator",
            Physical::BYTE_ARRAY,
            Some(LogicalType::String),
            false,
        )?,
        primitive("caught", Physical::BOOLEAN, None, false)?,
        primitive(
            "miss_reason",
            Physical::BYTE_ARRAY,
            Some(LogicalType::String),
            true,
        )?,
    ];
    for name in [
        "err_y_m", "err_z_m", "pass_y_m", "pass_z_m", "pred_y_m", "pred_z_m",
    ] {
        fields.push(double(name, true)?);
    }
    fields.push(double("v0_true_m_s", false)?);
    fields.push(double("v0_measured_m_s", true)?);
    fields.push(primitive(
        "frames_detected",
        Physical::INT32,
        unsigned(32),
        false,
    )?);
    fields.push(double("gripper_err_y_m", true)?);
    fields.push(double("gripper_err_z_m", true)?);
    fields.push(primitive("in_reach", Physical::BOOLEAN, None, false)?);
    for name in [
        "pass_meas_y_m",
        "pass_meas_z_m",
        "err_meas_y_m",
        "err_meas_z_m",
    ] {
        fields.push(double(name, true)?);
    }
    for (key, &n) in keys.iter().zip(numeric) {
        fields.push(if n {
            double(key, true)?
        } else {
            primitive(key, Physical::BYTE_ARRAY, Some(LogicalType::String), true)?
        });
    }
    Type::group_type_builder("throw_row")
        .with_fields(fields)
        .build()
}

/// Writes `dir/throws.parquet` from `dir/throws.csv`; returns its path.
pub fn write_throws_parquet(dir: &Path) -> Result<std::path::PathBuf, StudyError> {
    let csv = dir.join(THROWS_FILE);
    let out = dir.join(PARQUET_FILE);
    let pq_err = |e: parquet::errors::ParquetError| StudyError::Io {
        path: out.clone(),
        source: std::io::Error::other(e.to_string()),
    };

    // Pass 1: which swept columns are numbers.
    let mut reader = ThrowsReader::open(&csv)?;
    let keys = reader.keys.clone();
    let mut numeric = vec![true; keys.len()];
    while let Some(line) = reader.next_line()? {
        for (n, (_, v)) in numeric.iter_mut().zip(&line.row.swept) {
            if !v.is_empty() && parse_number(v).is_none() {
                *n = false;
            }
        }
    }

    // Pass 2: the rows, a row group at a time.
    let schema = Arc::new(schema(&keys, &numeric).map_err(pq_err)?);
    let props = Arc::new(
        WriterProperties::builder()
            .set_created_by(format!("catchbench {}", env!("CARGO_PKG_VERSION")))
            .build(),
    );
    let tmp = dir.join(format!("{PARQUET_FILE}.tmp"));
    let file = File::create(&tmp).map_err(io_err(&tmp))?;
    let mut writer =
        SerializedFileWriter::new(BufWriter::new(file), schema, props).map_err(pq_err)?;
    let mut reader = ThrowsReader::open(&csv)?;
    let mut group = Group::new(&numeric);
    while let Some(line) = reader.next_line()? {
        group.push(&line.row);
        if group.rows == ROWS_PER_GROUP {
            write_group(&mut writer, &group).map_err(pq_err)?;
            group = Group::new(&numeric);
        }
    }
    if group.rows > 0 {
        write_group(&mut writer, &group).map_err(pq_err)?;
    }
    let buf = writer.into_inner().map_err(pq_err)?;
    let file = buf.into_inner().map_err(|e| StudyError::Io {
        path: tmp.clone(),
        source: e.into_error(),
    })?;
    file.sync_all().map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, &out).map_err(io_err(&out))?;
    Ok(out)
}

fn write_group(
    writer: &mut SerializedFileWriter<BufWriter<File>>,
    g: &Group,
) -> parquet::errors::Result<()> {
    let mut rg = writer.next_row_group()?;
    let mut n = 0usize;
    let mut next =
        |rg: &mut parquet::file::writer::SerializedRowGroupWriter<'_, _>,
         write: &mut dyn FnMut(&mut SerializedColumnWriter<'_>) -> parquet::errors::Result<()>|
         -> parquet::errors::Result<()> {
            let Some(mut col) = rg.next_column()? else {
                return Err(parquet::errors::ParquetError::General(format!(
                    "the schema has fewer columns than the writer ({n})"
                )));
            };
            write(&mut col)?;
            n += 1;
            col.close()
        };
    next(&mut rg, &mut |c| {
        c.typed::<Int64Type>()
            .write_batch(&g.throw, None, None)
            .map(drop)
    })?;
    next(&mut rg, &mut |c| {
        c.typed::<Int64Type>()
            .write_batch(&g.seed, None, None)
            .map(drop)
    })?;
    next(&mut rg, &mut |c| {
        c.typed::<Int32Type>()
            .write_batch(&g.sweep_point, None, None)
            .map(drop)
    })?;
    next(&mut rg, &mut |c| {
        c.typed::<ByteArrayType>()
            .write_batch(&g.estimator, None, None)
            .map(drop)
    })?;
    next(&mut rg, &mut |c| {
        c.typed::<BoolType>()
            .write_batch(&g.caught, None, None)
            .map(drop)
    })?;
    next(&mut rg, &mut |c| {
        c.typed::<ByteArrayType>()
            .write_batch(&g.miss_reason.0, Some(&g.miss_reason.1), None)
            .map(drop)
    })?;
    for (v, d) in &g.metres {
        next(&mut rg, &mut |c| {
            c.typed::<DoubleType>()
                .write_batch(v, Some(d), None)
                .map(drop)
        })?;
    }
    next(&mut rg, &mut |c| {
        c.typed::<DoubleType>()
            .write_batch(&g.v0_true, None, None)
            .map(drop)
    })?;
    next(&mut rg, &mut |c| {
        c.typed::<DoubleType>()
            .write_batch(&g.v0_measured.0, Some(&g.v0_measured.1), None)
            .map(drop)
    })?;
    next(&mut rg, &mut |c| {
        c.typed::<Int32Type>()
            .write_batch(&g.frames_detected, None, None)
            .map(drop)
    })?;
    for (v, d) in &g.gripper {
        next(&mut rg, &mut |c| {
            c.typed::<DoubleType>()
                .write_batch(v, Some(d), None)
                .map(drop)
        })?;
    }
    next(&mut rg, &mut |c| {
        c.typed::<BoolType>()
            .write_batch(&g.in_reach, None, None)
            .map(drop)
    })?;
    for (v, d) in &g.measured {
        next(&mut rg, &mut |c| {
            c.typed::<DoubleType>()
                .write_batch(v, Some(d), None)
                .map(drop)
        })?;
    }
    for s in &g.swept {
        next(&mut rg, &mut |c| match s {
            Swept::Number(v, d) => c
                .typed::<DoubleType>()
                .write_batch(v, Some(d), None)
                .map(drop),
            Swept::Text(v, d) => c
                .typed::<ByteArrayType>()
                .write_batch(v, Some(d), None)
                .map(drop),
        })?;
    }
    rg.close().map(drop)
}
