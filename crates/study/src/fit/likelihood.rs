//! The likelihood of an observed count given a simulated one.
//!
//! The simulated rate is itself a Monte Carlo estimate: `count` of `throws`. Its
//! uncertainty is Jeffreys' posterior, `p ~ Beta(count + ½, throws − count + ½)`, and the
//! observed count `K` of `n` is, given the simulation, beta-binomial: the binomial
//! averaged over that posterior. Its mean is the binomial's at the smoothed rate
//! `p̄ = (count + ½) / (throws + 1)`, and its variance is the binomial's widened by the
//! simulation's own error:
//!
//! `Var K = n p̄ (1 − p̄) (α + β + n) / (α + β + 1) = n p̄ (1 − p̄) (1 + (n − 1) / (throws + 2))`
//!
//! with `α + β = throws + 1`. As `throws → ∞` it tends to the binomial.

use super::Observation;

/// ln C(n, k).
pub(crate) fn ln_choose(n: u64, k: u64) -> f64 {
    let k = k.min(n - k);
    (0..k).map(|i| ((n - i) as f64 / (i + 1) as f64).ln()).sum()
}

/// ln P(K = k) for K ~ Binomial(n, p): the limit of [`Predictive`] (its tests).
#[cfg(test)]
fn ln_binomial_pmf(k: u64, n: u64, p: f64) -> f64 {
    let p = p.clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON);
    ln_choose(n, k) + k as f64 * p.ln() + (n - k) as f64 * (1.0 - p).ln()
}

/// ln of the rising factorial a (a + 1) ... (a + m − 1).
fn ln_rising(a: f64, m: u64) -> f64 {
    (0..m).map(|i| (a + i as f64).ln()).sum()
}

/// The predictive distribution of an observed count of `n` given a simulated count of
/// `throws`: beta-binomial with Jeffreys' posterior of the simulated rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Predictive {
    /// Throws observed.
    pub n: u64,
    /// `count + ½`.
    alpha: f64,
    /// `throws − count + ½`.
    beta: f64,
}

impl Predictive {
    /// The predictive of `n` observed throws from `count` of `throws` simulated.
    pub fn new(n: u64, count: u64, throws: u64) -> Predictive {
        let count = count.min(throws);
        Predictive {
            n,
            alpha: count as f64 + 0.5,
            beta: (throws - count) as f64 + 0.5,
        }
    }

    /// ln P(K = k): ln C(n, k) + ln B(k + α, n − k + β) − ln B(α, β), the Beta functions
    /// as rising factorials (exact for any count).
    pub fn ln_pmf(&self, k: u64) -> f64 {
        if k > self.n {
            return f64::NEG_INFINITY;
        }
        ln_choose(self.n, k) + ln_rising(self.alpha, k) + ln_rising(self.beta, self.n - k)
            - ln_rising(self.alpha + self.beta, self.n)
    }

    /// P(K ≤ k).
    pub fn cdf(&self, k: u64) -> f64 {
        (0..=k.min(self.n))
            .map(|j| self.ln_pmf(j).exp())
            .sum::<f64>()
            .min(1.0)
    }

    /// The two-sided p-value of `k`: the probability of every count no more likely.
    pub fn two_sided_p(&self, k: u64) -> f64 {
        let at_k = self.ln_pmf(k);
        (0..=self.n)
            .map(|j| self.ln_pmf(j))
            .filter(|&l| l <= at_k + 1e-7)
            .map(f64::exp)
            .sum::<f64>()
            .min(1.0)
    }
}

