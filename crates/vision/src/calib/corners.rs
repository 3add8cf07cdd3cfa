//! Sub-pixel checkerboard corners in an 8-bit grey image.
//!
//! 1. **Candidates**: saddle points of the Gaussian-smoothed image, where the Hessian's
//!    determinant is negative; the response `Ixy² − Ixx Iyy` is non-maximum suppressed.
//! 2. **X-junction test**: on a ring around a candidate the intensity of a checkerboard
//!    corner goes dark–bright–dark–bright, so its second circular harmonic dominates
//!    the first. L-corners at the pattern's edge (one dark quadrant, harmonic ratio
//!    ≈ 0.7), edges and texture fail.
//! 3. **Grid**: from a strong seed and its two nearest non-collinear neighbours the grid
//!    grows cell by cell, predicting each neighbour by linear extrapolation (which
//!    follows perspective and distortion) and taking the nearest candidate within a
//!    fraction of the local spacing whose link to the grid is a square's side: an edge,
//!    dark on one side and bright on the other all along, of the sign that alternates
//!    along a grid line. A real photograph holds many X-like junctions off the board
//!    (texture, clutter, the room); without the edge test the grid grew into them. When
//!    no X-junction lies there, a plain saddle point will do (small, blurred or glare-lit
//!    squares fail the ring test but are still corners) if its grid line goes on past
//!    it as an edge of the opposite sign: where a line meets the board's outline, the
//!    T-junction with the white margin is a saddle point too, and without that test the
//!    grid grew one row onto the outline all round. The grid may still run on past the
//!    board (onto a dark surround's corners): the board is the full `(cols−1) x
//!    (rows−1)` block of it with the most X-junctions. A partial grid that runs into
//!    the image's border is reported as the board cut by the edge.
//! 4. **Order**: the grid is labelled so the board's x and y axes keep the image's
//!    handedness (the camera sees the side the board's z axis points away from), with
//!    the black square (0, 0) beyond corner 0.
//! 5. **Sub-pixel**: OpenCV's `cornerSubPix` iteration: the corner `q` is where every
//!    image gradient in a window is orthogonal to the vector from `q`, solved as
//!    `q = (Σ w g gᵀ)⁻¹ Σ w g gᵀ p` with bilinear sampling, repeated until it moves less
//!    than `subpix_epsilon_px`.

use std::collections::HashMap;

use super::CalibError;
use super::board::Board;

/// Settings of [`find_corners`]; units in the names, defaults for 10–40 px squares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerParams {
    /// σ of the Gaussian before the Hessian, px (about a tenth of the smallest square).
    pub blur_sigma_px: f64,
    /// Candidates need a saddle response of at least this fraction of the image's largest.
    pub min_response_fraction: f64,
    /// Half side of the non-maximum suppression window, px.
    pub nms_radius_px: usize,
    /// Radius of the X-junction test ring, px (must stay inside the four squares).
    pub ring_radius_px: f64,
    /// Smallest amplitude of the ring's second harmonic, DN (≈ 0.64 of the corner's
    /// black-to-white contrast).
    pub min_ring_amplitude_dn: f64,
    /// Smallest ratio of the ring's second to first harmonic (an ideal X-junction:
    /// infinite; an L-corner: 0.71).
    pub min_harmonic_ratio: f64,
    /// Largest distance from a predicted grid position, as a fraction of the spacing.
    pub grid_tolerance: f64,
    /// Seeds tried (strongest candidates first) before giving up.
    pub max_seeds: usize,
    /// σ of the Gaussian the sub-pixel step works on, px; 0 for the raw image. Bilinear
    /// sampling of the raw, pixel-integrated edges biases `cornerSubPix` towards pixel
    /// boundaries (~0.07 px); a light blur keeps the image point-symmetric about the
    /// corner, where the iteration's fixed point is exact, and smooth enough to sample.
    pub subpix_blur_sigma_px: f64,
    /// Largest half side of the sub-pixel window, px; smaller where squares are small.
    pub subpix_half_window_px: usize,
    /// Sub-pixel iterations allowed.
    pub subpix_max_iterations: usize,
    /// Sub-pixel iteration stops when the corner moves less than this, px.
    pub subpix_epsilon_px: f64,
}

