//! Nearest node by (az, el) distance: a bucket grid in (az, el) and an exact search.
//!
//! Rows are elevation bands of equal height; each row is cut into equal azimuth columns, fewer
//! towards the poles so a cell covers about the same solid angle everywhere, and its nodes are
//! stored cell by cell, so any azimuth interval of a row is one or two contiguous runs.
//!
//! Each cell also keeps a seed: a node near its centre. A query's distance to its cell's seed
//! bounds the answer's distance from above, so the search scans only the rows within that
//! distance (the query's own row first, then outward, up and down), and in each row only the
//! azimuths within the best distance found so far; it stops in each direction at the first row
//! whose elevation gap alone is too far. Every node that could be nearer than, or tie with, the
//! answer is scanned, so the search is exact whatever the seeds are; good seeds only make it
//! short. Near the poles (az, el) distances are long in azimuth and the search covers more; it
//! stays exact.

use super::az_el_distance_sq_deg2;
use crate::{Node, NodeId};

/// Taken off every lower bound so that a node whose angle sits on a cell edge, and may have
/// been bucketed on either side of it by rounding, is never skipped (rounding is ~1e-13 deg).
const BOUND_SLACK_DEG: f64 = 1e-9;

/// One elevation band of the grid.
#[derive(Debug, Clone, Copy)]
struct GridRow {
    /// Index of the row's first cell in `cell_starts`.
    first_cell: u32,
    /// Number of azimuth columns.
    columns: u32,
    /// Columns per degree of azimuth.
    columns_per_deg: f64,
}

/// The best candidate so far.
#[derive(Debug, Clone, Copy)]
struct Best {
    /// Its squared (az, el) distance, degrees^2.
    distance_sq_deg2: f64,
    /// Its id.
    id: u32,
}

/// Tables for the AzEl metric.
#[derive(Debug, Clone)]
pub(super) struct AzElLocator {
    /// Rows per degree of elevation.
    rows_per_deg: f64,
    /// Height of every row, degrees.
    row_height_deg: f64,
    /// The rows from the nadir up.
    rows: Vec<GridRow>,
    /// Start of each cell's run in the entries, plus one end marker.
    cell_starts: Vec<u32>,
    /// (az, el) of each entry, degrees, cell by cell (bit-for-bit the nodes' own angles).
    entry_az_el_deg: Vec<[f64; 2]>,
    /// Node id of each entry.
    entry_id: Vec<u32>,
    /// Seed of each cell, as an entry index: the node the sphere metric finds nearest the
    /// cell's centre.
    seeds: Vec<u32>,
}

