//! `study --require`: conditions on a study's summary that a CI job gates on, such as
//! `catch_rate>=0.90` or `ekf:over_20mm<=0.02`.
//!
//! Each condition is judged on the end of the rate's 95 % Wilson interval that makes it
//! hardest to pass: a lower limit (`>=`, `>`) on the interval's lower bound, an upper
//! limit (`<=`, `<`) on its upper bound. A study of few throws therefore cannot pass a
//! tight condition by luck: 28 of 30 caught (93 %) does not pass `catch_rate>=0.9`, since
//! its lower bound is 78.7 %.

use std::fmt;

use crate::stats::{GroupSummary, Rate};

/// A rate of [`GroupSummary`] that a condition may name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// `catch_rate`: caught over all throws.
    CatchRate,
    /// `catch_rate_in_reach`: caught over the throws whose passage was in reach.
    CatchRateInReach,
    /// `within_y`: |err_y| ≤ 12.5 mm.
    WithinY,
    /// `within_z`: |err_z| ≤ 12.5 mm.
    WithinZ,
    /// `within_both`: both within 12.5 mm.
    WithinBoth,
    /// `over_20mm`: either error over 20 mm.
    Over20mm,
}

impl Metric {
    /// Every metric with its name in a condition.
    pub const ALL: [(Metric, &'static str); 6] = [
        (Metric::CatchRate, "catch_rate"),
        (Metric::CatchRateInReach, "catch_rate_in_reach"),
        (Metric::WithinY, "within_y"),
        (Metric::WithinZ, "within_z"),
        (Metric::WithinBoth, "within_both"),
        (Metric::Over20mm, "over_20mm"),
    ];

    /// The metric's name in a condition.
    pub fn name(self) -> &'static str {
        Metric::ALL
            .iter()
            .find(|(m, _)| *m == self)
            .map_or("?", |(_, n)| n)
    }

    /// The group's rate of this metric; `None` for the in-reach catch rate of a group
    /// without a throw in reach.
    pub fn rate(self, g: &GroupSummary) -> Option<Rate> {
        Some(match self {
            Metric::CatchRate => Rate {
                count: g.caught,
                rate: g.catch_rate,
                ci95: g.catch_rate_ci95,
            },
            Metric::CatchRateInReach => g.catch_rate_in_reach.clone()?,
            Metric::WithinY => g.within_12_5mm_y_rate.clone(),
            Metric::WithinZ => g.within_12_5mm_z_rate.clone(),
            Metric::WithinBoth => g.within_12_5mm_both_rate.clone(),
            Metric::Over20mm => g.over_20mm_rate.clone(),
        })
    }
}

/// The comparison of a condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Comparison {
    /// `>=`
    AtLeast,
    /// `>`
    Above,
    /// `<=`
    AtMost,
    /// `<`
    Below,
}

impl Comparison {
    /// The operators, longest first (so `>=` is not read as `>`).
    const OPERATORS: [(&'static str, Comparison); 4] = [
        (">=", Comparison::AtLeast),
        ("<=", Comparison::AtMost),
        (">", Comparison::Above),
        ("<", Comparison::Below),
    ];

    fn symbol(self) -> &'static str {
        Comparison::OPERATORS
            .iter()
            .find(|(_, c)| *c == self)
            .map_or("?", |(s, _)| s)
    }

    /// Whether the condition is a lower limit (judged on the lower Wilson bound).
    pub fn is_lower_limit(self) -> bool {
        matches!(self, Comparison::AtLeast | Comparison::Above)
    }

    fn holds(self, value: f64, threshold: f64) -> bool {
        match self {
            Comparison::AtLeast => value >= threshold,
            Comparison::Above => value > threshold,
            Comparison::AtMost => value <= threshold,
            Comparison::Below => value < threshold,
        }
    }
}

