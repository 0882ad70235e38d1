//! Nearest node by great-circle angle: a cube-map table gives a start node, a hill-climb over
//! mesh neighbours finishes (and in practice only confirms).
//!
//! Why the climb is exact: the nearest node maximises the linear function `x . q` over the
//! node positions. When every mesh edge is convex (checked at build time, see
//! [`Mesh::min_convexity_margin`]), the mesh is the convex hull of the nodes, and on a convex
//! polytope a vertex that no neighbour beats is the global maximum (the simplex method's
//! stopping rule). Ties go to the lowest id: the climb orders nodes by (score, then lower id),
//! and the nodes sharing the top score lie on one face of the hull (a vertex, an edge or a
//! triangle), whose vertices are all neighbours of each other. The table only chooses where the
//! climb starts, so its resolution and any rounding in it cost time, never correctness.
//!
//! Why a cube map: finding the query's cell takes one division and no search, where the
//! icosahedron's own faces need 20 dot products and a barycentric solve to get as far. The
//! table holds, for every vertex of a grid on each cube face, the node nearest that vertex;
//! the start is the best of the query's cell's four corner nodes. With the grid at twice the
//! frequency (cells at most 0.9 node spacings wide) the start is the answer for about 99% of
//! directions, so the climb is one step that checks the start's five or six neighbours.
//!
//! The speed comes from memory as much as arithmetic: a query reads two table lines, four
//! corner records side by side, then the start's neighbours' records side by side. Each record
//! holds a node's unit vector, id and neighbours together, so no step waits on an offsets
//! table, and records are stored in cube-map (Morton) order, so those records are close.

use super::mesh::Mesh;
use super::sphere_score;
use crate::NodeId;

/// Convexity margin (edge-length-relative, see [`Mesh::min_convexity_margin`]) above which the
/// climb is trusted; rounding in a score is about 1e-16, far below any margin this size.
const MIN_TRUSTED_CONVEXITY_MARGIN: f64 = 1e-6;

/// Cube-map cells along each edge of a cube face, per unit of frequency. Twice the frequency
/// makes the largest cells (at the cube face centres) about 0.9 node spacings wide; one cell
/// per node spacing (1) leaves the start wrong for 40% of directions, 2 for about 1%.
const CELLS_PER_FREQUENCY: usize = 2;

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
    /// Whether the build proved the climb exact; when not, `nearest` scans (never seen for
    /// frequencies 1..=256, see the `every_frequency_is_convex` test).
    climb_is_exact: bool,
}

