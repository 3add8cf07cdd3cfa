//! Zhang's method: a homography per view (normalised DLT), the closed-form intrinsics
//! (square pixels, zero skew), the per-view board poses, then a Levenberg–Marquardt
//! refinement of everything on the reprojection error.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};

use super::CalibError;
use super::lm::{self, LmSettings, Problem};
use super::model::{self, Extrinsics, I_CX, I_CY, I_FX, I_FY, IntrVec, LensKind, N_INTR, coeff};

/// Minimum correspondences of a homography.
const MIN_POINTS: usize = 4;

/// Similarity that moves points' centroid to 0 and their mean distance to √2 (Hartley).
fn normalizer(pts: &[[f64; 2]]) -> Result<Matrix3<f64>, CalibError> {
    let n = pts.len() as f64;
    let (sx, sy) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let (mx, my) = (sx / n, sy / n);
    let mean_d = pts
        .iter()
        .map(|p| ((p[0] - mx).powi(2) + (p[1] - my).powi(2)).sqrt())
        .sum::<f64>()
        / n;
    if !(mean_d.is_finite() && mean_d > 0.0) {
        return Err(CalibError::Degenerate {
            what: "homography: all points coincide",
        });
    }
    let s = std::f64::consts::SQRT_2 / mean_d;
    Ok(Matrix3::new(
        s,
        0.0,
        -s * mx,
        0.0,
        s,
        -s * my,
        0.0,
        0.0,
        1.0,
    ))
}

fn apply(h: &Matrix3<f64>, p: [f64; 2]) -> [f64; 2] {
    let q = h * Vector3::new(p[0], p[1], 1.0);
    [q.x / q.z, q.y / q.z]
}

/// The homography `H` with `dst ~ H src`, by the normalised DLT, scaled to `‖H‖ = 1`.
pub fn homography(src: &[[f64; 2]], dst: &[[f64; 2]]) -> Result<Matrix3<f64>, CalibError> {
    if src.len() != dst.len() || src.len() < MIN_POINTS {
        return Err(CalibError::Degenerate {
            what: "homography: needs at least 4 point pairs",
        });
    }
    let ts = normalizer(src)?;
    let td = normalizer(dst)?;
    let mut a = DMatrix::zeros(2 * src.len(), 9);
    for (k, (s, d)) in src.iter().zip(dst).enumerate() {
        let [x, y] = apply(&ts, *s);
        let [u, v] = apply(&td, *d);
        let r0 = [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u];
        let r1 = [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v];
        for c in 0..9 {
            a[(2 * k, c)] = r0[c];
            a[(2 * k + 1, c)] = r1[c];
        }
    }
    let h = smallest_right_singular_vector(a).ok_or(CalibError::Degenerate {
        what: "homography: SVD failed",
    })?;
    let hn = Matrix3::from_row_slice(h.as_slice());
    let td_inv = td.try_inverse().ok_or(CalibError::Degenerate {
        what: "homography: singular normaliser",
    })?;
    let hm = td_inv * hn * ts;
    let norm = hm.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(CalibError::Degenerate {
            what: "homography: zero solution",
        });
    }
    Ok(hm / norm)
}

/// Right singular vector of the smallest singular value (the null vector of `a`).
fn smallest_right_singular_vector(a: DMatrix<f64>) -> Option<DVector<f64>> {
    // Through AᵀA (n x n, n ≤ 9): the eigenvector of the smallest eigenvalue. The
    // normalisation above keeps AᵀA well conditioned.
    let ata = a.transpose() * &a;
    let eig = ata.symmetric_eigen();
    let (imin, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))?;
    Some(eig.eigenvectors.column(imin).into_owned())
}

