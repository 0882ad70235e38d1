//! The decay manager's schedule: which events expire when.
//!
//! A timing wheel of fixed-width buckets keyed by expiry time: insertion appends to a bucket,
//! and a bucket is sorted once, when time reaches it, then consumed from its earliest expiry.
//! Purging costs amortised O(1) per event plus one sort per bucket (a heap would cost
//! O(log n) for every insertion and removal). Expiry times beyond the wheel's horizon wait in
//! an ordered overflow map and move into the wheel as time reaches them.
//!
//! The wheel only proposes candidates: the SES decides with the one definition of age, so
//! rounding in `t_detect + L` can never purge a live event or keep a dead one. Candidates are
//! taken a hair early (a relative margin of 1e-12) for the same reason.

use std::collections::{BTreeMap, VecDeque};

use crate::event::EventId;

/// Bucket width in seconds.
const BUCKET_SECS: f64 = 0.1;
/// Buckets the wheel holds before later expiries go to the overflow map (about 27 minutes).
const HORIZON_BUCKETS: i64 = 16_384;

type Entry = (f64, EventId);

#[derive(Debug, Default, Clone)]
pub(crate) struct ExpiryWheel {
    /// Bucket index of `buckets[0]`.
    base: i64,
    buckets: VecDeque<Vec<Entry>>,
    /// Whether `buckets[0]` is sorted (descending expiry, so the earliest pops off the end).
    front_sorted: bool,
    overflow: BTreeMap<i64, Vec<Entry>>,
    len: usize,
    /// Reused buffer of the candidates an advance schedules again.
    again: Vec<Entry>,
    /// Emptied buckets kept for their allocations, so a steady stream reuses them.
    spare: Vec<Vec<Entry>>,
}

/// Emptied buckets kept for reuse.
const SPARE_BUCKETS: usize = 64;

fn bucket_of(t: f64) -> i64 {
    floor_to_i64(t / BUCKET_SECS)
}

/// `x.floor() as i64`, saturating (NaN gives 0), without the call to the C library that
/// `floor` is on an x86-64 without SSE 4.1 (two of them a registration).
#[inline]
pub(crate) fn floor_to_i64(x: f64) -> i64 {
    let truncated = x as i64;
    if truncated as f64 > x { truncated.saturating_sub(1) } else { truncated }
}

fn margin(t: f64) -> f64 {
    1e-12 * (1.0 + t.abs())
}

/// Hands a candidate to the check, counting it out of the schedule; one not yet expired (the
/// check returns its expiry) goes to `again`, to be scheduled anew.
fn hand_over(len: &mut usize, again: &mut Vec<Entry>, check: &mut impl FnMut(EventId) -> Option<f64>, id: EventId) {
    *len -= 1;
    if let Some(t_expiry) = check(id) {
        again.push((t_expiry, id));
    }
}

impl ExpiryWheel {
    /// The next candidate, if the bucket time has reached holds it (its entries are sorted
    /// then); `None` otherwise. A hint: it may have been purged or rescheduled since.
    pub(crate) fn next_due(&self) -> Option<EventId> {
        if !self.front_sorted {
            return None;
        }
        self.buckets.front().and_then(|bucket| bucket.last()).map(|&(_, id)| id)
    }

    /// Schedules `id` for a check at about `t_expiry`.
    pub(crate) fn insert(&mut self, id: EventId, t_expiry: f64) {
        self.len += 1;
        let bucket = bucket_of(t_expiry).max(self.base);
        let offset = bucket.saturating_sub(self.base);
        if offset >= HORIZON_BUCKETS {
            self.overflow.entry(bucket).or_default().push((t_expiry, id));
            return;
        }
        self.push(offset as usize, (t_expiry, id));
    }

    fn push(&mut self, offset: usize, entry: Entry) {
        if self.buckets.len() <= offset {
            let spare = &mut self.spare;
            self.buckets.resize_with(offset + 1, || spare.pop().unwrap_or_default());
        }
        let bucket = &mut self.buckets[offset];
        if offset == 0 && self.front_sorted {
            let at = bucket.partition_point(|e| e.0 > entry.0);
            bucket.insert(at, entry);
        } else {
            bucket.push(entry);
        }
    }