impl Default for CornerParams {
    fn default() -> Self {
        Self {
            blur_sigma_px: 1.5,
            min_response_fraction: 0.02,
            nms_radius_px: 3,
            ring_radius_px: 4.0,
            min_ring_amplitude_dn: 12.0,
            min_harmonic_ratio: 2.0,
            grid_tolerance: 0.35,
            max_seeds: 24,
            subpix_blur_sigma_px: 1.0,
            subpix_half_window_px: 6,
            subpix_max_iterations: 40,
            subpix_epsilon_px: 1e-4,
        }
    }
}

/// A float image with clamped bilinear sampling.
struct Img {
    w: usize,
    h: usize,
    px: Vec<f32>,
}

impl Img {
    fn at(&self, x: usize, y: usize) -> f32 {
        self.px.get(y * self.w + x).copied().unwrap_or(0.0)
    }
    /// Bilinear sample at (u, v), clamped to the image.
    fn sample(&self, u: f64, v: f64) -> f64 {
        let maxu = (self.w - 1) as f64;
        let maxv = (self.h - 1) as f64;
        let u = u.clamp(0.0, maxu);
        let v = v.clamp(0.0, maxv);
        let (u0, v0) = (u.floor(), v.floor());
        let (fu, fv) = (u - u0, v - v0);
        let (x0, y0) = (u0 as usize, v0 as usize);
        let x1 = (x0 + 1).min(self.w - 1);
        let y1 = (y0 + 1).min(self.h - 1);
        let a = f64::from(self.at(x0, y0));
        let b = f64::from(self.at(x1, y0));
        let c = f64::from(self.at(x0, y1));
        let d = f64::from(self.at(x1, y1));
        (a * (1.0 - fu) + b * fu) * (1.0 - fv) + (c * (1.0 - fu) + d * fu) * fv
    }
}

/// Separable Gaussian blur with clamped borders.
fn blur(src: &Img, sigma: f64) -> Img {
    let r = (3.0 * sigma).ceil().max(1.0) as isize;
    let k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let sum: f32 = k.iter().sum();
    let k: Vec<f32> = k.iter().map(|v| v / sum).collect();
    let (w, h) = (src.w, src.h);
    let clampi = |i: isize, n: usize| i.clamp(0, n as isize - 1) as usize;
    let mut tmp = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut acc = 0.0;
            for (o, kv) in (-r..=r).zip(&k) {
                acc += kv * src.at(clampi(x as isize + o, w), y);
            }
            tmp[y * w + x] = acc;
        }
    }
    let tmp = Img { w, h, px: tmp };
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut acc = 0.0;
            for (o, kv) in (-r..=r).zip(&k) {
                acc += kv * tmp.at(x, clampi(y as isize + o, h));
            }
            out[y * w + x] = acc;
        }
    }
    Img { w, h, px: out }
}

/// A candidate corner.
#[derive(Clone, Copy, Debug)]
struct Cand {
    u: f64,
    v: f64,
    response: f64,
}

/// Saddle response `Ixy² − Ixx Iyy` of the smoothed image, non-maximum suppressed.
fn saddle_candidates(s: &Img, p: &CornerParams) -> Vec<Cand> {
    let (w, h) = (s.w, s.h);
    let mut resp = vec![0.0f32; w * h];
    let mut max_r = 0.0f32;
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let c = s.at(x, y);
            let ixx = s.at(x + 1, y) + s.at(x - 1, y) - 2.0 * c;
            let iyy = s.at(x, y + 1) + s.at(x, y - 1) - 2.0 * c;
            let ixy = 0.25
                * (s.at(x + 1, y + 1) - s.at(x - 1, y + 1) - s.at(x + 1, y - 1)
                    + s.at(x - 1, y - 1));
            let r = ixy * ixy - ixx * iyy;
            if r > 0.0 {
                resp[y * w + x] = r;
                max_r = max_r.max(r);
            }
        }
    }
    if max_r <= 0.0 {
        return Vec::new();
    }
    let thr = (p.min_response_fraction as f32) * max_r;
    let n = p.nms_radius_px.max(1);
    let at = |x: usize, y: usize| resp.get(y * w + x).copied().unwrap_or(0.0);
    let mut out = Vec::new();
    for y in n..h.saturating_sub(n) {
        for x in n..w.saturating_sub(n) {
            let r = at(x, y);
            if r < thr {
                continue;
            }
            let mut is_max = true;
            'win: for yy in y - n..=y + n {
                for xx in x - n..=x + n {
                    let q = at(xx, yy);
                    // Ties broken by position so a plateau yields one candidate.
                    if q > r || (q == r && (yy, xx) < (y, x)) {
                        is_max = false;
                        break 'win;
                    }
                }
            }
            if is_max {
                // Parabolic sub-pixel offset of the response peak (for the ring test).
                let dx = parabola(at(x - 1, y), r, at(x + 1, y));
                let dy = parabola(at(x, y - 1), r, at(x, y + 1));
                out.push(Cand {
                    u: x as f64 + dx,
                    v: y as f64 + dy,
                    response: f64::from(r),
                });
            }
        }
    }
    out
}

