//! The thrown objects of Table I: shape, mass, inertia and orientation-dependent
//! frontal area.
//!
//! Table I gives each sphere's size as "r", but its tennis-ball row says r = 65 while
//! Section IV-B gives the ball's radius as 32.5 mm: the column is a diameter for the
//! spheres. We read every sphere's "r" as a diameter (the one reading under which the two
//! agree), so the big sphere
//! (59) has r = 29.5 mm and the small sphere (35) r = 17.5 mm. The cylinder's r = 30 is
//! read as printed, a radius ("radius of ... cylinder's face side", Section II-B).

use nalgebra::{UnitQuaternion, Vector3};

use crate::PhysicsError;
use crate::rules::{Problem, refuse_first, sign_problems};

#[cfg(feature = "world")]
mod collider;

/// Which object of Table I (a scene names it in snake_case: `tennis_ball`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum ObjectKind {
    /// Tennis ball: a thick rubber shell with felt (r 32.5 mm, 56 g).
    TennisBall,
    /// Big sphere, solid (Table I "59" read as the diameter: r 29.5 mm, 80 g).
    BigSphere,
    /// Small sphere, solid (Table I "35" read as the diameter: r 17.5 mm, 20 g).
    SmallSphere,
    /// Cube, solid (edge 28 mm, 16 g).
    Cube,
    /// Cylinder, solid (length 88 mm, radius 30 mm, 49 g).
    Cylinder,
}

impl ObjectKind {
    /// Spheres look the same from every side; only they can be rendered and tracked.
    pub fn is_sphere(self) -> bool {
        matches!(
            self,
            ObjectKind::TennisBall | ObjectKind::BigSphere | ObjectKind::SmallSphere
        )
    }
}

/// Wall thickness of a tennis ball's rubber core plus felt, m. ITF balls have a ~3.2 mm
/// core wall and ~3 mm of felt; the thick-shell inertia with a 6 mm wall is
/// 0.56 m r^2, close to the 0.55 m r^2 measured by Cross (Am. J. Phys. 2002).
pub const TENNIS_WALL_M: f64 = 0.006;

/// One thrown object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectParams {
    /// Which object.
    pub kind: ObjectKind,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Sphere radius, or the cylinder's face radius, m (unused for the cube).
    pub radius_m: f64,
    /// Cube edge or cylinder length, m (unused for spheres).
    pub length_m: f64,
    /// Shell wall thickness for a hollow sphere, m (`None`: solid).
    pub shell_wall_m: Option<f64>,
    /// Mean drag coefficient c_w, referred to the orientation-dependent frontal area.
    pub drag_coefficient: f64,
}

impl ObjectParams {
    /// Table I's row for `kind`, with the size readings of the module docs.
    ///
    /// Drag coefficients (at Re ~ 1e4-5e4, subcritical): tennis ball 0.55 (within the
    /// published 0.507-0.7 for felt balls); smooth spheres 0.47 (the subcritical sphere
    /// plateau); cube 0.8 and cylinder 0.8, referred to the instantaneous projected area
    /// of a tumbling body (a tumbling cube's time-averaged c_w on its mean projected area is 0.7-0.9;
    /// a cross-flow cylinder's is ~1.0 and an end-on one ~0.8).
    pub fn table1(kind: ObjectKind) -> Self {
        match kind {
            ObjectKind::TennisBall => Self {
                kind,
                mass_kg: 0.056,
                radius_m: 0.0325,
                length_m: 0.0,
                shell_wall_m: Some(TENNIS_WALL_M),
                drag_coefficient: 0.55,
            },
            ObjectKind::BigSphere => Self {
                kind,
                mass_kg: 0.080,
                radius_m: 0.0295,
                length_m: 0.0,
                shell_wall_m: None,
                drag_coefficient: 0.47,
            },
            ObjectKind::SmallSphere => Self {
                kind,
                mass_kg: 0.020,
                radius_m: 0.0175,
                length_m: 0.0,
                shell_wall_m: None,
                drag_coefficient: 0.47,
            },
            ObjectKind::Cube => Self {
                kind,
                mass_kg: 0.016,
                radius_m: 0.0,
                length_m: 0.028,
                shell_wall_m: None,
                drag_coefficient: 0.8,
            },
            ObjectKind::Cylinder => Self {
                kind,
                mass_kg: 0.049,
                radius_m: 0.030,
                length_m: 0.088,
                shell_wall_m: None,
                drag_coefficient: 0.8,
            },
        }
    }

    /// The tennis ball of Section IV-B.
    pub fn tennis_ball() -> Self {
        Self::table1(ObjectKind::TennisBall)
    }

    /// Whether the object is a sphere (its frontal area does not depend on orientation).
    pub fn is_sphere(&self) -> bool {
        self.kind.is_sphere()
    }

    /// Checks sizes and mass: the first of [`ObjectParams::problems`].
    pub fn validate(&self) -> Result<(), PhysicsError> {
        refuse_first(self.problems())
    }

