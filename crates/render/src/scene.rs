//! The static scene the renderer ray-casts, in world coordinates (metres; X = flight
//! direction, Y horizontal, Z up).

/// An axis-aligned box (throwing device, gantry portal members).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxPrim {
    /// Centre, world metres.
    pub center_m: [f64; 3],
    /// Half extents along X, Y, Z, metres.
    pub half_extents_m: [f64; 3],
    /// Lambertian albedo, 0..1.
    pub albedo: f32,
}

/// The gripper: a disc (short cylinder) whose axis is world X; its centre is per frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Radius, metres.
    pub radius_m: f64,
    /// Thickness along X, metres.
    pub thickness_m: f64,
    /// Lambertian albedo, 0..1.
    pub albedo: f32,
}

/// A planar checkerboard calibration target.
///
/// The pattern has `cols` x `rows` squares: square `(i, j)` spans
/// `origin + [i, i+1] * square * x_axis + [j, j+1] * square * y_axis`, and is black when
/// `i + j` is even. A white border one square wide surrounds the pattern, so the inner
/// corners are at `origin + (i * x_axis + j * y_axis) * square` for `i in 1..cols`,
/// `j in 1..rows`. The board is two-sided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checkerboard {
    /// Outer corner of square (0, 0), world metres.
    pub origin_m: [f64; 3],
    /// Unit vector along the columns (index `i`), world.
    pub x_axis: [f64; 3],
    /// Unit vector along the rows (index `j`), world; orthogonal to `x_axis`.
    pub y_axis: [f64; 3],
    /// Side of one square, metres.
    pub square_m: f64,
    /// Squares along `x_axis`.
    pub cols: u32,
    /// Squares along `y_axis`.
    pub rows: u32,
}

/// Albedo of the checkerboard's black squares.
pub const CHECKER_BLACK_ALBEDO: f32 = 0.04;
/// Albedo of the checkerboard's white squares and border.
pub const CHECKER_WHITE_ALBEDO: f32 = 0.9;

/// The look of the floor or the back wall: procedural tiles plus value noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneMaterial {
    /// Mean albedo, 0..1.
    pub albedo: f32,
    /// Relative albedo variation (tile-to-tile, grout, noise); 0 gives a uniform plane.
    pub contrast: f32,
    /// Tile side, metres.
    pub tile_m: f32,
}

impl PlaneMaterial {
    /// A uniform (untextured) plane, e.g. a flat test target.
    pub fn uniform(albedo: f32) -> Self {
        Self {
            albedo,
            contrast: 0.0,
            tile_m: 1.0,
        }
    }
}

/// Directional key light plus ambient, in radiance units: a white Lambertian surface
/// facing the key light has radiance `key_radiance + ambient_radiance`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Direction *towards* the light, world (need not be normalised).
    pub key_direction: [f64; 3],
    /// Radiance contributed by the key light at normal incidence.
    pub key_radiance: f32,
    /// Radiance contributed by ambient light (direction-independent).
    pub ambient_radiance: f32,
    /// Radiance of rays that hit nothing.
    pub background_radiance: f32,
}

impl Default for Lighting {
    /// Key light from above, in front of the thrower (towards +X), slightly from +Y;
    /// key + ambient = 1, so white faces lit head-on reach the sensor model's ~200 DN.
    fn default() -> Self {
        Self {
            key_direction: [0.6, 0.25, 0.75],
            key_radiance: 0.75,
            ambient_radiance: 0.25,
            background_radiance: 0.05,
        }
    }
}

