//! One row of `throws.csv`, and its CSV text.

use serde::{Deserialize, Serialize};

/// The fixed columns of `throws.csv`; one column per swept key follows them.
pub const CSV_COLUMNS: [&str; 22] = [
    "throw",
    "seed",
    "sweep_point",
    "estimator",
    "caught",
    "miss_reason",
    "err_y_m",
    "err_z_m",
    "pass_y_m",
    "pass_z_m",
    "pred_y_m",
    "pred_z_m",
    "v0_true_m_s",
    "v0_measured_m_s",
    "frames_detected",
    "gripper_err_y_m",
    "gripper_err_z_m",
    "in_reach",
    "pass_meas_y_m",
    "pass_meas_z_m",
    "err_meas_y_m",
    "err_meas_z_m",
];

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
    /// Why not: `prediction_error`, `out_of_reach`, `not_detected`, `no_speed`.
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

fn opt_f(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x}"))
}

impl ThrowRow {
    /// The row as one CSV line (with its `\n`); floats in Rust's shortest round-trip form.
    pub fn to_csv_line(&self) -> String {
        let mut f: Vec<String> = vec![
            self.throw.to_string(),
            self.seed.to_string(),
            self.sweep_point.to_string(),
            quote(&self.estimator),
            self.caught.to_string(),
            self.miss_reason.as_deref().map_or_else(String::new, quote),
            opt_f(self.err_y_m),
            opt_f(self.err_z_m),
            opt_f(self.pass_y_m),
            opt_f(self.pass_z_m),
            opt_f(self.pred_y_m),
            opt_f(self.pred_z_m),
            format!("{}", self.v0_true_m_s),
            opt_f(self.v0_measured_m_s),
            self.frames_detected.to_string(),
            opt_f(self.gripper_err_y_m),
            opt_f(self.gripper_err_z_m),
            self.in_reach.to_string(),
            opt_f(self.pass_meas_y_m),
            opt_f(self.pass_meas_z_m),
            opt_f(self.err_meas_y_m),
            opt_f(self.err_meas_z_m),
        ];
        f.extend(self.swept.iter().map(|(_, v)| quote(v)));
        f.join(",") + "\n"
    }

    /// Parses one CSV line (without its line break) written by [`Self::to_csv_line`];
    /// `swept_keys` names the extra columns.
    pub fn from_csv_line(line: &str, swept_keys: &[String]) -> Result<ThrowRow, String> {
        let fields = split_csv(line)?;
        let want = CSV_COLUMNS.len() + swept_keys.len();
        if fields.len() != want {
            return Err(format!("{} fields, expected {want}", fields.len()));
        }
        let col = |i: usize| CSV_COLUMNS[i];
        let int = |i: usize| -> Result<u64, String> {
            fields[i]
                .parse()
                .map_err(|_| format!("{}: `{}` is not a whole number", col(i), fields[i]))
        };
        let float = |i: usize| -> Result<f64, String> {
            fields[i]
                .parse()
                .map_err(|_| format!("{}: `{}` is not a number", col(i), fields[i]))
        };
        let opt = |i: usize| -> Result<Option<f64>, String> {
            if fields[i].is_empty() {
                Ok(None)
            } else {
                float(i).map(Some)
            }
        };
        let boolean = |i: usize| -> Result<bool, String> {
            match fields[i].as_str() {
                "true" => Ok(true),
                "false" => Ok(false),
                other => Err(format!("{}: `{other}` is not true or false", col(i))),
            }
        };
        let small = |i: usize| -> Result<u32, String> {
            u32::try_from(int(i)?).map_err(|_| format!("{}: too large", col(i)))
        };
        Ok(ThrowRow {
            throw: int(0)?,
            seed: int(1)?,
            sweep_point: small(2)?,
            estimator: fields[3].clone(),
            caught: boolean(4)?,
            miss_reason: (!fields[5].is_empty()).then(|| fields[5].clone()),
            err_y_m: opt(6)?,
            err_z_m: opt(7)?,
            pass_y_m: opt(8)?,
            pass_z_m: opt(9)?,
            pred_y_m: opt(10)?,
            pred_z_m: opt(11)?,
            v0_true_m_s: float(12)?,
            v0_measured_m_s: opt(13)?,
            frames_detected: small(14)?,
            gripper_err_y_m: opt(15)?,
            gripper_err_z_m: opt(16)?,
            in_reach: boolean(17)?,
            pass_meas_y_m: opt(18)?,
            pass_meas_z_m: opt(19)?,
            err_meas_y_m: opt(20)?,
            err_meas_z_m: opt(21)?,
            swept: swept_keys
                .iter()
                .cloned()
                .zip(fields[CSV_COLUMNS.len()..].iter().cloned())
                .collect(),
        })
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
            swept: vec![("a.b".into(), "\"x,y\"".into()), ("c".into(), "0.5".into())],
        };
        let keys = vec!["a.b".to_owned(), "c".to_owned()];
        let line = row.to_csv_line();
        assert!(line.ends_with('\n'));
        let back = ThrowRow::from_csv_line(line.trim_end_matches('\n'), &keys).unwrap();
        assert_eq!(back, row);
    }
}
