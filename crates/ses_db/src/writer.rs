//! Writing a run into the database as it goes: [`DbWriter`] watches the run (it is an
//! [`Observer`]) and commits one transaction per attention scan.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rusqlite::types::Value;
use rusqlite::{Connection, params};
use rustc_hash::{FxHashMap, FxHashSet};
use ses_core::{Binding, BindingOptions, EventId, Focus, Scan, Ses, SesOptions};
use ses_sim::runner::{Observer, ObserverError, RunSummary};
use ses_sim::scenario::Scenario;
use ses_sim::sim::Simulation;

use crate::error::{AtPath, DbError};
use crate::journal::{Msg, Pending};
use crate::schema::{self, SCHEMA_VERSION};
use crate::worker::Worker;

/// What the `meta` table records about a run.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// The scenario's name.
    pub scenario: String,
    /// The scenario file's text, when there is one.
    pub scenario_text: Option<String>,
    /// The seed.
    pub seed: u64,
    /// The SES's options.
    pub ses: SesOptions,
    /// The binder's options.
    pub binding: BindingOptions,
}

impl RunInfo {
    /// The record of a run of `scenario` with `seed` (its file's text read if it can be).
    #[must_use]
    pub fn of(scenario: &Scenario, seed: u64) -> Self {
        Self {
            scenario: scenario.scenario.name.clone(),
            scenario_text: std::fs::read_to_string(&scenario.path).ok(),
            seed,
            ses: scenario.ses.clone(),
            binding: scenario.binding.clone(),
        }
    }
}

/// How often a run commits by default: at the first scan 50 ms (wall clock) after the last
/// commit (or 5 ms, when the writer's thread has nothing else to do). Committing every scan
/// cost a run of the demo 160 us a scan in WAL page writes, more than the scan itself; a run
/// faster than real time loses at most this much work to a kill.
pub const DEFAULT_COMMIT_EVERY: Duration = Duration::from_millis(50);

/// A scan commits early, before [`DbWriter::commit_every`], when the writer's thread is idle
/// and this long has passed since the last commit: the commits then run beside the run, and
/// its end has little left to write, without a commit (WAL page writes) at every scan.
const IDLE_COMMIT_AFTER: Duration = Duration::from_millis(5);

/// Whether two runs of numbers are the same bit for bit (`-0.0` is not `0.0`, a NaN is itself):
/// a state is written again whenever a restore could read back something different.
fn same_bits(a: impl Iterator<Item = f64>, b: impl Iterator<Item = f64>) -> bool {
    a.map(f64::to_bits).eq(b.map(f64::to_bits))
}

/// [`same_bits`] for inhibition of return's state.
fn same_inhibition(a: &ses_core::InhibitionState, b: &ses_core::InhibitionState) -> bool {
    let dwell = |s: &ses_core::InhibitionState| s.dwell.map(|(node, t)| (node, t.to_bits()));
    a.regions.len() == b.regions.len()
        && a.regions.iter().zip(&b.regions).all(|(x, y)| x.nodes == y.nodes)
        && same_bits(a.regions.iter().map(|r| r.until), b.regions.iter().map(|r| r.until))
        && dwell(a) == dwell(b)
}

/// The SES state last written to `restore_state`.
#[derive(Default)]
struct LastState {
    inhibition: Option<ses_core::InhibitionState>,
    decay_classes: Option<Vec<ses_core::DecayClass>>,
    decay_epochs: Option<Vec<(ses_core::NodeId, f64)>>,
}

/// The `restore_state` kinds.
const INHIBITION: &str = "inhibition";
const DECAY_CLASSES: &str = "decay_classes";
const DECAY_EPOCHS: &str = "decay_epochs";

/// Linear-decay epochs are all 0 before this time (see `ses_core`'s salience field): no
/// journal of them is needed until then.
const FIRST_EPOCH_SECS: f64 = 1024.0;

