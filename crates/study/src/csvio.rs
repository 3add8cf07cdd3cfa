//! Reading throws.csv back: streaming, line by line, with byte offsets (for resume) and
//! the torn-last-line rule (a line without its `\n` was cut by a kill and does not count).

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use crate::error::io_err;
use crate::row::{CSV_COLUMNS, split_csv};
use crate::{StudyError, ThrowRow};

/// The name of the per-row results file.
pub const THROWS_FILE: &str = "throws.csv";

/// One complete line of throws.csv.
#[derive(Debug)]
pub(crate) struct CsvLine {
    pub row: ThrowRow,
    /// The line as written, with its `\n`.
    pub raw: String,
    /// Byte offset just past this line.
    pub end: u64,
}

/// A streaming reader of throws.csv.
#[derive(Debug)]
pub(crate) struct ThrowsReader {
    path: PathBuf,
    reader: BufReader<File>,
    /// The swept keys (the columns after the fixed ones).
    pub keys: Vec<String>,
    /// The header line, with its `\n`.
    pub header: String,
    /// Byte offset just past the last complete line read.
    pub offset: u64,
    /// 1-based number of the last line read.
    line: u64,
    /// Set once the reader met a last line without `\n` (and dropped it).
    pub torn: bool,
}

impl ThrowsReader {
    pub fn open(path: &Path) -> Result<ThrowsReader, StudyError> {
        let file = File::open(path).map_err(io_err(path))?;
        let mut reader = BufReader::new(file);
        let mut header = String::new();
        reader.read_line(&mut header).map_err(io_err(path))?;
        let bad = |message: String| StudyError::BadCsv {
            path: path.to_owned(),
            line: 1,
            message,
        };
        if !header.ends_with('\n') {
            return Err(bad("the header is incomplete".to_owned()));
        }
        let cols = split_csv(header.trim_end_matches('\n')).map_err(bad)?;
        if cols.len() < CSV_COLUMNS.len() || cols[..CSV_COLUMNS.len()] != CSV_COLUMNS {
            return Err(bad(format!(
                "the header does not start with {}",
                CSV_COLUMNS.join(",")
            )));
        }
        Ok(ThrowsReader {
            path: path.to_owned(),
            keys: cols[CSV_COLUMNS.len()..].to_vec(),
            offset: header.len() as u64,
            header,
            reader,
            line: 1,
            torn: false,
        })
    }

    /// The next complete row, or `None` at the end (after a torn last line, too).
    pub fn next_line(&mut self) -> Result<Option<CsvLine>, StudyError> {
        let mut bytes = Vec::new();
        let n = self
            .reader
            .read_until(b'\n', &mut bytes)
            .map_err(io_err(&self.path))?;
        if n == 0 {
            return Ok(None);
        }
        if bytes.last() != Some(&b'\n') {
            // Cut by a kill (possibly inside a multi-byte character): not a row.
            self.torn = true;
            return Ok(None);
        }
        let raw = String::from_utf8(bytes).map_err(|_| StudyError::BadCsv {
            path: self.path.clone(),
            line: self.line + 1,
            message: "not UTF-8".to_owned(),
        })?;
        self.line += 1;
        let row =
            ThrowRow::from_csv_line(raw.trim_end_matches('\n'), &self.keys).map_err(|message| {
                StudyError::BadCsv {
                    path: self.path.clone(),
                    line: self.line,
                    message,
                }
            })?;
        self.offset += n as u64;
        Ok(Some(CsvLine {
            row,
            raw,
            end: self.offset,
        }))
    }

    /// The 1-based number of the last line read.
    pub fn line_no(&self) -> u64 {
        self.line
    }
}
