//! The delivery queue: reports waiting out their latency, released in order of release time
//! (ties in the order they were queued), as a real SPM's messages arrive at the SES.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use ses_core::EventInput;

/// An input waiting out its latency.
struct Pending {
    release: f64,
    seq: u64,
    input: EventInput,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    // Reversed: the earliest release on top of the max-heap; ties in queueing order.
    fn cmp(&self, other: &Self) -> Ordering {
        other.release.total_cmp(&self.release).then(other.seq.cmp(&self.seq))
    }
}

/// Reports on their way to the SES.
#[derive(Default)]
pub(super) struct Delivery {
    pending: BinaryHeap<Pending>,
    seq: u64,
}

impl Delivery {
    /// Queues `input` for release at `release` (seconds).
    pub(super) fn push(&mut self, release: f64, input: EventInput) {
        self.seq += 1;
        self.pending.push(Pending { release, seq: self.seq, input });
    }

    /// The release time of the next report.
    pub(super) fn next_release(&self) -> Option<f64> {
        self.pending.peek().map(|p| p.release)
    }

    /// The next report released by `t`, with its release time.
    pub(super) fn pop_until(&mut self, t: f64) -> Option<(f64, EventInput)> {
        if self.pending.peek().is_some_and(|p| p.release <= t) {
            return self.pending.pop().map(|p| (p.release, p.input));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(spm: &str) -> EventInput {
        EventInput::new(spm, "ir", 0.0, Some(0.0))
    }

    #[test]
    fn reports_come_out_by_release_time_then_in_the_order_they_went_in() {
        let mut d = Delivery::default();
        d.push(0.3, input("c"));
        d.push(0.1, input("a"));
        d.push(0.3, input("d"));
        d.push(0.2, input("b"));
        assert_eq!(d.next_release(), Some(0.1));
        let mut out = Vec::new();
        while let Some((t, e)) = d.pop_until(1.0) {
            out.push((t, e.spm));
        }
        let expected = [(0.1, "a"), (0.2, "b"), (0.3, "c"), (0.3, "d")];
        assert_eq!(out, expected.map(|(t, s)| (t, s.to_owned())));
        assert_eq!(d.next_release(), None);
    }

    #[test]
    fn nothing_is_released_before_its_time() {
        let mut d = Delivery::default();
        d.push(0.5, input("a"));
        assert!(d.pop_until(0.499).is_none());
        assert_eq!(d.pop_until(0.5).map(|(t, _)| t), Some(0.5));
    }
}
