//! A dense Levenberg–Marquardt least-squares solver with Marquardt's diagonal scaling.
//!
//! Small problems only (up to a few hundred parameters): each iteration forms `JᵀJ` and
//! solves the damped normal equations by Cholesky.

use nalgebra::{DMatrix, DVector};

/// A nonlinear least-squares problem `min_p Σ r_i(p)²`.
pub(crate) trait Problem {
    /// Number of residuals.
    fn residual_count(&self) -> usize;
    /// Writes the residuals at `p` into `out` (length [`Problem::residual_count`]).
    fn residuals(&self, p: &DVector<f64>, out: &mut DVector<f64>);
    /// Writes the Jacobian `∂r/∂p` at `p` into `jac`; by default by central differences.
    fn jacobian(&self, p: &DVector<f64>, jac: &mut DMatrix<f64>) {
        let mut q = p.clone();
        let mut plus = DVector::zeros(self.residual_count());
        let mut minus = DVector::zeros(self.residual_count());
        for k in 0..p.len() {
            let h = diff_step(p[k]);
            q[k] = p[k] + h;
            self.residuals(&q, &mut plus);
            q[k] = p[k] - h;
            self.residuals(&q, &mut minus);
            q[k] = p[k];
            jac.set_column(k, &((&plus - &minus) / (2.0 * h)));
        }
    }
}

/// Central-difference step for a parameter of value `x`: ~ cube root of f64's epsilon,
/// relative to the parameter's magnitude (absolute below 1).
pub(crate) fn diff_step(x: f64) -> f64 {
    /// ≈ ε^(1/3), the step that balances truncation and rounding error.
    const REL_STEP: f64 = 6e-6;
    REL_STEP * x.abs().max(1.0)
}

/// Stopping rules and damping of the solver.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LmSettings {
    /// Iterations (Jacobian evaluations) allowed.
    pub max_iterations: usize,
    /// Stop when the cost's relative decrease in an accepted step falls below this.
    pub cost_tolerance: f64,
    /// Stop when the step is below this, relative to the parameters' norm.
    pub step_tolerance: f64,
}

impl Default for LmSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            cost_tolerance: 1e-12,
            step_tolerance: 1e-12,
        }
    }
}

/// What the solver did.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LmReport {
    /// Jacobian evaluations.
    pub iterations: usize,
}

/// Initial damping relative to the largest diagonal element of `JᵀJ` (Nielsen's τ).
const INITIAL_DAMPING: f64 = 1e-3;
/// Damping beyond which a step is hopeless: the solver stops.
const MAX_DAMPING: f64 = 1e16;
/// Floor of the Marquardt scaling, relative to the largest diagonal element, so a
/// parameter the residuals ignore does not make the normal equations singular.
const DIAGONAL_FLOOR: f64 = 1e-12;

/// Minimises `Σ r(p)²` from `p` (updated in place).
pub(crate) fn minimize<P: Problem>(problem: &P, p: &mut DVector<f64>, s: &LmSettings) -> LmReport {
    let m = problem.residual_count();
    let n = p.len();
    let mut r = DVector::zeros(m);
    let mut r_new = DVector::zeros(m);
    let mut jac = DMatrix::zeros(m, n);
    problem.residuals(p, &mut r);
    let mut cost = r.norm_squared();
    let mut lambda = -1.0;
    let mut nu = 2.0;
    let mut iterations = 0;
    'outer: while iterations < s.max_iterations && cost.is_finite() {
        iterations += 1;
        problem.jacobian(p, &mut jac);
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        let max_diag = jtj.diagonal().max();
        let usable = max_diag > 0.0;
        if !usable {
            break;
        }
        if lambda < 0.0 {
            lambda = INITIAL_DAMPING;
        }
        let diag: DVector<f64> = jtj.diagonal().map(|d| d.max(DIAGONAL_FLOOR * max_diag));
        loop {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * diag[k];
            }
            let step = match a.cholesky() {
                Some(ch) => -ch.solve(&g),
                None => {
                    lambda *= nu;
                    nu *= 2.0;
                    if lambda > MAX_DAMPING {
                        break 'outer;
                    }
                    continue;
                }
            };
            let p_new = &*p + &step;
            problem.residuals(&p_new, &mut r_new);
            let cost_new = r_new.norm_squared();
            // Predicted decrease of the linear model: −2 δᵀg − δᵀJᵀJδ = δᵀ(λDδ − g).
            let predicted = step.dot(&(step.component_mul(&diag) * lambda - &g));
            if cost_new.is_finite() && cost_new < cost {
                let rho = if predicted > 0.0 {
                    (cost - cost_new) / predicted
                } else {
                    1.0
                };
                let small_step = step.norm() <= s.step_tolerance * (p.norm() + s.step_tolerance);
                let small_gain = cost - cost_new <= s.cost_tolerance * cost;
                *p = p_new;
                std::mem::swap(&mut r, &mut r_new);
                cost = cost_new;
                lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                if small_step || small_gain {
                    break 'outer;
                }
                break;
            }
            lambda *= nu;
            nu *= 2.0;
            if lambda > MAX_DAMPING {
                break 'outer;
            }
        }
    }
    LmReport { iterations }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10 (y − x²), 1 − x); minimum at (1, 1).
    struct Rosenbrock;
    impl Problem for Rosenbrock {
        fn residual_count(&self) -> usize {
            2
        }
        fn residuals(&self, p: &DVector<f64>, out: &mut DVector<f64>) {
            out[0] = 10.0 * (p[1] - p[0] * p[0]);
            out[1] = 1.0 - p[0];
        }
    }

    #[test]
    fn rosenbrock_converges() {
        let mut p = DVector::from_vec(vec![-1.2, 1.0]);
        let rep = minimize(&Rosenbrock, &mut p, &LmSettings::default());
        assert!(
            (p[0] - 1.0).abs() < 1e-8 && (p[1] - 1.0).abs() < 1e-8,
            "{p:?} {rep:?}"
        );
    }
}
