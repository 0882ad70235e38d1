//! Differential tests: `Dome::nearest` and `Dome::nearest_az_el` against brute force, both
//! metrics, exhaustively on small domes and on over a million random directions.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use nalgebra::Vector3;
use proptest::prelude::*;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use ses_dome::{Dome, DomeError, Metric, NodeId, unit_from_az_el, wrap_az_deg};
use std::sync::OnceLock;

const METRICS: [Metric; 2] = [Metric::Sphere, Metric::AzEl];

/// Random directions per small dome (N = 1..=8).
const RANDOM_PER_SMALL_DOME: usize = 110_000;
/// Random directions at the default frequency N = 14.
const RANDOM_AT_DEFAULT: usize = 120_000;
/// Random directions at N = 128, where one brute-force scan visits 163,842 nodes.
const RANDOM_AT_128: usize = 500;
/// Random directions per dome just large enough that the sphere metric tries the lattice
/// first (N = 21) and well into it (N = 40).
const RANDOM_ON_LATTICE_DOMES: usize = 20_000;

/// A raw node id (valid on the largest dome).
fn id(raw: u32) -> NodeId {
    NodeId::try_from(raw).expect("a node id")
}

fn dome(frequency: u32) -> Dome {
    Dome::new(frequency).expect("valid frequency")
}

/// Fast path equals brute force for `direction` under both metrics.
fn check_direction(dome: &Dome, direction: &Vector3<f64>) {
    let finite = direction.iter().all(|c| c.is_finite());
    if !finite || direction.iter().all(|&c| c == 0.0) {
        for metric in METRICS {
            assert!(dome.nearest(direction, metric).is_err(), "{direction:?} has no direction");
        }
        return;
    }
    for metric in METRICS {
        let fast = dome.nearest(direction, metric).expect("a direction");
        let slow = dome.nearest_brute_force(direction, metric).expect("a direction");
        // Searched from elsewhere: the zenith, a node next to the answer, a node far off.
        let n = dome.node_count() as u32;
        let far = id((slow.get() + n / 2 + 7) % n);
        let next_door = dome.neighbours(slow).first().copied().unwrap_or(slow);
        for hint in [id(0), next_door, far, id(655_361)] {
            let from = dome.nearest_from(hint, direction, metric).expect("a direction");
            assert_eq!(from, slow, "N = {}, {metric:?}, direction {direction:?}, from {hint}", dome.frequency());
        }
        assert_eq!(
            fast,
            slow,
            "N = {}, {metric:?}, direction {:?}: fast {fast} ({:?}), brute force {slow} ({:?})",
            dome.frequency(),
            direction,
            dome.node(fast).unit,
            dome.node(slow).unit
        );
    }
}

/// Reference for `nearest_az_el` under the AzEl metric: every node, the documented distance
/// (azimuth difference wrapped into [-180, 180]), compared squared, ties to the lowest id.
fn az_el_reference(dome: &Dome, az_deg: f64, el_deg: f64) -> NodeId {
    let (az_deg, el_deg) = (wrap_az_deg(az_deg), el_deg.clamp(-90.0, 90.0));
    let mut best = id(0);
    let mut best_distance_sq = f64::INFINITY;
    for node in dome.nodes() {
        let mut daz_deg = az_deg - node.az_deg;
        if daz_deg > 180.0 {
            daz_deg -= 360.0;
        } else if daz_deg < -180.0 {
            daz_deg += 360.0;
        }
        let del_deg = el_deg - node.el_deg;
        let distance_sq = daz_deg * daz_deg + del_deg * del_deg;
        if distance_sq < best_distance_sq {
            best_distance_sq = distance_sq;
            best = node.id;
        }
    }
    best
}

/// `nearest_az_el` equals its references under both metrics (and refuses angles that are
/// not finite).
fn check_az_el(dome: &Dome, az_deg: f64, el_deg: f64) {
    if !(az_deg.is_finite() && el_deg.is_finite()) {
        for metric in METRICS {
            assert!(dome.nearest_az_el(az_deg, el_deg, metric).is_err(), "({az_deg}, {el_deg})");
        }
        return;
    }
    let fast = dome.nearest_az_el(az_deg, el_deg, Metric::AzEl).expect("finite angles");
    let slow = az_el_reference(dome, az_deg, el_deg);
    assert_eq!(fast, slow, "N = {}, AzEl, ({az_deg}, {el_deg})", dome.frequency());
    let fast = dome.nearest_az_el(az_deg, el_deg, Metric::Sphere).expect("finite angles");
    let unit = unit_from_az_el(wrap_az_deg(az_deg), el_deg.clamp(-90.0, 90.0));
    let slow = dome.nearest_brute_force(&unit, Metric::Sphere).expect("a direction");
    assert_eq!(fast, slow, "N = {}, Sphere, ({az_deg}, {el_deg})", dome.frequency());
}

