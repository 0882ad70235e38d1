//! Adding and removing an event's terms at the nodes its spread reaches: one loop per
//! direction, decay form and presence of a task term, chosen once per event, so that none of
//! them tests at every node what is the same at all of them.

use super::{BLOCK, EPOCH_SECS, ExpClass, NodeSums, PREFETCH_NODES, SalienceField};
use crate::options::Decay;
use crate::spread::Reach;
use crate::store::Hot;

/// Terms an event adds to its nodes' accumulators (per unit of kernel weight).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Terms {
    /// Linear decay: `alpha`; the term of `P` at a node with epoch `e` is
    /// `u * (t_detect - e) + alpha` (see [`Terms::v`]).
    alpha: f64,
    /// Linear decay: the detection time.
    t_detect: f64,
    /// Linear decay: `alpha / L`.
    u: f64,
    /// Exponential decay: `alpha * exp((t_detect - t_ref) / L)`.
    w: f64,
    /// Constant part (task relevance).
    beta: f64,
}

impl Terms {
    /// Linear decay: the term of `P` at a node whose epoch is `epoch`,
    /// `alpha * ((t_detect - epoch) / L + 1)`.
    #[inline(always)]
    fn v(&self, epoch: f64) -> f64 {
        self.u * (self.t_detect - epoch) + self.alpha
    }
}

impl SalienceField {
    /// The terms of an event as last linked, from its hot fields alone.
    fn terms(&self, hot: &Hot) -> Terms {
        let l = hot.age_limit_secs;
        match self.decay {
            Decay::Linear => {
                Terms { alpha: hot.alpha, t_detect: hot.t_detect, u: hot.alpha / l, w: 0.0, beta: hot.beta }
            }
            Decay::Exponential => {
                let bits = l.to_bits();
                let t_ref =
                    self.exp_classes.iter().find(|c| c.age_limit_bits == bits).map_or(hot.t_detect, |c| c.t_ref);
                let w = hot.alpha * ((hot.t_detect - t_ref) / l).exp();
                Terms { alpha: 0.0, t_detect: 0.0, u: 0.0, w, beta: hot.beta }
            }
        }
    }

    /// Adds (`sign = 1`) or removes (`sign = -1`) the terms of an event whose hot fields are
    /// `hot` at each (node, kernel weight) of `pairs`, at time `now`; nodes left with nothing
    /// reaching them are reset to an exact zero, so no rounding residue outlives the events
    /// that caused it.
    pub(crate) fn apply(&mut self, hot: &Hot, pairs: Reach<'_>, sign: f64, now: f64) {
        let terms = self.terms(hot);
        let class = match self.decay {
            Decay::Exponential => {
                let bits = hot.age_limit_secs.to_bits();
                let class = self.exp_classes.iter().position(|c| c.age_limit_bits == bits);
                if class.is_none() {
                    return; // never linked: no class, nothing to add or take away
                }
                class
            }
            Decay::Linear => None,
        };
        // Borrowed field by field, so that the loop keeps every array at hand instead of
        // reloading it through `self` after each store.
        let Self { sums, exp_classes, block_bound, factors, keep_epochs, .. } = self;
        // The exponential classes' decay factors now, for the new bounds.
        factors.clear();
        factors.extend(exp_classes.iter().map(|c| (-(now - c.t_ref) / c.age_limit_secs).exp()));
        let mut accumulators =
            Accumulators { sums, block_bound, exp_classes, factors, now, class, terms, keep_epochs: *keep_epochs };
        // On a dome whose sums outgrow the cache, a first pass loads every node's line, so
        // that their misses overlap instead of each waiting behind the arithmetic of the
        // nodes before it; on small domes the lines are in the cache and the pass would only
        // cost. A registration with a table spread has prefetched them already.
        if accumulators.sums.len() > PREFETCH_NODES && (sign < 0.0 || hot.table.is_none()) {
            let mut reach = 0_u32;
            for (k, _) in pairs.clone() {
                reach |= accumulators.sums.get(k).map_or(0, |n| n.reach);
            }
            std::hint::black_box(reach);
        }
        match pairs {
            Reach::Table(pairs) => accumulators.each(pairs.map(|(&k, &w)| (k as usize, w)), sign),
            Reach::Explicit(pairs) => accumulators.each(pairs.map(|&(k, w)| (k as usize, w)), sign),
        }
    }
}

/// The per-node sums, borrowed apart from the rest of the SES while a record's terms are
/// added or removed.
struct Accumulators<'a> {
    sums: &'a mut [NodeSums],
    block_bound: &'a mut [f64],
    exp_classes: &'a mut [ExpClass],
    /// Each exponential class's decay factor at the present time.
    factors: &'a [f64],
    /// The present time.
    now: f64,
    /// The exponential class of the record, if the decay is exponential.
    class: Option<usize>,
    terms: Terms,
    /// A restore: the nodes' linear-decay epochs are the snapshot's and must not move.
    keep_epochs: bool,
}

