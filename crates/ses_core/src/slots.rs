//! Where each live event's record is kept: the slot of an event id.

use std::collections::VecDeque;

use rustc_hash::FxHashMap;

use crate::event::EventId;

/// Marks a window entry whose event is gone.
const GONE: u32 = u32::MAX;

/// Entries the window may hold beyond twice its live ones before its front moves on.
const WINDOW_SLACK: usize = 1024;

/// Slots by event id. Ids are handed out in increasing order and never reused, so the recent
/// ones sit in a dense window indexed by `id - first` (one `u32` an id). An event that lives
/// much longer than those posted after it would hold the window's front back, and the window
/// would grow with every id posted in its lifetime (4 bytes each: a day-long landmark among
/// 1 kHz events keeps 345 MB). Instead, once the window holds more than twice its live
/// entries (plus a slack), its front moves on and the live events it passes go to a hash map
/// (found in O(1): a store of thousands of landmarks among a stream of short-lived events
/// looks them up all the time), with their ids in order beside it for iteration. Memory stays
/// proportional to the live count; each id passes the front once, so the cost is amortised
/// O(1) a push.
#[derive(Debug, Clone, Default)]
pub(crate) struct SlotIndex {
    /// `window[id - first]`, [`GONE`] once the event is gone.
    window: VecDeque<u32>,
    /// Id of `window[0]`; once the window empties, the next id to come.
    first: u64,
    /// Live entries in `window`.
    live_in_window: usize,
    /// Live events older than `first`, by id.
    passed: FxHashMap<u64, u32>,
    /// The ids that went to `passed`, in order; some may be gone since (dropped lazily, once
    /// they are more than half).
    passed_order: Vec<u64>,
}

impl SlotIndex {
    /// Records the event `id`, which must be the next id (each is one more than the last), at
    /// `slot`.
    pub(crate) fn push(&mut self, id: EventId, slot: u32) {
        if self.window.is_empty() {
            self.first = id.get();
        }
        debug_assert_eq!(id.get(), self.first + self.window.len() as u64, "ids come in order");
        self.window.push_back(slot);
        self.live_in_window += 1;
        while self.window.len() > 2 * self.live_in_window + WINDOW_SLACK {
            let Some(slot) = self.window.pop_front() else { break };
            if slot != GONE {
                self.passed.insert(self.first, slot);
                self.passed_order.push(self.first);
                self.live_in_window -= 1;
            }
            self.first += 1;
        }
    }

    /// Makes `id` the next id to come, skipping the ids between (events that are gone: a
    /// restore, whose live events have gaps between their ids). Ids never go back.
    pub(crate) fn skip_to(&mut self, id: u64) {
        if self.window.is_empty() {
            self.first = self.first.max(id);
            return;
        }
        let expected = self.first + self.window.len() as u64;
        let Some(gap) = id.checked_sub(expected).filter(|&g| g > 0) else { return };
        if gap <= (2 * self.live_in_window + WINDOW_SLACK) as u64 {
            for _ in 0..gap {
                self.window.push_back(GONE);
            }
        } else {
            // A gap wider than the window may hold: every live entry passes the front.
            while let Some(slot) = self.window.pop_front() {
                if slot != GONE {
                    self.passed.insert(self.first, slot);
                    self.passed_order.push(self.first);
                }
                self.first += 1;
            }
            self.live_in_window = 0;
            self.first = id;
        }
    }

    /// The slot of a live event.
    pub(crate) fn get(&self, id: EventId) -> Option<u32> {
        match id.get().checked_sub(self.first) {
            Some(i) => self.window.get(usize::try_from(i).ok()?).copied().filter(|&s| s != GONE),
            None => self.passed.get(&id.get()).copied(),
        }
    }

