//! The Sensory Ego-Sphere itself: registration through the pre-filter, storage and retrieval,
//! incremental salience, the focus of attention and event binding.

use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;

use nalgebra::Vector3;
use rustc_hash::FxHashMap;
use ses_dome::{Dome, Metric, NodeId, unit_from_az_el, wrap_az_deg};

use crate::binding::{self, GateInput};
use crate::dd::Dd;
use crate::event::{self, Event, EventId, EventInput, Rejection};
use crate::expiry::{ExpiryWheel, floor_to_i64};
use crate::options::{
    BindingOptions, Decay, HabituationOptions, OneD, OptionError, SalienceForm, SesOptions, TemporalBinder,
};
use crate::prefetch::{prefetch, prefetch_all};
use crate::slots::SlotIndex;
use crate::tasks::{Task, TaskTable};

/// How long, in seconds of SES time, a purge notice waits to be taken (see
/// [`Ses::take_purged`]).
pub const PURGE_NOTICE_SECS: f64 = 60.0;

/// Elevation band along which one-dimensional events spread (spec 5), degrees.
const BAND_EL_DEG: (f64, f64) = (-45.0, 10.0);
/// Rebase an exponential-decay class once its reference time is this many age limits old,
/// long before `exp` could overflow.
const EXP_REBASE_AGES: f64 = 32.0;
/// Largest clock value accepted, seconds (about 31,700 years): keeps every accumulator term
/// finite.
pub const MAX_TIME_SECS: f64 = 1e12;
/// Largest factor by which a habitual co-occurring event's incidence is boosted (eq 6.3's
/// `1 / H`), so that one event cannot overflow the map when `b_H * S` is large.
pub const MAX_HABIT_BOOST: f64 = 1e6;
/// Nodes per block of the focus search's upper bounds.
const BLOCK: usize = 64;
/// A node's linear-decay epoch moves to the present when an event is added there and the
/// epoch is more than this many seconds away (see [`NodeSums::epoch`]): rarely, so that the
/// branch is predicted (at 8 s, on a large dome where a node is touched every few seconds,
/// 28 % of the nodes a registration reached moved, at random: N = 128, 10,000 live events).
const EPOCH_SECS: f64 = 1024.0;
/// Domes with more nodes than this (1 MiB of [`NodeSums`], half a core's L2 cache here) load
/// the lines of a spread's nodes before updating them.
const PREFETCH_NODES: usize = 16_384;
/// Neighbourhood tables larger than this many entries are not precomputed; spreads are then
/// found by breadth-first search per registration.
const MAX_TABLE_ENTRIES: usize = 24_000_000;

/// The focus of attention at one scan.
#[derive(Debug, Clone, PartialEq)]
pub struct Focus {
    /// Time of the scan, seconds.
    pub t: f64,
    /// The winning node.
    pub node: NodeId,
    /// The winning node's azimuth, degrees.
    pub az_deg: f64,
    /// The winning node's elevation, degrees.
    pub el_deg: f64,
    /// The winning node's salience.
    pub salience: f64,
    /// Every event that contributed to the winner, with its share of the salience, in the
    /// order they were gathered: the events registered at the winner, then at nodes further
    /// out (hop by hop, nodes by id), each node's in registration order; then the events with
    /// an explicit spread (one-dimensional bands, and every event on a dome too large for the
    /// spread tables) in registration order. Sorting is left to callers that need an order by
    /// share ([`Focus::sort_by_share`], [`Focus::strongest`]): the scan's binders do not, and
    /// for a focus reached by a few hundred events the sort costs as much as everything else
    /// the focus does.
    pub contributors: Vec<Contributor>,
}

impl Focus {
    /// Puts the contributors in order of share, largest first (equal shares by id).
    pub fn sort_by_share(&mut self) {
        // Each contributor as one integer whose order is the wanted one: the share's total
        // order inverted, then the id. Sorting plain integers is several times faster than
        // sorting structs by a float comparison, and the key decodes exactly.
        let mut keys: Vec<u128> = self
            .contributors
            .iter()
            .map(|c| (u128::from(!total_order_key(c.share)) << 64) | u128::from(c.event.0))
            .collect();
        keys.sort_unstable();
        for (c, key) in self.contributors.iter_mut().zip(keys) {
            *c = Contributor { event: EventId(key as u64), share: from_total_order_key(!((key >> 64) as u64)) };
        }
    }

    /// The contributor with the largest share (equal shares: the lowest id), `None` when there
    /// is none.
    #[must_use]
    pub fn strongest(&self) -> Option<Contributor> {
        self.contributors.iter().copied().min_by_key(|c| (!total_order_key(c.share), c.event.0))
    }
}

/// One event's part in a node's salience.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contributor {
    /// The event.
    pub event: EventId,
    /// Its share of the node's salience, in [0, 1].
    pub share: f64,
}

/// A group of events bound as coming from one source, handed to higher-level processing.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    /// The focus node the group was found at.
    pub node: NodeId,
    /// The bound events, in order of detection time.
    pub events: Vec<EventId>,
    /// Earliest detection time in the group, seconds.
    pub t_first: f64,
    /// Latest detection time in the group, seconds.
    pub t_last: f64,
}

/// What one attention scan found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scan {
    /// The focus of attention, `None` when nothing is salient.
    pub focus: Option<Focus>,
    /// The bound group at the focus, `None` when no focus or nothing bound.
    pub binding: Option<Binding>,
}

/// Per-node layers of the attention network, for display.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layers {
    /// Incidence after decay and habituation, per node.
    pub incidence: Vec<f64>,
    /// Task relevance after habituation, per node.
    pub task_relevance: Vec<f64>,
    /// Incidence-weighted mean habituation `H` of the events reaching each node (1 where none).
    pub habituation: Vec<f64>,
    /// Total salience per node.
    pub salience: Vec<f64>,
}

/// A location for [`Query::near`]: the node nearest a direction plus `rings` rings around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Near {
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// Elevation, degrees.
    pub el_deg: f64,
    /// Rings around the nearest node (0 = the node alone).
    pub rings: u32,
}

/// A cone for [`Query::cone`]: events whose actual direction is within `half_angle_deg` of a
/// direction (one-dimensional events are taken at el = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    /// Azimuth, degrees.
    pub az_deg: f64,
    /// Elevation, degrees.
    pub el_deg: f64,
    /// Half opening angle, degrees.
    pub half_angle_deg: f64,
}

/// A retrieval query (the SES Manager's). Every field set narrows the result.
///
/// # Example
/// ```
/// use ses_core::{Query, Cone};
/// // "Events within 10 deg of this direction in the last 2 s, from these sensors."
/// let q = Query::default()
///     .cone(Cone { az_deg: 20.0, el_deg: 0.0, half_angle_deg: 10.0 })
///     .within_last(2.0)
///     .sensors(&["sound", "visual"]);
/// assert_eq!(q.sensors.len(), 2);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Query<'a> {
    /// Module name.
    pub spm: Option<&'a str>,
    /// Any of these modalities (empty = any).
    pub sensors: Vec<&'a str>,
    /// Identifier.
    pub identifier: Option<&'a str>,
    /// A tag word.
    pub tag: Option<&'a str>,
    /// Registration node.
    pub node: Option<NodeId>,
    /// Location neighbourhood.
    pub near: Option<Near>,
    /// Direction cone.
    pub cone: Option<Cone>,
    /// Earliest detection time, seconds.
    pub t_from: Option<f64>,
    /// Latest detection time, seconds.
    pub t_to: Option<f64>,
    /// Largest age `(now - t_detect) / L_e`.
    pub max_age: Option<f64>,
    /// Detected no longer than this many seconds ago.
    pub last_secs: Option<f64>,
}

