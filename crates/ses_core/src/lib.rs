//! The Sensory Ego-Sphere: short-term memory, decay, attention, event binding, tasks and frames, with time as an argument.
//!
//! Sensory processing modules post [`EventInput`]s at the directions they came from; the
//! [`Ses`] registers each through a pre-filter (habituation) at its nearest dome node, spreads
//! incidence and task relevance to the neighbouring nodes, decays and purges them with age,
//! and on every [`Ses::scan`] picks the most salient node, the focus of attention, and binds
//! the events there that came from one source. Nothing here reads a clock, touches physics or
//! does I/O: time is always an argument, so the same inputs give the same outputs, bit for bit.
//!
//! The specification is `shared/spec/SES.md`; section numbers in the docs are its.
//!
//! # Example
//!
//! A person seen and heard at about the same place, a door elsewhere, and a task that makes
//! people relevant: the focus goes to the person, and the two reports of the person are bound.
//!
//! ```
//! use ses_core::{BindingOptions, EventInput, Ses, SesOptions};
//!
//! let mut ses = Ses::new(SesOptions::default(), BindingOptions::default())?;
//! ses.define_task("look at person", &["person"]);
//! ses.set_task_value("look at person", 3.0, 0.0)?;
//! // Azimuth and elevation in degrees in the robot's frame; times in seconds.
//! let face = ses.post(EventInput::new("face_detection", "camera", 30.0, Some(5.0)).with_tags(["person"]), 1.0)?;
//! let voice = ses.post(EventInput::new("sound_localization", "microphones", 31.0, Some(5.0)).with_latency(0.1), 1.1)?;
//! ses.post(EventInput::new("ir_motion", "ir", -90.0, Some(0.0)), 1.2)?;
//!
//! let scan = ses.scan(1.3)?;
//! let focus = scan.focus.expect("something is salient");
//! assert!((focus.az_deg - 30.0).abs() < 5.0, "the person wins");
//! let strongest = focus.strongest().expect("the winner has contributors");
//! assert_eq!(strongest.event, face, "the task-relevant face has the largest share");
//! let bound = scan.binding.expect("both reports came from there");
//! assert!(bound.events.contains(&face) && bound.events.contains(&voice));
//!
//! // An event lives for its age limit (30 s by default, counted from its detection time).
//! ses.advance(40.0)?;
//! assert_eq!(ses.live_count(), 0);
//! assert_eq!(ses.take_purged().len(), 3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod binder;
pub mod binding;
mod dd;
mod event;
mod expiry;
mod focus;
pub mod frames;
mod id_list;
mod inhibition;
mod options;
mod prefetch;
mod prefilter;
mod query;
pub mod reference;
mod salience;
mod ses;
mod slots;
mod snapshot;
mod spread;
mod store;
mod tasks;

pub use event::{Event, EventId, EventInput, PostError, Rejection, RejectionCounts, ReservedEventId, UsageError};
pub use expiry::PURGE_NOTICE_SECS;
pub use focus::{Binding, Contributor, Focus, Layers, Scan};
pub use options::{
    AgeRule, BindingOptions, ContextRule, Decay, HabituationOptions, InhibitionOptions, MAX_AGE_RULES, Metric, OneD,
    OptionError, SalienceForm, SesOptions, SpmAttention, TaskRelevanceForm, TemporalBinder,
};
pub use query::{Cone, Near, Query};
pub use ses::{MAX_HABIT_BOOST, MAX_TIME_SECS, Ses};
pub use ses_dome::{Dome, Frequency, NodeId};
pub use snapshot::{
    ActivationFactors, DecayClass, EventSpread, HistoryEntry, InhibitedRegion, InhibitionState, LiveEvent,
    RestoreError, Snapshot,
};
pub use tasks::Task;
