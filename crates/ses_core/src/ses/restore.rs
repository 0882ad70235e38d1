//! Taking a [`Snapshot`] of an SES and rebuilding one from it (see `snapshot.rs`).

use std::sync::Arc;

use ses_dome::{Dome, NodeId};

use super::{MAX_HABIT_BOOST, MAX_TIME_SECS, Ses};
use crate::event::EventId;
use crate::event::{self, EventInput};
use crate::options::{BindingOptions, SesOptions};
use crate::prefilter::History;
use crate::snapshot::{ActivationFactors, EventSpread};
use crate::snapshot::{DecayClass, HistoryEntry, InhibitedRegion, InhibitionState, LiveEvent, RestoreError, Snapshot};
use crate::spread::{Spread, reach};
use crate::store::Restored;

impl Ses {
    /// The SES's state now, as data (see [`Snapshot`]): costs a copy of every live event.
    #[must_use]
    pub fn snapshot(&self) -> Snapshot {
        let events = self
            .store
            .slots
            .iter()
            .filter_map(|slot| self.store.records[slot as usize].as_ref())
            .map(|r| LiveEvent { event: r.event.clone(), applied_age_rules: r.applied_age_rules })
            .collect();
        Snapshot {
            t: self.now,
            next_id: self.next_id,
            events,
            history: self.history(),
            tasks: self.tasks.tasks().to_vec(),
            inhibition: self.inhibition_state(),
            decay_classes: self.decay_classes(),
            decay_epochs: self
                .field
                .epochs()
                .into_iter()
                .filter_map(|(k, e)| Some((self.dome.node_id(k).ok()?, e)))
                .collect(),
            rejected: self.rejected,
        }
    }

    /// The History table (seed IV.B): each SPM's last registered event as the pre-filter
    /// compares the next one with it, by SPM name.
    #[must_use]
    pub fn history(&self) -> Vec<HistoryEntry> {
        self.store
            .history()
            .into_iter()
            .map(|(spm, h)| HistoryEntry {
                spm: spm.to_owned(),
                node: h.node,
                identifier: h.identifier.clone(),
                band: h.band,
                t_detect: h.t_detect,
                t_posted: h.t_posted,
                count: h.count,
                anchor_az_deg: h.anchor.map(|(az, _)| az),
                anchor_el_deg: h.anchor.and_then(|(_, el)| el),
            })
            .collect()
    }

    /// Under exponential decay, each age-limit class's reference time (empty under linear
    /// decay). Changes when a class is made, emptied or rebased.
    #[must_use]
    pub fn decay_classes(&self) -> Vec<DecayClass> {
        self.field.classes().into_iter().map(|(age_limit_secs, t_ref)| DecayClass { age_limit_secs, t_ref }).collect()
    }

    /// Inhibition of return now: the inhibited regions and the dwell being timed.
    #[must_use]
    pub fn inhibition_state(&self) -> InhibitionState {
        let (regions, dwell) = self.inhibition.state();
        InhibitionState {
            regions: regions
                .into_iter()
                .map(|(until, nodes)| InhibitedRegion {
                    until,
                    nodes: nodes.into_iter().filter_map(|k| self.dome.node_id(k).ok()).collect(),
                })
                .collect(),
            dwell,
        }
    }

    /// Under linear decay, the epoch of each node something reaches whose epoch is not 0 (the
    /// part of [`Snapshot::decay_epochs`] a journal must keep: epochs are multiples of
    /// 1,024 s and all 0 before the first).
    #[must_use]
    pub fn decay_epochs(&self) -> Vec<(NodeId, f64)> {
        self.field
            .epochs()
            .into_iter()
            .filter(|&(_, e)| e != 0.0)
            .filter_map(|(k, e)| Some((self.dome.node_id(k).ok()?, e)))
            .collect()
    }

    /// A live event's spread: the nodes its incidence and task relevance reach and the
    /// kernel weight at each (the seed's Activation table, per unit of incidence).
    #[must_use]
    pub fn spread(&self, id: EventId) -> Option<EventSpread> {
        let slot = self.store.slot(id)?;
        let record = self.store.records[slot as usize].as_ref()?;
        let hot = &self.store.hot[slot as usize];
        let shared = self.shared_spread(id);
        let weights = reach(self.spreads.hood.as_ref(), &record.spread, hot.node)
            .filter_map(|(k, w)| Some((self.dome.node_id(u32::try_from(k).ok()?).ok()?, w)))
            .collect();
        Some(EventSpread { shared, weights })
    }