/// Writes a run into an SES database: an [`Observer`] to hand to [`ses_sim::runner::run`]
/// or [`ses_sim::runner::Run`] (beside others, through a small forwarding observer), then
/// [`DbWriter::finish`]. Transactions end at scans: every scan committed is complete.
///
/// The rows are built on the run's thread as the run goes and written by a thread of the
/// writer's own (see the `worker` module), so SQLite's work runs beside the run. An error
/// while writing (a full disk, a file made read-only) stops the run at a later hook that can
/// fail (at the latest at [`DbWriter::sync`] or [`DbWriter::finish`]), with an error naming
/// the file; what was committed before stays readable.
pub struct DbWriter {
    path: PathBuf,
    info: RunInfo,
    /// The thread that writes the file.
    worker: Worker,
    /// An error from a hook that cannot fail, returned by the next one that can.
    deferred: Option<DbError>,
    /// Per live event, its multipliers as last written (bits of incidence, task relevance).
    factors: FxHashMap<EventId, (u64, u64)>,
    /// Per live event changed by binding, what was last written (age limit bits, boosted,
    /// applied rules).
    changes: FxHashMap<EventId, (u64, bool, u64)>,
    /// Shared spreads already in `kernels`.
    kernels: FxHashSet<u64>,
    /// Per node, the salience last written to `attention`.
    attention: Vec<f64>,
    /// Per joint, the position last written to `robot_pose`.
    pose: Vec<f64>,
    /// The `restore_state` values last written (compared as values, serialised only when
    /// they change: an event would otherwise cost a JSON text of each).
    state: LastState,
    /// Commit at the first scan this long after the last commit.
    commit_every: Duration,
    /// Also commit sooner when the writer's thread is idle (unless a pace was asked for).
    commit_when_idle: bool,
    last_commit: Instant,
}

impl std::fmt::Debug for DbWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DbWriter").field("path", &self.path).finish_non_exhaustive()
    }
}

fn real(x: f64) -> Value {
    Value::Real(x)
}

fn text(s: &str) -> Value {
    Value::Text(s.to_owned())
}

fn int(i: i64) -> Value {
    Value::Integer(i)
}

fn id_value(id: EventId) -> Value {
    int(id.get() as i64)
}

impl DbWriter {
    /// A new database at `path` for a run described by `info`. An existing file is refused
    /// unless `overwrite` (and even then, only an SES database is replaced).
    ///
    /// # Errors
    /// [`DbError::Exists`], [`DbError::NotSes`], or SQLite's (a directory that cannot be
    /// written), each naming the file.
    pub fn create(path: &Path, overwrite: bool, info: RunInfo) -> Result<Self, DbError> {
        let conn = schema::create(path, overwrite)?;
        write_meta(&conn, path, &info)?;
        Self::start(conn, path, info)
    }

    /// Goes on writing into an existing SES database (a service restarted on its journal):
    /// its rows stay, new ones follow, `status` is `running` again. A file of an older schema
    /// is migrated first.
    ///
    /// # Errors
    /// [`DbError::NotSes`], [`DbError::Newer`], or SQLite's, each naming the file.
    pub fn append(path: &Path, info: RunInfo) -> Result<Self, DbError> {
        let conn = schema::open_for_writing(path)?;
        conn.execute("INSERT OR REPLACE INTO meta (key, value) VALUES ('status', 'running')", []).at(path)?;
        Self::start(conn, path, info)
    }

    fn start(conn: Connection, path: &Path, info: RunInfo) -> Result<Self, DbError> {
        conn.set_prepared_statement_cache_capacity(64);
        let pending = Pending::new(info.ses.habituation.confidence_band);
        let worker = Worker::start(conn, path, pending)?;
        Ok(Self {
            path: path.to_owned(),
            info,
            worker,
            deferred: None,
            factors: FxHashMap::default(),
            changes: FxHashMap::default(),
            kernels: FxHashSet::default(),
            attention: Vec::new(),
            pose: Vec::new(),
            state: LastState::default(),
            commit_every: DEFAULT_COMMIT_EVERY,
            commit_when_idle: true,
            last_commit: Instant::now(),
        })
    }

    /// Commits at the first scan at least `every` (wall clock) after the last commit, and only
    /// then, instead of [`DEFAULT_COMMIT_EVERY`] or sooner when the writer's thread is idle;
    /// `Duration::ZERO` commits at every scan (a service that publishes only what is
    /// committed). A run killed loses what it did since its last commit and keeps every scan
    /// before.
    #[must_use]
    pub fn commit_every(mut self, every: Duration) -> Self {
        self.commit_every = every;
        self.commit_when_idle = false;
        self
    }