    /// Hands every id whose expiry may have come by time `t` to `check`, which purges it and
    /// returns `None`, or returns its current expiry time to be scheduled again.
    pub(crate) fn advance(&mut self, t: f64, mut check: impl FnMut(EventId) -> Option<f64>) {
        let limit = t + margin(t);
        let now_bucket = bucket_of(limit);
        if self.len == 0 && self.overflow.is_empty() && self.buckets.iter().all(Vec::is_empty) {
            // Nothing scheduled: the wheel starts at the present, wherever it is (times may
            // be negative; a wheel left at bucket 0 would hold them until t = 0).
            self.buckets.clear();
            self.base = now_bucket;
            self.front_sorted = false;
        }
        let mut again = std::mem::take(&mut self.again);
        again.clear();
        while let Some(entry) = self.overflow.first_entry() {
            let due = *entry.key() < now_bucket;
            let beyond_horizon = entry.key().saturating_sub(self.base) >= HORIZON_BUCKETS;
            if !due && beyond_horizon && *entry.key() > now_bucket {
                break;
            }
            let (bucket, entries) = entry.remove_entry();
            if !due && beyond_horizon {
                // The clock jumped from beyond the horizon into this very bucket: what is due
                // by `t` is a candidate now, the rest waits here for the next advance.
                let (due_now, rest): (Vec<Entry>, Vec<Entry>) = entries.into_iter().partition(|e| e.0 <= limit);
                for (_, id) in due_now {
                    hand_over(&mut self.len, &mut again, &mut check, id);
                }
                if !rest.is_empty() {
                    self.overflow.insert(bucket, rest);
                }
                break;
            }
            if due {
                // Time jumped past it: a candidate now, without walking the wheel out to it.
                for (_, id) in entries {
                    hand_over(&mut self.len, &mut again, &mut check, id);
                }
                continue;
            }
            let offset = bucket.max(self.base).saturating_sub(self.base) as usize;
            for e in entries {
                self.push(offset, e);
            }
        }
        while self.base <= now_bucket {
            let Some(front) = self.buckets.front_mut() else {
                self.base = now_bucket;
                self.front_sorted = false;
                break;
            };
            if self.base < now_bucket {
                // The whole bucket lies before `t`: every entry is a candidate.
                for (_, id) in front.drain(..) {
                    hand_over(&mut self.len, &mut again, &mut check, id);
                }
                if let Some(spent) = self.buckets.pop_front()
                    && self.spare.len() < SPARE_BUCKETS
                {
                    self.spare.push(spent);
                }
                self.base += 1;
                self.front_sorted = false;
                continue;
            }
            if !self.front_sorted {
                front.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
                self.front_sorted = true;
            }
            while let Some(&(t_expiry, id)) = front.last() {
                if t_expiry > limit {
                    break;
                }
                front.pop();
                hand_over(&mut self.len, &mut again, &mut check, id);
            }
            break;
        }
        for &(t_expiry, id) in &again {
            // Not yet expired by the exact test (rounding, or an age limit that changed):
            // scheduled again; if it is still due, it waits for the next advance.
            self.insert(id, t_expiry.max(limit + margin(limit)));
        }
        self.again = again;
    }

