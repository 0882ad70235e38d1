//! The service's loop: one thread owns the run; Zenoh's callbacks forward into a bounded
//! queue.

use std::collections::HashMap;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::Deserialize;
use ses_core::{Query, Ses};
use ses_sim::results::ResultsWriter;
use ses_sim::runner::{NoObserver, Observer, Pair, Run, RunError, RunSummary};
use ses_sim::scenario::{ReplayEvent, Scenario};
use zenoh::{Config, Wait};

use crate::keys::Keys;
use crate::sink::Sink;

/// Where the service's time comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clock {
    /// The system clock, Unix seconds; scans at `scan_hz` of it.
    #[default]
    System,
    /// The `t` of the events put: each moves the clock to it, and the scans it passes run
    /// first (deterministic: the same events give the same stream as a replay of them).
    Events,
}

/// How `ses serve` runs.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// `<robot>` in the key space (default "ses").
    pub name: String,
    /// Where time comes from.
    pub clock: Clock,
    /// Endpoints to listen on (default `tcp/127.0.0.1:7447`, unless a Zenoh config says).
    pub listen: Vec<String>,
    /// Endpoints to connect to (a router, another peer).
    pub connect: Vec<String>,
    /// Zenoh's own JSON5 config (routers, TLS, access control); `listen` and `connect` are
    /// applied on top of it.
    pub zenoh_config: Option<PathBuf>,
    /// `[ses]`, `[binding]` and `[[task]]` configure the service (its world and events are
    /// ignored); with `--clock events` its duration ends the run as `ses run`'s does.
    pub scenario: Option<Scenario>,
    /// Largest payload accepted, bytes (default 64 KiB).
    pub max_payload: usize,
    /// Under the system clock, an event stamped more than this far ahead is refused
    /// (seconds, default 1).
    pub future_skew_secs: f64,
    /// Inputs queued before new ones are dropped and counted (default 65,536).
    pub queue: usize,
    /// The SES database as the service's journal: every registration is committed before it
    /// is published; an existing file is continued (the SES restored from it at its last
    /// committed time, so a restart after a crash has the live events back).
    pub db: Option<PathBuf>,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self {
            name: "ses".into(),
            clock: Clock::System,
            listen: Vec::new(),
            connect: Vec::new(),
            zenoh_config: None,
            scenario: None,
            max_payload: 64 * 1024,
            future_skew_secs: 1.0,
            queue: 65_536,
            db: None,
        }
    }
}