    /// Caps the database at about `bytes` (SQLite's `max_page_count`; the `-wal` file beside
    /// it, emptied at checkpoints, is not counted): once a write would grow it further, the run
    /// stops with an error naming the file, as on a full disk, and every scan committed before
    /// stays readable. For a service left running on a small disk.
    ///
    /// # Errors
    /// SQLite's, naming the file.
    pub fn limit_size(mut self, bytes: u64) -> Result<Self, DbError> {
        let path = self.path.clone();
        self.worker.call(Box::new(move |conn| {
            let page: u64 = conn.query_row("PRAGMA page_size", [], |r| r.get::<_, i64>(0)).at(&path)?.unsigned_abs();
            let pages = (bytes / page.max(1)).max(1);
            conn.pragma_update(None, "max_page_count", i64::try_from(pages).unwrap_or(i64::MAX)).at(&path)
        }))?;
        Ok(self)
    }

    /// Commits everything observed so far: what a service calls before it publishes, so
    /// that nothing published is missing from its journal.
    ///
    /// # Errors
    /// The first error the writer met, naming the file.
    pub fn sync(&mut self) -> Result<(), DbError> {
        self.last_commit = Instant::now();
        self.send(Msg::Commit)?;
        self.worker.sync()
    }

    /// The file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The run that is being written.
    #[must_use]
    pub fn info(&self) -> &RunInfo {
        &self.info
    }

    /// Ends the run: the last commit, the indexes, then its counts and `status = 'complete'`
    /// in `meta`, and a checkpoint that leaves the file whole without its `-wal`.
    ///
    /// # Errors
    /// The first error the writer met, naming the file.
    pub fn finish(self, summary: &RunSummary) -> Result<PathBuf, DbError> {
        let counts = serde_json::to_string(&summary.counts).unwrap_or_default();
        self.end(vec![
            ("status".into(), "complete".into()),
            ("counts".into(), counts),
            ("duration".into(), summary.sim_secs.to_string()),
        ])
    }

    /// Ends a run that failed: `status = 'failed'` and the reason in `meta`, beside every scan
    /// committed before.
    ///
    /// # Errors
    /// The first error the writer met, naming the file.
    pub fn fail(self, reason: &str) -> Result<PathBuf, DbError> {
        self.end(vec![("status".into(), "failed".into()), ("failure".into(), reason.to_owned())])
    }

    fn end(mut self, meta: Vec<(String, String)>) -> Result<PathBuf, DbError> {
        self.send(Msg::End(meta))?;
        self.worker.finish()?;
        Ok(self.path)
    }

    /// Hands a message to the writer thread. After its first error (the open transaction
    /// rolled back, what was committed kept) every message gets an error naming the file.
    fn send(&mut self, msg: Msg) -> Result<(), DbError> {
        if let Some(e) = self.deferred.take() {
            return Err(e);
        }
        self.worker.push(msg)
    }

    /// A row (copied into the batch; `params` is freed on this thread).
    fn row(&mut self, sql: &'static str, params: Vec<Value>) -> Result<(), DbError> {
        let batch = self.worker.batch();
        let mark = batch.mark();
        for value in &params {
            batch.value(value);
        }
        let range = batch.since(mark);
        self.send(Msg::Row(sql, range))
    }

    /// Runs `f`; its error stops the run.
    fn guard(&mut self, f: impl FnOnce(&mut Self) -> Result<(), DbError>) -> Result<(), ObserverError> {
        f(self).map_err(ObserverError::new)
    }

    /// Runs `f` from a hook that cannot fail: the error is seen at the next one that can.
    fn defer(&mut self, f: impl FnOnce(&mut Self) -> Result<(), DbError>) {
        if let Err(e) = f(self) {
            self.deferred.get_or_insert(e);
        }
    }