/// Zhang's closed form with square pixels and zero skew: `(f_px, cx, cy)` from the
/// views' homographies (board plane, metres → pixels).
///
/// `B = K⁻ᵀK⁻¹ ∝ [[1, 0, −cx], [0, 1, −cy], [−cx, −cy, cx² + cy² + f²]]`, and each view
/// gives `h1ᵀBh2 = 0`, `h1ᵀBh1 = h2ᵀBh2`. Pixels are first centred on `centre` and
/// scaled by `scale_px` for conditioning. With fewer than 2 views, or if the principal
/// point comes out implausible (outside the sensor), the principal point is fixed at
/// `centre` and only `f` is solved for.
pub fn closed_form_intrinsics(
    homographies: &[Matrix3<f64>],
    centre: [f64; 2],
    scale_px: f64,
    sensor_px: [f64; 2],
) -> Result<(f64, f64, f64), CalibError> {
    if homographies.is_empty() {
        return Err(CalibError::TooFewViews {
            what: "Zhang's closed form",
            required: 1,
            actual: 0,
        });
    }
    let n = Matrix3::new(
        1.0 / scale_px,
        0.0,
        -centre[0] / scale_px,
        0.0,
        1.0 / scale_px,
        -centre[1] / scale_px,
        0.0,
        0.0,
        1.0,
    );
    // Constraint rows v_ij for b = (B11, B13, B23, B33).
    let v = |h: &Matrix3<f64>, i: usize, j: usize| -> [f64; 4] {
        [
            h[(0, i)] * h[(0, j)] + h[(1, i)] * h[(1, j)],
            h[(0, i)] * h[(2, j)] + h[(2, i)] * h[(0, j)],
            h[(1, i)] * h[(2, j)] + h[(2, i)] * h[(1, j)],
            h[(2, i)] * h[(2, j)],
        ]
    };
    let mut rows: Vec<[f64; 4]> = Vec::with_capacity(2 * homographies.len());
    for h in homographies {
        let hn = n * h;
        let hn = hn / hn.norm();
        rows.push(v(&hn, 0, 1));
        let a = v(&hn, 0, 0);
        let b = v(&hn, 1, 1);
        rows.push([a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]);
    }
    let full = if homographies.len() >= 2 {
        let mut m = DMatrix::zeros(rows.len(), 4);
        for (r, row) in rows.iter().enumerate() {
            for c in 0..4 {
                m[(r, c)] = row[c];
            }
        }
        smallest_right_singular_vector(m).and_then(|b| {
            let b = if b[0] < 0.0 { -b } else { b };
            if b[0] <= 0.0 {
                return None;
            }
            let cx = -b[1] / b[0];
            let cy = -b[2] / b[0];
            let f2 = b[3] / b[0] - cx * cx - cy * cy;
            let (u, w) = (cx * scale_px + centre[0], cy * scale_px + centre[1]);
            let inside = u > 0.0 && u < sensor_px[0] && w > 0.0 && w < sensor_px[1];
            (f2 > 0.0 && inside).then(|| (f2.sqrt() * scale_px, u, w))
        })
    } else {
        None
    };
    if let Some(k) = full {
        return Ok(k);
    }
    // Principal point at the centre: b = (1, 0, 0, f²) up to scale; least squares in f².
    let (num, den) = rows.iter().fold((0.0, 0.0), |(nu, de), r| {
        (nu - r[0] * r[3], de + r[3] * r[3])
    });
    let f2 = if den > 0.0 { num / den } else { -1.0 };
    if !(f2.is_finite() && f2 > 0.0) {
        return Err(CalibError::Degenerate {
            what: "Zhang's closed form: views too close to parallel to the sensor",
        });
    }
    Ok((f2.sqrt() * scale_px, centre[0], centre[1]))
}

