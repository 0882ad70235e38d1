//! Where an event's incidence and task relevance reach: the spatial kernel
//! `g(E) exp(-D^2 / a_I)` over the nodes within `max_edges` of the registration node (spec 5,
//! eq 4.1 and 4.2), and the band of a one-dimensional event.
//!
//! [`Spreads`] owns the neighbourhood table (per node, the nodes within `max_edges` with their
//! hops and squared distances) and one kernel table per distinct `a_I` aligned with it, so
//! that a two-dimensional event stores nothing of its spread but the table's number. Band
//! spreads, and every spread on a dome too large for a table, are explicit lists.

use std::sync::Arc;

use nalgebra::Vector3;
use ses_dome::{Dome, Metric, NodeId};

use crate::options::{OneD, SesOptions};

/// Elevation band along which one-dimensional events spread (spec 5), degrees.
const BAND_EL_DEG: (f64, f64) = (-45.0, 10.0);
/// Neighbourhood tables larger than this many entries are not precomputed; spreads are then
/// found by breadth-first search per registration.
const MAX_TABLE_ENTRIES: usize = 24_000_000;

/// The nodes an event's spread reaches, with the spatial kernel `g(E) exp(-D^2 / a_I)`.
#[derive(Debug, Clone)]
pub(crate) enum Spread {
    /// The registration node's row of the neighbourhood table, with kernel table `table`
    /// (one per distinct `a_I`): nothing stored per event.
    Table(u16),
    /// Nodes and weights, sorted by node (one-dimensional band events, or domes too large
    /// for a table).
    Explicit(Vec<(u32, f64)>),
}

/// Precomputed spreads: for each node, the nodes within `max_edges` with hops and distance.
#[derive(Debug, Clone)]
pub(crate) struct Neighbourhoods {
    /// Row `j` is `offsets[j]..offsets[j + 1]` of the arrays below.
    pub(crate) offsets: Vec<u32>,
    /// The nodes of each row, ring by ring (by id within a ring).
    pub(crate) nodes: Vec<u32>,
    /// Hops from the row's node.
    pub(crate) hops: Vec<u8>,
    /// Squared distance from the row's node, square degrees.
    dist2_deg2: Vec<f64>,
    /// Kernel weights per distinct `a_I` (by its bits), aligned with `nodes`.
    pub(crate) kernels: Vec<(u64, Vec<f64>)>,
}

impl Neighbourhoods {
    /// The index range of node `node`'s row.
    #[inline]
    pub(crate) fn row(&self, node: usize) -> std::ops::Range<usize> {
        self.offsets[node] as usize..self.offsets[node + 1] as usize
    }
}

/// The spread tables of one SES, and the reused buffers of band spreads.
#[derive(Debug, Clone)]
pub(crate) struct Spreads {
    dome: Arc<Dome>,
    /// `None` on a dome too large for a table.
    pub(crate) hood: Option<Neighbourhoods>,
    metric: Metric,
    max_edges: u32,
    edge_factor: bool,
    frequency: u32,
    band_scratch: BandScratch,
    /// Whether a band's spread is divided by its largest weight (`one_d = "normalised_band"`).
    normalise_band: bool,
}

/// Reused buffers of [`Spreads::band_kernel`]: a weight and a mark per node, and the nodes
/// marked.
#[derive(Debug, Clone, Default)]
struct BandScratch {
    weights: Vec<f64>,
    seen: Vec<bool>,
    touched: Vec<u32>,
}

impl Spreads {
    /// The tables of `options` on `dome`, with a kernel table for the SES-wide `a_i` and for
    /// each distinct SPM `a_i` configured (8 bytes per entry of the neighbourhood table), so
    /// that no first post pays for one; those of azimuth-only events' bands (`a_I / 2`) are
    /// built on first use.
    pub(crate) fn new(dome: Arc<Dome>, options: &SesOptions) -> Self {
        let hood = build_neighbourhoods(&dome, options.max_edges, options.metric);
        let mut spreads = Self {
            dome,
            hood,
            metric: options.metric,
            max_edges: options.max_edges,
            edge_factor: options.edge_factor,
            frequency: options.frequency.get(),
            band_scratch: BandScratch::default(),
            normalise_band: options.one_d == OneD::NormalisedBand,
        };
        for a_i in std::iter::once(options.a_i).chain(options.spm.values().filter_map(|s| s.a_i)) {
            spreads.kernel_table(a_i);
        }
        spreads
    }

    /// Kernel tables built so far.
    #[cfg(test)]
    pub(crate) fn kernel_tables(&self) -> usize {
        self.hood.as_ref().map_or(0, |h| h.kernels.len())
    }

    /// The spread of an event registered at `node` with width `a_i`: a band at `az_deg` for
    /// a one-dimensional event spread as a band (with `a_i` halved, spec 5), else a point.
    pub(crate) fn spread(&mut self, node: NodeId, az_deg: f64, band: bool, a_i: f64) -> Spread {
        if band {
            return Spread::Explicit(self.band_kernel(az_deg, a_i / 2.0));
        }
        match self.kernel_table(a_i) {
            Some(table) => Spread::Table(table),
            None => Spread::Explicit(self.point_kernel(node, a_i)),
        }
    }

