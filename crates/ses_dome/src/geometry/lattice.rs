//! Nearest node by great-circle angle from the icosahedron's face and the query's lattice
//! coordinates on it: arithmetic and two small tables, no search, for nearly every query.
//!
//! The nodes are the lattice points `(N - i - j) a + i b + j c` of each flat face, normalised
//! (see [`Mesh`]). A query's central projection onto the face of its direction has barycentric
//! coordinates `(α, β, γ) / (α + β + γ)`, where `(α, β, γ)` solves `r = α a + β b + γ c`,
//! so its lattice coordinates are `(N β, N γ) / (α + β + γ)`, and rounding them (on the
//! triangular lattice, as hexagonal cells) names a candidate node. The face comes from sign
//! tests alone: five planes through the poles give one of ten 36-degree half-sectors of
//! azimuth, in which four faces lie stacked, and three planes through their shared edges say
//! which.
//!
//! Why the answer is exact: the candidate is accepted only with a proof.
//! - **The disk.** Each node `P` beats all its neighbours strictly for any query within `ρ_P`,
//!   half the angle to its nearest neighbour (for a neighbour `W`, the triangle inequality
//!   gives `angle(q, W) >= 2 ρ_P - angle(q, P) > angle(q, P)`), and a node that beats every
//!   neighbour is the nearest of all nodes when the mesh is convex (the climb's stopping
//!   rule, see [`super::sphere`]). The test `cos angle(q, P) > cos ρ_P` needs one product:
//!   the candidate's score is affine in `(i, j)` over the lattice point's norm, which depends
//!   only on `(i, j)` (the icosahedron's corners are all at the same angle to each other).
//!   It decides about 80 % of queries.
//! - **The neighbours.** Otherwise, for a candidate inside its face, its six lattice
//!   neighbours are scored the same way, and the search climbs to a better one until one
//!   beats all six by a margin.
//! - Anything else (a candidate on a face's edge that the disk does not prove, a near-tie, a
//!   query whose components are out of [`RANGE`]) goes back to the caller with the candidate,
//!   and the fence walk and climb of [`super::sphere`] finish from there.
//!
//! Rounding: the computed scores are within about `1e-15 |r|` of the exact ones. Each `ρ_P`
//! is shrunk by [`RADIUS_SHRINK`] (relative) before its cosine is stored, which leaves a gap
//! of about `2 ρ^2 1e-7`, some 1e-12 at N = 256, between the proved node's exact score and any
//! other's; and neighbours must be beaten by [`COMPARE_SLACK`]. Both exceed the rounding of
//! the brute-force scan's own scores (about 3e-16) many times over, so the scan finds the
//! same node, strictly best, without ties.

use super::mesh::{ICOSAHEDRON_FACES, Mesh, lattice_index, lattice_points};

/// Relative shrink of each node's certified radius before its cosine is stored (see the module
/// docs for the margin this leaves).
const RADIUS_SHRINK: f64 = 1e-7;

/// Relative safety factor on the stored disk thresholds, for the rounding of a lattice point's
/// norm from one face to another.
const THRESHOLD_SLACK: f64 = 1e-13;

/// A neighbour is beaten, or beats the candidate, when the scores differ by this many times
/// the query's largest component.
const COMPARE_SLACK: f64 = 1e-12;

/// Queries whose largest component lies outside this range go to the caller: squares of their
/// scores could overflow or lose digits to underflow.
const RANGE: std::ops::RangeInclusive<f64> = 1e-100..=1e100;

/// Climb steps over lattice neighbours before the caller takes over.
const MAX_STEPS: usize = 4;

/// The cosine of the angle between two adjacent icosahedron corners, `1 / sqrt(5)`.
const CORNER_COSINE: f64 = 0.447_213_595_499_957_9;

/// Half-sectors of azimuth, 36 degrees each.
const HALF_SECTORS: usize = 10;

/// Tables for the lattice lookup.
#[derive(Debug, Clone)]
pub(super) struct LatticeLocator {
    /// Frequency N.
    n: usize,
    /// Per sign pattern of the five meridian planes ([`meridian_mask`]), its half-sector's
    /// faces and the planes between them (patterns no direction gives hold a valid sector).
    sectors: [Sector; 32],
    /// Per face, what [`LatticeLocator::nearest`] multiplies a query by.
    frames: [Frame; ICOSAHEDRON_FACES],
    /// Per lattice point `(i, j)` in [`lattice_index`] order: `1 / |p|`, and the disk
    /// threshold `(cos ρ |p|)^2` (see [`LatticeLocator::nearest`]).
    points: Vec<[f64; 2]>,
    /// Final id of each face's lattice points ([`Mesh::lattice_ids`]).
    ids: Vec<u32>,
}

