//! Sweeps (`--sweep k=v1,v2,...` or `--sweep k=a:b:step`), their cartesian product, and
//! shards (`--shard K/N`).

use serde::{Deserialize, Serialize};

use crate::StudyError;

/// Relative slack with which a range's end is still included (`0:0.3:0.1` ends at 0.3
/// although 3 × 0.1 > 0.3 in binary floating point).
pub const RANGE_END_REL_TOL: f64 = 1e-9;

/// The most values one `a:b:step` range may produce (a typo guard: `0:1:1e-9`).
pub const MAX_RANGE_VALUES: usize = 100_000;

/// One swept parameter: a dotted scene path and the TOML literals it takes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Sweep {
    /// Dotted path into the scene, e.g. `camera_a.fps`.
    pub key: String,
    /// The values, each as TOML literal text (`87`, `0.5`, `"b"`, `true`).
    pub values: Vec<String>,
}

/// One point of the cartesian product of the sweeps.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// Position in the product (0-based; the last sweep varies fastest).
    pub index: u32,
    /// `(key, TOML literal)` for each sweep, in the order the sweeps were given.
    pub overrides: Vec<(String, String)>,
}

/// Parses the text of one `--sweep` flag (without `--sweep`).
///
/// `k=v1,v2,...` takes the values as written (trimmed). `k=a:b:step` takes
/// `a, a+step, ...` up to and including `b` (within [`RANGE_END_REL_TOL`] relative); the
/// values are rounded to the most decimals written in `a`, `b` or `step`, so `0:0.3:0.1`
/// gives `0.0, 0.1, 0.2, 0.3`, and are integers when all three are.
pub fn parse_sweep(flag: &str) -> Result<Sweep, StudyError> {
    let bad = |message: &str| StudyError::BadSweep {
        flag: flag.to_owned(),
        message: message.to_owned(),
    };
    let (key, rhs) = flag
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=v1,v2,... or KEY=start:end:step"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(bad("the key is empty"));
    }
    if !key
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        || key.starts_with('.')
        || key.ends_with('.')
        || key.contains("..")
    {
        return Err(bad(
            "the key must be a dotted path of letters, digits, '_' and '-'",
        ));
    }
    let rhs = rhs.trim();
    let values = if rhs.contains(':') && !rhs.contains(',') && !rhs.starts_with('"') {
        parse_range(rhs).map_err(|m| bad(&m))?
    } else {
        let values: Vec<String> = rhs.split(',').map(|v| v.trim().to_owned()).collect();
        if values.iter().any(String::is_empty) {
            return Err(bad("a value is empty"));
        }
        values
    };
    Ok(Sweep {
        key: key.to_owned(),
        values,
    })
}

fn decimals(text: &str) -> Option<usize> {
    if text.contains(['e', 'E']) {
        return None;
    }
    Some(text.split_once('.').map_or(0, |(_, frac)| frac.len()))
}

fn parse_range(rhs: &str) -> Result<Vec<String>, String> {
    let parts: Vec<&str> = rhs.split(':').map(str::trim).collect();
    let [a, b, step] = parts[..] else {
        return Err("a range is start:end:step (three numbers)".to_owned());
    };
    let num = |s: &str, what: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{what} `{s}` is not a finite number"))
    };
    let (av, bv, sv) = (num(a, "start")?, num(b, "end")?, num(step, "step")?);
    if sv == 0.0 {
        return Err("the step is zero".to_owned());
    }
    if (bv - av) * sv < 0.0 {
        return Err("the step goes away from the end".to_owned());
    }
    let integers = [a, b, step].iter().all(|s| s.parse::<i64>().is_ok());
    let places = [a, b, step]
        .iter()
        .map(|s| decimals(s))
        .try_fold(0usize, |m, d| d.map(|d| m.max(d)));
    let slack = RANGE_END_REL_TOL * bv.abs().max(sv.abs());
    let mut values = Vec::new();
    for j in 0.. {
        let v = av + f64::from(j) * sv;
        let past = if sv > 0.0 {
            v > bv + slack
        } else {
            v < bv - slack
        };
        if past {
            break;
        }
        if values.len() >= MAX_RANGE_VALUES {
            return Err(format!("the range has more than {MAX_RANGE_VALUES} values"));
        }
        values.push(if integers {
            format!("{}", v.round() as i64)
        } else {
            let v = match places {
                Some(p) if p <= 15 => {
                    let scale = 10f64.powi(p as i32);
                    (v * scale).round() / scale
                }
                _ => v,
            };
            float_literal(v)
        });
    }
    Ok(values)
}