/// The observation's log-likelihood given a simulated rate of `count` of `throws`: the
/// predictive's ln P(K = k), or ln P(K ≤ k_max) for a bound.
pub(crate) fn rate_log_likelihood(o: &Observation, count: u64, throws: u64) -> f64 {
    let pred = Predictive::new(o.n, count, throws);
    match (o.k, o.k_max) {
        (Some(k), _) => pred.ln_pmf(k),
        (None, Some(k)) => pred.cdf(k).max(f64::MIN_POSITIVE).ln(),
        (None, None) => 0.0,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn moments(p: &Predictive) -> (f64, f64, f64) {
        let pmf: Vec<f64> = (0..=p.n).map(|k| p.ln_pmf(k).exp()).collect();
        let total: f64 = pmf.iter().sum();
        let mean: f64 = pmf.iter().enumerate().map(|(k, w)| k as f64 * w).sum();
        let var: f64 = pmf
            .iter()
            .enumerate()
            .map(|(k, w)| (k as f64 - mean).powi(2) * w)
            .sum();
        (total, mean, var)
    }

    #[test]
    fn binomial_pieces_match_closed_forms() {
        // C(45, 28) = 1 103 068 603 890 (exact).
        assert!((ln_choose(45, 28) - 1_103_068_603_890f64.ln()).abs() < 1e-9);
        let s: f64 = (0..=45).map(|k| ln_binomial_pmf(k, 45, 0.3).exp()).sum();
        assert!((s - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_predictive_has_the_binomial_mean_and_the_variance_widened_by_the_mc_error() {
        // n p̄ (1 − p̄) (1 + (n − 1) / (M + 2)), derived in the module's doc.
        for (n, count, m) in [
            (45, 29, 300),
            (45, 29, 40),
            (8, 0, 5),
            (100, 97, 100),
            (1, 3, 7),
        ] {
            let p = Predictive::new(n, count, m);
            let (total, mean, var) = moments(&p);
            let pbar = (count as f64 + 0.5) / (m as f64 + 1.0);
            let nf = n as f64;
            assert!((total - 1.0).abs() < 1e-12, "{n} {count} {m}: {total}");
            assert!((mean - nf * pbar).abs() < 1e-9, "{n} {count} {m}: {mean}");
            let want = nf * pbar * (1.0 - pbar) * (1.0 + (nf - 1.0) / (m as f64 + 2.0));
            assert!((var - want).abs() < 1e-9 * want.max(1.0), "{var} vs {want}");
        }
    }

    #[test]
    fn small_predictives_match_their_closed_forms() {
        // n = 1: P(K = 1) = α / (α + β). n = 2: P(K = 1) = 2 α β / ((α + β)(α + β + 1)).
        let (a, b) = (3.5, 4.5);
        let one = Predictive::new(1, 3, 7);
        assert!((one.ln_pmf(1).exp() - a / (a + b)).abs() < 1e-15);
        let two = Predictive::new(2, 3, 7);
        let want = 2.0 * a * b / ((a + b) * (a + b + 1.0));
        assert!((two.ln_pmf(1).exp() - want).abs() < 1e-15);
        assert_eq!(two.ln_pmf(3), f64::NEG_INFINITY);
        // Symmetric predictive: a two-sided p of the middle count is 1, the cdf halves.
        let sym = Predictive::new(4, 5, 10);
        assert!((sym.two_sided_p(2) - 1.0).abs() < 1e-12);
        let half = sym.cdf(1) + 0.5 * sym.ln_pmf(2).exp();
        assert!((half - 0.5).abs() < 1e-12);
    }

    #[test]
    fn many_simulated_throws_give_the_binomial() {
        // The total variation distance to Binomial(n, p̄) falls like 1/M.
        let tv = |m: u64| {
            let p = Predictive::new(45, m * 3 / 5, m);
            let pbar = ((m * 3 / 5) as f64 + 0.5) / (m as f64 + 1.0);
            (0..=45)
                .map(|k| (p.ln_pmf(k).exp() - ln_binomial_pmf(k, 45, pbar).exp()).abs())
                .sum::<f64>()
                / 2.0
        };
        let (small, large) = (tv(300), tv(3_000_000));
        assert!(small > 0.02, "{small}");
        assert!(large < 1e-4, "{large}");
    }

    #[test]
    fn the_mc_error_flattens_the_likelihood() {
        // Few simulated throws: the observed count far from the simulated rate is less
        // improbable than under the binomial (wider predictive), the likeliest one less
        // likely.
        let o = Observation {
            name: "z".into(),
            statistic: "within_z".into(),
            estimator: "paper".into(),
            k: Some(10),
            k_max: None,
            n: 45,
            span_mm: None,
            role: super::super::Role::Fit,
        };
        let binomial = ln_binomial_pmf(10, 45, (60.5) / 101.0);
        assert!(rate_log_likelihood(&o, 60, 100) > binomial);
        let at_mode = Observation { k: Some(27), ..o };
        let binomial = ln_binomial_pmf(27, 45, (60.5) / 101.0);
        assert!(rate_log_likelihood(&at_mode, 60, 100) < binomial);
    }
}
