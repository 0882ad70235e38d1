//! The SES Manager (seed III; spec 3-6): the [`Ses`] facade that owns the parts and sequences
//! them. A post goes through validation, the decay manager's purge, the pre-filter and the
//! store, then into the salience field; a scan purges, finds the focus, binds, and applies
//! what binding changes. Each part is its own module:
//!
//! | part | module | owns |
//! |---|---|---|
//! | the SES table | `store` | records, slots, per-key and per-node indexes |
//! | the pre-filter | `prefilter` | the History table's comparison |
//! | spreads | `spread` | neighbourhood and kernel tables, bands |
//! | the attention network | `salience` | per-node sums, block bounds, the focus search |
//! | inhibition of return | `inhibition` | inhibited regions |
//! | the event binder | `binder`, `binding` | spatial, temporal and context binding |
//! | the decay manager | `expiry` | the expiry schedule, purge notices |
//! | retrieval | `query` | the SES Manager's queries |

use std::sync::Arc;

use ses_dome::{Dome, NodeId, wrap_az_deg};

use crate::binder;
use crate::event::{self, Event, EventId, EventInput, PostError, Rejection, RejectionCounts, UsageError};
use crate::expiry::{ExpiryWheel, PurgeNotices};
use crate::focus::{self, Binding, Focus, Layers, Scan};
use crate::inhibition::Inhibition;
use crate::options::{BindingOptions, OptionError, SalienceForm, SesOptions};
use crate::prefetch::{prefetch, prefetch_all};
use crate::query::{Query, Retrieval};
use crate::salience::SalienceField;
use crate::spread::{Spread, Spreads, reach, table_reach};
use crate::store::{Insert, Placed, Record, Store};
use crate::tasks::{Task, TaskTable};

/// Largest clock value accepted, seconds (about 31,700 years): keeps every accumulator term
/// finite.
pub const MAX_TIME_SECS: f64 = 1e12;
/// Largest factor by which a habitual co-occurring event's incidence is boosted (eq 6.3's
/// `1 / H`), so that one event cannot overflow the map when `b_H * S` is large.
pub const MAX_HABIT_BOOST: f64 = 1e6;

/// The Sensory Ego-Sphere: a robot's short-term memory on a geodesic dome, with its
/// attention network and event binder. Time is always an argument; it must not go backwards.
///
/// # Example
/// ```
/// use ses_core::{EventInput, Ses, SesOptions, BindingOptions};
/// let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
/// ses.post(EventInput::new("ir_motion", "ir", 30.0, Some(0.0)).with_latency(0.2), 1.0).unwrap();
/// ses.post(EventInput::new("sound_localization", "sound", 32.0, None).with_latency(0.2), 1.1).unwrap();
/// let scan = ses.scan(1.2).unwrap();
/// let focus = scan.focus.expect("something is salient");
/// assert!((focus.az_deg - 30.0).abs() < 10.0);
/// assert_eq!(scan.binding.expect("bound").events.len(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct Ses {
    dome: Arc<Dome>,
    options: SesOptions,
    binding_options: BindingOptions,
    now: f64,
    next_id: u64,
    store: Store,
    spreads: Spreads,
    field: SalienceField,
    expiry: ExpiryWheel,
    tasks: TaskTable,
    inhibition: Inhibition,
    notices: PurgeNotices,
    rejected: RejectionCounts,
    /// Reused buffer of the slots expiring at one clock step.
    expired: Vec<u32>,
}

impl Ses {
    /// A new, empty SES with its own dome. A kernel table is built for the SES-wide `a_i` and
    /// for each distinct SPM `a_i` configured (8 bytes per node of each node's spread), so
    /// that no first post pays for one.
    ///
    /// # Errors
    /// An [`OptionError`] naming the first option out of range.
    pub fn new(options: SesOptions, binding_options: BindingOptions) -> Result<Self, OptionError> {
        options.validate()?;
        let dome = Dome::new(options.frequency).map_err(|e| OptionError {
            field: "ses.frequency".into(),
            value: e.to_string(),
            expected: "an integer in 1..=256",
        })?;
        Self::with_dome(Arc::new(dome), options, binding_options)
    }

