//! Nearest node by great-circle angle: a cube-map table gives a start node, a walk over the
//! nodes' Voronoi cells finishes (and in practice only confirms), and a hill-climb over mesh
//! neighbours settles the rare query the walk cannot decide.
//!
//! Why the climb is exact: the nearest node maximises the linear function `x . q` over the
//! node positions. When every mesh edge is convex (checked at build time, see
//! [`Mesh::min_convexity_margin`]), the mesh is the convex hull of the nodes, and on a convex
//! polytope a vertex that no neighbour beats is the global maximum (the simplex method's
//! stopping rule). Ties go to the lowest id: the climb orders nodes by (score, then lower id),
//! and the nodes sharing the top score lie on one face of the hull (a vertex, an edge or a
//! triangle), whose vertices are all neighbours of each other. The table only chooses where the
//! search starts, so its resolution and any rounding in it cost time, never correctness.
//!
//! Why the walk is exact: each node's [`Fence`] holds the planes between it and its neighbours;
//! a plane whose product with the query clears a margin proves, with the rounding bounded,
//! which of the two nodes scores strictly higher. The walk moves only to a neighbour proved
//! better and answers only when the node is proved better than every neighbour, which is the
//! climb's stopping rule; any plane within the margin (a tie, a query on a cell boundary)
//! hands the query to the climb, which also normalises it. The fences work on the raw query,
//! so the usual query never waits for a square root.
//!
//! Why a cube map: finding the query's cell takes one division and no search, where the
//! icosahedron's own faces need 20 dot products and a barycentric solve to get as far. The
//! table holds, for every vertex of a grid on each cube face, the node nearest that vertex;
//! the start is the node of the grid vertex nearest the query. With the grid at twice the
//! frequency, that node is the answer for about 72% of directions and a neighbour of it for
//! nearly all the rest: a walk of one fence, sometimes two.
//!
//! The speed comes from memory as much as arithmetic: a query reads one table entry, then
//! one fence (two cache lines, neighbour records included) per node it visits. Fences and
//! climb records are stored in cube-map (Morton) order, so a node's neighbours sit close.

use super::lattice::LatticeLocator;
use super::mesh::Mesh;
use super::sphere_score;
use crate::NodeId;

/// Convexity margin (edge-length-relative, see [`Mesh::min_convexity_margin`]) above which the
/// climb is trusted; rounding in a score is about 1e-16, far below any margin this size.
const MIN_TRUSTED_CONVEXITY_MARGIN: f64 = 1e-6;

/// Cube-map cells along each edge of a cube face, per unit of frequency. Twice the frequency
/// makes the largest cells (at the cube face centres) about 0.9 node spacings wide, and the
/// node of the nearest grid vertex the answer for about 72% of directions (81% at 3, 86% at 4,
/// which measured no faster: a second fence is a short walk, the larger table a longer one).
const CELLS_PER_FREQUENCY: usize = 2;

/// A plane of a fence decides when its dot product with the raw query is beyond this many
/// times the query's largest component, either way (see [`Fence`] for the proof).
const FENCE_SLACK: f64 = 4e-7;

/// Raw queries whose largest component lies outside this range skip the fences (their products
/// could overflow or lose digits to underflow) and take the climb, which normalises first.
const FENCE_RANGE: std::ops::RangeInclusive<f64> = 1e-100..=1e100;

/// Steps a walk over fences may take before handing over to the climb. The walk cannot
/// cycle (every step raises the score), and starts within a node or two of the answer; the
/// bound only keeps a slow path slow rather than long.
const MAX_FENCE_STEPS: usize = 16;

/// Fence tables larger than this are looked past: [`SphereLocator::nearest`] tries the
/// lattice first. A walk reads a start and a fence or two, faster than the lattice's
/// arithmetic while they stay in the cache, and slower once it waits for memory, which the
/// lattice's small tables do not (the figures: `docs/PERFORMANCE.md`). Half a typical
/// per-core L2 cache: from N = 21 on.
const LATTICE_ABOVE_FENCE_BYTES: usize = 512 * 1024;

