//! Geometry behind [`crate::Dome`]: angle conversions, the build, distances, the
//! direction-to-node locators, k-ring neighbourhoods and statistics.
//!
//! The pieces live in submodules: [`mesh`] builds the subdivided icosahedron and its id order,
//! [`sphere`] finds the nearest node by great-circle angle, [`azel`] by (az, el) distance.
//! This module holds what they share and what `lib.rs` calls.

mod azel;
mod lattice;
mod mesh;
mod sphere;

use nalgebra::Vector3;

use crate::{Dome, DomeError, DomeStats, MAX_FREQUENCY, Metric, Node, NodeId, RingNode};

/// Azimuth and elevation in degrees of a direction in the SES frame.
///
/// Azimuth is in (-180, 180], 0 straight ahead (+x), positive to the left (+y), and 0 when the
/// direction has no horizontal part (the poles). Elevation is in [-90, 90]. The vector need not
/// be unit length; a zero vector gives (0, 0) and a non-finite one gives NaNs.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// let (az_deg, el_deg) = ses_dome::az_el_from_unit(&Vector3::new(0.0, 1.0, 1.0));
/// assert!((az_deg - 90.0).abs() < 1e-12 && (el_deg - 45.0).abs() < 1e-12);
/// ```
#[must_use]
pub fn az_el_from_unit(unit: &Vector3<f64>) -> (f64, f64) {
    let (x, y, z) = (unit.x, unit.y, unit.z);
    // The plain square root is as accurate as hypot while the squares stay far from overflow
    // and underflow, and much cheaper; hypot takes the extremes. atan2 is scale-free.
    let horizontal_sq = x * x + y * y;
    let horizontal = if horizontal_sq > 1e-290 && horizontal_sq < 1e290 { horizontal_sq.sqrt() } else { x.hypot(y) };
    let el_deg = z.atan2(horizontal).to_degrees().clamp(-90.0, 90.0);
    let az_deg = if horizontal == 0.0 { 0.0 } else { wrap_turn_az_deg(y.atan2(x).to_degrees()) };
    (az_deg, el_deg)
}

/// Unit vector in the SES frame for (azimuth, elevation) in degrees: x forward, y left, z up.
///
/// Elevation is not clamped: values outside [-90, 90] go over the pole.
///
/// # Example
/// ```
/// let left = ses_dome::unit_from_az_el(90.0, 0.0);
/// assert!(left.x.abs() < 1e-15 && (left.y - 1.0).abs() < 1e-15 && left.z == 0.0);
/// ```
#[must_use]
pub fn unit_from_az_el(az_deg: f64, el_deg: f64) -> Vector3<f64> {
    let (sin_az, cos_az) = az_deg.to_radians().sin_cos();
    let (sin_el, cos_el) = el_deg.to_radians().sin_cos();
    Vector3::new(cos_el * cos_az, cos_el * sin_az, sin_el)
}

/// Wraps an azimuth in degrees into (-180, 180]. Exact for every finite input (no rounding);
/// NaN and infinities give NaN.
///
/// # Example
/// ```
/// assert_eq!(ses_dome::wrap_az_deg(-180.0), 180.0);
/// assert_eq!(ses_dome::wrap_az_deg(540.0), 180.0);
/// assert_eq!(ses_dome::wrap_az_deg(-190.0), 170.0);
/// ```
#[must_use]
pub fn wrap_az_deg(az_deg: f64) -> f64 {
    // `%` on floats is exact, and the +-360 in `wrap_turn_az_deg` is exact by Sterbenz's lemma.
    // Below a full turn (nearly every azimuth a sensor reports) the remainder returns its
    // argument bit for bit, and it costs more than the rest of the wrap.
    if az_deg.abs() < 360.0 {
        return wrap_turn_az_deg(az_deg);
    }
    wrap_turn_az_deg(az_deg % 360.0)
}