/// The board's pose in the camera frame from its homography and `K` (no distortion).
pub fn extrinsics_from_homography(
    h: &Matrix3<f64>,
    f_px: f64,
    cx: f64,
    cy: f64,
) -> Result<Extrinsics, CalibError> {
    let k_inv = Matrix3::new(
        1.0 / f_px,
        0.0,
        -cx / f_px,
        0.0,
        1.0 / f_px,
        -cy / f_px,
        0.0,
        0.0,
        1.0,
    );
    let m = k_inv * h;
    let (c1, c2, c3) = (m.column(0), m.column(1), m.column(2));
    let scale = 0.5 * (c1.norm() + c2.norm());
    if !(scale.is_finite() && scale > 0.0) {
        return Err(CalibError::Degenerate {
            what: "board pose: degenerate homography",
        });
    }
    // The board is in front of the camera: t.z > 0.
    let lambda = if c3[2] < 0.0 {
        -1.0 / scale
    } else {
        1.0 / scale
    };
    let r1 = c1 * lambda;
    let r2 = c2 * lambda;
    let r3 = r1.cross(&r2);
    let t = c3 * lambda;
    let rot = nearest_rotation(&Matrix3::from_columns(&[r1, r2, r3]))?;
    Ok(Extrinsics::new(&rot, &t))
}

/// The rotation nearest to `m` in the Frobenius norm (by SVD).
pub(crate) fn nearest_rotation(m: &Matrix3<f64>) -> Result<Rotation3<f64>, CalibError> {
    let svd = m.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Err(CalibError::Degenerate {
            what: "board pose: SVD failed",
        });
    };
    let d = (u * vt).determinant().signum();
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * vt;
    Ok(Rotation3::from_matrix_unchecked(r))
}

/// The lens model and which of its parameters the refinement fits (OpenCV's flags).
/// The default is the rendered procedure's: OpenCV's default model restricted to k1 and
/// k2 with fx = fy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineOptions {
    /// The lens model.
    pub model: LensKind,
    /// Fit the principal point (else keep the initial one).
    pub fit_principal_point: bool,
    /// Fit the distortion (k1, k2 and what the flags below add).
    pub fit_distortion: bool,
    /// Also fit the tangential p1, p2 of the pinhole models (off by default: with a
    /// narrow lens they trade off against the principal point (0.75 px of it at 0.05 px
    /// corner noise on camera A), and a modern lens's decentring is negligible; OpenCV's
    /// `CALIB_ZERO_TANGENT_DIST` when off).
    pub fit_tangential: bool,
    /// Also fit k3 (off by default: rarely needed for mild lenses, and it trades off
    /// against k1, k2 when corners do not reach the sensor's corners; OpenCV's
    /// `CALIB_FIX_K3` when off). The rational model's k4..k6 and the fisheye's k4 are
    /// fitted with the distortion.
    pub fit_k3: bool,
    /// Keep fx / fy at its initial ratio, 1 (OpenCV's `CALIB_FIX_ASPECT_RATIO`).
    pub fix_aspect: bool,
    /// Iterations allowed.
    pub max_iterations: usize,
}

impl Default for RefineOptions {
    fn default() -> Self {
        Self {
            model: LensKind::OpenCv,
            fit_principal_point: true,
            fit_distortion: true,
            fit_tangential: false,
            fit_k3: false,
            fix_aspect: true,
            max_iterations: 100,
        }
    }
}

impl RefineOptions {
    /// The intrinsic parameters fitted, in the parameter vector's order.
    fn free_intrinsics(&self) -> Vec<usize> {
        let mut v = vec![I_FX];
        if !self.fix_aspect {
            v.push(I_FY);
        }
        if self.fit_principal_point {
            v.extend([I_CX, I_CY]);
        }
        if !self.fit_distortion {
            return v;
        }
        v.extend([coeff::K1, coeff::K2]);
        match self.model {
            LensKind::OpenCv | LensKind::Rational => {
                if self.fit_tangential {
                    v.extend(coeff::P);
                }
                if self.fit_k3 {
                    v.push(coeff::K3);
                }
                if self.model == LensKind::Rational {
                    v.extend(coeff::K456);
                }
            }
            LensKind::Fisheye => {
                if self.fit_k3 {
                    v.push(coeff::FISHEYE_K3);
                }
                v.push(coeff::FISHEYE_K4);
            }
        }
        v
    }
}

/// A board's world pose, for a view whose board pose follows from the camera's.
#[derive(Clone, Copy, Debug)]
pub struct KnownBoard {
    /// Index of the view.
    pub view: usize,
    /// World-from-board rotation.
    pub world_from_board: Rotation3<f64>,
    /// Board origin in the world, metres.
    pub origin_m: Vector3<f64>,
}

