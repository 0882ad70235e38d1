//! The sources of the world: where each is at a time (its path, its wave, its hinge), the
//! shape it has in the world, and how its object moves there.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::scenario::{ShapeSpec, SourceSpec};
use crate::world::{ObjectHandle, ObjectMotion, Shape};

/// A source as the simulation keeps it.
pub(super) struct SourceState {
    pub(super) spec: SourceSpec,
    pub(super) object: Option<ObjectHandle>,
    pub(super) position: Vector3<f64>,
    pub(super) velocity: Vector3<f64>,
    /// Bounding radius, for proximity and line-of-sight checks.
    pub(super) radius_m: f64,
    pub(super) tag: u64,
}

/// The world's shape of a source, and its bounding radius, metres.
pub(super) fn shape_of(spec: &ShapeSpec) -> (Shape, f64) {
    let shape = spec.shape();
    (shape, shape.bounding_radius())
}

/// Where a source is at time `t` (path, then wave).
pub(super) fn source_position(spec: &SourceSpec, t: f64) -> Vector3<f64> {
    let mut p = Vector3::from(spec.position);
    if let (Some(first), Some(last)) = (spec.path.first(), spec.path.last()) {
        p = if t <= first.at {
            Vector3::from(first.position)
        } else if t >= last.at {
            Vector3::from(last.position)
        } else {
            let i = spec.path.partition_point(|w| w.at <= t).max(1);
            let (a, b) = (&spec.path[i - 1], &spec.path[i]);
            let u = if b.at > a.at { (t - a.at) / (b.at - a.at) } else { 1.0 };
            Vector3::from(a.position) * (1.0 - u) + Vector3::from(b.position) * u
        };
    }
    if let Some(wave) = &spec.wave {
        let phase = (t / wave.period * std::f64::consts::TAU).sin();
        p += Vector3::from(wave.amplitude) * phase;
    }
    p
}

/// How a source's object moves in the world: a solid source is a kinematic body that takes
/// part in contacts (it pushes the robot's links in dynamic mode); the others are passive
/// colliders that only the sensors' scene queries see, so a crowd costs no contact pairs
/// and no solver work.
pub(super) fn source_motion(spec: &SourceSpec) -> ObjectMotion {
    if spec.solid { ObjectMotion::Kinematic } else { ObjectMotion::Passive }
}

/// Where a source is and how it is turned at time `t`: its position, then its hinge.
pub(super) fn source_pose(spec: &SourceSpec, t: f64) -> Isometry3<f64> {
    let p = source_position(spec, t);
    let mut pose = Isometry3::translation(p.x, p.y, p.z);
    if let Some(hinge) = &spec.hinge
        && let (Some(first), Some(last)) = (hinge.angles.first(), hinge.angles.last())
    {
        let angle = if t <= first.at {
            first.angle
        } else if t >= last.at {
            last.angle
        } else {
            let i = hinge.angles.partition_point(|a| a.at <= t).max(1);
            let (a, b) = (&hinge.angles[i - 1], &hinge.angles[i]);
            let u = if b.at > a.at { (t - a.at) / (b.at - a.at) } else { 1.0 };
            a.angle * (1.0 - u) + b.angle * u
        };
        let axis = nalgebra::Unit::new_normalize(Vector3::from(hinge.axis));
        let origin = Vector3::from(hinge.origin);
        let turn = UnitQuaternion::from_axis_angle(&axis, angle.to_radians());
        // About the hinge line: to the origin, turn, back.
        pose = Isometry3::from_parts(Translation3::from(origin), turn)
            * Isometry3::translation(-origin.x, -origin.y, -origin.z)
            * pose;
    }
    pose
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Wave, Waypoint};

    fn walker() -> SourceSpec {
        let mut s = SourceSpec::new("p", "person");
        s.path = vec![Waypoint { at: 1.0, position: [1.0, 0.0, 0.0] }, Waypoint { at: 3.0, position: [1.0, 2.0, 0.0] }];
        s
    }

    #[test]
    fn a_path_holds_its_ends_and_is_straight_between_waypoints() {
        let s = walker();
        assert_eq!(source_position(&s, 0.0), Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(source_position(&s, 2.0), Vector3::new(1.0, 1.0, 0.0));
        assert_eq!(source_position(&s, 9.0), Vector3::new(1.0, 2.0, 0.0));
    }

    #[test]
    fn a_wave_swings_about_the_position() {
        let mut s = SourceSpec::new("h", "hand");
        s.position = [1.0, 0.0, 0.0];
        s.wave = Some(Wave { amplitude: [0.0, 0.2, 0.0], period: 2.0 });
        assert!((source_position(&s, 0.5).y - 0.2).abs() < 1e-12, "a quarter period: the top");
        assert!((source_position(&s, 1.5).y + 0.2).abs() < 1e-12, "three quarters: the bottom");
    }

    #[test]
    fn shapes_have_the_radius_that_bounds_them() {
        assert_eq!(shape_of(&ShapeSpec::Sphere { radius: 0.3 }).1, 0.3);
        let (_, r) = shape_of(&ShapeSpec::Box { size: [2.0, 2.0, 1.0] });
        assert!((r - 1.5).abs() < 1e-12);
        let (_, r) = shape_of(&ShapeSpec::Cylinder { radius: 0.3, height: 0.8 });
        assert!((r - 0.5).abs() < 1e-12);
    }

    #[test]
    fn only_a_solid_source_takes_part_in_contacts() {
        let mut s = SourceSpec::new("b", "block");
        assert_eq!(source_motion(&s), ObjectMotion::Passive);
        s.solid = true;
        assert_eq!(source_motion(&s), ObjectMotion::Kinematic);
    }
}
