//! Articulated motion (the seed's Appendix, spec 7): bringing what a sensor on a moving link
//! saw into the SES frame at the base, using where the sensor was when it detected.
//!
//! Transforms are named by their frames: `base_from_sensor * p_in_sensor = p_in_base`.

use nalgebra::{Isometry3, Point3, Unit, Vector3};

/// A direction in the SES frame as (azimuth, elevation) in degrees.
#[must_use]
pub fn az_el_deg(direction: &Vector3<f64>) -> (f64, f64) {
    ses_dome::az_el_from_unit(direction)
}

/// Known range (eq 7.10): the point `r_B = A r_S + T` in the base frame, from the point seen in
/// the sensor frame and the sensor's pose at detection time.
#[must_use]
pub fn known_range(base_from_sensor: &Isometry3<f64>, p_in_sensor: &Point3<f64>) -> Point3<f64> {
    base_from_sensor * p_in_sensor
}

/// Why two views could not give a direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TriangulationError {
    /// A ray or a sensor position is zero or not finite.
    #[error("a ray or sensor position is zero or not finite")]
    Degenerate,
    /// The two viewing planes through the base origin coincide (the views are collinear with
    /// the origin), so they do not cut out a single line.
    #[error("the two views are coplanar with the base origin: no unique direction")]
    Coplanar,
}

/// Direction only from two views (eq 7.12-7.14). Each view is a sensor position `T` and a ray
/// `r` toward the object, both in the base frame. The object lies in the plane through the
/// base origin spanned by `T_i` and `r_i`, whose normal is `a_i = r_i x T_i`; the two planes
/// meet in the line from the origin to the object, `r_B = a0 x a1`, normalised, with its sign
/// chosen toward the object (in front of both sensors).
///
/// # Errors
/// [`TriangulationError`] for degenerate input or planes that coincide.
pub fn two_view_direction(
    sensor0_in_base: &Vector3<f64>,
    ray0_in_base: &Vector3<f64>,
    sensor1_in_base: &Vector3<f64>,
    ray1_in_base: &Vector3<f64>,
) -> Result<Unit<Vector3<f64>>, TriangulationError> {
    let all = [sensor0_in_base, ray0_in_base, sensor1_in_base, ray1_in_base];
    if all.iter().any(|v| !v.iter().all(|x| x.is_finite())) || ray0_in_base.norm() == 0.0 || ray1_in_base.norm() == 0.0
    {
        return Err(TriangulationError::Degenerate);
    }
    let r0 = ray0_in_base.normalize();
    let r1 = ray1_in_base.normalize();
    let a0 = r0.cross(sensor0_in_base);
    let a1 = r1.cross(sensor1_in_base);
    let scale = sensor0_in_base.norm().max(sensor1_in_base.norm()).max(1e-300);
    let direction = a0.cross(&a1);
    if direction.norm() <= 1e-12 * scale * scale {
        return Err(TriangulationError::Coplanar);
    }
    let mut direction = direction.normalize();
    // The line through the origin has two directions; the object is the one that both rays
    // approach. Pick the sign for which the object point seen from view 0 lies ahead of it.
    let p = closest_point_on_line_to_ray(&direction, sensor0_in_base, &r0);
    if p.dot(&direction) < 0.0 {
        direction = -direction;
    }
    Ok(Unit::new_unchecked(direction))
}

/// The point on the line `s * d` (through the origin) closest to the ray `T + u r`.
fn closest_point_on_line_to_ray(d: &Vector3<f64>, t: &Vector3<f64>, r: &Vector3<f64>) -> Vector3<f64> {
    // Minimise |s d - (T + u r)|^2 over s, u.
    let dd = d.dot(d);
    let rr = r.dot(r);
    let dr = d.dot(r);
    let dt = d.dot(t);
    let rt = r.dot(t);
    let den = dd * rr - dr * dr;
    if den.abs() < 1e-300 {
        return d * dt;
    }
    let s = (dt * rr - dr * rt) / den;
    d * s
}

/// The point nearest two rays (least squares), when the range is wanted too: the midpoint of
/// the shortest segment between `T0 + u r0` and `T1 + v r1`. `None` for parallel rays.
#[must_use]
pub fn two_view_point(
    sensor0_in_base: &Vector3<f64>,
    ray0_in_base: &Vector3<f64>,
    sensor1_in_base: &Vector3<f64>,
    ray1_in_base: &Vector3<f64>,
) -> Option<Point3<f64>> {
    let (t0, t1) = (sensor0_in_base, sensor1_in_base);
    let (r0, r1) = (ray0_in_base, ray1_in_base);
    let w = t0 - t1;
    let a = r0.dot(r0);
    let b = r0.dot(r1);
    let c = r1.dot(r1);
    let d = r0.dot(&w);
    let e = r1.dot(&w);
    let den = a * c - b * b;
    if !den.is_finite() || den.abs() <= 1e-12 * a * c {
        return None;
    }
    let u = (b * e - c * d) / den;
    let v = (a * e - b * d) / den;
    let p0 = t0 + r0 * u;
    let p1 = t1 + r1 * v;
    Some(Point3::from((p0 + p1) * 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn known_range_moves_a_point_from_a_turned_head_into_the_base() {
        // Head panned 90 degrees left and raised 1 m: a point 2 m ahead of the sensor is 2 m
        // to the robot's left, 1 m up.
        let base_from_sensor = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let p = known_range(&base_from_sensor, &Point3::new(2.0, 0.0, 0.0));
        assert!((p - Point3::new(0.0, 2.0, 1.0)).norm() < 1e-12);
        let (az, el) = az_el_deg(&p.coords);
        assert!((az - 90.0).abs() < 1e-9 && (el - 26.565_051_177_078).abs() < 1e-9, "{az} {el}");
    }

    #[test]
    fn an_object_seen_from_two_camera_poses_comes_back_at_its_true_direction() {
        let object = Vector3::new(2.0, 0.7, 0.4);
        for (t0, t1) in [
            (Vector3::new(0.1, 0.1, 0.5), Vector3::new(0.1, -0.1, 0.5)),
            (Vector3::new(0.0, 0.3, 0.2), Vector3::new(0.2, 0.0, 0.9)),
            (Vector3::new(-0.2, 0.4, 1.0), Vector3::new(0.3, -0.5, 0.1)),
        ] {
            let r0 = object - t0;
            let r1 = object - t1;
            let d = two_view_direction(&t0, &r0, &t1, &r1).expect("views are not coplanar");
            assert!((d.into_inner() - object.normalize()).norm() < 1e-9, "{d:?}");
            let p = two_view_point(&t0, &r0, &t1, &r1).expect("rays are not parallel");
            assert!((p.coords - object).norm() < 1e-9);
        }
    }

    #[test]
    fn degenerate_views_are_errors_not_panics() {
        let z = Vector3::zeros();
        let x = Vector3::x();
        assert_eq!(two_view_direction(&x, &z, &x, &x), Err(TriangulationError::Degenerate));
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(two_view_direction(&nan, &x, &x, &x), Err(TriangulationError::Degenerate));
        // Both sensors on the same line through the origin as the object: coplanar.
        let t0 = Vector3::new(0.0, 0.1, 0.0);
        let t1 = Vector3::new(0.0, 0.2, 0.0);
        let r = Vector3::new(1.0, 0.0, 0.0);
        assert_eq!(two_view_direction(&t0, &r, &t1, &r), Err(TriangulationError::Coplanar));
        assert!(two_view_point(&t0, &r, &t1, &r).is_none());
    }
}
