//! The decay manager's schedule: which events expire when.
//!
//! A timing wheel of fixed-width buckets keyed by expiry time gives amortised O(1) insertion
//! and purge per event (a heap would cost O(log n) each). Expiry times far beyond the wheel's
//! horizon wait in an ordered overflow map and move into the wheel as time reaches them. The
//! wheel only proposes candidates: the SES decides expiry with the one definition of age,
//! so rounding in bucket arithmetic can never purge a live event or keep a dead one.

use std::collections::{BTreeMap, VecDeque};

use crate::event::EventId;

/// Bucket width in seconds.
const BUCKET_SECS: f64 = 0.1;
/// Buckets the wheel holds before later expiries go to the overflow map (about 27 minutes).
const HORIZON_BUCKETS: i64 = 16_384;

#[derive(Debug, Default, Clone)]
pub(crate) struct ExpiryWheel {
    /// Bucket index of `buckets[0]`.
    base: i64,
    buckets: VecDeque<Vec<EventId>>,
    overflow: BTreeMap<i64, Vec<EventId>>,
}

fn bucket_of(t: f64) -> i64 {
    // One bucket early, so an expiry rounded up by the division is still seen in time. The
    // saturating float-to-int cast keeps absurd times from wrapping.
    ((t / BUCKET_SECS).floor() as i64).saturating_sub(1)
}

impl ExpiryWheel {
    /// Schedules `id` for a check at about `t_expiry`.
    pub(crate) fn insert(&mut self, id: EventId, t_expiry: f64) {
        let bucket = bucket_of(t_expiry).max(self.base);
        let offset = bucket.saturating_sub(self.base);
        if offset >= HORIZON_BUCKETS {
            self.overflow.entry(bucket).or_default().push(id);
            return;
        }
        let offset = offset as usize;
        if self.buckets.len() <= offset {
            self.buckets.resize_with(offset + 1, Vec::new);
        }
        self.buckets[offset].push(id);
    }

    /// Hands every id whose bucket has begun by time `t` to `check`, which returns whether the
    /// event is settled (purged, or gone already) or must be checked again later (with its
    /// current expiry time). Buckets wholly in the past are emptied.
    pub(crate) fn advance(&mut self, t: f64, mut check: impl FnMut(EventId) -> Option<f64>) {
        let now_bucket = (t / BUCKET_SECS).floor() as i64;
        let mut again = Vec::new();
        // Overflow entries that the wheel's horizon now covers move into the wheel.
        while let Some(entry) = self.overflow.first_entry() {
            if entry.key().saturating_sub(self.base) >= HORIZON_BUCKETS && *entry.key() > now_bucket {
                break;
            }
            let (bucket, ids) = entry.remove_entry();
            for id in ids {
                let offset = bucket.max(self.base).saturating_sub(self.base) as usize;
                if self.buckets.len() <= offset {
                    self.buckets.resize_with(offset + 1, Vec::new);
                }
                self.buckets[offset].push(id);
            }
        }
        while self.base <= now_bucket {
            let Some(front) = self.buckets.front_mut() else {
                self.base = now_bucket;
                break;
            };
            let mut ids = std::mem::take(front);
            ids.retain(|&id| match check(id) {
                None => false,
                Some(t_expiry) => {
                    again.push((id, t_expiry));
                    false
                }
            });
            if self.base < now_bucket {
                self.buckets.pop_front();
                self.base += 1;
            } else {
                break;
            }
        }
        for (id, t_expiry) in again {
            self.insert(id, t_expiry);
        }
    }

    /// Number of scheduled checks (for memory accounting).
    pub(crate) fn len(&self) -> usize {
        self.buckets.iter().map(Vec::len).sum::<usize>() + self.overflow.values().map(Vec::len).sum::<usize>()
    }
}