    /// Number of scheduled checks (for memory accounting).
    pub(crate) fn len(&self) -> usize {
        self.len
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn floor_to_i64_is_the_saturating_cast_of_floor() {
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.0 - f64::EPSILON,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            2f64.powi(52) + 0.5,
            -(2f64.powi(52)) - 0.5,
            2f64.powi(63),
            -(2f64.powi(63)),
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut x = -1e13_f64;
        let steps = std::iter::from_fn(|| {
            x = x * -0.9 + 0.37;
            Some(x)
        });
        for x in specials.into_iter().chain(steps.take(10_000)) {
            assert_eq!(super::floor_to_i64(x), x.floor() as i64, "x = {x:e}");
        }
    }

    #[test]
    fn negative_times_expire_on_time() {
        // Found by the bad-input property test: posted at t = -90 with a 21 s age limit, the
        // event outlived its age because the empty wheel still started at t = 0.
        let mut wheel = ExpiryWheel::default();
        wheel.advance(-90.0, |_| None);
        wheel.insert(EventId::new(1), -90.0 + 20.97);
        let mut purged = Vec::new();
        wheel.advance(-70.0, |id| {
            purged.push(id);
            None
        });
        assert!(purged.is_empty(), "not yet");
        wheel.advance(-56.7, |id| {
            purged.push(id);
            None
        });
        assert_eq!(purged, [EventId::new(1)]);
    }

    use super::*;

    #[test]
    fn candidates_come_in_expiry_order_and_only_when_due() {
        let mut wheel = ExpiryWheel::default();
        for (i, t) in [5.0, 0.35, 0.31, 2000.0, 0.33].into_iter().enumerate() {
            wheel.insert(EventId::new(i as u64), t);
        }
        let mut seen = Vec::new();
        wheel.advance(0.34, |id| {
            seen.push(id.get());
            None
        });
        assert_eq!(seen, [2, 4]);
        wheel.advance(10.0, |id| {
            seen.push(id.get());
            None
        });
        assert_eq!(seen, [2, 4, 1, 0]);
        wheel.advance(1999.0, |id| {
            seen.push(id.get());
            None
        });
        assert_eq!(seen.len(), 4, "the overflow entry is not due yet");
        wheel.advance(2000.5, |id| {
            seen.push(id.get());
            None
        });
        assert_eq!(seen, [2, 4, 1, 0, 3]);
        assert_eq!(wheel.len(), 0);
    }

    #[test]
    fn an_expiry_beyond_the_horizon_is_due_when_the_clock_jumps_to_it() {
        // Scheduled in the overflow map; one advance lands in its bucket, past its time.
        let mut wheel = ExpiryWheel::default();
        wheel.insert(EventId::new(1), 2000.0);
        wheel.insert(EventId::new(2), 2000.05);
        let mut seen = Vec::new();
        wheel.advance(2000.0, |id| {
            seen.push(id.get());
            None
        });
        assert_eq!(seen, [1], "due at 2000, the other not yet");
        wheel.advance(2000.05, |id| {
            seen.push(id.get());
            None
        });
        assert_eq!(seen, [1, 2]);
        assert_eq!(wheel.len(), 0);
    }

    #[test]
    fn entries_not_yet_expired_are_scheduled_again() {
        let mut wheel = ExpiryWheel::default();
        wheel.insert(EventId::new(1), 1.0);
        let mut calls = 0;
        wheel.advance(1.0, |_| {
            calls += 1;
            Some(3.0)
        });
        assert_eq!(calls, 1);
        wheel.advance(2.0, |_| {
            calls += 1;
            None
        });
        assert_eq!(calls, 1, "moved to its new expiry");
        wheel.advance(3.0, |_| {
            calls += 1;
            None
        });
        assert_eq!(calls, 2);
    }
}

/// How long, in seconds of SES time, a purge notice waits to be taken (see
/// [`crate::Ses::take_purged`]).
pub const PURGE_NOTICE_SECS: f64 = 60.0;

/// Purge notices not yet taken, with their purge times, at most [`PURGE_NOTICE_SECS`] old:
/// a caller that never takes them holds a minute's worth, not one per event ever purged.
#[derive(Debug, Default, Clone)]
pub(crate) struct PurgeNotices {
    queue: VecDeque<(f64, EventId)>,
    /// Notices dropped untaken for their age.
    dropped: u64,
}

impl PurgeNotices {
    /// Notes that `id` was purged at `t`, dropping notices older than a minute.
    pub(crate) fn note(&mut self, t: f64, id: EventId) {
        while self.queue.front().is_some_and(|&(at, _)| at < t - PURGE_NOTICE_SECS) {
            self.queue.pop_front();
            self.dropped += 1;
        }
        self.queue.push_back((t, id));
    }

    /// The notices in purge order, emptied.
    pub(crate) fn take(&mut self) -> Vec<EventId> {
        self.queue.drain(..).map(|(_, id)| id).collect()
    }

    /// Notices dropped untaken.
    pub(crate) fn dropped(&self) -> u64 {
        self.dropped
    }
}
