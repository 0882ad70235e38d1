//! Writing a run into the database as it goes: [`DbWriter`] watches the run (it is an
//! [`Observer`]) and commits one transaction per attention scan.

use std::path::{Path, PathBuf};

use rusqlite::{Connection, params};
use rustc_hash::{FxHashMap, FxHashSet};
use ses_core::{Binding, BindingOptions, EventId, Focus, Scan, Ses, SesOptions};
use ses_sim::runner::{Observer, ObserverError, RunSummary};
use ses_sim::scenario::Scenario;
use ses_sim::sim::Simulation;

use crate::error::{AtPath, DbError};
use crate::schema::{self, SCHEMA_VERSION};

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

/// The `restore_state` kinds.
const INHIBITION: &str = "inhibition";
const DECAY_CLASSES: &str = "decay_classes";
const DECAY_EPOCHS: &str = "decay_epochs";

/// Linear-decay epochs are all 0 before this time (see `ses_core`'s salience field): no
/// journal of them is needed until then.
const FIRST_EPOCH_SECS: f64 = 1024.0;

/// Writes a run into an SES database: an [`Observer`] to hand to [`ses_sim::runner::run`]
/// or [`ses_sim::runner::Run`] (beside others, through a small forwarding observer), then
/// [`DbWriter::finish`]. Everything up to each scan is committed with it.
///
/// An error while writing (a full disk, a file made read-only) stops the run with an error
/// naming the file; what was committed before stays readable.
pub struct DbWriter {
    conn: Connection,
    path: PathBuf,
    info: RunInfo,
    /// The first error of a hook that cannot return one, reported by the next that can.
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
    /// The `restore_state` values last written, by kind.
    state: FxHashMap<&'static str, String>,
    /// The confidence band's width, for the History table's bands.
    confidence_band: f64,
}

