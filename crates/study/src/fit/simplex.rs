//! Nelder–Mead on the unit box `[0, 1]^k`, for an objective that is expensive (a study
//! per point) and, on common random numbers, piecewise constant.
//!
//! The standard moves and coefficients (Lagarias et al. 1998: reflection 1, expansion 2,
//! contraction ½, shrink ½), every trial point projected onto the box. Ties keep the
//! older vertex first, so that the path depends only on the values it was given.
//! It stops when the simplex is smaller than `x_tol` in every coordinate around its best
//! vertex (converged), when `stall` proposals in a row have not lowered the best value
//! by more than `f_tol` (stalled: a plateau of a piecewise-constant objective, which
//! the simplex would only tumble over), or when the objective declines a point (its
//! budget is spent).

/// What a trial point is for, as the path records it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Move {
    /// A vertex of the initial simplex.
    Start,
    /// The worst vertex reflected through the others' centroid.
    Reflect,
    /// A reflection taken twice as far.
    Expand,
    /// Halfway between the centroid and the reflection.
    ContractOutside,
    /// Halfway between the centroid and the worst vertex.
    ContractInside,
    /// Every vertex halfway towards the best.
    Shrink,
}

impl Move {
    /// The move's name in fit.json.
    pub fn name(self) -> &'static str {
        match self {
            Move::Start => "start",
            Move::Reflect => "reflect",
            Move::Expand => "expand",
            Move::ContractOutside => "contract_outside",
            Move::ContractInside => "contract_inside",
            Move::Shrink => "shrink",
        }
    }
}

/// Why the search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The simplex is smaller than `x_tol`.
    Converged,
    /// `stall` proposals without an improvement.
    Stalled,
    /// The objective declined a point.
    Budget,
}

impl Stop {
    /// The reason's name in fit.json.
    pub fn name(self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::Stalled => "stalled",
            Stop::Budget => "budget",
        }
    }
}

/// The search's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The initial simplex's edge, in box units: the start plus `step` along each axis
    /// (minus `step` where plus would leave the box).
    pub step: f64,
    /// Converged when every vertex lies within this of the best in every coordinate.
    pub x_tol: f64,
    /// An improvement of the best value by less than this is none.
    pub f_tol: f64,
    /// Stalled after this many proposals without an improvement.
    pub stall: usize,
}

/// Where the search ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The best vertex.
    pub best: Vec<f64>,
    /// Its value.
    pub value: f64,
    /// Why it stopped.
    pub stop: Stop,
    /// The simplex's size then: the largest coordinate distance of a vertex from the best.
    pub size: f64,
}

/// The objective: the value at a point of the box (lower is better), or `None` when the
/// budget is spent.
pub type Objective<'a, E> = dyn FnMut(&[f64], Move) -> Result<Option<f64>, E> + 'a;

struct Simplex {
    /// Vertices, best first.
    points: Vec<Vec<f64>>,
    values: Vec<f64>,
}

impl Simplex {
    /// Orders the vertices by value; a stable sort keeps the older of equal vertices
    /// first (the new one was put last).
    fn order(&mut self) {
        let mut idx: Vec<usize> = (0..self.points.len()).collect();
        idx.sort_by(|&a, &b| self.values[a].total_cmp(&self.values[b]));
        self.points = idx.iter().map(|&i| self.points[i].clone()).collect();
        self.values = idx.iter().map(|&i| self.values[i]).collect();
    }

    fn size(&self) -> f64 {
        let best = &self.points[0];
        self.points
            .iter()
            .flat_map(|p| p.iter().zip(best).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max)
    }

    /// The centroid of every vertex but the worst.
    fn centroid(&self) -> Vec<f64> {
        let k = self.points.len() - 1;
        (0..self.points[0].len())
            .map(|j| self.points[..k].iter().map(|p| p[j]).sum::<f64>() / k as f64)
            .collect()
    }

    /// The worst vertex replaced.
    fn replace_worst(&mut self, point: Vec<f64>, value: f64) {
        let last = self.points.len() - 1;
        self.points[last] = point;
        self.values[last] = value;
    }
}

/// `c + t (x − c)`, projected onto the box.
fn along(c: &[f64], x: &[f64], t: f64) -> Vec<f64> {
    c.iter()
        .zip(x)
        .map(|(c, x)| (c + t * (x - c)).clamp(0.0, 1.0))
        .collect()
}