/// Wraps an azimuth within a turn of the range, (-540, 540), into (-180, 180]: what atan2
/// gives after conversion to degrees, without the cost of a remainder.
#[inline]
fn wrap_turn_az_deg(az_deg: f64) -> f64 {
    let wrapped = if az_deg > 180.0 {
        az_deg - 360.0
    } else if az_deg <= -180.0 {
        az_deg + 360.0
    } else {
        az_deg
    };
    // Adding +0 turns -0 into +0, so equal angles have equal bits.
    wrapped + 0.0
}

/// Wraps an azimuth difference of two azimuths in (-180, 180] into [-180, 180].
#[inline]
fn wrap_az_difference_deg(daz_deg: f64) -> f64 {
    if daz_deg > 180.0 {
        daz_deg - 360.0
    } else if daz_deg < -180.0 {
        daz_deg + 360.0
    } else {
        daz_deg
    }
}

/// Squared (az, el) distance in degrees^2, the one expression every AzEl comparison uses (so the
/// fast path and brute force break ties identically).
#[inline]
fn az_el_distance_sq_deg2(az_a_deg: f64, el_a_deg: f64, az_b_deg: f64, el_b_deg: f64) -> f64 {
    let daz_deg = wrap_az_difference_deg(az_a_deg - az_b_deg);
    let del_deg = el_a_deg - el_b_deg;
    daz_deg * daz_deg + del_deg * del_deg
}

/// Score of a node for a normalised query under the sphere metric: their dot product (larger is
/// nearer). The one expression every Sphere comparison uses.
#[inline]
fn sphere_score(unit: &[f64; 3], query: &[f64; 3]) -> f64 {
    unit[0] * query[0] + unit[1] * query[1] + unit[2] * query[2]
}

/// The normalised query for the sphere metric, or `None` for a zero or non-finite direction.
///
/// Dividing by the largest component first keeps the squares from overflowing or underflowing.
fn sphere_query(direction: &Vector3<f64>) -> Option<[f64; 3]> {
    let (x, y, z) = (direction.x, direction.y, direction.z);
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return None;
    }
    let largest = x.abs().max(y.abs()).max(z.abs());
    if largest == 0.0 {
        return None;
    }
    let (sx, sy, sz) = (x / largest, y / largest, z / largest);
    let norm = (sx * sx + sy * sy + sz * sz).sqrt();
    Some([sx / norm, sy / norm, sz / norm])
}

/// The (az, el) query for the AzEl metric, or `None` for a zero or non-finite direction.
fn az_el_query(direction: &Vector3<f64>) -> Option<(f64, f64)> {
    let finite = direction.x.is_finite() && direction.y.is_finite() && direction.z.is_finite();
    let zero = direction.x == 0.0 && direction.y == 0.0 && direction.z == 0.0;
    (finite && !zero).then(|| az_el_from_unit(direction))
}

/// Everything [`Dome::new`] stores, as built by [`build`].
pub(crate) struct Built {
    /// Nodes by id.
    pub(crate) nodes: Vec<Node>,
    /// CSR offsets into `neighbours`, one per node plus one.
    pub(crate) neighbour_offsets: Vec<u32>,
    /// Neighbour ids, each node's run sorted by id.
    pub(crate) neighbours: Vec<NodeId>,
    /// Triangles, counter-clockwise seen from outside.
    pub(crate) faces: Vec<[NodeId; 3]>,
    /// Direction-to-node lookup tables.
    pub(crate) locator: Locator,
}

/// Lookup tables for [`Dome::nearest`], one set per metric.
#[derive(Clone)]
pub(crate) struct Locator {
    /// Great-circle metric: cube-map start table, then a hill-climb over neighbours.
    sphere: sphere::SphereLocator,
    /// (az, el) metric: bucket grid in (az, el) with per-cell seeds and an exact bounded scan.
    az_el: azel::AzElLocator,
}