/// One `--require` condition: `[ESTIMATOR:]METRIC OP THRESHOLD`, the threshold a rate in
/// [0, 1] or a percentage (`90%`).
#[derive(Clone, Debug, PartialEq)]
pub struct Requirement {
    /// Only this estimator's groups; `None`: every estimator's.
    pub estimator: Option<String>,
    /// The rate compared.
    pub metric: Metric,
    /// How it is compared.
    pub comparison: Comparison,
    /// The threshold, a rate in [0, 1].
    pub threshold: f64,
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(e) = &self.estimator {
            write!(f, "{e}:")?;
        }
        write!(
            f,
            "{}{}{}",
            self.metric.name(),
            self.comparison.symbol(),
            self.threshold
        )
    }
}

impl Requirement {
    /// Parses a condition; the error says what is wrong with it.
    pub fn parse(text: &str) -> Result<Requirement, String> {
        let t = text.trim();
        let Some((at, op, comparison)) = Comparison::OPERATORS
            .iter()
            .filter_map(|(op, c)| t.find(op).map(|i| (i, *op, *c)))
            .min_by_key(|(i, op, _)| (*i, std::cmp::Reverse(op.len())))
        else {
            return Err(format!(
                "`{text}`: no comparison (expected METRIC>=X or METRIC<=X, e.g. catch_rate>=0.9)"
            ));
        };
        let (lhs, rhs) = (t[..at].trim(), t[at + op.len()..].trim());
        let (estimator, name) = match lhs.split_once(':') {
            Some((e, m)) => (Some(e.trim()), m.trim()),
            None => (None, lhs),
        };
        if estimator.is_some_and(str::is_empty) {
            return Err(format!("`{text}`: empty estimator name before `:`"));
        }
        let metric = Metric::ALL
            .iter()
            .find(|(_, n)| *n == name)
            .map(|(m, _)| *m)
            .ok_or_else(|| {
                let known: Vec<&str> = Metric::ALL.iter().map(|(_, n)| *n).collect();
                format!(
                    "`{text}`: unknown metric `{name}` (known: {})",
                    known.join(", ")
                )
            })?;
        let (number, scale) = match rhs.strip_suffix('%') {
            Some(n) => (n.trim(), 0.01),
            None => (rhs, 1.0),
        };
        let threshold = number
            .parse::<f64>()
            .ok()
            .map(|v| v * scale)
            .filter(|v| (0.0..=1.0).contains(v))
            .ok_or_else(|| {
                format!("`{text}`: threshold `{rhs}` is not a rate in [0, 1] (or 0% to 100%)")
            })?;
        Ok(Requirement {
            estimator: estimator.map(str::to_owned),
            metric,
            comparison,
            threshold,
        })
    }

    /// Whether the condition applies to groups of estimator `e`.
    pub fn applies_to(&self, e: &str) -> bool {
        self.estimator.as_deref().is_none_or(|x| x == e)
    }
}

/// The verdict of one condition on one group (sweep point × estimator).
#[derive(Clone, Debug, PartialEq)]
pub struct Judgement {
    /// The condition.
    pub requirement: Requirement,
    /// The group's sweep point.
    pub sweep_point: u32,
    /// The group's estimator.
    pub estimator: String,
    /// The group's rate (`None`: undefined, which fails).
    pub rate: Option<Rate>,
    /// Its throws.
    pub throws: u64,
    /// The Wilson bound judged (lower for a lower limit, upper for an upper one).
    pub bound: Option<f64>,
    /// Whether the condition holds.
    pub passed: bool,
}

impl fmt::Display for Judgement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = if self.requirement.comparison.is_lower_limit() {
            "lower"
        } else {
            "upper"
        };
        write!(
            f,
            "{} {}, {} (sweep point {}): ",
            if self.passed { "passed" } else { "FAILED" },
            self.requirement,
            self.estimator,
            self.sweep_point
        )?;
        match (&self.rate, self.bound) {
            (Some(r), Some(b)) => write!(
                f,
                "95 % Wilson {side} bound {:.4} (rate {:.4}, {} of {} throws)",
                b, r.rate, r.count, self.throws
            ),
            _ => write!(f, "the rate is undefined (no throw in reach)"),
        }
    }
}

