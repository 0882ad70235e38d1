//! Lists of event ids under one key (an SPM, a modality, an identifier, a tag, a node's
//! explicit spreads): the per-key indexes of the seed's SES table, which task relevance and
//! retrieval read. Ids are appended in id order and dead ones dropped lazily.

use rustc_hash::FxHashMap;

use crate::event::EventId;
use crate::slots::SlotIndex;

/// Ids indexed under one key, appended in id order; dead ids are dropped lazily, a few at
/// each push (see [`IdList::push`]). Readers skip dead ids (and [`GONE_ID`]) by looking the
/// ids up.
#[derive(Debug, Clone, Default)]
pub(crate) struct IdList {
    pub(crate) ids: Vec<EventId>,
    /// Length at which the next compaction starts.
    compact_at: usize,
    /// A compaction under way: `ids[..write]` are the live ids it has kept, `ids[write..read]`
    /// dead ids and [`GONE_ID`], `ids[read..]` the entries it has yet to look at.
    compaction: Option<(usize, usize)>,
}

/// What an [`IdList`] entry moved by its compaction leaves behind: no event has this id.
const GONE_ID: EventId = EventId::new(u64::MAX);
/// Entries an [`IdList`]'s compaction looks at per push: it catches up with the list's end
/// after a fifteenth as many pushes as there were entries when it started, so it looks at
/// about as many entries as one pass would.
const COMPACTION_STEP: usize = 16;

pub(crate) fn push_id(map: &mut FxHashMap<String, IdList>, key: &str, id: EventId, live: &SlotIndex) {
    with_entry(map, key, |list| list.push(id, live));
}

/// `f` of the value under `key`, made if missing: one lookup, and the key is copied only for
/// a new entry.
pub(crate) fn with_entry<V: Default, R>(map: &mut FxHashMap<String, V>, key: &str, f: impl FnOnce(&mut V) -> R) -> R {
    match map.get_mut(key) {
        Some(value) => f(value),
        None => f(map.entry(key.to_owned()).or_default()),
    }
}

impl IdList {
    /// Appends `id`. Dead ids are dropped once the list has doubled since the last
    /// compaction, so it holds at most about twice its live ids (and a little more while a
    /// compaction runs); the compaction is spread over the pushes that follow, a few entries
    /// each, keeping the live ids in order, so no push pays for the whole list (one pass took
    /// 0.7-1.2 ms at 98,000 live events).
    #[inline]
    pub(crate) fn push(&mut self, id: EventId, live: &SlotIndex) {
        self.ids.push(id);
        if self.compaction.is_some() || self.ids.len() > self.compact_at.max(64) {
            self.compact_some(live);
        }
    }

    /// The next [`COMPACTION_STEP`] entries of the compaction under way, or of a new one.
    #[inline(never)]
    fn compact_some(&mut self, live: &SlotIndex) {
        let (mut write, mut read) = self.compaction.unwrap_or((0, 0));
        for _ in 0..COMPACTION_STEP {
            let Some(&i) = self.ids.get(read) else {
                self.ids.truncate(write);
                self.compact_at = write * 2;
                self.compaction = None;
                return;
            };
            // A dead id stays where it is until the truncation; a live one moved down leaves
            // `GONE_ID`, so that no reader meets it twice.
            if live.get(i).is_some() {
                if write != read {
                    self.ids[write] = i;
                    self.ids[read] = GONE_ID;
                }
                write += 1;
            }
            read += 1;
        }
        self.compaction = Some((write, read));
    }
}

#[cfg(test)]
mod tests {
    use super::{COMPACTION_STEP, GONE_ID, IdList};
    use crate::event::EventId;
    use crate::slots::SlotIndex;

    /// An id list's compaction is spread over the pushes after it starts, a bounded number of
    /// entries each, and keeps every live id once and in order, and the list within about
    /// twice its live ids; ids here live for 1,000 pushes, and one in fifty for ever.
    #[test]
    fn an_id_lists_compaction_is_spread_out_and_keeps_its_live_ids_in_order() {
        let mut live = SlotIndex::default();
        let mut list = IdList::default();
        let (mut longest_ratio, mut compactions, mut alive) = (0.0_f64, 0, 0_usize);
        for i in 0..20_000_u64 {
            let before = list.compaction;
            live.push(EventId::new(i), i as u32);
            list.push(EventId::new(i), &live);
            alive += 1;
            if i >= 1_000 && (i - 1_000) % 50 != 0 {
                live.remove(EventId::new(i - 1_000));
                alive -= 1;
            }
            match (before, list.compaction) {
                (Some((_, r0)), Some((_, r1))) => assert!(r1 - r0 <= COMPACTION_STEP, "push {i}"),
                (None, Some((_, r1))) => assert!(r1 <= COMPACTION_STEP, "push {i}"),
                (Some(_), None) => compactions += 1,
                (None, None) => {}
            }
            if i % 101 == 0 {
                let kept: Vec<u64> = list.ids.iter().filter(|id| live.get(**id).is_some()).map(|id| id.get()).collect();
                let expected: Vec<u64> = (0..=i).filter(|&j| j + 1_000 > i || j % 50 == 0).collect();
                assert_eq!(kept, expected, "after push {i}");
                assert!(list.ids.iter().all(|id| *id == GONE_ID || id.get() <= i));
            }
            longest_ratio = longest_ratio.max(list.ids.len() as f64 / alive as f64);
        }
        assert!(compactions >= 5, "{compactions} compactions");
        assert!(longest_ratio < 2.5, "the list reached {longest_ratio} times its live ids");
    }
}