/// The initial simplex's vertices: the start and one step along each axis.
fn initial(start: &[f64], step: f64) -> Vec<Vec<f64>> {
    let start: Vec<f64> = start.iter().map(|u| u.clamp(0.0, 1.0)).collect();
    let mut points = vec![start.clone()];
    for j in 0..start.len() {
        let mut p = start.clone();
        p[j] = if start[j] + step <= 1.0 {
            start[j] + step
        } else {
            start[j] - step
        }
        .clamp(0.0, 1.0);
        points.push(p);
    }
    points
}

/// Tracks the best value and the proposals since it last improved.
struct Progress {
    best: f64,
    since: usize,
    f_tol: f64,
}

impl Progress {
    fn saw(&mut self, value: f64) {
        if value < self.best - self.f_tol {
            self.best = value;
            self.since = 0;
        } else {
            self.best = self.best.min(value);
            self.since += 1;
        }
    }
}

/// Minimises `f` over the unit box from `start`.
pub fn minimise<E>(f: &mut Objective<'_, E>, start: &[f64], o: &Options) -> Result<Outcome, E> {
    let mut progress = Progress {
        best: f64::INFINITY,
        since: 0,
        f_tol: o.f_tol,
    };
    let mut eval = |x: &[f64], m: Move, progress: &mut Progress| -> Result<Option<f64>, E> {
        let v = f(x, m)?;
        if let Some(v) = v {
            progress.saw(v);
        }
        Ok(v)
    };
    let mut points = Vec::new();
    let mut values = Vec::new();
    for p in initial(start, o.step) {
        match eval(&p, Move::Start, &mut progress)? {
            Some(v) => {
                points.push(p);
                values.push(v);
            }
            None if points.is_empty() => {
                return Ok(Outcome {
                    best: p,
                    value: f64::INFINITY,
                    stop: Stop::Budget,
                    size: f64::INFINITY,
                });
            }
            None => {
                let mut s = Simplex { points, values };
                s.order();
                return Ok(outcome(&s, Stop::Budget));
            }
        }
    }
    let mut s = Simplex { points, values };
    loop {
        s.order();
        if s.size() < o.x_tol {
            return Ok(outcome(&s, Stop::Converged));
        }
        if progress.since >= o.stall {
            return Ok(outcome(&s, Stop::Stalled));
        }
        let n = s.points.len() - 1;
        let c = s.centroid();
        let worst = s.points[n].clone();
        let (f_best, f_second, f_worst) = (s.values[0], s.values[n - 1], s.values[n]);
        let xr = along(&c, &worst, -1.0);
        let Some(fr) = eval(&xr, Move::Reflect, &mut progress)? else {
            return Ok(outcome(&s, Stop::Budget));
        };
        if fr < f_best {
            let xe = along(&c, &worst, -2.0);
            let Some(fe) = eval(&xe, Move::Expand, &mut progress)? else {
                s.replace_worst(xr, fr);
                s.order();
                return Ok(outcome(&s, Stop::Budget));
            };
            if fe < fr {
                s.replace_worst(xe, fe);
            } else {
                s.replace_worst(xr, fr);
            }
            continue;
        }
        if fr < f_second {
            s.replace_worst(xr, fr);
            continue;
        }
        let (xc, mv, bar) = if fr < f_worst {
            (along(&c, &xr, 0.5), Move::ContractOutside, fr)
        } else {
            (along(&c, &worst, 0.5), Move::ContractInside, f_worst)
        };
        let Some(fc) = eval(&xc, mv, &mut progress)? else {
            return Ok(outcome(&s, Stop::Budget));
        };
        let accepted = match mv {
            Move::ContractOutside => fc <= bar,
            _ => fc < bar,
        };
        if accepted {
            s.replace_worst(xc, fc);
            continue;
        }
        // Shrink towards the best vertex.
        let best = s.points[0].clone();
        for i in 1..=n {
            let p = along(&best, &s.points[i], 0.5);
            let Some(v) = eval(&p, Move::Shrink, &mut progress)? else {
                s.order();
                return Ok(outcome(&s, Stop::Budget));
            };
            s.points[i] = p;
            s.values[i] = v;
        }
    }
}