/// Vertex offset of a parabola through (−1, a), (0, b), (1, c), clamped to ±0.5.
fn parabola(a: f32, b: f32, c: f32) -> f64 {
    let den = f64::from(a) - 2.0 * f64::from(b) + f64::from(c);
    if den.abs() < 1e-12 {
        0.0
    } else {
        (0.5 * (f64::from(a) - f64::from(c)) / den).clamp(-0.5, 0.5)
    }
}

/// Ring samples for the X-junction test.
const RING_SAMPLES: usize = 16;

/// Whether a candidate looks like an X-junction on a ring of the smoothed image.
fn is_x_junction(s: &Img, c: &Cand, p: &CornerParams) -> bool {
    let (mut c1r, mut c1i, mut c2r, mut c2i) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..RING_SAMPLES {
        let th = std::f64::consts::TAU * k as f64 / RING_SAMPLES as f64;
        let val = s.sample(
            c.u + p.ring_radius_px * th.cos(),
            c.v + p.ring_radius_px * th.sin(),
        );
        c1r += val * th.cos();
        c1i += val * th.sin();
        c2r += val * (2.0 * th).cos();
        c2i += val * (2.0 * th).sin();
    }
    let n = RING_SAMPLES as f64;
    let a1 = 2.0 * (c1r * c1r + c1i * c1i).sqrt() / n;
    let a2 = 2.0 * (c2r * c2r + c2i * c2i).sqrt() / n;
    a2 >= p.min_ring_amplitude_dn && a2 >= p.min_harmonic_ratio * a1
}

type Cell = (i32, i32);

/// The candidates, and the smoothed image the edge test samples.
struct Field<'a> {
    /// X-junctions (passed the ring test), strongest first.
    strong: &'a [Cand],
    /// All saddle points (the fallback where no X-junction lies).
    weak: &'a [Cand],
    smooth: &'a Img,
    params: &'a CornerParams,
}

/// A grid node: the candidate list (`true`: strong) and index.
type Node = (bool, usize);

/// Where along a link the edge test samples it, as fractions of the link.
const EDGE_SAMPLES: [f64; 3] = [0.3, 0.5, 0.7];

