//! Nearest node by great-circle angle: a cube-map table gives a start node, a hill-climb over
//! mesh neighbours finishes.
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
//! cells are about half a node spacing wide, so the start is usually the answer and the climb
//! just confirms it against the start's five or six neighbours.

use super::mesh::Mesh;
use super::sphere_score;
use crate::NodeId;

/// Convexity margin (edge-length-relative, see [`Mesh::min_convexity_margin`]) above which the
/// climb is trusted; rounding in a score is about 1e-16, far below any margin this size.
const MIN_TRUSTED_CONVEXITY_MARGIN: f64 = 1e-6;

/// Cube-map cells along each edge of a cube face, per unit of frequency. Twice the frequency
/// makes the largest cells (at the cube face centres) about 0.9 node spacings wide, and the
/// start is the final answer for most queries.
const CELLS_PER_FREQUENCY: usize = 2;

/// Tables for the sphere metric.
#[derive(Debug, Clone)]
pub(super) struct SphereLocator {
    /// Each node's unit vector and neighbours by id, together so that one cache line or two
    /// serve a climb step.
    climb_nodes: Vec<ClimbNode>,
    /// Cube-map cells along each edge of a cube face.
    cells_per_edge: usize,
    /// Half of `cells_per_edge`, as the scale from [-1, 1] face coordinates to cells.
    half_cells_per_edge: f64,
    /// Start node of each cube-map cell (the node nearest the cell's centre), face by face,
    /// row by row.
    starts: Vec<u32>,
    /// Whether the build proved the climb exact; when not, `nearest` scans (never seen for
    /// frequencies 1..=256, see the `every_frequency_is_convex` test).
    climb_is_exact: bool,
}

/// A node as the climb needs it.
#[derive(Debug, Clone, Copy)]
struct ClimbNode {
    /// Unit vector (bit-for-bit `Node::unit`).
    unit: [f64; 3],
    /// Neighbour ids; a five-neighbour node repeats its own id in the last slot, which can
    /// never win a comparison against itself.
    neighbours: [u32; 6],
}

impl SphereLocator {
    /// Builds the tables from a mesh.
    pub(super) fn new(mesh: &Mesh) -> Self {
        let cells_per_edge = CELLS_PER_FREQUENCY * mesh.frequency as usize;
        let climb_nodes = (0..mesh.units.len())
            .map(|id| {
                let run =
                    &mesh.neighbours[mesh.neighbour_offsets[id] as usize..mesh.neighbour_offsets[id + 1] as usize];
                let mut neighbours = [id as u32; 6];
                neighbours[..run.len().min(6)].copy_from_slice(&run[..run.len().min(6)]);
                ClimbNode { unit: mesh.units[id], neighbours }
            })
            .collect();
        let mut locator = Self {
            climb_nodes,
            cells_per_edge,
            half_cells_per_edge: cells_per_edge as f64 / 2.0,
            starts: vec![0; 6 * cells_per_edge * cells_per_edge],
            climb_is_exact: mesh.min_convexity_margin > MIN_TRUSTED_CONVEXITY_MARGIN,
        };
        // Each cell's start is the climb's answer for its centre, climbing from the previous
        // cell's answer, which is next door: a walk across the sphere, a step or two per cell.
        let mut previous = 0;
        let scale = 1.0 / cells_per_edge as f64;
        for face in 0..6 {
            for row in 0..cells_per_edge {
                for column in 0..cells_per_edge {
                    let u = (2 * column + 1) as f64 * scale - 1.0;
                    let v = (2 * row + 1) as f64 * scale - 1.0;
                    let centre = cube_point(face, u, v);
                    let length = (centre[0] * centre[0] + centre[1] * centre[1] + centre[2] * centre[2]).sqrt();
                    let centre = centre.map(|x| x / length);
                    previous = locator.climb(previous, &centre).0;
                    locator.starts[(face * cells_per_edge + row) * cells_per_edge + column] = previous;
                }
            }
        }
        locator
    }

    /// Bytes held by the tables.
    pub(super) fn table_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.climb_nodes.len() * std::mem::size_of::<ClimbNode>()
            + self.starts.len() * std::mem::size_of::<u32>()
    }

    /// The node nearest the normalised `query`, ties to the lowest id. `direction` is the query
    /// before normalising: the cube map is scale-free, so the table lookup need not wait for the
    /// normalisation's divisions and square root.
    #[inline]
    pub(super) fn nearest(&self, direction: &[f64; 3], query: &[f64; 3]) -> NodeId {
        if !self.climb_is_exact {
            return self.scan(query);
        }
        self.climb(self.start_node(direction), query)
    }

    /// Every node in id order, for a mesh whose convexity the build could not prove.
    fn scan(&self, query: &[f64; 3]) -> NodeId {
        let mut best = 0;
        let mut best_score = f64::NEG_INFINITY;
        for (id, node) in self.climb_nodes.iter().enumerate() {
            let score = sphere_score(&node.unit, query);
            if score > best_score {
                best_score = score;
                best = id;
            }
        }
        NodeId(best as u32)
    }

    /// The start node of the cube-map cell holding `direction` (any vector; a zero or
    /// non-finite one gives some valid start).
    #[inline]
    fn start_node(&self, direction: &[f64; 3]) -> u32 {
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
        self.starts[(face * self.cells_per_edge + row) * self.cells_per_edge + column]
    }

    /// Steepest ascent of (score, then lower id) over mesh neighbours from `start`.
    #[inline]
    fn climb(&self, start: u32, query: &[f64; 3]) -> NodeId {
        let mut best = start;
        let mut best_node = &self.climb_nodes[best as usize];
        let mut best_score = sphere_score(&best_node.unit, query);
        loop {
            let (mut next, mut next_score) = (best, best_score);
            for candidate in best_node.neighbours {
                let score = sphere_score(&self.climb_nodes[candidate as usize].unit, query);
                if score > next_score || (score == next_score && candidate < next) {
                    next = candidate;
                    next_score = score;
                }
            }
            if next == best {
                return NodeId(best);
            }
            best = next;
            best_score = next_score;
            best_node = &self.climb_nodes[best as usize];
        }
    }
}