/// Tables for the sphere metric.
#[derive(Debug, Clone)]
pub(super) struct SphereLocator {
    /// One record per node, in cube-map order (see [`SphereLocator::new`]).
    climb_nodes: Vec<ClimbNode>,
    /// Cube-map cells along each edge of a cube face.
    cells_per_edge: usize,
    /// Half of `cells_per_edge`, as the scale from [-1, 1] face coordinates to cells.
    half_cells_per_edge: f64,
    /// Record of the node nearest each vertex of the cube-map grid (`cells_per_edge + 1`
    /// squared per face), face by face, row by row.
    starts: Vec<u32>,
    /// Record of each node id, for climbs that start from a given node.
    record_of_id: Vec<u32>,
    /// Each record's fence.
    fences: Vec<Fence>,
    /// Whether the build proved the climb exact; when not, `nearest` scans (never seen for
    /// frequencies 1..=256, see the `every_frequency_is_convex` test).
    climb_is_exact: bool,
    /// The first try of [`SphereLocator::nearest`] for large domes (see
    /// [`LATTICE_ABOVE_FENCE_BYTES`]), when the climb is exact (its proofs rest on the same
    /// stopping rule).
    lattice: Option<LatticeLocator>,
}

/// A node as the climb scores it (its neighbours' records are in its [`Fence`]). Records are
/// stored in cube-map order, not id order (see [`SphereLocator::new`]), so they refer to each
/// other by record index.
#[derive(Debug, Clone, Copy)]
struct ClimbNode {
    /// Unit vector (bit-for-bit `Node::unit`).
    unit: [f64; 3],
    /// The node's id, for ties and for the answer.
    id: u32,
}

/// A node's Voronoi cell as seen by the walk: the plane between the node and each neighbour,
/// in `f32`, with the neighbours' records. Two cache lines.
///
/// Plane `j` is `d_j = u - u_j` (the node's unit vector less neighbour `j`'s) over the largest
/// component `L` of the node's differences, rounded to `f32`: each component within
/// `2^-24 + 2^-52` of the exact `d_j / L`. For a raw query `r` with largest component `m`, the
/// stored plane's product with `r` is then within `1.8e-7 m` of `d_j . r / L`, and its f64
/// evaluation within `1e-15 m` of that. A product above `4e-7 m` therefore gives
/// `d_j . r > 2e-7 L m`, and for the normalised query `q` (within 2e-15 of `r / |r|`,
/// `|r| <= sqrt(3) m`, `L >= |d_j| / sqrt(3)`) `d_j . q > 6e-8 |d_j|`, some 2e-10 at N = 256,
/// far above the 1e-15 rounding of two [`sphere_score`]s: the node's score strictly beats
/// neighbour `j`'s. A product below `-4e-7 m` proves neighbour `j`'s strictly better the same
/// way. A node that beats all its neighbours is the climb's answer (its stopping rule), and a
/// walk that only moves to strictly better neighbours ends there.
///
/// (Planes in `i16` would fit a cache line, but their rounding tilts each plane by about 3e-5
/// radians whatever the spacing: at N = 128 two percent of queries fell within that margin.)
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
struct Fence {
    /// One plane per neighbour; a five-neighbour node repeats its first neighbour.
    planes: [[f32; 3]; 6],
    /// The node's id, the answer.
    id: u32,
    /// Record indices of the neighbours, in the planes' order.
    neighbours: [u32; 6],
}

impl Fence {
    fn new(unit: &[f64; 3], neighbours: &[([f64; 3], u32)], id: u32) -> Self {
        let differences: Vec<[f64; 3]> =
            neighbours.iter().map(|(n, _)| [unit[0] - n[0], unit[1] - n[1], unit[2] - n[2]]).collect();
        let largest = differences.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
        let mut fence = Self { planes: [[0.0; 3]; 6], id, neighbours: [0; 6] };
        for j in 0..6 {
            let j_source = if j < neighbours.len() { j } else { 0 };
            fence.planes[j] = differences[j_source].map(|x| (x / largest) as f32);
            fence.neighbours[j] = neighbours[j_source].1;
        }
        fence
    }
}

