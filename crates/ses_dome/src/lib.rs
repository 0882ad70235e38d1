//! Geodesic dome of the Sensory Ego-Sphere: node ids, neighbours, rings and direction-to-node lookup.
//!
//! The dome is an icosahedron whose faces are split by Class I subdivision of frequency `N`
//! and whose vertices are projected onto the unit sphere (spec section 2). It has
//! `10 N^2 + 2` nodes, `30 N^2` edges and `20 N^2` faces; twelve nodes (the icosahedron's
//! corners) have five neighbours, the others six. One corner sits at the zenith, one at the
//! nadir.
//!
//! Frames and angles follow REP-103: x forward, y left, z up; azimuth in degrees, 0 straight
//! ahead, positive to the left, in (-180, 180]; elevation in degrees, positive up, in
//! [-90, 90].
//!
//! # Example
//! ```
//! use ses_dome::{Dome, Metric};
//! let dome = Dome::new(14).unwrap();
//! assert_eq!(dome.node_count(), 1962);
//! let ahead = dome.nearest_az_el(0.0, 0.0, Metric::Sphere).unwrap();
//! let node = dome.node(ahead);
//! assert!(node.az_deg.abs() < 3.0 && node.el_deg.abs() < 3.0);
//! ```

mod geometry;

pub use geometry::{az_el_from_unit, unit_from_az_el, wrap_az_deg};

use nalgebra::Vector3;

/// Largest frequency a dome may have (655,362 nodes).
pub const MAX_FREQUENCY: u32 = 256;

/// A dome's subdivision frequency N, in `1..=MAX_FREQUENCY`: each edge of the icosahedron is
/// split into N, giving `10 N^2 + 2` nodes (the seed's ISAC dome is N = 14).
///
/// # Example
/// ```
/// use ses_dome::Frequency;
/// let n = Frequency::try_from(14).unwrap();
/// assert_eq!((n.get(), n.node_count()), (14, 1962));
/// assert!(Frequency::try_from(0).is_err());
/// assert!(Frequency::try_from(257).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "u32", into = "u32")]
pub struct Frequency(u32);

impl Frequency {
    /// The seed's dome, N = 14 (1,962 nodes).
    pub const SEED: Self = Self(14);

    /// N as a number.
    #[must_use]
    pub const fn get(self) -> u32 {
        self.0
    }

    /// Number of nodes, `10 N^2 + 2`.
    #[must_use]
    pub const fn node_count(self) -> usize {
        node_count_for(self.0)
    }
}

impl Default for Frequency {
    fn default() -> Self {
        Self::SEED
    }
}

#[cfg(feature = "schema")]
impl schemars::JsonSchema for Frequency {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Frequency".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "The dome's frequency N: 10 N^2 + 2 nodes.",
            "type": "integer",
            "minimum": 1,
            "maximum": MAX_FREQUENCY,
        })
    }
}

impl TryFrom<u32> for Frequency {
    type Error = DomeError;

    fn try_from(n: u32) -> Result<Self, DomeError> {
        if (1..=MAX_FREQUENCY).contains(&n) { Ok(Self(n)) } else { Err(DomeError::Frequency(n)) }
    }
}

impl From<Frequency> for u32 {
    fn from(n: Frequency) -> u32 {
        n.0
    }
}

impl std::fmt::Display for Frequency {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Number of nodes of a dome of frequency `n`: `10 n^2 + 2`.
#[must_use]
pub const fn node_count_for(frequency: u32) -> usize {
    10 * (frequency as usize) * (frequency as usize) + 2
}

/// Number of edges of a dome of frequency `n`: `30 n^2`.
#[must_use]
pub const fn edge_count_for(frequency: u32) -> usize {
    30 * (frequency as usize) * (frequency as usize)
}

/// Number of triangular faces of a dome of frequency `n`: `20 n^2`.
#[must_use]
pub const fn face_count_for(frequency: u32) -> usize {
    20 * (frequency as usize) * (frequency as usize)
}

impl From<std::convert::Infallible> for DomeError {
    fn from(never: std::convert::Infallible) -> Self {
        match never {}
    }
}

/// Why a dome could not be built, or an index or a direction was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DomeError {
    /// The frequency is outside `1..=MAX_FREQUENCY`.
    #[error("dome frequency {0} is out of range: expected 1..={MAX_FREQUENCY}")]
    Frequency(u32),
    /// A vector with no direction (zero, or a non-finite component), or a non-finite angle.
    #[error("({x}, {y}, {z}) has no direction: expected a finite, non-zero vector (or finite angles)")]
    Direction {
        /// First component (or the azimuth).
        x: f64,
        /// Second component (or the elevation).
        y: f64,
        /// Third component.
        z: f64,
    },
    /// A node id is not below the dome's node count.
    #[error("node id {id} does not exist: the dome has {count} nodes")]
    NodeId {
        /// The refused id.
        id: u32,
        /// How many nodes the dome has.
        count: usize,
    },
}

