//! The SES table (seed Fig. 5, spec 3): every live event's record, found by id, by node and by
//! the words tasks and queries name (SPM, modality, identifier, tag).
//!
//! [`Store`] owns the records and their indexes and nothing of the attention network but each
//! record's [`Hot`] copy of what the network reads. A record lives in a slot (reused once its
//! event is purged), so that its place never moves while the event lives.
//!
//! # Layout
//! The hot copy (48 bytes) sits in a dense array apart from the records (some 300 bytes with
//! their text fields), so that a purge decides and takes salience out from it alone and
//! touches the record only to free it. Per node, live events sit in id order, which makes the
//! location query a walk over a few short lists with no sort; an event with an explicit
//! spread (a band) is also listed at every node it reaches, so that a node's contributors
//! come from its own lists.

use std::collections::VecDeque;

use rustc_hash::FxHashMap;
use ses_dome::NodeId;

use crate::event::{Event, EventId, EventInput};
use crate::id_list::{IdList, push_id, with_entry};
use crate::options::{HabituationOptions, SalienceForm, TaskRelevanceForm};
use crate::prefilter::{History, prefilter};
use crate::slots::SlotIndex;
use crate::spread::Spread;
use crate::tasks::TaskTable;

/// What the attention network reads of an event, kept apart from the event's text fields
/// so that scans and purges touch a few dense cache lines: a copy of the record's values as
/// last linked into the accumulators.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Hot {
    pub(crate) id: EventId,
    pub(crate) t_detect: f64,
    pub(crate) age_limit_secs: f64,
    /// Multiplier of incidence: `H`, or `1 / H` once boosted (eq 6.3).
    pub(crate) alpha: f64,
    /// Multiplier of the spread in the constant (task relevance) part.
    pub(crate) beta: f64,
    /// Registration node.
    pub(crate) node: u32,
    /// Kernel table of a table spread; `None` for an explicit spread.
    pub(crate) table: Option<u16>,
}

/// A live event and what the SES derived from it.
#[derive(Debug, Clone)]
pub(crate) struct Record {
    pub(crate) event: Event,
    pub(crate) spread: Spread,
    /// Current task weight `a_TR` (max over current matching tasks).
    pub(crate) a_tr: f64,
    /// Multiplier of incidence (mirrored in `Hot`).
    pub(crate) alpha: f64,
    /// The SPM's latency jitter, seconds, for the gated binder.
    pub(crate) jitter_secs: f64,
    /// Bit i set once age rule i has changed this event's age limit.
    pub(crate) applied_age_rules: u64,
}

impl Record {
    /// The constant (task relevance) part of the event's salience per unit of kernel weight:
    /// `a_TR * H` in the paper's form, `a_TR` in the forms where habituation spares it.
    pub(crate) fn task_term(&self, form: SalienceForm, tr: TaskRelevanceForm) -> f64 {
        if tr == TaskRelevanceForm::Multiplicative {
            return 0.0;
        }
        match form {
            SalienceForm::Paper => self.a_tr * self.event.habituation,
            SalienceForm::TrImmune | SalienceForm::HabitBoost => self.a_tr,
        }
    }

    /// The multiplier of the event's decaying incidence: `alpha`, times `a_TR` when task
    /// relevance multiplies (and a current task matches).
    pub(crate) fn incidence_factor(&self, tr: TaskRelevanceForm) -> f64 {
        match tr {
            TaskRelevanceForm::Multiplicative if self.a_tr > 0.0 => self.alpha * self.a_tr,
            _ => self.alpha,
        }
    }
}

/// What the SES keeps per SPM.
#[derive(Debug, Clone, Default)]
pub(crate) struct SpmState {
    /// Its events' ids.
    pub(crate) ids: IdList,
    /// Its last event, as the pre-filter compares the next one with it (the seed's History
    /// table).
    last: Option<History>,
}