impl<'a> Query<'a> {
    /// Events from this SPM.
    #[must_use]
    pub fn spm(mut self, spm: &'a str) -> Self {
        self.spm = Some(spm);
        self
    }
    /// Events from any of these modalities.
    #[must_use]
    pub fn sensors(mut self, sensors: &[&'a str]) -> Self {
        self.sensors = sensors.to_vec();
        self
    }
    /// Events of one modality.
    #[must_use]
    pub fn sensor(mut self, sensor: &'a str) -> Self {
        self.sensors = vec![sensor];
        self
    }
    /// Events with this identifier.
    #[must_use]
    pub fn identifier(mut self, identifier: &'a str) -> Self {
        self.identifier = Some(identifier);
        self
    }
    /// Events carrying this tag.
    #[must_use]
    pub fn tag(mut self, tag: &'a str) -> Self {
        self.tag = Some(tag);
        self
    }
    /// Events registered at this node.
    #[must_use]
    pub fn node(mut self, node: NodeId) -> Self {
        self.node = Some(node);
        self
    }
    /// Events registered within `rings` rings of the node nearest a direction.
    #[must_use]
    pub fn near(mut self, az_deg: f64, el_deg: f64, rings: u32) -> Self {
        self.near = Some(Near { az_deg, el_deg, rings });
        self
    }
    /// Events whose direction lies in a cone.
    #[must_use]
    pub fn cone(mut self, cone: Cone) -> Self {
        self.cone = Some(cone);
        self
    }
    /// Events detected in `[t_from, t_to]`.
    #[must_use]
    pub fn between(mut self, t_from: f64, t_to: f64) -> Self {
        self.t_from = Some(t_from);
        self.t_to = Some(t_to);
        self
    }
    /// Events no older than this age.
    #[must_use]
    pub fn max_age(mut self, age: f64) -> Self {
        self.max_age = Some(age);
        self
    }
    /// Events detected within the last `secs` seconds.
    #[must_use]
    pub fn within_last(mut self, secs: f64) -> Self {
        self.last_secs = Some(secs);
        self
    }
}

/// The nodes an event's spread reaches, with the spatial kernel `g(E) exp(-D^2 / a_I)`.
#[derive(Debug, Clone)]
enum Spread {
    /// The registration node's row of the neighbourhood table, with kernel table `table`
    /// (one per distinct `a_I`): nothing stored per event.
    Table(u16),
    /// Nodes and weights, sorted by node (one-dimensional band events, or domes too large
    /// for a table).
    Explicit(Vec<(u32, f64)>),
}

/// What the attention network reads of an event, kept apart from the event's text fields
/// so that scans and purges touch a few dense cache lines.
#[derive(Debug, Clone, Copy, Default)]
struct Hot {
    id: EventId,
    t_detect: f64,
    age_limit_secs: f64,
    /// Multiplier of incidence: `H`, or `1 / H` once boosted (eq 6.3).
    alpha: f64,
    /// Multiplier of the spread in the constant (task relevance) part.
    beta: f64,
    /// Registration node.
    node: u32,
    /// Kernel table of a table spread; `None` for an explicit spread.
    table: Option<u16>,
}

#[derive(Debug, Clone)]
struct Record {
    event: Event,
    spread: Spread,
    /// Current task weight `a_TR` (max over current matching tasks).
    a_tr: f64,
    boosted: bool,
    /// Multiplier of incidence (mirrored in `Hot`).
    alpha: f64,
    jitter_secs: f64,
    /// Bit i set once age rule i has changed this event's age limit.
    applied_age_rules: u64,
}

/// Terms an event adds to its nodes' accumulators (per unit of kernel weight).
#[derive(Debug, Clone, Copy)]
struct Terms {
    /// Linear decay: `alpha`; the term of `P` at a node with epoch `e` is
    /// `u * (t_detect - e) + alpha` (see [`Terms::v`]).
    alpha: f64,
    /// Linear decay: the detection time.
    t_detect: f64,
    /// Linear decay: `alpha / L`.
    u: f64,
    /// Exponential decay: `alpha * exp((t_detect - t_ref) / L)`.
    w: f64,
    /// Constant part (task relevance).
    beta: f64,
}

impl Terms {
    /// Linear decay: the term of `P` at a node whose epoch is `epoch`,
    /// `alpha * ((t_detect - epoch) / L + 1)`.
    #[inline(always)]
    fn v(&self, epoch: f64) -> f64 {
        self.u * (self.t_detect - epoch) + self.alpha
    }
}

#[derive(Debug, Clone)]
struct ExpClass {
    age_limit_bits: u64,
    age_limit_secs: f64,
    t_ref: f64,
    hi: Vec<f64>,
    lo: Vec<f64>,
    live: usize,
}

/// A node's compensated sums, side by side in one cache line: a registration reads and
/// writes one line per node it reaches. Every term is added with an error-free two-sum, its
/// rounding error kept in `lo`: a term later subtracted with the same bits cancels to within
/// ~1e-32 of the largest sum the node has held, however many events came and went.
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(64))]
struct NodeSums {
    /// Leading parts of the linear decay's `P = sum w alpha ((t_detect - epoch) / L + 1)` and
    /// `Q = sum w alpha / L`, side by side so one packed two-sum updates both; the salience
    /// is `P - (t - epoch) Q + C`.
    pq_hi: [f64; 2],
    /// Trailing parts of `P` and `Q`.
    pq_lo: [f64; 2],
    /// The constant (task relevance) part.
    c: Dd,
    /// Live events whose spread reaches the node.
    reach: u32,
    /// The linear decay's epoch at this node: moved to the present (rewriting `P` as
    /// `P - (t - epoch) Q`) when an event is added and it is more than [`EPOCH_SECS`] away, and
    /// set to the present when the node is left with nothing reaching it. An event live at `t`
    /// was added at most `EPOCH_SECS` after the epoch and detected at most `L` before `t`, so
    /// `t - epoch <= L + EPOCH_SECS`, and its terms in `P` and `(t - epoch) Q` are at most
    /// `1 + (L + EPOCH_SECS) / L` times its incidence instead of growing with the clock. A term
    /// removed after its node's epoch moved is subtracted as recomputed at the new epoch, not
    /// with the bits added, so it leaves up to an ulp of its size (about 2e-13 of its incidence
    /// at `L = 0.5 s`) until the node empties and is reset. Per node, so that no step of the
    /// clock rewrites every node of the dome.
    epoch: f64,
}

impl NodeSums {
    /// Moves the linear-decay epoch to `epoch`, rewriting `P` as `P - (epoch - old) Q`. Rare,
    /// and kept out of the registration loop.
    #[cold]
    #[inline(never)]
    fn move_epoch(&mut self, epoch: f64) {
        let p = self.p().sub(self.q().mul_f64(epoch - self.epoch));
        (self.pq_hi[0], self.pq_lo[0]) = (p.hi, p.lo);
        self.epoch = epoch;
    }

    fn p(&self) -> Dd {
        Dd { hi: self.pq_hi[0], lo: self.pq_lo[0] }
    }

    fn q(&self) -> Dd {
        Dd { hi: self.pq_hi[1], lo: self.pq_lo[1] }
    }
}

/// What the SES keeps per SPM.
#[derive(Debug, Clone, Default)]
struct SpmState {
    /// Its events' ids.
    ids: IdList,
    /// Its last event, as the pre-filter compares the next one with it.
    last: Option<History>,
}

#[derive(Debug, Clone)]
struct History {
    node: NodeId,
    identifier: Option<String>,
    band: i64,
    t_detect: f64,
    t_posted: f64,
    count: u32,
}

/// Ids indexed under one key, appended in id order; dead ids are dropped lazily, a few at
/// each push (see [`IdList::push`]). Readers skip dead ids (and [`GONE_ID`]) by looking the
/// ids up.
#[derive(Debug, Clone, Default)]
struct IdList {
    ids: Vec<EventId>,
    /// Length at which the next compaction starts.
    compact_at: usize,
    /// A compaction under way: `ids[..write]` are the live ids it has kept, `ids[write..read]`
    /// dead ids and [`GONE_ID`], `ids[read..]` the entries it has yet to look at.
    compaction: Option<(usize, usize)>,
}

/// What an [`IdList`] entry moved by its compaction leaves behind: no event has this id.
const GONE_ID: EventId = EventId(u64::MAX);
/// Entries an [`IdList`]'s compaction looks at per push: it catches up with the list's end
/// after a fifteenth as many pushes as there were entries when it started, so it looks at
/// about as many entries as one pass would.
const COMPACTION_STEP: usize = 16;

/// Precomputed spreads: for each node, the nodes within `max_edges` with hops and distance.
#[derive(Debug, Clone)]
struct Neighbourhoods {
    offsets: Vec<u32>,
    nodes: Vec<u32>,
    hops: Vec<u8>,
    dist2_deg2: Vec<f64>,
    /// Kernel weights per distinct `a_I`, aligned with `nodes`.
    kernels: Vec<(u64, Vec<f64>)>,
}

#[derive(Debug, Clone)]
struct InhibitedRegion {
    until: f64,
    nodes: Vec<u32>,
}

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

    records: Vec<Option<Record>>,
    free_slots: Vec<u32>,
    /// The slot of each live event's id.
    slots: SlotIndex,
    live: usize,

    /// Per SPM, its events and its entry in the History table (one lookup a post for both).
    by_spm: FxHashMap<String, SpmState>,
    by_sensor: FxHashMap<String, IdList>,
    by_identifier: FxHashMap<String, IdList>,
    by_tag: FxHashMap<String, IdList>,
    /// Per node, the (id, slot) of every live event registered there, in id order (ids only
    /// grow, and purges are mostly of the oldest, which a deque removes in O(1)).
    by_node: Vec<VecDeque<(EventId, u32)>>,

    hot: Vec<Hot>,
    /// Per node, the events whose explicit spread reaches it (empty until the first such
    /// event), so a node's contributors are found without a scan of every explicit spread.
    explicit_at: Vec<IdList>,
    /// Upper bound on the salience of each block of [`BLOCK`] nodes.
    block_bound: Vec<f64>,
    /// Per-node sums of the linear decay form and of the constant part.
    sums: Vec<NodeSums>,
    exp_classes: Vec<ExpClass>,
    scratch: Vec<f64>,
    /// Reused buffers of the focus search: decay factors of the exponential classes, and the
    /// blocks scanned with their best.
    factors: Vec<f64>,
    scanned: Vec<(usize, f64)>,
    /// Reused buffers of the band spreads of one-dimensional events.
    band_scratch: BandScratch,

    neighbourhoods: Option<Neighbourhoods>,
    expiry: ExpiryWheel,
    tasks: TaskTable,
    rejected: BTreeMap<&'static str, u64>,
    /// Purge notices not yet taken, with their purge times, at most [`PURGE_NOTICE_SECS`] old.
    purged: VecDeque<(f64, EventId)>,
    /// Notices dropped untaken for their age.
    purge_notices_dropped: u64,
    /// Reused buffer of the slots expiring at one clock step.
    expired: Vec<u32>,

    inhibition_factor: Vec<f64>,
    inhibited: Vec<InhibitedRegion>,
    dwell: Option<(NodeId, f64)>,
}