impl Field<'_> {
    fn cand(&self, n: Node) -> Option<Cand> {
        if n.0 {
            self.strong.get(n.1).copied()
        } else {
            self.weak.get(n.1).copied()
        }
    }

    /// The signed contrast across the link `a → b` (left side minus right side, DN) if
    /// it is a square's side: the same sign and at least the minimum contrast at every
    /// sample, with the weakest below 3x the strongest; `None` otherwise.
    fn edge(&self, a: (f64, f64), b: (f64, f64)) -> Option<f64> {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 2.0 {
            return None;
        }
        /// The perpendicular offset of the samples, as a fraction of the link.
        const OFFSET_FRACTION: f64 = 0.2;
        let off = (OFFSET_FRACTION * len).clamp(1.5, 8.0);
        let (nx, ny) = (-dy / len * off, dx / len * off);
        let mut lo = f64::INFINITY;
        let mut hi = 0.0f64;
        let mut sign = 0.0;
        for f in EDGE_SAMPLES {
            let (px, py) = (a.0 + f * dx, a.1 + f * dy);
            let d = self.smooth.sample(px + nx, py + ny) - self.smooth.sample(px - nx, py - ny);
            if sign == 0.0 {
                sign = d.signum();
            }
            if d * sign <= 0.0 {
                return None;
            }
            lo = lo.min(d.abs());
            hi = hi.max(d.abs());
        }
        /// The weakest sample's contrast at least this fraction of the strongest's.
        const MIN_EVENNESS: f64 = 1.0 / 3.0;
        (lo >= self.params.min_ring_amplitude_dn && lo >= MIN_EVENNESS * hi).then_some(sign * lo)
    }

    /// Whether the grid line `from → at` (an edge of sign `sign`) goes on past `at` as a
    /// square's side of the opposite sign: true at an inner corner, false where the line
    /// meets the board's outline (a T-junction with the white margin, which is a saddle
    /// point too, but no corner of the board).
    fn continues(&self, from: (f64, f64), at: (f64, f64), sign: f64) -> bool {
        let beyond = (2.0 * at.0 - from.0, 2.0 * at.1 - from.1);
        self.edge(at, beyond).is_some_and(|s| s * sign < 0.0)
    }

    /// The nearest unused candidate within `radius` of `q` whose link from `from` is an
    /// edge of sign `sign` (any when `None`): X-junctions first, then saddle points (whose
    /// line must also go on past them, [`Field::continues`]).
    fn find(
        &self,
        used: &Used,
        q: (f64, f64),
        radius: f64,
        from: (f64, f64),
        sign: Option<f64>,
    ) -> Option<(Node, f64)> {
        for (strong, list) in [(true, self.strong), (false, self.weak)] {
            let mut order: Vec<(f64, usize)> = list
                .iter()
                .enumerate()
                .filter(|(i, _)| !used.contains((strong, *i)))
                .map(|(i, c)| ((c.u - q.0).powi(2) + (c.v - q.1).powi(2), i))
                .filter(|(d2, _)| *d2 <= radius * radius)
                .collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (_, i) in order {
                let Some(c) = list.get(i) else { continue };
                if let Some(s) = self.edge(from, (c.u, c.v))
                    && sign.is_none_or(|want| want * s > 0.0)
                    && (strong || self.continues(from, (c.u, c.v), s))
                {
                    return Some(((strong, i), s));
                }
            }
        }
        None
    }
}

/// Candidates already in the grid.
struct Used {
    strong: Vec<bool>,
    weak: Vec<bool>,
}

impl Used {
    fn contains(&self, n: Node) -> bool {
        let v = if n.0 { &self.strong } else { &self.weak };
        v.get(n.1).copied().unwrap_or(true)
    }
    fn insert(&mut self, f: &Field, n: Node) {
        let v = if n.0 {
            &mut self.strong
        } else {
            &mut self.weak
        };
        if let Some(u) = v.get_mut(n.1) {
            *u = true;
        }
        // A strong candidate is also a saddle point: mark its twin in the weak list.
        if let (true, Some(c)) = (n.0, f.cand(n)) {
            for (w, cw) in self.weak.iter_mut().zip(f.weak) {
                if (cw.u - c.u).abs() < 1.0 && (cw.v - c.v).abs() < 1.0 {
                    *w = true;
                }
            }
        }
    }
}

/// A grown grid: each cell's candidate, and each link's edge sign (for alternation).
#[derive(Default)]
struct Grid {
    nodes: HashMap<Cell, Node>,
    pos: HashMap<Cell, (f64, f64)>,
}

impl Grid {
    fn len(&self) -> usize {
        self.nodes.len()
    }
    fn at(&self, c: Cell) -> Option<(f64, f64)> {
        self.pos.get(&c).copied()
    }
    fn add(&mut self, f: &Field, used: &mut Used, cell: Cell, n: Node) {
        if let Some(c) = f.cand(n) {
            self.nodes.insert(cell, n);
            self.pos.insert(cell, (c.u, c.v));
            used.insert(f, n);
        }
    }
}

/// The sign the link `cell → cell + d` must have: opposite to the link before it on the
/// same grid line (`cell − d → cell`), when that exists.
fn expected_sign(f: &Field, g: &Grid, cell: Cell, d: Cell) -> Option<f64> {
    let prev = g.at((cell.0 - d.0, cell.1 - d.1))?;
    let here = g.at(cell)?;
    f.edge(prev, here).map(|s| -s.signum())
}

