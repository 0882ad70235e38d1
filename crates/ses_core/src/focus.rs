//! What a scan hands on (spec 5 and 6): the focus of attention with every contributor's
//! share of its salience, the bound group, and per-node layers for display.

use ses_dome::NodeId;

use crate::event::{self, EventId};
use crate::options::{Decay, SesOptions};
use crate::spread::{Spread, Spreads, reach};
use crate::store::{Hot, Store};

/// The focus of attention at one scan.
#[derive(Debug, Clone, PartialEq)]
pub struct Focus {
    /// Time of the scan, seconds.
    pub t: f64,
    /// The winning node.
    pub node: NodeId,
    /// The winning node's azimuth, degrees.
    pub az_deg: f64,
    /// The winning node's elevation, degrees.
    pub el_deg: f64,
    /// The winning node's salience.
    pub salience: f64,
    /// Every event that contributed to the winner, with its share of the salience, in the
    /// order they were gathered: the events registered at the winner, then at nodes further
    /// out (hop by hop, nodes by id), each node's in registration order; then the events with
    /// an explicit spread (one-dimensional bands, and every event on a dome too large for the
    /// spread tables) in registration order. Sorting is left to callers that need an order by
    /// share ([`Focus::sort_by_share`], [`Focus::strongest`]): the scan's binders do not, and
    /// for a focus reached by a few hundred events the sort costs as much as everything else
    /// the focus does.
    pub contributors: Vec<Contributor>,
}

impl Focus {
    /// Puts the contributors in order of share, largest first (equal shares by id).
    pub fn sort_by_share(&mut self) {
        // Each contributor as one integer whose order is the wanted one: the share's total
        // order inverted, then the id. Sorting plain integers is several times faster than
        // sorting structs by a float comparison, and the key decodes exactly.
        let mut keys: Vec<u128> = self
            .contributors
            .iter()
            .map(|c| (u128::from(!total_order_key(c.share)) << 64) | u128::from(c.event.get()))
            .collect();
        keys.sort_unstable();
        for (c, key) in self.contributors.iter_mut().zip(keys) {
            *c = Contributor { event: EventId::new(key as u64), share: from_total_order_key(!((key >> 64) as u64)) };
        }
    }

    /// The contributor with the largest share (equal shares: the lowest id), `None` when there
    /// is none.
    #[must_use]
    pub fn strongest(&self) -> Option<Contributor> {
        self.contributors.iter().copied().min_by_key(|c| (!total_order_key(c.share), c.event.get()))
    }
}

/// One event's part in a node's salience.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contributor {
    /// The event.
    pub event: EventId,
    /// Its share of the node's salience, in [0, 1].
    pub share: f64,
}

/// A group of events bound as coming from one source, handed to higher-level processing.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    /// The focus node the group was found at.
    pub node: NodeId,
    /// The bound events, in order of detection time.
    pub events: Vec<EventId>,
    /// Earliest detection time in the group, seconds.
    pub t_first: f64,
    /// Latest detection time in the group, seconds.
    pub t_last: f64,
}

/// What one attention scan found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scan {
    /// The focus of attention, `None` when nothing is salient.
    pub focus: Option<Focus>,
    /// The bound group at the focus, `None` when no focus or nothing bound.
    pub binding: Option<Binding>,
}

/// Per-node layers of the attention network, for display.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layers {
    /// Incidence after decay and habituation, per node.
    pub incidence: Vec<f64>,
    /// Task relevance after habituation, per node.
    pub task_relevance: Vec<f64>,
    /// Incidence-weighted mean habituation `H` of the events reaching each node (1 where none).
    pub habituation: Vec<f64>,
    /// Total salience per node.
    pub salience: Vec<f64>,
}

/// `x`'s bits mapped so that unsigned order is [`f64::total_cmp`]'s order.
fn total_order_key(x: f64) -> u64 {
    let bits = x.to_bits();
    if bits >> 63 == 1 { !bits } else { bits | (1 << 63) }
}

/// The inverse of [`total_order_key`].
fn from_total_order_key(key: u64) -> f64 {
    f64::from_bits(if key >> 63 == 1 { key ^ (1 << 63) } else { !key })
}