impl Ses {
    /// A new, empty SES with its own dome. A kernel table is built for the SES-wide `a_i` and
    /// for each distinct SPM `a_i` configured (8 bytes a node per node of its spread: 25 MB at
    /// N = 128), so that no first post pays for one.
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
        let neighbourhoods = build_neighbourhoods(&dome, options.max_edges, options.metric);
        // The kernels of the configured widths are built now rather than by the first post
        // that needs each (a table of the whole dome: 48 ms at N = 128); those of
        // azimuth-only events' bands (`a_I / 2`) on first use.
        let widths: Vec<f64> = std::iter::once(options.a_i).chain(options.spm.values().filter_map(|s| s.a_i)).collect();
        let mut ses = Self {
            options,
            binding_options,
            now: f64::NEG_INFINITY,
            next_id: 0,
            records: Vec::new(),
            free_slots: Vec::new(),
            slots: SlotIndex::default(),
            live: 0,
            by_spm: FxHashMap::default(),
            by_sensor: FxHashMap::default(),
            by_identifier: FxHashMap::default(),
            by_tag: FxHashMap::default(),
            by_node: vec![VecDeque::new(); n],
            hot: Vec::new(),
            explicit_at: Vec::new(),
            block_bound: vec![0.0; n.div_ceil(BLOCK)],
            sums: vec![NodeSums::default(); n],
            exp_classes: Vec::new(),
            scratch: vec![0.0; n],
            factors: Vec::new(),
            scanned: Vec::new(),
            band_scratch: BandScratch::default(),
            neighbourhoods,
            expiry: ExpiryWheel::default(),
            tasks: TaskTable::default(),
            rejected: BTreeMap::new(),
            purged: VecDeque::new(),
            purge_notices_dropped: 0,
            expired: Vec::new(),
            inhibition_factor: vec![1.0; n],
            inhibited: Vec::new(),
            dwell: None,
            dome,
        };
        for a_i in widths {
            ses.kernel_table(a_i);
        }
        Ok(ses)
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
        self.live
    }

    /// Refused inputs so far, counted by [`Rejection::kind`].
    #[must_use]
    pub fn rejected(&self) -> &BTreeMap<&'static str, u64> {
        &self.rejected
    }

    fn reject<T>(&mut self, rejection: Rejection) -> Result<T, Rejection> {
        *self.rejected.entry(rejection.kind()).or_insert(0) += 1;
        Err(rejection)
    }

    fn check_clock(&mut self, t: f64) -> Result<(), Rejection> {
        if !t.is_finite() {
            return self.reject(Rejection::NotFinite { field: "t", value: t.to_string() });
        }
        if t.abs() > MAX_TIME_SECS {
            return self.reject(Rejection::OutOfRange { field: "t", value: t, expected: "seconds within +-1e12" });
        }
        if t < self.now {
            let now = self.now;
            return self.reject(Rejection::ClockBackwards { t, now });
        }
        Ok(())
    }

    // ----- registration -------------------------------------------------------------------

    /// Registers an event posted at time `t_posted`: validation, the pre-filter
    /// (habituation), the registration node, the spread of incidence and task relevance, and
    /// storage. Expired events are purged first, as the clock moves to `t_posted`.
    ///
    /// # Errors
    /// A [`Rejection`] (counted; nothing stored changes) for non-finite or out-of-range
    /// fields, an event from the future or already expired, or a clock going backwards.
    pub fn post(&mut self, input: EventInput, t_posted: f64) -> Result<EventId, Rejection> {
        self.check_clock(t_posted)?;
        if let Err(rejection) = event::validate(&input, t_posted) {
            return self.reject(rejection);
        }
        self.advance_unchecked(t_posted);

        let az_deg = wrap_az_deg(input.az_deg);
        let one_d = input.el_deg.is_none();
        let node = self.dome.nearest_az_el(az_deg, input.el_deg.unwrap_or(0.0), self.options.metric);
        let spm_options = self.options.spm.get(&input.spm);
        let a_i = spm_options.and_then(|s| s.a_i).unwrap_or(self.options.a_i);
        let jitter_secs = spm_options.and_then(|s| s.jitter).unwrap_or(self.binding_options.default_jitter);
        let spread = if one_d && self.options.one_d == OneD::Band {
            Spread::Explicit(self.band_kernel(az_deg, a_i / 2.0))
        } else {
            self.point_spread(node, a_i)
        };
        if let Spread::Table(table) = spread {
            self.prefetch_reach(node, table);
        }
        let t_detect = t_posted - input.latency_secs;
        let mut tags = input.tags;
        tags.sort_unstable();
        tags.dedup();
        let id = EventId(self.next_id);
        self.next_id += 1;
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
                az_deg,
                el_deg: input.el_deg,
                range_m: input.range_m,
                verge_deg: input.verge_deg,
                confidence: input.confidence,
                t_detect,
                t_posted,
                age_limit_secs: input.age_limit_secs,
                node,
                attributes: input.attributes,
                source: input.source,
                habituation_count: 0,
                habituation: 1.0,
            },
            spread,
            alpha: 1.0,
            a_tr: 0.0,
            boosted: false,
            jitter_secs,
            applied_age_rules: 0,
        });
        self.slots.push(id, slot);
        let live = &self.slots;
        record.a_tr = self.tasks.weight(&record.event);
        let count = with_entry(&mut self.by_spm, &record.event.spm, |spm| {
            spm.ids.push(id, live);
            prefilter(&mut spm.last, &self.tasks, &self.options.habituation, &record.event)
        });
        let habituation = self.options.habituation.value(count);
        record.event.habituation_count = count;
        record.event.habituation = habituation;
        record.alpha = habituation;
        let (event, spread) = (&record.event, &record.spread);

        self.by_node[node.index()].push_back((id, slot));
        if let Spread::Explicit(entries) = spread {
            if self.explicit_at.is_empty() {
                self.explicit_at.resize_with(self.dome.node_count(), IdList::default);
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
        self.expiry.insert(id, t_detect + event.age_limit_secs);
        self.live += 1;
        self.hot[slot as usize] = Hot {
            id,
            t_detect,
            age_limit_secs: event.age_limit_secs,
            alpha: habituation,
            beta: 0.0,
            node: node.0,
            table: match *spread {
                Spread::Table(table) => Some(table),
                Spread::Explicit(_) => None,
            },
        };
        self.link_contributions(slot);
        Ok(id)
    }

    /// Starts loading what a spread from `node` with kernel `table` will use (each reached
    /// node's sums, the row's weights, the node's event list) on a dome whose sums outgrow
    /// the cache, so that the wait for them overlaps with the rest of the registration
    /// instead of stalling the spread.
    fn prefetch_reach(&self, node: NodeId, table: u16) {
        if self.sums.len() <= PREFETCH_NODES {
            return;
        }
        let Some(hood) = self.neighbourhoods.as_ref() else { return };
        let (Some(&from), Some(&to)) = (hood.offsets.get(node.index()), hood.offsets.get(node.index() + 1)) else {
            return;
        };
        let row = from as usize..to as usize;
        for &k in hood.nodes.get(row.clone()).unwrap_or_default() {
            if let Some(sums) = self.sums.get(k as usize) {
                prefetch(sums);
            }
        }
        if let Some(weights) = hood.kernels.get(usize::from(table)).and_then(|(_, w)| w.get(row)) {
            // A line holds eight weights.
            for w in weights.iter().step_by(8).chain(weights.last()) {
                prefetch(w);
            }
        }
        if let Some(events) = self.by_node.get(node.index()) {
            prefetch(events);
        }
    }

    /// On a dome whose sums outgrow the cache, starts loading what removing the event in
    /// `slot` will use: its spread's sums and weights, its node's event list, and its record
    /// (whose text fields are freed).
    fn prefetch_removal(&self, slot: u32) {
        if self.sums.len() <= PREFETCH_NODES {
            return;
        }
        let Some(hot) = self.hot.get(slot as usize) else { return };
        if let Some(table) = hot.table {
            self.prefetch_reach(NodeId(hot.node), table);
        }
        if let Some(record) = self.records.get(slot as usize) {
            prefetch_all(record);
        }
    }

    fn kernel_weight(&self, hops: u32, dist2_deg2: f64, a_i: f64) -> f64 {
        let g = if hops == 0 || !self.options.edge_factor { 1.0 } else { 1.0 / f64::from(hops) };
        g * (-dist2_deg2 / a_i).exp()
    }

    /// Index of the kernel table for `a_i`, computed on first use.
    fn kernel_table(&mut self, a_i: f64) -> Option<u16> {
        let edge_factor = self.options.edge_factor;
        let hood = self.neighbourhoods.as_mut()?;
        let bits = a_i.to_bits();
        if let Some(i) = hood.kernels.iter().position(|(b, _)| *b == bits) {
            return u16::try_from(i).ok();
        }
        let i = u16::try_from(hood.kernels.len()).ok()?;
        let weights = hood
            .hops
            .iter()
            .zip(&hood.dist2_deg2)
            .map(|(&hops, &d2)| {
                let g = if hops == 0 || !edge_factor { 1.0 } else { 1.0 / f64::from(hops) };
                g * (-d2 / a_i).exp()
            })
            .collect();
        hood.kernels.push((bits, weights));
        Some(i)
    }

    /// Spread of a two-dimensional event from its registration node (eq 4.1, 4.2).
    fn point_spread(&mut self, node: NodeId, a_i: f64) -> Spread {
        match self.kernel_table(a_i) {
            Some(table) => Spread::Table(table),
            None => Spread::Explicit(self.point_kernel(node, a_i)),
        }
    }

    /// The spread of a point event as explicit (node, weight) pairs, sorted by node, for a
    /// dome without a kernel table (too many nodes for one): computed from the ring.
    fn point_kernel(&self, node: NodeId, a_i: f64) -> Vec<(u32, f64)> {
        let metric = self.options.metric;
        let mut out: Vec<(u32, f64)> = self
            .dome
            .ring_neighbourhood(node, self.options.max_edges)
            .iter()
            .map(|r| {
                let d = self.dome.distance_deg(node, r.node, metric);
                (r.node.0, self.kernel_weight(r.hops, d * d, a_i))
            })
            .collect();
        out.sort_unstable_by_key(|e| e.0);
        out
    }

    /// Spread of a one-dimensional event: from every distinct nearest node along the band
    /// at its azimuth, summed per node (a node can be reached from several band nodes).
    fn band_kernel(&mut self, az_deg: f64, a_i: f64) -> Vec<(u32, f64)> {
        let band_nodes = self.band_nodes(az_deg);
        let table = self.kernel_table(a_i);
        // Summed per node in band order, as a stable sort of all the kernels' entries would.
        let mut scratch = std::mem::take(&mut self.band_scratch);
        scratch.weights.resize(self.dome.node_count(), 0.0);
        scratch.seen.resize(self.dome.node_count(), false);
        scratch.touched.clear();
        let mut add = |k: u32, w: f64| {
            let i = k as usize;
            if !scratch.seen[i] {
                scratch.seen[i] = true;
                scratch.touched.push(k);
            }
            scratch.weights[i] += w;
        };
        match (table, self.neighbourhoods.as_ref()) {
            (Some(table), Some(hood)) => {
                let weights = &hood.kernels[usize::from(table)].1;
                for node in band_nodes {
                    let row = hood.offsets[node.index()] as usize..hood.offsets[node.index() + 1] as usize;
                    for (&k, &w) in hood.nodes[row.clone()].iter().zip(&weights[row]) {
                        add(k, w);
                    }
                }
            }
            _ => {
                for node in band_nodes {
                    for (k, w) in self.point_kernel(node, a_i) {
                        add(k, w);
                    }
                }
            }
        }
        scratch.touched.sort_unstable();
        let merged = scratch
            .touched
            .iter()
            .map(|&k| {
                let i = k as usize;
                let w = std::mem::take(&mut scratch.weights[i]);
                scratch.seen[i] = false;
                (k, w)
            })
            .collect();
        self.band_scratch = scratch;
        merged
    }

    /// The distinct nearest nodes at el = -45 + s * step (s = 0, 1, ..., the last clamped to
    /// 10 deg; a step of an eighth of the node spacing) along the meridian at `az_deg`, in
    /// order of elevation. Every sample is looked up: a meridian along one of the dome's
    /// planes of symmetry (az = 0, 180, ...) runs on the boundary between two nodes' cells,
    /// where rounding picks one or the other from sample to sample, and skipping samples
    /// would lose one of them.
    fn band_nodes(&self, az_deg: f64) -> Vec<NodeId> {
        let spacing_deg = 63.434_948_822_922 / f64::from(self.options.frequency);
        let step_deg = spacing_deg / 8.0;
        let steps = ((BAND_EL_DEG.1 - BAND_EL_DEG.0) / step_deg).ceil() as u32;
        // `unit_from_az_el`'s arithmetic, with the azimuth's sine and cosine taken once; each
        // sample's search starts from the last node found, usually the answer or next to it.
        let (sin_az, cos_az) = az_deg.to_radians().sin_cos();
        let mut nodes: Vec<NodeId> = Vec::new();
        for s in 0..=steps {
            let el = (BAND_EL_DEG.0 + f64::from(s) * step_deg).min(BAND_EL_DEG.1);
            let node = match self.options.metric {
                Metric::Sphere => {
                    let (sin_el, cos_el) = el.to_radians().sin_cos();
                    let unit = Vector3::new(cos_el * cos_az, cos_el * sin_az, sin_el);
                    match nodes.last() {
                        Some(&last) => self.dome.nearest_from(last, &unit, Metric::Sphere),
                        None => self.dome.nearest(&unit, Metric::Sphere),
                    }
                }
                Metric::AzEl => self.dome.nearest_az_el(az_deg, el, Metric::AzEl),
            };
            if nodes.last() != Some(&node) && !nodes.contains(&node) {
                nodes.push(node);
            }
        }
        nodes
    }

    fn exp_class_index(&mut self, age_limit_secs: f64, t: f64) -> usize {
        let bits = age_limit_secs.to_bits();
        if let Some(i) = self.exp_classes.iter().position(|c| c.age_limit_bits == bits) {
            return i;
        }
        let n = self.dome.node_count();
        self.exp_classes.push(ExpClass {
            age_limit_bits: bits,
            age_limit_secs,
            t_ref: t,
            hi: vec![0.0; n],
            lo: vec![0.0; n],
            live: 0,
        });
        self.exp_classes.len() - 1
    }

    /// The constant (task relevance) part of an event's salience per unit of kernel weight:
    /// `a_TR * H` in the paper's form, `a_TR` in the forms where habituation spares it.
    fn task_term(&self, record: &Record) -> f64 {
        match self.options.salience {
            SalienceForm::Paper => record.a_tr * record.event.habituation,
            SalienceForm::TrImmune | SalienceForm::HabitBoost => record.a_tr,
        }
    }

    /// The terms of an event as last linked, from its hot fields alone.
    fn terms(&self, hot: &Hot) -> Terms {
        let l = hot.age_limit_secs;
        match self.options.decay {
            Decay::Linear => {
                Terms { alpha: hot.alpha, t_detect: hot.t_detect, u: hot.alpha / l, w: 0.0, beta: hot.beta }
            }
            Decay::Exponential => {
                let bits = l.to_bits();
                let t_ref =
                    self.exp_classes.iter().find(|c| c.age_limit_bits == bits).map_or(hot.t_detect, |c| c.t_ref);
                let w = hot.alpha * ((hot.t_detect - t_ref) / l).exp();
                Terms { alpha: 0.0, t_detect: 0.0, u: 0.0, w, beta: hot.beta }
            }
        }
    }

    /// Adds (`sign = 1`) or removes (`sign = -1`) a record's terms at every node it reaches;
    /// nodes left with nothing reaching them are reset to an exact zero, so no rounding
    /// residue outlives the events that caused it. Adding first copies what the terms depend
    /// on into the record's hot fields; removing reads those alone (and the record only for
    /// an explicit spread), so a purge does not load the record's text fields to do it.
    fn apply_terms(&mut self, slot: u32, sign: f64) {
        if sign > 0.0 {
            let Some(record) = self.records[slot as usize].as_ref() else { return };
            let beta = self.task_term(record);
            let hot = &mut self.hot[slot as usize];
            hot.alpha = record.alpha;
            hot.beta = beta;
            hot.t_detect = record.event.t_detect;
            hot.age_limit_secs = record.event.age_limit_secs;
        }
        let hot = self.hot[slot as usize];
        let terms = self.terms(&hot);
        let class = match self.options.decay {
            Decay::Exponential => {
                let bits = hot.age_limit_secs.to_bits();
                let class = self.exp_classes.iter().position(|c| c.age_limit_bits == bits);
                if class.is_none() {
                    return; // never linked: no class, nothing to add or take away
                }
                class
            }
            Decay::Linear => None,
        };
        // Borrowed field by field, so that the loop keeps every array at hand instead of
        // reloading it through `self` after each store.
        let Self { records, neighbourhoods, sums, exp_classes, block_bound, factors, now, .. } = self;
        let pairs = match (hot.table, neighbourhoods.as_ref()) {
            (Some(table), Some(hood)) => table_reach(hood, table, hot.node),
            (Some(_), None) => return,
            (None, _) => match records[slot as usize].as_ref() {
                Some(record) => reach(None, &record.spread, hot.node),
                None => return,
            },
        };
        // The exponential classes' decay factors now, for the new bounds.
        factors.clear();
        factors.extend(exp_classes.iter().map(|c| (-(*now - c.t_ref) / c.age_limit_secs).exp()));
        let mut accumulators = Accumulators { sums, block_bound, exp_classes, factors, now: *now, class, terms };
        // On a dome whose sums outgrow the cache, a first pass loads every node's line, so
        // that their misses overlap instead of each waiting behind the arithmetic of the
        // nodes before it (10 % of a registration at N = 128; at N = 14 the lines are in
        // the cache and the pass would only cost). A registration with a table spread has
        // prefetched them already (`prefetch_reach`).
        if accumulators.sums.len() > PREFETCH_NODES && (sign < 0.0 || hot.table.is_none()) {
            let mut reach = 0_u32;
            for (k, _) in pairs.clone() {
                reach |= accumulators.sums.get(k).map_or(0, |n| n.reach);
            }
            std::hint::black_box(reach);
        }
        match pairs {
            Reach::Table(pairs) => accumulators.each(pairs.map(|(&k, &w)| (k as usize, w)), sign),
            Reach::Explicit(pairs) => accumulators.each(pairs.map(|&(k, w)| (k as usize, w)), sign),
        }
    }

    /// Adds a stored record's terms to the accumulators.
    fn link_contributions(&mut self, slot: u32) {
        if self.options.decay == Decay::Exponential {
            let (l, t_detect) = {
                let Some(r) = self.records[slot as usize].as_ref() else { return };
                (r.event.age_limit_secs, r.event.t_detect)
            };
            let c = self.exp_class_index(l, t_detect);
            self.exp_classes[c].live += 1;
            self.maybe_rebase(c, t_detect.max(self.now));
        }
        self.apply_terms(slot, 1.0);
    }

    /// Takes a record's terms out of the accumulators.
    fn unlink_contributions(&mut self, slot: u32) {
        self.apply_terms(slot, -1.0);
        if self.options.decay == Decay::Exponential {
            let bits = self.hot[slot as usize].age_limit_secs.to_bits();
            if let Some(c) = self.exp_classes.iter().position(|c| c.age_limit_bits == bits) {
                self.exp_classes[c].live -= 1;
                if self.exp_classes[c].live == 0 {
                    self.exp_classes.swap_remove(c);
                }
            }
        }
    }

    /// Moves an exponential class's reference time forward before `exp` can overflow.
    fn maybe_rebase(&mut self, c: usize, t: f64) {
        let class = &mut self.exp_classes[c];
        let ages = (t - class.t_ref) / class.age_limit_secs;
        if ages <= EXP_REBASE_AGES {
            return;
        }
        let factor = (-(t - class.t_ref) / class.age_limit_secs).exp();
        for k in 0..class.hi.len() {
            let s = Dd { hi: class.hi[k], lo: class.lo[k] }.mul_f64(factor).normalized();
            class.hi[k] = s.hi;
            class.lo[k] = s.lo;
        }
        class.t_ref = t;
    }

    // ----- time and decay -----------------------------------------------------------------

    /// Moves the clock to `t` and purges every event whose age has reached 1, with all the
    /// salience it contributed; inhibited regions whose time is up are released.
    ///
    /// # Errors
    /// [`Rejection::ClockBackwards`] or [`Rejection::NotFinite`] (counted; nothing changes).
    pub fn advance(&mut self, t: f64) -> Result<(), Rejection> {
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
        let hot = &self.hot;
        let slots = &self.slots;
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
        expired.sort_unstable_by_key(|&slot| self.hot[slot as usize].id);
        for (i, &slot) in expired.iter().enumerate() {
            // The next removal's lines load while this one runs.
            if let Some(&next) = expired.get(i + 1) {
                self.prefetch_removal(next);
            }
            self.remove_slot(slot);
        }
        self.expired = expired;
        // And the removal after those, which the next advance will likely make.
        if let Some(slot) = self.expiry.next_due().and_then(|id| self.slot(id)) {
            self.prefetch_removal(slot);
        }
        if self.options.decay == Decay::Exponential {
            for c in 0..self.exp_classes.len() {
                self.maybe_rebase(c, t);
            }
        }
        self.expire_inhibition(t);
    }

    fn remove_slot(&mut self, slot: u32) {
        // A slot can come up twice in one step (an event whose age limit was shortened is
        // scheduled at both times); its terms must come out once.
        if self.records[slot as usize].is_none() {
            return;
        }
        self.unlink_contributions(slot);
        let Some(record) = self.records[slot as usize].take() else { return };
        let id = record.event.id;
        let node = record.event.node.index();
        let list = &mut self.by_node[node];
        // Purges are mostly of a node's oldest event.
        if list.front().is_some_and(|e| e.0 == id) {
            list.pop_front();
        } else if let Ok(pos) = list.binary_search_by_key(&id, |e| e.0) {
            list.remove(pos);
        }
        self.slots.remove(id);
        self.free_slots.push(slot);
        self.live -= 1;
        self.note_purge(id);
    }

    /// Ids purged since the last call, in purge order (by id within one clock step).
    ///
    /// Notices wait at most [`PURGE_NOTICE_SECS`] of SES time: a caller that takes them at
    /// least that often (the simulation runner takes them every step) sees every purge, and
    /// one that never takes them holds a minute's worth, not one per event ever purged.
    /// Older notices are dropped and counted in [`Ses::purge_notices_dropped`].
    pub fn take_purged(&mut self) -> Vec<EventId> {
        self.purged.drain(..).map(|(_, id)| id).collect()
    }

    /// Purge notices dropped because nobody took them within [`PURGE_NOTICE_SECS`].
    #[must_use]
    pub fn purge_notices_dropped(&self) -> u64 {
        self.purge_notices_dropped
    }

    fn note_purge(&mut self, id: EventId) {
        let t = self.now;
        while self.purged.front().is_some_and(|&(at, _)| at < t - PURGE_NOTICE_SECS) {
            self.purged.pop_front();
            self.purge_notices_dropped += 1;
        }
        self.purged.push_back((t, id));
    }

    fn slot(&self, id: EventId) -> Option<u32> {
        self.slots.get(id)
    }

    fn record(&self, id: EventId) -> Option<&Record> {
        self.records.get(self.slot(id)? as usize)?.as_ref()
    }

    /// A live event.
    #[must_use]
    pub fn event(&self, id: EventId) -> Option<&Event> {
        self.record(id).map(|r| &r.event)
    }

    /// All live events in id order.
    pub fn events(&self) -> impl Iterator<Item = &Event> + '_ {
        self.slots.iter().filter_map(|s| self.records[s as usize].as_ref().map(|r| &r.event))
    }

    /// Changes a live event's age limit (binding rules use this), moving its decay and its
    /// expiry; an event whose age reaches 1 under the new limit is purged now.
    ///
    /// # Errors
    /// [`Rejection::UnknownEvent`] or [`Rejection::OutOfRange`] for a limit that is not
    /// positive and finite.
    pub fn set_age_limit(&mut self, id: EventId, age_limit_secs: f64) -> Result<(), Rejection> {
        if !(event::MIN_AGE_LIMIT_SECS..=event::MAX_AGE_LIMIT_SECS).contains(&age_limit_secs) {
            return self.reject(Rejection::OutOfRange {
                field: "age_limit",
                value: age_limit_secs,
                expected: "seconds in [1e-6, 1e12]",
            });
        }
        let Some(slot) = self.slot(id) else { return self.reject(Rejection::UnknownEvent(id)) };
        self.reweight(slot, |r| r.event.age_limit_secs = age_limit_secs);
        let now = self.now;
        if let Some(record) = self.records[slot as usize].as_ref() {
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
        self.unlink_contributions(slot);
        if let Some(record) = self.records[slot as usize].as_mut() {
            change(record);
        }
        self.link_contributions(slot);
    }

    // ----- tasks --------------------------------------------------------------------------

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
    /// [`Rejection::UnknownTask`], a value that is negative or not finite, or a clock going
    /// backwards (all counted; nothing changes).
    pub fn set_task_value(&mut self, name: &str, value: f64, t: f64) -> Result<(), Rejection> {
        self.check_clock(t)?;
        let Some(i) = self.tasks.index(name) else {
            return self.reject(Rejection::UnknownTask { name: name.to_owned() });
        };
        if !(value.is_finite() && value >= 0.0) {
            return self.reject(Rejection::OutOfRange { field: "value", value, expected: "a task weight >= 0" });
        }
        self.advance_unchecked(t);
        self.tasks.set_value(i, value, t);
        let words = self.tasks.get(i).words.clone();
        self.refresh_task_relevance(&words);
        Ok(())
    }

    /// Recomputes the task weight of every live event carrying one of `words`.
    fn refresh_task_relevance(&mut self, words: &[String]) {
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
        for slot in slots {
            let Some(record) = self.records[slot as usize].as_ref() else { continue };
            let a_tr = self.tasks.weight(&record.event);
            if a_tr != record.a_tr {
                self.reweight(slot, |r| r.a_tr = a_tr);
            }
        }
    }

    // ----- salience and focus -------------------------------------------------------------

    /// Exact incremental salience of node `k` at the current time.
    fn exact_salience(&self, k: usize) -> f64 {
        let node = &self.sums[k];
        if node.reach == 0 {
            return 0.0;
        }
        let t = self.now;
        let mut s = node.c;
        match self.options.decay {
            Decay::Linear => {
                s = s.add(node.p()).sub(node.q().mul_f64(t - node.epoch));
            }
            Decay::Exponential => {
                for class in &self.exp_classes {
                    let f = (-(t - class.t_ref) / class.age_limit_secs).exp();
                    s = s.add(Dd { hi: class.hi[k], lo: class.lo[k] }.mul_f64(f));
                }
            }
        }
        s.value().max(0.0)
    }

    /// Salience of one node at the SES's current time, from the incremental accumulators.
    #[must_use]
    pub fn node_salience(&self, node: NodeId) -> f64 {
        self.exact_salience(node.index()) * self.inhibition_factor[node.index()]
    }

    /// Salience of every node at the SES's current time, from the incremental accumulators
    /// (inhibition of return not applied).
    #[must_use]
    pub fn salience(&self) -> Vec<f64> {
        (0..self.dome.node_count()).map(|k| self.exact_salience(k)).collect()
    }

    /// Reference implementation of [`Ses::salience`]: recomputes every node from every live
    /// event, with none of the incremental machinery.
    #[must_use]
    pub fn salience_from_scratch(&self) -> Vec<f64> {
        self.layers().salience
    }

    /// Incidence, task relevance, habituation and salience per node at the current time,
    /// computed from the live events.
    #[must_use]
    pub fn layers(&self) -> Layers {
        let n = self.dome.node_count();
        let t = self.now;
        let mut layers = Layers {
            incidence: vec![0.0; n],
            task_relevance: vec![0.0; n],
            habituation: vec![0.0; n],
            salience: vec![0.0; n],
        };
        let mut weight_sum = vec![0.0; n];
        for record in self.records.iter().flatten() {
            let decay = self.options.decay.factor(record.event.age(t));
            let beta = self.task_term(record);
            for (k, weight) in reach(self.neighbourhoods.as_ref(), &record.spread, record.event.node.0) {
                layers.incidence[k] += weight * record.alpha * decay;
                layers.task_relevance[k] += weight * beta;
                layers.salience[k] += weight * (record.alpha * decay + beta);
                layers.habituation[k] += weight * decay * record.event.habituation;
                weight_sum[k] += weight * decay;
            }
        }
        for (h, &w) in layers.habituation.iter_mut().zip(&weight_sum) {
            *h = if w > 0.0 { *h / w } else { 1.0 };
        }
        layers
    }

    /// The node of highest salience at time `t` (ties: lowest id), after purging what has
    /// expired by then; `None` when the highest salience is 0.
    ///
    /// # Errors
    /// A clock going backwards or a non-finite time (counted).
    pub fn focus(&mut self, t: f64) -> Result<Option<Focus>, Rejection> {
        let Some((node, salience)) = self.focus_node(t)? else { return Ok(None) };
        let k = node.index();
        let contributors = self.contributors_of(k);
        let n = self.dome.node(node);
        Ok(Some(Focus { t, node, az_deg: n.az_deg, el_deg: n.el_deg, salience, contributors }))
    }

    /// Where to look: the node and salience [`Ses::focus`] would give at time `t`, without
    /// collecting its contributors (which costs more than finding the node when many events
    /// reach it). For a head that follows the focus faster than events are bound.
    ///
    /// # Errors
    /// A clock going backwards or a non-finite time (counted).
    pub fn focus_node(&mut self, t: f64) -> Result<Option<(NodeId, f64)>, Rejection> {
        self.check_clock(t)?;
        self.advance_unchecked(t);
        Ok(self.winner().map(|(k, salience)| (NodeId(k as u32), salience)))
    }

    /// Finds the winning node. Nodes come in blocks of [`BLOCK`], each with an upper bound
    /// on its salience: its present salience when last scanned or registered into (salience
    /// only falls in between, and every registration raises the bound). Blocks whose bound is below
    /// the best salience found so far are skipped; the others are scanned through the `f64`
    /// leading parts, and every node within the scan's error bound of the best is evaluated
    /// exactly in double-double.
    fn winner(&mut self) -> Option<(usize, f64)> {
        let t = self.now;
        let n = self.dome.node_count();
        let blocks = self.block_bound.len();
        // Start from the block with the highest bound: its best usually prunes the rest.
        let mut first = 0;
        for b in 0..blocks {
            if self.block_bound[b] > self.block_bound[first] {
                first = b;
            }
        }
        let mut factors = std::mem::take(&mut self.factors);
        factors.clear();
        if self.options.decay == Decay::Exponential {
            factors.extend(self.exp_classes.iter().map(|c| (-(t - c.t_ref) / c.age_limit_secs).exp()));
        }
        let mut best = f64::NEG_INFINITY;
        let mut magnitude = 0.0_f64;
        // Scanned blocks with their best.
        let mut scanned = std::mem::take(&mut self.scanned);
        scanned.clear();
        for b in std::iter::once(first).chain((0..blocks).filter(|&b| b != first)) {
            if self.block_bound[b] <= 0.0 || self.block_bound[b] < best * (1.0 - 1e-9) {
                continue;
            }
            let range = b * BLOCK..((b + 1) * BLOCK).min(n);
            let (block_best, block_magnitude, bound) = self.scan_block(range, t, &factors);
            self.block_bound[b] = bound;
            best = best.max(block_best);
            magnitude = magnitude.max(block_magnitude);
            scanned.push((b, block_best));
        }
        // The leading parts differ from the exact sums by at most a few ulps of the largest
        // term; every node that close to the best is a candidate and is evaluated exactly.
        let tolerance = 16.0 * f64::EPSILON * magnitude.max(best.abs());
        let threshold = best - tolerance;
        let mut winner: Option<(usize, f64)> = None;
        scanned.sort_unstable_by_key(|&(b, _)| b);
        for &(b, block_best) in &scanned {
            if block_best < threshold {
                continue;
            }
            for k in b * BLOCK..((b + 1) * BLOCK).min(n) {
                if self.scratch[k] < threshold || self.sums[k].reach == 0 {
                    continue;
                }
                let s = self.exact_salience(k) * self.inhibition_factor[k];
                if winner.is_none_or(|(_, w)| s > w) {
                    winner = Some((k, s));
                }
            }
        }
        self.factors = factors;
        self.scanned = scanned;
        winner.filter(|&(_, s)| s > 0.0)
    }

    /// Approximate salience of the nodes in `range` into `scratch`; returns the block's best,
    /// a bound on the magnitude of its terms, and its new upper bound.
    fn scan_block(&mut self, range: std::ops::Range<usize>, t: f64, factors: &[f64]) -> (f64, f64, f64) {
        let scratch = &mut self.scratch[range.clone()];
        let sums = &self.sums[range.clone()];
        let (magnitude, bound) = match self.options.decay {
            Decay::Linear => {
                // The largest magnitude of a node's terms in the block (the trailing parts,
                // dropped here, are below an ulp of each).
                let mut magnitude = 0.0_f64;
                for (s, node) in scratch.iter_mut().zip(sums) {
                    let [p, q] = node.pq_hi;
                    let decayed = (t - node.epoch) * q;
                    *s = p - decayed + node.c.hi;
                    let m = p.abs() + decayed.abs() + node.c.hi.abs();
                    magnitude = if m > magnitude { m } else { magnitude };
                }
                // Salience only falls while nothing is registered (`Q >= 0`), and every
                // registration raises the bound again, so the block's present best, within
                // the leading parts' error, bounds it from now on.
                let bound = (max_lanes(scratch) + 16.0 * f64::EPSILON * magnitude).max(0.0);
                (magnitude, bound)
            }
            Decay::Exponential => {
                for (s, node) in scratch.iter_mut().zip(sums) {
                    *s = node.c.hi;
                }
                for (class, f) in self.exp_classes.iter().zip(factors) {
                    for (s, r) in scratch.iter_mut().zip(&class.hi[range.clone()]) {
                        *s += r * f;
                    }
                }
                // Exponential terms only shrink, so the present best bounds the block too.
                let best = max_lanes(scratch);
                (best.abs() * (1.0 + 1e-6), best.max(0.0))
            }
        };
        if self.options.inhibition.on {
            for (s, f) in scratch.iter_mut().zip(&self.inhibition_factor[range]) {
                *s *= f;
            }
        }
        let bound = bound * (1.0 + 1e-9) + f64::MIN_POSITIVE;
        (max_lanes(scratch), magnitude, bound)
    }

    /// Every live event whose spread reaches node `k`, with its share of the node's salience
    /// (without inhibition of return, which scales the whole node). Table
    /// spreads are symmetric (hops and distances are), so the events reaching `k` are those
    /// registered within `max_edges` of it, and the weight of `j -> k` is that of `k -> j`.
    fn contributors_of(&self, k: usize) -> Vec<Contributor> {
        let t = self.now;
        let explicit = self.explicit_at.get(k).map_or(&[][..], |list| &list.ids);
        // At most every event registered in the neighbourhood, and every explicit one listed.
        let capacity = self.neighbourhoods.as_ref().map_or(0, |hood| {
            (hood.offsets[k]..hood.offsets[k + 1]).map(|i| self.by_node[hood.nodes[i as usize] as usize].len()).sum()
        });
        let mut contributors = Vec::with_capacity(capacity + explicit.len());
        let decay = self.options.decay;
        // A plain closure of copies: one capturing `self` and the list kept its values on the
        // stack between contributors (5-10% slower).
        let share = |hot: &Hot, weight: f64| {
            let factor = decay.factor(event::age(t, hot.t_detect, hot.age_limit_secs));
            weight * (hot.alpha * factor + hot.beta)
        };
        if let Some(hood) = &self.neighbourhoods {
            let (start, end) = (hood.offsets[k] as usize, hood.offsets[k + 1] as usize);
            for i in start..end {
                for &(_, slot) in &self.by_node[hood.nodes[i] as usize] {
                    let hot = &self.hot[slot as usize];
                    if let Some(table) = hot.table {
                        let weight = hood.kernels[usize::from(table)].1[i];
                        contributors.push(Contributor { event: hot.id, share: share(hot, weight) });
                    }
                }
            }
        }
        for slot in explicit.iter().filter_map(|&id| self.slots.get(id)) {
            if let Some(Spread::Explicit(entries)) = self.records[slot as usize].as_ref().map(|r| &r.spread)
                && let Ok(i) = entries.binary_search_by_key(&(k as u32), |e| e.0)
            {
                let hot = &self.hot[slot as usize];
                contributors.push(Contributor { event: hot.id, share: share(hot, entries[i].1) });
            }
        }
        // Each part over the sum of the parts (the node's salience to within rounding), so the
        // shares add up to 1 to within rounding and a lone contributor's is exactly 1.
        let total: f64 = contributors.iter().map(|c| c.share).sum();
        for c in &mut contributors {
            c.share = if total > 0.0 { c.share / total } else { 0.0 };
        }
        contributors
    }

    fn expire_inhibition(&mut self, t: f64) {
        if !self.options.inhibition.on || self.inhibited.is_empty() {
            return;
        }
        let before = self.inhibited.len();
        self.inhibited.retain(|r| r.until > t);
        if self.inhibited.len() != before {
            self.inhibition_factor.iter_mut().for_each(|f| *f = 1.0);
            let factor = 1.0 - self.options.inhibition.strength;
            for region in &self.inhibited {
                for &k in &region.nodes {
                    self.inhibition_factor[k as usize] = factor;
                }
            }
        }
    }

    fn track_dwell(&mut self, focus: Option<&Focus>, t: f64) {
        if !self.options.inhibition.on {
            return;
        }
        let Some(focus) = focus else {
            self.dwell = None;
            return;
        };
        match self.dwell {
            Some((node, since)) if node == focus.node => {
                if t - since >= self.options.inhibition.dwell {
                    let nodes: Vec<u32> = self
                        .dome
                        .ring_neighbourhood(node, self.options.inhibition.radius_edges)
                        .iter()
                        .map(|r| r.node.0)
                        .collect();
                    let factor = 1.0 - self.options.inhibition.strength;
                    for &k in &nodes {
                        self.inhibition_factor[k as usize] = factor;
                    }
                    self.inhibited.push(InhibitedRegion { until: t + self.options.inhibition.duration, nodes });
                    self.dwell = None;
                }
            }
            _ => self.dwell = Some((focus.node, t)),
        }
    }

    // ----- binding ------------------------------------------------------------------------

    /// One attention scan at time `t`: purge, the focus of attention, spatial binding (the
    /// focus's contributors, less those below `min_share`), temporal binding, the context
    /// evaluator, then the effects of what was bound (age rules, habituation boost).
    ///
    /// # Errors
    /// A clock going backwards or a non-finite time (counted).
    pub fn scan(&mut self, t: f64) -> Result<Scan, Rejection> {
        let focus = self.focus(t)?;
        self.track_dwell(focus.as_ref(), t);
        let Some(focus) = focus else { return Ok(Scan::default()) };
        let binding = self.bind(&focus);
        if let Some(binding) = &binding {
            self.apply_binding_effects(binding);
        }
        Ok(Scan { focus: Some(focus), binding })
    }

    fn bind(&self, focus: &Focus) -> Option<Binding> {
        let options = &self.binding_options;
        let spatial: Vec<(&Record, f64)> = focus
            .contributors
            .iter()
            .filter(|c| c.share >= options.min_share)
            .filter_map(|c| self.record(c.event).map(|r| (r, c.share)))
            .collect();
        let chosen: Vec<usize> = match options.temporal {
            TemporalBinder::Dissertation => {
                let ts: Vec<f64> = spatial.iter().map(|(r, _)| r.event.t_detect).collect();
                binding::dissertation(&ts, options.t_b)
            }
            TemporalBinder::Gated => {
                let inputs: Vec<GateInput> = spatial
                    .iter()
                    .map(|(r, share)| GateInput {
                        t_detect: r.event.t_detect,
                        jitter_secs: r.jitter_secs,
                        share: *share,
                    })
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

    fn apply_binding_effects(&mut self, binding: &Binding) {
        let rules = self.binding_options.age_rules.clone();
        // `BindingOptions::validate` keeps the rules within the mask's 64 bits.
        for (i, rule) in rules.iter().enumerate() {
            let matches = rule.when.iter().all(|word| {
                binding
                    .events
                    .iter()
                    .filter_map(|&id| self.record(id))
                    .any(|r| if word == "task" { r.a_tr > 0.0 } else { r.event.has_word(word) })
            });
            if !matches {
                continue;
            }
            for &id in &binding.events {
                let Some(record) = self.record(id) else { continue };
                if record.applied_age_rules & (1 << i) != 0 {
                    continue;
                }
                let new_limit = record.event.age_limit_secs * rule.factor;
                if let Some(r) = self.slot(id).and_then(|slot| self.records[slot as usize].as_mut()) {
                    r.applied_age_rules |= 1 << i;
                }
                // Cannot fail: the event is live and the limit positive and finite.
                let _ = self.set_age_limit(id, new_limit);
            }
        }
        if self.options.salience == SalienceForm::HabitBoost && binding.events.len() >= 2 {
            for &id in &binding.events {
                let Some(slot) = self.slot(id) else { continue };
                let Some(record) = self.records[slot as usize].as_ref() else { continue };
                if record.boosted || record.event.habituation_count == 0 || record.event.habituation <= 0.0 {
                    continue;
                }
                let alpha = (1.0 / record.event.habituation).min(MAX_HABIT_BOOST);
                self.reweight(slot, |r| {
                    r.boosted = true;
                    r.alpha = alpha;
                });
            }
        }
    }

    // ----- retrieval ----------------------------------------------------------------------

    /// Live events matching every condition of `query`, in id order. A location query costs
    /// the same however many events the SES holds elsewhere.
    #[must_use]
    pub fn query(&self, query: &Query<'_>) -> Vec<&Event> {
        let mut out: Vec<&Event> = Vec::new();
        self.query_with(query, |e| out.push(e));
        out.sort_unstable_by_key(|e| e.id);
        out
    }

    /// Ids of the events registered within `rings` rings of the node nearest a direction,
    /// written into `out` (cleared first): the allocation-free location query. Nearest first:
    /// the centre node's events, then ring 1's, and so on; within a ring by node id, within a
    /// node by event id. ([`Ses::query`] with [`Query::near`] gives them in id order.)
    pub fn events_near(&self, az_deg: f64, el_deg: f64, rings: u32, out: &mut Vec<EventId>) {
        out.clear();
        let centre = self.dome.nearest_az_el(az_deg, el_deg, self.options.metric);
        self.for_each_ring_node(centre, rings, |k| {
            let (front, back) = self.by_node[k].as_slices();
            out.extend(front.iter().map(|e| e.0));
            out.extend(back.iter().map(|e| e.0));
        });
    }

    fn for_each_ring_node(&self, centre: NodeId, rings: u32, mut f: impl FnMut(usize)) {
        if let Some(hood) = &self.neighbourhoods
            && rings <= self.options.max_edges
        {
            let start = hood.offsets[centre.index()] as usize;
            let end = hood.offsets[centre.index() + 1] as usize;
            for i in start..end {
                if u32::from(hood.hops[i]) > rings {
                    break;
                }
                f(hood.nodes[i] as usize);
            }
            return;
        }
        for r in self.dome.ring_neighbourhood(centre, rings) {
            f(r.node.index());
        }
    }

    fn query_with<'s>(&'s self, q: &Query<'_>, mut emit: impl FnMut(&'s Event)) {
        let t = self.now;
        let cone_unit = q.cone.map(|c| (unit_from_az_el(c.az_deg, c.el_deg), c.half_angle_deg.to_radians().cos()));
        let accept = |e: &Event| -> bool {
            q.spm.is_none_or(|s| e.spm == s)
                && (q.sensors.is_empty() || q.sensors.contains(&e.sensor.as_str()))
                && q.identifier.is_none_or(|i| e.identifier.as_deref() == Some(i))
                && q.tag.is_none_or(|w| e.tags.binary_search_by(|t| t.as_str().cmp(w)).is_ok())
                && q.node.is_none_or(|n| e.node == n)
                && q.t_from.is_none_or(|a| e.t_detect >= a)
                && q.t_to.is_none_or(|b| e.t_detect <= b)
                && q.max_age.is_none_or(|a| e.age(t) <= a)
                && q.last_secs.is_none_or(|s| t - e.t_detect <= s)
                && cone_unit.is_none_or(|(axis, cos_half)| {
                    unit_from_az_el(e.az_deg, e.el_deg.unwrap_or(0.0)).dot(&axis) >= cos_half
                })
        };
        let mut by_slot = |slot: u32| {
            if let Some(r) = self.records[slot as usize].as_ref()
                && accept(&r.event)
            {
                emit(&r.event);
            }
        };
        if let Some(near) = q.near {
            let centre = self.dome.nearest_az_el(near.az_deg, near.el_deg, self.options.metric);
            self.for_each_ring_node(centre, near.rings, |k| self.by_node[k].iter().for_each(|&(_, s)| by_slot(s)));
            return;
        }
        if let Some(node) = q.node {
            if let Some(list) = self.by_node.get(node.index()) {
                list.iter().for_each(|&(_, s)| by_slot(s));
            }
            return;
        }
        if let Some(cone) = q.cone
            && cone.half_angle_deg.is_finite()
            && cone.half_angle_deg < 60.0
        {
            // Nodes whose cells can hold a direction inside the cone: those within the cone's
            // angle plus one edge of its axis, found ring by ring.
            let centre = self.dome.nearest_az_el(cone.az_deg, cone.el_deg, Metric::Sphere);
            let edge_deg = 63.434_948_822_922 / f64::from(self.options.frequency) / 1.6;
            let rings = ((cone.half_angle_deg.max(0.0) / edge_deg).ceil() as u32).saturating_add(2);
            for r in self.dome.ring_neighbourhood(centre, rings) {
                self.by_node[r.node.index()].iter().for_each(|&(_, s)| by_slot(s));
            }
            return;
        }
        let list = q
            .identifier
            .and_then(|i| self.by_identifier.get(i))
            .or_else(|| q.spm.and_then(|s| self.by_spm.get(s)).map(|spm| &spm.ids))
            .or_else(|| q.tag.and_then(|w| self.by_tag.get(w)));
        if let Some(list) = list {
            for &id in &list.ids {
                if let Some(slot) = self.slot(id) {
                    by_slot(slot);
                }
            }
            return;
        }
        if q.identifier.is_some() || q.spm.is_some() || q.tag.is_some() {
            return;
        }
        for slot in self.slots.iter() {
            by_slot(slot);
        }
    }

    /// Approximate heap bytes held per live event (records, spreads, contributor entries,
    /// indices, schedule), for reporting memory per event.
    #[must_use]
    pub fn memory_per_event_bytes(&self) -> f64 {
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
        bytes += self.expiry.len() * std::mem::size_of::<EventId>();
        bytes as f64 / self.live as f64
    }
}

/// `x`'s bits mapped so that unsigned order is [`f64::total_cmp`]'s order.
fn total_order_key(x: f64) -> u64 {
    let bits = x.to_bits();
    if bits >> 63 == 1 { !bits } else { bits | (1 << 63) }
}

/// The inverse of [`total_order_key`].
fn from_total_order_key(key: u64) -> f64 {
    f64::from_bits(if key >> 63 == 1 { key ^ (1 << 63) } else { !key })
}

/// The pre-filter: the habituation count `S` for this event, given the SPM's last event in
/// the History table (`last`), which it then becomes.
fn prefilter(last: &mut Option<History>, tasks: &TaskTable, options: &HabituationOptions, event: &Event) -> u32 {
    let band = floor_to_i64(event.confidence / options.confidence_band);
    let window = options.window;
    let Some(h) = last else {
        *last = Some(History {
            node: event.node,
            identifier: event.identifier.clone(),
            band,
            t_detect: event.t_detect,
            t_posted: event.t_posted,
            count: 0,
        });
        return 0;
    };
    let repeated = h.node == event.node
        && h.identifier == event.identifier
        && h.band == band
        && event.t_detect - h.t_detect <= window
        && event.t_detect >= h.t_detect - window
        && !task_became_current_since(tasks, event, h.t_posted);
    let count = if repeated { h.count.saturating_add(1) } else { 0 };
    h.node = event.node;
    h.identifier.clone_from(&event.identifier);
    h.band = band;
    h.t_detect = event.t_detect;
    h.t_posted = event.t_posted;
    h.count = count;
    count
}

/// Whether a task that `event` matches is current and had its value changed after `since`:
/// a change of task resets habituation.
fn task_became_current_since(tasks: &TaskTable, event: &Event, since: f64) -> bool {
    tasks
        .tasks()
        .iter()
        .any(|task| task.value > 0.0 && task.changed_at > since && task.words.iter().any(|w| event.has_word(w)))
}

/// Reused buffers of [`Ses::band_kernel`]: a weight and a mark per node, and the nodes marked.
#[derive(Debug, Clone, Default)]
struct BandScratch {
    weights: Vec<f64>,
    seen: Vec<bool>,
    touched: Vec<u32>,
}

/// The (node, weight) pairs a spread from registration node `node` reaches.
fn reach<'a>(hood: Option<&'a Neighbourhoods>, spread: &'a Spread, node: u32) -> Reach<'a> {
    match (spread, hood) {
        (Spread::Table(table), Some(hood)) => table_reach(hood, *table, node),
        (Spread::Table(_), None) => Reach::Explicit([].iter()),
        (Spread::Explicit(entries), _) => Reach::Explicit(entries.iter()),
    }
}

/// The row of registration node `node` in the neighbourhood table, with kernel `table`.
fn table_reach(hood: &Neighbourhoods, table: u16, node: u32) -> Reach<'_> {
    let weights = &hood.kernels[usize::from(table)].1;
    let range = hood.offsets[node as usize] as usize..hood.offsets[node as usize + 1] as usize;
    Reach::Table(hood.nodes[range.clone()].iter().zip(&weights[range]))
}

