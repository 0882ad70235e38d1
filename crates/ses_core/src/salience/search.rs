//! The focus search (spec 5; seed IV.C): the most salient node, ties to the lowest id, found
//! by skipping the blocks whose upper bound cannot beat the best found so far.

use std::cell::RefCell;

use super::{BLOCK, SalienceField};
use crate::options::Decay;

/// What a search writes as it goes: the approximate salience of the nodes of the blocks it
/// scans, the exponential classes' decay factors, and the blocks scanned with their best and
/// their new bound.
#[derive(Debug, Default)]
struct SearchBuffers {
    scratch: Vec<f64>,
    factors: Vec<f64>,
    scanned: Vec<(usize, f64, f64)>,
}

thread_local! {
    /// The buffers of the searches on this thread (a search only reads the field).
    static BUFFERS: RefCell<SearchBuffers> = RefCell::new(SearchBuffers::default());
}

impl SalienceField {
    /// The winning node at time `t` (the clock), with its salience, `None` when no node is
    /// salient; ties go to the lowest id. The blocks scanned keep their tightened bounds, so
    /// that the searches after it skip more. `inhibition` is the inhibition-of-return factor
    /// per node, applied to the approximate scan only when `inhibition_on` (it is all ones
    /// otherwise).
    pub(crate) fn winner(&mut self, t: f64, inhibition: &[f64], inhibition_on: bool) -> Option<(usize, f64)> {
        BUFFERS.with_borrow_mut(|buffers| {
            let found = self.search(t, inhibition, inhibition_on, buffers);
            for &(b, _, bound) in &buffers.scanned {
                self.block_bound[b] = bound;
            }
            found
        })
    }

    /// [`SalienceField::winner`] as a read: the bounds stay as the last scan and the
    /// registrations since left them (valid, if looser).
    pub(crate) fn winner_read(&self, t: f64, inhibition: &[f64], inhibition_on: bool) -> Option<(usize, f64)> {
        BUFFERS.with_borrow_mut(|buffers| self.search(t, inhibition, inhibition_on, buffers))
    }

    /// Finds the winning node. Nodes come in blocks of [`BLOCK`], each with an upper bound
    /// on its salience: its present salience when last scanned or registered into (salience
    /// only falls in between, and every registration raises the bound). Blocks whose bound is
    /// below the best salience found so far are skipped; the others are scanned through the
    /// `f64` leading parts, and every node within the scan's error bound of the best is
    /// evaluated exactly in double-double. The blocks scanned, with their new bounds, are
    /// left in `buffers.scanned`.
    fn search(
        &self,
        t: f64,
        inhibition: &[f64],
        inhibition_on: bool,
        buffers: &mut SearchBuffers,
    ) -> Option<(usize, f64)> {
        let n = self.sums.len();
        let blocks = self.block_bound.len();
        // Start from the block with the highest bound: its best usually prunes the rest.
        let mut first = 0;
        for b in 0..blocks {
            if self.block_bound[b] > self.block_bound[first] {
                first = b;
            }
        }
        let SearchBuffers { scratch, factors, scanned } = buffers;
        if scratch.len() < n {
            scratch.resize(n, 0.0);
        }
        factors.clear();
        if self.decay == Decay::Exponential {
            factors.extend(self.exp_classes.iter().map(|c| (-(t - c.t_ref) / c.age_limit_secs).exp()));
        }
        let mut best = f64::NEG_INFINITY;
        let mut magnitude = 0.0_f64;
        scanned.clear();
        for b in std::iter::once(first).chain((0..blocks).filter(|&b| b != first)) {
            if self.block_bound[b] <= 0.0 || self.block_bound[b] < best * (1.0 - 1e-9) {
                continue;
            }
            let range = b * BLOCK..((b + 1) * BLOCK).min(n);
            let (block_best, block_magnitude, bound) =
                self.scan_block(range, t, factors, inhibition, inhibition_on, scratch);
            best = best.max(block_best);
            magnitude = magnitude.max(block_magnitude);
            scanned.push((b, block_best, bound));
        }
        // The leading parts differ from the exact sums by at most a few ulps of the largest
        // term; every node that close to the best is a candidate and is evaluated exactly.
        let tolerance = 16.0 * f64::EPSILON * magnitude.max(best.abs());
        let threshold = best - tolerance;
        let mut winner: Option<(usize, f64)> = None;
        scanned.sort_unstable_by_key(|&(b, _, _)| b);
        for &(b, block_best, _) in scanned.iter() {
            if block_best < threshold {
                continue;
            }
            // `k` indexes three arrays and the exact evaluation alike.
            #[allow(clippy::needless_range_loop)]
            for k in b * BLOCK..((b + 1) * BLOCK).min(n) {
                if scratch[k] < threshold || self.sums[k].reach == 0 {
                    continue;
                }
                let s = self.exact(k, t) * inhibition[k];
                if winner.is_none_or(|(_, w)| s > w) {
                    winner = Some((k, s));
                }
            }
        }
        winner.filter(|&(_, s)| s > 0.0)
    }