    /// A new, empty SES on a dome already built (shared between many runs, say).
    ///
    /// # Errors
    /// An [`OptionError`] naming the first option out of range, or a dome whose frequency is
    /// not `options.frequency`.
    pub fn with_dome(
        dome: Arc<Dome>,
        options: SesOptions,
        binding_options: BindingOptions,
    ) -> Result<Self, OptionError> {
        options.validate()?;
        binding_options.validate()?;
        if dome.frequency() != options.frequency {
            return Err(OptionError {
                field: "ses.frequency".into(),
                value: options.frequency.to_string(),
                expected: "the frequency of the dome supplied",
            });
        }
        let n = dome.node_count();
        Ok(Self {
            spreads: Spreads::new(Arc::clone(&dome), &options),
            field: SalienceField::new(n, options.decay),
            inhibition: Inhibition::new(options.inhibition.clone(), n),
            store: Store::new(n),
            options,
            binding_options,
            now: f64::NEG_INFINITY,
            next_id: 0,
            expiry: ExpiryWheel::default(),
            tasks: TaskTable::default(),
            notices: PurgeNotices::default(),
            rejected: RejectionCounts::default(),
            expired: Vec::new(),
            dome,
        })
    }

    /// The dome.
    #[must_use]
    pub fn dome(&self) -> &Dome {
        &self.dome
    }

    /// The shared dome.
    #[must_use]
    pub fn dome_arc(&self) -> Arc<Dome> {
        Arc::clone(&self.dome)
    }

    /// The attention options.
    #[must_use]
    pub fn options(&self) -> &SesOptions {
        &self.options
    }

    /// The binding options.
    #[must_use]
    pub fn binding_options(&self) -> &BindingOptions {
        &self.binding_options
    }

    /// The SES's clock: the latest time it was given, seconds.
    #[must_use]
    pub fn now(&self) -> f64 {
        self.now
    }

    /// Number of live events.
    #[must_use]
    pub fn live_count(&self) -> usize {
        self.store.live()
    }

    /// Refused inputs so far, counted by kind.
    #[must_use]
    pub fn rejected(&self) -> &RejectionCounts {
        &self.rejected
    }

    fn reject<T>(&mut self, rejection: Rejection) -> Result<T, PostError> {
        self.rejected.count(&rejection);
        Err(PostError::Rejected(rejection))
    }

    /// Whether `t` may be the SES's next time: finite, within [`MAX_TIME_SECS`], not before
    /// the clock.
    fn check_clock(&self, t: f64) -> Result<(), UsageError> {
        if !t.is_finite() || t.abs() > MAX_TIME_SECS {
            return Err(UsageError::BadTime { t });
        }
        if t < self.now {
            return Err(UsageError::ClockBackwards { t, now: self.now });
        }
        Ok(())
    }

    // Registration.

