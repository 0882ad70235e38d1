//! The attention network's salience field (spec 5, eq 4.3-4.8; seed IV.C): every node's
//! salience kept incrementally, exactly enough to match a recomputation, and the search for
//! the most salient node.
//!
//! [`SalienceField`] owns, per node, compensated sums of the terms every live event adds
//! there (`NodeSums`), from which a node's salience at any time is a few operations; under
//! exponential decay, one accumulator per distinct age limit (`ExpClass`); and, per block of
//! [`BLOCK`] nodes, an upper bound on salience that lets the focus search skip most blocks.
//! Adding and removing an event's terms is `accumulate.rs`; the focus search is `search.rs`.
//!
//! # Memory layout
//! Each node's sums (`P`, `Q`, `C` as double-doubles, how many events reach it, and the
//! node's linear-decay epoch) share one 64-byte line, so a registration touches one line per
//! node of its spread; `P` and `Q` sit side by side so one packed two-sum updates both. On
//! domes whose sums outgrow the cache (over [`PREFETCH_NODES`] nodes), the lines a spread will
//! touch are loaded ahead of the arithmetic (see `Ses::post` and `accumulate.rs`).

mod accumulate;
mod search;

use crate::dd::Dd;
use crate::options::Decay;
use crate::prefetch::prefetch;

/// Rebase an exponential-decay class once its reference time is this many age limits old,
/// long before `exp` could overflow.
const EXP_REBASE_AGES: f64 = 32.0;
/// Nodes per block of the focus search's upper bounds.
const BLOCK: usize = 64;
/// A node's linear-decay epoch moves to the present when an event is added there and the
/// epoch is more than this many seconds away (see [`NodeSums::epoch`]): rarely, so that the
/// branch is predicted.
const EPOCH_SECS: f64 = 1024.0;
/// Domes with more nodes than this (1 MiB of [`NodeSums`], half a core's L2 cache on the
/// machines we measure on) load the lines of a spread's nodes before updating them.
pub(crate) const PREFETCH_NODES: usize = 16_384;

/// One exponential-decay accumulator: the sums of the events of one age limit, each term
/// `alpha * exp((t_detect - t_ref) / L)`, so that the class's salience at `t` is its sum times
/// `exp(-(t - t_ref) / L)`.
#[derive(Debug, Clone)]
struct ExpClass {
    age_limit_bits: u64,
    age_limit_secs: f64,
    t_ref: f64,
    hi: Vec<f64>,
    lo: Vec<f64>,
    live: usize,
}

/// A node's compensated sums, side by side in one cache line: a registration reads and
/// writes one line per node it reaches. Every term is added with an error-free two-sum, its
/// rounding error kept in `lo`: a term later subtracted with the same bits cancels to within
/// ~1e-32 of the largest sum the node has held, however many events came and went.
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(64))]
pub(crate) struct NodeSums {
    /// Leading parts of the linear decay's `P = sum w alpha ((t_detect - epoch) / L + 1)` and
    /// `Q = sum w alpha / L`, side by side so one packed two-sum updates both; the salience
    /// is `P - (t - epoch) Q + C`.
    pub(crate) pq_hi: [f64; 2],
    /// Trailing parts of `P` and `Q`.
    pub(crate) pq_lo: [f64; 2],
    /// The constant (task relevance) part.
    pub(crate) c: Dd,
    /// Live events whose spread reaches the node.
    pub(crate) reach: u32,
    /// The linear decay's epoch at this node, always a multiple of [`EPOCH_SECS`]: set to the
    /// present's multiple when an event reaches the node while nothing else does (the sums
    /// are zero, so nothing is rewritten), and moved there (rewriting `P` as
    /// `P - (t - epoch) Q`) when an event is added and it is more than `EPOCH_SECS` away. An
    /// event live at `t` was added at most `2 EPOCH_SECS` after the epoch and detected at most
    /// `L` before `t`, so `t - epoch <= L + 2 EPOCH_SECS`, and its terms in `P` and
    /// `(t - epoch) Q` are at most `1 + (L + 2 EPOCH_SECS) / L` times its incidence instead of
    /// growing with the clock. A term removed after its node's epoch moved is subtracted as
    /// recomputed at the new epoch, not with the bits added, so it leaves up to an ulp of its
    /// size until the node empties and is reset (and a restore, which adds the terms at the
    /// new epoch, agrees with the original to that ulp until then). Epochs change at most once
    /// per `EPOCH_SECS` per node: before the first multiple every epoch is 0. Per node, so
    /// that no step of the clock rewrites every node of the dome.
    pub(crate) epoch: f64,
}