impl std::fmt::Debug for DbWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DbWriter").field("path", &self.path).finish_non_exhaustive()
    }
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
        conn.set_prepared_statement_cache_capacity(64);
        let confidence_band = info.ses.habituation.confidence_band;
        let mut writer = Self {
            conn,
            path: path.to_owned(),
            info,
            deferred: None,
            factors: FxHashMap::default(),
            changes: FxHashMap::default(),
            kernels: FxHashSet::default(),
            attention: Vec::new(),
            pose: Vec::new(),
            state: FxHashMap::default(),
            confidence_band,
        };
        writer.write_meta()?;
        Ok(writer)
    }

    /// The file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write_meta(&mut self) -> Result<(), DbError> {
        let path = self.path.clone();
        let json = |v: &dyn erased::Json| v.to_json().map_err(|e| DbError::Data { path: path.clone(), what: e });
        let rows = [
            ("schema_version", SCHEMA_VERSION.to_string()),
            ("created_by", format!("ses {}", env!("CARGO_PKG_VERSION"))),
            ("scenario", self.info.scenario.clone()),
            ("scenario_text", self.info.scenario_text.clone().unwrap_or_default()),
            ("seed", self.info.seed.to_string()),
            ("ses_options", json(&self.info.ses)?),
            ("binding_options", json(&self.info.binding)?),
            ("status", "running".into()),
        ];
        let tx = self.conn.transaction().at(&self.path)?;
        for (key, value) in rows {
            tx.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?1, ?2)", params![key, value]).at(&self.path)?;
        }
        tx.commit().at(&self.path)
    }

    /// Ends the run: its counts and `status = 'complete'` in `meta`, and the last commit.
    ///
    /// # Errors
    /// SQLite's, naming the file.
    pub fn finish(mut self, summary: &RunSummary) -> Result<PathBuf, DbError> {
        if let Some(e) = self.deferred.take() {
            return Err(e);
        }
        let counts = serde_json::to_string(&summary.counts).unwrap_or_default();
        self.set_meta(&[("status", "complete"), ("counts", &counts), ("duration", &summary.sim_secs.to_string())])?;
        Ok(self.path)
    }

    /// Ends a run that failed: `status = 'failed'` and the reason in `meta`, beside every scan
    /// committed before.
    ///
    /// # Errors
    /// SQLite's, naming the file.
    pub fn fail(mut self, reason: &str) -> Result<PathBuf, DbError> {
        self.set_meta(&[("status", "failed"), ("failure", reason)])?;
        Ok(self.path)
    }

    fn set_meta(&mut self, rows: &[(&str, &str)]) -> Result<(), DbError> {
        let path = self.path.clone();
        if !self.conn.is_autocommit() {
            self.conn.execute_batch("COMMIT").at(&path)?;
        }
        let tx = self.conn.transaction().at(&path)?;
        for (key, value) in rows {
            tx.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?1, ?2)", params![key, value]).at(&path)?;
        }
        tx.commit().at(&path)?;
        self.conn.execute_batch("PRAGMA wal_checkpoint(PASSIVE)").at(&path)
    }

    /// Opens the transaction the next scan commits, if none is open.
    fn begin(&mut self) -> Result<(), DbError> {
        if self.conn.is_autocommit() {
            self.conn.execute_batch("BEGIN").at(&self.path)?;
        }
        Ok(())
    }

    fn commit(&mut self) -> Result<(), DbError> {
        if !self.conn.is_autocommit() {
            self.conn.execute_batch("COMMIT").at(&self.path)?;
        }
        Ok(())
    }

    /// Runs `f`, keeping its error for the caller or, from a hook that cannot return one, for
    /// the next hook that can.
    fn guard(&mut self, f: impl FnOnce(&mut Self) -> Result<(), DbError>) -> Result<(), ObserverError> {
        if let Some(e) = self.deferred.take() {
            return Err(ObserverError::new(e));
        }
        f(self).map_err(ObserverError::new)
    }

    fn defer(&mut self, f: impl FnOnce(&mut Self) -> Result<(), DbError>) {
        if self.deferred.is_none()
            && let Err(e) = f(self)
        {
            self.deferred = Some(e);
        }
    }

    fn write_nodes(&mut self, ses: &Ses) -> Result<(), DbError> {
        let dome = ses.dome();
        let mut insert = self
            .conn
            .prepare_cached("INSERT OR REPLACE INTO nodes (id, i, j, az, el, neighbours) VALUES (?1, ?2, ?3, ?4, ?5, ?6)")
            .at(&self.path)?;
        for id in dome.node_ids() {
            let node = dome.node(id);
            let neighbours: Vec<u32> = dome.neighbours(id).iter().map(|n| n.get()).collect();
            let neighbours = serde_json::to_string(&neighbours).unwrap_or_default();
            insert.execute(params![id.get(), node.ring, node.rank, node.az_deg, node.el_deg, neighbours]).at(&self.path)?;
        }
        Ok(())
    }

    fn write_tasks(&mut self, ses: &Ses) -> Result<(), DbError> {
        let mut insert = self
            .conn
            .prepare_cached("INSERT INTO task_relevance (t, name, words, value, change) VALUES (NULL, ?1, ?2, ?3, 'define')")
            .at(&self.path)?;
        for task in ses.tasks() {
            let words = serde_json::to_string(&task.words).unwrap_or_default();
            insert.execute(params![task.name, words, task.value]).at(&self.path)?;
        }
        Ok(())
    }

    fn write_event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), DbError> {
        let Some(e) = ses.event(id) else { return Ok(()) };
        let Some(spread) = ses.spread(id) else { return Ok(()) };
        // A shared spread's key; an event's own spread is keyed by its id, negated (ids of
        // shared rows are kernel << 32 | node, never negative).
        let key = spread.shared.map_or(-(id.get() as i64) - 1, |k| k as i64);
        let path = self.path.clone();
        if spread.shared.is_none() || self.kernels.insert(key as u64) {
            let mut insert = self
                .conn
                .prepare_cached("INSERT OR IGNORE INTO kernels (spread, node, weight) VALUES (?1, ?2, ?3)")
                .at(&path)?;
            for (node, w) in &spread.weights {
                insert.execute(params![key, node.get(), w]).at(&path)?;
            }
        }
        let tags = serde_json::to_string(&e.tags).unwrap_or_default();
        self.conn
            .prepare_cached(
                "INSERT INTO ses (id, spm, sensor, identifier, tags, az, el, range, verge, node, t_detect, \
                 t_registered, latency, age_limit, confidence, habituation_count, habituation, source, spread) \
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19)",
            )
            .at(&path)?
            .execute(params![
                id.get() as i64,
                e.spm,
                e.sensor,
                e.identifier,
                tags,
                e.az_deg,
                e.el_deg,
                e.range_m,
                e.verge_deg,
                e.node.get(),
                e.t_detect,
                e.t_posted,
                e.t_posted - e.t_detect,
                e.age_limit_secs,
                e.confidence,
                e.habituation_count,
                e.habituation,
                e.source,
                key,
            ])
            .at(&path)?;
        if !e.attributes.is_empty() {
            let mut insert =
                self.conn.prepare_cached("INSERT INTO attributes (event, key, value) VALUES (?1, ?2, ?3)").at(&path)?;
            for (k, v) in &e.attributes {
                insert.execute(params![id.get() as i64, k, v]).at(&path)?;
            }
        }
        let band = (e.confidence / self.confidence_band).floor();
        self.conn
            .prepare_cached(
                "INSERT OR REPLACE INTO history (spm, event, node, identifier, band, t_detect, t_posted, count) \
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
            )
            .at(&path)?
            .execute(params![
                e.spm,
                id.get() as i64,
                e.node.get(),
                e.identifier,
                band as i64,
                e.t_detect,
                e.t_posted,
                e.habituation_count
            ])
            .at(&path)?;
        self.write_factors(t, ses, id)?;
        self.write_state(t, ses)
    }

    /// An `event_factors` row when the event's multipliers differ from those last written.
    fn write_factors(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), DbError> {
        let (Some(f), Some(e)) = (ses.activation_factors(id), ses.event(id)) else { return Ok(()) };
        let bits = (f.incidence.to_bits(), f.task_relevance.to_bits());
        if self.factors.insert(id, bits) == Some(bits) {
            return Ok(());
        }
        self.conn
            .prepare_cached(
                "INSERT OR REPLACE INTO event_factors (event, t, incidence, task_relevance, habituation) \
                 VALUES (?1, ?2, ?3, ?4, ?5)",
            )
            .at(&self.path)?
            .execute(params![id.get() as i64, t, f.incidence, f.task_relevance, e.habituation])
            .at(&self.path)?;
        Ok(())
    }

    /// An `event_changes` row when binding changed the event's age limit, boost or rules.
    fn write_changes(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), DbError> {
        let (Some(e), Some(rules)) = (ses.event(id), ses.applied_age_rules(id)) else { return Ok(()) };
        let now = (e.age_limit_secs.to_bits(), e.boosted, rules);
        let before = self.changes.get(&id).copied().unwrap_or((now.0, false, 0));
        if before == now && self.changes.contains_key(&id) || (!self.changes.contains_key(&id) && !e.boosted && rules == 0) {
            return Ok(());
        }
        self.changes.insert(id, now);
        self.conn
            .prepare_cached(
                "INSERT OR REPLACE INTO event_changes (event, t, age_limit, boosted, applied_age_rules) \
                 VALUES (?1, ?2, ?3, ?4, ?5)",
            )
            .at(&self.path)?
            .execute(params![id.get() as i64, t, e.age_limit_secs, e.boosted, rules as i64])
            .at(&self.path)?;
        Ok(())
    }

    /// `restore_state` rows for the parts of the SES's state that changed since last written.
    fn write_state(&mut self, t: f64, ses: &Ses) -> Result<(), DbError> {
        let mut parts: Vec<(&'static str, String)> = Vec::new();
        if ses.options().inhibition.on {
            parts.push((INHIBITION, serde_json::to_string(&ses.inhibition_state()).unwrap_or_default()));
        }
        if ses.options().decay == ses_core::Decay::Exponential {
            parts.push((DECAY_CLASSES, serde_json::to_string(&ses.decay_classes()).unwrap_or_default()));
        } else if ses.now() >= FIRST_EPOCH_SECS {
            parts.push((DECAY_EPOCHS, serde_json::to_string(&ses.decay_epochs()).unwrap_or_default()));
        }
        for (kind, value) in parts {
            if self.state.get(kind) == Some(&value) {
                continue;
            }
            self.conn
                .prepare_cached("INSERT INTO restore_state (t, kind, value) VALUES (?1, ?2, ?3)")
                .at(&self.path)?
                .execute(params![t, kind, value])
                .at(&self.path)?;
            self.state.insert(kind, value);
        }
        Ok(())
    }

    fn write_scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), DbError> {
        let salience = ses.salience();
        if self.attention.len() != salience.len() {
            self.attention = vec![0.0; salience.len()];
        }
        {
            let mut insert = self
                .conn
                .prepare_cached("INSERT OR REPLACE INTO attention (t, node, salience) VALUES (?1, ?2, ?3)")
                .at(&self.path)?;
            for (k, (&now, last)) in salience.iter().zip(self.attention.iter_mut()).enumerate() {
                if now.to_bits() != last.to_bits() {
                    insert.execute(params![t, k as i64, now]).at(&self.path)?;
                    *last = now;
                }
            }
        }
        if let Some(binding) = &scan.binding {
            for &id in &binding.events {
                self.write_changes(t, ses, id)?;
                self.write_factors(t, ses, id)?;
            }
        }
        self.write_state(t, ses)?;
        self.conn
            .prepare_cached("INSERT OR REPLACE INTO scans (t) VALUES (?1)")
            .at(&self.path)?
            .execute(params![t])
            .at(&self.path)?;
        self.commit()?;
        self.begin()
    }

    fn write_focus(&mut self, t: f64, focus: Option<&Focus>) -> Result<(), DbError> {
        let path = self.path.clone();
        let (node, az, el, salience) = match focus {
            Some(f) => (Some(f.node.get()), Some(f.az_deg), Some(f.el_deg), f.salience),
            None => (None, None, None, 0.0),
        };
        self.conn
            .prepare_cached("INSERT INTO focus (t, node, az, el, salience) VALUES (?1, ?2, ?3, ?4, ?5)")
            .at(&path)?
            .execute(params![t, node, az, el, salience])
            .at(&path)?;
        let focus_id = self.conn.last_insert_rowid();
        if let Some(f) = focus {
            let mut insert = self
                .conn
                .prepare_cached("INSERT INTO focus_contributors (focus, event, share) VALUES (?1, ?2, ?3)")
                .at(&path)?;
            for c in &f.contributors {
                insert.execute(params![focus_id, c.event.get() as i64, c.share]).at(&path)?;
            }
        }
        Ok(())
    }

    fn write_binding(&mut self, t: f64, binding: Option<&Binding>) -> Result<(), DbError> {
        let path = self.path.clone();
        let (node, first, last) = match binding {
            Some(b) => (Some(b.node.get()), Some(b.t_first), Some(b.t_last)),
            None => (None, None, None),
        };
        self.conn
            .prepare_cached("INSERT INTO bindings (t, node, t_first, t_last) VALUES (?1, ?2, ?3, ?4)")
            .at(&path)?
            .execute(params![t, node, first, last])
            .at(&path)?;
        let binding_id = self.conn.last_insert_rowid();
        if let Some(b) = binding {
            let mut insert =
                self.conn.prepare_cached("INSERT OR IGNORE INTO binding_events (binding, event) VALUES (?1, ?2)").at(&path)?;
            for id in &b.events {
                insert.execute(params![binding_id, id.get() as i64]).at(&path)?;
            }
        }
        Ok(())
    }

    fn write_pose(&mut self, t: f64, sim: &Simulation) -> Result<(), DbError> {
        let joints = sim.joint_positions();
        if self.pose.len() != joints.len() {
            self.pose = vec![f64::NAN; joints.len()];
        }
        let mut insert = self
            .conn
            .prepare_cached("INSERT OR REPLACE INTO robot_pose (t, joint, position) VALUES (?1, ?2, ?3)")
            .at(&self.path)?;
        for ((name, position), last) in joints.iter().zip(self.pose.iter_mut()) {
            if position.to_bits() != last.to_bits() {
                insert.execute(params![t, name, position]).at(&self.path)?;
                *last = *position;
            }
        }
        Ok(())
    }
}

