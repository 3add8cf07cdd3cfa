//! One row of `throws.csv`, and its CSV text.

use serde::{Deserialize, Serialize};

/// Makes the [`Column`] of a [`ThrowRow`] field, named like the field; the literal is the
/// unit the name ends with.
macro_rules! column {
    ($field:ident) => {
        column!(@ $field, None)
    };
    ($field:ident, $unit:literal) => {
        column!(@ $field, Some($unit))
    };
    (@ $field:ident, $unit:expr) => {
        Column {
            name: stringify!($field),
            unit: $unit,
            field: &At(|r| &r.$field, |r| &mut r.$field),
        }
    };
}

/// The fixed columns of `throws.csv`, in their order; one column per swept key follows
/// them. The one place that lists them: the CSV writer and reader and the Parquet
/// writer all go by it. A column's type is its field's (u64, u32, `String`, bool or f64,
/// or an `Option` of one: an empty cell). A new column is a [`ThrowRow`] field, a line
/// here and a row of docs/formats.md (its test compares names, types and units).
pub const COLUMNS: &[Column] = &[
    column!(throw),
    column!(seed),
    column!(sweep_point),
    column!(estimator),
    column!(caught),
    column!(miss_reason),
    column!(err_y_m, "m"),
    column!(err_z_m, "m"),
    column!(pass_y_m, "m"),
    column!(pass_z_m, "m"),
    column!(pred_y_m, "m"),
    column!(pred_z_m, "m"),
    column!(v0_true_m_s, "m/s"),
    column!(v0_measured_m_s, "m/s"),
    column!(frames_detected),
    column!(gripper_err_y_m, "m"),
    column!(gripper_err_z_m, "m"),
    column!(in_reach),
    column!(pass_meas_y_m, "m"),
    column!(pass_meas_z_m, "m"),
    column!(err_meas_y_m, "m"),
    column!(err_meas_z_m, "m"),
    column!(obs_err_y_m, "m"),
    column!(obs_err_z_m, "m"),
];

/// The names of [`COLUMNS`], in their order.
pub const CSV_COLUMNS: [&str; COLUMNS.len()] = column_names();

const fn column_names() -> [&'static str; COLUMNS.len()] {
    let mut names = [""; COLUMNS.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = COLUMNS[i].name;
        i += 1;
    }
    names
}

/// The value type of a fixed column (optional or not: [`Column::optional`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    /// A whole number, u64.
    U64,
    /// A whole number, u32.
    U32,
    /// Text (quoted in the CSV where it must be).
    Str,
    /// `true` or `false`.
    Bool,
    /// A float, in Rust's shortest round-trip form.
    F64,
}

impl ColumnKind {
    /// The name docs/formats.md gives the type.
    pub fn name(self) -> &'static str {
        match self {
            ColumnKind::U64 => "u64",
            ColumnKind::U32 => "u32",
            ColumnKind::Str => "str",
            ColumnKind::Bool => "bool",
            ColumnKind::F64 => "f64",
        }
    }
}

/// One cell's value, of its column's [`ColumnKind`], borrowed from its row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ColumnValue<'a> {
    /// Of [`ColumnKind::U64`].
    U64(u64),
    /// Of [`ColumnKind::U32`].
    U32(u32),
    /// Of [`ColumnKind::Str`].
    Str(&'a str),
    /// Of [`ColumnKind::Bool`].
    Bool(bool),
    /// Of [`ColumnKind::F64`].
    F64(f64),
}

/// One fixed column of throws.csv: its name, its unit and the [`ThrowRow`] field it holds.
#[derive(Clone, Copy)]
pub struct Column {
    /// The header's name.
    pub name: &'static str,
    /// The unit the name ends with (`m`: `_m`, `m/s`: `_m_s`), if it carries one.
    pub unit: Option<&'static str>,
    field: &'static dyn Field,
}

impl std::fmt::Debug for Column {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Column")
            .field("name", &self.name)
            .field("unit", &self.unit)
            .field("kind", &self.kind())
            .field("optional", &self.optional())
            .finish()
    }
}

impl Column {
    /// The value type.
    pub fn kind(&self) -> ColumnKind {
        self.field.kind()
    }

    /// Whether a cell may be empty (`None` in the row, null in Parquet).
    pub fn optional(&self) -> bool {
        self.field.optional()
    }

    /// The type as docs/formats.md writes it: `f64`, or `f64?` where optional.
    pub fn type_name(&self) -> String {
        let mark = if self.optional() { "?" } else { "" };
        format!("{}{mark}", self.kind().name())
    }

