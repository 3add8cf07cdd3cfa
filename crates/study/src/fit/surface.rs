//! A quadratic response surface of the log-likelihood over the unit box, fitted by least
//! squares to evaluated points, and its profiles: at a value of one coordinate, the
//! surface's maximum over the others within the box.

/// `q(u) = Σ c_m φ_m(d)` with `d_i = (u_i − centre_i) / scale_i` and the basis
/// `φ = [1, d_1 … d_k, d_i d_j (i ≤ j)]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quadratic {
    centre: Vec<f64>,
    scale: Vec<f64>,
    coef: Vec<f64>,
}

/// Terms of a full quadratic in `k` variables: (k + 1)(k + 2) / 2.
pub fn terms(k: usize) -> usize {
    (k + 1) * (k + 2) / 2
}

/// The Cholesky factor `L` (`a = L Lᵀ`) of a symmetric matrix, or `None` when it is not
/// positive definite (a pivot at or below `1e-12` of the largest diagonal entry).
pub(crate) fn cholesky(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let tiny = 1e-12
        * a.iter()
            .enumerate()
            .map(|(i, r)| r[i].abs())
            .fold(0.0, f64::max);
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = a[i][j] - (0..j).map(|m| l[i][m] * l[j][m]).sum::<f64>();
            if i == j {
                if s <= tiny || !s.is_finite() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// Solves `L Lᵀ x = b`.
pub(crate) fn cholesky_solve(l: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|m| l[i][m] * y[m]).sum::<f64>()) / l[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|m| l[m][i] * x[m]).sum::<f64>()) / l[i][i];
    }
    x
}

impl Quadratic {
    fn k(&self) -> usize {
        self.centre.len()
    }

    fn basis(&self, u: &[f64]) -> Vec<f64> {
        basis(&self.centre, &self.scale, u)
    }

    /// The least-squares quadratic through `points` (`(u, value)`), in coordinates
    /// centred at `centre` and scaled by `scale`; `None` when the points do not
    /// determine one (fewer than [`terms`] or too few distinct along some direction).
    pub fn fit(points: &[(Vec<f64>, f64)], centre: &[f64], scale: &[f64]) -> Option<Quadratic> {
        let p = terms(centre.len());
        if points.len() < p {
            return None;
        }
        let mut ata = vec![vec![0.0; p]; p];
        let mut atb = vec![0.0; p];
        for (u, y) in points {
            let phi = basis(centre, scale, u);
            for i in 0..p {
                atb[i] += phi[i] * y;
                for j in 0..p {
                    ata[i][j] += phi[i] * phi[j];
                }
            }
        }
        let l = cholesky(&ata)?;
        Some(Quadratic {
            centre: centre.to_vec(),
            scale: scale.to_vec(),
            coef: cholesky_solve(&l, &atb),
        })
    }

    /// The surface at `u`.
    pub fn value(&self, u: &[f64]) -> f64 {
        self.basis(u)
            .iter()
            .zip(&self.coef)
            .map(|(a, b)| a * b)
            .sum()
    }

    /// Its Hessian in box coordinates.
    pub fn hessian(&self) -> Vec<Vec<f64>> {
        let k = self.k();
        let mut h = vec![vec![0.0; k]; k];
        // The quadratic terms follow the constant and the k linear ones, in basis order.
        let pairs = (0..k).flat_map(|i| (i..k).map(move |j| (i, j)));
        for ((i, j), c) in pairs.zip(&self.coef[1 + k..]) {
            let c = c / (self.scale[i] * self.scale[j]);
            if i == j {
                h[i][i] = 2.0 * c;
            } else {
                h[i][j] = c;
                h[j][i] = c;
            }
        }
        h
    }

    /// Its gradient at `u`, in box coordinates.
    fn gradient(&self, u: &[f64]) -> Vec<f64> {
        let h = self.hessian();
        (0..self.k())
            .map(|i| {
                self.coef[1 + i] / self.scale[i]
                    + (0..self.k())
                        .map(|j| h[i][j] * (u[j] - self.centre[j]))
                        .sum::<f64>()
            })
            .collect()
    }

