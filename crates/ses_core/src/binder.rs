//! The event binder (spec 6; seed V.B-C): which of the events that reached the focus of
//! attention came from one source. Spatial binding takes the focus's contributors (less
//! those below `min_share`), a temporal binder (`binding.rs`) keeps those close enough in
//! time, and the context evaluator drops the weaker side of any pair of kinds that cannot
//! share a source. What a binding then changes (age rules, the habituation boost) the SES
//! applies.

use crate::binding::{self, GateInput};
use crate::focus::{Binding, Focus};
use crate::options::{AgeRule, BindingOptions, TemporalBinder};
use crate::store::{Record, Store};

/// The group bound at `focus`, `None` when nothing is.
pub(crate) fn bind(store: &Store, focus: &Focus, options: &BindingOptions) -> Option<Binding> {
    let spatial: Vec<(&Record, f64)> = focus
        .contributors
        .iter()
        .filter(|c| c.share >= options.min_share)
        .filter_map(|c| store.record(c.event).map(|r| (r, c.share)))
        .collect();
    let chosen: Vec<usize> = match options.temporal {
        TemporalBinder::Dissertation => {
            let ts: Vec<f64> = spatial.iter().map(|(r, _)| r.event.t_detect).collect();
            binding::dissertation(&ts, options.t_b)
        }
        TemporalBinder::Gated => {
            let inputs: Vec<GateInput> = spatial
                .iter()
                .map(|(r, share)| GateInput { t_detect: r.event.t_detect, jitter_secs: r.jitter_secs, share: *share })
                .collect();
            binding::gated(&inputs, options.t_b, options.gate_sigmas)
        }
        TemporalBinder::None => {
            let mut all: Vec<usize> = (0..spatial.len()).collect();
            all.sort_by(|&a, &b| spatial[a].0.event.t_detect.total_cmp(&spatial[b].0.event.t_detect));
            all
        }
    };
    let mut group: Vec<(&Record, f64)> = chosen.iter().map(|&i| spatial[i]).collect();
    // The context evaluator: of two kinds that cannot share a source, the side carrying
    // less of the focus's salience leaves the group.
    for rule in &options.context {
        let share_of = |word: &str, group: &[(&Record, f64)]| -> f64 {
            group.iter().filter(|(r, _)| r.event.has_word(word)).map(|(_, s)| s).sum()
        };
        let (sa, sb) = (share_of(&rule.a, &group), share_of(&rule.b, &group));
        if sa > 0.0 && sb > 0.0 {
            let drop = if sa >= sb { &rule.b } else { &rule.a };
            group.retain(|(r, _)| !r.event.has_word(drop));
        }
    }
    let first = group.first()?;
    let last = group.last()?;
    Some(Binding {
        node: focus.node,
        t_first: first.0.event.t_detect,
        t_last: last.0.event.t_detect,
        events: group.iter().map(|(r, _)| r.event.id).collect(),
    })
}

/// Whether every word of an age rule is carried by some live event of the group (the word
/// `"task"` by a task-relevant one).
pub(crate) fn rule_matches(store: &Store, binding: &Binding, rule: &AgeRule) -> bool {
    rule.when.iter().all(|word| {
        binding
            .events
            .iter()
            .filter_map(|&id| store.record(id))
            .any(|r| if word == "task" { r.a_tr > 0.0 } else { r.event.has_word(word) })
    })
}