    /// The row's value in this column; `None` for an empty optional cell.
    pub fn value<'a>(&self, row: &'a ThrowRow) -> Option<ColumnValue<'a>> {
        self.field.value(row)
    }

    /// The row's CSV field in this column.
    fn csv(&self, row: &ThrowRow) -> String {
        self.field.csv(row)
    }

    /// Sets the row's field from its CSV text; the error names the column.
    fn read(&self, row: &mut ThrowRow, text: &str) -> Result<(), String> {
        self.field.read(row, text, self.name)
    }
}

/// A column's field of [`ThrowRow`], whatever its type.
trait Field {
    fn kind(&self) -> ColumnKind;
    fn optional(&self) -> bool;
    fn value<'a>(&self, row: &'a ThrowRow) -> Option<ColumnValue<'a>>;
    fn csv(&self, row: &ThrowRow) -> String;
    fn read(&self, row: &mut ThrowRow, text: &str, name: &str) -> Result<(), String>;
}

/// A field of [`ThrowRow`] of type `T`: how to reach it, to read and to write.
struct At<T>(fn(&ThrowRow) -> &T, fn(&mut ThrowRow) -> &mut T);

impl<T: Cell + 'static> Field for At<T> {
    fn kind(&self) -> ColumnKind {
        T::KIND
    }

    fn optional(&self) -> bool {
        T::OPTIONAL
    }

    fn value<'a>(&self, row: &'a ThrowRow) -> Option<ColumnValue<'a>> {
        (self.0)(row).value()
    }

    fn csv(&self, row: &ThrowRow) -> String {
        (self.0)(row).csv()
    }

    fn read(&self, row: &mut ThrowRow, text: &str, name: &str) -> Result<(), String> {
        *(self.1)(row) = T::parse(text, name)?;
        Ok(())
    }
}

/// A type a fixed column holds: its [`ColumnKind`], its CSV text and how that text is read.
trait Cell: Sized {
    const KIND: ColumnKind;
    /// Whether an empty cell is `None` (`Option<T>`).
    const OPTIONAL: bool = false;
    fn value(&self) -> Option<ColumnValue<'_>>;
    fn csv(&self) -> String;
    /// Reads a field; `name`, the column's, goes into the error.
    fn parse(text: &str, name: &str) -> Result<Self, String>;
}

impl Cell for u64 {
    const KIND: ColumnKind = ColumnKind::U64;

    fn value(&self) -> Option<ColumnValue<'_>> {
        Some(ColumnValue::U64(*self))
    }

    fn csv(&self) -> String {
        self.to_string()
    }

    fn parse(text: &str, name: &str) -> Result<u64, String> {
        text.parse()
            .map_err(|_| format!("{name}: `{text}` is not a whole number"))
    }
}

impl Cell for u32 {
    const KIND: ColumnKind = ColumnKind::U32;

    fn value(&self) -> Option<ColumnValue<'_>> {
        Some(ColumnValue::U32(*self))
    }

    fn csv(&self) -> String {
        self.to_string()
    }

    fn parse(text: &str, name: &str) -> Result<u32, String> {
        u32::try_from(u64::parse(text, name)?).map_err(|_| format!("{name}: too large"))
    }
}

impl Cell for String {
    const KIND: ColumnKind = ColumnKind::Str;

    fn value(&self) -> Option<ColumnValue<'_>> {
        Some(ColumnValue::Str(self))
    }

    fn csv(&self) -> String {
        quote(self)
    }

    fn parse(text: &str, _: &str) -> Result<String, String> {
        Ok(text.to_owned())
    }
}

impl Cell for bool {
    const KIND: ColumnKind = ColumnKind::Bool;

    fn value(&self) -> Option<ColumnValue<'_>> {
        Some(ColumnValue::Bool(*self))
    }

    fn csv(&self) -> String {
        self.to_string()
    }

    fn parse(text: &str, name: &str) -> Result<bool, String> {
        match text {
            "true" => Ok(true),
            "false" => Ok(false),
            other => Err(format!("{name}: `{other}` is not true or false")),
        }
    }
}

impl Cell for f64 {
    const KIND: ColumnKind = ColumnKind::F64;