/// The camera's world pose as the refinement holds it.
#[derive(Clone, Copy, Debug)]
pub struct CameraInWorld {
    /// Camera-from-world rotation.
    pub camera_from_world: Rotation3<f64>,
    /// Focal point in the world, metres.
    pub center_m: Vector3<f64>,
}

impl CameraInWorld {
    /// The pose in the camera frame of a board at a known world pose.
    pub fn board_in_camera(&self, k: &KnownBoard) -> (Rotation3<f64>, Vector3<f64>) {
        let r = self.camera_from_world * k.world_from_board;
        let t = self.camera_from_world * (k.origin_m - self.center_m);
        (r, t)
    }
}

/// Where a view's board pose comes from in the parameter vector.
#[derive(Clone, Copy, Debug)]
enum PoseSrc {
    /// Its own (rvec, t) at this offset.
    Free(usize),
    /// From the camera's world pose and the board's known world pose.
    World(KnownBoard),
}

/// The joint reprojection problem: free intrinsics, then (rvec, t) per free view, then
/// the camera's world pose (rvec of camera-from-world, focal point) if boards are known.
struct Joint<'a> {
    kind: LensKind,
    /// fy / fx while the aspect is fixed, else `None`.
    aspect: Option<f64>,
    object: &'a [[f64; 2]],
    views: &'a [Vec<[f64; 2]>],
    base: IntrVec,
    free: Vec<usize>,
    src: Vec<PoseSrc>,
    camera_offset: Option<usize>,
}

const POSE_PARAMS: usize = 6;

fn rt_at(p: &DVector<f64>, o: usize) -> (Rotation3<f64>, Vector3<f64>) {
    let r = Vector3::new(p[o], p[o + 1], p[o + 2]);
    let t = Vector3::new(p[o + 3], p[o + 4], p[o + 5]);
    (Rotation3::new(r), t)
}

impl Joint<'_> {
    fn intr(&self, p: &DVector<f64>) -> IntrVec {
        let mut k = self.base;
        for (slot, &idx) in self.free.iter().enumerate() {
            k[idx] = p[slot];
        }
        if let Some(a) = self.aspect {
            k[I_FY] = k[I_FX] * a;
        }
        k
    }
    fn camera(&self, p: &DVector<f64>) -> Option<CameraInWorld> {
        self.camera_offset.map(|o| {
            let (camera_from_world, center_m) = rt_at(p, o);
            CameraInWorld {
                camera_from_world,
                center_m,
            }
        })
    }
    fn pose(&self, p: &DVector<f64>, view: usize) -> (Rotation3<f64>, Vector3<f64>) {
        match self.src.get(view) {
            Some(PoseSrc::Free(o)) => rt_at(p, *o),
            Some(PoseSrc::World(k)) => match self.camera(p) {
                Some(c) => c.board_in_camera(k),
                None => (Rotation3::identity(), Vector3::zeros()),
            },
            None => (Rotation3::identity(), Vector3::zeros()),
        }
    }
    /// Residuals of one view into `out` (2 per corner).
    fn view_residuals(&self, k: &IntrVec, p: &DVector<f64>, view: usize, out: &mut [f64]) {
        let (rot, t) = self.pose(p, view);
        if let Some(obs) = self.views.get(view) {
            for ((o, m), r) in self.object.iter().zip(obs).zip(out.chunks_exact_mut(2)) {
                let q = model::project(self.kind, k, &rot, &t, *o);
                r[0] = q[0] - m[0];
                r[1] = q[1] - m[1];
            }
        }
    }
}