/// The records and their indexes.
#[derive(Debug, Clone)]
pub(crate) struct Store {
    /// Records by slot; `None` for a free slot.
    pub(crate) records: Vec<Option<Record>>,
    /// The hot copy of each slot's record.
    pub(crate) hot: Vec<Hot>,
    free_slots: Vec<u32>,
    /// The slot of each live event's id.
    pub(crate) slots: SlotIndex,
    live: usize,
    /// Per SPM, its events and its entry in the History table (one lookup a post for both).
    pub(crate) by_spm: FxHashMap<String, SpmState>,
    pub(crate) by_sensor: FxHashMap<String, IdList>,
    pub(crate) by_identifier: FxHashMap<String, IdList>,
    pub(crate) by_tag: FxHashMap<String, IdList>,
    /// Per node, the (id, slot) of every live event registered there, in id order (ids only
    /// grow, and purges are mostly of the oldest, which a deque removes in O(1)).
    pub(crate) by_node: Vec<VecDeque<(EventId, u32)>>,
    /// Per node, the events whose explicit spread reaches it (empty until the first such
    /// event), so a node's contributors are found without a scan of every explicit spread.
    pub(crate) explicit_at: Vec<IdList>,
}

/// Where and when a new event was placed, as the SES decided before storing it.
pub(crate) struct Placed {
    pub(crate) id: EventId,
    /// Azimuth wrapped into (-180, 180], degrees.
    pub(crate) az_deg: f64,
    /// Registration node.
    pub(crate) node: NodeId,
    pub(crate) t_detect: f64,
    pub(crate) t_posted: f64,
    pub(crate) spread: Spread,
    pub(crate) jitter_secs: f64,
    /// The SPM's `same_place_deg` for the pre-filter (0: the same node only).
    pub(crate) same_place_deg: f64,
}

/// What a restored record keeps besides its event.
pub(crate) struct Restored {
    pub(crate) spread: Spread,
    pub(crate) alpha: f64,
    pub(crate) jitter_secs: f64,
    pub(crate) applied_age_rules: u64,
}

/// What the pre-filter and the task weight of a new event read.
pub(crate) struct Insert<'a> {
    pub(crate) tasks: &'a TaskTable,
    pub(crate) habituation: &'a HabituationOptions,
}

impl Store {
    /// An empty store for a dome of `nodes` nodes.
    pub(crate) fn new(nodes: usize) -> Self {
        Self {
            records: Vec::new(),
            hot: Vec::new(),
            free_slots: Vec::new(),
            slots: SlotIndex::default(),
            live: 0,
            by_spm: FxHashMap::default(),
            by_sensor: FxHashMap::default(),
            by_identifier: FxHashMap::default(),
            by_tag: FxHashMap::default(),
            by_node: vec![VecDeque::new(); nodes],
            explicit_at: Vec::new(),
        }
    }

    /// Number of live events.
    pub(crate) fn live(&self) -> usize {
        self.live
    }

    /// The slot of a live event.
    #[inline]
    pub(crate) fn slot(&self, id: EventId) -> Option<u32> {
        self.slots.get(id)
    }

    /// The record of a live event.
    pub(crate) fn record(&self, id: EventId) -> Option<&Record> {
        self.records.get(self.slot(id)? as usize)?.as_ref()
    }

