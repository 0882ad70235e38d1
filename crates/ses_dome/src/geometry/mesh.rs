//! The subdivided icosahedron: node positions, triangles, neighbours and the seed's `(i, j)`
//! id order.
//!
//! Points are created once each, by construction: the 12 corners, then `N - 1` points per
//! icosahedron edge, then the interior points of each icosahedron face. A face's lattice point
//! `(i, j)` (`i` steps towards its second corner, `j` towards its third) is looked up from that
//! layout, so faces share their edge and corner points without comparing floats.

use super::az_el_from_unit;
use nalgebra::Vector3;

/// Number of icosahedron corners.
const CORNERS: usize = 12;
/// Number of icosahedron faces.
pub(super) const ICOSAHEDRON_FACES: usize = 20;
/// Number of icosahedron edges.
const ICOSAHEDRON_EDGES: usize = 30;

/// A built mesh, everything indexed by final node id.
pub(super) struct Mesh {
    /// Subdivision frequency N.
    pub(super) frequency: u32,
    /// Unit position of each node.
    pub(super) units: Vec<[f64; 3]>,
    /// Azimuth and elevation of each node, degrees (`az_el_from_unit` of the unit vector).
    pub(super) az_el_deg: Vec<(f64, f64)>,
    /// The seed's `i`: hops from the zenith node.
    pub(super) rings: Vec<u32>,
    /// The seed's `j`: rank by azimuth within the ring.
    pub(super) ranks: Vec<u32>,
    /// CSR offsets into `neighbours`.
    pub(super) neighbour_offsets: Vec<u32>,
    /// Neighbour ids, sorted within each node's run.
    pub(super) neighbours: Vec<u32>,
    /// Small triangles, counter-clockwise seen from outside.
    pub(super) faces: Vec<[u32; 3]>,
    /// Smallest convexity margin over all edges (see [`convexity_margin`]); positive means the
    /// mesh is the convex hull of its nodes.
    pub(super) min_convexity_margin: f64,
    /// Corners of each icosahedron face, counter-clockwise seen from outside: lattice point
    /// `(i, j)` of the face is `(N - i - j) a + i b + j c`, normalised.
    pub(super) face_corners: [[[f64; 3]; 3]; ICOSAHEDRON_FACES],
    /// Final id of each face's lattice points, face by face, each in [`lattice_index`] order.
    pub(super) lattice_ids: Vec<u32>,
}

/// Number of lattice points `(i, j)`, `i + j <= n`, on one face of frequency `n`.
pub(super) const fn lattice_points(n: usize) -> usize {
    (n + 1) * (n + 2) / 2
}

/// Row-major index of lattice point `(i, j)`, `i + j <= n`: row `i` holds `n - i + 1` points.
pub(super) const fn lattice_index(n: usize, i: usize, j: usize) -> usize {
    i * (2 * n + 3 - i) / 2 + j
}

/// The icosahedron's corners: zenith, an upper ring of five at elevation atan(1/2) starting
/// straight ahead, a lower ring of five offset by 36 degrees, nadir.
fn icosahedron_corners() -> [Vector3<f64>; CORNERS] {
    let ring_z = 1.0 / 5.0_f64.sqrt();
    let ring_radius = 2.0 * ring_z;
    let mut corners = [Vector3::zeros(); CORNERS];
    corners[0] = Vector3::new(0.0, 0.0, 1.0);
    for k in 0..5 {
        let (sin_up, cos_up) = (72.0 * k as f64).to_radians().sin_cos();
        let (sin_down, cos_down) = (36.0 + 72.0 * k as f64).to_radians().sin_cos();
        corners[1 + k] = Vector3::new(ring_radius * cos_up, ring_radius * sin_up, ring_z);
        corners[6 + k] = Vector3::new(ring_radius * cos_down, ring_radius * sin_down, -ring_z);
    }
    corners[11] = Vector3::new(0.0, 0.0, -1.0);
    corners
}

/// The icosahedron's faces as corner indices, counter-clockwise seen from outside.
fn icosahedron_face_corners(corners: &[Vector3<f64>; CORNERS]) -> [[usize; 3]; ICOSAHEDRON_FACES] {
    let mut faces = [[0; 3]; ICOSAHEDRON_FACES];
    for k in 0..5 {
        let next = (k + 1) % 5;
        faces[4 * k] = [0, 1 + k, 1 + next];
        faces[4 * k + 1] = [1 + k, 6 + k, 1 + next];
        faces[4 * k + 2] = [1 + next, 6 + k, 6 + next];
        faces[4 * k + 3] = [11, 6 + next, 6 + k];
    }
    // Orientation by sign rather than by hand: a . (b x c) > 0 is counter-clockwise from outside.
    for face in &mut faces {
        let [a, b, c] = face.map(|corner| corners[corner]);
        if a.dot(&b.cross(&c)) < 0.0 {
            face.swap(1, 2);
        }
    }
    faces
}