impl Problem for Joint<'_> {
    fn residual_count(&self) -> usize {
        2 * self.object.len() * self.views.len()
    }
    fn residuals(&self, p: &DVector<f64>, out: &mut DVector<f64>) {
        let k = self.intr(p);
        let per = 2 * self.object.len();
        for (v, chunk) in out.as_mut_slice().chunks_exact_mut(per).enumerate() {
            self.view_residuals(&k, p, v, chunk);
        }
    }
    /// Central differences, exploiting that a free view's pose moves only its own
    /// residuals.
    fn jacobian(&self, p: &DVector<f64>, jac: &mut DMatrix<f64>) {
        jac.fill(0.0);
        let per = 2 * self.object.len();
        let nf = self.free.len();
        let mut q = p.clone();
        let mut plus = DVector::zeros(self.residual_count());
        let mut minus = DVector::zeros(self.residual_count());
        let global: Vec<usize> = (0..nf)
            .chain(
                self.camera_offset
                    .into_iter()
                    .flat_map(|o| o..o + POSE_PARAMS),
            )
            .collect();
        for c in global {
            let h = lm::diff_step(p[c]);
            q[c] = p[c] + h;
            self.residuals(&q, &mut plus);
            q[c] = p[c] - h;
            self.residuals(&q, &mut minus);
            q[c] = p[c];
            jac.set_column(c, &((&plus - &minus) / (2.0 * h)));
        }
        let k = self.intr(p);
        let mut vp = vec![0.0; per];
        let mut vm = vec![0.0; per];
        for (v, src) in self.src.iter().enumerate() {
            let PoseSrc::Free(o) = *src else { continue };
            for c in o..o + POSE_PARAMS {
                let h = lm::diff_step(p[c]);
                q[c] = p[c] + h;
                self.view_residuals(&k, &q, v, &mut vp);
                q[c] = p[c] - h;
                self.view_residuals(&k, &q, v, &mut vm);
                q[c] = p[c];
                for (r, (a, b)) in vp.iter().zip(&vm).enumerate() {
                    jac[(per * v + r, c)] = (a - b) / (2.0 * h);
                }
            }
        }
    }
}

/// Result of [`refine`].
#[derive(Clone, Debug)]
pub struct Refined {
    /// `[fx, fy, cx, cy, coefficients...]` (px; the model's coefficients in OpenCV's
    /// order from index 4).
    pub intrinsics: IntrVec,
    /// The standard deviation of each intrinsic parameter, from the Jacobian at the
    /// solution (as OpenCV's `calibrateCameraExtended`); 0 for a fixed one, fy's that
    /// of fx while the aspect is fixed.
    pub intrinsics_sd: IntrVec,
    /// Board pose per view.
    pub extrinsics: Vec<Extrinsics>,
    /// The camera's world pose, if boards at known world poses were given.
    pub camera: Option<CameraInWorld>,
    /// Iterations used.
    pub iterations: usize,
}

