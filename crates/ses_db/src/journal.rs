//! Applying the rows a run's [`crate::DbWriter`] builds: statements kept prepared, the
//! `ses` rows inserted many to a statement, History rows and purges gathered until the
//! scan's commit, one transaction per commit.

use rusqlite::types::Value;
use rusqlite::{Connection, params_from_iter};
use rustc_hash::FxHashMap;

use crate::error::{AtPath, DbError};
use crate::schema;

/// What the writer applies.
pub(crate) enum Msg {
    /// One row: a statement and its parameters.
    Row(&'static str, Vec<Value>),
    /// A row of the `ses` table ([`SES_COLUMNS`] values), inserted with others at once.
    Event(Vec<Value>),
    /// An event purged at a time: `ses.purged_at` set, with the others of the scan at once.
    Purge(i64, f64),
    /// Commit what came since the last commit (a scan's end).
    Commit,
    /// Commit, make the indexes, set these `meta` rows and checkpoint: the run's end.
    End(Vec<(String, String)>),
}

/// The columns of a `ses` row, in the order [`Msg::Event`] gives them.
pub(crate) const SES_COLUMNS: &str = "id, spm, sensor, identifier, tags, az, el, range, verge, node, t_detect, \
     t_registered, latency, age_limit, confidence, habituation_count, habituation, source, spread, incidence, \
     task_relevance";
const SES_WIDTH: usize = 21;
/// `ses` rows inserted by one statement: SQLite's per-statement work, paid once for them all.
const EVENT_BATCH: usize = 32;

/// What waits to be written at once.
pub(crate) struct Pending {
    /// SPM -> its last History row, taken from its last `ses` row.
    history: FxHashMap<String, Vec<Value>>,
    /// The confidence band's width, for the History rows' bands.
    confidence_band: f64,
    /// `ses` rows.
    events: Vec<Vec<Value>>,
    /// (id, time) of purged events.
    purges: Vec<(i64, f64)>,
}

impl Pending {
    pub(crate) fn new(confidence_band: f64) -> Self {
        Self { history: FxHashMap::default(), confidence_band, events: Vec::new(), purges: Vec::new() }
    }
}

/// Applies one message (after `End`, the connection is done with).
pub(crate) fn apply(
    conn: &mut Connection,
    path: &std::path::Path,
    msg: Msg,
    pending: &mut Pending,
) -> Result<(), DbError> {
    if conn.is_autocommit() && !matches!(msg, Msg::End(_)) {
        conn.execute_batch("BEGIN").at(path)?;
    }
    match msg {
        Msg::Row(sql, params) => {
            conn.prepare_cached(sql).at(path)?.execute(params_from_iter(params)).at(path)?;
        }
        Msg::Event(row) => {
            if let Some(Value::Text(spm)) = row.get(1) {
                let history = history_row(&row, pending.confidence_band);
                match pending.history.get_mut(spm.as_str()) {
                    Some(slot) => *slot = history,
                    None => {
                        pending.history.insert(spm.clone(), history);
                    }
                }
            }
            pending.events.push(row);
            if pending.events.len() == EVENT_BATCH {
                flush_events(conn, path, &mut pending.events)?;
            }
        }
        Msg::Purge(id, t) => pending.purges.push((id, t)),
        Msg::Commit => {
            flush(conn, path, pending)?;
            if !conn.is_autocommit() {
                conn.execute_batch("COMMIT").at(path)?;
            }
        }
        Msg::End(meta) => {
            flush(conn, path, pending)?;
            if !conn.is_autocommit() {
                conn.execute_batch("COMMIT").at(path)?;
            }
            // The indexes first: a file that says `complete` has them.
            schema::make_indexes(conn, path)?;
            let tx = conn.transaction().at(path)?;
            for (key, value) in meta {
                tx.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?1, ?2)", [key, value]).at(path)?;
            }
            tx.commit().at(path)?;
            conn.execute_batch("PRAGMA wal_checkpoint(TRUNCATE)").at(path)?;
        }
    }
    Ok(())
}

/// The History row of an SPM whose last event is the `ses` row `row` ([`SES_COLUMNS`]).
fn history_row(row: &[Value], confidence_band: f64) -> Vec<Value> {
    let get = |i: usize| row.get(i).cloned().unwrap_or(Value::Null);
    let band = match row.get(14) {
        Some(Value::Real(confidence)) => Value::Integer((confidence / confidence_band).floor() as i64),
        _ => Value::Null,
    };
    // spm, event, node, identifier, band, t_detect, t_posted, count
    vec![get(1), get(0), get(9), get(3), band, get(10), get(11), get(15)]
}

/// Writes what waits: the `ses` rows first (the purges and History rows name them).
fn flush(conn: &Connection, path: &std::path::Path, pending: &mut Pending) -> Result<(), DbError> {
    flush_events(conn, path, &mut pending.events)?;
    if !pending.purges.is_empty() {
        // One statement for the scan's purges: (id, time) pairs as JSON, which SQLite reads
        // back to the bit.
        let json = serde_json::to_string(&pending.purges).unwrap_or_default();
        conn.prepare_cached(
            "UPDATE ses SET purged_at = p.t FROM \
             (SELECT value ->> 0 AS id, value ->> 1 AS t FROM json_each(?1)) AS p WHERE ses.id = p.id",
        )
        .at(path)?
        .execute([json])
        .at(path)?;
        pending.purges.clear();
    }
    flush_history(conn, path, &mut pending.history)
}

/// Inserts the waiting `ses` rows, [`EVENT_BATCH`] a statement (and the rest one by one).
fn flush_events(conn: &Connection, path: &std::path::Path, events: &mut Vec<Vec<Value>>) -> Result<(), DbError> {
    if events.is_empty() {
        return Ok(());
    }
    let placeholders = |rows: usize| {
        let one = format!("({})", vec!["?"; SES_WIDTH].join(", "));
        vec![one; rows].join(", ")
    };
    let mut rows = events.drain(..);
    while rows.len() >= EVENT_BATCH {
        let batch: Vec<Value> = rows.by_ref().take(EVENT_BATCH).flatten().collect();
        let sql = format!("INSERT INTO ses ({SES_COLUMNS}) VALUES {}", placeholders(EVENT_BATCH));
        conn.prepare_cached(&sql).at(path)?.execute(params_from_iter(batch)).at(path)?;
    }
    let sql = format!("INSERT INTO ses ({SES_COLUMNS}) VALUES {}", placeholders(1));
    let mut insert = conn.prepare_cached(&sql).at(path)?;
    for row in rows {
        insert.execute(params_from_iter(row)).at(path)?;
    }
    Ok(())
}

fn flush_history(
    conn: &Connection,
    path: &std::path::Path,
    history: &mut FxHashMap<String, Vec<Value>>,
) -> Result<(), DbError> {
    if history.is_empty() {
        return Ok(());
    }
    let mut rows: Vec<(String, Vec<Value>)> = history.drain().collect();
    rows.sort_by(|a, b| a.0.cmp(&b.0));
    let mut insert = conn
        .prepare_cached(
            "INSERT OR REPLACE INTO history (spm, event, node, identifier, band, t_detect, t_posted, count) \
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
        )
        .at(path)?;
    for (_, row) in rows {
        insert.execute(params_from_iter(row)).at(path)?;
    }
    Ok(())
}