    /// Registers an event posted at time `t_posted`: validation, the pre-filter
    /// (habituation), the registration node, the spread of incidence and task relevance, and
    /// storage. Expired events are purged first, as the clock moves to `t_posted`.
    ///
    /// # Errors
    /// [`PostError::Rejected`] (counted; nothing stored changes) for non-finite or
    /// out-of-range fields, an event from the future or already expired;
    /// [`PostError::Usage`] for a time that goes backwards or is not finite.
    pub fn post(&mut self, input: EventInput, t_posted: f64) -> Result<EventId, PostError> {
        self.check_clock(t_posted)?;
        if let Err(rejection) = event::validate(&input, t_posted) {
            return self.reject(rejection);
        }
        self.advance_unchecked(t_posted);

        let az_deg = wrap_az_deg(input.az_deg);
        let band = input.el_deg.is_none() && self.options.one_d.is_band();
        // Validated: the azimuth and elevation are finite, so the dome finds a node.
        let Ok(node) = self.dome.nearest_az_el(az_deg, input.el_deg.unwrap_or(0.0), self.options.metric) else {
            return self.reject(Rejection::NotFinite { field: "az", value: az_deg.to_string() });
        };
        let spm_options = self.options.spm.get(&input.spm);
        let a_i = spm_options.and_then(|s| s.a_i).unwrap_or(self.options.a_i);
        let jitter_secs = spm_options.and_then(|s| s.jitter).unwrap_or(self.binding_options.default_jitter);
        let same_place_deg = spm_options.and_then(|s| s.same_place_deg).unwrap_or(0.0);
        let spread = self.spreads.spread(node, az_deg, band, a_i);
        if let Spread::Table(table) = spread {
            self.prefetch_reach(node.index(), table);
        }
        let t_detect = t_posted - input.latency_secs;
        let expiry = t_detect + input.age_limit_secs;
        let id = EventId::new(self.next_id);
        self.next_id += 1;
        let placed = Placed { id, az_deg, node, t_detect, t_posted, spread, jitter_secs, same_place_deg };
        let with = Insert { tasks: &self.tasks, habituation: &self.options.habituation };
        let slot = self.store.insert(input, placed, with);
        self.expiry.insert(id, expiry);
        self.link(slot);
        Ok(id)
    }

    /// Starts loading what a spread from `node` with kernel `table` will use (each reached
    /// node's sums, the row's weights, the node's event list) on a dome whose sums outgrow
    /// the cache, so that the wait for them overlaps with the rest of the registration
    /// instead of stalling the spread.
    fn prefetch_reach(&self, node: usize, table: u16) {
        if !self.field.wants_prefetch() {
            return;
        }
        let Some(hood) = self.spreads.hood.as_ref() else { return };
        let (Some(&from), Some(&to)) = (hood.offsets.get(node), hood.offsets.get(node + 1)) else { return };
        let row = from as usize..to as usize;
        for &k in hood.nodes.get(row.clone()).unwrap_or_default() {
            self.field.prefetch_node(k as usize);
        }
        if let Some(weights) = hood.kernels.get(usize::from(table)).and_then(|(_, w)| w.get(row)) {
            // A line holds eight weights.
            for w in weights.iter().step_by(8).chain(weights.last()) {
                prefetch(w);
            }
        }
        if let Some(events) = self.store.by_node.get(node) {
            prefetch(events);
        }
    }

    /// On a dome whose sums outgrow the cache, starts loading what removing the event in
    /// `slot` will use: its spread's sums and weights, its node's event list, and its record
    /// (whose text fields are freed).
    fn prefetch_removal(&self, slot: u32) {
        if !self.field.wants_prefetch() {
            return;
        }
        let Some(hot) = self.store.hot.get(slot as usize) else { return };
        if let Some(table) = hot.table {
            self.prefetch_reach(hot.node as usize, table);
        }
        if let Some(record) = self.store.records.get(slot as usize) {
            prefetch_all(record);
        }
    }

    /// Adds a stored record's terms to the salience field, first copying what they depend on
    /// into its hot fields (which its removal will read alone).
    fn link(&mut self, slot: u32) {
        let Some(record) = self.store.records[slot as usize].as_ref() else { return };
        self.field.enter_class(record.event.age_limit_secs, record.event.t_detect, self.now);
        let beta = record.task_term(self.options.salience, self.options.task_relevance);
        let alpha = record.incidence_factor(self.options.task_relevance);
        let hot = &mut self.store.hot[slot as usize];
        hot.alpha = alpha;
        hot.beta = beta;
        hot.t_detect = record.event.t_detect;
        hot.age_limit_secs = record.event.age_limit_secs;
        self.apply(slot, 1.0);
    }