impl Accumulators<'_> {
    /// Adds (`sign = 1`) or removes (`sign = -1`) the record's terms at each (node, kernel
    /// weight) of `pairs`: one loop for each direction, decay form and presence of a task
    /// term, so that none of them tests at every node what is the same at all of them.
    #[inline(always)]
    fn each(&mut self, pairs: impl Iterator<Item = (usize, f64)>, sign: f64) {
        let exp = self.class.is_some();
        match (sign > 0.0, exp, self.terms.beta != 0.0) {
            (true, false, false) => pairs.for_each(|(k, w)| self.add::<false, false>(k, w)),
            (true, false, true) => pairs.for_each(|(k, w)| self.add::<false, true>(k, w)),
            (true, true, false) => pairs.for_each(|(k, w)| self.add::<true, false>(k, w)),
            (true, true, true) => pairs.for_each(|(k, w)| self.add::<true, true>(k, w)),
            (false, false, false) => pairs.for_each(|(k, w)| self.remove::<false, false>(k, w)),
            (false, false, true) => pairs.for_each(|(k, w)| self.remove::<false, true>(k, w)),
            (false, true, false) => pairs.for_each(|(k, w)| self.remove::<true, false>(k, w)),
            (false, true, true) => pairs.for_each(|(k, w)| self.remove::<true, true>(k, w)),
        }
    }

    /// Adds the record's terms at node `k` with kernel weight `weight`, raising the node's
    /// block bound to cover them. `EXP`: the decay is exponential (the record has a class);
    /// `TASK`: the record has a task term.
    #[inline(always)]
    fn add<const EXP: bool, const TASK: bool>(&mut self, k: usize, weight: f64) {
        let Some(node) = self.sums.get_mut(k) else { return };
        let terms = &self.terms;
        if TASK {
            node.c.accumulate(weight * terms.beta);
        }
        // The node's salience now (leading parts) and the magnitude of its terms.
        let (salience, magnitude) = match self.class {
            Some(c) if EXP => {
                if let Some(class) = self.exp_classes.get_mut(c) {
                    add_at(&mut class.hi, &mut class.lo, k, weight * terms.w);
                }
                let s: f64 = self.exp_classes.iter().zip(self.factors).map(|(class, f)| class.hi[k] * f).sum();
                (s + node.c.hi, s.abs() + node.c.hi.abs())
            }
            _ => {
                // A node nothing reaches has zero sums: its epoch is set, not moved, to the
                // present's place on a grid of `EPOCH_SECS`, so that epochs change rarely
                // (a database journals them) and a restore can set them back. A reached one
                // moves only once it is more than `EPOCH_SECS` away.
                if !self.keep_epochs {
                    if node.reach == 0 {
                        node.epoch = epoch_at(self.now);
                    } else if (self.now - node.epoch).abs() > EPOCH_SECS {
                        node.move_epoch(epoch_at(self.now));
                    }
                }
                let v = terms.v(node.epoch);
                crate::dd::accumulate2(&mut node.pq_hi, &mut node.pq_lo, [weight * v, weight * terms.u]);
                let [p, q] = node.pq_hi;
                let decayed = (self.now - node.epoch) * q;
                (p - decayed + node.c.hi, p.abs() + decayed.abs() + node.c.hi.abs())
            }
        };
        node.reach += 1;
        // Salience only falls from now until the next registration raises the bound again, so
        // its present value, within the leading parts' error, bounds it.
        let bound = (salience + 16.0 * f64::EPSILON * magnitude).max(0.0) * (1.0 + 1e-9) + f64::MIN_POSITIVE;
        if let Some(block) = self.block_bound.get_mut(k / BLOCK)
            && bound > *block
        {
            *block = bound;
        }
    }

    /// Subtracts what [`Accumulators::add`] added (the same bits, negated, unless the node's
    /// epoch has moved since), and resets a node nothing reaches any more to an exact zero.
    #[inline(always)]
    fn remove<const EXP: bool, const TASK: bool>(&mut self, k: usize, weight: f64) {
        let Some(node) = self.sums.get_mut(k) else { return };
        let terms = &self.terms;
        match self.class {
            Some(c) if EXP => {
                if let Some(class) = self.exp_classes.get_mut(c) {
                    add_at(&mut class.hi, &mut class.lo, k, -(weight * terms.w));
                }
            }
            _ => {
                let v = terms.v(node.epoch);
                crate::dd::accumulate2(&mut node.pq_hi, &mut node.pq_lo, [-(weight * v), -(weight * terms.u)]);
            }
        }
        if TASK {
            node.c.accumulate(-(weight * terms.beta));
        }
        node.reach -= 1;
        if node.reach == 0 {
            // The epoch stays: the next event here sets it (see `add`).
            *node = NodeSums { epoch: node.epoch, ..NodeSums::default() };
            if EXP {
                for class in self.exp_classes.iter_mut() {
                    class.hi[k] = 0.0;
                    class.lo[k] = 0.0;
                }
            }
        }
    }
}

/// The linear-decay epoch for a node first reached at `now`: `now` rounded down to a
/// multiple of [`EPOCH_SECS`].
#[inline]
fn epoch_at(now: f64) -> f64 {
    (now / EPOCH_SECS).floor() * EPOCH_SECS
}

/// Adds `x` to the compensated sum `hi[k] + lo[k]` with an error-free two-sum.
#[inline]
fn add_at(hi: &mut [f64], lo: &mut [f64], k: usize, x: f64) {
    let (s, e) = crate::dd::two_sum(hi[k], x);
    hi[k] = s;
    lo[k] += e;
}