/// A 36-degree half-sector of azimuth: four faces stacked from the zenith to the nadir.
#[derive(Debug, Clone, Copy, Default)]
struct Sector {
    /// The planes between consecutive faces, top to bottom, each positive on the upper side.
    planes: [[f64; 3]; 3],
    /// The faces, top to bottom.
    faces: [u8; 4],
}

/// One icosahedron face (corners `a`, `b`, `c`) as the lookup uses it: the rows of
/// `N [a b c]^-1`, whose products with a raw query `r = α a + β b + γ c` are `N (α, β, γ)`.
#[derive(Debug, Clone, Copy)]
struct Frame {
    rows: [[f64; 3]; 3],
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Sign pattern of `(x, y)` against the five meridian planes at azimuths 0, 36, ..., 144
/// degrees: bit `h` is set when the direction lies at an azimuth within 180 degrees
/// anticlockwise of `36 h`.
#[inline]
fn meridian_mask(x: f64, y: f64) -> usize {
    // (-sin, cos) of 36 h degrees.
    const NORMALS: [[f64; 2]; 5] = [
        [0.0, 1.0],
        [-0.587_785_252_292_473_1, 0.809_016_994_374_947_5],
        [-0.951_056_516_295_153_5, 0.309_016_994_374_947_45],
        [-0.951_056_516_295_153_6, -0.309_016_994_374_947_34],
        [-0.587_785_252_292_473_2, -0.809_016_994_374_947_3],
    ];
    let mut mask = 0;
    for (h, normal) in NORMALS.iter().enumerate() {
        mask |= usize::from(normal[0] * x + normal[1] * y >= 0.0) << h;
    }
    mask
}

impl LatticeLocator {
    /// Builds the tables from a mesh proved convex (the disk and the neighbour test both rest
    /// on the climb's stopping rule).
    pub(super) fn new(mesh: &Mesh) -> Self {
        let n = mesh.frequency as usize;
        let per_face = lattice_points(n);
        let nf = n as f64;
        let inverses = mesh.face_corners.map(|[a, b, c]| {
            let determinant = dot(&a, &cross(&b, &c));
            [cross(&b, &c), cross(&c, &a), cross(&a, &b)].map(|row| row.map(|x| x / determinant))
        });
        let frames = inverses.map(|rows| Frame { rows: rows.map(|row| row.map(|x| x * nf)) });
        let contains = |face: usize, r: &[f64; 3]| inverses[face].iter().all(|row| dot(row, r) >= 0.0);

        // Half-sectors: the mask at each one's middle azimuth, and its faces down its middle
        // meridian (the edges between them span the whole half-sector; the tests check).
        let mut sector_of_mask = [None; 32];
        for h in 0..HALF_SECTORS {
            let (sin, cos) = (36.0 * h as f64 + 18.0).to_radians().sin_cos();
            let mut faces: Vec<usize> = Vec::with_capacity(4);
            for step in 0..=180 {
                let el = (90.0 - step as f64).to_radians();
                let r = [el.cos() * cos, el.cos() * sin, el.sin()];
                if let Some(face) = (0..ICOSAHEDRON_FACES).find(|&f| contains(f, &r))
                    && faces.last() != Some(&face)
                {
                    faces.push(face);
                }
            }
            debug_assert_eq!(faces.len(), 4, "half-sector {h}: faces {faces:?}");
            let mut sector = Sector::default();
            for (k, pair) in faces.windows(2).take(3).enumerate() {
                let (upper, lower) = (&mesh.face_corners[pair[0]], &mesh.face_corners[pair[1]]);
                let shared: Vec<[f64; 3]> = upper.iter().filter(|corner| lower.contains(corner)).copied().collect();
                let mut normal = cross(&shared[0], &shared[1]);
                let centroid = [0, 1, 2].map(|i| upper[0][i] + upper[1][i] + upper[2][i]);
                if dot(&normal, &centroid) < 0.0 {
                    normal = normal.map(|x| -x);
                }
                sector.planes[k] = normal;
            }
            for (k, &face) in faces.iter().take(4).enumerate() {
                sector.faces[k] = face as u8;
            }
            sector_of_mask[meridian_mask(cos, sin)] = Some(sector);
        }
        let fallback = sector_of_mask.iter().flatten().next().copied().unwrap_or_default();
        let sectors = sector_of_mask.map(|sector| sector.unwrap_or(fallback));

        // Each lattice point's norm (the same on every face, up to rounding) and the smallest
        // certified radius any face's node at that point has.
        let mut points = vec![[0.0; 2]; per_face];
        let mut radius = vec![f64::INFINITY; per_face];
        let [a, b, c] = mesh.face_corners[0];
        for i in 0..=n {
            for j in 0..=(n - i) {
                let weights = [(n - i - j) as f64, i as f64, j as f64];
                let p = [0, 1, 2].map(|k| a[k] * weights[0] + b[k] * weights[1] + c[k] * weights[2]);
                points[lattice_index(n, i, j)][0] = 1.0 / dot(&p, &p).sqrt();
            }
        }
        for face in 0..ICOSAHEDRON_FACES {
            for (index, radius) in radius.iter_mut().enumerate() {
                let id = mesh.lattice_ids[face * per_face + index] as usize;
                let unit = &mesh.units[id];
                let run =
                    &mesh.neighbours[mesh.neighbour_offsets[id] as usize..mesh.neighbour_offsets[id + 1] as usize];
                for &neighbour in run {
                    let other = &mesh.units[neighbour as usize];
                    let half_angle = 0.5 * dot(&cross(unit, other), &cross(unit, other)).sqrt().atan2(dot(unit, other));
                    *radius = radius.min(half_angle);
                }
            }
        }
        for (point, radius) in points.iter_mut().zip(radius) {
            let threshold = (radius * (1.0 - RADIUS_SHRINK)).cos() / point[0] * (1.0 + THRESHOLD_SLACK);
            point[1] = threshold * threshold;
        }
        Self { n, sectors, frames, points, ids: mesh.lattice_ids.clone() }
    }