impl NodeSums {
    /// Moves the linear-decay epoch to `epoch`, rewriting `P` as `P - (epoch - old) Q`. Rare,
    /// and kept out of the registration loop.
    #[cold]
    #[inline(never)]
    fn move_epoch(&mut self, epoch: f64) {
        let p = self.p().sub(self.q().mul_f64(epoch - self.epoch));
        (self.pq_hi[0], self.pq_lo[0]) = (p.hi, p.lo);
        self.epoch = epoch;
    }

    fn p(&self) -> Dd {
        Dd { hi: self.pq_hi[0], lo: self.pq_lo[0] }
    }

    fn q(&self) -> Dd {
        Dd { hi: self.pq_hi[1], lo: self.pq_lo[1] }
    }
}

/// Per-node salience, kept incrementally, and the bounds the focus search keeps between
/// searches.
#[derive(Debug, Clone)]
pub(crate) struct SalienceField {
    decay: Decay,
    /// Per-node sums of the linear decay form and of the constant part.
    pub(crate) sums: Vec<NodeSums>,
    exp_classes: Vec<ExpClass>,
    /// Upper bound on the salience of each block of [`BLOCK`] nodes: registrations raise it,
    /// a scan's search lowers it to the block's present salience (salience only falls in
    /// between), so that the searches after it skip the block.
    block_bound: Vec<f64>,
    /// Reused buffer of the exponential classes' decay factors, for the bounds an event's
    /// terms raise.
    factors: Vec<f64>,
    /// Set while a restore links its events: the linear-decay epochs it set stay put.
    keep_epochs: bool,
}

impl SalienceField {
    /// A field of `nodes` nodes, all at zero.
    pub(crate) fn new(nodes: usize, decay: Decay) -> Self {
        Self {
            decay,
            sums: vec![NodeSums::default(); nodes],
            exp_classes: Vec::new(),
            block_bound: vec![0.0; nodes.div_ceil(BLOCK)],
            factors: Vec::new(),
            keep_epochs: false,
        }
    }

    /// Whether the sums outgrow the cache, so that a spread's lines are worth loading ahead.
    #[inline]
    pub(crate) fn wants_prefetch(&self) -> bool {
        self.sums.len() > PREFETCH_NODES
    }

    /// Starts loading node `k`'s sums.
    #[inline]
    pub(crate) fn prefetch_node(&self, k: usize) {
        if let Some(sums) = self.sums.get(k) {
            prefetch(sums);
        }
    }

    /// Under exponential decay, enters an event of age limit `age_limit_secs` detected at
    /// `t_detect` in its class (made if new), before its terms are added.
    pub(crate) fn enter_class(&mut self, age_limit_secs: f64, t_detect: f64, now: f64) {
        if self.decay != Decay::Exponential {
            return;
        }
        let bits = age_limit_secs.to_bits();
        let c = match self.exp_classes.iter().position(|c| c.age_limit_bits == bits) {
            Some(c) => c,
            None => {
                let n = self.sums.len();
                self.exp_classes.push(ExpClass {
                    age_limit_bits: bits,
                    age_limit_secs,
                    t_ref: t_detect,
                    hi: vec![0.0; n],
                    lo: vec![0.0; n],
                    live: 0,
                });
                self.exp_classes.len() - 1
            }
        };
        self.exp_classes[c].live += 1;
        self.maybe_rebase(c, t_detect.max(now));
    }

    /// Under exponential decay, each class's age limit and reference time, in the order the
    /// field keeps them (what a snapshot records).
    pub(crate) fn classes(&self) -> Vec<(f64, f64)> {
        self.exp_classes.iter().map(|c| (c.age_limit_secs, c.t_ref)).collect()
    }