/// Grows a grid from the strong candidate `seed`.
fn grow(f: &Field, seed: usize, limit: i32) -> Grid {
    let mut g = Grid::default();
    let mut used = Used {
        strong: vec![false; f.strong.len()],
        weak: vec![false; f.weak.len()],
    };
    let Some(s) = f.strong.get(seed).copied() else {
        return g;
    };
    let sp = (s.u, s.v);
    // The seed's neighbours: the nearest strong candidates linked to it by an edge.
    let mut order: Vec<(f64, usize)> = f
        .strong
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != seed)
        .map(|(i, c)| ((c.u - s.u).powi(2) + (c.v - s.v).powi(2), i))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let linked = |i: usize| {
        f.strong
            .get(i)
            .is_some_and(|c| f.edge(sp, (c.u, c.v)).is_some())
    };
    /// Neighbours looked at for the seed's first link.
    const FIRST_LINKS: usize = 6;
    let Some(&(d1sq, n1)) = order.iter().take(FIRST_LINKS).find(|(_, i)| linked(*i)) else {
        return g;
    };
    let Some(c1) = f.strong.get(n1).copied() else {
        return g;
    };
    let e1 = ((c1.u - s.u), (c1.v - s.v));
    /// |cos| of the angle between the seed's two grid directions, at most.
    const MAX_COS: f64 = 0.6;
    /// The second neighbour may be at most this much farther than the first.
    const MAX_RATIO: f64 = 3.0;
    let n2 = order.iter().find(|(d2, i)| {
        *i != n1
            && f.strong.get(*i).is_some_and(|c| {
                let e2 = (c.u - s.u, c.v - s.v);
                let cos = (e1.0 * e2.0 + e1.1 * e2.1) / (d1sq.sqrt() * d2.sqrt());
                cos.abs() < MAX_COS && *d2 <= MAX_RATIO * MAX_RATIO * d1sq
            })
            && linked(*i)
    });
    let Some(&(_, n2)) = n2 else {
        return g;
    };
    for (cell, i) in [((0, 0), seed), ((1, 0), n1), ((0, 1), n2)] {
        g.add(f, &mut used, cell, (true, i));
    }
    let dirs = [(1, 0), (-1, 0), (0, 1), (0, -1)];
    loop {
        let mut added = false;
        // In a fixed order, so that the grid does not depend on the map's hashing.
        let mut cells: Vec<Cell> = g.nodes.keys().copied().collect();
        cells.sort_unstable();
        for cell in cells {
            for d in dirs {
                let next = (cell.0 + d.0, cell.1 + d.1);
                if g.nodes.contains_key(&next) || next.0.abs() > limit || next.1.abs() > limit {
                    continue;
                }
                let Some((q, step)) = predict(&g, cell, d) else {
                    continue;
                };
                let Some(pc) = g.at(cell) else { continue };
                let sign = expected_sign(f, &g, cell, d);
                if let Some((n, _)) = f.find(&used, q, f.params.grid_tolerance * step, pc, sign) {
                    g.add(f, &mut used, next, n);
                    added = true;
                }
            }
        }
        if !added {
            break;
        }
    }
    g
}

/// The predicted position of `cell + d` and the local spacing, by linear extrapolation
/// along the line (`2 p(cell) − p(cell − d)`) or, without a cell behind, from a
/// neighbouring line (`p(cell) + p(side + d) − p(side)`).
fn predict(g: &Grid, cell: Cell, d: Cell) -> Option<((f64, f64), f64)> {
    let pc = g.at(cell)?;
    let dist = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    if let Some(pb) = g.at((cell.0 - d.0, cell.1 - d.1)) {
        return Some(((2.0 * pc.0 - pb.0, 2.0 * pc.1 - pb.1), dist(pc, pb)));
    }
    for o in [(d.1, d.0), (-d.1, -d.0)] {
        let side = (cell.0 + o.0, cell.1 + o.1);
        let side_next = (side.0 + d.0, side.1 + d.1);
        if let (Some(a), Some(b)) = (g.at(side), g.at(side_next)) {
            return Some(((pc.0 + b.0 - a.0, pc.1 + b.1 - a.1), dist(a, b)));
        }
    }
    None
}