    /// Bytes held by the tables.
    /// Bytes held on the heap (the struct itself is inside [`super::sphere::SphereLocator`]).
    pub(super) fn table_bytes(&self) -> usize {
        self.points.len() * std::mem::size_of::<[f64; 2]>() + self.ids.len() * std::mem::size_of::<u32>()
    }

    /// The icosahedron face of raw direction `r` (for a direction on or near an edge, one of the
    /// faces beside it; for a direction not on the face, some face nearby).
    #[inline]
    fn face_of(&self, r: &[f64; 3]) -> usize {
        let sector = &self.sectors[meridian_mask(r[0], r[1])];
        let below = |k: usize| usize::from(dot(&sector.planes[k], r) < 0.0);
        usize::from(sector.faces[below(0) + below(1) + below(2)])
    }

    /// The id of the node nearest raw direction `r`, ties to the lowest id: `Ok` when proved
    /// here, `Err` with a node at or next to the answer (as far as the lattice could tell) when
    /// not, `Err(None)` for a direction out of [`RANGE`] or not finite.
    #[inline]
    pub(super) fn nearest(&self, r: &[f64; 3]) -> Result<u32, Option<u32>> {
        let m = r[0].abs().max(r[1].abs()).max(r[2].abs());
        // `max` skips NaN; the sum is NaN when a component is (m in range: none infinite).
        if !RANGE.contains(&m) || (r[0] + r[1] + r[2]).is_nan() {
            return Err(None);
        }
        let face = self.face_of(r);
        let n = self.n;
        let nf = n as f64;
        // N (α, β, γ); with a . b = b . c = c . a = g, a . r = α + g (β + γ), and so on.
        let [a, b, c] = self.frames[face].rows.map(|row| dot(&row, r));
        let to_lattice = nf / (a + b + c);
        let (i, j) = round_lattice(n, b * to_lattice, c * to_lattice);
        let step_scale = (1.0 - CORNER_COSINE) / nf;
        let scores =
            Scores { base: a + CORNER_COSINE * (b + c), step_i: (b - a) * step_scale, step_j: (c - a) * step_scale };
        let index = lattice_index(n, i, j);
        let numerator = scores.numerator(i, j);
        if numerator > 0.0 && numerator * numerator > dot(r, r) * self.points[index][1] {
            return Ok(self.ids[face * self.points.len() + index]);
        }
        self.climb(face, i, j, &scores, m)
    }

