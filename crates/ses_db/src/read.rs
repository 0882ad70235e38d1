//! Reading a database back: what it holds ([`Info`]), and the SES at any time of its run
//! ([`Database::snapshot_at`], [`Database::restore`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rusqlite::{Connection, OptionalExtension, params};
use ses_core::{
    BindingOptions, DecayClass, Event, EventId, HistoryEntry, InhibitionState, LiveEvent, NodeId, RejectionCounts, Ses,
    SesOptions, Snapshot, Task,
};

use crate::error::{AtPath, DbError};
use crate::schema::{self, has_table};

/// An SES database opened for reading.
#[derive(Debug)]
pub struct Database {
    conn: Connection,
    path: PathBuf,
    version: i64,
}

/// What a database holds: `ses db info`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Info {
    /// The file.
    pub path: PathBuf,
    /// Its schema version.
    pub schema_version: i64,
    /// The scenario's name.
    pub scenario: Option<String>,
    /// The seed.
    pub seed: Option<String>,
    /// `running` (being written, or killed), `complete` or `failed`.
    pub status: Option<String>,
    /// Events registered.
    pub events: u64,
    /// Of which purged.
    pub purged: u64,
    /// Inputs refused (0 in a file of schema version 1, which did not keep them).
    pub rejected: u64,
    /// Scans committed (0 in a file of schema version 1).
    pub scans: u64,
    /// Focus changes.
    pub focus_changes: u64,
    /// Bindings (changes of the bound group).
    pub bindings: u64,
    /// Task definitions and changes.
    pub task_rows: u64,
    /// Rows of the Attention table.
    pub attention_rows: u64,
    /// Dome nodes.
    pub nodes: u64,
    /// The first and last times recorded (registrations and scans), seconds.
    pub time_span: Option<(f64, f64)>,
}