    fn value(&self) -> Option<ColumnValue<'_>> {
        Some(ColumnValue::F64(*self))
    }

    /// Rust's shortest round-trip form.
    fn csv(&self) -> String {
        format!("{self}")
    }

    fn parse(text: &str, name: &str) -> Result<f64, String> {
        text.parse()
            .map_err(|_| format!("{name}: `{text}` is not a number"))
    }
}

/// An optional cell: empty for `None`.
impl<T: Cell> Cell for Option<T> {
    const KIND: ColumnKind = T::KIND;
    const OPTIONAL: bool = true;

    fn value(&self) -> Option<ColumnValue<'_>> {
        self.as_ref().and_then(T::value)
    }

    fn csv(&self) -> String {
        self.as_ref().map_or_else(String::new, T::csv)
    }

    fn parse(text: &str, name: &str) -> Result<Option<T>, String> {
        if text.is_empty() {
            Ok(None)
        } else {
            T::parse(text, name).map(Some)
        }
    }
}

/// One row of throws.csv: one throw × sweep point × estimator.
///
/// The engine owns `throw`, `seed`, `sweep_point` and `swept`: it overwrites whatever the
/// runner put there, so a runner may leave them at their defaults.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ThrowRow {
    /// Study-wide throw index.
    pub throw: u64,
    /// The throw's seed, [`crate::throw_seed`]`(study_seed, throw)`.
    pub seed: u64,
    /// Index of the sweep point.
    pub sweep_point: u32,
    /// Estimator name (`paper`, `lsq`, ...).
    pub estimator: String,
    /// Whether the gripper caught the object.
    pub caught: bool,
    /// Why not: `prediction_error`, `out_of_reach`, `not_detected`, `no_speed`, or a fault
    /// event's `frames_lost`, `late_barrier_edge`, `lighting_change`, `hidden_by_gripper`
    /// (the bench's
    /// `MissReason`; docs/formats.md).
    pub miss_reason: Option<String>,
    /// Predicted minus true passage position, horizontal (m).
    pub err_y_m: Option<f64>,
    /// Predicted minus true passage position, vertical (m).
    pub err_z_m: Option<f64>,
    /// True passage position, horizontal (m).
    pub pass_y_m: Option<f64>,
    /// True passage position, vertical (m).
    pub pass_z_m: Option<f64>,
    /// Predicted passage position, horizontal (m).
    pub pred_y_m: Option<f64>,
    /// Predicted passage position, vertical (m).
    pub pred_z_m: Option<f64>,
    /// True launch speed (m/s).
    pub v0_true_m_s: f64,
    /// Launch speed measured by the light barriers (m/s).
    pub v0_measured_m_s: Option<f64>,
    /// Frames in which the tracker found the object.
    pub frames_detected: u32,
    /// Gripper position minus the object at the passage, horizontal (m).
    pub gripper_err_y_m: Option<f64>,
    /// Gripper position minus the object at the passage, vertical (m).
    pub gripper_err_z_m: Option<f64>,
    /// Whether the true passage was within the gantry's reach.
    pub in_reach: bool,
    /// The passage as measured the paper's way (camera B triggers camera A, whose ray
    /// meets the gate plane), horizontal (m); empty without camera B.
    pub pass_meas_y_m: Option<f64>,
    /// The measured passage, vertical (m).
    pub pass_meas_z_m: Option<f64>,
    /// Predicted minus measured passage, horizontal (m): the error as the paper scored it.
    pub err_meas_y_m: Option<f64>,
    /// Predicted minus measured passage, vertical (m).
    pub err_meas_z_m: Option<f64>,
    /// The error as the scene's observer measured it (`[observer]`, Section V's second
    /// camera and hand-clicked points): the disc on the gantry minus the ball on the
    /// picture nearest the crossing, horizontal, m; empty without an observer.
    pub obs_err_y_m: Option<f64>,
    /// The same, vertical, m.
    pub obs_err_z_m: Option<f64>,
    /// The swept values of this sweep point, written as extra CSV columns.
    pub swept: Vec<(String, String)>,
}

/// The header line of throws.csv (with its `\n`).
pub fn csv_header(swept_keys: &[String]) -> String {
    let mut cols: Vec<String> = CSV_COLUMNS.iter().map(|s| (*s).to_owned()).collect();
    cols.extend(swept_keys.iter().map(|k| quote(k)));
    cols.join(",") + "\n"
}

/// Quotes a field when it holds a comma, a quote or a line break (RFC 4180).
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