impl std::fmt::Debug for Locator {
    // The tables are large and derived from the nodes; their sizes are what a reader wants.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Locator")
            .field("sphere_table_bytes", &self.sphere.table_bytes())
            .field("az_el_table_bytes", &self.az_el.table_bytes())
            .finish()
    }
}

/// Builds the dome of frequency `frequency`.
///
/// # Errors
/// [`DomeError::Frequency`] outside `1..=MAX_FREQUENCY`.
pub(crate) fn build(frequency: u32) -> Result<Built, DomeError> {
    if !(1..=MAX_FREQUENCY).contains(&frequency) {
        return Err(DomeError::Frequency(frequency));
    }
    let mesh = mesh::Mesh::build(frequency);
    let nodes: Vec<Node> = (0..mesh.units.len())
        .map(|index| {
            let unit = mesh.units[index];
            let (az_deg, el_deg) = mesh.az_el_deg[index];
            Node {
                id: NodeId(index as u32),
                unit: Vector3::new(unit[0], unit[1], unit[2]),
                az_deg,
                el_deg,
                ring: mesh.rings[index],
                rank: mesh.ranks[index],
            }
        })
        .collect();
    let sphere = sphere::SphereLocator::new(&mesh);
    // The sphere metric's nearest node seeds the (az, el) search: the same node or a close one
    // away from the poles.
    let az_el = azel::AzElLocator::new(frequency, &nodes, |az_deg, el_deg| {
        let direction = unit_from_az_el(az_deg, el_deg);
        sphere.nearest(&[direction.x, direction.y, direction.z], || sphere_query(&direction)).0
    });
    Ok(Built {
        nodes,
        neighbour_offsets: mesh.neighbour_offsets,
        neighbours: mesh.neighbours.into_iter().map(NodeId).collect(),
        faces: mesh.faces.into_iter().map(|[a, b, c]| [NodeId(a), NodeId(b), NodeId(c)]).collect(),
        locator: Locator { sphere, az_el },
    })
}

/// [`Dome::nearest`]: constant-time lookup, equal to [`nearest_brute_force`] for every input.
pub(crate) fn nearest(dome: &Dome, direction: &Vector3<f64>, metric: Metric) -> NodeId {
    match metric {
        Metric::Sphere => {
            dome.locator.sphere.nearest(&[direction.x, direction.y, direction.z], || sphere_query(direction))
        }
        Metric::AzEl => match az_el_query(direction) {
            Some((az_deg, el_deg)) => dome.locator.az_el.nearest(az_deg, el_deg),
            None => NodeId(0),
        },
    }
}

/// [`Dome::nearest_from`].
pub(crate) fn nearest_from(dome: &Dome, hint: NodeId, direction: &Vector3<f64>, metric: Metric) -> NodeId {
    match metric {
        Metric::Sphere => {
            let raw = [direction.x, direction.y, direction.z];
            dome.locator.sphere.nearest_from(hint.0, &raw, || sphere_query(direction))
        }
        Metric::AzEl => nearest(dome, direction, Metric::AzEl),
    }
}

/// [`Dome::nearest_az_el`]: wraps the azimuth, clamps the elevation; non-finite gives node 0.
///
/// Under [`Metric::AzEl`] the given angles are used as they are (no trip through a unit
/// vector), so the answer is the node minimising the documented (az, el) distance to exactly
/// `(wrap_az_deg(az_deg), el_deg.clamp(-90, 90))`.
pub(crate) fn nearest_az_el(dome: &Dome, az_deg: f64, el_deg: f64, metric: Metric) -> NodeId {
    if !(az_deg.is_finite() && el_deg.is_finite()) {
        return NodeId(0);
    }
    let az_deg = wrap_az_deg(az_deg);
    let el_deg = el_deg.clamp(-90.0, 90.0);
    match metric {
        Metric::Sphere => nearest(dome, &unit_from_az_el(az_deg, el_deg), Metric::Sphere),
        Metric::AzEl => dome.locator.az_el.nearest(az_deg, el_deg),
    }
}