    fn write_nodes(&mut self, ses: &Ses) -> Result<(), DbError> {
        let dome = ses.dome_arc();
        for id in dome.node_ids() {
            let node = dome.node(id);
            let neighbours: Vec<u32> = dome.neighbours(id).iter().map(|n| n.get()).collect();
            let neighbours = serde_json::to_string(&neighbours).unwrap_or_default();
            self.row(
                "INSERT OR REPLACE INTO nodes (id, i, j, az, el, neighbours) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                vec![
                    int(id.get().into()),
                    int(node.ring.into()),
                    int(node.rank.into()),
                    real(node.az_deg),
                    real(node.el_deg),
                    Value::Text(neighbours),
                ],
            )?;
        }
        Ok(())
    }

    fn write_tasks(&mut self, ses: &Ses) -> Result<(), DbError> {
        for task in ses.tasks() {
            let words = serde_json::to_string(&task.words).unwrap_or_default();
            self.row(
                "INSERT INTO task_relevance (t, name, words, value, change) VALUES (NULL, ?1, ?2, ?3, 'define')",
                vec![text(&task.name), Value::Text(words), real(task.value)],
            )?;
        }
        Ok(())
    }

    fn write_event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), DbError> {
        let (Some(e), Some(f)) = (ses.event(id), ses.activation_factors(id)) else {
            return Ok(());
        };
        // A shared spread's key; an event's own spread is keyed by its id, negated (ids of
        // shared rows are kernel << 32 | node, never negative).
        let shared = ses.shared_spread(id);
        let key = shared.map_or(-(id.get() as i64) - 1, |k| k as i64);
        let new_rows = shared.is_none_or(|k| self.kernels.insert(k));
        if new_rows && let Some(spread) = ses.spread(id) {
            for (node, w) in &spread.weights {
                self.row(
                    "INSERT OR IGNORE INTO kernels (spread, node, weight) VALUES (?1, ?2, ?3)",
                    vec![int(key), int(node.get().into()), real(*w)],
                )?;
            }
        }
        // Straight into the batch: an event costs no allocation of its own.
        let batch = self.worker.batch();
        let mark = batch.mark();
        batch.int(id.get() as i64);
        batch.text(&e.spm);
        batch.text(&e.sensor);
        batch.opt_text(e.identifier.as_deref());
        batch.json(&e.tags);
        batch.real(e.az_deg);
        batch.opt_real(e.el_deg);
        batch.opt_real(e.range_m);
        batch.opt_real(e.verge_deg);
        batch.int(e.node.get().into());
        batch.real(e.t_detect);
        batch.real(e.t_posted);
        batch.real(e.t_posted - e.t_detect);
        batch.real(e.age_limit_secs);
        batch.real(e.confidence);
        batch.int(e.habituation_count.into());
        batch.real(e.habituation);
        batch.opt_text(e.source.as_deref());
        batch.int(key);
        batch.real(f.incidence);
        batch.real(f.task_relevance);
        let range = batch.since(mark);
        self.factors.insert(id, (f.incidence.to_bits(), f.task_relevance.to_bits()));
        let attributes: Vec<Vec<Value>> =
            e.attributes.iter().map(|(k, v)| vec![id_value(id), text(k), text(v)]).collect();
        self.send(Msg::Event(range))?;
        for row in attributes {
            self.row("INSERT OR REPLACE INTO attributes (event, key, value) VALUES (?1, ?2, ?3)", row)?;
        }
        self.write_state(t, ses)
    }

    /// A `factor_changes` row when the event's multipliers differ from those last written.
    fn write_factors(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), DbError> {
        let Some(f) = ses.activation_factors(id) else { return Ok(()) };
        let bits = (f.incidence.to_bits(), f.task_relevance.to_bits());
        if self.factors.insert(id, bits) == Some(bits) {
            return Ok(());
        }
        self.row(
            "INSERT OR REPLACE INTO factor_changes (event, t, incidence, task_relevance) VALUES (?1, ?2, ?3, ?4)",
            vec![id_value(id), real(t), real(f.incidence), real(f.task_relevance)],
        )
    }

    /// An `event_changes` row when binding changed the event's age limit, boost or rules.
    fn write_changes(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), DbError> {
        let (Some(e), Some(rules)) = (ses.event(id), ses.applied_age_rules(id)) else { return Ok(()) };
        let now = (e.age_limit_secs.to_bits(), e.boosted, rules);
        let changed = match self.changes.get(&id) {
            Some(&before) => before != now,
            None => e.boosted || rules != 0,
        };
        if !changed {
            return Ok(());
        }
        self.changes.insert(id, now);
        self.row(
            "INSERT OR REPLACE INTO event_changes (event, t, age_limit, boosted, applied_age_rules) \
             VALUES (?1, ?2, ?3, ?4, ?5)",
            vec![id_value(id), real(t), real(e.age_limit_secs), int(i64::from(e.boosted)), int(rules as i64)],
        )
    }

    /// `restore_state` rows for the parts of the SES's state that changed since last written.
    fn write_state(&mut self, t: f64, ses: &Ses) -> Result<(), DbError> {
        if ses.options().inhibition.on {
            let now = ses.inhibition_state();
            if !self.state.inhibition.as_ref().is_some_and(|last| same_inhibition(last, &now)) {
                self.state_row(t, INHIBITION, &now)?;
                self.state.inhibition = Some(now);
            }
        }
        if ses.options().decay == ses_core::Decay::Exponential {
            let now = ses.decay_classes();
            let same = |last: &Vec<ses_core::DecayClass>| {
                same_bits(
                    last.iter().flat_map(|c| [c.age_limit_secs, c.t_ref]),
                    now.iter().flat_map(|c| [c.age_limit_secs, c.t_ref]),
                )
            };
            if !self.state.decay_classes.as_ref().is_some_and(same) {
                self.state_row(t, DECAY_CLASSES, &now)?;
                self.state.decay_classes = Some(now);
            }
        } else if ses.now() >= FIRST_EPOCH_SECS {
            let now = ses.decay_epochs();
            let same = |last: &Vec<(ses_core::NodeId, f64)>| {
                last.len() == now.len()
                    && last.iter().zip(&now).all(|(a, b)| a.0 == b.0)
                    && same_bits(last.iter().map(|e| e.1), now.iter().map(|e| e.1))
            };
            if !self.state.decay_epochs.as_ref().is_some_and(same) {
                self.state_row(t, DECAY_EPOCHS, &now)?;
                self.state.decay_epochs = Some(now);
            }
        }
        Ok(())
    }

    fn state_row(&mut self, t: f64, kind: &'static str, value: &impl serde::Serialize) -> Result<(), DbError> {
        let batch = self.worker.batch();
        let mark = batch.mark();
        batch.real(t);
        batch.text(kind);
        batch.json(value);
        let range = batch.since(mark);
        self.send(Msg::Row("INSERT INTO restore_state (t, kind, value) VALUES (?1, ?2, ?3)", range))
    }

    fn write_scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), DbError> {
        let salience = ses.salience();
        if self.attention.len() != salience.len() {
            self.attention = vec![0.0; salience.len()];
        }
        // One JSON object a scan: node id -> salience, of the nodes that changed (written
        // out by the writer's thread).
        let batch = self.worker.batch();
        let mark = batch.mark();
        for (k, (&now, last)) in salience.iter().zip(self.attention.iter_mut()).enumerate() {
            if now.to_bits() != last.to_bits() && now.is_finite() {
                batch.int(k as i64);
                batch.real(now);
                *last = now;
            }
        }
        let pairs = batch.since(mark);
        if !pairs.is_empty() {
            self.send(Msg::Attention(t, pairs))?;
        }
        if let Some(binding) = scan.binding.as_ref().filter(|_| ses.bindings_change_events()) {
            for &id in &binding.events {
                self.write_changes(t, ses, id)?;
                self.write_factors(t, ses, id)?;
            }
        }
        self.write_state(t, ses)?;
        self.row("INSERT OR REPLACE INTO scans (t) VALUES (?1)", vec![real(t)])?;
        // A scan is complete: commit when it is time, or whenever the writer's thread has
        // nothing else to do (its commits then run beside the run rather than after it).
        let since = self.last_commit.elapsed();
        let early = self.commit_when_idle && since >= IDLE_COMMIT_AFTER && self.worker.is_idle();
        if since >= self.commit_every || early {
            self.last_commit = Instant::now();
            self.send(Msg::Commit)?;
        }
        Ok(())
    }

    fn write_focus(&mut self, t: f64, focus: Option<&Focus>) -> Result<(), DbError> {
        let row = match focus {
            Some(f) => {
                // Largest share first, as the stream lists them.
                let mut by_share = f.clone();
                by_share.sort_by_share();
                let pairs: Vec<(u64, f64)> = by_share.contributors.iter().map(|c| (c.event.get(), c.share)).collect();
                let contributors = serde_json::to_string(&pairs).unwrap_or_default();
                vec![
                    real(t),
                    int(f.node.get().into()),
                    real(f.az_deg),
                    real(f.el_deg),
                    real(f.salience),
                    Value::Text(contributors),
                ]
            }
            None => vec![real(t), Value::Null, Value::Null, Value::Null, real(0.0), text("[]")],
        };
        self.row("INSERT INTO focus (t, node, az, el, salience, contributors) VALUES (?1, ?2, ?3, ?4, ?5, ?6)", row)
    }

    fn write_binding(&mut self, t: f64, binding: Option<&Binding>) -> Result<(), DbError> {
        let row = match binding {
            Some(b) => {
                let ids: Vec<u64> = b.events.iter().map(|id| id.get()).collect();
                vec![
                    real(t),
                    int(b.node.get().into()),
                    real(b.t_first),
                    real(b.t_last),
                    Value::Text(serde_json::to_string(&ids).unwrap_or_default()),
                ]
            }
            None => vec![real(t), Value::Null, Value::Null, Value::Null, text("[]")],
        };
        self.row("INSERT INTO bindings (t, node, t_first, t_last, events) VALUES (?1, ?2, ?3, ?4, ?5)", row)
    }

    fn write_pose(&mut self, t: f64, sim: &Simulation) -> Result<(), DbError> {
        let joints = sim.joint_positions();
        if self.pose.len() != joints.len() {
            self.pose = vec![f64::NAN; joints.len()];
        }
        let mut rows = Vec::new();
        for ((name, position), last) in joints.iter().zip(self.pose.iter_mut()) {
            if position.to_bits() != last.to_bits() {
                rows.push(vec![real(t), text(name), real(*position)]);
                *last = *position;
            }
        }
        for row in rows {
            self.row("INSERT OR REPLACE INTO robot_pose (t, joint, position) VALUES (?1, ?2, ?3)", row)?;
        }
        Ok(())
    }
}