/// The point of cube face `face` (+x, -x, +y, -y, +z, -z) at face coordinates (u, v) in
/// [-1, 1], the inverse of the mapping in [`SphereLocator::start_node`].
fn cube_point(face: usize, u: f64, v: f64) -> [f64; 3] {
    let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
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
        for frequency in (1..=16).chain([64, 256]) {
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
    fn cube_cells_map_back_to_themselves() {
        let mesh = Mesh::build(3);
        let locator = SphereLocator::new(&mesh);
        let g = locator.cells_per_edge;
        for face in 0..6 {
            for row in 0..g {
                for column in 0..g {
                    let u = (2 * column + 1) as f64 / g as f64 - 1.0;
                    let v = (2 * row + 1) as f64 / g as f64 - 1.0;
                    let point = cube_point(face, u, v).map(|x| x * 0.37);
                    let expected = locator.starts[(face * g + row) * g + column];
                    assert_eq!(locator.start_node(&point), expected, "face {face}, row {row}, column {column}");
                }
            }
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
                let start = locator.start_node(&query);
                let answer = locator.climb(start, &query).0;
                moved += usize::from(answer != start);
            }
            println!("N = {frequency}: start was not the answer for {moved} of {samples} queries");
            assert!(moved * 2 < samples, "N = {frequency}: {moved} of {samples}");
        }
    }
}

#[cfg(test)]
mod probe {
    use super::*;
    fn min_ns(mut f: impl FnMut() -> u64) -> (f64, u64) {
        let mut best = f64::INFINITY;
        let mut acc = 0;
        for _ in 0..9 {
            let t = std::time::Instant::now();
            acc = f();
            best = best.min(t.elapsed().as_nanos() as f64 / (50.0 * 4096.0));
        }
        (best, acc)
    }
    #[test]
    fn timing_probe() {
        for frequency in [14u32, 128] {
            let mesh = Mesh::build(frequency);
            let loc = SphereLocator::new(&mesh);
            let mut state = 12345u64;
            let mut rnd = || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            let qs: Vec<[f64; 3]> = (0..4096)
                .map(|_| {
                    let z = rnd() * 2.0 - 1.0;
                    let a = rnd() * 6.283;
                    let h = (1.0 - z * z).sqrt();
                    [h * a.cos(), h * a.sin(), z]
                })
                .collect();
            let dirs: Vec<nalgebra::Vector3<f64>> =
                qs.iter().map(|q| nalgebra::Vector3::new(q[0], q[1], q[2])).collect();
            let starts: Vec<u32> = qs.iter().map(|q| loc.start_node(q)).collect();
            let (a, _) = min_ns(|| {
                let mut acc = 0;
                for _ in 0..50 {
                    for d in &dirs {
                        let q = crate::geometry::sphere_query(std::hint::black_box(d)).unwrap();
                        acc += q[0].to_bits() & 1;
                    }
                }
                acc
            });
            let (b, _) = min_ns(|| {
                let mut acc = 0;
                for _ in 0..50 {
                    for q in &qs {
                        acc += u64::from(loc.start_node(std::hint::black_box(q)));
                    }
                }
                acc
            });
            let (c, _) = min_ns(|| {
                let mut acc = 0;
                for _ in 0..50 {
                    for (q, &s) in qs.iter().zip(&starts) {
                        acc += u64::from(loc.climb(s, std::hint::black_box(q)).0);
                    }
                }
                acc
            });
            let (d, _) = min_ns(|| {
                let mut acc = 0;
                for _ in 0..50 {
                    for d in &dirs {
                        let q = crate::geometry::sphere_query(std::hint::black_box(d)).unwrap();
                        acc += u64::from(loc.nearest(&[d.x, d.y, d.z], &q).0);
                    }
                }
                acc
            });
            println!("N={frequency} normalise {a:.1} start {b:.1} climb {c:.1} total {d:.1}");
            let dome = crate::Dome::new(frequency).unwrap();
            let (e, _) = min_ns(|| {
                let mut acc = 0;
                for _ in 0..50 {
                    for d in &dirs {
                        acc +=
                            u64::from(crate::geometry::nearest(&dome, std::hint::black_box(d), crate::Metric::AzEl).0);
                    }
                }
                acc
            });
            let (f, _) = min_ns(|| {
                let mut acc = 0;
                for _ in 0..50 {
                    for d in &dirs {
                        acc += crate::geometry::az_el_query(std::hint::black_box(d)).unwrap().0.to_bits() & 1;
                    }
                }
                acc
            });
            let (g, _) = min_ns(|| {
                let mut acc = 0;
                for _ in 0..50 {
                    for d in &dirs {
                        acc += u64::from(
                            crate::geometry::nearest(&dome, std::hint::black_box(d), crate::Metric::Sphere).0,
                        );
                    }
                }
                acc
            });
            println!("N={frequency} azel total {e:.1} azel angles {f:.1} sphere total {g:.1}");
        }
    }
}
