//! Applying the rows a run's [`crate::DbWriter`] builds: statements kept prepared, the
//! `ses` rows inserted many to a statement, History rows and purges gathered until the
//! scan's commit, one transaction per commit.
//!
//! Rows travel in a [`Batch`]: the messages, every value of every row in one vector, and
//! every text in one byte buffer the values point into. A batch is built on the run's
//! thread and applied on the writer's (see the `worker` module), then handed back to be
//! filled again, so rows cost neither thread an allocation, and neither frees what the other
//! allocated (glibc's allocator locks the owner's arena for that, and the two threads then
//! wait on each other).

use std::ops::Range;

use rusqlite::types::{Value, ValueRef};
use rusqlite::{Connection, params_from_iter};
use rustc_hash::FxHashMap;

use crate::error::{AtPath, DbError};
use crate::schema;

/// What the writer applies.
pub(crate) enum Msg {
    /// One row: a statement and its parameters (a range of the batch's values).
    Row(&'static str, Range<usize>),
    /// A row of the `ses` table ([`SES_COLUMNS`] values), inserted with others at once.
    Event(Range<usize>),
    /// An event purged at a time: `ses.purged_at` set, with the others of the scan at once.
    Purge(i64, f64),
    /// A scan's `attention_scans` row: the nodes whose salience changed, as (node, salience)
    /// pairs of values.
    Attention(f64, Range<usize>),
    /// Commit what came since the last commit (a scan's end).
    Commit,
    /// Commit, make the indexes, set these `meta` rows and checkpoint: the run's end.
    End(Vec<(String, String)>),
}

/// A value of a row; text is a range of the batch's text buffer.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Val {
    Null,
    Int(i64),
    Real(f64),
    Text(usize, usize),
}

/// Messages and the values and text of their rows.
#[derive(Default)]
pub(crate) struct Batch {
    pub(crate) msgs: Vec<Msg>,
    values: Vec<Val>,
    text: Vec<u8>,
}

impl Batch {
    /// Empties the batch, keeping its buffers.
    pub(crate) fn clear(&mut self) {
        self.msgs.clear();
        self.values.clear();
        self.text.clear();
    }

    /// About how many bytes the batch's rows hold.
    pub(crate) fn bytes(&self) -> usize {
        self.values.len() * 8 + self.text.len()
    }

    /// Where the next row's values start.
    pub(crate) fn mark(&self) -> usize {
        self.values.len()
    }

    /// The values from `mark` to the end, as a message's range.
    pub(crate) fn since(&self, mark: usize) -> Range<usize> {
        mark..self.values.len()
    }

    pub(crate) fn null(&mut self) {
        self.values.push(Val::Null);
    }

    pub(crate) fn int(&mut self, i: i64) {
        self.values.push(Val::Int(i));
    }

    pub(crate) fn real(&mut self, x: f64) {
        self.values.push(Val::Real(x));
    }

    pub(crate) fn opt_real(&mut self, x: Option<f64>) {
        self.values.push(x.map_or(Val::Null, Val::Real));
    }

    pub(crate) fn text(&mut self, s: &str) {
        let start = self.text.len();
        self.text.extend_from_slice(s.as_bytes());
        self.values.push(Val::Text(start, s.len()));
    }

    pub(crate) fn opt_text(&mut self, s: Option<&str>) {
        match s {
            Some(s) => self.text(s),
            None => self.null(),
        }
    }

    /// A value serialised as JSON text, written straight into the buffer.
    pub(crate) fn json(&mut self, value: &impl serde::Serialize) {
        let start = self.text.len();
        if serde_json::to_writer(&mut self.text, value).is_err() {
            self.text.truncate(start);
        }
        self.values.push(Val::Text(start, self.text.len() - start));
    }

    /// A value of any kind (a row built as [`Value`]s).
    pub(crate) fn value(&mut self, value: &Value) {
        match value {
            Value::Null => self.null(),
            Value::Integer(i) => self.int(*i),
            Value::Real(x) => self.real(*x),
            Value::Text(s) => self.text(s),
            Value::Blob(b) => {
                // No table of ours holds blobs; kept as text bytes rather than lost.
                let start = self.text.len();
                self.text.extend_from_slice(b);
                self.values.push(Val::Text(start, b.len()));
            }
        }
    }