impl SphereLocator {
    /// Builds the tables from a mesh.
    ///
    /// The records are sorted by the cube-map cell their node falls in, cells in Morton order
    /// face by face, so a node's neighbours and the corner nodes of a cell sit a few records
    /// apart: a query touches a handful of nearby cache lines rather than one per node. (In id
    /// order, a node's neighbours in the rings above and below are a whole ring away.)
    pub(super) fn new(mesh: &Mesh) -> Self {
        let cells_per_edge = CELLS_PER_FREQUENCY * mesh.frequency as usize;
        let node_count = mesh.units.len();
        let mut locator = Self {
            climb_nodes: Vec::new(),
            cells_per_edge,
            half_cells_per_edge: cells_per_edge as f64 / 2.0,
            starts: vec![0; 6 * (cells_per_edge + 1) * (cells_per_edge + 1)],
            record_of_id: Vec::new(),
            fences: Vec::new(),
            climb_is_exact: mesh.min_convexity_margin > MIN_TRUSTED_CONVEXITY_MARGIN,
            lattice: None,
        };
        if locator.climb_is_exact && node_count * std::mem::size_of::<Fence>() > LATTICE_ABOVE_FENCE_BYTES {
            locator.lattice = Some(LatticeLocator::new(mesh));
        }
        let order_key = |id: usize| {
            let (face, row, column) = locator.cell_of(&mesh.units[id]);
            ((face as u64) << 40) | morton(row as u32, column as u32)
        };
        let keys: Vec<u64> = (0..node_count).map(order_key).collect();
        let mut ids: Vec<u32> = (0..node_count as u32).collect();
        ids.sort_unstable_by_key(|&id| (keys[id as usize], id));
        let mut record_of_id = vec![0_u32; node_count];
        for (record, &id) in ids.iter().enumerate() {
            record_of_id[id as usize] = record as u32;
        }
        locator.climb_nodes = ids.iter().map(|&id| ClimbNode { unit: mesh.units[id as usize], id }).collect();
        locator.fences = ids
            .iter()
            .map(|&id| {
                let id = id as usize;
                let run =
                    &mesh.neighbours[mesh.neighbour_offsets[id] as usize..mesh.neighbour_offsets[id + 1] as usize];
                let neighbours: Vec<([f64; 3], u32)> =
                    run.iter().map(|&n| (mesh.units[n as usize], record_of_id[n as usize])).collect();
                Fence::new(&mesh.units[id], &neighbours, id as u32)
            })
            .collect();
        // Each grid vertex's node is the climb's answer for the vertex, climbing from the
        // previous vertex's answer, which is next door: a walk across the sphere, a step or two
        // per vertex.
        let mut previous = 0;
        let scale = 2.0 / cells_per_edge as f64;
        let vertices_per_edge = cells_per_edge + 1;
        for face in 0..6 {
            for row in 0..vertices_per_edge {
                for column in 0..vertices_per_edge {
                    let point = cube_point(face, column as f64 * scale - 1.0, row as f64 * scale - 1.0);
                    let length = (point[0] * point[0] + point[1] * point[1] + point[2] * point[2]).sqrt();
                    let point = point.map(|x| x / length);
                    previous = locator.climb(previous, &point);
                    locator.starts[(face * vertices_per_edge + row) * vertices_per_edge + column] = previous;
                }
            }
        }
        locator.record_of_id = record_of_id;
        locator
    }

