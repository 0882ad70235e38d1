//! `ses serve`: the SES as a live service on Zenoh (the seed's SES Manager, chapter III,
//! "Communication Managers"), for SPMs and agents in other processes and on real robots.
//!
//! The key space is `shared/spec/INTERFACES.md`'s ("The SES as a live service"), under
//! `ses/<robot>`: SPMs put events on `event/<spm>`, agents put task changes on `task/<name>`,
//! the service publishes every results-stream line on `out/<kind>` and answers `query` and
//! `focus`. Everything goes through the same [`ses_sim::runner::Run`] as `ses run`: events by
//! the same `Ses::post`, scans, purges and the stream by the same code, so that with
//! `--clock events` the same events give the same stream as a replay of them.
//!
//! One thread owns the run. Zenoh's callbacks only parse nothing and forward what arrives into
//! a bounded queue; when it is full, inputs are dropped and counted, and the count is written
//! on the stream (a `dropped` line), so a flood costs bounded memory.

mod keys;
mod service;
mod sink;
mod wire;

pub use keys::Keys;
pub use service::{Clock, ServeError, ServeOptions, serve};