/// Everything static in the world the cameras see.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneGeometry {
    /// Height of the floor plane, metres; `None` for no floor.
    pub floor_z_m: Option<f64>,
    /// The floor's look.
    pub floor: PlaneMaterial,
    /// X of the back wall behind the thrower (a plane facing +X), metres; `None` for none.
    pub back_wall_x_m: Option<f64>,
    /// The wall's look.
    pub wall: PlaneMaterial,
    /// Axis-aligned boxes (at most [`crate::MAX_BOXES`]).
    pub boxes: Vec<BoxPrim>,
    /// The gripper disc; drawn where a request gives its centre.
    pub gripper: Disc,
    /// Multiplier of the ball's texture albedo.
    pub ball_albedo: f32,
    /// Lighting.
    pub lighting: Lighting,
    /// Optional calibration target.
    pub checkerboard: Option<Checkerboard>,
}

/// Tennis-ball radius, metres (ITF: 6.54-6.86 cm diameter).
pub const TENNIS_BALL_RADIUS_M: f64 = 0.0335;

impl Default for SceneGeometry {
    /// Floor at z = 0, back wall at x = -1.5 m, no boxes, tennis ball, default light.
    fn default() -> Self {
        Self {
            floor_z_m: Some(0.0),
            floor: PlaneMaterial {
                albedo: 0.35,
                contrast: 0.25,
                tile_m: 0.5,
            },
            back_wall_x_m: Some(-1.5),
            wall: PlaneMaterial {
                albedo: 0.3,
                contrast: 0.3,
                tile_m: 0.4,
            },
            boxes: Vec::new(),
            gripper: Disc {
                radius_m: 0.03,
                thickness_m: 0.01,
                albedo: 0.5,
            },
            ball_albedo: 1.0,
            lighting: Lighting::default(),
            checkerboard: None,
        }
    }
}

impl SceneGeometry {
    /// A scene like the paper's lab (Fig. 1): launcher box near the origin with its muzzle
    /// at z ~ 1.0 m, a portal frame of four boxes around the gate at x = `gate_x_m` with a
    /// 0.8 m x 0.8 m opening centred at (y = 0, z = 1.0), a 30 mm gripper disc.
    pub fn paper_like(gate_x_m: f64) -> Self {
        /// Half side of the portal's opening, metres.
        const OPENING_HALF_M: f64 = 0.4;
        /// Half width of a portal member's square section, metres.
        const MEMBER_HALF_M: f64 = 0.04;
        /// Height of the opening's centre, metres.
        const OPENING_Z_M: f64 = 1.0;
        let outer = OPENING_HALF_M + 2.0 * MEMBER_HALF_M;
        let member = |center_m: [f64; 3], half_extents_m: [f64; 3]| BoxPrim {
            center_m,
            half_extents_m,
            albedo: 0.55,
        };
        let boxes = vec![
            // Launcher body and pedestal.
            BoxPrim {
                center_m: [-0.15, 0.0, 0.95],
                half_extents_m: [0.25, 0.12, 0.08],
                albedo: 0.25,
            },
            BoxPrim {
                center_m: [-0.15, 0.0, 0.44],
                half_extents_m: [0.06, 0.06, 0.44],
                albedo: 0.2,
            },
            // Portal: top and bottom beams, left and right posts (outside the opening).
            member(
                [gate_x_m, 0.0, OPENING_Z_M + OPENING_HALF_M + MEMBER_HALF_M],
                [MEMBER_HALF_M, outer, MEMBER_HALF_M],
            ),
            member(
                [gate_x_m, 0.0, OPENING_Z_M - OPENING_HALF_M - MEMBER_HALF_M],
                [MEMBER_HALF_M, outer, MEMBER_HALF_M],
            ),
            member(
                [gate_x_m, -(OPENING_HALF_M + MEMBER_HALF_M), OPENING_Z_M],
                [MEMBER_HALF_M, MEMBER_HALF_M, OPENING_HALF_M],
            ),
            member(
                [gate_x_m, OPENING_HALF_M + MEMBER_HALF_M, OPENING_Z_M],
                [MEMBER_HALF_M, MEMBER_HALF_M, OPENING_HALF_M],
            ),
        ];
        Self {
            boxes,
            ..Self::default()
        }
    }
}