/// Why the service could not start or stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServeError {
    /// Zenoh refused the config or the session (a port in use, a bad endpoint).
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The run failed (a stream that cannot be written, options refused).
    #[error("{0}")]
    Run(#[from] RunError),
    /// The stream could not be written (`--out`).
    #[error("cannot write the results stream: {0}")]
    Write(#[from] std::io::Error),
    /// The journal could not be opened, written or restored from.
    #[error("{0}")]
    Db(#[from] ses_db::DbError),
    /// A scenario for the service could not be made.
    #[error("{0}")]
    Scenario(String),
}

fn zenoh_error(e: impl std::fmt::Display) -> ServeError {
    ServeError::Zenoh(e.to_string())
}

/// What Zenoh's callbacks forward to the run's thread.
enum Input {
    Event { key: String, payload: Vec<u8> },
    Task { key: String, payload: Vec<u8> },
    Clock { payload: Vec<u8> },
    Query(zenoh::query::Query),
    Focus(zenoh::query::Query),
    Presence { spm: String, alive: bool },
}

/// The Zenoh config of `options`: loopback only and multicast scouting off unless the user
/// opens it.
fn config(options: &ServeOptions) -> Result<Config, ServeError> {
    let mut config = match &options.zenoh_config {
        Some(path) => Config::from_file(path).map_err(|e| ServeError::Zenoh(format!("{}: {e}", path.display())))?,
        None => {
            let mut c = Config::default();
            c.insert_json5("mode", r#""peer""#).map_err(zenoh_error)?;
            c.insert_json5("scouting/multicast/enabled", "false").map_err(zenoh_error)?;
            c
        }
    };
    let listen = if options.listen.is_empty() && options.zenoh_config.is_none() {
        vec!["tcp/127.0.0.1:7447".to_owned()]
    } else {
        options.listen.clone()
    };
    if !listen.is_empty() {
        let endpoints = serde_json::to_string(&listen).unwrap_or_default();
        config.insert_json5("listen/endpoints", &endpoints).map_err(zenoh_error)?;
    }
    if !options.connect.is_empty() {
        let endpoints = serde_json::to_string(&options.connect).unwrap_or_default();
        config.insert_json5("connect/endpoints", &endpoints).map_err(zenoh_error)?;
    }
    Ok(config)
}

/// The run's scenario: the user's `[ses]`, `[binding]` and `[[task]]`, no world, no events.
fn service_scenario(options: &ServeOptions) -> Result<Scenario, ServeError> {
    let mut scenario = match &options.scenario {
        Some(s) => s.clone(),
        None => Scenario::parse(
            &format!("[scenario]\nname = \"serve {}\"\nduration = 1e9\nseed = 1\n", options.name),
            std::path::Path::new("serve.toml"),
        )
        .map_err(|e| ServeError::Scenario(e.to_string()))?,
    };
    scenario.robot = None;
    scenario.sources.clear();
    scenario.events.clear();
    Ok(scenario)
}

fn unix_now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// Forwards `input` to the run's thread, or counts it dropped when the queue is full.
fn forward(tx: &SyncSender<Input>, dropped: &AtomicU64, input: Input) {
    if let Err(TrySendError::Full(_)) = tx.try_send(input) {
        dropped.fetch_add(1, Ordering::Relaxed);
    }
}

/// Runs the service until `stop` is set (SIGINT, SIGTERM) and returns its summary; the
/// stream goes to `out/<kind>` and to `file` if given. `ready` is called once the session is
/// open and every key declared.
///
/// # Errors
/// [`ServeError`]: the session could not be opened (a port in use), the run failed.
pub fn serve(
    options: &ServeOptions,
    file: Option<Box<dyn Write + Send>>,
    stop: &AtomicBool,
    observer: &mut dyn Observer,
    ready: &mut dyn FnMut(),
) -> Result<RunSummary, ServeError> {
    let keys = Keys::new(&options.name);
    let scenario = service_scenario(options)?;
    let session = zenoh::open(config(options)?).wait().map_err(zenoh_error)?;
    let (tx, rx) = sync_channel::<Input>(options.queue.max(1));
    let dropped = Arc::new(AtomicU64::new(0));
    let mut declared = Vec::new();
    for (key, kind) in [(keys.events(), 0), (keys.tasks(), 1), (keys.clock(), 2)] {
        let (tx, dropped) = (tx.clone(), Arc::clone(&dropped));
        let subscriber = session
            .declare_subscriber(key)
            .callback(move |sample| {
                let key = sample.key_expr().as_str().to_owned();
                let payload = sample.payload().to_bytes().into_owned();
                let input = match kind {
                    0 => Input::Event { key, payload },
                    1 => Input::Task { key, payload },
                    _ => Input::Clock { payload },
                };
                forward(&tx, &dropped, input);
            })
            .wait()
            .map_err(zenoh_error)?;
        declared.push(subscriber);
    }
    let mut queryables = Vec::new();
    for (key, focus) in [(keys.query(), false), (keys.focus(), true)] {
        let (tx, dropped) = (tx.clone(), Arc::clone(&dropped));
        let queryable = session
            .declare_queryable(key)
            .complete(true)
            .callback(move |query| {
                forward(&tx, &dropped, if focus { Input::Focus(query) } else { Input::Query(query) })
            })
            .wait()
            .map_err(zenoh_error)?;
        queryables.push(queryable);
    }
    let presence = {
        let (tx, dropped) = (tx.clone(), Arc::clone(&dropped));
        session
            .liveliness()
            .declare_subscriber(keys.spms())
            .history(true)
            .callback(move |sample| {
                let spm = Keys::last_chunk(sample.key_expr().as_str()).to_owned();
                let alive = sample.kind() == zenoh::sample::SampleKind::Put;
                forward(&tx, &dropped, Input::Presence { spm, alive });
            })
            .wait()
            .map_err(zenoh_error)?
    };
    drop(tx);
    let (mut db, restored) = open_journal(options, &scenario)?;
    let mut none = NoObserver;
    let journal: &mut dyn Observer = match db.as_mut() {
        Some(db) => db,
        None => &mut none,
    };
    let mut both = Pair { first: journal, second: observer };
    let sink = Sink::new(session.clone(), keys.clone(), file);
    let mut run = Run::new(&scenario, scenario.scenario.seed, None, sink, &mut both)?;
    if options.clock == Clock::System {
        run.start_at(unix_now())?;
    }
    if let Some(ses) = restored {
        run.resume(ses)?;
    }
    both.sync().map_err(RunError::Observer)?;
    run.output()?;
    ready();
    let mut service =
        Service { options, keys, run, reported_drops: 0, session: session.clone(), inputs: HashMap::new() };
    let outcome = service.run_loop(&rx, &dropped, stop, &mut both);
    drop(presence);
    drop(queryables);
    drop(declared);
    let Service { run, .. } = service;
    let finished = outcome.and_then(|()| {
        let ends_with_duration = options.clock == Clock::Events && options.scenario.is_some();
        let (summary, _) = if ends_with_duration { run.finish(&mut both)? } else { run.finish_now(&mut both)? };
        Ok(summary)
    });
    session.close().wait().ok();
    let summary = finished?;
    if let Some(db) = db {
        db.finish(&summary)?;
    }
    Ok(summary)
}

/// The journal of `options.db`: a new database, or an existing one continued with the SES
/// restored at its last committed time.
fn open_journal(
    options: &ServeOptions,
    scenario: &Scenario,
) -> Result<(Option<ses_db::DbWriter>, Option<Ses>), ServeError> {
    let Some(path) = &options.db else { return Ok((None, None)) };
    let info = ses_db::RunInfo::of(scenario, scenario.scenario.seed);
    if !path.exists() {
        return Ok((Some(ses_db::DbWriter::create(path, false, info)?.commit_every(Duration::ZERO)), None));
    }
    let database = ses_db::Database::open_and_migrate(path)?;
    let restored = match database.last_time()? {
        Some(t) => Some(database.restore(t)?),
        None => None,
    };
    drop(database);
    Ok((Some(ses_db::DbWriter::append(path, info)?.commit_every(Duration::ZERO)), restored))
}

/// Input keys the service declares to its routing tables, at most: an SPM's key gets a
/// cached route after its first event (see [`Service::declare_input`]); past this many
/// distinct keys (a client inventing names) the rest are routed as before, uncached.
const MAX_DECLARED_INPUT_KEYS: usize = 1024;

struct Service<'a> {
    options: &'a ServeOptions,
    keys: Keys,
    run: Run<Sink>,
    reported_drops: u64,
    session: zenoh::Session,
    /// The input keys declared so far (held: a declaration lasts as long as its key).
    inputs: HashMap<String, zenoh::key_expr::KeyExpr<'static>>,
}

/// A task change or definition put on `task/<name>`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskPayload {
    words: Option<Vec<String>>,
    value: Option<f64>,
    t: Option<f64>,
}

/// A clock step put on `clock`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClockPayload {
    t: f64,
}