/// Whether the grid runs into the image's border: some cell's next neighbour outward
/// (where the grid has none) is predicted outside the image, or within a quarter of the
/// spacing of its edge.
fn runs_off_image(g: &Grid, w: usize, h: usize) -> bool {
    let dirs = [(1, 0), (-1, 0), (0, 1), (0, -1)];
    g.nodes.keys().any(|&cell| {
        dirs.iter().any(|&d| {
            let next = (cell.0 + d.0, cell.1 + d.1);
            !g.nodes.contains_key(&next)
                && predict(g, cell, d).is_some_and(|(q, step)| {
                    let m = 0.25 * step;
                    q.0 < m || q.1 < m || q.0 > w as f64 - 1.0 - m || q.1 > h as f64 - 1.0 - m
                })
        })
    })
}

/// Finds the inner corners of `board` in a grey image (row-major, `width * height`
/// pixels), to sub-pixel accuracy, ordered like [`Board::object_points`].
///
/// Pixel coordinates follow OpenCV: the centre of pixel (i, j) is (u, v) = (i, j).
pub fn find_corners(
    image: &[u8],
    width: usize,
    height: usize,
    board: &Board,
    params: &CornerParams,
) -> Result<Vec<[f64; 2]>, CalibError> {
    board.validate()?;
    let expected = width.saturating_mul(height);
    if image.len() != expected || width < 8 || height < 8 {
        return Err(CalibError::ImageSize {
            width,
            height,
            expected,
            actual: image.len(),
        });
    }
    let raw = Img {
        w: width,
        h: height,
        px: image.iter().map(|&v| f32::from(v)).collect(),
    };
    let smooth = blur(&raw, params.blur_sigma_px);
    let mut weak = saddle_candidates(&smooth, params);
    weak.sort_by(|a, b| b.response.total_cmp(&a.response));
    let strong: Vec<Cand> = weak
        .iter()
        .filter(|c| is_x_junction(&smooth, c, params))
        .copied()
        .collect();
    let field = Field {
        strong: &strong,
        weak: &weak,
        smooth: &smooth,
        params,
    };
    let (nx, ny) = board.inner();
    let need = nx * ny;
    let limit = (nx.max(ny) + 2) as i32;
    let mut best: Option<Grid> = None;
    for seed in 0..params.max_seeds.min(strong.len()) {
        let grid = grow(&field, seed, limit);
        if grid.len() >= need
            && let Some(window) = board_window(&field, &grid, nx, ny)
            && let Some(pts) = label(&window, &smooth, nx, ny)
        {
            let fine = if params.subpix_blur_sigma_px > 0.0 {
                blur(&raw, params.subpix_blur_sigma_px)
            } else {
                raw
            };
            let hw = local_half_window(&pts, nx, ny, params);
            return Ok(pts
                .iter()
                .map(|&(u, v)| subpix(&fine, u, v, hw, params))
                .collect());
        }
        if best.as_ref().is_none_or(|b| grid.len() > b.len()) {
            best = Some(grid);
        }
    }
    let found = best.as_ref().map_or(0, Grid::len);
    /// A partial grid this large (of the board's corners) that runs off the image is
    /// taken as the board cut by the image's edge.
    const CUT_MIN_SHARE: f64 = 0.25;
    match best {
        Some(g)
            if found < need
                && found as f64 >= CUT_MIN_SHARE * need as f64
                && runs_off_image(&g, width, height) =>
        {
            Err(CalibError::BoardCutByEdge {
                found,
                expected: need,
            })
        }
        _ => Err(CalibError::PatternNotFound {
            found,
            expected: need,
        }),
    }
}

