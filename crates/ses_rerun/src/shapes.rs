//! Robot link shapes and sensor frusta.

use rerun::{AsComponents, Boxes3D, Capsules3D, Color, Cylinders3D, Ellipsoids3D, FillMode};

/// The shape of a robot link in the link's own frame, centred on its origin. Axial shapes
/// lie along the link's z axis, as URDF cylinders do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkShape {
    /// A box with the given half extents along x, y and z, metres.
    Box {
        /// Half extents along x, y and z, metres.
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

impl LinkShape {
    /// Whether every dimension is finite and not negative.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        match *self {
            Self::Box { half_extents } => half_extents.iter().all(|&x| ok(x)),
            Self::Sphere { radius } => ok(radius),
            Self::Cylinder { radius, half_length } | Self::Capsule { radius, half_length } => {
                ok(radius) && ok(half_length)
            }
        }
    }

    /// The rerun archetype that draws the shape, solid, in `colour`.
    pub(crate) fn archetype(&self, colour: Color) -> Box<dyn AsComponents> {
        match *self {
            Self::Box { half_extents: [x, y, z] } => Box::new(
                Boxes3D::from_half_sizes([[x as f32, y as f32, z as f32]])
                    .with_colors([colour])
                    .with_fill_mode(FillMode::Solid),
            ),
            Self::Sphere { radius } => Box::new(
                Ellipsoids3D::from_radii([radius as f32]).with_colors([colour]).with_fill_mode(FillMode::Solid),
            ),
            Self::Cylinder { radius, half_length } => Box::new(
                Cylinders3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                    .with_colors([colour])
                    .with_fill_mode(FillMode::Solid),
            ),
            // Rerun's capsule runs from the origin along +z: shift it back by half its length.
            Self::Capsule { radius, half_length } => Box::new(
                Capsules3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                    .with_translations([[0.0, 0.0, -half_length as f32]])
                    .with_colors([colour])
                    .with_fill_mode(FillMode::Solid),
            ),
        }
    }
}

/// Segments per full turn of a frustum's arcs.
const ARC_SEGMENTS_PER_TURN: f64 = 64.0;

/// The outline of a sensor's field of view in its own frame (x forward, y left, z up): a
/// horizontal fan of half-angle `fov/2` and radius `range_m`, closed through the origin, and a
/// vertical fan of half-angle `min(fov/2, 90)`. Works for every field of view up to 360
/// degrees (a microphone pair), which a pyramid cannot.
#[must_use]
pub fn frustum_strips(fov_deg: f64, range_m: f64) -> Vec<Vec<[f32; 3]>> {
    let half_h = (fov_deg.clamp(0.0, 360.0) / 2.0).to_radians();
    let half_v = half_h.min(std::f64::consts::FRAC_PI_2);
    let fan = |half: f64, point: &dyn Fn(f64) -> [f32; 3]| {
        let steps = ((2.0 * half / std::f64::consts::TAU) * ARC_SEGMENTS_PER_TURN).ceil().max(1.0) as usize;
        let mut strip = Vec::with_capacity(steps + 3);
        strip.push([0.0, 0.0, 0.0]);
        for i in 0..=steps {
            let a = -half + 2.0 * half * (i as f64) / (steps as f64);
            strip.push(point(a));
        }
        strip.push([0.0, 0.0, 0.0]);
        strip
    };
    let r = range_m;
    let horizontal = fan(half_h, &|a| [(r * a.cos()) as f32, (r * a.sin()) as f32, 0.0]);
    let vertical = fan(half_v, &|a| [(r * a.cos()) as f32, 0.0, (r * a.sin()) as f32]);
    vec![horizontal, vertical]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frustum_reaches_its_range() {
        for fov in [10.0, 60.0, 179.0, 360.0] {
            let strips = frustum_strips(fov, 2.0);
            assert_eq!(strips.len(), 2);
            for strip in &strips {
                assert_eq!(strip[0], [0.0, 0.0, 0.0]);
                let far = strip[1];
                let r = far.iter().map(|c| c * c).sum::<f32>().sqrt();
                assert!((r - 2.0).abs() < 1e-4, "fov {fov}: r {r}");
            }
        }
    }

    #[test]
    fn invalid_shapes_are_refused() {
        assert!(LinkShape::Sphere { radius: 0.1 }.is_valid());
        assert!(!LinkShape::Sphere { radius: f64::NAN }.is_valid());
        assert!(!LinkShape::Box { half_extents: [0.1, -1.0, 0.1] }.is_valid());
    }
}
