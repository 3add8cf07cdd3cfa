//! An object as a rapier collider.

use rapier3d_f64::prelude::{Collider, ColliderBuilder, MassProperties};

use super::{ObjectKind, ObjectParams};

impl ObjectParams {
    /// The rapier collider, with the mass and inertia above (not the shape's uniform
    /// density: the tennis ball is a shell).
    pub fn collider_builder(&self) -> ColliderBuilder {
        let shape = match self.kind {
            ObjectKind::TennisBall | ObjectKind::BigSphere | ObjectKind::SmallSphere => {
                ColliderBuilder::ball(self.radius_m)
            }
            ObjectKind::Cube => {
                let h = 0.5 * self.length_m;
                ColliderBuilder::cuboid(h, h, h)
            }
            ObjectKind::Cylinder => ColliderBuilder::cylinder(0.5 * self.length_m, self.radius_m),
        };
        shape.mass_properties(self.mass_properties())
    }

    /// The mass, centre and principal inertia as rapier's mass properties.
    pub fn mass_properties(&self) -> MassProperties {
        let [ix, iy, iz] = self.principal_inertia_kg_m2();
        MassProperties::new(
            rapier3d_f64::math::Vector::ZERO,
            self.mass_kg,
            rapier3d_f64::math::Vector::new(ix, iy, iz),
        )
    }

    /// The rapier collider (see [`Self::collider_builder`]).
    pub fn collider(&self) -> Collider {
        self.collider_builder().build()
    }
}