/// [`Dome::nearest_brute_force`]: scans every node with the same scoring expressions as the
/// fast paths; ties keep the lowest id because the scan is in id order and only a strictly
/// better score replaces the best.
pub(crate) fn nearest_brute_force(dome: &Dome, direction: &Vector3<f64>, metric: Metric) -> NodeId {
    let mut best = NodeId(0);
    match metric {
        Metric::Sphere => {
            let Some(query) = sphere_query(direction) else { return best };
            let mut best_score = f64::NEG_INFINITY;
            for node in &dome.nodes {
                let score = sphere_score(&[node.unit.x, node.unit.y, node.unit.z], &query);
                if score > best_score {
                    best_score = score;
                    best = node.id;
                }
            }
        }
        Metric::AzEl => {
            let Some((az_deg, el_deg)) = az_el_query(direction) else { return best };
            let mut best_distance_sq = f64::INFINITY;
            for node in &dome.nodes {
                let distance_sq = az_el_distance_sq_deg2(az_deg, el_deg, node.az_deg, node.el_deg);
                if distance_sq < best_distance_sq {
                    best_distance_sq = distance_sq;
                    best = node.id;
                }
            }
        }
    }
    best
}

/// Distance in degrees between two nodes: great-circle angle, or (az, el) Euclidean distance
/// with the azimuth difference wrapped into [-180, 180].
pub(crate) fn node_distance_deg(a: &Node, b: &Node, metric: Metric) -> f64 {
    match metric {
        // atan2 of |a x b| and a . b stays accurate for tiny and near-180-degree angles.
        Metric::Sphere => a.unit.cross(&b.unit).norm().atan2(a.unit.dot(&b.unit)).to_degrees(),
        Metric::AzEl => az_el_distance_sq_deg2(a.az_deg, a.el_deg, b.az_deg, b.el_deg).sqrt(),
    }
}

/// [`Dome::ring_neighbourhood`]: breadth-first search level by level.
///
/// Each new level is the sorted, deduplicated neighbours of the previous level minus the two
/// levels before it (in a graph, a node's neighbours are one level up, the same level or one
/// level down), so the only allocations are the output and one scratch buffer. An id that does
/// not belong to the dome gives an empty list.
pub(crate) fn ring_neighbourhood(dome: &Dome, centre: NodeId, max_hops: u32) -> Vec<RingNode> {
    if centre.index() >= dome.nodes.len() {
        return Vec::new();
    }
    let mut reached = vec![RingNode { node: centre, hops: 0 }];
    let mut candidates: Vec<NodeId> = Vec::new();
    let mut previous_start = 0;
    let mut level_start = 0;
    for hops in 1..=max_hops {
        let level_end = reached.len();
        if level_start == level_end {
            break;
        }
        candidates.clear();
        for ring_node in &reached[level_start..level_end] {
            candidates.extend_from_slice(dome.neighbours(ring_node.node));
        }
        candidates.sort_unstable();
        candidates.dedup();
        for &candidate in &candidates {
            let in_level = |slice: &[RingNode]| slice.binary_search_by_key(&candidate, |r| r.node).is_ok();
            let seen = in_level(&reached[previous_start..level_start]) || in_level(&reached[level_start..level_end]);
            if !seen {
                reached.push(RingNode { node: candidate, hops });
            }
        }
        previous_start = level_start;
        level_start = level_end;
    }
    reached
}

