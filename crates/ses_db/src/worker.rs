//! The thread that writes the file: a run's [`crate::DbWriter`] builds the rows on the run's
//! own thread and hands them over in batches; this thread owns the connection and applies
//! them ([`journal::apply_batch`]), so SQLite's work runs beside the run rather than inside
//! it.
//!
//! Rows are handed over a batch at a time (at each commit, or every [`BATCH`] messages), not
//! one by one: a hand-over can wake the thread, which is a system call, and a run makes tens
//! of thousands of rows. The channel holds at most [`QUEUED_BATCHES`] batches, so a run
//! faster than the disk waits rather than queueing without bound; applied batches come back
//! empty to be filled again (see [`Batch`] for why).
//!
//! Errors: the thread stops writing at its first error (the open transaction rolled back,
//! every earlier commit kept) and raises a flag; the run's next hand-over, [`Worker::sync`]
//! or [`Worker::finish`] returns that error, naming the file, and every later one an error
//! that repeats it.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::thread::JoinHandle;

use rusqlite::Connection;

use crate::error::DbError;
use crate::journal::{self, Batch, Msg, Pending};

/// Messages gathered before a hand-over, unless a commit comes first.
const BATCH: usize = 1024;

/// Batches the channel holds before a hand-over waits.
const QUEUED_BATCHES: usize = 16;

/// Applied batches kept for refilling: every batch there can be at once (those queued, one
/// being applied, one waiting to be queued, one being filled), so none is dropped on the
/// writer's thread.
const RECYCLED_BATCHES: usize = QUEUED_BATCHES + 3;

/// The thread checkpoints after this many bytes of rows came since the last checkpoint (at
/// the next idle moment or batch after a commit): each checkpoint syncs the file twice, and
/// the next commit once more, so not at every commit.
const CHECKPOINT_AFTER_BYTES: usize = 1 << 20;

/// A function run on the writer's thread with its connection (a pragma, say).
type Call = Box<dyn FnOnce(&mut Connection) -> Result<(), DbError> + Send>;

/// What the run's thread sends.
enum Job {
    /// Messages to apply, in order.
    Apply(Batch),
    /// Run a function on the connection, after everything before; its result comes back.
    Call(Call, SyncSender<Result<(), DbError>>),
}

/// The run's side of the writer thread.
pub(crate) struct Worker {
    path: PathBuf,
    /// `None` once finished.
    jobs: Option<SyncSender<Job>>,
    thread: Option<JoinHandle<()>>,
    /// Raised by the thread at its first error.
    failed: Arc<AtomicBool>,
    /// Batches handed over and not yet applied: none means the thread is idle.
    in_flight: Arc<AtomicUsize>,
    /// Messages not yet handed over.
    batch: Batch,
    /// Batches applied and emptied, to be filled again.
    recycled: Receiver<Batch>,
    /// The first error, once returned to the run: later calls repeat it.
    stopped: Option<String>,
}

/// The thread's state.
struct Applier {
    path: PathBuf,
    conn: Connection,
    pending: Pending,
    failed: Arc<AtomicBool>,
    in_flight: Arc<AtomicUsize>,
    /// Bytes of rows applied since the last checkpoint (about what the `-wal` grew by).
    uncheckpointed: usize,
    /// Where applied batches go back.
    recycle: SyncSender<Batch>,
    /// The first error, until a call takes it.
    error: Option<DbError>,
    /// Its text, for the calls after.
    stopped: Option<String>,
}

impl Applier {
    fn run(mut self, jobs: &Receiver<Job>) {
        loop {
            let job = match jobs.try_recv() {
                Ok(job) => job,
                Err(TryRecvError::Disconnected) => break,
                Err(TryRecvError::Empty) => {
                    // Idle: a checkpoint that is due now delays nobody.
                    self.checkpoint_now_and_then();
                    match jobs.recv() {
                        Ok(job) => job,
                        Err(_) => break,
                    }
                }
            };
            match job {
                Job::Apply(mut batch) => {
                    // Due since the last batch and not done while idle: before this one, so
                    // that a call queued behind that batch (a service's sync) was answered first.
                    self.checkpoint_now_and_then();
                    if self.stopped.is_none() {
                        self.uncheckpointed += batch.bytes();
                        if let Err(e) = journal::apply_batch(&mut self.conn, &self.path, &mut batch, &mut self.pending)
                        {
                            self.stop(e);
                        }
                    }
                    batch.clear();
                    self.in_flight.fetch_sub(1, Ordering::AcqRel);
                    // The run keeps every batch there can be; one that does not fit (the run
                    // gone) is simply dropped.
                    self.recycle.try_send(batch).ok();
                }
                Job::Call(call, reply) => {
                    let result = match self.take_error() {
                        Some(e) => Err(e),
                        None => call(&mut self.conn).inspect_err(|e| self.stopped = Some(e.to_string())),
                    };
                    // The run may have gone (dropped without finishing): nobody to tell.
                    reply.send(result).ok();
                }
            }
        }
    }

    /// Once [`CHECKPOINT_AFTER_BYTES`] were applied since the last time, and outside a
    /// transaction, copies the committed pages from the `-wal` into the file (SQLite's passive
    /// checkpoint: never waits for a reader): the run's end then has little left to copy and
    /// to sync, and the `-wal` stays small. Called when the thread is idle or about to apply
    /// the next batch, never between a batch and the call behind it, which would wait for the
    /// checkpoint's fsyncs. An error here is not the run's: the end's own checkpoint tries
    /// again and reports.
    fn checkpoint_now_and_then(&mut self) {
        if self.uncheckpointed >= CHECKPOINT_AFTER_BYTES && self.conn.is_autocommit() {
            self.uncheckpointed = 0;
            self.conn.execute_batch("PRAGMA wal_checkpoint(PASSIVE)").ok();
        }
    }