    /// `(−H)⁻¹`, the covariance the surface implies, when it is concave (`−H` positive
    /// definite); `None` otherwise.
    pub fn covariance(&self) -> Option<Vec<Vec<f64>>> {
        let neg: Vec<Vec<f64>> = self
            .hessian()
            .iter()
            .map(|r| r.iter().map(|v| -v).collect())
            .collect();
        let l = cholesky(&neg)?;
        let k = self.k();
        let cols: Vec<Vec<f64>> = (0..k)
            .map(|j| {
                let e: Vec<f64> = (0..k).map(|i| f64::from(u8::from(i == j))).collect();
                cholesky_solve(&l, &e)
            })
            .collect();
        Some(
            (0..k)
                .map(|i| (0..k).map(|j| cols[j][i]).collect())
                .collect(),
        )
    }

    /// The surface's maximum within the box, from `from`, with coordinate `fixed` (if
    /// any) held at its value in `from`: a Newton step on the free coordinates where
    /// the surface is concave in them (projected onto the box), then exact maximisation
    /// along one coordinate at a time until a sweep gains less than 1e-12.
    pub fn maximise(&self, from: &[f64], fixed: Option<usize>) -> Vec<f64> {
        let k = self.k();
        let mut u: Vec<f64> = from.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let free: Vec<usize> = (0..k).filter(|&i| Some(i) != fixed).collect();
        if free.is_empty() {
            return u;
        }
        let h = self.hessian();
        let g = self.gradient(&u);
        let neg_hff: Vec<Vec<f64>> = free
            .iter()
            .map(|&i| free.iter().map(|&j| -h[i][j]).collect())
            .collect();
        if let Some(l) = cholesky(&neg_hff) {
            let gf: Vec<f64> = free.iter().map(|&i| g[i]).collect();
            let step = cholesky_solve(&l, &gf);
            let mut trial = u.clone();
            for (s, &i) in step.iter().zip(&free) {
                trial[i] = (u[i] + s).clamp(0.0, 1.0);
            }
            if self.value(&trial) > self.value(&u) {
                u = trial;
            }
        }
        let mut value = self.value(&u);
        for _ in 0..5000 {
            for &i in &free {
                u[i] = self.best_along(&u, i);
            }
            let next = self.value(&u);
            let gained = next - value;
            value = next;
            if gained < 1e-12 {
                break;
            }
        }
        u
    }

    /// The best value of coordinate `i` in [0, 1] with the others as in `u`: the
    /// surface along it is a parabola, known exactly from three points.
    fn best_along(&self, u: &[f64], i: usize) -> f64 {
        let mut at = u.to_vec();
        let mut q = |t: f64| {
            at[i] = t;
            self.value(&at)
        };
        let (q0, qh, q1) = (q(0.0), q(0.5), q(1.0));
        let a = 2.0 * (q0 - 2.0 * qh + q1);
        let b = q1 - q0 - a;
        let current = u[i];
        let best = if a < 0.0 {
            (-b / (2.0 * a)).clamp(0.0, 1.0)
        } else if q1 > q0 {
            1.0
        } else {
            0.0
        };
        // Keep the current value unless the move gains something.
        if q(best) > q(current) { best } else { current }
    }
}

fn basis(centre: &[f64], scale: &[f64], u: &[f64]) -> Vec<f64> {
    let d: Vec<f64> = u
        .iter()
        .zip(centre)
        .zip(scale)
        .map(|((u, c), s)| (u - c) / s)
        .collect();
    let mut phi = Vec::with_capacity(terms(d.len()));
    phi.push(1.0);
    phi.extend_from_slice(&d);
    for i in 0..d.len() {
        for j in i..d.len() {
            phi.push(d[i] * d[j]);
        }
    }
    phi
}