/// Judges every condition on every group it applies to, conditions in the order given,
/// groups in the summary's order. A condition that applies to no group fails (one
/// judgement without a rate).
pub fn judge(requirements: &[Requirement], groups: &[GroupSummary]) -> Vec<Judgement> {
    let mut out = Vec::new();
    for req in requirements {
        let before = out.len();
        for g in groups.iter().filter(|g| req.applies_to(&g.estimator)) {
            let rate = req.metric.rate(g);
            let bound = rate.as_ref().map(|r| {
                if req.comparison.is_lower_limit() {
                    r.ci95[0]
                } else {
                    r.ci95[1]
                }
            });
            out.push(Judgement {
                requirement: req.clone(),
                sweep_point: g.sweep_point,
                estimator: g.estimator.clone(),
                rate,
                throws: g.throws,
                bound,
                passed: bound.is_some_and(|b| req.comparison.holds(b, req.threshold)),
            });
        }
        if out.len() == before {
            out.push(Judgement {
                requirement: req.clone(),
                sweep_point: 0,
                estimator: req.estimator.clone().unwrap_or_default(),
                rate: None,
                throws: 0,
                bound: None,
                passed: false,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conditions_parse_with_estimator_operator_and_percent() {
        let r = Requirement::parse("ekf:catch_rate>=0.9").unwrap();
        assert_eq!(r.estimator.as_deref(), Some("ekf"));
        assert_eq!(r.metric, Metric::CatchRate);
        assert_eq!(r.comparison, Comparison::AtLeast);
        assert_eq!(r.threshold, 0.9);
        let r = Requirement::parse(" over_20mm <= 2% ").unwrap();
        assert_eq!(r.estimator, None);
        assert_eq!(r.comparison, Comparison::AtMost);
        assert!((r.threshold - 0.02).abs() < 1e-15);
        assert_eq!(
            Requirement::parse("within_both>0.5").unwrap().comparison,
            Comparison::Above
        );
        assert_eq!(
            Requirement::parse("within_y<0.5").unwrap().comparison,
            Comparison::Below
        );
        assert_eq!(
            Requirement::parse("lsq:within_both>=0.9")
                .unwrap()
                .to_string(),
            "lsq:within_both>=0.9"
        );
    }

    #[test]
    fn bad_conditions_say_what_is_wrong() {
        for (text, says) in [
            ("catch_rate=0.9", "no comparison"),
            ("catchrate>=0.9", "unknown metric `catchrate`"),
            ("catch_rate>=1.5", "not a rate"),
            ("catch_rate>=ninety", "not a rate"),
            ("catch_rate>=-0.1", "not a rate"),
            (":catch_rate>=0.9", "empty estimator"),
        ] {
            let e = Requirement::parse(text).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
    }

    /// 28 of 30 caught: the 95 % Wilson interval is [0.7868, 0.9816] by hand
    /// (centre (p + z²/2n)/(1 + z²/n) = 0.8842, half-width 0.0974), so a lower limit of
    /// 0.78 passes and 0.79 fails although the rate is 0.933, and an upper limit of 0.99
    /// passes and 0.98 fails.
    #[test]
    fn conditions_are_judged_on_the_hardest_wilson_bound() {
        let rows: Vec<crate::ThrowRow> = (0..30)
            .map(|i| crate::ThrowRow {
                throw: i,
                estimator: "ekf".into(),
                caught: i >= 2,
                ..crate::ThrowRow::default()
            })
            .collect();
        let s = crate::summarize(&rows);
        let verdict = |text: &str| {
            let j = judge(&[Requirement::parse(text).unwrap()], &s.groups);
            assert_eq!(j.len(), 1, "{text}");
            j[0].passed
        };
        assert!(verdict("catch_rate>=0.78"));
        assert!(!verdict("catch_rate>=0.79"));
        assert!(verdict("ekf:catch_rate<=0.99"));
        assert!(!verdict("ekf:catch_rate<=0.98"));
        // Another estimator's condition applies to no group: it fails, it is not skipped.
        assert!(!verdict("paper:catch_rate>=0"));
        // No throw in reach: the in-reach rate is undefined, which fails.
        assert!(!verdict("catch_rate_in_reach>=0"));
    }
}