fn outcome(s: &Simplex, stop: Stop) -> Outcome {
    Outcome {
        best: s.points[0].clone(),
        value: s.values[0],
        stop,
        size: s.size(),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Minimises `f` with at most `budget` evaluations; the outcome and the evaluations.
    fn run(
        f: impl Fn(&[f64]) -> f64,
        start: &[f64],
        o: &Options,
        budget: usize,
    ) -> (Outcome, usize) {
        let mut used = 0;
        let mut obj = |x: &[f64], _m: Move| -> Result<Option<f64>, ()> {
            assert!(x.iter().all(|u| (0.0..=1.0).contains(u)), "{x:?}");
            if used == budget {
                return Ok(None);
            }
            used += 1;
            Ok(Some(f(x)))
        };
        let out = minimise(&mut obj, start, o).unwrap();
        (out, used)
    }

    const FINE: Options = Options {
        step: 0.25,
        x_tol: 1e-7,
        f_tol: 0.0,
        stall: usize::MAX,
    };

    /// Rosenbrock's valley mapped onto the box: x = 4u − 2, minimum 0 at x = (1, ..., 1),
    /// u = 0.75.
    fn rosenbrock(u: &[f64]) -> f64 {
        let x: Vec<f64> = u.iter().map(|u| 4.0 * u - 2.0).collect();
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    #[test]
    fn it_finds_rosenbrocks_minimum_in_2_and_3_dimensions() {
        for k in [2, 3] {
            let (out, used) = run(rosenbrock, &vec![0.3; k], &FINE, 4000);
            assert_eq!(out.stop, Stop::Converged, "k = {k} after {used}");
            for u in &out.best {
                assert!((u - 0.75).abs() < 1e-3, "k = {k}: {:?}", out.best);
            }
            assert!(out.value < 1e-6, "{}", out.value);
        }
    }

    #[test]
    fn it_finds_a_5d_quadratics_minimum_and_respects_the_box() {
        // An anisotropic, rotated quadratic centred inside the box ...
        let centre = [0.2, 0.7, 0.45, 0.9, 0.35];
        let q = |u: &[f64]| {
            let d: Vec<f64> = u.iter().zip(&centre).map(|(a, b)| a - b).collect();
            let mut s = 0.0;
            for i in 0..5 {
                s += (i as f64 + 1.0) * d[i] * d[i];
                if i > 0 {
                    s += 0.5 * d[i] * d[i - 1];
                }
            }
            s
        };
        let (out, used) = run(q, &[0.5; 5], &FINE, 5000);
        assert_eq!(out.stop, Stop::Converged, "after {used}");
        for (u, c) in out.best.iter().zip(&centre) {
            assert!((u - c).abs() < 1e-3, "{:?}", out.best);
        }
        // ... and one whose minimum lies outside it, at u_0 = -0.5: the search stops on
        // the face u_0 = 0.
        let (out, _) = run(
            |u: &[f64]| (u[0] + 0.5).powi(2) + (u[1] - 0.5).powi(2),
            &[0.5, 0.5],
            &FINE,
            2000,
        );
        assert!(out.best[0].abs() < 1e-6 && (out.best[1] - 0.5).abs() < 1e-3);
    }

    #[test]
    fn a_plateau_stalls_and_the_budget_stops() {
        // Piecewise constant, as on common random numbers: steps of 0.1.
        let steps = |u: &[f64]| {
            u.iter()
                .map(|u| ((u - 0.62) * 10.0).round().abs())
                .sum::<f64>()
        };
        let o = Options {
            step: 0.25,
            x_tol: 0.01,
            f_tol: 1e-9,
            stall: 9,
        };
        let (out, used) = run(steps, &[0.5, 0.5], &o, 1000);
        assert_ne!(out.stop, Stop::Budget);
        assert_eq!(out.value, 0.0, "{out:?}");
        assert!(used < 100, "{used}");
        // A budget below the simplex's vertices stops at once with what it has.
        let (out, used) = run(rosenbrock, &[0.5, 0.5], &FINE, 2);
        assert_eq!((out.stop, used), (Stop::Budget, 2));
        let (out, used) = run(rosenbrock, &[0.5, 0.5], &FINE, 25);
        assert_eq!((out.stop, used), (Stop::Budget, 25));
    }

    #[test]
    fn the_path_depends_only_on_the_values() {
        let mut paths = Vec::new();
        for _ in 0..2 {
            let mut path = Vec::new();
            let mut obj = |x: &[f64], m: Move| -> Result<Option<f64>, ()> {
                path.push((x.to_vec(), m));
                Ok((path.len() < 40).then(|| rosenbrock(x)))
            };
            minimise(&mut obj, &[0.5, 0.5, 0.5], &FINE).unwrap();
            paths.push(path);
        }
        assert_eq!(paths[0], paths[1]);
        assert_eq!(paths[0][0], (vec![0.5; 3], Move::Start));
        assert_eq!(paths[0][1], (vec![0.75, 0.5, 0.5], Move::Start));
    }
}