/// The `nx` x `ny` block of a grown grid (either way round) that is the board: every
/// cell present, the grid not going on through X-junctions past any of its sides, the
/// most X-junctions, then the strongest saddle responses. On a real
/// photograph the grid may run on past the board's outline (onto the margin's edge, or
/// a dark surround's corners), so the grid can be larger than the board.
fn board_window(f: &Field, g: &Grid, nx: usize, ny: usize) -> Option<Grid> {
    let (mut i0, mut i1, mut j0, mut j1) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
    for c in g.nodes.keys() {
        (i0, i1, j0, j1) = (i0.min(c.0), i1.max(c.0), j0.min(c.1), j1.max(c.1));
    }
    /// A full block: its score (X-junctions, summed response), corner cell and size.
    struct Block {
        score: (usize, f64),
        at: Cell,
        size: Cell,
    }
    let mut best: Option<Block> = None;
    for (wx, wy) in [(nx as i32, ny as i32), (ny as i32, nx as i32)] {
        for i in i0..=(i1 - wx + 1) {
            for j in j0..=(j1 - wy + 1) {
                let mut score = (0usize, 0.0f64);
                let mut full = true;
                'cells: for di in 0..wx {
                    for dj in 0..wy {
                        let Some(&n) = g.nodes.get(&(i + di, j + dj)) else {
                            full = false;
                            break 'cells;
                        };
                        score.0 += usize::from(n.0);
                        score.1 += f.cand(n).map_or(0.0, |c| c.response);
                    }
                }
                // A side of the block along which the grid goes on through X-junctions
                // (more than half of the cells just outside it) means the board is
                // larger than asked for: a 7 x 5 block of a 9 x 6 board is no 7 x 5 board.
                let strong = |a: i32, b: i32| g.nodes.get(&(a, b)).is_some_and(|n| n.0);
                let beyond = |cells: &mut dyn Iterator<Item = Cell>, len: i32| {
                    2 * cells.filter(|&(a, b)| strong(a, b)).count() as i32 > len
                };
                let bordered = beyond(&mut (i..i + wx).map(|a| (a, j - 1)), wx)
                    || beyond(&mut (i..i + wx).map(|a| (a, j + wy)), wx)
                    || beyond(&mut (j..j + wy).map(|b| (i - 1, b)), wy)
                    || beyond(&mut (j..j + wy).map(|b| (i + wx, b)), wy);
                if full
                    && !bordered
                    && best.as_ref().is_none_or(|b| {
                        score.0 > b.score.0 || (score.0 == b.score.0 && score.1 > b.score.1)
                    })
                {
                    best = Some(Block {
                        score,
                        at: (i, j),
                        size: (wx, wy),
                    });
                }
            }
        }
    }
    let Block {
        at: (i, j),
        size: (wx, wy),
        ..
    } = best?;
    let mut w = Grid::default();
    for di in 0..wx {
        for dj in 0..wy {
            let c = (i + di, j + dj);
            if let (Some(&n), Some(&p)) = (g.nodes.get(&c), g.pos.get(&c)) {
                w.nodes.insert(c, n);
                w.pos.insert(c, p);
            }
        }
    }
    Some(w)
}

/// Labels a complete grid as the board's row-major corners; `None` if its shape is not
/// the board's.
fn label(grid: &Grid, smooth: &Img, nx: usize, ny: usize) -> Option<Vec<(f64, f64)>> {
    let (i0, i1) = grid
        .pos
        .keys()
        .fold((i32::MAX, i32::MIN), |(a, b), c| (a.min(c.0), b.max(c.0)));
    let (j0, j1) = grid
        .pos
        .keys()
        .fold((i32::MAX, i32::MIN), |(a, b), c| (a.min(c.1), b.max(c.1)));
    let ni = (i1 - i0 + 1) as usize;
    let nj = (j1 - j0 + 1) as usize;
    let at = |i: i32, j: i32| -> Option<(f64, f64)> { grid.at((i + i0, j + j0)) };
    let mut best: Option<(f64, Vec<(f64, f64)>)> = None;
    // The 8 symmetries of the index grid: swap axes, flip either.
    for swap in [false, true] {
        let (bi, bj) = if swap { (nj, ni) } else { (ni, nj) };
        if (bi, bj) != (nx, ny) {
            continue;
        }
        for flip_x in [false, true] {
            for flip_y in [false, true] {
                let map = |x: usize, y: usize| -> Option<(f64, f64)> {
                    let xx = if flip_x { nx - 1 - x } else { x };
                    let yy = if flip_y { ny - 1 - y } else { y };
                    let (i, j) = if swap { (yy, xx) } else { (xx, yy) };
                    at(i as i32, j as i32)
                };
                let mut pts = Vec::with_capacity(nx * ny);
                for y in 0..ny {
                    for x in 0..nx {
                        pts.push(map(x, y)?);
                    }
                }
                let p00 = *pts.first()?;
                let p10 = *pts.get(1)?;
                let p01 = *pts.get(nx)?;
                let p11 = *pts.get(nx + 1)?;
                let cross = (p10.0 - p00.0) * (p01.1 - p00.1) - (p10.1 - p00.1) * (p01.0 - p00.0);
                if cross <= 0.0 {
                    continue;
                }
                // Centre of square (0, 0): half a diagonal beyond corner 0.
                let dark =
                    smooth.sample(p00.0 + 0.5 * (p00.0 - p11.0), p00.1 + 0.5 * (p00.1 - p11.1));
                if best.as_ref().is_none_or(|(b, _)| dark < *b) {
                    best = Some((dark, pts));
                }
            }
        }
    }
    best.map(|(_, p)| p)
}