impl Service<'_> {
    fn run_loop(
        &mut self,
        rx: &Receiver<Input>,
        dropped: &AtomicU64,
        stop: &AtomicBool,
        observer: &mut dyn Observer,
    ) -> Result<(), ServeError> {
        while !stop.load(Ordering::Relaxed) {
            let wait = match self.options.clock {
                // Until the next scan is due, at most 100 ms (to see `stop`).
                Clock::System => {
                    let hz = self.run.ses().options().scan_hz;
                    let next = ((self.run.now() * hz).floor() + 1.0) / hz;
                    Duration::from_secs_f64((next - unix_now()).clamp(0.0, 0.1))
                }
                Clock::Events => Duration::from_millis(100),
            };
            match rx.recv_timeout(wait) {
                Ok(input) => {
                    self.handle(input, observer)?;
                    // What else is queued, up to a batch, before one commit and publication.
                    for input in rx.try_iter().take(1023) {
                        self.handle(input, observer)?;
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if self.options.clock == Clock::System {
                self.run.advance_to(unix_now(), observer)?;
            }
            let total = dropped.load(Ordering::Relaxed);
            if total > self.reported_drops {
                let count = total - self.reported_drops;
                self.run.note("dropped", serde_json::json!({ "count": count, "total": total }))?;
                self.reported_drops = total;
            }
            // The journal first: nothing is published that it does not hold.
            observer.sync().map_err(RunError::Observer)?;
            self.run.output()?;
        }
        Ok(())
    }

    /// Declares an SPM's event key once it has posted an event (so that refused payloads on
    /// invented keys cannot use the slots up), so that Zenoh keeps its route: a
    /// put on a key no session declared (what clients usually do) is matched against every
    /// subscription at each message, a declared one only when subscriptions change.
    fn declare_input(&mut self, key: &str) {
        if self.inputs.len() >= MAX_DECLARED_INPUT_KEYS || self.inputs.contains_key(key) {
            return;
        }
        if let Ok(declared) = self.session.declare_keyexpr(key.to_owned()).wait() {
            self.inputs.insert(key.to_owned(), declared);
        }
    }

    /// The clock now: the system's, or under `--clock events` the run's.
    fn clock_now(&self) -> f64 {
        match self.options.clock {
            Clock::System => unix_now(),
            Clock::Events => self.run.now(),
        }
    }

    fn handle(&mut self, input: Input, observer: &mut dyn Observer) -> Result<(), ServeError> {
        match input {
            Input::Event { key, payload } => self.on_event(&key, &payload, observer),
            Input::Task { key, payload } => self.on_task(&key, &payload, observer),
            Input::Clock { payload } => {
                if self.options.clock != Clock::Events {
                    return Ok(self.run.reject(
                        "clock",
                        "bad_payload",
                        "the clock key is for --clock events",
                        observer,
                    )?);
                }
                match serde_json::from_slice::<ClockPayload>(&payload) {
                    Ok(c) if c.t.is_finite() => self.run.advance_to(c.t, observer)?,
                    Ok(c) => self.run.reject(
                        "clock",
                        "bad_payload",
                        &format!("t = {}: expected a finite time", c.t),
                        observer,
                    )?,
                    Err(e) => {
                        self.run.reject("clock", "bad_payload", &format!("{}: {e}", self.keys.clock()), observer)?
                    }
                }
                Ok(())
            }
            Input::Query(query) => {
                let reply = match parse_query(query.parameters().as_str()) {
                    Ok(q) => events_json(self.run.ses(), &q.as_query()),
                    Err(e) => {
                        query.reply_err(e).wait().ok();
                        return Ok(());
                    }
                };
                query.reply(self.keys.query(), reply).wait().ok();
                Ok(())
            }
            Input::Focus(query) => {
                let mut writer = ResultsWriter::new(Vec::new());
                let focus = self.run.ses().focus();
                writer.foa(self.run.ses().now().max(f64::MIN), focus.as_ref()).ok();
                let mut line = writer.get_ref().clone();
                if line.last() == Some(&b'\n') {
                    line.pop();
                }
                query.reply(self.keys.focus(), line).wait().ok();
                Ok(())
            }
            Input::Presence { spm, alive } => {
                Ok(self.run.note("spm", serde_json::json!({ "name": spm, "alive": alive }))?)
            }
        }
    }

    fn on_event(&mut self, key: &str, payload: &[u8], observer: &mut dyn Observer) -> Result<(), ServeError> {
        let spm = Keys::last_chunk(key).to_owned();
        let reject = |run: &mut Run<Sink>, kind: &'static str, reason: String, observer: &mut dyn Observer| {
            run.reject(&spm, kind, &format!("{key}: {reason}"), observer).map_err(ServeError::from)
        };
        if payload.len() > self.options.max_payload {
            let reason = format!("payload of {} bytes, over the limit of {}", payload.len(), self.options.max_payload);
            return reject(&mut self.run, "too_large", reason, observer);
        }
        let now = self.clock_now();
        if let Some((t, event)) = crate::wire::fast(payload, &spm, now) {
            return self.post(key, &spm, (t, now), event, observer);
        }
        let value: serde_json::Value = match serde_json::from_slice(payload) {
            Ok(v) => v,
            Err(e) => return reject(&mut self.run, "bad_payload", format!("not JSON: {e}"), observer),
        };
        let serde_json::Value::Object(mut map) = value else {
            return reject(
                &mut self.run,
                "bad_payload",
                "expected a JSON object with the [[event]] fields".into(),
                observer,
            );
        };
        map.entry("spm").or_insert_with(|| spm.clone().into());
        let t = match map.get("t") {
            None => now,
            Some(v) => match v.as_f64() {
                Some(t) if t.is_finite() => t,
                _ => {
                    return reject(
                        &mut self.run,
                        "bad_payload",
                        format!("field `t` is {v}: expected seconds"),
                        observer,
                    );
                }
            },
        };
        map.insert("t".into(), t.into());
        let event: ReplayEvent = match serde_path_to_error::deserialize(serde_json::Value::Object(map)) {
            Ok(e) => e,
            Err(e) => return reject(&mut self.run, "bad_payload", field_error(&e), observer),
        };
        self.post(key, &spm, (t, now), event, observer)
    }

    /// Posts a parsed event of `spm` (put on `key`) at `t`, or refuses it if stamped too far
    /// ahead of the service's clock `now`.
    fn post(
        &mut self,
        key: &str,
        spm: &str,
        (t, now): (f64, f64),
        event: ReplayEvent,
        observer: &mut dyn Observer,
    ) -> Result<(), ServeError> {
        if self.options.clock == Clock::System && t > now + self.options.future_skew_secs {
            let reason = format!(
                "{key}: stamped {t} s, more than {} s ahead of the service's clock {now} s",
                self.options.future_skew_secs
            );
            return Ok(self.run.reject(spm, "future", &reason, observer)?);
        }
        self.run.post_at(t, event.to_input(), observer)?;
        self.declare_input(key);
        Ok(())
    }

    fn on_task(&mut self, key: &str, payload: &[u8], observer: &mut dyn Observer) -> Result<(), ServeError> {
        let name = Keys::last_chunk(key).to_owned();
        let parsed = serde_json::from_slice::<serde_json::Value>(payload)
            .map_err(|e| format!("not JSON: {e}"))
            .and_then(|v| serde_path_to_error::deserialize::<_, TaskPayload>(v).map_err(|e| field_error(&e)));
        let task: TaskPayload = match parsed {
            Ok(t) => t,
            Err(e) => {
                return Ok(self.run.reject("task", "bad_payload", &format!("{key}: {e}"), observer)?);
            }
        };
        if let Some(t) = task.t
            && self.options.clock == Clock::Events
            && t.is_finite()
        {
            self.run.step_to_input(t, observer)?;
        }
        if let Some(words) = &task.words {
            let words: Vec<&str> = words.iter().map(String::as_str).collect();
            self.run.define_task(&name, &words);
        }
        if let Some(value) = task.value {
            self.run.set_task_value(&name, value, observer)?;
        }
        Ok(())
    }
}

/// A payload's error with the field it is in (`field `az`: invalid type ...`).
fn field_error(e: &serde_path_to_error::Error<serde_json::Error>) -> String {
    match e.path().to_string().as_str() {
        "." => e.inner().to_string(),
        path => format!("field `{path}`: {}", e.inner()),
    }
}

/// The selector parameters of `ses/<robot>/query`.
#[derive(Debug, Default)]
struct QueryParams {
    spm: Option<String>,
    sensor: Option<String>,
    identifier: Option<String>,
    tag: Option<String>,
    node: Option<ses_core::NodeId>,
    direction: Option<(f64, f64)>,
    radius_deg: Option<f64>,
    rings: Option<u32>,
    since: Option<f64>,
    until: Option<f64>,
}

impl QueryParams {
    fn as_query(&self) -> Query<'_> {
        let mut q = Query {
            spm: self.spm.as_deref(),
            identifier: self.identifier.as_deref(),
            tag: self.tag.as_deref(),
            node: self.node,
            t_from: self.since,
            t_to: self.until,
            ..Query::default()
        };
        if let Some(sensor) = &self.sensor {
            q = q.sensor(sensor);
        }
        if let Some((az, el)) = self.direction {
            match (self.radius_deg, self.rings) {
                (Some(r), _) => q = q.cone(ses_core::Cone { az_deg: az, el_deg: el, half_angle_deg: r }),
                (None, rings) => q = q.near(az, el, rings.unwrap_or(0)),
            }
        }
        q
    }
}

