//! The checkerboard target, its object points and its pose.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use super::CalibError;

/// A planar checkerboard, laid out like the renderer's `Checkerboard`.
///
/// `cols` x `rows` squares of side `square_m`; square `(i, j)` spans `[i, i+1] x [j, j+1]`
/// squares along the board's x and y axes and is black when `i + j` is even (so the
/// square at the origin is black). The inner corners are at `(i, j) * square_m` for
/// `i in 1..cols`, `j in 1..rows`, in the board frame whose origin is the outer corner
/// of square (0, 0) and whose z axis is `x × y`.
///
/// The corner detector orders corners as seen from the side the board's z axis points
/// *away* from (OpenCV's convention: the board's x and y axes appear like the image's u
/// and v axes, up to rotation). With `cols + rows` odd (e.g. 10 x 7 squares) the
/// orientation is unambiguous; with `cols + rows` even a 180° turn cannot be told apart
/// ([`Board::turn_symmetric`]): fine for the intrinsics, refused for world-pose views.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Board {
    /// Squares along the board's x axis.
    pub cols: u32,
    /// Squares along the board's y axis.
    pub rows: u32,
    /// Side of one square, metres.
    pub square_m: f64,
}

impl Board {
    /// A board of `cols` x `rows` squares; at least 3 x 3 (2 x 2 inner corners).
    pub fn new(cols: u32, rows: u32, square_m: f64) -> Result<Self, CalibError> {
        let b = Self {
            cols,
            rows,
            square_m,
        };
        b.validate()?;
        Ok(b)
    }

    /// Checks the board's size and square.
    pub fn validate(&self) -> Result<(), CalibError> {
        if self.cols < 3 || self.rows < 3 || !(self.square_m.is_finite() && self.square_m > 0.0) {
            return Err(CalibError::InvalidBoard {
                cols: self.cols,
                rows: self.rows,
                square_m: self.square_m,
            });
        }
        Ok(())
    }

    /// Whether the board looks the same turned by 180° in its plane (`cols + rows` even):
    /// its corners can then be labelled only up to that turn, which leaves the intrinsics
    /// and each view's pose as good as ever, but the board's own axes (and so a world
    /// pose anchored on them) ambiguous.
    pub fn turn_symmetric(&self) -> bool {
        (self.cols + self.rows).is_multiple_of(2)
    }

    /// Inner corners along x and along y: `(cols − 1, rows − 1)`.
    pub fn inner(&self) -> (usize, usize) {
        (
            self.cols.saturating_sub(1) as usize,
            self.rows.saturating_sub(1) as usize,
        )
    }

    /// Number of inner corners.
    pub fn corner_count(&self) -> usize {
        let (nx, ny) = self.inner();
        nx * ny
    }

    /// Board-frame position (metres, z = 0) of the inner corner at row-major `index`
    /// (`index = j * (cols − 1) + i` for the corner at `((i + 1), (j + 1))` squares).
    pub fn object_point(&self, index: usize) -> [f64; 2] {
        let (nx, _) = self.inner();
        let nx = nx.max(1);
        let i = index % nx;
        let j = index / nx;
        [
            (i + 1) as f64 * self.square_m,
            (j + 1) as f64 * self.square_m,
        ]
    }

    /// All inner corners in the board frame, row-major (x fastest), metres.
    pub fn object_points(&self) -> Vec<[f64; 2]> {
        (0..self.corner_count())
            .map(|k| self.object_point(k))
            .collect()
    }
}

/// Where a board lies in the world: the renderer's `Checkerboard` placement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardPose {
    /// Outer corner of square (0, 0), world metres.
    pub origin_m: [f64; 3],
    /// Unit vector of the board's x axis (columns), world.
    pub x_axis: [f64; 3],
    /// Unit vector of the board's y axis (rows), world; orthogonal to `x_axis`.
    pub y_axis: [f64; 3],
}

/// Tolerance on the unit length and orthogonality of a [`BoardPose`]'s axes.
const AXIS_TOLERANCE: f64 = 1e-6;

impl BoardPose {
    /// Rotation taking board-frame vectors to world vectors (columns x, y, x × y), after
    /// checking the axes are unit and orthogonal.
    pub fn world_from_board(&self) -> Result<Rotation3<f64>, CalibError> {
        let x = Vector3::from(self.x_axis);
        let y = Vector3::from(self.y_axis);
        if !(x.iter().chain(y.iter()).all(|v| v.is_finite())
            && self.origin_m.iter().all(|v| v.is_finite()))
        {
            return Err(CalibError::InvalidBoardPose {
                reason: "non-finite origin or axis",
            });
        }
        if (x.norm() - 1.0).abs() > AXIS_TOLERANCE || (y.norm() - 1.0).abs() > AXIS_TOLERANCE {
            return Err(CalibError::InvalidBoardPose {
                reason: "axes must be unit vectors",
            });
        }
        if x.dot(&y).abs() > AXIS_TOLERANCE {
            return Err(CalibError::InvalidBoardPose {
                reason: "axes must be orthogonal",
            });
        }
        let z = x.cross(&y);
        Ok(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            x, y, z,
        ])))
    }

    /// World position of a board-frame point (x, y, 0), metres.
    pub fn to_world(&self, p_board: [f64; 2]) -> Point3<f64> {
        let x = Vector3::from(self.x_axis);
        let y = Vector3::from(self.y_axis);
        Point3::from(self.origin_m) + x * p_board[0] + y * p_board[1]
    }
}