/// Levenberg–Marquardt over the free intrinsics, every free view's board pose and, if
/// `known` is not empty, the camera's world pose (which fixes the board poses of the
/// `known` views), minimising the sum of squared reprojection errors (pixels).
///
/// `camera` is the initial world pose; it is needed when `known` is not empty.
pub fn refine(
    object: &[[f64; 2]],
    views: &[Vec<[f64; 2]>],
    intrinsics: IntrVec,
    extrinsics: &[Extrinsics],
    known: &[KnownBoard],
    camera: Option<CameraInWorld>,
    opts: &RefineOptions,
) -> Refined {
    let free = opts.free_intrinsics();
    let mut src = Vec::with_capacity(views.len());
    let mut next = free.len();
    for v in 0..views.len() {
        match known.iter().find(|k| k.view == v) {
            Some(k) if camera.is_some() => src.push(PoseSrc::World(*k)),
            _ => {
                src.push(PoseSrc::Free(next));
                next += POSE_PARAMS;
            }
        }
    }
    let camera_offset = camera.is_some().then_some(next);
    let mut p = DVector::zeros(next + if camera.is_some() { POSE_PARAMS } else { 0 });
    for (slot, &idx) in free.iter().enumerate() {
        p[slot] = intrinsics.get(idx).copied().unwrap_or(0.0);
    }
    for (s, e) in src.iter().zip(extrinsics) {
        if let PoseSrc::Free(o) = *s {
            for a in 0..3 {
                p[o + a] = e.rvec[a];
                p[o + 3 + a] = e.t_m[a];
            }
        }
    }
    if let (Some(o), Some(c)) = (camera_offset, camera) {
        let r = c.camera_from_world.scaled_axis();
        for a in 0..3 {
            p[o + a] = r[a];
            p[o + 3 + a] = c.center_m[a];
        }
    }
    let problem = Joint {
        kind: opts.model,
        aspect: opts.fix_aspect.then(|| intrinsics[I_FY] / intrinsics[I_FX]),
        object,
        views,
        base: intrinsics,
        free,
        src,
        camera_offset,
    };
    let settings = LmSettings {
        max_iterations: opts.max_iterations,
        ..LmSettings::default()
    };
    let report = lm::minimize(&problem, &mut p, &settings);
    let k = problem.intr(&p);
    let extrinsics = (0..views.len())
        .map(|v| {
            let (r, t) = problem.pose(&p, v);
            Extrinsics::new(&r, &t)
        })
        .collect();
    let sd = parameter_sd(&problem, &p);
    let mut intrinsics_sd = [0.0; N_INTR];
    for (slot, &idx) in problem.free.iter().enumerate() {
        intrinsics_sd[idx] = sd[slot];
    }
    if let Some(a) = problem.aspect {
        intrinsics_sd[I_FY] = intrinsics_sd[I_FX] * a;
    }
    Refined {
        intrinsics: k,
        intrinsics_sd,
        extrinsics,
        camera: problem.camera(&p),
        iterations: report.iterations,
    }
}

/// The standard deviation of every parameter at `p`: `sqrt(diag((JᵀJ)⁻¹) σ²)` with
/// `σ² = Σr² / (residuals − parameters)`, as OpenCV's `calibrateCameraExtended` takes
/// them (NaN where the normal equations are singular or no degree of freedom is left).
fn parameter_sd<P: Problem>(problem: &P, p: &DVector<f64>) -> Vec<f64> {
    let (m, n) = (problem.residual_count(), p.len());
    let mut r = DVector::zeros(m);
    problem.residuals(p, &mut r);
    let mut jac = DMatrix::zeros(m, n);
    problem.jacobian(p, &mut jac);
    let jtj = jac.transpose() * &jac;
    let (Some(inv), true) = (jtj.try_inverse(), m > n) else {
        return vec![f64::NAN; n];
    };
    let sigma2 = r.norm_squared() / (m - n) as f64;
    (0..n).map(|i| (inv[(i, i)] * sigma2).sqrt()).collect()
}

/// RMS reprojection error (px) of each view, and of all views together.
pub fn reprojection_rms(
    kind: LensKind,
    object: &[[f64; 2]],
    views: &[Vec<[f64; 2]>],
    intrinsics: &IntrVec,
    extrinsics: &[Extrinsics],
) -> (Vec<f64>, f64) {
    let mut total = 0.0;
    let mut count = 0usize;
    let per_view = views
        .iter()
        .zip(extrinsics)
        .map(|(obs, e)| {
            let (rot, t) = (e.rotation(), e.translation());
            let ss: f64 = object
                .iter()
                .zip(obs)
                .map(|(o, m)| {
                    let q = model::project(kind, intrinsics, &rot, &t, *o);
                    (q[0] - m[0]).powi(2) + (q[1] - m[1]).powi(2)
                })
                .sum();
            total += ss;
            count += obs.len().min(object.len());
            (ss / obs.len().max(1) as f64).sqrt()
        })
        .collect();
    (per_view, (total / count.max(1) as f64).sqrt())
}

/// The initial intrinsics array of a pinhole without distortion (fx = fy).
pub(crate) fn pinhole(f_px: f64, cx: f64, cy: f64) -> IntrVec {
    let mut k = [0.0; N_INTR];
    k[I_FX] = f_px;
    k[I_FY] = f_px;
    k[I_CX] = cx;
    k[I_CY] = cy;
    k
}
