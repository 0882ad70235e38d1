//! The SES database: the seed's tables (seed Table 1: Nodes, SES, History, Activation,
//! Task-Relevance, Attention, and Robonaut's robot position and attributes tables) in one
//! SQLite file, readable by any SQLite client, pandas, DuckDB or DB Browser.
//!
//! A run writes it as it goes ([`DbWriter`], an [`ses_sim::runner::Observer`]), in
//! transactions that end at attention scans, in WAL mode, so a run killed at any point leaves a file that
//! opens and holds every scan committed before the kill. A run commits at a scan at least
//! every [`DEFAULT_COMMIT_EVERY`] of wall clock, sooner when the writer is idle (or every scan:
//! [`DbWriter::commit_every`]); SQLite's work runs on a thread of the writer's own, beside the
//! run. Events are never deleted: an expired
//! one keeps its row with `purged_at` set, so the `ses` table is the whole history of the run.
//! [`Database::restore`] rebuilds an SES at any time of the run from the tables, and continuing
//! it gives what the uninterrupted run gave.
//!
//! The schema is `src/migrations/*.sql`, one file per version, applied in order: a file of an
//! older version is migrated when opened for writing; one of a newer version, or a file that
//! is not an SES database, is refused and left untouched.
//!
//! # Example
//! ```
//! use ses_db::{Database, DbWriter, RunInfo};
//! use ses_sim::runner::Run;
//! use ses_sim::scenario::Scenario;
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("run.sqlite");
//! let scenario = Scenario::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/two-events.toml")))?;
//! let mut writer = DbWriter::create(&path, false, RunInfo::of(&scenario, 1))?;
//! let run = Run::new(&scenario, 1, None, std::io::sink(), &mut writer)?;
//! let (summary, _) = run.finish(&mut writer)?;
//! writer.finish(&summary)?;
//!
//! let db = Database::open_read_only(&path)?;
//! assert_eq!(db.info()?.events, 2);
//! let ses = db.restore(1.5)?;
//! assert_eq!(ses.live_count(), 2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod journal;
mod read;
mod schema;
mod worker;
mod writer;

pub use error::DbError;
pub use read::{Database, Info};
#[doc(hidden)]
pub use schema::create_at_version;
pub use schema::{APPLICATION_ID, SCHEMA_VERSION};
pub use writer::{DEFAULT_COMMIT_EVERY, DbWriter, RunInfo};