    /// [`LatticeLocator::nearest`] when the disk did not decide: from lattice point `(i, j)`
    /// of `face`, up to [`MAX_STEPS`] steps to a lattice neighbour that scores better, while
    /// inside the face; `Ok` once one beats all six by the margin.
    #[cold]
    #[inline(never)]
    fn climb(&self, face: usize, i: usize, j: usize, scores: &Scores, m: f64) -> Result<u32, Option<u32>> {
        let n = self.n;
        let slack = COMPARE_SLACK * m;
        let score_of = |i: usize, j: usize| scores.numerator(i, j) * self.points[lattice_index(n, i, j)][0];
        let id = |i: usize, j: usize| self.ids[face * self.points.len() + lattice_index(n, i, j)];
        let (mut i, mut j) = (i, j);
        let mut score = score_of(i, j);
        for _ in 0..MAX_STEPS {
            if i == 0 || j == 0 || i + j >= n {
                break;
            }
            let neighbours = [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1), (i + 1, j - 1), (i - 1, j + 1)];
            let (mut next, mut next_score) = (neighbours[0], score_of(neighbours[0].0, neighbours[0].1));
            for &(ni, nj) in &neighbours[1..] {
                let s = score_of(ni, nj);
                if s > next_score {
                    next = (ni, nj);
                    next_score = s;
                }
            }
            if next_score < score - slack {
                return Ok(id(i, j));
            }
            if next_score <= score + slack {
                break;
            }
            (i, j, score) = (next.0, next.1, next_score);
        }
        Err(Some(id(i, j)))
    }
}

/// A query's `p . r` over one face's lattice points, affine in `(i, j)`.
struct Scores {
    /// `p . r` at `(0, 0)`, the face's corner `a` times N.
    base: f64,
    /// Change per step of `i`.
    step_i: f64,
    /// Change per step of `j`.
    step_j: f64,
}

impl Scores {
    #[inline]
    fn numerator(&self, i: usize, j: usize) -> f64 {
        self.base + i as f64 * self.step_i + j as f64 * self.step_j
    }
}