    /// All live events in id order.
    pub(crate) fn events(&self) -> impl Iterator<Item = &Event> + '_ {
        self.slots.iter().filter_map(|s| self.records[s as usize].as_ref().map(|r| &r.event))
    }

    /// Stores a new event made from `input` as `placed`: its record in a free slot, its
    /// pre-filter count and habituation (the SPM's History entry, which it then becomes), its
    /// task weight, and every index. Returns the slot; the caller links its terms into the
    /// attention network.
    #[inline]
    pub(crate) fn insert(&mut self, input: EventInput, placed: Placed, with: Insert<'_>) -> u32 {
        let placed_same_place = placed.same_place_deg;
        let (id, node) = (placed.id, placed.node);
        let mut tags = input.tags;
        tags.sort_unstable();
        tags.dedup();
        let slot = self.free_slots.pop().unwrap_or_else(|| {
            self.records.push(None);
            self.hot.push(Hot::default());
            (self.records.len() - 1) as u32
        });
        // The record is made in its slot, and the pre-filter and the indexes read it there:
        // every move of the record (the event and its spread, some 300 bytes) is a copy.
        let record = self.records[slot as usize].insert(Record {
            event: Event {
                id,
                spm: input.spm,
                sensor: input.sensor,
                identifier: input.identifier,
                tags,
                az_deg: placed.az_deg,
                el_deg: input.el_deg,
                range_m: input.range_m,
                verge_deg: input.verge_deg,
                confidence: input.confidence,
                t_detect: placed.t_detect,
                t_posted: placed.t_posted,
                age_limit_secs: input.age_limit_secs,
                node,
                attributes: input.attributes,
                source: input.source,
                habituation_count: 0,
                habituation: 1.0,
                boosted: false,
            },
            spread: placed.spread,
            alpha: 1.0,
            a_tr: 0.0,
            jitter_secs: placed.jitter_secs,
            applied_age_rules: 0,
        });
        self.slots.push(id, slot);
        let live = &self.slots;
        record.a_tr = with.tasks.weight(&record.event);
        let count = with_entry(&mut self.by_spm, &record.event.spm, |spm| {
            spm.ids.push(id, live);
            prefilter(&mut spm.last, with.tasks, with.habituation, &record.event, placed_same_place)
        });
        let habituation = with.habituation.value(count);
        record.event.habituation_count = count;
        record.event.habituation = habituation;
        record.alpha = habituation;
        self.index(slot);
        slot
    }

    /// Lists the record in `slot` in every index but its SPM's (by node, by modality,
    /// identifier and tag, the explicit spreads' nodes) and makes its hot copy.
    #[inline]
    fn index(&mut self, slot: u32) {
        let Some(record) = self.records[slot as usize].as_ref() else { return };
        let live = &self.slots;
        let (event, spread) = (&record.event, &record.spread);
        let (id, node) = (event.id, event.node);
        self.by_node[node.index()].push_back((id, slot));
        if let Spread::Explicit(entries) = spread {
            if self.explicit_at.is_empty() {
                self.explicit_at.resize_with(self.by_node.len(), IdList::default);
            }
            for &(k, _) in entries {
                if let Some(list) = self.explicit_at.get_mut(k as usize) {
                    list.push(id, live);
                }
            }
        }
        for (map, key) in
            [(&mut self.by_sensor, Some(&event.sensor)), (&mut self.by_identifier, event.identifier.as_ref())]
        {
            if let Some(key) = key {
                push_id(map, key, id, live);
            }
        }
        for tag in &event.tags {
            push_id(&mut self.by_tag, tag, id, live);
        }
        self.live += 1;
        self.hot[slot as usize] = Hot {
            id,
            t_detect: event.t_detect,
            age_limit_secs: event.age_limit_secs,
            alpha: record.alpha,
            beta: 0.0,
            node: node.get(),
            table: match *spread {
                Spread::Table(table) => Some(table),
                Spread::Explicit(_) => None,
            },
        };
    }

    /// Stores an event restored from a snapshot as it was: its own habituation (no
    /// pre-filter: the History table is restored apart), incidence multiplier `alpha`, task
    /// weight from `tasks`, and every index. Returns the slot; the caller links its terms.
    /// Events must be restored in id order.
    pub(crate) fn restore(&mut self, event: Event, restored: Restored, tasks: &TaskTable) -> u32 {
        let id = event.id;
        let slot = self.free_slots.pop().unwrap_or_else(|| {
            self.records.push(None);
            self.hot.push(Hot::default());
            (self.records.len() - 1) as u32
        });
        let record = self.records[slot as usize].insert(Record {
            event,
            spread: restored.spread,
            alpha: restored.alpha,
            a_tr: 0.0,
            jitter_secs: restored.jitter_secs,
            applied_age_rules: restored.applied_age_rules,
        });
        self.slots.skip_to(id.get());
        self.slots.push(id, slot);
        record.a_tr = tasks.weight(&record.event);
        let live = &self.slots;
        with_entry(&mut self.by_spm, &record.event.spm, |spm| spm.ids.push(id, live));
        self.index(slot);
        slot
    }

    /// The History table: each SPM's last registered event as the pre-filter keeps it, by
    /// SPM name.
    pub(crate) fn history(&self) -> Vec<(&str, &History)> {
        let mut rows: Vec<(&str, &History)> =
            self.by_spm.iter().filter_map(|(spm, state)| Some((spm.as_str(), state.last.as_ref()?))).collect();
        rows.sort_unstable_by(|a, b| a.0.cmp(b.0));
        rows
    }

    /// Makes `id` the next id the store will see (the end of a restore).
    pub(crate) fn skip_to(&mut self, id: u64) {
        self.slots.skip_to(id);
    }

    /// Sets an SPM's History entry (a restore).
    pub(crate) fn set_history(&mut self, spm: &str, history: History) {
        with_entry(&mut self.by_spm, spm, |state| state.last = Some(history));
    }

    /// Drops the record in `slot` and its event from the node index, freeing the slot, and
    /// returns its id; the caller has unlinked its terms. The per-key lists drop the id
    /// lazily. (The record is dropped in place: handing it back would copy it.)
    pub(crate) fn remove(&mut self, slot: u32) -> Option<EventId> {
        let entry = self.records.get_mut(slot as usize)?;
        let (id, node) = {
            let record = entry.as_ref()?;
            (record.event.id, record.event.node)
        };
        *entry = None;
        let list = &mut self.by_node[node.index()];
        // Purges are mostly of a node's oldest event.
        if list.front().is_some_and(|e| e.0 == id) {
            list.pop_front();
        } else if let Ok(pos) = list.binary_search_by_key(&id, |e| e.0) {
            list.remove(pos);
        }
        self.slots.remove(id);
        self.free_slots.push(slot);
        self.live -= 1;
        Some(id)
    }

    /// The slots of the live events carrying any of `words` as SPM, modality, identifier or
    /// tag, in slot order without repeats.
    pub(crate) fn slots_with_words(&self, words: &[String]) -> Vec<u32> {
        let mut slots: Vec<u32> = Vec::new();
        for word in words {
            let by_spm = self.by_spm.get(word).map(|spm| &spm.ids);
            let others =
                [&self.by_sensor, &self.by_identifier, &self.by_tag].into_iter().filter_map(|map| map.get(word));
            for list in by_spm.into_iter().chain(others) {
                slots.extend(list.ids.iter().filter_map(|&id| self.slot(id)));
            }
        }
        slots.sort_unstable();
        slots.dedup();
        slots
    }

    /// Approximate heap bytes held per live event (records, spreads, text fields, index
    /// entries), for reporting memory per event; `schedule_entries` adds the decay manager's.
    pub(crate) fn memory_per_event_bytes(&self, schedule_entries: usize) -> f64 {
        if self.live == 0 {
            return 0.0;
        }
        let mut bytes = 0usize;
        for record in self.records.iter().flatten() {
            let e = &record.event;
            bytes += std::mem::size_of::<Option<Record>>();
            bytes += std::mem::size_of::<Hot>();
            if let Spread::Explicit(entries) = &record.spread {
                bytes += entries.capacity() * std::mem::size_of::<(u32, f64)>();
            }
            bytes += e.spm.capacity() + e.sensor.capacity() + e.identifier.as_ref().map_or(0, String::capacity);
            bytes += e.tags.iter().map(|t| t.capacity() + std::mem::size_of::<String>()).sum::<usize>();
            bytes += (3 + e.tags.len()) * std::mem::size_of::<EventId>();
            // Its entry in its node's list.
            bytes += std::mem::size_of::<(EventId, u32)>();
        }
        bytes += self.slots.heap_bytes();
        bytes +=
            self.explicit_at.iter().map(|list| list.ids.capacity() * std::mem::size_of::<EventId>()).sum::<usize>();
        bytes += schedule_entries * std::mem::size_of::<EventId>();
        bytes as f64 / self.live as f64
    }
}