/// Where the shared points of the subdivision live in the pre-sort numbering.
struct Layout {
    /// Frequency N.
    n: usize,
    /// Edge number of each corner pair, `u8::MAX` where the corners are not adjacent.
    edge_of: [[u8; CORNERS]; CORNERS],
}

impl Layout {
    /// Pre-sort index of the point `steps` of `n` along the edge from corner `from` to `to`,
    /// `0 < steps < n`. Edge points are stored from the lower-numbered corner.
    fn edge_point(&self, from: usize, to: usize, steps: usize) -> usize {
        let edge = usize::from(self.edge_of[from][to]);
        let base = CORNERS + edge * (self.n - 1);
        if from < to { base + steps - 1 } else { base + (self.n - steps) - 1 }
    }

    /// Pre-sort index of the first interior point of icosahedron face `face`.
    fn face_base(&self, face: usize) -> usize {
        let n = self.n;
        CORNERS + ICOSAHEDRON_EDGES * (n - 1) + face * (n - 1) * (n.saturating_sub(2)) / 2
    }

    /// Pre-sort index of lattice point `(i, j)` of face `face` with corners `corners`.
    fn lattice_point(&self, face: usize, corners: [usize; 3], i: usize, j: usize) -> usize {
        let n = self.n;
        let [c0, c1, c2] = corners;
        match (i, j) {
            (0, 0) => c0,
            _ if i == n => c1,
            _ if j == n => c2,
            (_, 0) => self.edge_point(c0, c1, i),
            (0, _) => self.edge_point(c0, c2, j),
            _ if i + j == n => self.edge_point(c1, c2, j),
            // Interior points (i, j >= 1, i + j <= n - 1) use the lattice of frequency n - 3.
            _ => self.face_base(face) + lattice_index(n - 3, i - 1, j - 1),
        }
    }
}

/// Convexity margin of edge `a`-`b` whose faces are `(a, b, c)` and `(b, a, d)`: how far `d`
/// lies below the plane of `(a, b, c)`, divided by the squared edge length. Positive when the
/// edge is convex (the two faces bend away from each other, as on the convex hull).
fn convexity_margin(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    let normal = (b - a).cross(&(c - a));
    let below = -normal.dot(&(d - a)) / normal.norm();
    below / (b - a).norm_squared()
}

impl Mesh {
    /// Builds the mesh of frequency `frequency` (`1..=MAX_FREQUENCY`, checked by the caller).
    pub(super) fn build(frequency: u32) -> Self {
        let n = frequency as usize;
        let corners = icosahedron_corners();
        let face_corners = icosahedron_face_corners(&corners);
        let mut edge_of = [[u8::MAX; CORNERS]; CORNERS];
        let mut edges: Vec<(usize, usize)> = Vec::with_capacity(ICOSAHEDRON_EDGES);
        for face in &face_corners {
            for k in 0..3 {
                let (a, b) = (face[k], face[(k + 1) % 3]);
                if edge_of[a][b] == u8::MAX {
                    edge_of[a][b] = edges.len() as u8;
                    edge_of[b][a] = edges.len() as u8;
                    edges.push((a.min(b), a.max(b)));
                }
            }
        }
        let layout = Layout { n, edge_of };
        let node_count = crate::node_count_for(frequency);

        // Positions in pre-sort order: corners, edge points, face interiors (the layout's order).
        // Points sit on the flat faces at integer barycentric weights / N, then are normalised.
        let mut positions: Vec<Vector3<f64>> = Vec::with_capacity(node_count);
        positions.extend_from_slice(&corners);
        let weight = |k: usize| k as f64;
        for &(lo, hi) in &edges {
            for steps in 1..n {
                let point = corners[lo] * weight(n - steps) + corners[hi] * weight(steps);
                positions.push(point.normalize());
            }
        }
        for corner_ids in &face_corners {
            let [a, b, c] = corner_ids.map(|k| corners[k]);
            for i in 1..n {
                for j in 1..(n - i) {
                    let point = a * weight(n - i - j) + b * weight(i) + c * weight(j);
                    positions.push(point.normalize());
                }
            }
        }
        debug_assert_eq!(positions.len(), node_count);

        // Lattice of every face in pre-sort ids, then the small triangles from it. The affine
        // map from (i, j) to the face keeps the face's orientation, so both triangle kinds come
        // out counter-clockwise.
        let per_face = lattice_points(n);
        let mut lattice = vec![0_u32; ICOSAHEDRON_FACES * per_face];
        for (face, &corner_ids) in face_corners.iter().enumerate() {
            for i in 0..=n {
                for j in 0..=(n - i) {
                    lattice[face * per_face + lattice_index(n, i, j)] =
                        layout.lattice_point(face, corner_ids, i, j) as u32;
                }
            }
        }
        let mut faces: Vec<[u32; 3]> = Vec::with_capacity(crate::face_count_for(frequency));
        for face in 0..ICOSAHEDRON_FACES {
            let point = |i: usize, j: usize| lattice[face * per_face + lattice_index(n, i, j)];
            for i in 0..n {
                for j in 0..(n - i) {
                    faces.push([point(i, j), point(i + 1, j), point(i, j + 1)]);
                    if i + j + 2 <= n {
                        faces.push([point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)]);
                    }
                }
            }
        }