    /// Forgets a purged event.
    pub(crate) fn remove(&mut self, id: EventId) {
        let Some(i) = id.get().checked_sub(self.first) else {
            self.passed.remove(&id.get());
            if self.passed_order.len() > 2 * self.passed.len() + 64 {
                let passed = &self.passed;
                self.passed_order.retain(|id| passed.contains_key(id));
            }
            return;
        };
        if let Some(s) = usize::try_from(i).ok().and_then(|i| self.window.get_mut(i))
            && *s != GONE
        {
            *s = GONE;
            self.live_in_window -= 1;
        }
        while self.window.front() == Some(&GONE) {
            self.window.pop_front();
            self.first += 1;
        }
    }

    /// Slots of the live events, in id order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        let passed = self.passed_order.iter().filter_map(|id| self.passed.get(id).copied());
        passed.chain(self.window.iter().copied().filter(|&s| s != GONE))
    }

    /// Approximate heap bytes: the window's buffer, the map's table (a 16-byte entry and a
    /// control byte a bucket) and the order list.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.window.capacity() * std::mem::size_of::<u32>()
            + self.passed.capacity() * (std::mem::size_of::<(u64, u32)>() + 1)
            + self.passed_order.capacity() * std::mem::size_of::<u64>()
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;

    #[test]
    fn a_long_lived_event_does_not_hold_the_window_back() {
        let mut index = SlotIndex::default();
        index.push(EventId::new(0), 7);
        // 100,000 short-lived events after it, about ten alive at a time.
        for id in 1..100_000_u64 {
            index.push(EventId::new(id), (id % 16) as u32);
            assert!(index.window.len() <= 2 * index.live_in_window + WINDOW_SLACK);
            if id > 10 {
                index.remove(EventId::new(id - 10));
            }
        }
        assert_eq!(index.get(EventId::new(0)), Some(7), "the long-lived event is still found");
        assert_eq!(index.passed.len(), 1);
        assert!(index.heap_bytes() < 64 * 1024, "{} bytes", index.heap_bytes());
        let live: Vec<u32> = index.iter().collect();
        assert_eq!(live.len(), 11);
        assert_eq!(live[0], 7, "id order: the passed event first");
        index.remove(EventId::new(0));
        assert_eq!(index.get(EventId::new(0)), None);
        assert!(index.passed.is_empty());
    }

    #[test]
    fn ids_skipped_by_a_restore_are_gone_and_the_rest_are_found() {
        let mut index = SlotIndex::default();
        let ids = [3_u64, 4, 9, 5_000, 5_001, 2_000_000];
        for (slot, &id) in ids.iter().enumerate() {
            index.skip_to(id);
            index.push(EventId::new(id), slot as u32);
        }
        index.skip_to(2_000_010);
        index.push(EventId::new(2_000_010), 99);
        for (slot, &id) in ids.iter().enumerate() {
            assert_eq!(index.get(EventId::new(id)), Some(slot as u32), "id {id}");
        }
        assert_eq!(index.get(EventId::new(5)), None);
        assert_eq!(index.get(EventId::new(2_000_005)), None);
        let order: Vec<u32> = index.iter().collect();
        assert_eq!(order, [0, 1, 2, 3, 4, 5, 99], "id order");
        assert!(index.heap_bytes() < 64 * 1024, "{} bytes", index.heap_bytes());
    }

    #[test]
    fn lookups_agree_with_a_plain_map() {
        // Interleaved lifetimes, checked against a BTreeMap at every step.
        let mut index = SlotIndex::default();
        let mut reference = BTreeMap::new();
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for id in 0..20_000_u64 {
            index.push(EventId::new(id), id as u32);
            reference.insert(id, id as u32);
            assert!(index.window.len() <= 2 * index.live_in_window + WINDOW_SLACK);
            // Remove a random live event, or none.
            if next() % 3 != 0 && !reference.is_empty() {
                let nth = (next() % reference.len() as u64) as usize;
                let victim = *reference.keys().nth(nth).unwrap_or(&0);
                reference.remove(&victim);
                index.remove(EventId::new(victim));
            }
            let probe = next() % (id + 1);
            assert_eq!(index.get(EventId::new(probe)), reference.get(&probe).copied(), "id {probe} after {id}");
        }
        assert!(index.iter().eq(reference.values().copied()));
    }
}