    /// Bytes held by the tables.
    pub(super) fn table_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.climb_nodes.len() * std::mem::size_of::<ClimbNode>()
            + self.starts.len() * std::mem::size_of::<u32>()
            + self.record_of_id.len() * std::mem::size_of::<u32>()
            + self.fences.len() * std::mem::size_of::<Fence>()
            + self.lattice.as_ref().map_or(0, LatticeLocator::table_bytes)
    }

    /// The node nearest `direction` (any vector), ties to the lowest id; `query()` gives the
    /// direction normalised (`None` when it is zero or not finite: node 0), and is called only
    /// when the fences leave the answer to the climb.
    ///
    /// The lattice lookup answers nearly every finite, non-zero query; the rest walk from the
    /// node it reached, or from the node nearest the cube-map grid vertex nearest `direction`.
    #[inline]
    pub(super) fn nearest(&self, direction: &[f64; 3], query: impl FnOnce() -> Option<[f64; 3]>) -> NodeId {
        match &self.lattice {
            Some(lattice) => match lattice.nearest(direction) {
                Ok(id) => NodeId(id),
                Err(hint) => self.nearest_after_lattice(hint, direction, query),
            },
            None => self.nearest_from_record(self.starts[self.vertex_of(direction)], direction, query),
        }
    }

    /// The walk and climb for what the lattice left, from the node it reached if any; kept out
    /// of line so the lattice's path stays short.
    #[cold]
    #[inline(never)]
    fn nearest_after_lattice(
        &self,
        hint: Option<u32>,
        direction: &[f64; 3],
        query: impl FnOnce() -> Option<[f64; 3]>,
    ) -> NodeId {
        let start = match hint {
            Some(id) => self.record_of_id[id as usize],
            None => self.starts[self.vertex_of(direction)],
        };
        self.nearest_from_record(start, direction, query)
    }

    /// [`SphereLocator::nearest`], starting from node `hint` instead of the table's start: the
    /// answer does not depend on where the search starts (see the module docs), so only the
    /// time does, short when the hint is the answer or next to it. An id out of range starts
    /// from the table.
    #[inline]
    pub(super) fn nearest_from(
        &self,
        hint: u32,
        direction: &[f64; 3],
        query: impl FnOnce() -> Option<[f64; 3]>,
    ) -> NodeId {
        let record = match self.record_of_id.get(hint as usize) {
            Some(&record) => record,
            None => self.starts[self.vertex_of(direction)],
        };
        self.nearest_from_record(record, direction, query)
    }

    #[inline]
    fn nearest_from_record(
        &self,
        record: u32,
        direction: &[f64; 3],
        query: impl FnOnce() -> Option<[f64; 3]>,
    ) -> NodeId {
        let record = if self.climb_is_exact {
            match self.walk(record, direction) {
                Ok(node) => return node,
                Err(record) => record,
            }
        } else {
            record
        };
        let Some(query) = query() else { return NodeId(0) };
        if !self.climb_is_exact {
            return self.scan(&query);
        }
        NodeId(self.climb_nodes[self.climb(record, &query) as usize].id)
    }

    /// Walks from record `start` over fences: while some plane proves a neighbour strictly
    /// better, to the neighbour of the least product (the planes share one scale, so roughly
    /// the best); `Ok` with the node once every plane proves it the
    /// answer; `Err` with the record reached when a plane cannot decide (the query within
    /// the margin of a cell boundary, an equidistant point, a direction out of
    /// [`FENCE_RANGE`] or not finite) or after [`MAX_FENCE_STEPS`].
    #[inline]
    fn walk(&self, start: u32, direction: &[f64; 3]) -> Result<NodeId, u32> {
        let [x, y, z] = *direction;
        let m = x.abs().max(y.abs()).max(z.abs());
        // `max` skips NaN; the sum is NaN when a component is (m in range: none infinite).
        if !FENCE_RANGE.contains(&m) || (x + y + z).is_nan() {
            return Err(start);
        }
        let threshold = FENCE_SLACK * m;
        let mut record = start;
        for _ in 0..MAX_FENCE_STEPS {
            let fence = &self.fences[record as usize];
            // All six products, then the least: no early exit, so they run in parallel.
            let mut least = f64::INFINITY;
            let mut worst = 0;
            for (j, p) in fence.planes.iter().enumerate() {
                let product = f64::from(p[0]) * x + f64::from(p[1]) * y + f64::from(p[2]) * z;
                if product < least {
                    least = product;
                    worst = j;
                }
            }
            if least > threshold {
                return Ok(NodeId(fence.id));
            }
            if least >= -threshold {
                return Err(record);
            }
            record = fence.neighbours[worst];
        }
        Err(record)
    }

    /// Every node, for a mesh whose convexity the build could not prove.
    fn scan(&self, query: &[f64; 3]) -> NodeId {
        let mut best = 0;
        let mut best_score = f64::NEG_INFINITY;
        for node in &self.climb_nodes {
            let score = sphere_score(&node.unit, query);
            if score > best_score || (score == best_score && node.id < best) {
                best_score = score;
                best = node.id;
            }
        }
        NodeId(best)
    }

    /// Index in `starts` of the grid vertex nearest `direction` on its cube face (any vector;
    /// a zero or non-finite one gives some valid vertex).
    #[inline]
    fn vertex_of(&self, direction: &[f64; 3]) -> usize {
        let (face, u, v) = self.face_coordinates(direction);
        let stride = self.cells_per_edge + 1;
        // Non-negative, so truncation after adding a half rounds; `as` saturates.
        let column = ((u + 0.5) as usize).min(self.cells_per_edge);
        let row = ((v + 0.5) as usize).min(self.cells_per_edge);
        (face * stride + row) * stride + column
    }

    /// Cube-map cell of `direction` (any vector; a zero or non-finite one gives some valid
    /// cell): face (+x, -x, +y, -y, +z, -z), row and column.
    #[inline]
    fn cell_of(&self, direction: &[f64; 3]) -> (usize, usize, usize) {
        let (face, u, v) = self.face_coordinates(direction);
        let last = self.cells_per_edge - 1;
        // `as` saturates and truncation is floor for non-negative values.
        (face, (v as usize).min(last), (u as usize).min(last))
    }

    /// Cube face of `direction` (+x, -x, +y, -y, +z, -z) and its coordinates on the face in
    /// cells, each in [0, cells_per_edge] (NaN for a zero or non-finite direction).
    #[inline]
    fn face_coordinates(&self, direction: &[f64; 3]) -> (usize, f64, f64) {
        let [x, y, z] = *direction;
        let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
        // Cube face by the dominant axis; (u, v) = the other two components over it.
        let (face, a, b, major) = if ax >= ay && ax >= az {
            (usize::from(x < 0.0), y, z, ax)
        } else if ay >= az {
            (2 + usize::from(y < 0.0), z, x, ay)
        } else {
            (4 + usize::from(z < 0.0), x, y, az)
        };
        let scale = self.half_cells_per_edge / major;
        // a / major and b / major are in [-1, 1].
        (face, a * scale + self.half_cells_per_edge, b * scale + self.half_cells_per_edge)
    }

    /// Steepest ascent of (score, then lower id) over mesh neighbours from record `start`;
    /// returns the final record.
    ///
    /// Plain branches rather than selects: the start is usually the answer, so "this neighbour
    /// is better" is usually false and well predicted, and the six comparisons run in parallel.
    #[inline]
    fn climb(&self, start: u32, query: &[f64; 3]) -> u32 {
        let mut best = start;
        let mut best_node = &self.climb_nodes[best as usize];
        let mut best_score = sphere_score(&best_node.unit, query);
        loop {
            let (mut next, mut next_node, mut next_score) = (best, best_node, best_score);
            // A five-neighbour node's sixth slot repeats its first neighbour, which cannot
            // beat itself.
            for candidate in self.fences[best as usize].neighbours {
                let node = &self.climb_nodes[candidate as usize];
                let score = sphere_score(&node.unit, query);
                if score > next_score || (score == next_score && node.id < next_node.id) {
                    next = candidate;
                    next_node = node;
                    next_score = score;
                }
            }
            if next == best {
                return best;
            }
            best = next;
            best_node = next_node;
            best_score = next_score;
        }
    }
}