    /// Makes the exponential classes `(age limit, reference time)` in this order, empty, on a
    /// field with no class yet (a restore, before its events are linked).
    pub(crate) fn restore_classes(&mut self, classes: &[(f64, f64)]) {
        if self.decay != Decay::Exponential {
            return;
        }
        let n = self.sums.len();
        for &(age_limit_secs, t_ref) in classes {
            self.exp_classes.push(ExpClass {
                age_limit_bits: age_limit_secs.to_bits(),
                age_limit_secs,
                t_ref,
                hi: vec![0.0; n],
                lo: vec![0.0; n],
                live: 0,
            });
        }
    }

    /// Under linear decay, the epoch of every node something reaches (what a snapshot
    /// records: a term's rounding depends on it).
    pub(crate) fn epochs(&self) -> Vec<(u32, f64)> {
        if self.decay != Decay::Linear {
            return Vec::new();
        }
        (0..self.sums.len()).filter(|&k| self.sums[k].reach > 0).map(|k| (k as u32, self.sums[k].epoch)).collect()
    }

    /// Sets nodes' linear-decay epochs and holds them while a restore links its events
    /// (`false` ends the hold).
    pub(crate) fn hold_epochs(&mut self, epochs: &[(u32, f64)], hold: bool) {
        for &(k, epoch) in epochs {
            if let Some(node) = self.sums.get_mut(k as usize) {
                node.epoch = epoch;
            }
        }
        self.keep_epochs = hold;
    }

    /// Drops the classes no event entered (a restore, after its events are linked).
    pub(crate) fn drop_empty_classes(&mut self) {
        self.exp_classes.retain(|c| c.live > 0);
    }

    /// Under exponential decay, takes an event of age limit `age_limit_secs` out of its class
    /// (dropped once empty), after its terms were removed.
    pub(crate) fn leave_class(&mut self, age_limit_secs: f64) {
        if self.decay != Decay::Exponential {
            return;
        }
        let bits = age_limit_secs.to_bits();
        if let Some(c) = self.exp_classes.iter().position(|c| c.age_limit_bits == bits) {
            self.exp_classes[c].live -= 1;
            if self.exp_classes[c].live == 0 {
                self.exp_classes.swap_remove(c);
            }
        }
    }

    /// Moves every exponential class's reference time forward where `exp` could overflow.
    pub(crate) fn rebase(&mut self, t: f64) {
        if self.decay == Decay::Exponential {
            for c in 0..self.exp_classes.len() {
                self.maybe_rebase(c, t);
            }
        }
    }

    /// Moves an exponential class's reference time forward before `exp` can overflow.
    fn maybe_rebase(&mut self, c: usize, t: f64) {
        let class = &mut self.exp_classes[c];
        let ages = (t - class.t_ref) / class.age_limit_secs;
        if ages <= EXP_REBASE_AGES {
            return;
        }
        let factor = (-(t - class.t_ref) / class.age_limit_secs).exp();
        for k in 0..class.hi.len() {
            let s = Dd { hi: class.hi[k], lo: class.lo[k] }.mul_f64(factor).normalized();
            class.hi[k] = s.hi;
            class.lo[k] = s.lo;
        }
        class.t_ref = t;
    }

    /// Exact incremental salience of node `k` at time `t` (the clock), without inhibition of
    /// return.
    pub(crate) fn exact(&self, k: usize, t: f64) -> f64 {
        let node = &self.sums[k];
        if node.reach == 0 {
            return 0.0;
        }
        let mut s = node.c;
        match self.decay {
            Decay::Linear => {
                s = s.add(node.p()).sub(node.q().mul_f64(t - node.epoch));
            }
            Decay::Exponential => {
                for class in &self.exp_classes {
                    let f = (-(t - class.t_ref) / class.age_limit_secs).exp();
                    s = s.add(Dd { hi: class.hi[k], lo: class.lo[k] }.mul_f64(f));
                }
            }
        }
        s.value().max(0.0)
    }
}