/// A node as the climb needs it. Records are stored in cube-map order, not id order (see
/// [`SphereLocator::new`]), so they refer to each other by record index.
#[derive(Debug, Clone, Copy)]
struct ClimbNode {
    /// Unit vector (bit-for-bit `Node::unit`).
    unit: [f64; 3],
    /// The node's id, for ties and for the answer.
    id: u32,
    /// Record indices of the neighbours; a five-neighbour node repeats its own index in the
    /// last slot, which can never win a comparison against itself.
    neighbours: [u32; 6],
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
            climb_is_exact: mesh.min_convexity_margin > MIN_TRUSTED_CONVEXITY_MARGIN,
        };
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
        locator.climb_nodes = ids
            .iter()
            .enumerate()
            .map(|(record, &id)| {
                let id = id as usize;
                let run =
                    &mesh.neighbours[mesh.neighbour_offsets[id] as usize..mesh.neighbour_offsets[id + 1] as usize];
                let mut neighbours = [record as u32; 6];
                for (slot, &neighbour) in neighbours.iter_mut().zip(run) {
                    *slot = record_of_id[neighbour as usize];
                }
                ClimbNode { unit: mesh.units[id], id: id as u32, neighbours }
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
    }

    /// [`SphereLocator::nearest`], climbing from node `hint` instead of the table's start:
    /// the climb's answer does not depend on where it starts (see the module docs), so only
    /// the time does, short when the hint is the answer or next to it. An id out of range
    /// starts from the table.
    pub(super) fn nearest_from(&self, hint: u32, direction: &[f64; 3], query: &[f64; 3]) -> NodeId {
        if !self.climb_is_exact {
            return self.scan(query);
        }
        let start = match self.record_of_id.get(hint as usize) {
            Some(&record) => record,
            None => self.start_node(direction, query),
        };
        NodeId(self.climb_nodes[self.climb(start, query) as usize].id)
    }

    /// The node nearest the normalised `query`, ties to the lowest id. `direction` is the query
    /// before normalising: the cube map is scale-free, so the table lookup need not wait for the
    /// normalisation's divisions and square root.
    #[inline]
    pub(super) fn nearest(&self, direction: &[f64; 3], query: &[f64; 3]) -> NodeId {
        if !self.climb_is_exact {
            return self.scan(query);
        }
        let record = self.climb(self.start_node(direction, query), query);
        NodeId(self.climb_nodes[record as usize].id)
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

    /// Cube-map cell of `direction` (any vector; a zero or non-finite one gives some valid
    /// cell): face (+x, -x, +y, -y, +z, -z), row and column.
    #[inline]
    fn cell_of(&self, direction: &[f64; 3]) -> (usize, usize, usize) {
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
        let last = self.cells_per_edge - 1;
        // a / major is in [-1, 1], so these are in [0, cells]; `as` saturates and truncation is
        // floor for non-negative values.
        let column = ((a * scale + self.half_cells_per_edge) as usize).min(last);
        let row = ((b * scale + self.half_cells_per_edge) as usize).min(last);
        (face, row, column)
    }

    /// The record to start the climb from: of the four corner nodes of the cube-map cell
    /// holding `direction`, the best for the normalised `query`.
    #[inline]
    fn start_node(&self, direction: &[f64; 3], query: &[f64; 3]) -> u32 {
        let (face, row, column) = self.cell_of(direction);
        let stride = self.cells_per_edge + 1;
        let corner = (face * stride + row) * stride + column;
        let scored = |k: usize| {
            let node = &self.climb_nodes[self.starts[k] as usize];
            (sphere_score(&node.unit, query), node.id, self.starts[k])
        };
        // The best of the cell's four corner nodes, as a tree of selects: which corner wins is
        // unpredictable, so branches would mispredict.
        let better = |a: (f64, u32, u32), b: (f64, u32, u32)| {
            let a_wins = (a.0 > b.0) | ((a.0 == b.0) & (a.1 < b.1));
            if a_wins { a } else { b }
        };
        let low = better(scored(corner), scored(corner + 1));
        let high = better(scored(corner + stride), scored(corner + stride + 1));
        better(low, high).2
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
            for candidate in best_node.neighbours {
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
/// [-1, 1], the inverse of the mapping in [`SphereLocator::start_node`].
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
        for node in &locator.climb_nodes {
            let id = node.id as usize;
            assert!(!seen[id]);
            seen[id] = true;
            assert_eq!(node.unit, mesh.units[id]);
            let mut neighbour_ids: Vec<u32> =
                node.neighbours.iter().map(|&r| locator.climb_nodes[r as usize].id).collect();
            neighbour_ids.sort_unstable();
            neighbour_ids.dedup();
            neighbour_ids.retain(|&n| n != node.id);
            let run = &mesh.neighbours[mesh.neighbour_offsets[id] as usize..mesh.neighbour_offsets[id + 1] as usize];
            assert_eq!(neighbour_ids, run);
        }
    }

    #[test]
    fn start_is_usually_the_answer() {
        for frequency in [1, 2, 5, 14, 33, 128] {
            let mesh = Mesh::build(frequency);
            let locator = SphereLocator::new(&mesh);
            let mut state = 0x9e37_79b9_7f4a_7c15_u64;
            let mut uniform = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1_u64 << 53) as f64
            };
            let samples = 4096;
            let mut moved = 0;
            for _ in 0..samples {
                let z = uniform() * 2.0 - 1.0;
                let az_rad = uniform() * std::f64::consts::TAU;
                let horizontal = (1.0 - z * z).sqrt();
                let query = [horizontal * az_rad.cos(), horizontal * az_rad.sin(), z];
                let start = locator.start_node(&query, &query);
                let answer = locator.climb(start, &query);
                moved += usize::from(answer != start);
            }
            println!("N = {frequency}: start was not the answer for {moved} of {samples} queries");
            assert!(moved * 20 < samples, "N = {frequency}: {moved} of {samples}");
        }
    }
}