/// Iterator of [`reach`]: a row of the neighbourhood table, or an explicit list.
#[derive(Clone)]
enum Reach<'a> {
    Table(std::iter::Zip<std::slice::Iter<'a, u32>, std::slice::Iter<'a, f64>>),
    Explicit(std::slice::Iter<'a, (u32, f64)>),
}

impl Iterator for Reach<'_> {
    type Item = (usize, f64);

    #[inline]
    fn next(&mut self) -> Option<(usize, f64)> {
        match self {
            Self::Table(pairs) => pairs.next().map(|(&k, &w)| (k as usize, w)),
            Self::Explicit(entries) => entries.next().map(|&(k, w)| (k as usize, w)),
        }
    }
}

/// The largest value of a slice, in four independent lanes so the compiler can vectorise it
/// (`f64::max` in one chain cannot be). `-inf` for an empty slice.
fn max_lanes(xs: &[f64]) -> f64 {
    let mut lanes = [f64::NEG_INFINITY; 4];
    let chunks = xs.chunks_exact(4);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, &x) in lanes.iter_mut().zip(chunk) {
            *lane = if x > *lane { x } else { *lane };
        }
    }
    for &x in rest {
        lanes[0] = if x > lanes[0] { x } else { lanes[0] };
    }
    lanes.iter().copied().fold(f64::NEG_INFINITY, |a, b| if b > a { b } else { a })
}