/// A float as a TOML float literal (always with a `.` or an exponent, so that TOML does
/// not read it as an integer).
fn float_literal(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v }; // no "-0"
    let s = format!("{v}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// The cartesian product of the sweeps, first sweep outermost (slowest), last fastest.
/// No sweeps give one point with no overrides.
pub fn sweep_points(sweeps: &[Sweep]) -> Result<Vec<SweepPoint>, StudyError> {
    for (i, s) in sweeps.iter().enumerate() {
        if sweeps[..i].iter().any(|t| t.key == s.key) {
            return Err(StudyError::BadSweep {
                flag: s.key.clone(),
                message: "this key is swept twice".to_owned(),
            });
        }
        if s.values.is_empty() {
            return Err(StudyError::BadSweep {
                flag: s.key.clone(),
                message: "no values".to_owned(),
            });
        }
    }
    let total = sweeps
        .iter()
        .try_fold(1u64, |n, s| n.checked_mul(s.values.len() as u64))
        .filter(|&n| n <= u64::from(u32::MAX))
        .ok_or_else(|| StudyError::BadSweep {
            flag: sweeps
                .iter()
                .map(|s| s.key.as_str())
                .collect::<Vec<_>>()
                .join(" × "),
            message: "the product of the sweeps has too many points".to_owned(),
        })?;
    let mut points = Vec::new();
    for index in 0..total {
        let mut rest = index;
        let mut overrides = vec![(String::new(), String::new()); sweeps.len()];
        for (slot, s) in overrides.iter_mut().zip(sweeps).rev() {
            let n = s.values.len() as u64;
            let v = &s.values[(rest % n) as usize];
            rest /= n;
            *slot = (s.key.clone(), v.clone());
        }
        points.push(SweepPoint {
            index: index as u32,
            overrides,
        });
    }
    Ok(points)
}

/// One process's share of a study: the throws `i` with `i % count == index`.
///
/// Round-robin (rather than contiguous blocks) keeps the shards equally long and equally
/// representative when a study is cut short.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 0-based.
    pub index: u64,
    /// N, at least 1.
    pub count: u64,
}

impl Shard {
    /// The whole study (shard 0/1).
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` (0 ≤ K < N).
    pub fn parse(flag: &str) -> Result<Shard, StudyError> {
        let bad = |message: &str| StudyError::BadShard {
            flag: flag.to_owned(),
            message: message.to_owned(),
        };
        let (k, n) = flag.split_once('/').ok_or_else(|| bad("expected K/N"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k >= n {
            return Err(bad("K must be below N (shards are numbered from 0)"));
        }
        Ok(Shard { index: k, count: n })
    }

    /// How many of `throws` throws fall to this shard.
    pub fn len(&self, throws: u64) -> u64 {
        if throws > self.index {
            (throws - self.index).div_ceil(self.count)
        } else {
            0
        }
    }

    /// Whether this shard gets no throws of a study of `throws` throws.
    pub fn is_empty(&self, throws: u64) -> bool {
        self.len(throws) == 0
    }

    /// The study-wide index of this shard's `j`-th throw.
    pub fn throw_index(&self, j: u64) -> u64 {
        self.index + j * self.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_lengths_add_up() {
        for throws in 0..20 {
            let total: u64 = (0..4)
                .map(|k| Shard { index: k, count: 4 }.len(throws))
                .sum();
            assert_eq!(total, throws);
        }
    }
}