impl AzElLocator {
    /// Buckets the nodes of a dome of frequency `frequency`; `seed_of(az_deg, el_deg)` gives
    /// the id of a node near a direction (any node is correct, a near one is fast).
    pub(super) fn new(frequency: u32, nodes: &[Node], seed_of: impl Fn(f64, f64) -> u32) -> Self {
        // About one node per cell: rows as tall as the rings are apart (3N rings over 180
        // degrees), columns as wide as that on the sphere.
        let row_count = 3 * frequency as usize;
        let row_height_deg = 180.0 / row_count as f64;
        let mut rows = Vec::with_capacity(row_count);
        let mut cell_count = 0_u32;
        for row in 0..row_count {
            let low_deg = -90.0 + row as f64 * row_height_deg;
            let high_deg = low_deg + row_height_deg;
            let widest_cos = if low_deg <= 0.0 && high_deg >= 0.0 {
                1.0
            } else {
                low_deg.to_radians().cos().max(high_deg.to_radians().cos())
            };
            let columns = ((360.0 * widest_cos / row_height_deg).ceil() as u32).max(1);
            rows.push(GridRow { first_cell: cell_count, columns, columns_per_deg: f64::from(columns) / 360.0 });
            cell_count += columns;
        }
        let mut locator = Self {
            rows_per_deg: row_count as f64 / 180.0,
            row_height_deg,
            rows,
            cell_starts: vec![0; cell_count as usize + 1],
            entry_az_el_deg: vec![[0.0; 2]; nodes.len()],
            entry_id: vec![0; nodes.len()],
            seeds: vec![0; cell_count as usize],
        };
        // Counting sort of the nodes into cells; within a cell they stay in id order.
        let cells: Vec<usize> = nodes.iter().map(|node| locator.cell_of(node.az_deg, node.el_deg)).collect();
        for &cell in &cells {
            locator.cell_starts[cell + 1] += 1;
        }
        for cell in 0..cell_count as usize {
            locator.cell_starts[cell + 1] += locator.cell_starts[cell];
        }
        let mut fill = locator.cell_starts.clone();
        for (node, &cell) in nodes.iter().zip(&cells) {
            let slot = fill[cell] as usize;
            locator.entry_az_el_deg[slot] = [node.az_deg, node.el_deg];
            locator.entry_id[slot] = node.id.0;
            fill[cell] += 1;
        }
        let mut entry_of_id = vec![0_u32; nodes.len()];
        for (entry, &id) in locator.entry_id.iter().enumerate() {
            entry_of_id[id as usize] = entry as u32;
        }
        for row in 0..row_count {
            let grid_row = locator.rows[row];
            let el_deg = -90.0 + (row as f64 + 0.5) * row_height_deg;
            for column in 0..grid_row.columns {
                let az_deg = -180.0 + (f64::from(column) + 0.5) / grid_row.columns_per_deg;
                let seed = seed_of(az_deg, el_deg);
                locator.seeds[(grid_row.first_cell + column) as usize] = entry_of_id[seed as usize];
            }
        }
        locator
    }