impl Observer for DbWriter {
    fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        self.guard(|w| {
            w.begin()?;
            w.write_nodes(ses)?;
            w.write_tasks(ses)?;
            w.commit()?;
            w.begin()
        })
    }

    fn warning(&mut self, message: &str) {
        self.defer(|w| {
            w.begin()?;
            w.conn
                .prepare_cached("INSERT INTO warnings (t, message) VALUES (0, ?1)")
                .at(&w.path)?
                .execute([message])
                .at(&w.path)?;
            Ok(())
        });
    }

    fn rejected(&mut self, t: f64, spm: &str, kind: &'static str, reason: &str) {
        self.defer(|w| {
            w.begin()?;
            w.conn
                .prepare_cached("INSERT INTO rejected (t, spm, reason_kind, reason) VALUES (?1, ?2, ?3, ?4)")
                .at(&w.path)?
                .execute(params![t, spm, kind, reason])
                .at(&w.path)?;
            Ok(())
        });
    }

    fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        self.guard(|w| {
            w.begin()?;
            w.write_event(t, ses, id)
        })
    }

    fn purge(&mut self, t: f64, ids: &[EventId]) -> Result<(), ObserverError> {
        self.guard(|w| {
            w.begin()?;
            let mut update = w.conn.prepare_cached("UPDATE ses SET purged_at = ?1 WHERE id = ?2").at(&w.path)?;
            for id in ids {
                update.execute(params![t, id.get() as i64]).at(&w.path)?;
                w.factors.remove(id);
                w.changes.remove(id);
            }
            Ok(())
        })
    }

    fn task(&mut self, t: f64, ses: &Ses, name: &str, value: f64) -> Result<(), ObserverError> {
        self.guard(|w| {
            w.begin()?;
            w.conn
                .prepare_cached("INSERT INTO task_relevance (t, name, value, change) VALUES (?1, ?2, ?3, 'value')")
                .at(&w.path)?
                .execute(params![t, name, value])
                .at(&w.path)?;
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
        self.guard(|w| {
            w.begin()?;
            w.write_pose(t, sim)
        })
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