/// [`Dome::stats`]: counts from the tables, spacing from every edge.
pub(crate) fn stats(dome: &Dome) -> DomeStats {
    // The seed's (az, el) spacing is only meaningful away from the poles, where azimuth degrees
    // shrink to nothing.
    const POLE_EXCLUSION_DEG: f64 = 10.0;
    let mut five = 0;
    let mut six = 0;
    let mut edges = 0_usize;
    let (mut min_deg, mut max_deg, mut sum_deg) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    let (mut min_az_el_deg, mut max_az_el_deg) = (f64::INFINITY, f64::NEG_INFINITY);
    for node in &dome.nodes {
        let neighbours = dome.neighbours(node.id);
        match neighbours.len() {
            5 => five += 1,
            6 => six += 1,
            _ => {}
        }
        for &other in neighbours.iter().filter(|&&other| other > node.id) {
            let other = dome.node(other);
            edges += 1;
            let angle_deg = node_distance_deg(node, other, Metric::Sphere);
            min_deg = min_deg.min(angle_deg);
            max_deg = max_deg.max(angle_deg);
            sum_deg += angle_deg;
            let away_from_poles = |n: &Node| 90.0 - n.el_deg.abs() > POLE_EXCLUSION_DEG;
            if away_from_poles(node) && away_from_poles(other) {
                let az_el_deg = node_distance_deg(node, other, Metric::AzEl);
                min_az_el_deg = min_az_el_deg.min(az_el_deg);
                max_az_el_deg = max_az_el_deg.max(az_el_deg);
            }
        }
    }
    let finite_or_zero = |x: f64| if x.is_finite() { x } else { 0.0 };
    DomeStats {
        frequency: dome.frequency.get(),
        nodes: dome.nodes.len(),
        edges,
        faces: dome.faces.len(),
        five_neighbour_nodes: five,
        six_neighbour_nodes: six,
        edge_min_deg: finite_or_zero(min_deg),
        edge_mean_deg: if edges == 0 { 0.0 } else { sum_deg / edges as f64 },
        edge_max_deg: finite_or_zero(max_deg),
        edge_min_azel_deg: finite_or_zero(min_az_el_deg),
        edge_max_azel_deg: finite_or_zero(max_az_el_deg),
        rings: dome.nodes.iter().map(|n| n.ring + 1).max().unwrap_or(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_az_deg_fast_path_is_the_remainder_path_bit_for_bit() {
        let mut x = -720.0_f64;
        let mut values = vec![-360.0, -359.999_999_999_999_9, -180.0, -0.0, 0.0, 180.0, 359.999_999_999_999_9, 360.0];
        while x <= 720.0 {
            values.push(x);
            x += 0.173_205_080_756_887_72;
        }
        for v in values {
            assert_eq!(wrap_az_deg(v).to_bits(), wrap_turn_az_deg(v % 360.0).to_bits(), "{v}");
        }
    }

    #[test]
    fn wrap_az_deg_lands_in_half_open_range() {
        let cases = [
            (0.0, 0.0),
            (-0.0, 0.0),
            (180.0, 180.0),
            (-180.0, 180.0),
            (540.0, 180.0),
            (-540.0, 180.0),
            (360.0, 0.0),
            (-360.0, 0.0),
            (190.0, -170.0),
            (-190.0, 170.0),
            (179.999_999, 179.999_999),
            (-179.999_999, -179.999_999),
            (720.5, 0.5),
        ];
        for (input, expected) in cases {
            let got = wrap_az_deg(input);
            assert!((got - expected).abs() < 1e-9, "wrap({input}) = {got}, expected {expected}");
            assert!(got > -180.0 && got <= 180.0);
        }
        assert_eq!(wrap_az_deg(-0.0).to_bits(), 0.0_f64.to_bits());
        for huge in [1e300, -1e300, f64::MAX, f64::MIN, 1e-300, -1e-300, 1e17 + 3.0] {
            let got = wrap_az_deg(huge);
            assert!(got > -180.0 && got <= 180.0, "wrap({huge}) = {got}");
        }
        assert!(wrap_az_deg(f64::NAN).is_nan());
        assert!(wrap_az_deg(f64::INFINITY).is_nan());
    }

    #[test]
    fn wrapping_within_a_turn_agrees_with_full_wrapping() {
        for k in -5399..5400 {
            let az_deg = f64::from(k) * 0.1 + 0.012_345;
            assert_eq!(wrap_turn_az_deg(az_deg).to_bits(), wrap_az_deg(az_deg).to_bits(), "{az_deg}");
        }
        for az_deg in [180.0, -180.0, 0.0, -0.0, 539.999, -539.999] {
            assert_eq!(wrap_turn_az_deg(az_deg).to_bits(), wrap_az_deg(az_deg).to_bits(), "{az_deg}");
        }
        assert_eq!(std::f64::consts::PI.to_degrees(), 180.0);
    }

    #[test]
    fn az_el_round_trips() {
        for az_step in -36..=36 {
            for el_step in -17..=17 {
                let az_deg = f64::from(az_step) * 5.0;
                let el_deg = f64::from(el_step) * 5.0;
                let (az_back, el_back) = az_el_from_unit(&unit_from_az_el(az_deg, el_deg));
                assert!((el_back - el_deg).abs() < 1e-9, "el {el_deg} -> {el_back}");
                let daz = wrap_az_difference_deg(az_back - wrap_az_deg(az_deg));
                assert!(daz.abs() < 1e-9, "az {az_deg} -> {az_back}");
                assert!(az_back > -180.0 && az_back <= 180.0);
            }
        }
    }

    #[test]
    fn poles_and_seam_have_defined_angles() {
        assert_eq!(az_el_from_unit(&Vector3::new(0.0, 0.0, 1.0)), (0.0, 90.0));
        assert_eq!(az_el_from_unit(&Vector3::new(0.0, 0.0, -1.0)), (0.0, -90.0));
        assert_eq!(az_el_from_unit(&Vector3::new(-0.0, -0.0, -3.0)), (0.0, -90.0));
        assert_eq!(az_el_from_unit(&Vector3::new(0.0, 0.0, 0.0)), (0.0, 0.0));
        // Straight behind is +180 whichever sign the zero y has.
        assert_eq!(az_el_from_unit(&Vector3::new(-1.0, 0.0, 0.0)).0, 180.0);
        assert_eq!(az_el_from_unit(&Vector3::new(-1.0, -0.0, 0.0)).0, 180.0);
        let (az_deg, el_deg) = az_el_from_unit(&Vector3::new(1e300, 1e300, 0.0));
        assert!((az_deg - 45.0).abs() < 1e-12 && el_deg == 0.0);
        let (az_deg, el_deg) = az_el_from_unit(&Vector3::new(0.0, -1e-310, 1e-310));
        assert!((az_deg + 90.0).abs() < 1e-12 && (el_deg - 45.0).abs() < 1e-12);
    }

    #[test]
    fn sphere_query_normalises_extreme_vectors() {
        for direction in
            [Vector3::new(1e300, -1e300, 1e300), Vector3::new(1e-320, 0.0, -1e-320), Vector3::new(3.0, 4.0, 0.0)]
        {
            let q = sphere_query(&direction).expect("finite non-zero");
            let norm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
            assert!((norm - 1.0).abs() < 1e-15);
        }
        assert!(sphere_query(&Vector3::zeros()).is_none());
        assert!(sphere_query(&Vector3::new(f64::NAN, 0.0, 1.0)).is_none());
        assert!(sphere_query(&Vector3::new(0.0, f64::INFINITY, 1.0)).is_none());
    }

    /// Frequencies for the structural checks: every small one and a few large ones.
    fn frequencies() -> impl Iterator<Item = u32> {
        (1..=10).chain([14, 64])
    }

    #[test]
    fn counts_match_the_formulas() {
        for frequency in frequencies().chain([crate::MAX_FREQUENCY]) {
            let started = std::time::Instant::now();
            let dome = Dome::new(frequency).expect("valid frequency");
            if frequency == crate::MAX_FREQUENCY {
                let elapsed = started.elapsed();
                println!("N = {frequency} build: {elapsed:?}, locator {:?}", dome.locator);
                // The build is done once; generous for a loaded machine, release takes under 1 s.
                assert!(elapsed.as_secs_f64() < 20.0);
            }
            let stats = dome.stats();
            assert_eq!(stats.nodes, crate::node_count_for(frequency), "N = {frequency}");
            assert_eq!(stats.edges, crate::edge_count_for(frequency), "N = {frequency}");
            assert_eq!(stats.faces, crate::face_count_for(frequency), "N = {frequency}");
            assert_eq!(dome.neighbours.len(), 2 * stats.edges);
            assert_eq!(stats.five_neighbour_nodes, 12, "N = {frequency}");
            assert_eq!(stats.six_neighbour_nodes, stats.nodes - 12, "N = {frequency}");
            assert_eq!(stats.rings, 3 * frequency + 1, "N = {frequency}");
            // Euler characteristic of a sphere.
            assert_eq!(stats.nodes + stats.faces, stats.edges + 2, "N = {frequency}");
        }
    }

    #[test]
    fn frequency_out_of_range_is_refused() {
        assert_eq!(Dome::new(0).err(), Some(DomeError::Frequency(0)));
        assert_eq!(Dome::new(257).err(), Some(DomeError::Frequency(257)));
        assert!(Dome::new(crate::MAX_FREQUENCY).is_ok());
    }

    #[test]
    fn neighbours_are_sorted_symmetric_and_distinct() {
        for frequency in frequencies() {
            let dome = Dome::new(frequency).expect("valid frequency");
            for node in dome.nodes() {
                let neighbours = dome.neighbours(node.id);
                assert!(neighbours.windows(2).all(|pair| pair[0] < pair[1]), "N = {frequency}, node {}", node.id);
                assert!(!neighbours.contains(&node.id));
                for &other in neighbours {
                    assert!(dome.neighbours(other).binary_search(&node.id).is_ok(), "{} - {other}", node.id);
                }
            }
        }
    }

    #[test]
    fn every_edge_is_in_exactly_two_faces_and_faces_face_outward() {
        for frequency in frequencies() {
            let dome = Dome::new(frequency).expect("valid frequency");
            let mut face_edges: Vec<(NodeId, NodeId)> = Vec::with_capacity(3 * dome.faces().len());
            for &[a, b, c] in dome.faces() {
                let [pa, pb, pc] = [a, b, c].map(|id| dome.node(id).unit);
                let outward = (pb - pa).cross(&(pc - pa)).dot(&(pa + pb + pc));
                assert!(outward > 0.0, "N = {frequency}: face {a} {b} {c} is clockwise");
                for (p, q) in [(a, b), (b, c), (c, a)] {
                    assert!(dome.neighbours(p).binary_search(&q).is_ok(), "face edge {p} - {q} is no edge");
                    face_edges.push((p.min(q), p.max(q)));
                }
            }
            face_edges.sort_unstable();
            let mut k = 0;
            while k < face_edges.len() {
                let run = face_edges[k..].iter().take_while(|&&e| e == face_edges[k]).count();
                assert_eq!(run, 2, "N = {frequency}: edge {:?} in {run} faces", face_edges[k]);
                k += run;
            }
            assert_eq!(face_edges.len() / 2, crate::edge_count_for(frequency));
        }
    }

    #[test]
    fn icosahedron_corners_are_63_43_degrees_apart() {
        let dome = Dome::new(1).expect("valid frequency");
        assert_eq!(dome.node_count(), 12);
        // The icosahedron's edge subtends atan(2) = 63.4349 degrees.
        let expected_deg = 2.0_f64.atan().to_degrees();
        for node in dome.nodes() {
            assert_eq!(dome.neighbours(node.id).len(), 5);
            for &other in dome.neighbours(node.id) {
                let angle_deg = dome.distance_deg(node.id, other, Metric::Sphere);
                assert!((angle_deg - expected_deg).abs() < 1e-9, "{angle_deg}");
            }
        }
        let stats = dome.stats();
        assert!((stats.edge_min_deg - 63.43).abs() < 0.01 && (stats.edge_max_deg - 63.43).abs() < 0.01);
        assert_eq!(Dome::new(2).expect("valid frequency").node_count(), 42);
    }

    #[test]
    fn ids_follow_ring_then_azimuth_with_zenith_first_and_nadir_last() {
        for frequency in frequencies() {
            let dome = Dome::new(frequency).expect("valid frequency");
            let nodes = dome.nodes();
            // Independent hop counts from the zenith.
            let mut hops = vec![u32::MAX; nodes.len()];
            let mut queue = std::collections::VecDeque::from([NodeId(0)]);
            hops[0] = 0;
            while let Some(v) = queue.pop_front() {
                for &w in dome.neighbours(v) {
                    if hops[w.index()] == u32::MAX {
                        hops[w.index()] = hops[v.index()] + 1;
                        queue.push_back(w);
                    }
                }
            }
            for (index, node) in nodes.iter().enumerate() {
                assert_eq!(node.id.index(), index);
                assert_eq!(node.ring, hops[index], "N = {frequency}, node {index}");
            }
            for pair in nodes.windows(2) {
                let (a, b) = (&pair[0], &pair[1]);
                if a.ring == b.ring {
                    assert!(a.az_deg <= b.az_deg, "N = {frequency}: {} before {}", a.id, b.id);
                    assert_eq!(b.rank, a.rank + 1);
                } else {
                    assert_eq!(b.ring, a.ring + 1);
                    assert_eq!(b.rank, 0);
                }
            }
            let zenith = &nodes[0];
            assert_eq!((zenith.unit.z, zenith.el_deg, zenith.az_deg, zenith.ring, zenith.rank), (1.0, 90.0, 0.0, 0, 0));
            let nadir = &nodes[nodes.len() - 1];
            assert_eq!((nadir.unit.z, nadir.el_deg, nadir.az_deg, nadir.ring), (-1.0, -90.0, 0.0, 3 * frequency));
            assert_eq!(nodes.iter().filter(|n| n.ring == 3 * frequency).count(), 1);
        }
    }

    #[test]
    fn nodes_are_unit_and_their_angles_match() {
        for frequency in frequencies() {
            let dome = Dome::new(frequency).expect("valid frequency");
            for node in dome.nodes() {
                assert!((node.unit.norm() - 1.0).abs() < 1e-15);
                assert!(node.az_deg > -180.0 && node.az_deg <= 180.0);
                assert!((-90.0..=90.0).contains(&node.el_deg));
                assert!((unit_from_az_el(node.az_deg, node.el_deg) - node.unit).norm() < 1e-14);
            }
        }
    }

    #[test]
    fn spacing_at_the_default_frequency() {
        let stats = Dome::new(14).expect("valid frequency").stats();
        println!("N = 14 stats: {stats:?}");
        assert!(stats.edge_min_deg > 3.7 && stats.edge_min_deg < 3.9, "{stats:?}");
        assert!(stats.edge_max_deg > 5.3 && stats.edge_max_deg < 5.5, "{stats:?}");
        assert!(stats.edge_mean_deg > stats.edge_min_deg && stats.edge_mean_deg < stats.edge_max_deg);
        assert!(stats.edge_min_azel_deg > 0.0 && stats.edge_max_azel_deg >= stats.edge_max_deg);
    }

    #[test]
    fn az_el_difference_wraps_across_the_seam() {
        let d = az_el_distance_sq_deg2(179.0, 0.0, -179.0, 0.0).sqrt();
        assert!((d - 2.0).abs() < 1e-12);
        let d = az_el_distance_sq_deg2(180.0, 0.0, 0.0, 0.0).sqrt();
        assert!((d - 180.0).abs() < 1e-12);
    }
}