    /// What the launches and the flight refuse of the object: each problem's field
    /// (`object.mass_kg`, ...) and why; none when it can fly.
    pub fn problems(&self) -> Vec<Problem> {
        let needs_r = !matches!(self.kind, ObjectKind::Cube);
        let needs_l = matches!(self.kind, ObjectKind::Cube | ObjectKind::Cylinder);
        let mut positive = vec![("object.mass_kg", self.mass_kg)];
        if needs_r {
            positive.push(("object.radius_m", self.radius_m));
        }
        if needs_l {
            positive.push(("object.length_m", self.length_m));
        }
        let mut out = sign_problems(
            &positive,
            &[("object.drag_coefficient", self.drag_coefficient)],
        );
        if let Some(w) = self.shell_wall_m
            && !(w.is_finite() && w > 0.0 && w <= self.radius_m)
        {
            out.push((
                "object.shell_wall_m",
                format!("must be in (0, radius_m], got {w}"),
            ));
        }
        out
    }

    /// Principal moments of inertia about the centre, in the body frame, kg m^2.
    /// The cylinder's axis is the body's Y axis (rapier's convention).
    pub fn principal_inertia_kg_m2(&self) -> [f64; 3] {
        let m = self.mass_kg;
        let r = self.radius_m;
        match self.kind {
            ObjectKind::TennisBall | ObjectKind::BigSphere | ObjectKind::SmallSphere => {
                let i = match self.shell_wall_m {
                    // Thick shell: I = 2/5 m (ro^5 - ri^5) / (ro^3 - ri^3).
                    Some(w) => {
                        let ri = (r - w).max(0.0);
                        0.4 * m * (r.powi(5) - ri.powi(5)) / (r.powi(3) - ri.powi(3))
                    }
                    None => 0.4 * m * r * r,
                };
                [i; 3]
            }
            ObjectKind::Cube => [m * self.length_m * self.length_m / 6.0; 3],
            ObjectKind::Cylinder => {
                let l = self.length_m;
                let transverse = m * (3.0 * r * r + l * l) / 12.0;
                [transverse, 0.5 * m * r * r, transverse]
            }
        }
    }

    /// Projected area onto the plane perpendicular to `velocity_dir` (world frame), for
    /// the body's orientation `rotation` (body to world), m^2.
    ///
    /// Exact for every shape: a sphere's is pi r^2; a convex polyhedron's is
    /// 1/2 sum_i |n_i . d| A_i, which for the cube is a^2 (|d_x| + |d_y| + |d_z|) in
    /// the body frame; a cylinder's is pi r^2 |cos phi| + 2 r L |sin phi|, phi the
    /// angle between its axis and d.
    pub fn frontal_area_m2(
        &self,
        rotation: &UnitQuaternion<f64>,
        velocity_dir: &Vector3<f64>,
    ) -> f64 {
        let n = velocity_dir.norm();
        if self.is_sphere() || n < 1e-12 {
            return self.reference_area_m2();
        }
        let d = rotation.inverse_transform_vector(&(velocity_dir / n));
        match self.kind {
            ObjectKind::Cube => self.length_m * self.length_m * (d.x.abs() + d.y.abs() + d.z.abs()),
            ObjectKind::Cylinder => {
                let cos = d.y.abs().min(1.0);
                let sin = (1.0 - cos * cos).max(0.0).sqrt();
                std::f64::consts::PI * self.radius_m * self.radius_m * cos
                    + 2.0 * self.radius_m * self.length_m * sin
            }
            _ => self.reference_area_m2(),
        }
    }

    /// The nominal frontal area: a sphere's pi r^2, the cube face-on (a^2), the
    /// cylinder side-on (2 r L), m^2.
    pub fn reference_area_m2(&self) -> f64 {
        match self.kind {
            ObjectKind::Cube => self.length_m * self.length_m,
            ObjectKind::Cylinder => 2.0 * self.radius_m * self.length_m,
            _ => std::f64::consts::PI * self.radius_m * self.radius_m,
        }
    }

    /// The length in the Reynolds number: a sphere's diameter, the cube's edge, the
    /// cylinder's diameter (its cross-flow length), m.
    pub fn characteristic_length_m(&self) -> f64 {
        match self.kind {
            ObjectKind::Cube => self.length_m,
            _ => 2.0 * self.radius_m,
        }
    }

    /// Radius of the smallest sphere around the object, m (floor contact, clearances).
    pub fn bounding_radius_m(&self) -> f64 {
        match self.kind {
            ObjectKind::Cube => 0.5 * 3f64.sqrt() * self.length_m,
            ObjectKind::Cylinder => self.radius_m.hypot(0.5 * self.length_m),
            _ => self.radius_m,
        }
    }

    /// Radius used for the Magnus spin ratio S = r omega / |v| (the sphere's radius;
    /// for non-spheres half the characteristic length), m.
    pub fn spin_radius_m(&self) -> f64 {
        0.5 * self.characteristic_length_m()
    }
}