    fn get(&self, value: Val) -> ValueRef<'_> {
        match value {
            Val::Null => ValueRef::Null,
            Val::Int(i) => ValueRef::Integer(i),
            Val::Real(x) => ValueRef::Real(x),
            Val::Text(start, len) => ValueRef::Text(&self.text[start..start + len]),
        }
    }

    fn row(&self, range: Range<usize>) -> impl Iterator<Item = ValueRef<'_>> {
        self.values[range].iter().map(|&v| self.get(v))
    }

    /// The value as an owned [`Value`] (for what outlives the batch).
    fn owned(&self, range: &Range<usize>, column: usize) -> Value {
        match self.values.get(range.start + column) {
            Some(&v) => match self.get(v) {
                ValueRef::Null => Value::Null,
                ValueRef::Integer(i) => Value::Integer(i),
                ValueRef::Real(x) => Value::Real(x),
                ValueRef::Text(t) | ValueRef::Blob(t) => Value::Text(String::from_utf8_lossy(t).into_owned()),
            },
            None => Value::Null,
        }
    }
}

/// The columns of a `ses` row, in the order [`Msg::Event`] gives them.
pub(crate) const SES_COLUMNS: &str = "id, spm, sensor, identifier, tags, az, el, range, verge, node, t_detect, \
     t_registered, latency, age_limit, confidence, habituation_count, habituation, source, spread, incidence, \
     task_relevance";
const SES_WIDTH: usize = 21;
/// `ses` rows inserted by one statement: SQLite's per-statement work, paid once for them all.
const EVENT_BATCH: usize = 32;

/// What waits to be written at once, on the writer's thread.
pub(crate) struct Pending {
    /// SPM -> its last History row, taken from its last `ses` row.
    history: FxHashMap<String, Vec<Value>>,
    /// The confidence band's width, for the History rows' bands.
    confidence_band: f64,
    /// `ses` rows of the batch being applied.
    events: Vec<Range<usize>>,
    /// (id, time) of purged events.
    purges: Vec<(i64, f64)>,
}

impl Pending {
    pub(crate) fn new(confidence_band: f64) -> Self {
        Self { history: FxHashMap::default(), confidence_band, events: Vec::new(), purges: Vec::new() }
    }
}

/// Applies a batch's messages in order (after `End`, the connection is done with). The
/// `ses` rows are all inserted before it returns: none refers to the batch afterwards.
pub(crate) fn apply_batch(
    conn: &mut Connection,
    path: &std::path::Path,
    batch: &mut Batch,
    pending: &mut Pending,
) -> Result<(), DbError> {
    // Taken out to be read beside the values, and put back so its buffer is kept.
    let mut msgs = std::mem::take(&mut batch.msgs);
    let mut result = Ok(());
    for msg in msgs.drain(..) {
        if result.is_ok() {
            result = apply(conn, path, msg, batch, pending);
        }
    }
    batch.msgs = msgs;
    if result.is_ok() {
        result = flush_events(conn, path, batch, pending);
    }
    pending.events.clear();
    result
}