    /// Index of the kernel table for `a_i`, computed on first use.
    fn kernel_table(&mut self, a_i: f64) -> Option<u16> {
        let edge_factor = self.edge_factor;
        let hood = self.hood.as_mut()?;
        let bits = a_i.to_bits();
        if let Some(i) = hood.kernels.iter().position(|(b, _)| *b == bits) {
            return u16::try_from(i).ok();
        }
        let i = u16::try_from(hood.kernels.len()).ok()?;
        let weights = hood
            .hops
            .iter()
            .zip(&hood.dist2_deg2)
            .map(|(&hops, &d2)| kernel_weight(u32::from(hops), d2, a_i, edge_factor))
            .collect();
        hood.kernels.push((bits, weights));
        Some(i)
    }

    /// The spread of a point event as explicit (node, weight) pairs, sorted by node, for a
    /// dome without a kernel table (too many nodes for one): computed from the ring.
    fn point_kernel(&self, node: NodeId, a_i: f64) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = self
            .dome
            .ring_neighbourhood(node, self.max_edges)
            .iter()
            .map(|r| {
                let d = self.dome.distance_deg(node, r.node, self.metric);
                (r.node.get(), kernel_weight(r.hops, d * d, a_i, self.edge_factor))
            })
            .collect();
        out.sort_unstable_by_key(|e| e.0);
        out
    }

    /// Spread of a one-dimensional event: from every distinct nearest node along the band
    /// at its azimuth, summed per node (a node can be reached from several band nodes).
    fn band_kernel(&mut self, az_deg: f64, a_i: f64) -> Vec<(u32, f64)> {
        let band_nodes = self.band_nodes(az_deg);
        let table = self.kernel_table(a_i);
        let n = self.dome.node_count();
        // Summed per node in band order, as a stable sort of all the kernels' entries would.
        let mut scratch = std::mem::take(&mut self.band_scratch);
        scratch.weights.resize(n, 0.0);
        scratch.seen.resize(n, false);
        scratch.touched.clear();
        let mut add = |k: u32, w: f64| {
            let i = k as usize;
            if !scratch.seen[i] {
                scratch.seen[i] = true;
                scratch.touched.push(k);
            }
            scratch.weights[i] += w;
        };
        match (table, self.hood.as_ref()) {
            (Some(table), Some(hood)) => {
                let weights = &hood.kernels[usize::from(table)].1;
                for node in band_nodes {
                    let row = hood.row(node.index());
                    for (&k, &w) in hood.nodes[row.clone()].iter().zip(&weights[row]) {
                        add(k, w);
                    }
                }
            }
            _ => {
                for node in band_nodes {
                    for (k, w) in self.point_kernel(node, a_i) {
                        add(k, w);
                    }
                }
            }
        }
        scratch.touched.sort_unstable();
        let mut merged: Vec<(u32, f64)> = scratch
            .touched
            .iter()
            .map(|&k| {
                let i = k as usize;
                let w = std::mem::take(&mut scratch.weights[i]);
                scratch.seen[i] = false;
                (k, w)
            })
            .collect();
        self.band_scratch = scratch;
        if self.normalise_band {
            normalise_peak(&mut merged);
        }
        merged
    }

    /// The distinct nearest nodes at el = -45 + s * step (s = 0, 1, ..., the last clamped to
    /// 10 deg; a step of an eighth of the node spacing) along the meridian at `az_deg`, in
    /// order of elevation. Every sample is looked up: a meridian along one of the dome's
    /// planes of symmetry (az = 0, 180, ...) runs on the boundary between two nodes' cells,
    /// where rounding picks one or the other from sample to sample, and skipping samples
    /// would lose one of them.
    fn band_nodes(&self, az_deg: f64) -> Vec<NodeId> {
        let step_deg = band_step_deg(self.frequency);
        let steps = ((BAND_EL_DEG.1 - BAND_EL_DEG.0) / step_deg).ceil() as u32;
        // `unit_from_az_el`'s arithmetic, with the azimuth's sine and cosine taken once; each
        // sample's search starts from the last node found, usually the answer or next to it.
        let (sin_az, cos_az) = az_deg.to_radians().sin_cos();
        let mut nodes: Vec<NodeId> = Vec::new();
        for s in 0..=steps {
            let el = (BAND_EL_DEG.0 + f64::from(s) * step_deg).min(BAND_EL_DEG.1);
            let node = match self.metric {
                Metric::Sphere => {
                    let (sin_el, cos_el) = el.to_radians().sin_cos();
                    let unit = Vector3::new(cos_el * cos_az, cos_el * sin_az, sin_el);
                    match nodes.last() {
                        Some(&last) => self.dome.nearest_from(last, &unit, Metric::Sphere),
                        None => self.dome.nearest(&unit, Metric::Sphere),
                    }
                }
                Metric::AzEl => self.dome.nearest_az_el(az_deg, el, Metric::AzEl),
            };
            // The azimuth was validated, and every sample's elevation is finite.
            let Ok(node) = node else { continue };
            if nodes.last() != Some(&node) && !nodes.contains(&node) {
                nodes.push(node);
            }
        }
        nodes
    }

    /// Calls `f` with each node within `rings` rings of `centre`, nearest first (ring by ring,
    /// by id within a ring), from the table where it reaches that far.
    pub(crate) fn for_each_ring_node(&self, centre: NodeId, rings: u32, mut f: impl FnMut(usize)) {
        if let Some(hood) = &self.hood
            && rings <= self.max_edges
        {
            let row = hood.row(centre.index());
            for i in row {
                if u32::from(hood.hops[i]) > rings {
                    break;
                }
                f(hood.nodes[i] as usize);
            }
            return;
        }
        for r in self.dome.ring_neighbourhood(centre, rings) {
            f(r.node.index());
        }
    }
}