/// The surface's profile of coordinate `j`: at each of `values` (ascending), the best
/// surface value over the other coordinates in the box, found from the maximum `top`.
pub fn profile(q: &Quadratic, top: &[f64], j: usize, values: &[f64]) -> Vec<f64> {
    // Warm starts from the maximum outwards, each side in turn.
    let mut out = vec![f64::NAN; values.len()];
    let split = values.partition_point(|&t| t < top[j]);
    let mut walk = |order: &mut dyn Iterator<Item = usize>| {
        let mut u = top.to_vec();
        for i in order {
            u[j] = values[i];
            u = q.maximise(&u, Some(j));
            out[i] = q.value(&u);
        }
    };
    walk(&mut (split..values.len()));
    walk(&mut (0..split).rev());
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A concave quadratic: top − ½ (u − m)ᵀ A (u − m).
    fn exact(u: &[f64], m: &[f64], a: &[[f64; 2]; 2], top: f64) -> f64 {
        let d = [u[0] - m[0], u[1] - m[1]];
        top - 0.5 * (a[0][0] * d[0] * d[0] + 2.0 * a[0][1] * d[0] * d[1] + a[1][1] * d[1] * d[1])
    }

    #[test]
    fn a_quadratic_is_recovered_and_profiled_analytically() {
        let (m, a, top) = ([0.4, 0.55], [[200.0, 120.0], [120.0, 100.0]], -3.0);
        let pts: Vec<(Vec<f64>, f64)> = (0..5)
            .flat_map(|i| {
                (0..5).map(move |j| vec![0.2 + 0.1 * f64::from(i), 0.3 + 0.1 * f64::from(j)])
            })
            .map(|u| {
                let v = exact(&u, &m, &a, top);
                (u, v)
            })
            .collect();
        let q = Quadratic::fit(&pts, &[0.4, 0.5], &[0.1, 0.1]).unwrap();
        let h = q.hessian();
        assert!((h[0][0] + 200.0).abs() < 1e-8 && (h[0][1] + 120.0).abs() < 1e-8);
        // The covariance is A⁻¹; the maximum is m.
        let cov = q.covariance().unwrap();
        let det = 200.0 * 100.0 - 120.0 * 120.0;
        assert!((cov[0][0] - 100.0 / det).abs() < 1e-10);
        assert!((cov[0][1] + 120.0 / det).abs() < 1e-10);
        let best = q.maximise(&[0.5, 0.5], None);
        assert!(
            (best[0] - m[0]).abs() < 1e-8 && (best[1] - m[1]).abs() < 1e-8,
            "{best:?}"
        );
        // The profile deviance of u_0 is (u_0 − m_0)² / Σ_00 (the others free inside
        // the box).
        let values: Vec<f64> = (0..=20).map(|i| 0.3 + 0.01 * f64::from(i)).collect();
        let prof = profile(&q, &best, 0, &values);
        for (t, p) in values.iter().zip(&prof) {
            let dev = 2.0 * (top - p);
            assert!(
                (dev - (t - m[0]).powi(2) / cov[0][0]).abs() < 1e-7,
                "{t}: {dev}"
            );
        }
    }

    #[test]
    fn the_box_bounds_the_maximum_and_the_profile() {
        // The maximum at (1.3, 0.5) lies outside: within the box it is on u_0 = 1.
        let q = Quadratic::fit(
            &(0..4)
                .flat_map(|i| (0..4).map(move |j| vec![f64::from(i) / 3.0, f64::from(j) / 3.0]))
                .map(|u| {
                    let v =
                        -(u[0] - 1.3).powi(2) - (u[1] - 0.5).powi(2) - (u[0] - 1.3) * (u[1] - 0.5);
                    (u, v)
                })
                .collect::<Vec<_>>(),
            &[0.5, 0.5],
            &[0.5, 0.5],
        )
        .unwrap();
        let best = q.maximise(&[0.5, 0.5], None);
        assert!((best[0] - 1.0).abs() < 1e-12, "{best:?}");
        // On u_0 = 1 the best u_1 solves −2(u_1 − 0.5) + 0.3 = 0.
        assert!((best[1] - 0.65).abs() < 1e-8, "{best:?}");
        // Too few points, or points on a line, determine no quadratic.
        let line: Vec<(Vec<f64>, f64)> = (0..10)
            .map(|i| (vec![0.1 * f64::from(i), 0.5], 1.0))
            .collect();
        assert!(Quadratic::fit(&line, &[0.5, 0.5], &[0.1, 0.1]).is_none());
        assert!(Quadratic::fit(&line[..3], &[0.5, 0.5], &[0.1, 0.1]).is_none());
        // A saddle is not concave.
        let saddle: Vec<(Vec<f64>, f64)> = (0..4)
            .flat_map(|i| (0..4).map(move |j| vec![f64::from(i) / 3.0, f64::from(j) / 3.0]))
            .map(|u| {
                let v = u[0] * u[0] - u[1] * u[1];
                (u, v)
            })
            .collect();
        assert!(
            Quadratic::fit(&saddle, &[0.5, 0.5], &[0.5, 0.5])
                .unwrap()
                .covariance()
                .is_none()
        );
    }
}