/// Interleaves the bits of `row` and `column` (each below 2^16): the Morton, or Z-order, index
/// of a grid cell, which keeps cells that are close on the grid mostly close in the order.
fn morton(row: u32, column: u32) -> u64 {
    /// Spreads the low 16 bits of `x` to the even bit positions.
    fn spread(x: u32) -> u64 {
        let mut x = u64::from(x & 0xffff);
        x = (x | (x << 8)) & 0x00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333;
        (x | (x << 1)) & 0x5555_5555
    }
    (spread(row) << 1) | spread(column)
}

/// The point of cube face `face` (+x, -x, +y, -y, +z, -z) at face coordinates (u, v) in
/// [-1, 1], the inverse of the mapping in [`SphereLocator::face_coordinates`].
fn cube_point(face: usize, u: f64, v: f64) -> [f64; 3] {
    let sign = if face.is_multiple_of(2) { 1.0 } else { -1.0 };
    match face / 2 {
        0 => [sign, u, v],
        1 => [v, sign, u],
        _ => [u, v, sign],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn climb_is_proved_exact_for_small_and_large_frequencies() {
        // 256 and everything between: `every_frequency_is_convex`.
        for frequency in (1..=16).chain([64]) {
            let mesh = Mesh::build(frequency);
            assert!(
                mesh.min_convexity_margin > MIN_TRUSTED_CONVEXITY_MARGIN,
                "N = {frequency}: convexity margin {}",
                mesh.min_convexity_margin
            );
            assert!(SphereLocator::new(&mesh).climb_is_exact);
        }
    }

    /// Every frequency the dome accepts has a convex mesh, so `scan` is never used. Slow (all
    /// 256 meshes, ~56 million nodes): run with `--ignored`.
    #[test]
    #[ignore = "builds all 256 meshes; run with --ignored"]
    fn every_frequency_is_convex() {
        let mut smallest = f64::INFINITY;
        for frequency in 1..=crate::MAX_FREQUENCY {
            let margin = Mesh::build(frequency).min_convexity_margin;
            assert!(margin > MIN_TRUSTED_CONVEXITY_MARGIN, "N = {frequency}: convexity margin {margin}");
            smallest = smallest.min(margin);
        }
        println!("smallest convexity margin over N = 1..=256: {smallest}");
    }

    #[test]
    fn morton_interleaves_row_and_column_bits() {
        assert_eq!(morton(0, 0), 0);
        assert_eq!(morton(0, 1), 1);
        assert_eq!(morton(1, 0), 2);
        assert_eq!(morton(3, 3), 15);
        assert_eq!(morton(0xffff, 0xffff), 0xffff_ffff);
    }

    #[test]
    fn records_are_a_permutation_with_consistent_neighbours() {
        let mesh = Mesh::build(7);
        let locator = SphereLocator::new(&mesh);
        let mut seen = vec![false; mesh.units.len()];
        for (node, fence) in locator.climb_nodes.iter().zip(&locator.fences) {
            let id = node.id as usize;
            assert!(!seen[id]);
            seen[id] = true;
            assert_eq!(node.unit, mesh.units[id]);
            assert_eq!(fence.id, node.id);
            let mut neighbour_ids: Vec<u32> =
                fence.neighbours.iter().map(|&r| locator.climb_nodes[r as usize].id).collect();
            neighbour_ids.sort_unstable();
            neighbour_ids.dedup();
            neighbour_ids.retain(|&n| n != node.id);
            let run = &mesh.neighbours[mesh.neighbour_offsets[id] as usize..mesh.neighbour_offsets[id + 1] as usize];
            assert_eq!(neighbour_ids, run);
        }
    }

    /// The walk over fences gives the scan's answer wherever it decides, decides for nearly
    /// every query, raw or scaled, in a step or less on average, and leaves ties and
    /// near-ties (edge midpoints) to the climb.
    #[test]
    fn the_fence_walk_decides_almost_everywhere_and_rightly() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::SmallRng::seed_from_u64(7);
        for frequency in [1, 2, 3, 5, 14, 40, 128] {
            let mesh = Mesh::build(frequency);
            let locator = SphereLocator::new(&mesh);
            let normalised = |raw: &[f64; 3]| {
                let length = (raw[0] * raw[0] + raw[1] * raw[1] + raw[2] * raw[2]).sqrt();
                raw.map(|x| x / length)
            };
            let samples = if frequency > 40 { 2_000 } else { 20_000 };
            let (mut undecided, mut steps) = (0, 0);
            for _ in 0..samples {
                let raw: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let scale = [1.0, 3.7, 1e-90, 1e90][rng.random_range(0..4)];
                let raw = raw.map(|x| x * scale);
                let start = locator.starts[locator.vertex_of(&raw)];
                match locator.walk(start, &raw) {
                    Ok(node) => {
                        assert_eq!(node, locator.scan(&normalised(&raw)), "N = {frequency}, {raw:?}");
                        steps += usize::from(locator.climb_nodes[start as usize].id != node.0);
                    }
                    Err(_) => undecided += 1,
                }
                // From a neighbour of the answer, the walk still finds it or hands over.
                let answer = locator.scan(&normalised(&raw));
                let next = mesh.neighbours[mesh.neighbour_offsets[answer.index()] as usize];
                if let Ok(node) = locator.walk(locator.record_of_id[next as usize], &raw) {
                    assert_eq!(node, answer, "N = {frequency}, {raw:?} from {next}");
                }
            }
            // Midpoints of edges are equidistant from two nodes: never decided by a fence.
            for (id, unit) in mesh.units.iter().enumerate().take(2_000) {
                let n = mesh.neighbours[mesh.neighbour_offsets[id] as usize] as usize;
                let midpoint = normalised(&[0, 1, 2].map(|i| unit[i] + mesh.units[n][i]));
                let walked = locator.walk(locator.record_of_id[id], &midpoint);
                assert!(walked.is_err(), "N = {frequency}: midpoint of {id} and {n} walked to {walked:?}");
            }
            println!("N = {frequency}: {undecided} of {samples} left to the climb, {steps} took a step");
            assert!(undecided * 1000 < samples, "N = {frequency}: {undecided} of {samples} undecided");
            assert!(steps * 2 < samples, "N = {frequency}: {steps} of {samples} started off the answer");
        }
    }
}