        // Half-edges a -> b with the third corner of their face, in CSR by origin. On a closed
        // consistently oriented surface each neighbour appears exactly once as a target.
        let mut offsets = vec![0_u32; node_count + 1];
        for face in &faces {
            for &corner in face {
                offsets[corner as usize + 1] += 1;
            }
        }
        for k in 0..node_count {
            offsets[k + 1] += offsets[k];
        }
        let mut fill: Vec<u32> = offsets[..node_count].to_vec();
        let half_edges = offsets[node_count] as usize;
        let mut targets = vec![0_u32; half_edges];
        let mut thirds = vec![0_u32; half_edges];
        for &[a, b, c] in &faces {
            for (from, to, third) in [(a, b, c), (b, c, a), (c, a, b)] {
                let slot = fill[from as usize] as usize;
                targets[slot] = to;
                thirds[slot] = third;
                fill[from as usize] += 1;
            }
        }
        let out_range = |v: u32| offsets[v as usize] as usize..offsets[v as usize + 1] as usize;

        let mut min_convexity_margin = f64::INFINITY;
        for a in 0..node_count as u32 {
            for slot in out_range(a) {
                let b = targets[slot];
                if b < a {
                    continue;
                }
                let twin = out_range(b).find(|&twin| targets[twin] == a);
                let margin = twin.map_or(f64::NEG_INFINITY, |twin| {
                    let [pa, pb, pc, pd] = [a, b, thirds[slot], thirds[twin]].map(|v| &positions[v as usize]);
                    convexity_margin(pa, pb, pc, pd)
                });
                min_convexity_margin = min_convexity_margin.min(margin);
            }
        }

        // The seed's ring i: breadth-first hops from the zenith (pre-sort index 0).
        let mut pre_rings = vec![u32::MAX; node_count];
        let mut queue: Vec<u32> = Vec::with_capacity(node_count);
        pre_rings[0] = 0;
        queue.push(0);
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head];
            head += 1;
            for &w in &targets[out_range(v)] {
                if pre_rings[w as usize] == u32::MAX {
                    pre_rings[w as usize] = pre_rings[v as usize] + 1;
                    queue.push(w);
                }
            }
        }

        // Final ids: by ring, then azimuth, then pre-sort index.
        let pre_az_el_deg: Vec<(f64, f64)> = positions.iter().map(az_el_from_unit).collect();
        let mut order: Vec<u32> = (0..node_count as u32).collect();
        order.sort_unstable_by(|&p, &q| {
            let (p, q) = (p as usize, q as usize);
            pre_rings[p].cmp(&pre_rings[q]).then(pre_az_el_deg[p].0.total_cmp(&pre_az_el_deg[q].0)).then(p.cmp(&q))
        });
        let mut new_id = vec![0_u32; node_count];
        for (id, &pre) in order.iter().enumerate() {
            new_id[pre as usize] = id as u32;
        }

        let mut rings = Vec::with_capacity(node_count);
        let mut ranks = Vec::with_capacity(node_count);
        let mut units = Vec::with_capacity(node_count);
        let mut az_el_deg = Vec::with_capacity(node_count);
        let mut neighbour_offsets = Vec::with_capacity(node_count + 1);
        let mut neighbours = Vec::with_capacity(half_edges);
        neighbour_offsets.push(0);
        for (id, &pre) in order.iter().enumerate() {
            let ring = pre_rings[pre as usize];
            let rank = match id.checked_sub(1) {
                Some(previous) if rings[previous] == ring => ranks[previous] + 1,
                _ => 0,
            };
            rings.push(ring);
            ranks.push(rank);
            let p = positions[pre as usize];
            units.push([p.x, p.y, p.z]);
            az_el_deg.push(pre_az_el_deg[pre as usize]);
            let start = neighbours.len();
            neighbours.extend(targets[out_range(pre)].iter().map(|&t| new_id[t as usize]));
            neighbours[start..].sort_unstable();
            neighbour_offsets.push(neighbours.len() as u32);
        }
        for face in &mut faces {
            *face = face.map(|v| new_id[v as usize]);
        }
        let lattice_ids = lattice.iter().map(|&pre| new_id[pre as usize]).collect();
        let face_corners =
            face_corners.map(|corner_ids| corner_ids.map(|k| [corners[k].x, corners[k].y, corners[k].z]));

        Self {
            frequency,
            units,
            az_el_deg,
            rings,
            ranks,
            neighbour_offsets,
            neighbours,
            faces,
            min_convexity_margin,
            face_corners,
            lattice_ids,
        }
    }
}