/// The per-node sums, borrowed apart from the rest of the SES while a record's terms are
/// added or removed.
struct Accumulators<'a> {
    sums: &'a mut [NodeSums],
    block_bound: &'a mut [f64],
    exp_classes: &'a mut [ExpClass],
    /// Each exponential class's decay factor at the present time.
    factors: &'a [f64],
    /// The present time.
    now: f64,
    /// The exponential class of the record, if the decay is exponential.
    class: Option<usize>,
    terms: Terms,
}

impl Accumulators<'_> {
    /// Adds (`sign = 1`) or removes (`sign = -1`) the record's terms at each (node, kernel
    /// weight) of `pairs`: one loop for each direction, decay form and presence of a task
    /// term, so that none of them tests at every node what is the same at all of them.
    #[inline(always)]
    fn each(&mut self, pairs: impl Iterator<Item = (usize, f64)>, sign: f64) {
        let exp = self.class.is_some();
        match (sign > 0.0, exp, self.terms.beta != 0.0) {
            (true, false, false) => pairs.for_each(|(k, w)| self.add::<false, false>(k, w)),
            (true, false, true) => pairs.for_each(|(k, w)| self.add::<false, true>(k, w)),
            (true, true, false) => pairs.for_each(|(k, w)| self.add::<true, false>(k, w)),
            (true, true, true) => pairs.for_each(|(k, w)| self.add::<true, true>(k, w)),
            (false, false, false) => pairs.for_each(|(k, w)| self.remove::<false, false>(k, w)),
            (false, false, true) => pairs.for_each(|(k, w)| self.remove::<false, true>(k, w)),
            (false, true, false) => pairs.for_each(|(k, w)| self.remove::<true, false>(k, w)),
            (false, true, true) => pairs.for_each(|(k, w)| self.remove::<true, true>(k, w)),
        }
    }

    /// Adds the record's terms at node `k` with kernel weight `weight`, raising the node's
    /// block bound to cover them. `EXP`: the decay is exponential (the record has a class);
    /// `TASK`: the record has a task term.
    #[inline(always)]
    fn add<const EXP: bool, const TASK: bool>(&mut self, k: usize, weight: f64) {
        let Some(node) = self.sums.get_mut(k) else { return };
        let terms = &self.terms;
        if TASK {
            node.c.accumulate(weight * terms.beta);
        }
        // The node's salience now (leading parts) and the magnitude of its terms.
        let (salience, magnitude) = match self.class {
            Some(c) if EXP => {
                if let Some(class) = self.exp_classes.get_mut(c) {
                    add_at(&mut class.hi, &mut class.lo, k, weight * terms.w);
                }
                let s: f64 = self.exp_classes.iter().zip(self.factors).map(|(class, f)| class.hi[k] * f).sum();
                (s + node.c.hi, s.abs() + node.c.hi.abs())
            }
            _ => {
                // (A node nothing reaches has zero sums, which the move keeps exactly; one never
                // reached has epoch 0, which may lie ahead of a clock that started negative.)
                if (self.now - node.epoch).abs() > EPOCH_SECS {
                    node.move_epoch(self.now);
                }
                let v = terms.v(node.epoch);
                crate::dd::accumulate2(&mut node.pq_hi, &mut node.pq_lo, [weight * v, weight * terms.u]);
                let [p, q] = node.pq_hi;
                let decayed = (self.now - node.epoch) * q;
                (p - decayed + node.c.hi, p.abs() + decayed.abs() + node.c.hi.abs())
            }
        };
        node.reach += 1;
        // Salience only falls from now until the next registration raises the bound again, so
        // its present value, within the leading parts' error, bounds it.
        let bound = (salience + 16.0 * f64::EPSILON * magnitude).max(0.0) * (1.0 + 1e-9) + f64::MIN_POSITIVE;
        if let Some(block) = self.block_bound.get_mut(k / BLOCK)
            && bound > *block
        {
            *block = bound;
        }
    }

    /// Subtracts what [`Accumulators::add`] added (the same bits, negated, unless the node's
    /// epoch has moved since), and resets a node nothing reaches any more to an exact zero.
    #[inline(always)]
    fn remove<const EXP: bool, const TASK: bool>(&mut self, k: usize, weight: f64) {
        let Some(node) = self.sums.get_mut(k) else { return };
        let terms = &self.terms;
        match self.class {
            Some(c) if EXP => {
                if let Some(class) = self.exp_classes.get_mut(c) {
                    add_at(&mut class.hi, &mut class.lo, k, -(weight * terms.w));
                }
            }
            _ => {
                let v = terms.v(node.epoch);
                crate::dd::accumulate2(&mut node.pq_hi, &mut node.pq_lo, [-(weight * v), -(weight * terms.u)]);
            }
        }
        if TASK {
            node.c.accumulate(-(weight * terms.beta));
        }
        node.reach -= 1;
        if node.reach == 0 {
            // The epoch stays recent, so that the next event here need not move it.
            *node = NodeSums { epoch: self.now, ..NodeSums::default() };
            if EXP {
                for class in self.exp_classes.iter_mut() {
                    class.hi[k] = 0.0;
                    class.lo[k] = 0.0;
                }
            }
        }
    }
}

