//! A flat Parquet table written row by row (cargo feature `parquet`), for files whose
//! columns the caller names: whole numbers with Parquet's unsigned annotation, doubles
//! (nullable or not) and booleans, uncompressed, in row groups of [`ROWS_PER_GROUP`]
//! rows, so that memory stays flat in the number of rows. Written under a temporary name
//! and renamed when finished.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, DoubleType, Int32Type, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use crate::StudyError;
use crate::error::io_err;

/// Rows per row group.
pub const ROWS_PER_GROUP: usize = 4_096;

/// A column's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// u64 (INT64, unsigned).
    U64,
    /// u32 (INT32, unsigned).
    U32,
    /// f64 (DOUBLE).
    F64,
    /// f64 or null (optional DOUBLE).
    OptF64,
    /// bool (BOOLEAN).
    Bool,
}

/// One cell, of its column's [`Kind`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// For [`Kind::U64`].
    U64(u64),
    /// For [`Kind::U32`].
    U32(u32),
    /// For [`Kind::F64`].
    F64(f64),
    /// For [`Kind::OptF64`].
    OptF64(Option<f64>),
    /// For [`Kind::Bool`].
    Bool(bool),
}

/// One column's values in the current row group (definition levels for the optional).
enum Values {
    I64(Vec<i64>),
    I32(Vec<i32>),
    F64(Vec<f64>),
    OptF64(Vec<f64>, Vec<i16>),
    Bool(Vec<bool>),
}

impl Values {
    fn new(kind: Kind) -> Values {
        match kind {
            Kind::U64 => Values::I64(Vec::new()),
            Kind::U32 => Values::I32(Vec::new()),
            Kind::F64 => Values::F64(Vec::new()),
            Kind::OptF64 => Values::OptF64(Vec::new(), Vec::new()),
            Kind::Bool => Values::Bool(Vec::new()),
        }
    }

    /// Adds `cell`; false when it is not of this column's kind.
    fn push(&mut self, cell: Cell) -> bool {
        // Parquet stores UINT_64 in INT64's bits (and UINT_32 in INT32's); readers that
        // honour the annotation read the unsigned value back.
        match (self, cell) {
            (Values::I64(v), Cell::U64(x)) => v.push(x as i64),
            (Values::I32(v), Cell::U32(x)) => v.push(x as i32),
            (Values::F64(v), Cell::F64(x)) => v.push(x),
            (Values::OptF64(v, d), Cell::OptF64(x)) => {
                if let Some(x) = x {
                    v.push(x);
                }
                d.push(i16::from(x.is_some()));
            }
            (Values::Bool(v), Cell::Bool(x)) => v.push(x),
            _ => return false,
        }
        true
    }
}

/// A Parquet file being written row by row.
pub struct TableWriter {
    path: PathBuf,
    tmp: PathBuf,
    kinds: Vec<Kind>,
    writer: SerializedFileWriter<BufWriter<File>>,
    group: Vec<Values>,
    rows: usize,
}

impl std::fmt::Debug for TableWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableWriter")
            .field("path", &self.path)
            .field("kinds", &self.kinds)
            .finish_non_exhaustive()
    }
}

impl TableWriter {
    /// Starts `path` with the columns `columns` (name, kind) in order.
    pub fn create(path: &Path, columns: &[(&str, Kind)]) -> Result<TableWriter, StudyError> {
        let pq = pq_err(path);
        let fields = columns
            .iter()
            .map(|&(name, kind)| field(name, kind).map(Arc::new))
            .collect::<Result<Vec<_>, _>>()
            .map_err(&pq)?;
        let schema = Type::group_type_builder("row")
            .with_fields(fields)
            .build()
            .map_err(&pq)?;
        let props = WriterProperties::builder()
            .set_created_by(format!("catchbench {}", env!("CARGO_PKG_VERSION")))
            .build();
        let tmp = path.with_extension("parquet.tmp");
        let file = File::create(&tmp).map_err(io_err(&tmp))?;
        let writer =
            SerializedFileWriter::new(BufWriter::new(file), Arc::new(schema), Arc::new(props))
                .map_err(&pq)?;
        let kinds: Vec<Kind> = columns.iter().map(|c| c.1).collect();
        Ok(TableWriter {
            path: path.to_owned(),
            tmp,
            group: kinds.iter().map(|&k| Values::new(k)).collect(),
            kinds,
            writer,
            rows: 0,
        })
    }

    /// Adds a row: one cell per column, of the column's kind.
    pub fn push(&mut self, row: &[Cell]) -> Result<(), StudyError> {
        let bad = || StudyError::Io {
            path: self.path.clone(),
            source: std::io::Error::other("a row that does not fit the table's columns"),
        };
        if row.len() != self.group.len() {
            return Err(bad());
        }
        for (col, &cell) in self.group.iter_mut().zip(row) {
            if !col.push(cell) {
                return Err(bad());
            }
        }
        self.rows += 1;
        if self.rows == ROWS_PER_GROUP {
            self.flush_group()?;
        }
        Ok(())
    }

    fn flush_group(&mut self) -> Result<(), StudyError> {
        let pq = pq_err(&self.path);
        let group = std::mem::replace(
            &mut self.group,
            self.kinds.iter().map(|&k| Values::new(k)).collect(),
        );
        self.rows = 0;
        let mut rg = self.writer.next_row_group().map_err(&pq)?;
        for values in &group {
            let mut col = rg
                .next_column()
                .map_err(&pq)?
                .ok_or_else(|| pq(parquet::errors::ParquetError::General("columns".into())))?;
            match values {
                Values::I64(v) => col.typed::<Int64Type>().write_batch(v, None, None),
                Values::I32(v) => col.typed::<Int32Type>().write_batch(v, None, None),
                Values::F64(v) => col.typed::<DoubleType>().write_batch(v, None, None),
                Values::OptF64(v, d) => col.typed::<DoubleType>().write_batch(v, Some(d), None),
                Values::Bool(v) => col.typed::<BoolType>().write_batch(v, None, None),
            }
            .map_err(&pq)?;
            col.close().map_err(&pq)?;
        }
        rg.close().map_err(&pq)?;
        Ok(())
    }

    /// Writes the last row group and the footer, and puts the file in place.
    pub fn finish(mut self) -> Result<PathBuf, StudyError> {
        if self.rows > 0 {
            self.flush_group()?;
        }
        let buf = self.writer.into_inner().map_err(pq_err(&self.path))?;
        crate::manifest::finish_tmp(buf, &self.tmp, &self.path)?;
        Ok(self.path)
    }
}

fn pq_err(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> StudyError + '_ {
    move |e| StudyError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
    }
}

fn field(name: &str, kind: Kind) -> parquet::errors::Result<Type> {
    let (physical, logical, repetition) = match kind {
        Kind::U64 => (
            Physical::INT64,
            Some(LogicalType::integer(64, false)),
            Repetition::REQUIRED,
        ),
        Kind::U32 => (
            Physical::INT32,
            Some(LogicalType::integer(32, false)),
            Repetition::REQUIRED,
        ),
        Kind::F64 => (Physical::DOUBLE, None, Repetition::REQUIRED),
        Kind::OptF64 => (Physical::DOUBLE, None, Repetition::OPTIONAL),
        Kind::Bool => (Physical::BOOLEAN, None, Repetition::REQUIRED),
    };
    Type::primitive_type_builder(name, physical)
        .with_repetition(repetition)
        .with_logical_type(logical)
        .build()
}