    /// Rolls back what is open (every commit before stays) and stops writing.
    fn stop(&mut self, error: DbError) {
        if !self.conn.is_autocommit() {
            self.conn.execute_batch("ROLLBACK").ok();
        }
        self.stopped = Some(error.to_string());
        self.error = Some(error);
        self.failed.store(true, Ordering::Release);
    }

    /// The first error the first time, then one repeating it.
    fn take_error(&mut self) -> Option<DbError> {
        self.error.take().or_else(|| self.stopped.as_ref().map(|first| repeated(&self.path, first)))
    }
}

impl Worker {
    /// Starts the thread on `conn`.
    ///
    /// # Errors
    /// The thread could not be started.
    pub(crate) fn start(conn: Connection, path: &Path, pending: Pending) -> Result<Self, DbError> {
        let failed = Arc::new(AtomicBool::new(false));
        let in_flight = Arc::new(AtomicUsize::new(0));
        let (jobs, receiver) = sync_channel(QUEUED_BATCHES);
        let (recycle, recycled) = sync_channel(RECYCLED_BATCHES);
        let applier = Applier {
            path: path.to_owned(),
            conn,
            pending,
            failed: failed.clone(),
            in_flight: in_flight.clone(),
            uncheckpointed: 0,
            recycle,
            error: None,
            stopped: None,
        };
        let thread = std::thread::Builder::new()
            .name("ses-db-writer".into())
            .spawn(move || applier.run(&receiver))
            .map_err(|source| DbError::Io { path: path.to_owned(), source })?;
        Ok(Self {
            path: path.to_owned(),
            jobs: Some(jobs),
            thread: Some(thread),
            failed,
            in_flight,
            batch: Batch::default(),
            recycled,
            stopped: None,
        })
    }

    /// Whether the thread has applied everything handed over (a good moment for a commit).
    pub(crate) fn is_idle(&self) -> bool {
        self.in_flight.load(Ordering::Acquire) == 0
    }

    /// The batch being filled: a row's values go here before its message is pushed.
    pub(crate) fn batch(&mut self) -> &mut Batch {
        &mut self.batch
    }

    /// Queues a message; hands the batch over at a commit or when it is full.
    ///
    /// # Errors
    /// The thread's first error (then every later call repeats it).
    pub(crate) fn push(&mut self, msg: Msg) -> Result<(), DbError> {
        if let Some(first) = &self.stopped {
            return Err(repeated(&self.path, first));
        }
        if self.failed.load(Ordering::Acquire) {
            return self.sync();
        }
        let hand_over = matches!(msg, Msg::Commit | Msg::End(_));
        self.batch.msgs.push(msg);
        if hand_over || self.batch.msgs.len() >= BATCH { self.hand_over() } else { Ok(()) }
    }

    /// Waits until everything queued so far is applied.
    ///
    /// # Errors
    /// The thread's first error, naming the file.
    pub(crate) fn sync(&mut self) -> Result<(), DbError> {
        self.call(Box::new(|_| Ok(())))
    }

    /// Runs `call` on the thread's connection once everything queued before is applied.
    ///
    /// # Errors
    /// The thread's first error, or the call's.
    pub(crate) fn call(&mut self, call: Call) -> Result<(), DbError> {
        if let Some(first) = &self.stopped {
            return Err(repeated(&self.path, first));
        }
        self.hand_over()?;
        let (reply, answer) = sync_channel(1);
        let sent = self.jobs.as_ref().is_some_and(|jobs| jobs.send(Job::Call(call, reply)).is_ok());
        let answered = if sent { answer.recv().ok() } else { None };
        let result = answered.unwrap_or_else(|| Err(self.gone()));
        if let Err(e) = &result {
            self.stopped = Some(e.to_string());
        }
        result
    }

    /// Applies what is queued, then stops the thread.
    ///
    /// # Errors
    /// The thread's first error.
    pub(crate) fn finish(&mut self) -> Result<(), DbError> {
        let result = self.sync();
        self.jobs = None;
        if let Some(thread) = self.thread.take()
            && thread.join().is_err()
        {
            return Err(self.gone());
        }
        result
    }

    fn hand_over(&mut self) -> Result<(), DbError> {
        if self.batch.msgs.is_empty() {
            self.batch.clear();
            return Ok(());
        }
        let next = self.recycled.try_recv().unwrap_or_default();
        let batch = std::mem::replace(&mut self.batch, next);
        self.in_flight.fetch_add(1, Ordering::AcqRel);
        match &self.jobs {
            Some(jobs) if jobs.send(Job::Apply(batch)).is_ok() => Ok(()),
            _ => {
                self.in_flight.fetch_sub(1, Ordering::AcqRel);
                Err(self.gone())
            }
        }
    }

    /// The thread ended without an error of its own (it panicked): every later call says so.
    fn gone(&mut self) -> DbError {
        let what = "the database writer's thread ended unexpectedly";
        self.stopped.get_or_insert_with(|| what.to_owned());
        DbError::Data { path: self.path.clone(), what: what.into() }
    }
}

/// The error every call after the first error gets, on either side of the thread.
fn repeated(path: &Path, first: &str) -> DbError {
    DbError::Data { path: path.to_owned(), what: format!("the database writer stopped on an earlier error: {first}") }
}

impl Drop for Worker {
    /// A writer dropped without finishing: the thread applies what was already handed over
    /// (its commits included), then closes the connection, which rolls back the transaction
    /// left open; what was not handed over is dropped.
    fn drop(&mut self) {
        self.batch.clear();
        self.jobs = None;
        if let Some(thread) = self.thread.take() {
            thread.join().ok();
        }
    }
}
