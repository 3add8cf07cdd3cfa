//! `throws.parquet` (cargo feature `parquet`): the rows of `throws.csv`, typed.
//!
//! throws.csv stays the durable, append-only record (a kill can tear its last line;
//! resume depends on that). A Parquet file cannot be appended that way, so it is written
//! from throws.csv when a study, a merge or a report finishes, in two streaming passes:
//! the first decides each swept column's type (`crate::table`'s rule: DOUBLE for a key
//! of numbers, else STRING), the second writes row groups of [`ROWS_PER_GROUP`] rows.
//! Memory stays flat in the number of throws.
//!
//! Columns: `crate::table::table_columns`, typed by their [`ColumnKind`]. Unsigned integers carry Parquet's unsigned INTEGER annotation; an empty
//! CSV cell is a null.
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

use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::error::io_err;
use crate::row::{COLUMNS, ColumnKind, ColumnValue};
use crate::table::{TableColumn, note_swept_kinds, row_cells, table_columns};
use crate::{StudyError, ThrowRow};

/// The file name, next to throws.csv.
pub const PARQUET_FILE: &str = "throws.parquet";

/// Rows per row group: about 0.5 MB of column buffers.
const ROWS_PER_GROUP: usize = 4_096;

/// One column's values in the current row group, by Parquet's physical type.
enum Values {
    I64(Vec<i64>),
    I32(Vec<i32>),
    Bytes(Vec<ByteArray>),
    Bool(Vec<bool>),
    Double(Vec<f64>),
}

/// One column of the current row group; an optional one keeps its definition levels.
struct Col {
    values: Values,
    defs: Option<Vec<i16>>,
}

impl Col {
    fn new(kind: ColumnKind, optional: bool) -> Col {
        let values = match kind {
            ColumnKind::U64 => Values::I64(Vec::new()),
            ColumnKind::U32 => Values::I32(Vec::new()),
            ColumnKind::Str => Values::Bytes(Vec::new()),
            ColumnKind::Bool => Values::Bool(Vec::new()),
            ColumnKind::F64 => Values::Double(Vec::new()),
        };
        Col {
            values,
            defs: optional.then(Vec::new),
        }
    }

    /// Adds a cell (`None`: a null); false when it does not fit the column.
    fn push(&mut self, cell: Option<ColumnValue<'_>>) -> bool {
        match &mut self.defs {
            Some(d) => d.push(i16::from(cell.is_some())),
            None if cell.is_none() => return false,
            None => {}
        }
        // Parquet stores UINT_64 in INT64's bits (and UINT_32 in INT32's); readers that
        // honour the annotation read the unsigned value back.
        match (&mut self.values, cell) {
            (_, None) => {}
            (Values::I64(v), Some(ColumnValue::U64(x))) => v.push(x as i64),
            (Values::I32(v), Some(ColumnValue::U32(x))) => v.push(x as i32),
            (Values::Bytes(v), Some(ColumnValue::Str(x))) => v.push(ByteArray::from(x)),
            (Values::Bool(v), Some(ColumnValue::Bool(x))) => v.push(x),
            (Values::Double(v), Some(ColumnValue::F64(x))) => v.push(x),
            _ => return false,
        }
        true
    }

    /// Writes the values, and the levels of an optional column, into `col`.
    fn write(&self, col: &mut SerializedColumnWriter<'_>) -> parquet::errors::Result<()> {
        let defs = self.defs.as_deref();
        match &self.values {
            Values::I64(v) => col.typed::<Int64Type>().write_batch(v, defs, None),
            Values::I32(v) => col.typed::<Int32Type>().write_batch(v, defs, None),
            Values::Bytes(v) => col.typed::<ByteArrayType>().write_batch(v, defs, None),
            Values::Bool(v) => col.typed::<BoolType>().write_batch(v, defs, None),
            Values::Double(v) => col.typed::<DoubleType>().write_batch(v, defs, None),
        }
        .map(drop)
    }
}

/// The current row group: one [`Col`] per file column.
struct Group {
    cols: Vec<Col>,
    /// The swept columns' kinds ([`ColumnKind::F64`] or [`ColumnKind::Str`]).
    swept: Vec<ColumnKind>,
    rows: usize,
}

impl Group {
    fn new(columns: &[TableColumn<'_>]) -> Group {
        Group {
            cols: columns.iter().map(|&(_, k, o)| Col::new(k, o)).collect(),
            swept: columns[COLUMNS.len()..].iter().map(|c| c.1).collect(),
            rows: 0,
        }
    }

    /// Adds a row; false when it does not fit the columns.
    fn push(&mut self, r: &ThrowRow) -> bool {
        let cells = row_cells(r, &self.swept);
        if cells.len() != self.cols.len() {
            return false;
        }
        self.rows += 1;
        self.cols.iter_mut().zip(cells).all(|(c, v)| c.push(v))
    }
}

/// The file's schema: `columns` from [`table_columns`], in their order.
fn schema(columns: &[TableColumn<'_>]) -> parquet::errors::Result<Type> {
    let fields = columns
        .iter()
        .map(|&(name, kind, optional)| primitive(name, kind, optional))
        .collect::<parquet::errors::Result<Vec<_>>>()?;
    Type::group_type_builder("throw_row")
        .with_fields(fields)
        .build()
}

/// One column's type: whole numbers carry the unsigned INTEGER annotation, text STRING.
fn primitive(name: &str, kind: ColumnKind, optional: bool) -> parquet::errors::Result<Arc<Type>> {
    let unsigned = |bits| Some(LogicalType::integer(bits, false));
    let (physical, logical) = match kind {
        ColumnKind::U64 => (Physical::INT64, unsigned(64)),
        ColumnKind::U32 => (Physical::INT32, unsigned(32)),
        ColumnKind::Str => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
        ColumnKind::Bool => (Physical::BOOLEAN, None),
        ColumnKind::F64 => (Physical::DOUBLE, None),
    };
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
        note_swept_kinds(&mut numeric, &line.row);
    }

    // Pass 2: the rows, a row group at a time.
    let columns = table_columns(&keys, &numeric);
    let schema = Arc::new(schema(&columns).map_err(pq_err)?);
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
    let mut group = Group::new(&columns);
    while let Some(line) = reader.next_line()? {
        if !group.push(&line.row) {
            return Err(pq_err(parquet::errors::ParquetError::General(format!(
                "line {} does not fit the columns",
                reader.line_no()
            ))));
        }
        if group.rows == ROWS_PER_GROUP {
            write_group(&mut writer, &group).map_err(pq_err)?;
            group = Group::new(&columns);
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

/// Writes `g` as one row group, its columns in the schema's order.
fn write_group(
    writer: &mut SerializedFileWriter<BufWriter<File>>,
    g: &Group,
) -> parquet::errors::Result<()> {
    let mut rg = writer.next_row_group()?;
    for (n, c) in g.cols.iter().enumerate() {
        let Some(mut col) = rg.next_column()? else {
            return Err(parquet::errors::ParquetError::General(format!(
                "the schema has fewer columns than the writer ({n})"
            )));
        };
        c.write(&mut col)?;
        col.close()?;
    }
    rg.close().map(drop)
}