/// The lattice point nearest lattice coordinates `(u, v)` on a face of frequency `n` (rounded
/// as hexagonal cells: the three barycentric coordinates rounded, the one that moved most put
/// back when they do not sum to `n`), clamped onto the face.
#[inline]
fn round_lattice(n: usize, u: f64, v: f64) -> (usize, usize) {
    let nf = n as f64;
    // Far outside the face (or NaN, which `clamp` keeps and `as` sends to 0) the answer is a
    // point on its edge whatever the rounding: clamped first, the sums below cannot overflow.
    let (u, v) = (u.clamp(-1.0, nf + 1.0), v.clamp(-1.0, nf + 1.0));
    let w = nf - u - v;
    // `as` truncates towards zero: after adding a half, that rounds values from -0.5 up, and
    // takes -1 to -0.5 to 0 or -1, which the clamp at the end puts on the face.
    let round = |x: f64| (x + 0.5) as i64;
    let (mut ru, mut rv, rw) = (round(u), round(v), round(w));
    let (du, dv, dw) = (ru as f64 - u, rv as f64 - v, rw as f64 - w);
    let excess = ru + rv + rw - n as i64;
    // Branch-free: which one to move is hard to predict.
    let (up, down) = (i64::from(excess > 0), i64::from(excess < 0));
    let (u_most, v_most) = (du >= dv && du >= dw, dv > du && dv >= dw);
    let (u_least, v_least) = (du <= dv && du <= dw, dv < du && dv <= dw);
    ru += down * i64::from(u_least) - up * i64::from(u_most);
    rv += down * i64::from(v_least) - up * i64::from(v_most);
    let i = ru.clamp(0, n as i64) as usize;
    let j = rv.clamp(0, (n - i) as i64) as usize;
    (i, j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::sphere_score;

    fn brute_force(mesh: &Mesh, r: &[f64; 3]) -> u32 {
        let length = dot(r, r).sqrt();
        let q = r.map(|x| x / length);
        let mut best = (f64::NEG_INFINITY, 0);
        for (id, unit) in mesh.units.iter().enumerate() {
            let score = sphere_score(unit, &q);
            if score > best.0 {
                best = (score, id as u32);
            }
        }
        best.1
    }

    #[test]
    fn the_faces_of_each_half_sector_are_stacked_and_found() {
        use rand::{RngExt, SeedableRng};
        let mesh = Mesh::build(3);
        let locator = LatticeLocator::new(&mesh);
        let mut rng = rand::rngs::SmallRng::seed_from_u64(11);
        let mut found = 0;
        for _ in 0..20_000 {
            let r: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let face = locator.face_of(&r);
            // The face found holds the direction, up to rounding at its edges.
            let coordinates = locator.frames[face].rows.map(|row| dot(&row, &r));
            let least = coordinates.iter().fold(f64::INFINITY, |m, &x| m.min(x));
            assert!(least > -1e-12, "{r:?}: face {face}, coordinates {coordinates:?}");
            found += usize::from(least >= 0.0);
        }
        assert!(found > 19_990, "{found}");
        for h in 0..HALF_SECTORS {
            let (sin, cos) = (36.0 * h as f64 + 18.0).to_radians().sin_cos();
            let faces = locator.sectors[meridian_mask(cos, sin)].faces;
            let mut sorted = faces.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), 4, "half-sector {h}: {faces:?}");
        }
    }

    #[test]
    fn hexagonal_rounding_picks_the_nearest_lattice_point() {
        assert_eq!(round_lattice(4, 1.1, 0.9), (1, 1));
        assert_eq!(round_lattice(4, 0.2, 0.3), (0, 0));
        // Barycentric (0.3, 0.4, 3.3) rounds to (0, 0, 3), one short: v moved down most (0.4)
        // and is put back up. (0, 1) is the nearest corner of the small triangle.
        assert_eq!(round_lattice(4, 0.3, 0.4), (0, 1));
        // (0.7, 0.6, 2.7) rounds to (1, 1, 3), one too many: v moved up most (0.4) and is
        // taken back.
        assert_eq!(round_lattice(4, 0.7, 0.6), (1, 0));
        assert_eq!(round_lattice(4, -0.3, 4.4), (0, 4));
        assert_eq!(round_lattice(4, f64::NAN, 1.0), (0, 1));
        assert_eq!(round_lattice(4, 9.0, 9.0), (4, 0));
    }

    /// The lattice lookup proves the brute-force answer for most queries, never a wrong one,
    /// and hands the rest back with a node at or beside the answer.
    #[test]
    fn the_lattice_decides_most_queries_and_only_rightly() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::SmallRng::seed_from_u64(21);
        for frequency in [1, 2, 3, 5, 14, 40, 128, 256] {
            let mesh = Mesh::build(frequency);
            let locator = LatticeLocator::new(&mesh);
            // At N = 256 (the finest dome, the smallest margins) a brute-force scan is 655,362
            // nodes.
            let samples = match frequency {
                256 => 400,
                41.. => 3_000,
                _ => 20_000,
            };
            let mut undecided = 0;
            for _ in 0..samples {
                let raw: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let scale = [1.0, 3.7, 1e-90, 1e90][rng.random_range(0..4)];
                let raw = raw.map(|x| x * scale);
                let answer = brute_force(&mesh, &raw);
                match locator.nearest(&raw) {
                    Ok(id) => assert_eq!(id, answer, "N = {frequency}, {raw:?}"),
                    Err(hint) => {
                        undecided += 1;
                        let hint = hint.expect("in range") as usize;
                        let run = &mesh.neighbours
                            [mesh.neighbour_offsets[hint] as usize..mesh.neighbour_offsets[hint + 1] as usize];
                        assert!(hint == answer as usize || run.contains(&answer), "N = {frequency}: {raw:?}");
                    }
                }
            }
            println!("N = {frequency}: {undecided} of {samples} left to the walk");
            // Below N = 14 most nodes sit on the icosahedron's edges, where only the disk decides.
            let share = if frequency >= 14 { 20 } else { 4 };
            assert!(undecided * share < samples, "N = {frequency}: {undecided} of {samples} undecided");
            // Nodes, edge midpoints and face centres: the answer or a hand-over, never wrong.
            for (id, unit) in mesh.units.iter().enumerate().take(3_000) {
                let neighbour = mesh.units[mesh.neighbours[mesh.neighbour_offsets[id] as usize] as usize];
                let midpoint = [0, 1, 2].map(|k| unit[k] + neighbour[k]);
                assert_eq!(locator.nearest(unit), Ok(id as u32), "N = {frequency}: node {id}");
                if let Ok(found) = locator.nearest(&midpoint) {
                    panic!("N = {frequency}: midpoint of {id} decided as {found}");
                }
            }
            assert_eq!(locator.nearest(&[1e-200, 0.0, 0.0]), Err(None));
        }
    }
}
