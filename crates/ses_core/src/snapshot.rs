//! Snapshots: everything an SES holds at one time, as plain data, and the restore that
//! rebuilds an SES from one (what a database journal keeps, what a service restarts from).
//!
//! A snapshot is the SES's logical state, not its memory: the live events as registered (with
//! what binding has since changed in them), the History table the pre-filter compares with,
//! the task table, inhibition of return, and under exponential decay each age-limit class's
//! reference time. Spreads, kernel tables, indexes, accumulators and the expiry schedule are
//! rebuilt from it. Continuing a restored SES with the same inputs gives the same outputs as
//! the SES the snapshot was taken from, bit for bit: the accumulators are double-doubles, so
//! the order their terms were added in does not reach a rounded `f64` (see `salience`).

use serde::{Deserialize, Serialize};
use ses_dome::NodeId;

use crate::event::{Event, EventId, RejectionCounts};
use crate::tasks::Task;

/// The state of an SES at time [`Snapshot::t`]. Take one with [`crate::Ses::snapshot`];
/// rebuild an SES with [`crate::Ses::restore`].
///
/// # Example
/// ```
/// use ses_core::{BindingOptions, EventInput, Ses, SesOptions};
/// let mut ses = Ses::new(SesOptions::default(), BindingOptions::default())?;
/// ses.post(EventInput::new("ir_motion", "ir", 30.0, Some(0.0)), 1.0)?;
/// let snapshot = ses.snapshot();
/// let mut copy = Ses::restore(SesOptions::default(), BindingOptions::default(), snapshot)?;
/// assert_eq!(copy.scan(1.5)?, ses.scan(1.5)?);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// The SES's clock, seconds (`-inf` before anything happened; `null` in JSON).
    #[serde(with = "never_as_null")]
    pub t: f64,
    /// The id the next registered event will get.
    pub next_id: u64,
    /// The live events in id order, as they are now (age limits binding rules changed,
    /// habituation boosts).
    pub events: Vec<LiveEvent>,
    /// The History table: each SPM's last registered event, as the pre-filter compares the
    /// next one with it (its event may have expired).
    pub history: Vec<HistoryEntry>,
    /// The task table, values and times of last change included.
    pub tasks: Vec<Task>,
    /// Inhibited regions and the dwell being timed.
    pub inhibition: InhibitionState,
    /// Under exponential decay, each age-limit class's reference time, in the SES's order.
    pub decay_classes: Vec<DecayClass>,
    /// Under linear decay, the epoch of each node something reaches: the time its sums are
    /// kept relative to, on which the rounding of each term depends.
    pub decay_epochs: Vec<(NodeId, f64)>,
    /// Refused inputs so far.
    pub rejected: RejectionCounts,
}

/// A live event in a snapshot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiveEvent {
    /// The event as it is now.
    pub event: Event,
    /// Bit `i` set once age rule `i` of the binding options has changed its age limit (a
    /// rule applies once per event).
    pub applied_age_rules: u64,
}

/// An SPM's entry in the History table (seed IV.B): its last registered event, as the
/// pre-filter compares the next one with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    /// The SPM.
    pub spm: String,
    /// The last event's registration node.
    pub node: NodeId,
    /// Its identifier.
    pub identifier: Option<String>,
    /// Its confidence band: `floor(confidence / habituation.confidence_band)`.
    pub band: i64,
    /// Its detection time, seconds.
    pub t_detect: f64,
    /// Its posting time, seconds.
    pub t_posted: f64,
    /// Its habituation count `S`.
    pub count: u32,
    /// Azimuth of the reading that began the current habituation streak, degrees (for an
    /// SPM's `same_place_deg`). Absent in snapshots written before it was kept: then only the
    /// node decides until the next streak begins.
    #[serde(default)]
    pub anchor_az_deg: Option<f64>,
    /// Elevation of that reading, degrees; `None` for a one-dimensional event.
    #[serde(default)]
    pub anchor_el_deg: Option<f64>,
}

/// Inhibition of return in a snapshot.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct InhibitionState {
    /// Inhibited regions.
    pub regions: Vec<InhibitedRegion>,
    /// The node holding the focus and since when, seconds, while its dwell is timed.
    pub dwell: Option<(NodeId, f64)>,
}

/// Nodes inhibited until a time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InhibitedRegion {
    /// Released when the clock passes this, seconds.
    pub until: f64,
    /// The nodes.
    pub nodes: Vec<NodeId>,
}

/// An exponential-decay class: the events of one age limit share a reference time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DecayClass {
    /// The age limit, seconds.
    pub age_limit_secs: f64,
    /// The reference time, seconds.
    pub t_ref: f64,
}

/// The nodes an event's spread reaches and the kernel weight at each.
#[derive(Debug, Clone, PartialEq)]
pub struct EventSpread {
    /// Equal for two events whose spreads are the same row of a kernel table (same node and
    /// kernel), `None` for a spread of the event's own (a band, or a dome too large for
    /// tables): what lets a database store each row once.
    pub shared: Option<u64>,
    /// (node, weight), by node for explicit spreads, ring by ring for table rows.
    pub weights: Vec<(NodeId, f64)>,
}

/// An event's multipliers in the attention network (see [`crate::Ses::activation_factors`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivationFactors {
    /// Multiplier of incidence: `H`, or `1 / H` once boosted.
    pub incidence: f64,
    /// Task relevance per unit of kernel weight.
    pub task_relevance: f64,
}

/// Why a snapshot cannot be restored: what is wrong, and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RestoreError {
    /// The options were refused.
    #[error("invalid options: {0}")]
    Options(#[from] crate::OptionError),
    /// The snapshot's clock is not a usable time.
    #[error("snapshot time {t}: expected a finite time within 1e12 s")]
    BadTime {
        /// The time.
        t: f64,
    },
    /// An event of the snapshot is inconsistent.
    #[error("event {id}: {problem}")]
    Event {
        /// The event.
        id: EventId,
        /// What is wrong.
        problem: String,
    },
    /// A History, inhibition or decay-class entry is inconsistent.
    #[error("{part}: {problem}")]
    Entry {
        /// Which part of the snapshot (e.g. `history[2]`).
        part: String,
        /// What is wrong.
        problem: String,
    },
}

/// An `f64` that may be `-inf` ("never"), which JSON cannot hold, as `null`.
pub(crate) mod never_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(crate) fn serialize<S: Serializer>(t: &f64, serializer: S) -> Result<S::Ok, S::Error> {
        if *t == f64::NEG_INFINITY { serializer.serialize_none() } else { serializer.serialize_f64(*t) }
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(deserializer)?.unwrap_or(f64::NEG_INFINITY))
    }
}