/// The spatial kernel `g(E) exp(-D^2 / a_I)` (eq 4.1, 4.2) at `hops` edges and squared
/// distance `dist2_deg2`; `g(E) = 1 / E` with the edge factor, 1 at the centre or without it.
/// Divides a spread's weights by the largest, so that it peaks at 1.
pub(crate) fn normalise_peak(weights: &mut [(u32, f64)]) {
    let peak = weights.iter().map(|w| w.1).fold(0.0, f64::max);
    if peak > 0.0 {
        for w in weights.iter_mut() {
            w.1 /= peak;
        }
    }
}

fn kernel_weight(hops: u32, dist2_deg2: f64, a_i: f64, edge_factor: bool) -> f64 {
    let g = if hops == 0 || !edge_factor { 1.0 } else { 1.0 / f64::from(hops) };
    g * (-dist2_deg2 / a_i).exp()
}

/// The band's elevation step at a frequency: an eighth of the node spacing, degrees.
fn band_step_deg(frequency: u32) -> f64 {
    let spacing_deg = 63.434_948_822_922 / f64::from(frequency);
    spacing_deg / 8.0
}

/// The (node, weight) pairs a spread from registration node `node` reaches.
pub(crate) fn reach<'a>(hood: Option<&'a Neighbourhoods>, spread: &'a Spread, node: u32) -> Reach<'a> {
    match (spread, hood) {
        (Spread::Table(table), Some(hood)) => table_reach(hood, *table, node),
        (Spread::Table(_), None) => Reach::Explicit([].iter()),
        (Spread::Explicit(entries), _) => Reach::Explicit(entries.iter()),
    }
}

/// The row of registration node `node` in the neighbourhood table, with kernel `table`.
pub(crate) fn table_reach(hood: &Neighbourhoods, table: u16, node: u32) -> Reach<'_> {
    let weights = &hood.kernels[usize::from(table)].1;
    let range = hood.row(node as usize);
    Reach::Table(hood.nodes[range.clone()].iter().zip(&weights[range]))
}

/// Iterator of [`reach`]: a row of the neighbourhood table, or an explicit list.
#[derive(Clone)]
pub(crate) enum Reach<'a> {
    /// A row of the table and its kernel weights.
    Table(std::iter::Zip<std::slice::Iter<'a, u32>, std::slice::Iter<'a, f64>>),
    /// An explicit spread.
    Explicit(std::slice::Iter<'a, (u32, f64)>),
}

impl Iterator for Reach<'_> {
    type Item = (usize, f64);

    #[inline]
    fn next(&mut self) -> Option<(usize, f64)> {
        match self {
            Self::Table(pairs) => pairs.next().map(|(&k, &w)| (k as usize, w)),
            Self::Explicit(entries) => entries.next().map(|&(k, w)| (k as usize, w)),
        }
    }
}

fn build_neighbourhoods(dome: &Dome, max_edges: u32, metric: Metric) -> Option<Neighbourhoods> {
    let n = dome.node_count();
    let ring_size = 1 + 3 * max_edges as usize * (max_edges as usize + 1);
    if n.saturating_mul(ring_size) > MAX_TABLE_ENTRIES || max_edges > 255 {
        return None;
    }
    let mut hood = Neighbourhoods {
        offsets: Vec::with_capacity(n + 1),
        nodes: Vec::with_capacity(n * ring_size),
        hops: Vec::with_capacity(n * ring_size),
        dist2_deg2: Vec::with_capacity(n * ring_size),
        kernels: Vec::new(),
    };
    hood.offsets.push(0);
    for centre in dome.node_ids() {
        for r in dome.ring_neighbourhood(centre, max_edges) {
            let d = dome.distance_deg(centre, r.node, metric);
            hood.nodes.push(r.node.get());
            hood.hops.push(r.hops as u8);
            hood.dist2_deg2.push(d * d);
        }
        hood.offsets.push(hood.nodes.len() as u32);
    }
    Some(hood)
}
