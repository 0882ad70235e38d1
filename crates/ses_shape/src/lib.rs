//! The one primitive shape type of the testbed.
//!
//! A [`Shape`] is what the simulation gives a world object or reads from a URDF link
//! (`<visual>` and `<collision>` primitives), and what the recorder draws. It lives in a crate
//! of its own so that the recorder (no physics) and the simulation (rapier) share it without
//! depending on each other. A scenario file writes a source's shape in its own terms
//! (`ShapeSpec` in `ses_sim::scenario`: edge lengths and heights), which convert to this.
//!
//! The enum is exhaustive on purpose: a new kind of shape must be handled by every crate
//! that builds or draws shapes, which the compiler then checks.
//!
//! Every shape is centred on its frame's origin. Axial shapes (cylinders, capsules) lie along
//! the frame's z axis, as URDF cylinders do.

/// A box, sphere, cylinder or capsule, centred on its frame's origin, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box with these half extents.
    Box {
        /// Half the edge lengths along x, y and z, metres.
        half_extents: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A cylinder along z from `-half_length` to `+half_length`.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Half the axial length, metres.
        half_length: f64,
    },
    /// A capsule along z: a cylinder from `-half_length` to `+half_length` with hemispherical
    /// caps of `radius` beyond each end.
    Capsule {
        /// Radius, metres.
        radius: f64,
        /// Half the length of the cylindrical part, metres.
        half_length: f64,
    },
}

impl Shape {
    /// Whether every dimension is finite and not negative.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.dimensions().iter().all(|&(_, x)| x.is_finite() && x >= 0.0)
    }

    /// Each dimension with its name (for an error that says which one is wrong).
    #[must_use]
    pub fn dimensions(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Self::Box { half_extents: [x, y, z] } => {
                vec![("box half extent x", x), ("box half extent y", y), ("box half extent z", z)]
            }
            Self::Sphere { radius } => vec![("sphere radius", radius)],
            Self::Cylinder { radius, half_length } => {
                vec![("cylinder radius", radius), ("cylinder half length", half_length)]
            }
            Self::Capsule { radius, half_length } => {
                vec![("capsule radius", radius), ("capsule half length", half_length)]
            }
        }
    }

    /// The radius of the smallest sphere about the origin that holds the shape, metres.
    #[must_use]
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Self::Box { half_extents: [x, y, z] } => (x * x + y * y + z * z).sqrt(),
            Self::Sphere { radius } => radius,
            Self::Cylinder { radius, half_length } => radius.hypot(half_length),
            Self::Capsule { radius, half_length } => radius + half_length,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_dimensions_are_found() {
        assert!(Shape::Sphere { radius: 0.1 }.is_valid());
        assert!(Shape::Capsule { radius: 0.0, half_length: 0.0 }.is_valid());
        assert!(!Shape::Sphere { radius: f64::NAN }.is_valid());
        assert!(!Shape::Box { half_extents: [0.1, -1.0, 0.1] }.is_valid());
        assert!(!Shape::Cylinder { radius: 0.1, half_length: f64::INFINITY }.is_valid());
        let bad = Shape::Capsule { radius: 0.1, half_length: -0.2 };
        assert_eq!(bad.dimensions().iter().find(|(_, x)| *x < 0.0).map(|(n, _)| *n), Some("capsule half length"));
    }

    #[test]
    fn bounding_radii_hold_the_shape() {
        assert_eq!(Shape::Sphere { radius: 0.3 }.bounding_radius(), 0.3);
        assert!((Shape::Box { half_extents: [1.0, 1.0, 0.5] }.bounding_radius() - 1.5).abs() < 1e-12);
        assert!((Shape::Cylinder { radius: 0.3, half_length: 0.4 }.bounding_radius() - 0.5).abs() < 1e-12);
        assert!((Shape::Capsule { radius: 0.1, half_length: 0.2 }.bounding_radius() - 0.3).abs() < 1e-12);
    }
}