/// Every live event whose spread reaches node `k`, with its share of the node's salience
/// (without inhibition of return, which scales the whole node). Table
/// spreads are symmetric (hops and distances are), so the events reaching `k` are those
/// registered within `max_edges` of it, and the weight of `j -> k` is that of `k -> j`.
pub(crate) fn contributors(store: &Store, spreads: &Spreads, k: usize, t: f64, decay: Decay) -> Vec<Contributor> {
    let explicit = store.explicit_at.get(k).map_or(&[][..], |list| &list.ids);
    // At most every event registered in the neighbourhood, and every explicit one listed.
    let capacity = spreads.hood.as_ref().map_or(0, |hood| {
        (hood.offsets[k]..hood.offsets[k + 1]).map(|i| store.by_node[hood.nodes[i as usize] as usize].len()).sum()
    });
    let mut contributors = Vec::with_capacity(capacity + explicit.len());
    // A closure of copies (the decay form, the time), not of the store, so that its values
    // stay in registers between contributors.
    let share = |hot: &Hot, weight: f64| {
        let factor = decay.factor(event::age(t, hot.t_detect, hot.age_limit_secs));
        weight * (hot.alpha * factor + hot.beta)
    };
    if let Some(hood) = &spreads.hood {
        let (start, end) = (hood.offsets[k] as usize, hood.offsets[k + 1] as usize);
        for i in start..end {
            for &(_, slot) in &store.by_node[hood.nodes[i] as usize] {
                let hot = &store.hot[slot as usize];
                if let Some(table) = hot.table {
                    let weight = hood.kernels[usize::from(table)].1[i];
                    contributors.push(Contributor { event: hot.id, share: share(hot, weight) });
                }
            }
        }
    }
    for slot in explicit.iter().filter_map(|&id| store.slots.get(id)) {
        if let Some(Spread::Explicit(entries)) = store.records[slot as usize].as_ref().map(|r| &r.spread)
            && let Ok(i) = entries.binary_search_by_key(&(k as u32), |e| e.0)
        {
            let hot = &store.hot[slot as usize];
            contributors.push(Contributor { event: hot.id, share: share(hot, entries[i].1) });
        }
    }
    // Each part over the sum of the parts (the node's salience to within rounding), so the
    // shares add up to 1 to within rounding and a lone contributor's is exactly 1.
    let total: f64 = contributors.iter().map(|c| c.share).sum();
    for c in &mut contributors {
        c.share = if total > 0.0 { c.share / total } else { 0.0 };
    }
    contributors
}

/// Incidence, task relevance, habituation and salience per node at time `t`, from the live
/// events (the SES's display layers).
pub(crate) fn layers(store: &Store, spreads: &Spreads, options: &SesOptions, t: f64) -> Layers {
    let n = store.by_node.len();
    let mut layers = Layers {
        incidence: vec![0.0; n],
        task_relevance: vec![0.0; n],
        habituation: vec![0.0; n],
        salience: vec![0.0; n],
    };
    let mut weight_sum = vec![0.0; n];
    for record in store.records.iter().flatten() {
        let decay = options.decay.factor(record.event.age(t));
        let beta = record.task_term(options.salience, options.task_relevance);
        let alpha = record.incidence_factor(options.task_relevance);
        for (k, weight) in reach(spreads.hood.as_ref(), &record.spread, record.event.node.get()) {
            layers.incidence[k] += weight * alpha * decay;
            layers.task_relevance[k] += weight * beta;
            layers.salience[k] += weight * (alpha * decay + beta);
            layers.habituation[k] += weight * decay * record.event.habituation;
            weight_sum[k] += weight * decay;
        }
    }
    for (h, &w) in layers.habituation.iter_mut().zip(&weight_sum) {
        *h = if w > 0.0 { *h / w } else { 1.0 };
    }
    layers
}

#[cfg(test)]
mod tests {
    use super::{from_total_order_key, total_order_key};

    #[test]
    fn total_order_keys_sort_like_total_cmp_and_decode_exactly() {
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            5e-324,
            f64::MIN_POSITIVE,
            0.25,
            1.0,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        for &a in &xs {
            assert_eq!(from_total_order_key(total_order_key(a)).to_bits(), a.to_bits());
            for &b in &xs {
                assert_eq!(total_order_key(a).cmp(&total_order_key(b)), a.total_cmp(&b), "{a} vs {b}");
            }
        }
    }
}