/// Parses `spm=..;sensor=..;...` (Zenoh's selector parameters, `;`-separated).
fn parse_query(parameters: &str) -> Result<QueryParams, String> {
    let mut p = QueryParams::default();
    let (mut az, mut el) = (None, None);
    let number = |k: &str, v: &str| -> Result<f64, String> {
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("parameter `{k}` is `{v}`: expected a number"))
    };
    for pair in parameters.split(';').filter(|s| !s.is_empty()) {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        match k {
            "spm" => p.spm = Some(v.to_owned()),
            "sensor" => p.sensor = Some(v.to_owned()),
            "identifier" => p.identifier = Some(v.to_owned()),
            "tag" => p.tag = Some(v.to_owned()),
            "node" => {
                let n: u32 = v.parse().map_err(|_| format!("parameter `node` is `{v}`: expected a node id"))?;
                p.node = Some(ses_core::NodeId::try_from(n).map_err(|e| format!("parameter `node`: {e}"))?);
            }
            "az" => az = Some(number(k, v)?),
            "el" => el = Some(number(k, v)?),
            "radius_deg" => p.radius_deg = Some(number(k, v)?),
            "rings" => p.rings = Some(v.parse().map_err(|_| format!("parameter `rings` is `{v}`: expected a count"))?),
            "since" => p.since = Some(number(k, v)?),
            "until" => p.until = Some(number(k, v)?),
            _ => {
                return Err(format!(
                    "unknown parameter `{k}`: expected spm, sensor, identifier, tag, node, az, el, radius_deg, rings, since, until"
                ));
            }
        }
    }
    match (az, el) {
        (Some(az), el) => p.direction = Some((az, el.unwrap_or(0.0))),
        (None, Some(_)) => return Err("parameter `el` needs `az`".into()),
        (None, None) if p.radius_deg.is_some() || p.rings.is_some() => {
            return Err("`radius_deg` and `rings` need a direction (`az`, `el`)".into());
        }
        _ => {}
    }
    Ok(p)
}

