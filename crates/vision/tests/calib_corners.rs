//! The checkerboard corner detector on images rendered here on the CPU (pinhole, 8 x 8
//! jittered supersampling, 2 DN noise): every inner corner must be found, in the board's
//! row-major order whatever the board's in-plane turn, within 0.1 px of the exact
//! projection (RMS well below), and a board partly off the image must be reported as cut
//! by the edge. (Turn-symmetric boards and a wide-angle lens: `calib_wide_angle.rs`.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "common/board.rs"]
mod board;

use board::pose;
use catchbench_vision::calib::{self, Board, CalibError, CornerParams};
use nalgebra::{Rotation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const W: usize = 320;
const H: usize = 240;
const F_PX: f64 = 400.0;
const CX: f64 = 160.3;
const CY: f64 = 119.6;

fn board() -> Board {
    Board::new(10, 7, 0.03).unwrap()
}

/// Renders the board at `p_camera = r p_board + t` through the pinhole; returns the
/// image and the exact projections of the inner corners (row-major).
fn render(b: &Board, r: &Rotation3<f64>, t: &Vector3<f64>, seed: u64) -> (Vec<u8>, Vec<[f64; 2]>) {
    // 8 x 8 jittered samples per pixel: a regular grid would snap near-axis-aligned
    // edges to its 1/8 px lattice, a bias of its own.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut lcg: u64 = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    let mut jitter = move || {
        lcg = lcg
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (lcg >> 11) as f64 / (1u64 << 53) as f64
    };
    let ray = |pu: f64, pv: f64| Vector3::new((pu - CX) / F_PX, (pv - CY) / F_PX, 1.0);
    let sampling = board::Sampling {
        width: W,
        height: H,
        samples: 8,
        ray: &ray,
        jitter: &mut jitter,
    };
    let img = board::render(b, r, t, sampling, &mut rng);
    let truth = b
        .object_points()
        .iter()
        .map(|o| {
            let p = r * Vector3::new(o[0], o[1], 0.0) + t;
            [F_PX * p.x / p.z + CX, F_PX * p.y / p.z + CY]
        })
        .collect();
    (img, truth)
}

#[test]
fn corners_are_found_in_order_to_sub_pixel() {
    let b = board();
    let cases = [
        (0.0, 0.0, 0.0),
        (0.4, -0.3, 0.2),
        (-0.5, 0.2, -0.4),
        (0.2, 0.5, 1.6),
        (0.1, 0.1, std::f64::consts::PI),
        (0.3, -0.2, -2.0),
    ];
    let mut worst_rms: f64 = 0.0;
    for (i, &(ax, ay, az)) in cases.iter().enumerate() {
        let (r, t) = pose(ax, ay, az, [0.0, 0.0, 0.75], &b);
        let (img, truth) = render(&b, &r, &t, i as u64);
        let found = calib::find_corners(&img, W, H, &b, &CornerParams::default())
            .unwrap_or_else(|e| panic!("case {i}: {e}"));
        assert_eq!(found.len(), b.corner_count());
        let mut se = 0.0;
        for (k, (p, q)) in found.iter().zip(&truth).enumerate() {
            let e = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            assert!(e < 0.1, "case {i}, corner {k}: {p:?} vs {q:?}");
            se += e * e;
        }
        let rms = (se / found.len() as f64).sqrt();
        eprintln!("case {i}: corner RMS {rms:.4} px");
        worst_rms = worst_rms.max(rms);
    }
    assert!(worst_rms < 0.05, "worst RMS {worst_rms}");
}

/// The part inside the image is found, and the grid runs on past the border: reported as
/// the board cut by the edge (which `calibrate --images` names as the reason).
#[test]
fn board_partly_outside_is_cut_by_the_edge() {
    let b = board();
    let (r, t) = pose(0.0, 0.0, 0.0, [0.25, 0.0, 0.75], &b);
    let (img, _) = render(&b, &r, &t, 7);
    match calib::find_corners(&img, W, H, &b, &CornerParams::default()) {
        Err(CalibError::BoardCutByEdge { found, expected }) => {
            assert_eq!(expected, 54);
            assert!(found < expected && 4 * found >= expected, "{found}");
        }
        other => panic!("expected BoardCutByEdge, got {other:?}"),
    }
}

#[test]
fn wrong_buffer_size_is_an_error() {
    let b = board();
    assert!(matches!(
        calib::find_corners(&[0u8; 100], W, H, &b, &CornerParams::default()),
        Err(CalibError::ImageSize { .. })
    ));
    // A blank image has no corners.
    assert!(matches!(
        calib::find_corners(&vec![128u8; W * H], W, H, &b, &CornerParams::default()),
        Err(CalibError::PatternNotFound { found: 0, .. })
    ));
}
