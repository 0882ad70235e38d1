//! Robot link shapes and sensor frusta.

use rerun::{AsComponents, Boxes3D, Capsules3D, Color, Cylinders3D, Ellipsoids3D, FillMode};

pub use ses_shape::Shape;

/// The rerun archetype that draws `shape`, solid, in `colour`.
pub(crate) fn archetype(shape: &Shape, colour: Color) -> Box<dyn AsComponents> {
    match *shape {
        Shape::Box { half_extents: [x, y, z] } => Box::new(
            Boxes3D::from_half_sizes([[x as f32, y as f32, z as f32]])
                .with_colors([colour])
                .with_fill_mode(FillMode::Solid),
        ),
        Shape::Sphere { radius } => {
            Box::new(Ellipsoids3D::from_radii([radius as f32]).with_colors([colour]).with_fill_mode(FillMode::Solid))
        }
        Shape::Cylinder { radius, half_length } => Box::new(
            Cylinders3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                .with_colors([colour])
                .with_fill_mode(FillMode::Solid),
        ),
        // Rerun's capsule runs from the origin along +z: shift it back by half its length.
        Shape::Capsule { radius, half_length } => Box::new(
            Capsules3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                .with_translations([[0.0, 0.0, -half_length as f32]])
                .with_colors([colour])
                .with_fill_mode(FillMode::Solid),
        ),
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
}