    /// Bytes held by the tables.
    pub(super) fn table_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.rows.len() * std::mem::size_of::<GridRow>()
            + self.cell_starts.len() * std::mem::size_of::<u32>()
            + self.entry_az_el_deg.len() * std::mem::size_of::<[f64; 2]>()
            + self.entry_id.len() * std::mem::size_of::<u32>()
            + self.seeds.len() * std::mem::size_of::<u32>()
    }

    /// Row of elevation `el_deg` in [-90, 90]. Truncation is floor for the non-negative value.
    #[inline]
    fn row_of(&self, el_deg: f64) -> usize {
        (((el_deg + 90.0) * self.rows_per_deg) as usize).min(self.rows.len() - 1)
    }

    /// Cell index of azimuth `az_deg` in (-180, 180] within row `row`.
    #[inline]
    fn cell_in_row(&self, row: usize, az_deg: f64) -> usize {
        let row = &self.rows[row];
        let column = (((az_deg + 180.0) * row.columns_per_deg) as usize).min(row.columns as usize - 1);
        row.first_cell as usize + column
    }

    /// Cell index of (az, el), az in (-180, 180], el in [-90, 90].
    fn cell_of(&self, az_deg: f64, el_deg: f64) -> usize {
        self.cell_in_row(self.row_of(el_deg), az_deg)
    }

    /// The node nearest (az, el) (az in (-180, 180], el in [-90, 90]), ties to the lowest id.
    pub(super) fn nearest(&self, az_deg: f64, el_deg: f64) -> NodeId {
        let home = self.row_of(el_deg);
        let seed = self.seeds[self.cell_in_row(home, az_deg)] as usize;
        let [seed_az_deg, seed_el_deg] = self.entry_az_el_deg[seed];
        let mut best = Best {
            distance_sq_deg2: az_el_distance_sq_deg2(az_deg, el_deg, seed_az_deg, seed_el_deg),
            id: self.entry_id[seed],
        };
        self.scan_row(home, 0.0, az_deg, el_deg, &mut best);
        let (mut up, mut down) = (true, true);
        for step in 1..self.rows.len() {
            if up {
                let row = home + step;
                up = row < self.rows.len() && {
                    let low_deg = -90.0 + row as f64 * self.row_height_deg;
                    self.scan_row_within(row, low_deg - el_deg, az_deg, el_deg, &mut best)
                };
            }
            if down {
                down = home.checked_sub(step).is_some_and(|row| {
                    let high_deg = -90.0 + (row + 1) as f64 * self.row_height_deg;
                    self.scan_row_within(row, el_deg - high_deg, az_deg, el_deg, &mut best)
                });
            }
            if !(up || down) {
                break;
            }
        }
        NodeId(best.id)
    }

    /// Scans `row` unless its elevation gap alone puts it beyond the best so far; returns
    /// whether the rows beyond it, in the same direction, may still hold a winner.
    fn scan_row_within(&self, row: usize, el_gap_deg: f64, az_deg: f64, el_deg: f64, best: &mut Best) -> bool {
        let el_gap_deg = (el_gap_deg - BOUND_SLACK_DEG).max(0.0);
        let el_gap_sq_deg2 = el_gap_deg * el_gap_deg;
        if el_gap_sq_deg2 > best.distance_sq_deg2 {
            return false;
        }
        self.scan_row(row, el_gap_sq_deg2, az_deg, el_deg, best);
        true
    }

    /// Scores every node of `row` whose azimuth is within the half-width the best distance so
    /// far leaves after the row's squared elevation gap `el_gap_sq_deg2`.
    fn scan_row(&self, row: usize, el_gap_sq_deg2: f64, az_deg: f64, el_deg: f64, best: &mut Best) {
        let grid_row = &self.rows[row];
        let columns = grid_row.columns as usize;
        let first_cell = grid_row.first_cell as usize;
        let half_width_deg = (best.distance_sq_deg2 - el_gap_sq_deg2).max(0.0).sqrt() + BOUND_SLACK_DEG;
        if half_width_deg >= 180.0 {
            self.scan_cells(first_cell, first_cell + columns, az_deg, el_deg, best);
            return;
        }
        // Columns of the azimuth interval, shifted up by one turn (`columns`) so the values are
        // positive and truncation is floor: the interval's left end is above -180 degrees and its
        // right end below 540, so both land in [0, 3 columns).
        let x_deg = az_deg + 180.0;
        let low = ((x_deg - half_width_deg) * grid_row.columns_per_deg + columns as f64) as usize;
        let high = ((x_deg + half_width_deg) * grid_row.columns_per_deg + columns as f64) as usize;
        if high - low + 1 >= columns {
            self.scan_cells(first_cell, first_cell + columns, az_deg, el_deg, best);
        } else if low < columns {
            // Across the -180 seam: the end of the row, then its start.
            self.scan_cells(first_cell + low, first_cell + columns, az_deg, el_deg, best);
            self.scan_cells(first_cell, first_cell + high - columns + 1, az_deg, el_deg, best);
        } else if high >= 2 * columns {
            // Across the +180 seam.
            self.scan_cells(first_cell + low - columns, first_cell + columns, az_deg, el_deg, best);
            self.scan_cells(first_cell, first_cell + high - 2 * columns + 1, az_deg, el_deg, best);
        } else {
            self.scan_cells(first_cell + low - columns, first_cell + high - columns + 1, az_deg, el_deg, best);
        }
    }

    /// Scores every node of the cells `first..end` (contiguous in the entries).
    #[inline]
    fn scan_cells(&self, first: usize, end: usize, az_deg: f64, el_deg: f64, best: &mut Best) {
        let run = self.cell_starts[first] as usize..self.cell_starts[end] as usize;
        for (&[node_az_deg, node_el_deg], &id) in self.entry_az_el_deg[run.clone()].iter().zip(&self.entry_id[run]) {
            let distance_sq_deg2 = az_el_distance_sq_deg2(az_deg, el_deg, node_az_deg, node_el_deg);
            if distance_sq_deg2 < best.distance_sq_deg2 || (distance_sq_deg2 == best.distance_sq_deg2 && id < best.id) {
                *best = Best { distance_sq_deg2, id };
            }
        }
    }
}
