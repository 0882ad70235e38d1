//! Ground-truth scores of a recorded run: binding precision, recall and F1 over same-source
//! event pairs, the time from a source's onset to the focus reaching it, and the share of
//! time the focus dwells on a target.

use std::collections::BTreeSet;

use serde::Serialize;
use ses_core::EventId;

use crate::run_log::RunLog;

/// Pair counts of the bound groups of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct BindingScore {
    /// Bound pairs from one source.
    pub true_pairs: usize,
    /// Bound pairs from different sources (or with a false alarm).
    pub false_pairs: usize,
    /// Same-source pairs among the live events of the sources in the bound groups.
    pub possible_pairs: usize,
    /// true / (true + false).
    pub precision: f64,
    /// true / possible.
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
}

impl BindingScore {
    /// Adds another run's counts and recomputes the ratios.
    #[must_use]
    pub fn plus(self, other: Self) -> Self {
        Self::from_counts(
            self.true_pairs + other.true_pairs,
            self.false_pairs + other.false_pairs,
            self.possible_pairs + other.possible_pairs,
        )
    }

    /// The ratios of these counts (a ratio with nothing to count is 1 for precision and recall
    /// alike: nothing was bound wrongly, nothing was missed).
    #[must_use]
    pub fn from_counts(true_pairs: usize, false_pairs: usize, possible_pairs: usize) -> Self {
        let ratio = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f64 / b as f64 };
        let precision = ratio(true_pairs, true_pairs + false_pairs);
        let recall = ratio(true_pairs, possible_pairs);
        let f1 = if precision + recall > 0.0 { 2.0 * precision * recall / (precision + recall) } else { 0.0 };
        Self { true_pairs, false_pairs, possible_pairs, precision, recall, f1 }
    }
}

/// Scores every distinct bound group of a run (each time the group at the focus changes, as
/// the results stream reports it): its pairs against ground truth, and against all the
/// same-source pairs it could have bound among the live events of its sources.
#[must_use]
pub fn binding(rec: &RunLog) -> BindingScore {
    let (mut true_pairs, mut false_pairs, mut possible) = (0, 0, 0);
    let mut previous: Option<&Vec<EventId>> = None;
    for scan in &rec.scans {
        if previous == Some(&scan.binding) {
            continue;
        }
        previous = Some(&scan.binding);
        if scan.binding.is_empty() {
            continue;
        }
        let sources: Vec<Option<&str>> = scan.binding.iter().map(|&id| rec.source_of(id)).collect();
        for i in 0..sources.len() {
            for j in i + 1..sources.len() {
                match (sources[i], sources[j]) {
                    (Some(a), Some(b)) if a == b => true_pairs += 1,
                    _ => false_pairs += 1,
                }
            }
        }
        let present: BTreeSet<&str> = sources.iter().flatten().copied().collect();
        for source in present {
            let live = rec
                .events
                .iter()
                .filter(|e| e.source.as_deref() == Some(source) && crate::run_log::live_at(e, scan.t))
                .count();
            possible += live * live.saturating_sub(1) / 2;
        }
    }
    BindingScore::from_counts(true_pairs, false_pairs, possible)
}

/// When each source first posted an event, and how long the focus took to reach it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Onset {
    /// The source.
    pub source: String,
    /// Detection time of its first event, seconds.
    pub onset_secs: f64,
    /// Seconds from the onset to the first scan whose focus was on the source, `None` if
    /// the focus never reached it.
    pub to_focus_secs: Option<f64>,
}

/// Onset-to-focus times of every source, in order of onset.
#[must_use]
pub fn onsets(rec: &RunLog) -> Vec<Onset> {
    let mut out: Vec<Onset> = Vec::new();
    for e in &rec.events {
        let Some(source) = &e.source else { continue };
        if out.iter().any(|o| &o.source == source) {
            continue;
        }
        let onset = e.t_detect;
        let reached = rec
            .scans
            .iter()
            .filter(|s| s.t >= onset)
            .find(|s| s.focus.as_ref().and_then(|f| rec.focus_source(f)) == Some(source.as_str()))
            .map(|s| s.t - onset);
        out.push(Onset { source: source.clone(), onset_secs: onset, to_focus_secs: reached });
    }
    out
}

/// The share of scans in `[from, to)` whose focus was on `source`.
#[must_use]
pub fn dwell(rec: &RunLog, source: &str, from: f64, to: f64) -> f64 {
    let scans: Vec<_> = rec.scans.iter().filter(|s| from <= s.t && s.t < to).collect();
    if scans.is_empty() {
        return 0.0;
    }
    let on = scans.iter().filter(|s| s.focus.as_ref().and_then(|f| rec.focus_source(f)) == Some(source)).count();
    on as f64 / scans.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratios_of_nothing_are_perfect_and_counts_add() {
        let s = BindingScore::from_counts(0, 0, 0);
        assert_eq!((s.precision, s.recall), (1.0, 1.0));
        let s = BindingScore::from_counts(3, 1, 6).plus(BindingScore::from_counts(1, 1, 2));
        assert_eq!((s.true_pairs, s.false_pairs, s.possible_pairs), (4, 2, 8));
        assert!((s.precision - 4.0 / 6.0).abs() < 1e-12 && (s.recall - 0.5).abs() < 1e-12);
    }
}