    /// Approximate salience of the nodes in `range` into `scratch`; returns the block's best,
    /// a bound on the magnitude of its terms, and its new upper bound.
    fn scan_block(
        &self,
        range: std::ops::Range<usize>,
        t: f64,
        factors: &[f64],
        inhibition: &[f64],
        inhibition_on: bool,
        scratch: &mut [f64],
    ) -> (f64, f64, f64) {
        let scratch = &mut scratch[range.clone()];
        let sums = &self.sums[range.clone()];
        let (magnitude, bound) = match self.decay {
            Decay::Linear => {
                // The largest magnitude of a node's terms in the block (the trailing parts,
                // dropped here, are below an ulp of each).
                let mut magnitude = 0.0_f64;
                for (s, node) in scratch.iter_mut().zip(sums) {
                    let [p, q] = node.pq_hi;
                    let decayed = (t - node.epoch) * q;
                    *s = p - decayed + node.c.hi;
                    let m = p.abs() + decayed.abs() + node.c.hi.abs();
                    magnitude = if m > magnitude { m } else { magnitude };
                }
                // Salience only falls while nothing is registered (`Q >= 0`), and every
                // registration raises the bound again, so the block's present best, within
                // the leading parts' error, bounds it from now on.
                let bound = (max_lanes(scratch) + 16.0 * f64::EPSILON * magnitude).max(0.0);
                (magnitude, bound)
            }
            Decay::Exponential => {
                for (s, node) in scratch.iter_mut().zip(sums) {
                    *s = node.c.hi;
                }
                for (class, f) in self.exp_classes.iter().zip(factors) {
                    for (s, r) in scratch.iter_mut().zip(&class.hi[range.clone()]) {
                        *s += r * f;
                    }
                }
                // Exponential terms only shrink, so the present best bounds the block too.
                let best = max_lanes(scratch);
                (best.abs() * (1.0 + 1e-6), best.max(0.0))
            }
        };
        if inhibition_on {
            for (s, f) in scratch.iter_mut().zip(&inhibition[range]) {
                *s *= f;
            }
        }
        let bound = bound * (1.0 + 1e-9) + f64::MIN_POSITIVE;
        (max_lanes(scratch), magnitude, bound)
    }
}

/// The largest value of a slice, in four independent lanes so the compiler can vectorise it
/// (`f64::max` in one chain cannot be). `-inf` for an empty slice.
fn max_lanes(xs: &[f64]) -> f64 {
    let mut lanes = [f64::NEG_INFINITY; 4];
    let chunks = xs.chunks_exact(4);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, &x) in lanes.iter_mut().zip(chunk) {
            *lane = if x > *lane { x } else { *lane };
        }
    }
    for &x in rest {
        lanes[0] = if x > lanes[0] { x } else { lanes[0] };
    }
    lanes.iter().copied().fold(f64::NEG_INFINITY, |a, b| if b > a { b } else { a })
}