impl ThrowRow {
    /// The row as one CSV line (with its `\n`); floats in Rust's shortest round-trip form.
    pub fn to_csv_line(&self) -> String {
        let mut f: Vec<String> = COLUMNS.iter().map(|c| c.csv(self)).collect();
        f.extend(self.swept.iter().map(|(_, v)| quote(v)));
        f.join(",") + "\n"
    }

    /// Parses one CSV line (without its line break) written by [`Self::to_csv_line`];
    /// `swept_keys` names the extra columns.
    pub fn from_csv_line(line: &str, swept_keys: &[String]) -> Result<ThrowRow, String> {
        let fields = split_csv(line)?;
        let want = COLUMNS.len() + swept_keys.len();
        if fields.len() != want {
            return Err(format!("{} fields, expected {want}", fields.len()));
        }
        let mut row = ThrowRow {
            swept: swept_keys
                .iter()
                .cloned()
                .zip(fields[COLUMNS.len()..].iter().cloned())
                .collect(),
            ..ThrowRow::default()
        };
        for (column, text) in COLUMNS.iter().zip(&fields) {
            column.read(&mut row, text)?;
        }
        Ok(row)
    }
}

/// Splits one CSV line into fields, undoing RFC 4180 quoting.
pub(crate) fn split_csv(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut in_quotes = false;
    while let Some(c) = chars.next() {
        if in_quotes {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    in_quotes = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == '"' && cur.is_empty() {
            in_quotes = true;
        } else if c == ',' {
            fields.push(std::mem::take(&mut cur));
        } else {
            cur.push(c);
        }
    }
    if in_quotes {
        return Err("unterminated quoted field".to_owned());
    }
    fields.push(cur);
    Ok(fields)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_unit_is_the_end_of_its_column_name() {
        for c in COLUMNS {
            match c.unit {
                Some(unit) => {
                    let suffix = format!("_{}", unit.replace('/', "_"));
                    assert!(c.name.ends_with(&suffix), "{} in {unit}", c.name);
                }
                None => assert!(
                    !c.name.ends_with("_m") && !c.name.ends_with("_s"),
                    "{}",
                    c.name
                ),
            }
        }
    }

    #[test]
    fn a_bad_field_is_named_in_the_error() {
        let line = |at: usize, text: &str| {
            let mut f: Vec<String> = ThrowRow::default()
                .to_csv_line()
                .trim_end()
                .split(',')
                .map(str::to_owned)
                .collect();
            f[at] = text.to_owned();
            ThrowRow::from_csv_line(&f.join(","), &[]).unwrap_err()
        };
        assert_eq!(line(0, "-1"), "throw: `-1` is not a whole number");
        assert_eq!(line(2, "4294967296"), "sweep_point: too large");
        assert_eq!(line(4, "yes"), "caught: `yes` is not true or false");
        assert_eq!(line(12, ""), "v0_true_m_s: `` is not a number");
        assert_eq!(line(13, "x"), "v0_measured_m_s: `x` is not a number");
        assert_eq!(
            ThrowRow::from_csv_line("1,2", &[]).unwrap_err(),
            format!("2 fields, expected {}", COLUMNS.len())
        );
    }

    #[test]
    fn csv_round_trip_keeps_every_field() {
        let row = ThrowRow {
            throw: 7,
            seed: u64::MAX,
            sweep_point: 3,
            estimator: "paper".into(),
            caught: false,
            miss_reason: Some("prediction_error".into()),
            err_y_m: Some(0.1 + 0.2),
            err_z_m: Some(-1e-17),
            pass_y_m: None,
            pass_z_m: Some(1.5),
            pred_y_m: None,
            pred_z_m: None,
            v0_true_m_s: 4.0,
            v0_measured_m_s: Some(3.999_999_1),
            frames_detected: 12,
            gripper_err_y_m: None,
            gripper_err_z_m: Some(0.002),
            in_reach: true,
            pass_meas_y_m: Some(-0.125),
            pass_meas_z_m: None,
            err_meas_y_m: Some(1e-300),
            err_meas_z_m: Some(-0.0179),
            obs_err_y_m: Some(0.0042),
            obs_err_z_m: None,
            swept: vec![("a.b".into(), "\"x,y\"".into()), ("c".into(), "0.5".into())],
        };
        let keys = vec!["a.b".to_owned(), "c".to_owned()];
        let line = row.to_csv_line();
        assert!(line.ends_with('\n'));
        let back = ThrowRow::from_csv_line(line.trim_end_matches('\n'), &keys).unwrap();
        assert_eq!(back, row);
    }
}
