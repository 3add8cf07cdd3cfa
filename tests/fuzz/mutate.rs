//! The mutator shared by the fuzz suites (tests/fuzz_inputs.rs and the study crate's
//! tests/fuzz_csv.rs): deterministic mutations of a real input (ChaCha8, so a failure
//! replays from its seed), the committed corpus, tallies and the panic guard.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Generated cases per target (the corpus comes on top): `default`, or `FUZZ_CASES`
/// for a longer local run.
pub fn cases(default: usize) -> usize {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Values that break naive code: signs, zeros, extremes, non-numbers, wrong types.
pub const NASTY: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1e9",
    "-1e9",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "4294967296",
    "-4294967297",
    "18446744073709551616",
    "0.5",
    "2",
    "\"x\"",
    "\"\"",
    "true",
    "[]",
    "[1.0, 2.0]",
    "[1e9, -1e9, 0.0]",
    "{}",
    "{ a = 1 }",
    "1979-05-27",
];

/// Bytes that break naive text handling: invalid UTF-8, NUL, quotes, brackets.
pub const NASTY_BYTES: &[&[u8]] = &[
    b"\xff",
    b"\xc3",
    b"\xe2\x82",
    b"\x00",
    b"\"",
    b"'''",
    b"[",
    b"]",
    b"=",
    b"\n",
    b"\r\n",
    b"#",
    b"\\",
    "é".as_bytes(),
    b"[[x]]\n",
];

pub fn pick<'a, T>(rng: &mut ChaCha8Rng, items: &'a [T]) -> &'a T {
    &items[rng.random_range(0..items.len())]
}

/// A number near `v`: scaled, negated, nudged to a limit.
pub fn scaled(rng: &mut ChaCha8Rng, v: f64) -> String {
    let f = *pick(rng, &[-1.0, 0.0, 1e-3, 0.1, 0.5, 1.5, 2.0, 10.0, 1e3, 1e6]);
    let x = v * f;
    if x.is_finite() && x == x.trunc() && x.abs() < 1e15 {
        format!("{x:.1}")
    } else {
        format!("{x:e}")
    }
}

/// One mutation of a text file: a value replaced, a line dropped, duplicated or
/// swapped, a key misspelt, bytes inserted, deleted or flipped, or the file cut short.
pub fn mutate(rng: &mut ChaCha8Rng, text: &str) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    let value_lines: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let l = lines[i].trim_start();
            !l.starts_with('#') && !l.starts_with('[') && l.contains('=')
        })
        .collect();
    let mut out: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
    let kind = rng.random_range(0..10u32);
    if kind < 4 && !value_lines.is_empty() {
        // A value: replaced by a nasty one, or scaled.
        let i = *pick(rng, &value_lines);
        let (key, rest) = out[i].split_once('=').unwrap();
        let old = rest.split('#').next().unwrap_or("").trim();
        let new = match old.parse::<f64>() {
            Ok(v) if rng.random_bool(0.5) => scaled(rng, v),
            _ => (*pick(rng, NASTY)).to_owned(),
        };
        out[i] = format!("{key}= {new}");
    } else if kind == 4 && !out.is_empty() {
        let i = rng.random_range(0..out.len());
        out.remove(i);
    } else if kind == 5 && !out.is_empty() {
        let i = rng.random_range(0..out.len());
        let l = out[i].clone();
        out.insert(i, l);
    } else if kind == 6 && out.len() > 1 {
        let i = rng.random_range(0..out.len());
        let j = rng.random_range(0..out.len());
        out.swap(i, j);
    } else if kind == 7 && !value_lines.is_empty() {
        // A key misspelt: one character dropped.
        let i = *pick(rng, &value_lines);
        let l = out[i].clone();
        let cut = rng.random_range(0..l.find('=').unwrap().max(1));
        out[i] = l
            .chars()
            .enumerate()
            .filter(|(k, _)| *k != cut)
            .map(|(_, c)| c)
            .collect();
    } else {
        let mut bytes = (out.join("\n") + "\n").into_bytes();
        let at = rng.random_range(0..=bytes.len());
        match kind {
            8 => {
                let ins = *pick(rng, NASTY_BYTES);
                bytes.splice(at..at, ins.iter().copied());
            }
            _ => {
                if rng.random_bool(0.5) {
                    bytes.truncate(at);
                } else if at < bytes.len() {
                    bytes[at] ^= 1 << rng.random_range(0..8u32);
                }
            }
        }
        return bytes;
    }
    (out.join("\n") + "\n").into_bytes()
}

/// A number's span in a line: where a TOML integer or float (or `inf`, `nan`) starts and
/// ends, and whether it is an integer.
fn numbers_in(value: &str) -> Vec<(usize, usize, bool)> {
    let b = value.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || (matches!(b[i], b'-' | b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        // Inside a word (a key of an inline table, `x_px`) a digit is no number.
        let in_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if !starts || in_word {
            i += 1;
            continue;
        }
        let start = i;
        i += 1;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'_')) {
            i += 1;
        }
        if i < b.len() && matches!(b[i], b'-' | b'+') && matches!(b[i - 1], b'e' | b'E') {
            i += 1;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
        let token = &value[start..i];
        let integer = !token.contains(['.', 'e', 'E']);
        out.push((start, i, integer));
    }
    out
}