    /// The key of a live event's spread when it is a shared row of a kernel table (what
    /// [`EventSpread::shared`] holds), `None` for a spread of its own or an event not live:
    /// without building the spread's weights.
    #[must_use]
    pub fn shared_spread(&self, id: EventId) -> Option<u64> {
        let slot = self.store.slot(id)?;
        let record = self.store.records[slot as usize].as_ref()?;
        match &record.spread {
            Spread::Table(table) => Some((u64::from(*table) << 32) | u64::from(self.store.hot[slot as usize].node)),
            Spread::Explicit(_) => None,
        }
    }

    /// A live event's multipliers as the attention network applies them now: of incidence
    /// (`H`, or `1 / H` once boosted) and of task relevance (`a_TR`, times `H` in the paper's
    /// form). A node's salience is the sum over the events reaching it of
    /// `weight * (incidence * decay + task_relevance)`.
    #[must_use]
    pub fn activation_factors(&self, id: EventId) -> Option<ActivationFactors> {
        let record = self.store.record(id)?;
        let tr = self.options.task_relevance;
        Some(ActivationFactors {
            incidence: record.incidence_factor(tr),
            task_relevance: record.task_term(self.options.salience, tr),
        })
    }

    /// Which age rules have changed a live event's age limit (bit `i` for rule `i`).
    #[must_use]
    pub fn applied_age_rules(&self, id: EventId) -> Option<u64> {
        self.store.record(id).map(|r| r.applied_age_rules)
    }

    /// An SES rebuilt from `snapshot`, with its own dome: continuing it with the same inputs
    /// gives what continuing the SES the snapshot was taken from gives.
    ///
    /// # Errors
    /// [`RestoreError`] naming the options, event or entry that cannot be restored (a node
    /// outside the dome, an event expired or detected after the snapshot's time, ids out of
    /// order).
    pub fn restore(
        options: SesOptions,
        binding_options: BindingOptions,
        snapshot: Snapshot,
    ) -> Result<Self, RestoreError> {
        let ses = Self::new(options, binding_options)?;
        ses.restored(snapshot)
    }

    /// [`Ses::restore`] on a dome already built.
    ///
    /// # Errors
    /// As [`Ses::restore`], and a dome whose frequency is not the options'.
    pub fn restore_with_dome(
        dome: Arc<Dome>,
        options: SesOptions,
        binding_options: BindingOptions,
        snapshot: Snapshot,
    ) -> Result<Self, RestoreError> {
        let ses = Self::with_dome(dome, options, binding_options)?;
        ses.restored(snapshot)
    }