    /// Takes a record's terms out of the salience field, from its hot fields.
    fn unlink(&mut self, slot: u32) {
        self.apply(slot, -1.0);
        self.field.leave_class(self.store.hot[slot as usize].age_limit_secs);
    }

    /// Adds (`sign = 1`) or removes (`sign = -1`) the terms of the record in `slot` at every
    /// node it reaches, read from its hot fields (and the record itself only for an explicit
    /// spread), so that a purge does not load the record's text fields to do it.
    fn apply(&mut self, slot: u32, sign: f64) {
        let hot = self.store.hot[slot as usize];
        let pairs = match (hot.table, self.spreads.hood.as_ref()) {
            (Some(table), Some(hood)) => table_reach(hood, table, hot.node),
            (Some(_), None) => return,
            (None, _) => match self.store.records[slot as usize].as_ref() {
                Some(record) => reach(None, &record.spread, hot.node),
                None => return,
            },
        };
        self.field.apply(&hot, pairs, sign, self.now);
    }

    // Time and decay.

    /// Moves the clock to `t` and purges every event whose age has reached 1, with all the
    /// salience it contributed; inhibited regions whose time is up are released.
    ///
    /// # Errors
    /// [`UsageError::ClockBackwards`] or [`UsageError::BadTime`] (nothing changes).
    pub fn advance(&mut self, t: f64) -> Result<(), UsageError> {
        self.check_clock(t)?;
        self.advance_unchecked(t);
        Ok(())
    }

    fn advance_unchecked(&mut self, t: f64) {
        if t == self.now {
            // Nothing live at `t` has expired by `t`: the last advance purged what had, and
            // whatever changed since (a post, a new age limit) was checked against `t` as it
            // came. So a sensor frame's many posts at one time stamp pay for one purge.
            return;
        }
        self.now = t;
        let mut expired = std::mem::take(&mut self.expired);
        expired.clear();
        // Decided from the hot fields (a live event's are its record's as last linked), so
        // the check touches one dense line per candidate.
        let hot = &self.store.hot;
        let slots = &self.store.slots;
        self.expiry.advance(t, |id| {
            let slot = slots.get(id)?;
            let h = hot.get(slot as usize)?;
            if h.id != id {
                return None;
            }
            if event::age(t, h.t_detect, h.age_limit_secs) >= 1.0 {
                expired.push(slot);
                None
            } else {
                Some(h.t_detect + h.age_limit_secs)
            }
        });
        expired.sort_unstable_by_key(|&slot| self.store.hot[slot as usize].id);
        for (i, &slot) in expired.iter().enumerate() {
            // The next removal's lines load while this one runs.
            if let Some(&next) = expired.get(i + 1) {
                self.prefetch_removal(next);
            }
            self.remove_slot(slot);
        }
        self.expired = expired;
        // And the removal after those, which the next advance will likely make.
        if let Some(slot) = self.expiry.next_due().and_then(|id| self.store.slot(id)) {
            self.prefetch_removal(slot);
        }
        self.field.rebase(t);
        self.inhibition.expire(t);
    }

    fn remove_slot(&mut self, slot: u32) {
        // A slot can come up twice in one step (an event whose age limit was shortened is
        // scheduled at both times); its terms must come out once.
        if self.store.records[slot as usize].is_none() {
            return;
        }
        self.unlink(slot);
        if let Some(id) = self.store.remove(slot) {
            self.notices.note(self.now, id);
        }
    }

    /// Ids purged since the last call, in purge order (by id within one clock step).
    ///
    /// Notices wait at most [`crate::PURGE_NOTICE_SECS`] of SES time: a caller that takes them at
    /// least that often (the simulation runner takes them every step) sees every purge, and
    /// one that never takes them holds a minute's worth, not one per event ever purged.
    /// Older notices are dropped and counted in [`Ses::purge_notices_dropped`].
    pub fn take_purged(&mut self) -> Vec<EventId> {
        self.notices.take()
    }