/// The events matching `query`, as a JSON array of results-stream `event` objects.
fn events_json(ses: &Ses, query: &Query<'_>) -> Vec<u8> {
    let mut writer = ResultsWriter::new(Vec::new());
    for e in ses.query(query) {
        writer.event(e.t_posted, e).ok();
    }
    let text = String::from_utf8(writer.get_ref().clone()).unwrap_or_default();
    let mut out = String::from("[");
    for (i, line) in text.lines().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(line);
    }
    out.push(']');
    out.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_parameters_are_read_and_bad_ones_named() {
        let p = parse_query("spm=face_detection;az=20;el=5;rings=1;since=2.5").expect("valid");
        assert_eq!(p.spm.as_deref(), Some("face_detection"));
        assert_eq!(p.direction, Some((20.0, 5.0)));
        assert_eq!(p.rings, Some(1));
        assert_eq!(p.since, Some(2.5));
        for (bad, named) in [
            ("az=north", "`az`"),
            ("colour=red", "unknown parameter `colour`"),
            ("el=3", "`el` needs `az`"),
            ("rings=2", "need a direction"),
            ("node=-1", "`node`"),
            ("az=NaN", "`az`"),
        ] {
            let err = parse_query(bad).expect_err(bad);
            assert!(err.contains(named), "{bad}: {err}");
        }
    }
}