    fn restored(mut self, snapshot: Snapshot) -> Result<Self, RestoreError> {
        let Snapshot { t, next_id, events, history, tasks, inhibition, decay_classes, decay_epochs, rejected } =
            snapshot;
        let nodes = self.dome.node_count();
        if t != f64::NEG_INFINITY && !(t.is_finite() && t.abs() <= MAX_TIME_SECS) {
            return Err(RestoreError::BadTime { t });
        }
        check_events(&events, t, next_id, nodes)?;
        for task in tasks {
            self.tasks.restore(task);
        }
        self.now = t;
        self.next_id = next_id;
        self.rejected = rejected;
        for (i, class) in decay_classes.iter().enumerate() {
            if !(class.age_limit_secs > 0.0 && class.t_ref.is_finite()) {
                return Err(entry(format!("decay_classes[{i}]"), "expected a positive age limit and a finite time"));
            }
        }
        let classes: Vec<(f64, f64)> = decay_classes.iter().map(|c| (c.age_limit_secs, c.t_ref)).collect();
        self.field.restore_classes(&classes);
        let mut epochs = Vec::with_capacity(decay_epochs.len());
        for (i, &(node, epoch)) in decay_epochs.iter().enumerate() {
            if node.index() >= nodes || !epoch.is_finite() {
                return Err(entry(format!("decay_epochs[{i}]"), "expected a node of the dome and a finite time"));
            }
            epochs.push((node.get(), epoch));
        }
        self.field.hold_epochs(&epochs, true);
        for LiveEvent { mut event, applied_age_rules } in events {
            event.tags.sort_unstable();
            event.tags.dedup();
            let band = event.el_deg.is_none() && self.options.one_d.is_band();
            let spm_options = self.options.spm.get(&event.spm);
            let a_i = spm_options.and_then(|s| s.a_i).unwrap_or(self.options.a_i);
            let jitter_secs = spm_options.and_then(|s| s.jitter).unwrap_or(self.binding_options.default_jitter);
            let spread = self.spreads.spread(event.node, event.az_deg, band, a_i);
            let alpha = if event.boosted { (1.0 / event.habituation).min(MAX_HABIT_BOOST) } else { event.habituation };
            let (id, expiry) = (event.id, event.t_detect + event.age_limit_secs);
            let restored = Restored { spread, alpha, jitter_secs, applied_age_rules };
            let slot = self.store.restore(event, restored, &self.tasks);
            self.expiry.insert(id, expiry);
            self.link(slot);
        }
        self.store.skip_to(next_id);
        self.field.hold_epochs(&[], false);
        self.field.drop_empty_classes();
        for (i, h) in history.into_iter().enumerate() {
            if h.node.index() >= nodes || h.spm.is_empty() || !h.t_detect.is_finite() || !h.t_posted.is_finite() {
                return Err(entry(
                    format!("history[{i}] ({})", h.spm),
                    "expected an SPM name, a node of the dome and finite times",
                ));
            }
            let HistoryEntry { spm, node, identifier, band, t_detect, t_posted, count, anchor_az_deg, anchor_el_deg } =
                h;
            if anchor_az_deg.is_some_and(|az| !az.is_finite()) || anchor_el_deg.is_some_and(|el| !el.is_finite()) {
                return Err(entry(format!("history[{i}] ({spm})"), "expected a finite anchor direction"));
            }
            let anchor = anchor_az_deg.map(|az| (az, anchor_el_deg));
            self.store.set_history(&spm, History { node, identifier, band, t_detect, t_posted, count, anchor });
        }
        let InhibitionState { regions, dwell } = inhibition;
        if let Some((node, _)) = dwell
            && node.index() >= nodes
        {
            return Err(entry("inhibition.dwell".into(), "a node outside the dome"));
        }
        let regions = regions.into_iter().map(|r| (r.until, r.nodes.into_iter().map(|n| n.get()).collect())).collect();
        self.inhibition.restore(regions, dwell);
        Ok(self)
    }
}

fn entry(part: String, problem: &str) -> RestoreError {
    RestoreError::Entry { part, problem: problem.to_owned() }
}

/// Each event valid as an input would be, registered on the dome, live at `t`, in id order
/// below `next_id`.
fn check_events(events: &[LiveEvent], t: f64, next_id: u64, nodes: usize) -> Result<(), RestoreError> {
    let mut previous = None;
    for LiveEvent { event: e, .. } in events {
        let problem = |problem: String| RestoreError::Event { id: e.id, problem };
        if previous.is_some_and(|p| p >= e.id) || e.id.get() >= next_id {
            return Err(problem(format!("ids must increase and stay below next_id {next_id}")));
        }
        previous = Some(e.id);
        if e.node.index() >= nodes {
            return Err(problem(format!("node {} is not on a dome of {nodes} nodes", e.node)));
        }
        let input = EventInput {
            spm: e.spm.clone(),
            sensor: e.sensor.clone(),
            identifier: None,
            tags: Vec::new(),
            az_deg: e.az_deg,
            el_deg: e.el_deg,
            range_m: e.range_m,
            verge_deg: e.verge_deg,
            confidence: e.confidence,
            latency_secs: e.t_posted - e.t_detect,
            age_limit_secs: e.age_limit_secs,
            attributes: Default::default(),
            source: None,
        };
        event::validate(&input, e.t_posted).map_err(|r| problem(r.to_string()))?;
        if e.t_posted > t || e.age(t) >= 1.0 {
            return Err(problem(format!("not live at {t} s (posted {} s, age {})", e.t_posted, e.age(t))));
        }
        if !(e.habituation.is_finite() && (0.0..=1.0).contains(&e.habituation)) {
            return Err(problem(format!("habituation {} is not in [0, 1]", e.habituation)));
        }
    }
    Ok(())
}