/// Half window of the sub-pixel step: a third of the smallest spacing to a neighbour,
/// so the window holds only the corner's own two edges.
fn local_half_window(pts: &[(f64, f64)], nx: usize, ny: usize, p: &CornerParams) -> usize {
    /// Fraction of the corner spacing the half window may span.
    const WINDOW_FRACTION: f64 = 0.35;
    /// Smallest useful half window, px.
    const MIN_HALF_WINDOW: usize = 2;
    let mut min_d = f64::INFINITY;
    for y in 0..ny {
        for x in 0..nx {
            let k = y * nx + x;
            let Some(a) = pts.get(k) else { continue };
            for n in [
                (x + 1 < nx).then_some(k + 1),
                (y + 1 < ny).then_some(k + nx),
            ]
            .into_iter()
            .flatten()
            {
                if let Some(b) = pts.get(n) {
                    min_d = min_d.min(((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt());
                }
            }
        }
    }
    let w = (WINDOW_FRACTION * min_d).floor();
    if w.is_finite() {
        (w as usize).clamp(
            MIN_HALF_WINDOW,
            p.subpix_half_window_px.max(MIN_HALF_WINDOW),
        )
    } else {
        MIN_HALF_WINDOW
    }
}

/// OpenCV's `cornerSubPix` iteration around `(u, v)` with half window `hw`.
fn subpix(img: &Img, u: f64, v: f64, hw: usize, p: &CornerParams) -> [f64; 2] {
    let hw_f = hw as f64;
    let (mut qu, mut qv) = (u, v);
    for _ in 0..p.subpix_max_iterations {
        let (mut a, mut b, mut c, mut bu, mut bv) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for dy in -(hw as i64)..=hw as i64 {
            for dx in -(hw as i64)..=hw as i64 {
                let (fx, fy) = (dx as f64, dy as f64);
                // Gaussian weight, σ = hw / √2 as in OpenCV's mask exp(−x²) on [−1, 1].
                let wgt = (-(fx * fx + fy * fy) / (hw_f * hw_f)).exp();
                let (pu, pv) = (qu + fx, qv + fy);
                let gx = 0.5 * (img.sample(pu + 1.0, pv) - img.sample(pu - 1.0, pv));
                let gy = 0.5 * (img.sample(pu, pv + 1.0) - img.sample(pu, pv - 1.0));
                let (gxx, gxy, gyy) = (wgt * gx * gx, wgt * gx * gy, wgt * gy * gy);
                a += gxx;
                b += gxy;
                c += gyy;
                bu += gxx * pu + gxy * pv;
                bv += gxy * pu + gyy * pv;
            }
        }
        let det = a * c - b * b;
        let conditioned = det.abs() > 1e-9 * (a * c).abs().max(1e-30);
        if !conditioned {
            break;
        }
        let nu = (c * bu - b * bv) / det;
        let nv = (a * bv - b * bu) / det;
        let moved = ((nu - qu).powi(2) + (nv - qv).powi(2)).sqrt();
        qu = nu;
        qv = nv;
        if moved < p.subpix_epsilon_px {
            break;
        }
    }
    // A corner that wandered off its window is not trusted: keep the pixel estimate.
    if (qu - u).abs() > hw_f || (qv - v).abs() > hw_f || !qu.is_finite() || !qv.is_finite() {
        [u, v]
    } else {
        [qu, qv]
    }
}