/// A value at or around a bound of `v`: zero and its sign, the smallest and largest
/// magnitudes, the non-numbers TOML allows, `v` negated, nudged by one part in 10^9 or
/// one unit, and scaled by powers of 10. Integers stay integers (a count, a pixel).
pub fn near_bound(rng: &mut ChaCha8Rng, v: f64, integer: bool) -> String {
    if integer {
        let i = v as i64;
        let candidates = [
            0,
            1,
            -1,
            i - 1,
            i + 1,
            -i,
            2 * i,
            i / 2,
            i.saturating_mul(1000),
            i64::from(u32::MAX),
            i64::from(u32::MAX) + 1,
        ];
        return pick(rng, &candidates).to_string();
    }
    let fixed = [
        "0.0", "-0.0", "1e-300", "-1e-300", "5e-324", "1e300", "-1e300", "nan", "inf", "-inf",
    ];
    let factors = [
        -1.0,
        1.0 + 1e-9,
        1.0 - 1e-9,
        2.0,
        0.5,
        10.0,
        0.1,
        1e3,
        1e-3,
        1e6,
        1e-6,
    ];
    match rng.random_range(0..3u32) {
        0 => (*pick(rng, &fixed)).to_owned(),
        1 => float_text(v * pick(rng, &factors)),
        _ => float_text(v + pick(rng, &[1.0, -1.0, 1e-3, -1e-3])),
    }
}

/// `x` as a TOML float that reads back as the very `x`.
fn float_text(x: f64) -> String {
    if x.is_nan() {
        "nan".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else {
        format!("{x:e}")
    }
}

/// One number of a scene's text replaced by a value at or around its bound
/// ([`near_bound`]), in a table whose name starts with one of `sections` (`cameras.a`
/// reaches `[cameras.a.sensor]`; the scene's top level is `""`): the numbers inside arrays
/// and inline tables too. Returns the text and the dotted key of the line changed (its
/// table and key), or none when those tables hold no number.
pub fn mutate_number(
    rng: &mut ChaCha8Rng,
    text: &str,
    sections: &[&str],
) -> Option<(Vec<u8>, String)> {
    let mut table = String::new();
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = line.split('#').next().unwrap_or("");
        let t = code.trim();
        if let Some(name) = t.strip_prefix('[') {
            table = name.trim_end_matches(']').trim().to_owned();
            continue;
        }
        let Some((key, value)) = code.split_once('=') else {
            continue;
        };
        let in_sections = sections
            .iter()
            .any(|s| table == *s || table.starts_with(&format!("{s}.")));
        if !in_sections {
            continue;
        }
        let at = key.len() + 1;
        for (a, b, integer) in numbers_in(value) {
            let dotted = if table.is_empty() {
                key.trim().to_owned()
            } else {
                format!("{table}.{}", key.trim())
            };
            found.push((i, at + a, at + b, integer, dotted));
        }
    }
    if found.is_empty() {
        return None;
    }
    let (i, a, b, integer, dotted) = pick(rng, &found).clone();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let old: f64 = lines[i][a..b].replace('_', "").parse().unwrap_or(1.0);
    let new = near_bound(rng, old, integer);
    lines[i].replace_range(a..b, &new);
    Some(((lines.join("\n") + "\n").into_bytes(), dotted))
}

/// Tallies of one target.
#[derive(Debug, Default)]
pub struct Tally {
    pub cases: usize,
    pub rejected: usize,
    pub accepted: usize,
}

impl Tally {
    pub fn print(&self, target: &str) {
        eprintln!(
            "fuzz {target}: {} cases, {} rejected, {} accepted, 0 panics",
            self.cases, self.rejected, self.accepted
        );
    }
}

/// tests/fuzz-corpus of the repository.
pub fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|p| p.join("tests/fuzz-corpus").is_dir())
        .map_or_else(
            || PathBuf::from("tests/fuzz-corpus"),
            |p| p.join("tests/fuzz-corpus"),
        )
}

/// The committed inputs of one target (sorted by name).
pub fn corpus(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = corpus_dir().join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.sort();
    files
        .into_iter()
        .filter(|p| p.is_file())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect()
}

/// Runs `f`, turning a panic into an error that shows the input.
pub fn guarded<T>(what: &str, input: &[u8], f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|_| {
        format!(
            "{what} panicked on input:\n{}",
            String::from_utf8_lossy(input)
        )
    })
}

/// Runs `f`, turning a panic into a test failure that shows the input.
pub fn no_panic<T>(what: &str, input: &[u8], f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| {
        panic!(
            "{what} panicked on input:\n{}",
            String::from_utf8_lossy(input)
        )
    })
}

impl Tally {
    /// Counts one case.
    pub fn add(&mut self, accepted: bool) {
        self.cases += 1;
        if accepted {
            self.accepted += 1;
        } else {
            self.rejected += 1;
        }
    }
}