/// Applies one message.
fn apply(
    conn: &mut Connection,
    path: &std::path::Path,
    msg: Msg,
    batch: &Batch,
    pending: &mut Pending,
) -> Result<(), DbError> {
    if conn.is_autocommit() && !matches!(msg, Msg::End(_)) {
        conn.execute_batch("BEGIN").at(path)?;
    }
    match msg {
        Msg::Row(sql, range) => {
            conn.prepare_cached(sql).at(path)?.execute(params_from_iter(batch.row(range))).at(path)?;
        }
        Msg::Event(range) => {
            pending.events.push(range);
            if pending.events.len() == EVENT_BATCH {
                flush_events(conn, path, batch, pending)?;
            }
        }
        Msg::Purge(id, t) => pending.purges.push((id, t)),
        Msg::Attention(t, pairs) => {
            let json = attention_json(batch, pairs);
            conn.prepare_cached("INSERT OR REPLACE INTO attention_scans (t, saliences) VALUES (?1, ?2)")
                .at(path)?
                .execute(rusqlite::params![t, json])
                .at(path)?;
        }
        Msg::Commit => {
            flush(conn, path, batch, pending)?;
            if !conn.is_autocommit() {
                conn.execute_batch("COMMIT").at(path)?;
            }
        }
        Msg::End(meta) => {
            flush(conn, path, batch, pending)?;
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

/// `{"node": salience, ...}` of (node, salience) pairs.
fn attention_json(batch: &Batch, pairs: Range<usize>) -> String {
    use std::io::Write as _;
    let mut json = Vec::from(*b"{");
    for pair in batch.values[pairs].chunks_exact(2) {
        if let [Val::Int(node), Val::Real(salience)] = *pair {
            if json.len() > 1 {
                json.push(b',');
            }
            // Writing a number into a Vec cannot fail.
            write!(json, "\"{node}\":").ok();
            serde_json::to_writer(&mut json, &salience).ok();
        }
    }
    json.push(b'}');
    // Digits, quotes and punctuation only: always UTF-8.
    String::from_utf8_lossy(&json).into_owned()
}

/// The History row of an SPM whose last event is the `ses` row `range` ([`SES_COLUMNS`]).
fn history_row(batch: &Batch, range: &Range<usize>, confidence_band: f64) -> Vec<Value> {
    let get = |i: usize| batch.owned(range, i);
    let band = match get(14) {
        Value::Real(confidence) => Value::Integer((confidence / confidence_band).floor() as i64),
        _ => Value::Null,
    };
    // spm, event, node, identifier, band, t_detect, t_posted, count
    vec![get(1), get(0), get(9), get(3), band, get(10), get(11), get(15)]
}

/// Writes what waits: the `ses` rows first (the purges and History rows name them).
fn flush(conn: &Connection, path: &std::path::Path, batch: &Batch, pending: &mut Pending) -> Result<(), DbError> {
    flush_events(conn, path, batch, pending)?;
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

/// Inserts the waiting `ses` rows, [`EVENT_BATCH`] a statement (and the rest one by one), and
/// keeps the last row of each SPM among them for the History table.
fn flush_events(
    conn: &Connection,
    path: &std::path::Path,
    batch: &Batch,
    pending: &mut Pending,
) -> Result<(), DbError> {
    if pending.events.is_empty() {
        return Ok(());
    }
    // The last row of each SPM, newest first: one owned History row per SPM, not per event.
    let mut seen: Vec<&[u8]> = Vec::new();
    for range in pending.events.iter().rev() {
        if let Some(&Val::Text(start, len)) = batch.values.get(range.start + 1) {
            let spm = &batch.text[start..start + len];
            if !seen.contains(&spm) {
                seen.push(spm);
                let row = history_row(batch, range, pending.confidence_band);
                let key = String::from_utf8_lossy(spm).into_owned();
                pending.history.insert(key, row);
            }
        }
    }
    let placeholders = |rows: usize| {
        let one = format!("({})", vec!["?"; SES_WIDTH].join(", "));
        vec![one; rows].join(", ")
    };
    let mut rows = pending.events.drain(..);
    while rows.len() >= EVENT_BATCH {
        let sql = format!("INSERT INTO ses ({SES_COLUMNS}) VALUES {}", placeholders(EVENT_BATCH));
        let values = rows.by_ref().take(EVENT_BATCH).flat_map(|range| batch.row(range));
        conn.prepare_cached(&sql).at(path)?.execute(params_from_iter(values)).at(path)?;
    }
    let sql = format!("INSERT INTO ses ({SES_COLUMNS}) VALUES {}", placeholders(1));
    let mut insert = conn.prepare_cached(&sql).at(path)?;
    for range in rows {
        insert.execute(params_from_iter(batch.row(range))).at(path)?;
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