/// The `meta` rows of a new database, written before the run starts.
fn write_meta(conn: &Connection, path: &Path, info: &RunInfo) -> Result<(), DbError> {
    let json = |v: &dyn erased::Json| v.to_json().map_err(|e| DbError::Data { path: path.to_owned(), what: e });
    let rows = [
        ("schema_version", SCHEMA_VERSION.to_string()),
        ("created_by", format!("ses {}", env!("CARGO_PKG_VERSION"))),
        ("scenario", info.scenario.clone()),
        ("scenario_text", info.scenario_text.clone().unwrap_or_default()),
        ("seed", info.seed.to_string()),
        ("ses_options", json(&info.ses)?),
        ("binding_options", json(&info.binding)?),
        ("status", "running".into()),
    ];
    conn.execute_batch("BEGIN").at(path)?;
    for (key, value) in rows {
        conn.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?1, ?2)", params![key, value]).at(path)?;
    }
    conn.execute_batch("COMMIT").at(path)
}

impl Observer for DbWriter {
    fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        self.guard(|w| {
            w.write_nodes(ses)?;
            w.write_tasks(ses)?;
            w.send(Msg::Commit)
        })
    }

    fn warning(&mut self, message: &str) {
        self.defer(|w| w.row("INSERT INTO warnings (t, message) VALUES (0, ?1)", vec![text(message)]));
    }

    fn rejected(&mut self, t: f64, spm: &str, kind: &'static str, reason: &str) {
        self.defer(|w| {
            w.row(
                "INSERT INTO rejected (t, spm, reason_kind, reason) VALUES (?1, ?2, ?3, ?4)",
                vec![real(t), text(spm), text(kind), text(reason)],
            )
        });
    }

    fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        self.guard(|w| w.write_event(t, ses, id))
    }

    fn purge(&mut self, t: f64, ids: &[EventId]) -> Result<(), ObserverError> {
        self.guard(|w| {
            for &id in ids {
                w.send(Msg::Purge(id.get() as i64, t))?;
                w.factors.remove(&id);
                w.changes.remove(&id);
            }
            Ok(())
        })
    }

    fn task(&mut self, t: f64, ses: &Ses, name: &str, value: f64) -> Result<(), ObserverError> {
        self.guard(|w| {
            w.row(
                "INSERT INTO task_relevance (t, name, value, change) VALUES (?1, ?2, ?3, 'value')",
                vec![real(t), text(name), real(value)],
            )?;
            // The change moved the task relevance of every live event it concerns.
            let ids: Vec<EventId> = ses.events().map(|e| e.id).collect();
            for id in ids {
                w.write_factors(t, ses, id)?;
            }
            w.write_state(t, ses)
        })
    }

    fn scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        self.guard(|w| w.write_scan(t, ses, scan))
    }

    fn focus_changed(&mut self, t: f64, focus: Option<&Focus>) -> Result<(), ObserverError> {
        self.guard(|w| w.write_focus(t, focus))
    }

    fn binding_changed(&mut self, t: f64, binding: Option<&Binding>) -> Result<(), ObserverError> {
        self.guard(|w| w.write_binding(t, binding))
    }

    fn world(&mut self, t: f64, sim: &Simulation) -> Result<(), ObserverError> {
        self.guard(|w| w.write_pose(t, sim))
    }

    fn sync(&mut self) -> Result<(), ObserverError> {
        DbWriter::sync(self).map_err(ObserverError::new)
    }
}

/// Serialising an option set to JSON without naming its type.
mod erased {
    pub(super) trait Json {
        fn to_json(&self) -> Result<String, String>;
    }

    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> Result<String, String> {
            serde_json::to_string(self).map_err(|e| e.to_string())
        }
    }
}
