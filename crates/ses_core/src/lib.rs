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

pub mod binding;
mod dd;
mod event;
mod expiry;
pub mod frames;
mod options;
mod slots;
mod sphere;
mod tasks;

pub use event::{Event, EventId, EventInput, Rejection};
pub use options::{
    AgeRule, BindingOptions, ContextRule, Decay, HabituationOptions, InhibitionOptions, Metric, OneD, OptionError,
    SalienceForm, SesOptions, SpmAttention, TemporalBinder,
};
pub use ses_dome::{Dome, NodeId};
pub use sphere::{Binding, Cone, Contributor, Focus, Layers, Near, PURGE_NOTICE_SECS, Query, Scan, Ses};
pub use tasks::Task;
