//! Sub-pixel refinement of the Hough maximum.

/// Fewest edge points a circle fit accepts (three fix a circle; twelve make the
/// Gauss-Newton step well conditioned on an arc of ≳ 90°).
pub const MIN_FIT_POINTS: usize = 12;

/// Gauss-Newton iterations of the geometric fit (converges in 2–3 from Kåsa's start).
const GN_ITERATIONS: usize = 5;

/// Trimming: after a fit, points whose geometric residual exceeds this many robust
/// standard deviations (1.4826 · MAD) are dropped and the fit repeated.
const TRIM_SIGMAS: f64 = 3.0;

/// Never trim points closer to the circle than this, px (the spread of sub-pixel zero
/// crossings on a noise-free disc is ~0.1 px).
const TRIM_FLOOR_PX: f64 = 0.3;

/// Offset of the peak of the parabola through (−1, a), (0, b), (1, c), in [−0.5, 0.5].
pub fn parabola_peak(a: f64, b: f64, c: f64) -> f64 {
    let den = a - 2.0 * b + c;
    if den >= 0.0 {
        return 0.0;
    }
    (0.5 * (a - c) / den).clamp(-0.5, 0.5)
}

/// Parabolic sub-pixel peak of the `w × h` accumulator at (x, y): the offsets in x and
/// y (0 at the border).
pub fn parabolic_peak(acc: &[u32], w: usize, h: usize, x: usize, y: usize) -> [f64; 2] {
    let at = |xx: usize, yy: usize| f64::from(acc.get(yy * w + xx).copied().unwrap_or(0));
    let b = at(x, y);
    let dx = if x > 0 && x + 1 < w {
        parabola_peak(at(x - 1, y), b, at(x + 1, y))
    } else {
        0.0
    };
    let dy = if y > 0 && y + 1 < h {
        parabola_peak(at(x, y - 1), b, at(x, y + 1))
    } else {
        0.0
    };
    [dx, dy]
}

/// Solves the 3 × 3 system `m x = v` by Cramer's rule; `None` if singular.
fn solve3(m: [[f64; 3]; 3], v: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(m);
    let scale = m.iter().flatten().fold(0.0f64, |a, &b| a.max(b.abs()));
    if !d.is_finite() || d.abs() <= 1e-12 * scale.powi(3) {
        return None;
    }
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut mc = m;
        for r in 0..3 {
            mc[r][c] = v[r];
        }
        *o = det(mc) / d;
    }
    Some(out)
}

/// A circle: centre and radius, px.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre column.
    pub x: f64,
    /// Centre row.
    pub y: f64,
    /// Radius.
    pub r: f64,
}

/// Kåsa's algebraic fit: minimises `Σ (x² + y² + D x + E y + F)²`.
pub fn kasa_fit(points: &[[f64; 2]]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    for p in points {
        let (x, y) = (p[0] - mx, p[1] - my);
        let z = x * x + y * y;
        let row = [x, y, 1.0];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
            v[i] -= row[i] * z;
        }
    }
    let [d, e, f] = solve3(m, v)?;
    let (cx, cy) = (-d / 2.0, -e / 2.0);
    let r2 = cx * cx + cy * cy - f;
    (r2 > 0.0).then(|| Circle {
        x: cx + mx,
        y: cy + my,
        r: r2.sqrt(),
    })
}

/// Gauss-Newton on the geometric distances `|p − c| − r`, from `start`.
pub fn geometric_fit(points: &[[f64; 2]], start: Circle) -> Option<Circle> {
    let mut c = start;
    for _ in 0..GN_ITERATIONS {
        let mut m = [[0.0f64; 3]; 3];
        let mut v = [0.0f64; 3];
        for p in points {
            let (dx, dy) = (p[0] - c.x, p[1] - c.y);
            let rho = dx.hypot(dy);
            if rho < 1e-9 {
                continue;
            }
            let res = rho - c.r;
            let j = [-dx / rho, -dy / rho, -1.0];
            for a in 0..3 {
                for b in 0..3 {
                    m[a][b] += j[a] * j[b];
                }
                v[a] -= j[a] * res;
            }
        }
        let [sx, sy, sr] = solve3(m, v)?;
        c = Circle {
            x: c.x + sx,
            y: c.y + sy,
            r: c.r + sr,
        };
        if sx.abs() + sy.abs() + sr.abs() < 1e-6 {
            break;
        }
    }
    (c.x.is_finite() && c.y.is_finite() && c.r.is_finite() && c.r > 0.0).then_some(c)
}

/// Robust circle fit: Kåsa, Gauss-Newton, then twice trim the points beyond
/// `TRIM_SIGMAS` robust sigmas and refit. `points` is reordered (the kept ones first);
/// `scratch` holds residuals (no allocation once it has the capacity).
pub fn robust_circle_fit(points: &mut [[f64; 2]], scratch: &mut Vec<f64>) -> Option<Circle> {
    if points.len() < MIN_FIT_POINTS {
        return None;
    }
    let start = kasa_fit(points)?;
    let mut c = geometric_fit(points, start)?;
    let mut n = points.len();
    for _ in 0..2 {
        scratch.clear();
        scratch.extend(
            points
                .iter()
                .take(n)
                .map(|p| ((p[0] - c.x).hypot(p[1] - c.y) - c.r).abs()),
        );
        let mad = median(scratch)?;
        let limit = (TRIM_SIGMAS * 1.4826 * mad).max(TRIM_FLOOR_PX);
        // Partition: keep points within the limit at the front.
        let mut kept = 0;
        for i in 0..n {
            let p = points.get(i).copied()?;
            if ((p[0] - c.x).hypot(p[1] - c.y) - c.r).abs() <= limit {
                points.swap(kept, i);
                kept += 1;
            }
        }
        if kept == n {
            break;
        }
        if kept < MIN_FIT_POINTS {
            return None;
        }
        n = kept;
        c = geometric_fit(points.get(..n)?, c)?;
    }
    Some(c)
}

/// Median of `v` (reorders it).
fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}