    /// Purge notices dropped because nobody took them within [`crate::PURGE_NOTICE_SECS`].
    #[must_use]
    pub fn purge_notices_dropped(&self) -> u64 {
        self.notices.dropped()
    }

    /// A live event.
    #[must_use]
    pub fn event(&self, id: EventId) -> Option<&Event> {
        self.store.record(id).map(|r| &r.event)
    }

    /// All live events in id order.
    pub fn events(&self) -> impl Iterator<Item = &Event> + '_ {
        self.store.events()
    }

    /// Changes a live event's age limit (binding rules use this), moving its decay and its
    /// expiry; an event whose age reaches 1 under the new limit is purged now.
    ///
    /// # Errors
    /// [`UsageError::UnknownEvent`], or [`UsageError::BadValue`] for a limit outside
    /// [1e-6, 1e12] seconds (nothing changes).
    pub fn set_age_limit(&mut self, id: EventId, age_limit_secs: f64) -> Result<(), UsageError> {
        if !(event::MIN_AGE_LIMIT_SECS..=event::MAX_AGE_LIMIT_SECS).contains(&age_limit_secs) {
            return Err(UsageError::BadValue {
                field: "age_limit",
                value: age_limit_secs,
                expected: "seconds in [1e-6, 1e12]",
            });
        }
        let Some(slot) = self.store.slot(id) else { return Err(UsageError::UnknownEvent(id)) };
        self.reweight(slot, |r| r.event.age_limit_secs = age_limit_secs);
        let now = self.now;
        if let Some(record) = self.store.records[slot as usize].as_ref() {
            if record.event.age(now) >= 1.0 {
                self.remove_slot(slot);
            } else {
                self.expiry.insert(id, record.event.t_detect + record.event.age_limit_secs);
            }
        }
        Ok(())
    }

    /// Takes a record's terms out, changes it, and puts its terms back.
    fn reweight(&mut self, slot: u32, change: impl FnOnce(&mut Record)) {
        self.unlink(slot);
        if let Some(record) = self.store.records[slot as usize].as_mut() {
            change(record);
        }
        self.link(slot);
    }

    // Tasks.

    /// Adds a task (not current: value 0) or replaces the match words of an existing one.
    ///
    /// When the task is current, every live event it concerned or now concerns has its task
    /// relevance recomputed at once: those that matched only the old words lose it.
    pub fn define_task(&mut self, name: &str, words: &[&str]) {
        let old_words = self.tasks.index(name).map(|i| self.tasks.get(i).words.clone()).unwrap_or_default();
        let words = words.iter().map(|w| (*w).to_owned()).collect();
        let i = self.tasks.define(name, words);
        if self.tasks.get(i).value > 0.0 {
            let mut affected = old_words;
            affected.extend(self.tasks.get(i).words.iter().cloned());
            self.refresh_task_relevance(&affected);
        }
    }

    /// The task table.
    #[must_use]
    pub fn tasks(&self) -> &[Task] {
        self.tasks.tasks()
    }

    /// Sets a task's value `a_TR` at time `t` (0 stops it). Every live matching event's task
    /// relevance changes at once, and the task counts as having just become current for
    /// habituation.
    ///
    /// # Errors
    /// [`UsageError::UnknownTask`], [`UsageError::BadValue`] for a value that is negative or
    /// not finite, or a time that goes backwards (nothing changes).
    pub fn set_task_value(&mut self, name: &str, value: f64, t: f64) -> Result<(), UsageError> {
        self.check_clock(t)?;
        let Some(i) = self.tasks.index(name) else {
            return Err(UsageError::UnknownTask { name: name.to_owned() });
        };
        if !(value.is_finite() && value >= 0.0) {
            return Err(UsageError::BadValue { field: "value", value, expected: "a task weight >= 0" });
        }
        self.advance_unchecked(t);
        self.tasks.set_value(i, value, t);
        let words = self.tasks.get(i).words.clone();
        self.refresh_task_relevance(&words);
        Ok(())
    }

    /// Recomputes the task weight of every live event carrying one of `words`.
    fn refresh_task_relevance(&mut self, words: &[String]) {
        for slot in self.store.slots_with_words(words) {
            let Some(record) = self.store.records[slot as usize].as_ref() else { continue };
            let a_tr = self.tasks.weight(&record.event);
            if a_tr != record.a_tr {
                self.reweight(slot, |r| r.a_tr = a_tr);
            }
        }
    }

    // Salience and focus.

    /// Salience of one node at the SES's current time, from the incremental accumulators.
    #[must_use]
    pub fn node_salience(&self, node: NodeId) -> f64 {
        self.field.exact(node.index(), self.now) * self.inhibition.factors()[node.index()]
    }

    /// Salience of every node at the SES's current time, from the incremental accumulators
    /// (inhibition of return not applied).
    #[must_use]
    pub fn salience(&self) -> Vec<f64> {
        (0..self.dome.node_count()).map(|k| self.field.exact(k, self.now)).collect()
    }

    /// Incidence, task relevance, habituation and salience per node at the current time,
    /// computed from the live events, for display.
    #[must_use]
    pub fn layers(&self) -> Layers {
        focus::layers(&self.store, &self.spreads, &self.options, self.now)
    }

    /// The focus of attention at the SES's present time ([`Ses::now`]): the node of highest
    /// salience (ties: lowest id) with every contributor's share, `None` when the highest
    /// salience is 0. A read: it changes nothing (move the clock with [`Ses::advance`], or
    /// scan with [`Ses::scan`], which also binds). The search skips blocks of nodes by the
    /// bounds the last scan tightened: reads between scans cost a little more the more
    /// events were registered since.
    #[must_use]
    pub fn focus(&self) -> Option<Focus> {
        let (node, salience) = self.focus_node()?;
        Some(self.focus_at(node, salience))
    }

    /// Where to look: the node and salience [`Ses::focus`] would give, without collecting
    /// its contributors (which costs more than finding the node when many events reach it).
    /// For a head that follows the focus faster than events are bound.
    #[must_use]
    pub fn focus_node(&self) -> Option<(NodeId, f64)> {
        let winner = self.field.winner_read(self.now, self.inhibition.factors(), self.inhibition.on());
        self.winner_node(winner)
    }

    /// The search's winner (a node index and its salience) as a node of the dome.
    fn winner_node(&self, winner: Option<(usize, f64)>) -> Option<(NodeId, f64)> {
        winner.and_then(|(k, salience)| Some((self.dome.node_id(u32::try_from(k).ok()?).ok()?, salience)))
    }

    /// The focus at `node`, found with `salience`, and its contributors.
    fn focus_at(&self, node: NodeId, salience: f64) -> Focus {
        let contributors = focus::contributors(&self.store, &self.spreads, node.index(), self.now, self.options.decay);
        let n = self.dome.node(node);
        Focus { t: self.now, node, az_deg: n.az_deg, el_deg: n.el_deg, salience, contributors }
    }

    // Binding.

    /// One attention scan at time `t`: purge, the focus of attention, spatial binding (the
    /// focus's contributors, less those below `min_share`), temporal binding, the context
    /// evaluator, then the effects of what was bound (age rules, habituation boost).
    ///
    /// # Errors
    /// A time that goes backwards or is not finite (nothing changes).
    pub fn scan(&mut self, t: f64) -> Result<Scan, UsageError> {
        self.check_clock(t)?;
        self.advance_unchecked(t);
        let winner = self.field.winner(self.now, self.inhibition.factors(), self.inhibition.on());
        let focus = self.winner_node(winner).map(|(node, salience)| self.focus_at(node, salience));
        self.inhibition.track(focus.as_ref(), t, &self.dome);
        let Some(focus) = focus else { return Ok(Scan::default()) };
        let binding = binder::bind(&self.store, &focus, &self.binding_options);
        if let Some(binding) = &binding {
            self.apply_binding_effects(binding);
        }
        Ok(Scan { focus: Some(focus), binding })
    }

    /// Whether a binding can change the events it binds under these options (age rules, or
    /// the habit-boost form): when not, an observer need not look at them after a scan.
    #[must_use]
    pub fn bindings_change_events(&self) -> bool {
        !self.binding_options.age_rules.is_empty() || self.options.salience == SalienceForm::HabitBoost
    }

    /// What a binding changes: the age rules whose words the group carries lengthen or
    /// shorten its events' age limits (once per rule and event), and under the habit-boost
    /// form a group of two or more boosts its habitual events (eq 6.3).
    fn apply_binding_effects(&mut self, binding: &Binding) {
        if !self.bindings_change_events() {
            return;
        }
        let rules = self.binding_options.age_rules.clone();
        // `BindingOptions::validate` keeps the rules within the mask's 64 bits.
        for (i, rule) in rules.iter().enumerate() {
            if !binder::rule_matches(&self.store, binding, rule) {
                continue;
            }
            for &id in &binding.events {
                let Some(record) = self.store.record(id) else { continue };
                if record.applied_age_rules & (1 << i) != 0 {
                    continue;
                }
                let new_limit = record.event.age_limit_secs * rule.factor;
                if let Some(r) = self.store.slot(id).and_then(|slot| self.store.records[slot as usize].as_mut()) {
                    r.applied_age_rules |= 1 << i;
                }
                // The event is live; a limit the factor took out of range is refused and
                // counted, and the event keeps its limit.
                self.set_age_limit(id, new_limit).ok();
            }
        }
        if self.options.salience == SalienceForm::HabitBoost && binding.events.len() >= 2 {
            for &id in &binding.events {
                let Some(slot) = self.store.slot(id) else { continue };
                let Some(record) = self.store.records[slot as usize].as_ref() else { continue };
                if record.event.boosted || record.event.habituation_count == 0 || record.event.habituation <= 0.0 {
                    continue;
                }
                let alpha = (1.0 / record.event.habituation).min(MAX_HABIT_BOOST);
                self.reweight(slot, |r| {
                    r.event.boosted = true;
                    r.alpha = alpha;
                });
            }
        }
    }

    // Retrieval.

    fn retrieval(&self) -> Retrieval<'_> {
        Retrieval {
            store: &self.store,
            spreads: &self.spreads,
            dome: &self.dome,
            metric: self.options.metric,
            frequency: self.options.frequency.get(),
            now: self.now,
        }
    }

    /// Live events matching every condition of `query`, in id order. A location query costs
    /// the same however many events the SES holds elsewhere.
    #[must_use]
    pub fn query(&self, query: &Query<'_>) -> Vec<&Event> {
        self.retrieval().query(query)
    }

    /// Ids of the events registered within `rings` rings of the node nearest a direction,
    /// written into `out` (cleared first): the allocation-free location query. Nearest first:
    /// the centre node's events, then ring 1's, and so on; within a ring by node id, within a
    /// node by event id. ([`Ses::query`] with [`Query::near`] gives them in id order.)
    pub fn events_near(&self, az_deg: f64, el_deg: f64, rings: u32, out: &mut Vec<EventId>) {
        self.retrieval().events_near(az_deg, el_deg, rings, out);
    }

    /// Approximate heap bytes held per live event (records, spreads, contributor entries,
    /// indices, schedule), for reporting memory per event.
    #[must_use]
    pub fn memory_per_event_bytes(&self) -> f64 {
        self.store.memory_per_event_bytes(self.expiry.len())
    }
}

mod restore;

#[cfg(test)]
mod tests;