/// Uniformly distributed unit vector.
fn random_unit(rng: &mut SmallRng) -> Vector3<f64> {
    let z: f64 = rng.random::<f64>() * 2.0 - 1.0;
    let az_rad = rng.random::<f64>() * std::f64::consts::TAU;
    let horizontal = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(horizontal * az_rad.cos(), horizontal * az_rad.sin(), z)
}

/// A random vector of length `scale` (uniform direction).
fn random_offset(rng: &mut SmallRng, scale: f64) -> Vector3<f64> {
    random_unit(rng) * scale
}

/// Directions that stress the seams: exact poles, the +-180 azimuth seam, axis-aligned and
/// signed-zero vectors, extreme magnitudes.
fn special_directions() -> Vec<Vector3<f64>> {
    let mut directions = vec![
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(0.0, 0.0, -1.0),
        Vector3::new(-0.0, -0.0, 7.0),
        Vector3::new(0.0, -0.0, -1e-300),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(-1.0, -0.0, 0.0),
        Vector3::new(-1.0, 1e-17, 0.0),
        Vector3::new(-1.0, -1e-17, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(1e-300, 1e-300, 1e-300),
        Vector3::new(1e300, -1e300, 1e300),
        Vector3::new(f64::MAX, f64::MAX, f64::MIN),
        Vector3::new(5e-324, 0.0, 0.0),
        Vector3::new(1e-12, 1e-12, 1.0),
        Vector3::new(-1e-12, 1e-13, -1.0),
    ];
    for az_deg in [180.0, -180.0, 179.9999, -179.9999, 179.999_999_999, -179.999_999_999, 0.0, 36.0, 72.0, -36.0] {
        for el_deg in [
            -90.0,
            -89.9999,
            -60.0,
            -26.565_051_177_077_99,
            -10.0,
            0.0,
            10.0,
            26.565_051_177_077_99,
            60.0,
            89.9999,
            90.0,
        ] {
            directions.push(unit_from_az_el(az_deg, el_deg));
        }
    }
    directions
}

/// A vector with no direction, or an angle that is not finite, is refused with an error
/// that says so (issue 21: it used to give the zenith).
#[test]
fn zero_and_non_finite_directions_are_refused() {
    let dome = dome(5);
    for direction in [
        Vector3::zeros(),
        Vector3::new(-0.0, 0.0, -0.0),
        Vector3::new(f64::NAN, 0.0, 1.0),
        Vector3::new(1.0, f64::INFINITY, 0.0),
        Vector3::new(0.0, 0.0, f64::NEG_INFINITY),
    ] {
        for metric in METRICS {
            let error = dome.nearest(&direction, metric).unwrap_err();
            assert!(matches!(error, DomeError::Direction { .. }), "{error}");
            assert!(error.to_string().contains("has no direction"), "{error}");
            assert!(dome.nearest_brute_force(&direction, metric).is_err());
            assert!(dome.nearest_from(id(3), &direction, metric).is_err());
        }
    }
    for (az_deg, el_deg) in [(f64::NAN, 0.0), (0.0, f64::NAN), (f64::INFINITY, 0.0), (0.0, f64::NEG_INFINITY)] {
        for metric in METRICS {
            assert!(dome.nearest_az_el(az_deg, el_deg, metric).is_err());
        }
    }
}

#[test]
fn every_node_direction_finds_its_node() {
    for frequency in 1..=8 {
        let dome = dome(frequency);
        for node in dome.nodes() {
            for metric in METRICS {
                assert_eq!(
                    dome.nearest(&node.unit, metric).expect("a direction"),
                    node.id,
                    "N = {frequency}, {metric:?}"
                );
                assert_eq!(dome.nearest(&(node.unit * 3.5e7), metric).expect("a direction"), node.id);
                assert_eq!(dome.nearest_brute_force(&node.unit, metric).expect("a direction"), node.id);
            }
            assert_eq!(dome.nearest_az_el(node.az_deg, node.el_deg, Metric::AzEl).expect("a direction"), node.id);
            check_az_el(&dome, node.az_deg, node.el_deg);
        }
    }
}

/// Nudges off an edge's midpoint, in multiples of the edge's chord: from rounding-sized,
/// through the fast path's decision margin (products within 4e-7 of the query's size are left
/// to the climb: about 1e-6 of a chord on the coarsest domes, 4e-5 at N = 128), to well clear.
const NUDGES: [f64; 9] = [1e-16, 1e-13, 1e-10, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3];

/// On finer domes, a sample of edges: midpoints and the nudges either side of them.
#[test]
fn near_edge_midpoints_of_fine_domes_match_brute_force() {
    let mut rng = SmallRng::seed_from_u64(31);
    for (frequency, edges) in [(14, 300), (40, 60), (128, 12)] {
        let dome = dome(frequency);
        for _ in 0..edges {
            let node = dome.node(id(rng.random_range(0..dome.node_count() as u32)));
            let neighbours = dome.neighbours(node.id);
            let other = dome.node(neighbours[rng.random_range(0..neighbours.len())]);
            let midpoint = node.unit + other.unit;
            check_direction(&dome, &midpoint);
            for nudge in NUDGES {
                check_direction(&dome, &(midpoint + (node.unit - other.unit) * nudge));
                check_direction(&dome, &(midpoint - (node.unit - other.unit) * nudge));
            }
        }
    }
}

#[test]
fn exhaustive_small_domes_match_brute_force() {
    let mut rng = SmallRng::seed_from_u64(0x5e5_d0e);
    for frequency in 1..=8 {
        let dome = dome(frequency);
        let spacing_rad = (63.43 / f64::from(frequency)).to_radians();
        // Perturbed node directions, from rounding-sized to half an edge.
        for node in dome.nodes() {
            for scale in [1e-15, 1e-9, 1e-4, 0.1 * spacing_rad, 0.3 * spacing_rad, 0.5 * spacing_rad] {
                for _ in 0..3 {
                    check_direction(&dome, &(node.unit + random_offset(&mut rng, scale)));
                }
            }
        }
        // Points equidistant from the two ends of every edge: the chord midpoint on the sphere,
        // the (az, el) midpoint for the AzEl metric, and nudges either side of both.
        for node in dome.nodes() {
            for &other in dome.neighbours(node.id).iter().filter(|&&other| other > node.id) {
                let other = dome.node(other);
                let midpoint = node.unit + other.unit;
                check_direction(&dome, &midpoint);
                check_direction(&dome, &(midpoint * 1e-200));
                for nudge in NUDGES {
                    check_direction(&dome, &(midpoint + (node.unit - other.unit) * nudge));
                    check_direction(&dome, &(midpoint - (node.unit - other.unit) * nudge));
                }
                let mut daz_deg = other.az_deg - node.az_deg;
                if daz_deg > 180.0 {
                    daz_deg -= 360.0;
                } else if daz_deg < -180.0 {
                    daz_deg += 360.0;
                }
                let (mid_az_deg, mid_el_deg) = (node.az_deg + daz_deg / 2.0, (node.el_deg + other.el_deg) / 2.0);
                check_az_el(&dome, mid_az_deg, mid_el_deg);
                check_direction(&dome, &unit_from_az_el(mid_az_deg, mid_el_deg));
            }
        }
        // Face centroids: equidistant (up to the projection) from three nodes.
        for &[a, b, c] in dome.faces() {
            let [a, b, c] = [a, b, c].map(|id| dome.node(id));
            let centroid = a.unit + b.unit + c.unit;
            check_direction(&dome, &centroid);
            let (az_deg, el_deg) = ses_dome::az_el_from_unit(&centroid);
            check_az_el(&dome, az_deg, el_deg);
            // Circumcentre: exactly equidistant from the three corners on the sphere.
            let circumcentre = (b.unit - a.unit).cross(&(c.unit - a.unit));
            check_direction(&dome, &circumcentre);
        }
    }
}

#[test]
fn five_neighbour_nodes_and_seams_match_brute_force() {
    let mut rng = SmallRng::seed_from_u64(12);
    for frequency in (1..=8).chain([14, 21, 40, 128]) {
        let dome = dome(frequency);
        for direction in special_directions() {
            check_direction(&dome, &direction);
            let (az_deg, el_deg) = ses_dome::az_el_from_unit(&direction);
            check_az_el(&dome, az_deg, el_deg);
        }
        for az_deg in [180.0, -180.0, 179.9999, -179.9999, 540.0, -900.0, 1e12, -1e300] {
            for el_deg in [-95.0, -90.0, -45.0, 0.0, 45.0, 90.0, 1e300] {
                check_az_el(&dome, az_deg, el_deg);
            }
        }
        let corners: Vec<_> = dome.nodes().iter().filter(|n| dome.neighbours(n.id).len() == 5).cloned().collect();
        assert_eq!(corners.len(), 12);
        let spacing_rad = (63.43 / f64::from(frequency)).to_radians();
        // Fewer samples on the fine dome, where each brute-force scan is 163,842 nodes.
        let samples = if frequency > 100 { 2 } else { 20 };
        for corner in &corners {
            check_direction(&dome, &corner.unit);
            for scale in [1e-12, 1e-6, 0.2 * spacing_rad, 0.5 * spacing_rad, spacing_rad] {
                for _ in 0..samples {
                    let direction = corner.unit + random_offset(&mut rng, scale);
                    check_direction(&dome, &direction);
                    let (az_deg, el_deg) = ses_dome::az_el_from_unit(&direction);
                    check_az_el(&dome, az_deg, el_deg);
                }
            }
        }
    }
}

/// Random directions: uniform, plus a share on the seam and near the poles, at random scales.
fn check_random(dome: &Dome, count: usize, seed: u64) {
    let mut rng = SmallRng::seed_from_u64(seed);
    for k in 0..count {
        let direction = match k % 8 {
            // On the azimuth seam, any elevation.
            0 => unit_from_az_el(
                if rng.random::<bool>() { 180.0 } else { -180.0 + 1e-9 },
                rng.random::<f64>() * 180.0 - 90.0,
            ),
            // Within two degrees of either pole.
            1 => {
                let pole_sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
                unit_from_az_el(rng.random::<f64>() * 360.0 - 180.0, pole_sign * (88.0 + 2.0 * rng.random::<f64>()))
            }
            // A huge or tiny vector.
            2 => random_unit(&mut rng) * 10f64.powi(rng.random_range(-300..=300)),
            _ => random_unit(&mut rng),
        };
        check_direction(dome, &direction);
        if k % 4 == 0 {
            let az_deg = rng.random::<f64>() * 720.0 - 360.0;
            let el_deg = rng.random::<f64>() * 180.0 - 90.0;
            check_az_el(dome, az_deg, el_deg);
        }
    }
}

#[test]
fn random_directions_on_small_domes_match_brute_force() {
    for frequency in 1..=8 {
        check_random(&dome(frequency), RANDOM_PER_SMALL_DOME, u64::from(frequency));
    }
}

#[test]
fn random_directions_at_the_default_frequency_match_brute_force() {
    check_random(&dome(14), RANDOM_AT_DEFAULT, 14);
}

#[test]
fn random_directions_on_a_fine_dome_match_brute_force() {
    check_random(&dome(128), RANDOM_AT_128, 128);
}

/// Domes from N = 21 on look past their fence tables to the lattice first.
#[test]
fn random_directions_on_domes_that_use_the_lattice_match_brute_force() {
    for frequency in [21, 40] {
        check_random(&dome(frequency), RANDOM_ON_LATTICE_DOMES, u64::from(frequency));
    }
}

#[test]
fn over_a_million_random_directions_are_checked() {
    let total = 8 * RANDOM_PER_SMALL_DOME + RANDOM_AT_DEFAULT + RANDOM_AT_128 + 2 * RANDOM_ON_LATTICE_DOMES;
    assert!(total >= 1_000_000, "{total}");
}

/// The dome shared by the property tests.
fn default_dome() -> &'static Dome {
    static DOME: OnceLock<Dome> = OnceLock::new();
    DOME.get_or_init(|| dome(14))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2_000))]

    /// Any f64 pair at all, NaN and infinities included: no panic; a valid id and the
    /// reference answer for finite angles, an error for the others.
    #[test]
    fn any_az_el_is_answered_without_panic(az_deg in proptest::num::f64::ANY, el_deg in proptest::num::f64::ANY) {
        let dome = default_dome();
        for metric in METRICS {
            match dome.nearest_az_el(az_deg, el_deg, metric) {
                Ok(id) => prop_assert!(id.index() < dome.node_count()),
                Err(_) => prop_assert!(!(az_deg.is_finite() && el_deg.is_finite())),
            }
        }
        check_az_el(dome, az_deg, el_deg);
    }

    /// Any vector at all: no panic and the brute-force answer.
    #[test]
    fn any_direction_matches_brute_force(
        x in proptest::num::f64::ANY,
        y in proptest::num::f64::ANY,
        z in proptest::num::f64::ANY,
    ) {
        check_direction(default_dome(), &Vector3::new(x, y, z));
    }

    /// Ordinary angles, where the answer must also be close.
    #[test]
    fn nearest_node_is_close(az_deg in -180.0..=180.0_f64, el_deg in -90.0..=90.0_f64) {
        let dome = default_dome();
        let id = dome.nearest_az_el(az_deg, el_deg, Metric::Sphere).expect("a direction");
        let angle_deg = dome.node(id).unit.angle(&unit_from_az_el(az_deg, el_deg)).to_degrees();
        // No point on the N = 14 dome is farther than about 0.6 of the longest edge from a node.
        prop_assert!(angle_deg < 3.5, "{angle_deg}");
    }
}
