//! The CSV files a user writes (`track --times`, `calibrate --world-views`), read with a
//! real CSV reader: RFC 4180 quoting (a quoted field may hold commas, quotes and line
//! breaks), columns found by their header name in any order, extra columns ignored,
//! blank lines and lines starting with `#` skipped, cells trimmed. Every error names the
//! file and the line.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::RecordedError;

/// A user's CSV: the records with their line numbers, and where each needed column is.
#[derive(Debug)]
pub struct UserCsv {
    path: PathBuf,
    columns: HashMap<String, usize>,
    records: Vec<(u64, csv::StringRecord)>,
}

/// One record of a [`UserCsv`].
#[derive(Debug, Clone, Copy)]
pub struct CsvRow<'a> {
    table: &'a UserCsv,
    line: u64,
    record: &'a csv::StringRecord,
}

fn at_line(path: &Path, line: u64, reason: impl Into<String>) -> RecordedError {
    RecordedError::Input {
        what: format!("{}:{line}", path.display()),
        reason: reason.into(),
    }
}

/// The 1-based line where the record at `pos` starts in `text`, counted from its byte
/// offset past any blank lines before it (the csv crate's position of a record is where
/// its reader stood, before the blank lines it skips).
fn line_at(text: &[u8], pos: &csv::Position) -> u64 {
    let from = usize::try_from(pos.byte()).map_or(text.len(), |b| b.min(text.len()));
    let blank = text.get(from..).map_or(0, |t| {
        t.iter().take_while(|c| c.is_ascii_whitespace()).count()
    });
    let end = from + blank;
    1 + text
        .get(..end)
        .map_or(0, |t| t.iter().filter(|&&c| c == b'\n').count() as u64)
}

impl UserCsv {
    /// Reads `path`, whose header must name every column of `required` (in any order,
    /// among any others).
    pub fn read(path: &Path, required: &[&str]) -> Result<Self, RecordedError> {
        let text = std::fs::read(path).map_err(|e| RecordedError::Input {
            what: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::parse(path, &text, required)
    }

    /// [`UserCsv::read`] on text already in memory; `path` names it in errors.
    pub fn parse(path: &Path, text: &[u8], required: &[&str]) -> Result<Self, RecordedError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text);
        let mut header: Option<(u64, csv::StringRecord)> = None;
        let mut records = Vec::new();
        for r in reader.records() {
            let record = r.map_err(|e| {
                let line = e.position().map_or(0, |p| line_at(text, p));
                at_line(path, line, format!("not readable as CSV: {e}"))
            })?;
            let line = record.position().map_or(0, |p| line_at(text, p));
            if record.iter().all(str::is_empty) {
                continue;
            }
            if header.is_none() {
                header = Some((line, record));
            } else {
                records.push((line, record));
            }
        }
        let wanted = required.join(",");
        let Some((hline, header)) = header else {
            return Err(RecordedError::Input {
                what: path.display().to_string(),
                reason: format!("empty: expected a header naming the columns {wanted}"),
            });
        };
        let mut columns = HashMap::new();
        for (i, name) in header.iter().enumerate() {
            if columns.insert(name.to_owned(), i).is_some() && required.contains(&name) {
                return Err(at_line(
                    path,
                    hline,
                    format!("the header names column `{name}` twice"),
                ));
            }
        }
        if let Some(missing) = required.iter().find(|c| !columns.contains_key(**c)) {
            return Err(at_line(
                path,
                hline,
                format!(
                    "the header `{}` has no column `{missing}` (needed: {wanted})",
                    header.iter().collect::<Vec<_>>().join(",")
                ),
            ));
        }
        Ok(Self {
            path: path.to_owned(),
            columns,
            records,
        })
    }

    /// The records after the header, in file order.
    pub fn rows(&self) -> impl Iterator<Item = CsvRow<'_>> {
        self.records.iter().map(|(line, record)| CsvRow {
            table: self,
            line: *line,
            record,
        })
    }
}

impl CsvRow<'_> {
    /// The record's line in the file (1-based).
    pub fn line(&self) -> u64 {
        self.line
    }

    /// An error at this record's line.
    pub fn error(&self, reason: impl Into<String>) -> RecordedError {
        at_line(&self.table.path, self.line, reason)
    }

    /// The cell of `column` (a column [`UserCsv::read`] required); an error if the record
    /// is too short to hold it or it is empty.
    pub fn text(&self, column: &str) -> Result<&str, RecordedError> {
        self.cell(column)
            .ok_or_else(|| self.error(format!("no value in column `{column}`")))
    }

    /// The non-empty cell of `column`, if the file has the column and the record the cell.
    fn cell(&self, column: &str) -> Option<&str> {
        self.table
            .columns
            .get(column)
            .and_then(|&i| self.record.get(i))
            .filter(|s| !s.is_empty())
    }

    /// The cell of `column` as a finite number, or none when the column is not in the
    /// file or the cell is empty.
    pub fn optional_number(&self, column: &str) -> Result<Option<f64>, RecordedError> {
        self.cell(column)
            .is_some()
            .then(|| self.number(column))
            .transpose()
    }

    /// The cell of `column` as a finite number.
    pub fn number(&self, column: &str) -> Result<f64, RecordedError> {
        let s = self.text(column)?;
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.error(format!("`{column}` is `{s}`, not a finite number")))
    }
}

#[cfg(test)]
mod tests {
    //! Quoting, column order, extra columns, comments and the errors' file and line.
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn parse(text: &str, required: &[&str]) -> Result<UserCsv, RecordedError> {
        UserCsv::parse(Path::new("u.csv"), text.as_bytes(), required)
    }

    #[test]
    fn columns_by_header_quoted_fields_and_extra_columns() {
        let t = parse(
            "# recorded 3 June\nnote,t_s,file\n\"a, b\",0.5,\"x,\"\"1\"\".png\"\n\n  , 0.25 ,y.png\n",
            &["file", "t_s"],
        )
        .unwrap();
        let rows: Vec<_> = t.rows().collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].text("file").unwrap(), "x,\"1\".png");
        assert_eq!(rows[0].number("t_s").unwrap(), 0.5);
        assert_eq!(rows[0].line(), 3);
        assert_eq!(rows[1].text("file").unwrap(), "y.png");
        assert_eq!(rows[1].number("t_s").unwrap(), 0.25);
        assert_eq!(rows[1].line(), 5);
    }

    #[test]
    fn errors_name_the_file_and_the_line() {
        let e = parse("file,time\na,1\n", &["file", "t_s"]).unwrap_err();
        let s = e.to_string();
        assert!(s.starts_with("u.csv:1:") && s.contains("`t_s`"), "{s}");
        let t = parse("file,t_s\na,1\nb,x\nc\n", &["file", "t_s"]).unwrap();
        let rows: Vec<_> = t.rows().collect();
        let s = rows[1].number("t_s").unwrap_err().to_string();
        assert!(s.starts_with("u.csv:3:") && s.contains("`x`"), "{s}");
        let s = rows[2].number("t_s").unwrap_err().to_string();
        assert!(s.starts_with("u.csv:4:") && s.contains("no value"), "{s}");
        assert!(
            parse("", &["file"])
                .unwrap_err()
                .to_string()
                .contains("empty")
        );
        let s = parse("file,file\n", &["file"]).unwrap_err().to_string();
        assert!(s.contains("twice"), "{s}");
    }
}