/// Adds `x` to the compensated sum `hi[k] + lo[k]` with an error-free two-sum.
#[inline]
fn add_at(hi: &mut [f64], lo: &mut [f64], k: usize, x: f64) {
    let (s, e) = crate::dd::two_sum(hi[k], x);
    hi[k] = s;
    lo[k] += e;
}

fn push_id(map: &mut FxHashMap<String, IdList>, key: &str, id: EventId, live: &SlotIndex) {
    with_entry(map, key, |list| list.push(id, live));
}

/// `f` of the value under `key`, made if missing: one lookup, and the key is copied only for
/// a new entry.
fn with_entry<V: Default, R>(map: &mut FxHashMap<String, V>, key: &str, f: impl FnOnce(&mut V) -> R) -> R {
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
    fn push(&mut self, id: EventId, live: &SlotIndex) {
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

fn build_neighbourhoods(dome: &Dome, max_edges: u32, metric: Metric) -> Option<Neighbourhoods> {
    let n = dome.node_count();
    let ring_size = 1 + 3 * max_edges as usize * (max_edges as usize + 1);
    if n.saturating_mul(ring_size) > MAX_TABLE_ENTRIES || max_edges > 255 {
        return None;
    }
    let mut hood = Neighbourhoods {
        offsets: Vec::with_capacity(n + 1),
        nodes: Vec::with_capacity(n * ring_size),
        hops: Vec::with_capacity(n * ring_size),
        dist2_deg2: Vec::with_capacity(n * ring_size),
        kernels: Vec::new(),
    };
    hood.offsets.push(0);
    for j in 0..n {
        let centre = NodeId(j as u32);
        for r in dome.ring_neighbourhood(centre, max_edges) {
            let d = dome.distance_deg(centre, r.node, metric);
            hood.nodes.push(r.node.0);
            hood.hops.push(r.hops as u8);
            hood.dist2_deg2.push(d * d);
        }
        hood.offsets.push(hood.nodes.len() as u32);
    }
    Some(hood)
}

#[cfg(test)]
mod tests {
    use super::{COMPACTION_STEP, GONE_ID, IdList, NodeSums, Ses, from_total_order_key, total_order_key};
    use crate::event::EventId;
    use crate::slots::SlotIndex;
    use crate::{BindingOptions, EventInput, SesOptions, SpmAttention};

    /// Posts come in frames, many at one time stamp, and a post at the time of the last
    /// advance skips the purge. Whatever the mix of stamps, age limits (some shorter than the
    /// step between stamps, some shortened after the post) and frame sizes, nothing live is
    /// ever of age 1 or more, and the sums left are those of a recomputation.
    #[test]
    fn posts_at_one_time_stamp_leave_nothing_expired_live() {
        let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).expect("valid options");
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut t, mut last_post) = (0.0, f64::NEG_INFINITY);
        let mut ids = Vec::new();
        for frame in 0..2_000 {
            t += if next() < 0.2 { 0.0 } else { 0.05 * next() };
            for _ in 0..(next() * 6.0) as usize {
                let age_limit = if next() < 0.5 { 0.01 + 0.1 * next() } else { 0.5 + 2.0 * next() };
                let input = EventInput::new("ir_motion", "ir", 360.0 * next() - 180.0, Some(120.0 * next() - 60.0))
                    .with_latency(0.01 * next())
                    .with_age_limit(age_limit);
                if let Ok(id) = ses.post(input, t) {
                    ids.push(id);
                    last_post = t;
                }
            }
            if frame % 7 == 0
                && let Some(&id) = ids.get((next() * ids.len() as f64) as usize)
            {
                let _ = ses.set_age_limit(id, 0.005 + 0.05 * next());
            }
            assert_eq!(ses.now(), last_post, "frame {frame}");
            assert!(ses.events().all(|e| e.age(last_post) < 1.0), "frame {frame}: an expired event is live");
            assert_eq!(ses.events().count(), ses.live_count(), "frame {frame}");
        }
        let (incremental, scratch) = (ses.salience(), ses.salience_from_scratch());
        for (k, (a, b)) in incremental.iter().zip(&scratch).enumerate() {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-12), "node {k}: {a} vs {b}");
        }
    }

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
            live.push(EventId(i), i as u32);
            list.push(EventId(i), &live);
            alive += 1;
            if i >= 1_000 && (i - 1_000) % 50 != 0 {
                live.remove(EventId(i - 1_000));
                alive -= 1;
            }
            match (before, list.compaction) {
                (Some((_, r0)), Some((_, r1))) => assert!(r1 - r0 <= COMPACTION_STEP, "push {i}"),
                (None, Some((_, r1))) => assert!(r1 <= COMPACTION_STEP, "push {i}"),
                (Some(_), None) => compactions += 1,
                (None, None) => {}
            }
            if i % 101 == 0 {
                let kept: Vec<u64> = list.ids.iter().filter(|id| live.get(**id).is_some()).map(|id| id.0).collect();
                let expected: Vec<u64> = (0..=i).filter(|&j| j + 1_000 > i || j % 50 == 0).collect();
                assert_eq!(kept, expected, "after push {i}");
                assert!(list.ids.iter().all(|id| *id == GONE_ID || id.0 <= i));
            }
            longest_ratio = longest_ratio.max(list.ids.len() as f64 / alive as f64);
        }
        assert!(compactions >= 5, "{compactions} compactions");
        assert!(longest_ratio < 2.5, "the list reached {longest_ratio} times its live ids");
    }

    /// The kernel tables of the SES-wide width and of each SPM's own are there before the
    /// first post (which would otherwise build them, a table of the whole dome each); a post
    /// of a configured width adds none, an azimuth-only one (half the width) adds its own.
    #[test]
    fn the_configured_kernels_are_built_with_the_ses() {
        let mut options = SesOptions::default();
        options.spm.insert("face_detection".into(), SpmAttention { a_i: Some(50.0), ..SpmAttention::default() });
        options.spm.insert("ir_motion".into(), SpmAttention { a_i: Some(options.a_i), ..SpmAttention::default() });
        let mut ses = Ses::new(options, BindingOptions::default()).unwrap();
        let tables = |ses: &Ses| ses.neighbourhoods.as_ref().map_or(0, |h| h.kernels.len());
        assert_eq!(tables(&ses), 2);
        ses.post(EventInput::new("face_detection", "visual", 10.0, Some(0.0)), 1.0).unwrap();
        ses.post(EventInput::new("colour_segmentation", "visual", 10.0, Some(0.0)), 1.0).unwrap();
        assert_eq!(tables(&ses), 2);
        ses.post(EventInput::new("sound_localization", "sound", 10.0, None), 1.0).unwrap();
        assert_eq!(tables(&ses), 3);
    }

    fn sums_bits(ses: &Ses) -> Vec<[u64; 8]> {
        let bits = |n: &NodeSums| {
            [n.pq_hi[0], n.pq_hi[1], n.pq_lo[0], n.pq_lo[1], n.c.hi, n.c.lo, f64::from(n.reach), n.epoch]
                .map(f64::to_bits)
        };
        ses.sums.iter().map(bits).collect()
    }

    /// The linear-decay epoch moves per node, when an event is added there: a step of the
    /// clock, however long, rewrites no node (a sweep of the dome would cost milliseconds at
    /// N = 128), and salience stays exact across it.
    #[test]
    fn a_clock_step_rewrites_no_node_and_a_late_post_moves_only_its_nodes_epochs() {
        let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
        let landmark = EventInput::new("ir_motion", "ir", 30.0, Some(10.0)).with_age_limit(1e6);
        ses.post(landmark, 1.0).unwrap();
        let before = sums_bits(&ses);
        ses.advance(5_000.0).unwrap();
        assert_eq!(sums_bits(&ses), before);
        // A post beside the landmark, long after the epochs of the landmark's nodes: the nodes
        // it reaches, the landmark's among them, move their epochs to now; the others are
        // left alone.
        ses.post(EventInput::new("ir_motion", "ir", 32.0, Some(10.0)).with_age_limit(1e6), 5_000.0).unwrap();
        let mut overlap = 0;
        for (b, a) in before.iter().zip(&sums_bits(&ses)) {
            let reach = |bits: &[u64; 8]| f64::from_bits(bits[6]);
            if reach(a) > reach(b) {
                assert_eq!(f64::from_bits(a[7]), 5_000.0);
                overlap += usize::from(reach(b) > 0.0);
            } else {
                assert_eq!(a, b);
            }
        }
        assert!(overlap > 0, "the two spreads overlap");
        let scratch = ses.salience_from_scratch();
        for (a, b) in ses.salience().iter().zip(&scratch) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-300), "{a} vs {b}");
        }
    }

    #[test]
    fn total_order_keys_sort_like_total_cmp_and_decode_exactly() {
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            5e-324,
            f64::MIN_POSITIVE,
            0.25,
            1.0,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        for &a in &xs {
            assert_eq!(from_total_order_key(total_order_key(a)).to_bits(), a.to_bits());
            for &b in &xs {
                assert_eq!(total_order_key(a).cmp(&total_order_key(b)), a.total_cmp(&b), "{a} vs {b}");
            }
        }
    }
}
