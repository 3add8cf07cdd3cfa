//! throws.csv as a typed table: its columns and their types, for the writers of typed
//! copies (throws.parquet, the Python package's Arrow table). The fixed columns are
//! [`COLUMNS`]; one per swept key follows them, a number column when every value of the
//! key parses as a finite number, else text; both optional (an empty cell is a null).

use std::path::Path;

use crate::csvio::{THROWS_FILE, ThrowsReader};
use crate::row::{COLUMNS, ColumnKind, ColumnValue};
use crate::{StudyError, ThrowRow};

/// A column of the typed table: its name, its kind and whether it is optional.
pub type TableColumn<'a> = (&'a str, ColumnKind, bool);

/// The table's columns: [`COLUMNS`], then one per swept key, an optional double where
/// `numeric`, else optional text.
pub fn table_columns<'a>(keys: &'a [String], numeric: &[bool]) -> Vec<TableColumn<'a>> {
    let fixed = COLUMNS.iter().map(|c| (c.name, c.kind(), c.optional()));
    let swept = keys.iter().zip(numeric).map(|(key, &n)| {
        let kind = if n { ColumnKind::F64 } else { ColumnKind::Str };
        (key.as_str(), kind, true)
    });
    fixed.chain(swept).collect()
}

/// Marks in `numeric` (one per swept key, all true at first) the keys whose value in
/// `row` is not a number.
pub fn note_swept_kinds(numeric: &mut [bool], row: &ThrowRow) {
    for (n, (_, v)) in numeric.iter_mut().zip(&row.swept) {
        if !v.is_empty() && parse_number(v).is_none() {
            *n = false;
        }
    }
}

/// A row's cells in the order of [`table_columns`]; `swept` the swept columns' kinds
/// ([`ColumnKind::F64`] or [`ColumnKind::Str`]).
pub fn row_cells<'a>(r: &'a ThrowRow, swept: &[ColumnKind]) -> Vec<Option<ColumnValue<'a>>> {
    let fixed = COLUMNS.iter().map(|c| c.value(r));
    let swept = (r.swept.iter().zip(swept)).map(|((_, v), &k)| swept_value(v, k));
    fixed.chain(swept).collect()
}

/// A swept value as a cell of its column's kind: a number in a number column (every
/// value there is one), else its text; empty is a null.
fn swept_value(s: &str, kind: ColumnKind) -> Option<ColumnValue<'_>> {
    match kind {
        ColumnKind::F64 => parse_number(s).map(ColumnValue::F64),
        _ => (!s.is_empty()).then_some(ColumnValue::Str(s)),
    }
}

fn parse_number(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// All rows of `dir/throws.csv`, with the swept keys (the header's columns after
/// [`COLUMNS`]) and which of them are numbers.
pub fn read_throws(dir: &Path) -> Result<ThrowsTable, StudyError> {
    let mut reader = ThrowsReader::open(&dir.join(THROWS_FILE))?;
    let keys = reader.keys.clone();
    let mut numeric = vec![true; keys.len()];
    let mut rows = Vec::new();
    while let Some(line) = reader.next_line()? {
        note_swept_kinds(&mut numeric, &line.row);
        rows.push(line.row);
    }
    Ok(ThrowsTable {
        keys,
        numeric,
        rows,
    })
}

/// The rows of a throws.csv, read whole ([`read_throws`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ThrowsTable {
    /// The swept keys, in the header's order.
    pub keys: Vec<String>,
    /// Whether each swept key's values are all numbers.
    pub numeric: Vec<bool>,
    /// The rows, in the file's order.
    pub rows: Vec<ThrowRow>,
}

impl ThrowsTable {
    /// The table's columns ([`table_columns`]).
    pub fn columns(&self) -> Vec<TableColumn<'_>> {
        table_columns(&self.keys, &self.numeric)
    }
}
