//! Every lens model's projection against OpenCV's (`cv2.projectPoints`,
//! `cv2.fisheye.projectPoints`) on the points of `lens-golden.txt`, written by
//! `tools/lens-golden`; and the inverse against the projection on the same points.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use catchbench_camera::{Distortion, Fisheye, LensIntrinsics, LensModel, Rational, Vector3};

/// Relative agreement with OpenCV's pixels.
const REL: f64 = 1e-9;

struct Case {
    name: String,
    lens: LensIntrinsics,
    points: Vec<([f64; 3], [f64; 2])>,
}

fn model(name: &str, c: &[f64]) -> LensModel {
    match name {
        "opencv" => LensModel::OpenCv(Distortion {
            k1: c[0],
            k2: c[1],
            p1: c[2],
            p2: c[3],
            k3: c[4],
        }),
        "rational" | "thin_prism" => LensModel::Rational(Rational::from_coefficients(c)),
        "fisheye" => LensModel::Fisheye(Fisheye {
            k1: c[0],
            k2: c[1],
            k3: c[2],
            k4: c[3],
        }),
        other => panic!("unknown model {other}"),
    }
}

fn cases() -> Vec<Case> {
    let text = include_str!("lens-golden.txt");
    let mut out: Vec<Case> = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut words = line.split_whitespace();
        let first = words.next().unwrap();
        if line.starts_with(' ') {
            let v: Vec<f64> = std::iter::once(first)
                .chain(words)
                .map(|w| w.parse().unwrap())
                .collect();
            let case = out.last_mut().unwrap();
            case.points.push(([v[0], v[1], v[2]], [v[3], v[4]]));
        } else {
            let v: Vec<f64> = words.map(|w| w.parse().unwrap()).collect();
            out.push(Case {
                name: first.to_owned(),
                lens: LensIntrinsics {
                    width_px: 640,
                    height_px: 480,
                    fx_px: v[0],
                    fy_px: v[1],
                    principal_point_px: [v[2], v[3]],
                    model: model(first, &v[4..]),
                },
                points: Vec::new(),
            });
        }
    }
    out
}

#[test]
fn projection_matches_opencv() {
    let cases = cases();
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["opencv", "rational", "thin_prism", "fisheye"]);
    for c in &cases {
        assert_eq!(c.points.len(), 40, "{}", c.name);
        let mut worst = 0.0f64;
        for (p, want) in &c.points {
            let got = c.lens.project_camera_point(&Vector3::from(*p)).unwrap();
            for a in 0..2 {
                let rel = (got[a] - want[a]).abs() / want[a].abs().max(1.0);
                worst = worst.max(rel);
            }
        }
        assert!(
            worst < REL,
            "{}: worst relative difference {worst:e}",
            c.name
        );
    }
}

/// Whether the distorted radius rises all along the ray's way out from the axis to `p`
/// (sampled through the projection, at 1e-3 of the angle): then the point is on the
/// model's rising branch.
fn on_rising_branch(lens: &LensIntrinsics, p: &[f64; 3]) -> bool {
    let v = Vector3::from(*p);
    let theta = v.xy().norm().atan2(v.z);
    let phi = v.y.atan2(v.x);
    let mut last = 0.0;
    (1..=1000).all(|i| {
        let t = theta * f64::from(i) / 1000.0;
        let q = Vector3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos());
        let [u, w] = lens.project_camera_point(&q).unwrap();
        let [cx, cy] = lens.principal_point_px;
        let r = ((u - cx) / lens.fx_px).hypot((w - cy) / lens.fy_px);
        let rising = r > last;
        last = r;
        rising
    })
}

/// The checked inverse gives back each point's direction from OpenCV's pixel where the
/// point is on the model's rising branch; beyond it (the golden points reach 60 degrees,
/// past where the default and rational models turn back) it refuses a pixel the branch
/// does not reach and gives the branch's own ray for one it does.
#[test]
fn inverse_undoes_opencvs_projection_or_refuses() {
    let (mut refused, mut folded) = (0, 0);
    for c in &cases() {
        for (p, uv) in &c.points {
            let got = c.lens.pixel_to_direction(uv[0], uv[1]);
            if on_rising_branch(&c.lens, p) {
                let d = got.unwrap_or_else(|e| panic!("{}: {p:?}: {e}", c.name));
                let want = Vector3::from(*p).normalize();
                assert!((d - want).norm() < 1e-9, "{}: {p:?} -> {d:?}", c.name);
            } else if let Ok(d) = got {
                // The pixel has a second ray, on the rising branch: that one comes back.
                let d_arr: [f64; 3] = d.into();
                assert!(
                    on_rising_branch(&c.lens, &d_arr),
                    "{}: {p:?} -> {d:?}",
                    c.name
                );
                let back = c.lens.project_camera_point(&d).unwrap();
                assert!(
                    (back[0] - uv[0]).hypot(back[1] - uv[1]) < 1e-7,
                    "{}",
                    c.name
                );
                folded += 1;
            } else {
                refused += 1;
            }
        }
    }
    // The golden points include both kinds beyond the branch.
    assert!(
        refused > 0 && folded > 0,
        "{refused} refused, {folded} folded"
    );
}