/// Identifier of a dome node, `0..node_count`. Node 0 is the zenith; ids follow the seed's
/// `(i, j)` order (ring from the zenith, then azimuth rank), so the nadir is the last id.
///
/// Made by a dome ([`Dome::node_id`] checks a raw number against that dome, and every query
/// returns ids of its own dome) or, from a raw number, by `NodeId::try_from`, which checks it
/// against the largest dome ([`MAX_FREQUENCY`]).
///
/// # Example
/// ```
/// use ses_dome::{Dome, NodeId};
/// let dome = Dome::new(2).unwrap();
/// let node = dome.node_id(41).unwrap();
/// assert_eq!(node.get(), 41);
/// assert!(dome.node_id(42).is_err(), "the dome has 42 nodes");
/// assert!(NodeId::try_from(u32::MAX).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "u32", into = "u32")]
pub struct NodeId(u32);

impl NodeId {
    /// An id known to be below the node count of a dome this crate built.
    pub(crate) const fn new(raw: u32) -> Self {
        Self(raw)
    }

    /// The id as an index into per-node arrays.
    #[must_use]
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// The id as a number.
    #[must_use]
    pub const fn get(self) -> u32 {
        self.0
    }
}

impl TryFrom<u32> for NodeId {
    type Error = DomeError;

    /// A raw id, checked against the largest dome: below `node_count_for(MAX_FREQUENCY)`.
    fn try_from(raw: u32) -> Result<Self, DomeError> {
        let count = node_count_for(MAX_FREQUENCY);
        if (raw as usize) < count { Ok(Self(raw)) } else { Err(DomeError::NodeId { id: raw, count }) }
    }
}

impl From<NodeId> for u32 {
    fn from(id: NodeId) -> u32 {
        id.0
    }
}

impl std::fmt::Display for NodeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// How the distance between two directions is measured (spec option `metric`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Great-circle angle in degrees (default; the seed's future work, ch. VI).
    #[default]
    Sphere,
    /// Euclidean distance in (azimuth, elevation) degrees, azimuth difference wrapped into
    /// [-180, 180] (the seed's footnote 2).
    #[serde(rename = "azel")]
    AzEl,
}

/// One node of the dome.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The node's id.
    pub id: NodeId,
    /// Unit vector in the SES frame.
    pub unit: Vector3<f64>,
    /// Azimuth in degrees, (-180, 180]; 0 at the poles.
    pub az_deg: f64,
    /// Elevation in degrees, [-90, 90].
    pub el_deg: f64,
    /// The seed's `i`: hop distance from the zenith node, `0..=3N`.
    pub ring: u32,
    /// The seed's `j`: rank by azimuth (ascending, ties by id) within ring `i`.
    pub rank: u32,
}

/// A node reached by a k-ring neighbourhood query, with its hop count `E(j, k)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RingNode {
    /// The node reached.
    pub node: NodeId,
    /// Edges between the centre and this node (0 for the centre itself).
    pub hops: u32,
}

/// Node, edge and spacing statistics of a dome (what `ses dome` prints).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DomeStats {
    /// Subdivision frequency N.
    pub frequency: u32,
    /// Number of nodes, `10 N^2 + 2`.
    pub nodes: usize,
    /// Number of edges, `30 N^2`.
    pub edges: usize,
    /// Number of faces, `20 N^2`.
    pub faces: usize,
    /// Nodes with five neighbours (12).
    pub five_neighbour_nodes: usize,
    /// Nodes with six neighbours.
    pub six_neighbour_nodes: usize,
    /// Shortest edge as a great-circle angle, degrees.
    pub edge_min_deg: f64,
    /// Mean edge great-circle angle, degrees.
    pub edge_mean_deg: f64,
    /// Longest edge as a great-circle angle, degrees.
    pub edge_max_deg: f64,
    /// Shortest edge measured in (az, el) space, degrees, over edges with both ends more than
    /// 10 degrees from the poles (the seed's way of measuring, where it is meaningful).
    pub edge_min_azel_deg: f64,
    /// Longest edge measured in (az, el) space, degrees, over the same edges.
    pub edge_max_azel_deg: f64,
    /// Number of rings `i` (3N + 1).
    pub rings: u32,
}

/// A geodesic dome of a given frequency. Immutable once built; cheap to share by reference.
#[derive(Debug, Clone)]
pub struct Dome {
    frequency: Frequency,
    nodes: Vec<Node>,
    /// Neighbour lists in CSR form: `neighbours[offsets[i]..offsets[i + 1]]`, sorted by id.
    neighbour_offsets: Vec<u32>,
    neighbours: Vec<NodeId>,
    faces: Vec<[NodeId; 3]>,
    locator: geometry::Locator,
}

/// A zero or non-finite vector has no direction.
fn check_direction(direction: &Vector3<f64>) -> Result<(), DomeError> {
    let [x, y, z] = [direction.x, direction.y, direction.z];
    if x.is_finite() && y.is_finite() && z.is_finite() && (x != 0.0 || y != 0.0 || z != 0.0) {
        Ok(())
    } else {
        Err(DomeError::Direction { x, y, z })
    }
}