impl Database {
    /// Opens an SES database for reading (of this schema version or an older one).
    ///
    /// # Errors
    /// [`DbError::NotSes`] for a file that is not one, [`DbError::Newer`] for one of a newer
    /// schema, SQLite's (a missing file): the file is never written to.
    pub fn open_read_only(path: &Path) -> Result<Self, DbError> {
        if !path.exists() {
            return Err(DbError::Io {
                path: path.to_owned(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
            });
        }
        let (conn, version) = schema::open_read_only(path)?;
        Ok(Self { conn, path: path.to_owned(), version })
    }

    /// Opens an SES database for writing, migrating a file of an older schema version to
    /// this one first (in one transaction).
    ///
    /// # Errors
    /// As [`Database::open_read_only`], and SQLite's for a file that cannot be written.
    pub fn open_and_migrate(path: &Path) -> Result<Self, DbError> {
        let conn = schema::open_for_writing(path)?;
        Ok(Self { conn, path: path.to_owned(), version: schema::SCHEMA_VERSION })
    }

    /// The connection, for queries of the caller's own.
    #[must_use]
    pub fn connection(&self) -> &Connection {
        &self.conn
    }

    /// The file's schema version.
    #[must_use]
    pub fn schema_version(&self) -> i64 {
        self.version
    }

    fn data(&self, what: String) -> DbError {
        DbError::Data { path: self.path.clone(), what }
    }

    /// A value of the `meta` table.
    ///
    /// # Errors
    /// SQLite's.
    pub fn meta(&self, key: &str) -> Result<Option<String>, DbError> {
        self.conn.query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0)).optional().at(&self.path)
    }

    fn count(&self, sql: &str) -> Result<u64, DbError> {
        let n: i64 = self.conn.query_row(sql, [], |r| r.get(0)).at(&self.path)?;
        Ok(u64::try_from(n).unwrap_or(0))
    }

    fn count_if(&self, table: &str, sql: &str) -> Result<u64, DbError> {
        if has_table(&self.conn, table) { self.count(sql) } else { Ok(0) }
    }

    /// Schema version, counts and time span.
    ///
    /// # Errors
    /// SQLite's, naming the file.
    pub fn info(&self) -> Result<Info, DbError> {
        let span: (Option<f64>, Option<f64>) = self
            .conn
            .query_row(
                "SELECT MIN(t), MAX(t) FROM (SELECT t_registered AS t FROM ses UNION ALL SELECT t FROM focus)",
                [],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .at(&self.path)?;
        Ok(Info {
            path: self.path.clone(),
            schema_version: self.version,
            scenario: self.meta("scenario")?,
            seed: self.meta("seed")?,
            status: self.meta("status")?,
            events: self.count("SELECT COUNT(*) FROM ses")?,
            purged: self.count("SELECT COUNT(*) FROM ses WHERE purged_at IS NOT NULL")?,
            rejected: self.count_if("rejected", "SELECT COUNT(*) FROM rejected")?,
            scans: self.count_if("scans", "SELECT COUNT(*) FROM scans")?,
            focus_changes: self.count("SELECT COUNT(*) FROM focus")?,
            bindings: self.count("SELECT COUNT(*) FROM bindings WHERE node IS NOT NULL")?,
            task_rows: self.count("SELECT COUNT(*) FROM task_relevance")?,
            attention_rows: self.count("SELECT COUNT(*) FROM attention")?,
            nodes: self.count("SELECT COUNT(*) FROM nodes")?,
            time_span: span.0.zip(span.1),
        })
    }

    /// The last time the file records the SES at (a registration, a task change, a scan):
    /// where a service restarted on it resumes. `None` for an empty journal.
    ///
    /// # Errors
    /// SQLite's.
    pub fn last_time(&self) -> Result<Option<f64>, DbError> {
        self.clock_at(f64::MAX)
    }

    /// The SES's clock at `t`: the last time by `t` it moved to (a registration, a task
    /// change, a scan; a refused input does not move it).
    fn clock_at(&self, t: f64) -> Result<Option<f64>, DbError> {
        let scans = if has_table(&self.conn, "scans") { "scans" } else { "focus" };
        self.conn
            .query_row(
                &format!(
                    "SELECT MAX(t) FROM (SELECT MAX(t_registered) AS t FROM ses WHERE t_registered <= ?1 \
                     UNION ALL SELECT MAX(t) FROM {scans} WHERE t <= ?1 \
                     UNION ALL SELECT MAX(t) FROM task_relevance WHERE change = 'value' AND t <= ?1)"
                ),
                [t],
                |r| r.get(0),
            )
            .at(&self.path)
    }

    /// The options the run's SES had.
    ///
    /// # Errors
    /// [`DbError::Data`] when `meta` lacks them or they do not parse.
    pub fn options(&self) -> Result<(SesOptions, BindingOptions), DbError> {
        let read = |key: &str| -> Result<String, DbError> {
            self.meta(key)?.ok_or_else(|| self.data(format!("meta has no `{key}`")))
        };
        let ses =
            serde_json::from_str(&read("ses_options")?).map_err(|e| self.data(format!("meta.ses_options: {e}")))?;
        let binding = serde_json::from_str(&read("binding_options")?)
            .map_err(|e| self.data(format!("meta.binding_options: {e}")))?;
        Ok((ses, binding))
    }

    /// The SES rebuilt at time `t` of the run: every event registered by `t` and not purged
    /// by then, as binding had left it; the History table, tasks, inhibition of return and
    /// decay bookkeeping as they were after everything that happened at `t` (the scan at
    /// `t` included). Continuing it with the run's inputs after `t` gives the run's outputs.
    ///
    /// # Errors
    /// [`DbError::Data`] for rows that do not read back, [`DbError::Restore`] when the SES
    /// refuses the state, SQLite's.
    pub fn restore(&self, t: f64) -> Result<Ses, DbError> {
        let (options, binding) = self.options()?;
        let snapshot = self.snapshot_at(t, &options)?;
        Ses::restore(options, binding, snapshot).map_err(|source| DbError::Restore {
            path: self.path.clone(),
            t,
            source,
        })
    }

    /// The snapshot [`Database::restore`] restores, read from the tables.
    ///
    /// # Errors
    /// As [`Database::restore`].
    pub fn snapshot_at(&self, t: f64, options: &SesOptions) -> Result<Snapshot, DbError> {
        if !t.is_finite() {
            return Err(self.data(format!("restore time {t}: expected a finite time")));
        }
        let path = &self.path;
        let next_id: Option<i64> =
            self.conn.query_row("SELECT MAX(id) FROM ses WHERE t_registered <= ?1", [t], |r| r.get(0)).at(path)?;
        let next_id = next_id.map_or(0, |id| id as u64 + 1);
        let events = self.live_events(t)?;
        let history = self.history_at(t, options)?;
        let tasks = self.tasks_at(t)?;
        let inhibition: InhibitionState = self.state_at(t, "inhibition")?.unwrap_or_default();
        let decay_classes: Vec<DecayClass> = self.state_at(t, "decay_classes")?.unwrap_or_default();
        let decay_epochs: Vec<(NodeId, f64)> = self.state_at(t, "decay_epochs")?.unwrap_or_default();
        let rejected = self.rejected_at(t)?;
        let clock = self.clock_at(t)?;
        let now = clock.unwrap_or(f64::NEG_INFINITY);
        Ok(Snapshot { t: now, next_id, events, history, tasks, inhibition, decay_classes, decay_epochs, rejected })
    }

    fn live_events(&self, t: f64) -> Result<Vec<LiveEvent>, DbError> {
        let path = &self.path;
        let changes = has_table(&self.conn, "event_changes");
        let mut attributes: BTreeMap<i64, BTreeMap<String, String>> = BTreeMap::new();
        {
            let mut stmt = self
                .conn
                .prepare(
                    "SELECT a.event, a.key, a.value FROM attributes a JOIN ses e ON e.id = a.event \
                     WHERE e.t_registered <= ?1 AND (e.purged_at IS NULL OR e.purged_at > ?1)",
                )
                .at(path)?;
            let rows =
                stmt.query_map([t], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?, r.get(2)?))).at(path)?;
            for row in rows {
                let (id, k, v) = row.at(path)?;
                attributes.entry(id).or_default().insert(k, v);
            }
        }
        let sql = format!(
            "SELECT id, spm, sensor, identifier, tags, az, el, range, verge, node, t_detect, t_registered, age_limit, \
             confidence, habituation_count, habituation, source, {} FROM ses e \
             WHERE t_registered <= ?1 AND (purged_at IS NULL OR purged_at > ?1) ORDER BY id",
            if changes {
                "(SELECT json_array(age_limit, boosted, applied_age_rules) FROM event_changes c \
                 WHERE c.event = e.id AND c.t <= ?1 ORDER BY c.t DESC LIMIT 1)"
            } else {
                "NULL"
            }
        );
        let mut stmt = self.conn.prepare(&sql).at(path)?;
        let mut rows = stmt.query([t]).at(path)?;
        let mut events = Vec::new();
        while let Some(r) = rows.next().at(path)? {
            let id: i64 = r.get(0).at(path)?;
            let bad = |what: String| self.data(format!("ses row {id}: {what}"));
            let tags: String = r.get(4).at(path)?;
            let tags: Vec<String> = serde_json::from_str(&tags).map_err(|e| bad(format!("tags: {e}")))?;
            let node: i64 = r.get(9).at(path)?;
            let node = u32::try_from(node)
                .ok()
                .and_then(|n| NodeId::try_from(n).ok())
                .ok_or_else(|| bad(format!("node {node}")))?;
            let id = u64::try_from(id).ok().and_then(|i| EventId::try_from(i).ok()).ok_or_else(|| bad("id".into()))?;
            let change: Option<String> = r.get(17).at(path)?;
            let (mut age_limit_secs, mut boosted, mut rules): (f64, bool, u64) = (r.get(12).at(path)?, false, 0);
            if let Some(change) = change {
                let (limit, b, applied): (f64, i64, i64) =
                    serde_json::from_str(&change).map_err(|e| bad(format!("event_changes: {e}")))?;
                (age_limit_secs, boosted, rules) = (limit, b != 0, applied as u64);
            }
            let habituation_count: i64 = r.get(14).at(path)?;
            let event = Event {
                id,
                spm: r.get(1).at(path)?,
                sensor: r.get(2).at(path)?,
                identifier: r.get(3).at(path)?,
                tags,
                az_deg: r.get(5).at(path)?,
                el_deg: r.get(6).at(path)?,
                range_m: r.get(7).at(path)?,
                verge_deg: r.get(8).at(path)?,
                confidence: r.get(13).at(path)?,
                t_detect: r.get(10).at(path)?,
                t_posted: r.get(11).at(path)?,
                age_limit_secs,
                node,
                attributes: attributes.remove(&(id.get() as i64)).unwrap_or_default(),
                source: r.get(16).at(path)?,
                habituation_count: u32::try_from(habituation_count).map_err(|_| bad("habituation_count".into()))?,
                habituation: r.get(15).at(path)?,
                boosted,
            };
            events.push(LiveEvent { event, applied_age_rules: rules });
        }
        Ok(events)
    }

    /// Each SPM's last event registered by `t` (purged or not): the History table then.
    fn history_at(&self, t: f64, options: &SesOptions) -> Result<Vec<HistoryEntry>, DbError> {
        let path = &self.path;
        let mut stmt = self
            .conn
            .prepare(
                "SELECT spm, node, identifier, confidence, t_detect, t_registered, habituation_count, id FROM ses \
                 WHERE id IN (SELECT MAX(id) FROM ses WHERE t_registered <= ?1 GROUP BY spm) ORDER BY spm",
            )
            .at(path)?;
        let rows = stmt
            .query_map([t], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, Option<String>>(2)?,
                    r.get::<_, f64>(3)?,
                    r.get::<_, f64>(4)?,
                    r.get::<_, f64>(5)?,
                    r.get::<_, i64>(6)?,
                    r.get::<_, i64>(7)?,
                ))
            })
            .at(path)?;
        // The reading that began each SPM's current streak: its last event with a count of 0,
        // at or before its last event (the id bounds the index's walk).
        let mut anchors = self
            .conn
            .prepare(
                "SELECT az, el FROM ses WHERE spm = ?1 AND id <= ?2 AND habituation_count = 0 \
                 ORDER BY id DESC LIMIT 1",
            )
            .at(path)?;
        let mut history = Vec::new();
        for row in rows {
            let (spm, node, identifier, confidence, t_detect, t_posted, count, last) = row.at(path)?;
            let anchor = anchors
                .query_row(params![spm, last], |r| Ok((r.get::<_, f64>(0)?, r.get::<_, Option<f64>>(1)?)))
                .optional()
                .at(path)?;
            let node = u32::try_from(node)
                .ok()
                .and_then(|n| NodeId::try_from(n).ok())
                .ok_or_else(|| self.data(format!("history of {spm}: node {node}")))?;
            // The band exactly as the pre-filter computes it.
            let band = (confidence / options.habituation.confidence_band).floor() as i64;
            let count = u32::try_from(count).map_err(|_| self.data(format!("history of {spm}: count {count}")))?;
            let (anchor_az_deg, anchor_el_deg) = (anchor.map(|(az, _)| az), anchor.and_then(|(_, el)| el));
            history.push(HistoryEntry {
                spm,
                node,
                identifier,
                band,
                t_detect,
                t_posted,
                count,
                anchor_az_deg,
                anchor_el_deg,
            });
        }
        Ok(history)
    }

    /// The task table after every definition and change by `t`, replayed in order.
    fn tasks_at(&self, t: f64) -> Result<Vec<Task>, DbError> {
        let path = &self.path;
        let mut stmt = self
            .conn
            .prepare("SELECT t, name, words, value, change FROM task_relevance WHERE t IS NULL OR t <= ?1 ORDER BY row")
            .at(path)?;
        let rows = stmt
            .query_map([t], |r| {
                Ok((
                    r.get::<_, Option<f64>>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, Option<String>>(2)?,
                    r.get::<_, Option<f64>>(3)?,
                    r.get::<_, String>(4)?,
                ))
            })
            .at(path)?;
        let mut tasks: Vec<Task> = Vec::new();
        for row in rows {
            let (at, name, words, value, change) = row.at(path)?;
            let i = match tasks.iter().position(|task| task.name == name) {
                Some(i) => i,
                None => {
                    tasks.push(Task {
                        name: name.clone(),
                        words: Vec::new(),
                        value: 0.0,
                        changed_at: f64::NEG_INFINITY,
                    });
                    tasks.len() - 1
                }
            };
            if change == "define" {
                let words = words.unwrap_or_else(|| "[]".into());
                tasks[i].words =
                    serde_json::from_str(&words).map_err(|e| self.data(format!("task_relevance of {name}: {e}")))?;
            } else if let Some(value) = value
                && tasks[i].value != value
            {
                tasks[i].value = value;
                tasks[i].changed_at = at.unwrap_or(f64::NEG_INFINITY);
            }
        }
        Ok(tasks)
    }

    /// The latest `restore_state` value of `kind` at or before `t`.
    fn state_at<T: serde::de::DeserializeOwned>(&self, t: f64, kind: &str) -> Result<Option<T>, DbError> {
        if !has_table(&self.conn, "restore_state") {
            return Ok(None);
        }
        let value: Option<String> = self
            .conn
            .query_row(
                "SELECT value FROM restore_state WHERE kind = ?1 AND t <= ?2 ORDER BY t DESC, rowid DESC LIMIT 1",
                params![kind, t],
                |r| r.get(0),
            )
            .optional()
            .at(&self.path)?;
        value.map(|v| serde_json::from_str(&v).map_err(|e| self.data(format!("restore_state {kind}: {e}")))).transpose()
    }

    /// Refused inputs counted by kind, by `t` (task changes refused are not the SES's).
    fn rejected_at(&self, t: f64) -> Result<RejectionCounts, DbError> {
        if !has_table(&self.conn, "rejected") {
            return Ok(RejectionCounts::default());
        }
        let mut stmt = self
            .conn
            .prepare("SELECT reason_kind, COUNT(*) FROM rejected WHERE t <= ?1 AND spm != 'task' GROUP BY reason_kind")
            .at(&self.path)?;
        let rows = stmt.query_map([t], |r| Ok((r.get::<_, String>(0)?, r.get::<_, i64>(1)?))).at(&self.path)?;
        let mut counts = serde_json::Map::new();
        for row in rows {
            let (kind, n) = row.at(&self.path)?;
            counts.insert(kind, n.into());
        }
        serde_json::from_value(serde_json::Value::Object(counts)).map_err(|e| self.data(format!("rejected: {e}")))
    }
}