impl Dome {
    /// Builds the dome of frequency `frequency`: a [`Frequency`], or a number in 1..=256.
    ///
    /// # Errors
    /// [`DomeError::Frequency`] when the frequency is 0 or above [`MAX_FREQUENCY`].
    pub fn new<F>(frequency: F) -> Result<Self, DomeError>
    where
        F: TryInto<Frequency>,
        DomeError: From<F::Error>,
    {
        let frequency: Frequency = frequency.try_into()?;
        let built = geometry::build(frequency.get())?;
        Ok(Self {
            frequency,
            nodes: built.nodes,
            neighbour_offsets: built.neighbour_offsets,
            neighbours: built.neighbours,
            faces: built.faces,
            locator: built.locator,
        })
    }

    /// The subdivision frequency N.
    #[must_use]
    pub fn frequency(&self) -> Frequency {
        self.frequency
    }

    /// Number of nodes, `10 N^2 + 2`.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// All nodes, indexed by id.
    #[must_use]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Validates a raw id.
    ///
    /// # Errors
    /// [`DomeError::NodeId`] when `id` is not below the node count.
    pub fn node_id(&self, id: u32) -> Result<NodeId, DomeError> {
        if (id as usize) < self.nodes.len() {
            Ok(NodeId::new(id))
        } else {
            Err(DomeError::NodeId { id, count: self.nodes.len() })
        }
    }

    /// The node with id `id`.
    ///
    /// # Panics
    /// When `id` does not belong to this dome (ids from [`Dome::node_id`] or from this dome's
    /// own queries always do).
    #[must_use]
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.index()]
    }

    /// The node's neighbours, sorted by id (five or six of them).
    #[must_use]
    pub fn neighbours(&self, id: NodeId) -> &[NodeId] {
        let start = self.neighbour_offsets[id.index()] as usize;
        let end = self.neighbour_offsets[id.index() + 1] as usize;
        &self.neighbours[start..end]
    }

    /// The triangular faces, each three node ids counter-clockwise seen from outside.
    #[must_use]
    pub fn faces(&self) -> &[[NodeId; 3]] {
        &self.faces
    }

    /// The node nearest a direction given as a (not necessarily unit) vector in the SES frame,
    /// under `metric`; ties go to the lowest id. Runs in constant time (no scan of all nodes)
    /// and always equals [`Dome::nearest_brute_force`].
    ///
    /// # Errors
    /// [`DomeError::Direction`] for a zero or non-finite vector, which has no direction.
    pub fn nearest(&self, direction: &Vector3<f64>, metric: Metric) -> Result<NodeId, DomeError> {
        check_direction(direction)?;
        Ok(geometry::nearest(self, direction, metric))
    }

    /// [`Dome::nearest`], searched from node `hint`: the same answer for any hint, found
    /// sooner when the hint is the answer or next to it (a direction that moves a little
    /// between queries, a sweep along a band). Under [`Metric::AzEl`] the hint is not used.
    ///
    /// # Errors
    /// [`DomeError::Direction`] for a zero or non-finite vector.
    pub fn nearest_from(&self, hint: NodeId, direction: &Vector3<f64>, metric: Metric) -> Result<NodeId, DomeError> {
        check_direction(direction)?;
        Ok(geometry::nearest_from(self, hint, direction, metric))
    }

    /// The node nearest (azimuth, elevation) in degrees, under `metric`: the azimuth is
    /// wrapped, the elevation clamped to [-90, 90].
    ///
    /// # Errors
    /// [`DomeError::Direction`] for a non-finite angle.
    pub fn nearest_az_el(&self, az_deg: f64, el_deg: f64, metric: Metric) -> Result<NodeId, DomeError> {
        if !(az_deg.is_finite() && el_deg.is_finite()) {
            return Err(DomeError::Direction { x: az_deg, y: el_deg, z: f64::NAN });
        }
        Ok(geometry::nearest_az_el(self, az_deg, el_deg, metric))
    }

    /// Reference implementation of [`Dome::nearest`]: scans every node.
    ///
    /// # Errors
    /// [`DomeError::Direction`] for a zero or non-finite vector.
    pub fn nearest_brute_force(&self, direction: &Vector3<f64>, metric: Metric) -> Result<NodeId, DomeError> {
        check_direction(direction)?;
        Ok(geometry::nearest_brute_force(self, direction, metric))
    }

    /// Every node's id, in order.
    pub fn node_ids(&self) -> impl ExactSizeIterator<Item = NodeId> + '_ {
        self.nodes.iter().map(|node| node.id)
    }

    /// Distance in degrees between two nodes under `metric`.
    #[must_use]
    pub fn distance_deg(&self, a: NodeId, b: NodeId, metric: Metric) -> f64 {
        geometry::node_distance_deg(self.node(a), self.node(b), metric)
    }

    /// Every node within `max_hops` edges of `centre` (breadth-first), the centre first, then
    /// by hop count, then by id.
    #[must_use]
    pub fn ring_neighbourhood(&self, centre: NodeId, max_hops: u32) -> Vec<RingNode> {
        geometry::ring_neighbourhood(self, centre, max_hops)
    }

    /// Node, edge and spacing statistics.
    #[must_use]
    pub fn stats(&self) -> DomeStats {
        geometry::stats(self)
    }
}
