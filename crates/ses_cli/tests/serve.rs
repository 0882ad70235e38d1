//! `ses serve` as a child process on a free loopback port (issue 18), with multicast
//! scouting off in every session: with `--clock events` the events put give the same stream
//! as `ses run` of the scenario that holds them, line for line; the stream is published on
//! `out/<kind>`; the queryables answer; bad payloads get `rejected` lines; SPMs' liveliness
//! tokens appear as `spm` lines; SIGTERM stops it with its summary. Every test stops what it
//! started.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use ses_sim::scenario::Scenario;
use zenoh::Wait;

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(name)
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// A running `ses serve`, killed if the test fails before stopping it.
struct Server {
    child: Option<Child>,
    port: u16,
}

impl Server {
    fn start(args: &[&str]) -> Self {
        let port = free_port();
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let mut child = Command::new(env!("CARGO_BIN_EXE_ses"))
            .arg("serve")
            .args(["--listen", &endpoint])
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Ready once it says so on stderr.
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                tx.send(line).ok();
            }
        });
        let line = rx.recv_timeout(Duration::from_secs(60)).expect("ses serve says it is ready");
        assert!(line.contains("ready"), "{line}");
        Self { child: Some(child), port }
    }

    fn session(&self) -> zenoh::Session {
        let mut config = zenoh::Config::default();
        config.insert_json5("mode", r#""client""#).unwrap();
        config.insert_json5("connect/endpoints", &format!(r#"["tcp/127.0.0.1:{}"]"#, self.port)).unwrap();
        config.insert_json5("scouting/multicast/enabled", "false").unwrap();
        zenoh::open(config).wait().unwrap()
    }

    /// SIGTERM, then the exit status.
    fn stop(mut self) -> std::process::ExitStatus {
        let mut child = self.child.take().unwrap();
        Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
        let started = Instant::now();
        loop {
            if let Some(status) = child.try_wait().unwrap() {
                return status;
            }
            if started.elapsed() > Duration::from_secs(30) {
                child.kill().ok();
                panic!("ses serve did not stop on SIGTERM");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            child.kill().ok();
            child.wait().ok();
        }
    }
}

/// The stream's lines, the summary's wall clock aside.
fn stream_lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with(r#"{"kind":"summary""#) {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("wall_clock_secs");
                v.to_string()
            } else {
                l.to_owned()
            }
        })
        .collect()
}

/// Waits until `n` lines of the given kinds have been published.
fn wait_for(
    sub: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    kinds: &[&str],
    n: usize,
) -> Vec<serde_json::Value> {
    let mut seen = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    while seen.len() < n {
        let left = deadline.saturating_duration_since(Instant::now());
        assert!(!left.is_zero(), "only {} of {n} lines of {kinds:?} published", seen.len());
        if let Ok(Some(sample)) = sub.recv_timeout(left.min(Duration::from_millis(200))) {
            let line: serde_json::Value = serde_json::from_slice(&sample.payload().to_bytes()).unwrap();
            let kind = line["kind"].as_str().unwrap().to_owned();
            assert!(sample.key_expr().as_str().ends_with(&format!("/out/{kind}")), "{}", sample.key_expr());
            if kinds.contains(&kind.as_str()) {
                seen.push(line);
            }
        }
    }
    seen
}

fn replay_through_the_service(scenario_file: &str) {
    let path = scenario_path(scenario_file);
    let scenario = Scenario::load(&path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let served = dir.path().join("served.jsonl");
    let server = Server::start(&[
        "--clock",
        "events",
        "--name",
        "replay",
        "--scenario",
        path.to_str().unwrap(),
        "--out",
        served.to_str().unwrap(),
    ]);
    let session = server.session();
    let out = session.declare_subscriber("ses/replay/out/**").wait().unwrap();
    // Give the subscription a moment to reach the service before the first put.
    std::thread::sleep(Duration::from_millis(300));
    for event in &scenario.events {
        let payload = serde_json::to_vec(event).unwrap();
        // Blocking congestion control: Zenoh's default drops a put when the link is congested.
        session
            .put(format!("ses/replay/event/{}", event.spm), payload)
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .unwrap();
    }
    // The lines come back on out/<kind> (the first few at least: a subscriber that cannot keep
    // up loses lines rather than stall the service, and this machine may be busy).
    wait_for(&out, &["event", "rejected"], scenario.events.len().min(2));
    // Unread lines would fill the subscriber's queue and hold up the session's replies.
    drop(out);
    // The focus query waits in the same queue as the events: once it is answered, every event
    // before it has been handled.
    let replies = session.get("ses/replay/focus").timeout(Duration::from_secs(30)).wait().unwrap();
    let reply = replies.recv().unwrap();
    let focus: serde_json::Value = serde_json::from_slice(&reply.result().unwrap().payload().to_bytes()).unwrap();
    assert_eq!(focus["kind"], "foa");
    let spm = &scenario.events[0].spm;
    let replies = session.get(format!("ses/replay/query?spm={spm}")).timeout(Duration::from_secs(5)).wait().unwrap();
    let reply = replies.recv().unwrap();
    let events: serde_json::Value = serde_json::from_slice(&reply.result().unwrap().payload().to_bytes()).unwrap();
    assert!(events.as_array().unwrap().iter().all(|e| e["spm"] == spm.as_str() && e["kind"] == "event"), "{events}");
    session.close().wait().unwrap();
    let status = server.stop();
    assert!(status.success(), "{status}");

    let ran = dir.path().join("ran.jsonl");
    let run = Command::new(env!("CARGO_BIN_EXE_ses"))
        .args(["run", path.to_str().unwrap(), "--out", ran.to_str().unwrap(), "--quiet"])
        .status()
        .unwrap();
    assert!(run.success());
    let (served, ran) = (stream_lines(&served), stream_lines(&ran));
    assert_eq!(served.len(), ran.len(), "{scenario_file}: lines served vs run");
    for (i, (a, b)) in served.iter().zip(&ran).enumerate() {
        assert_eq!(a, b, "{scenario_file}: line {i}");
    }
}

#[test]
fn events_put_give_the_stream_of_ses_run_of_the_replay_that_holds_them() {
    replay_through_the_service("scenarios/two-events.toml");
}

#[test]
fn a_longer_replay_with_a_task_change_and_exponential_decay_matches_too() {
    replay_through_the_service("tests/golden/demo-events.toml");
}

#[test]
fn bad_payloads_are_rejected_by_name_and_spm_tokens_are_reported() {
    let server = Server::start(&["--clock", "events", "--name", "bad", "--max-payload", "2000"]);
    let session = server.session();
    let out = session.declare_subscriber("ses/bad/out/**").wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let cases: [(&str, Vec<u8>, &str); 7] = [
        ("ses/bad/event/ir", b"not json".to_vec(), "not JSON"),
        ("ses/bad/event/ir", br#"[1, 2]"#.to_vec(), "expected a JSON object"),
        ("ses/bad/event/ir", br#"{"sensor": "ir", "az": "north"}"#.to_vec(), "az"),
        ("ses/bad/event/ir", br#"{"sensor": "ir", "az": 10.0, "colour": "red"}"#.to_vec(), "colour"),
        ("ses/bad/event/ir", br#"{"sensor": "ir", "az": 1e999}"#.to_vec(), "not JSON"),
        (
            "ses/bad/event/ir",
            format!(r#"{{"sensor": "ir", "az": 1.0, "tags": ["{}"]}}"#, "x".repeat(3000)).into_bytes(),
            "over the limit",
        ),
        ("ses/bad/task/look", br#"{"value": "high"}"#.to_vec(), "task/look"),
    ];
    for (key, payload, _) in &cases {
        session.put(*key, payload.clone()).wait().unwrap();
    }
    // One good event and an unknown task after them: the service is still serving.
    session.put("ses/bad/event/ir", br#"{"sensor": "ir", "az": 10.0, "t": 1.0}"#.to_vec()).wait().unwrap();
    session.put("ses/bad/task/nobody", br#"{"value": 1.0}"#.to_vec()).wait().unwrap();
    let token = session.liveliness().declare_token("ses/bad/spm/my_detector").wait().unwrap();
    let lines = wait_for(&out, &["rejected", "event", "spm"], cases.len() + 3);
    let rejected: Vec<&serde_json::Value> = lines.iter().filter(|l| l["kind"] == "rejected").collect();
    assert_eq!(rejected.len(), cases.len() + 1, "{lines:#?}");
    for ((key, _, named), line) in cases.iter().zip(&rejected) {
        let reason = line["reason"].as_str().unwrap();
        assert!(reason.contains(named), "{key}: {reason}");
    }
    assert!(rejected[cases.len()]["reason"].as_str().unwrap().contains("nobody"), "{:?}", rejected[cases.len()]);
    assert_eq!(lines.iter().filter(|l| l["kind"] == "event").count(), 1);
    let spm = lines.iter().find(|l| l["kind"] == "spm").unwrap();
    assert_eq!((spm["name"].as_str(), spm["alive"].as_bool()), (Some("my_detector"), Some(true)));
    drop(token);
    let gone = wait_for(&out, &["spm"], 1);
    assert_eq!(gone[0]["alive"], false, "the token's end is reported");
    session.close().wait().unwrap();
    assert!(server.stop().success());
}

/// The Python SPM of `examples/python_spm.py`, with the PyPI client of the same version as
/// the service's crate (`SES_ZENOH_PYTHON`, made by `examples/install-python.sh`, which
/// `.ci/run` runs; without it the test says it skipped).
#[test]
fn the_python_spm_example_posts_events_changes_a_task_and_sees_the_focus() {
    let Some(python) = std::env::var_os("SES_ZENOH_PYTHON") else {
        eprintln!("skipped: SES_ZENOH_PYTHON is not set (bash examples/install-python.sh makes it)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let served = dir.path().join("served.jsonl");
    let server = Server::start(&["--clock", "events", "--name", "py", "--out", served.to_str().unwrap()]);
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/python_spm.py");
    let out = Command::new(python)
        .arg(example)
        .args(["--connect", &format!("tcp/127.0.0.1:{}", server.port), "--name", "py", "--events", "20"])
        .output()
        .unwrap();
    let printed = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{printed}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(printed.contains("events near 30 deg: 15"), "{printed}");
    assert!(printed.lines().any(|l| l.starts_with("focus at") && l.contains("node 916")), "{printed}");
    assert!(server.stop().success());
    let lines = stream_lines(&served);
    assert_eq!(lines.iter().filter(|l| l.contains(r#""kind":"event""#)).count(), 20);
    assert!(lines.iter().any(|l| l.contains(r#""kind":"task""#) && l.contains("look_at_faces")));
    assert!(lines.iter().any(|l| l.contains(r#""kind":"spm""#) && l.contains("python_camera")));
}

fn unix_now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64()
}

/// Under the system clock: an event without `t` is stamped on receipt; one stamped in the
/// past keeps its own detection time; one beyond the skew ahead is refused.
#[test]
fn the_system_clock_stamps_keeps_late_events_own_time_and_refuses_the_far_future() {
    let server = Server::start(&["--name", "sys", "--future-skew", "1.0"]);
    let session = server.session();
    let out = session.declare_subscriber("ses/sys/out/**").wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let now = unix_now();
    session.put("ses/sys/event/ir", br#"{"sensor": "ir", "az": 10.0}"#.to_vec()).wait().unwrap();
    let late = format!(r#"{{"sensor": "ir", "az": 50.0, "t": {}, "latency": 0.5, "age_limit": 30.0}}"#, now - 5.0);
    session.put("ses/sys/event/ir", late.into_bytes()).wait().unwrap();
    let far = format!(r#"{{"sensor": "ir", "az": 90.0, "t": {}}}"#, now + 100.0);
    session.put("ses/sys/event/ir", far.into_bytes()).wait().unwrap();
    let lines = wait_for(&out, &["event", "rejected"], 3);
    let events: Vec<&serde_json::Value> = lines.iter().filter(|l| l["kind"] == "event").collect();
    assert_eq!(events.len(), 2, "{lines:#?}");
    let stamped = events.iter().find(|e| e["az"] == 10.0).unwrap();
    assert!((stamped["t"].as_f64().unwrap() - now).abs() < 5.0, "stamped on receipt: {stamped}");
    let kept = events.iter().find(|e| e["az"] == 50.0).unwrap();
    assert!((kept["t_detect"].as_f64().unwrap() - (now - 5.5)).abs() < 1e-6, "its own detection time: {kept}");
    let refused = lines.iter().find(|l| l["kind"] == "rejected").unwrap();
    assert_eq!(refused["reason_kind"], "future", "{refused}");
    session.close().wait().unwrap();
    assert!(server.stop().success());
}

/// A flood from one publisher into a small queue: every input is accounted for in the
/// stream (`--out`), as an `event` line or in a `dropped` count; memory stays bounded by the
/// queue, and the service still answers afterwards. (The published `out/<kind>` lines use
/// Zenoh's default congestion control, which drops for a subscriber that cannot keep up
/// rather than stall the service, so the file is what is counted.)
#[test]
fn a_flood_is_shed_with_counted_drops_and_the_service_keeps_answering() {
    let dir = tempfile::tempdir().unwrap();
    let served = dir.path().join("flood.jsonl");
    let server =
        Server::start(&["--clock", "events", "--name", "flood", "--queue", "256", "--out", served.to_str().unwrap()]);
    let session = server.session();
    let n: u32 = 20_000;
    for i in 0..n {
        let payload = format!(
            r#"{{"sensor": "ir", "az": {}, "t": {}, "age_limit": 1.0}}"#,
            f64::from(i % 360) - 179.0,
            f64::from(i) * 1e-4
        );
        session
            .put("ses/flood/event/ir", payload.into_bytes())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .unwrap();
    }
    // A query queued behind the flood is answered once the queue has drained (a query that
    // found the queue full is dropped too: ask again).
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut queries = 0_u64;
    loop {
        assert!(Instant::now() < deadline, "the service never answered after the flood");
        queries += 1;
        let replies = session.get("ses/flood/focus").timeout(Duration::from_secs(2)).wait().unwrap();
        if replies.recv().is_ok_and(|r| r.result().is_ok()) {
            break;
        }
    }
    session.close().wait().unwrap();
    assert!(server.stop().success());
    let lines = stream_lines(&served);
    let events = lines.iter().filter(|l| l.contains(r#""kind":"event""#) || l.contains(r#""kind":"rejected""#)).count();
    let dropped = lines
        .iter()
        .filter(|l| l.contains(r#""kind":"dropped""#))
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["total"].as_u64().unwrap())
        .max()
        .unwrap_or(0);
    // Dropped inputs are counted whatever they were: the queries that found the queue full too.
    let accounted = events as u64 + dropped;
    assert!(
        (u64::from(n)..=u64::from(n) + queries).contains(&accounted),
        "{events} events + {dropped} dropped, {n} events and {queries} queries sent"
    );
}

/// `--db` is the service's journal: what it published is in the file when it is killed with
/// SIGKILL, and a restart on the same file has the live events back and goes on from them.
#[test]
fn after_sigkill_a_restart_on_the_same_journal_has_the_live_events_back() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("journal.sqlite");
    let db_arg = db.to_str().unwrap();
    let server = Server::start(&["--clock", "events", "--name", "j", "--db", db_arg]);
    let session = server.session();
    let out = session.declare_subscriber("ses/j/out/**").wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    for i in 1..=10 {
        let payload = format!(r#"{{"sensor": "ir", "az": {}, "t": {i}.0, "age_limit": 1000.0}}"#, 10 * i);
        session.put("ses/j/event/ir", payload.into_bytes()).wait().unwrap();
    }
    let published = wait_for(&out, &["event"], 10);
    session.close().wait().unwrap();
    let mut server = server;
    let mut child = server.child.take().unwrap();
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // Everything published is in the journal.
    let conn = rusqlite::Connection::open(&db).unwrap();
    for line in &published {
        let found: i64 = conn
            .query_row("SELECT COUNT(*) FROM ses WHERE id = ?1", [line["id"].as_i64().unwrap()], |r| r.get(0))
            .unwrap();
        assert_eq!(found, 1, "published but not in the journal: {line}");
    }
    drop(conn);

    let server = Server::start(&["--clock", "events", "--name", "j", "--db", db_arg]);
    let session = server.session();
    let out = session.declare_subscriber("ses/j/out/**").wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let replies = session.get("ses/j/query").timeout(Duration::from_secs(5)).wait().unwrap();
    let live: serde_json::Value =
        serde_json::from_slice(&replies.recv().unwrap().result().unwrap().payload().to_bytes()).unwrap();
    assert_eq!(live.as_array().unwrap().len(), 10, "the live events are back: {live}");
    session
        .put("ses/j/event/ir", br#"{"sensor": "ir", "az": 5.0, "t": 11.0, "age_limit": 1000.0}"#.to_vec())
        .wait()
        .unwrap();
    let next = wait_for(&out, &["event"], 1);
    assert_eq!(next[0]["id"], 10, "ids go on from the journal's");
    session.close().wait().unwrap();
    assert!(server.stop().success());
    let info = Command::new(env!("CARGO_BIN_EXE_ses")).args(["db", "info", db_arg, "--json"]).output().unwrap();
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!((info["events"].as_u64(), info["status"].as_str()), (Some(11), Some("complete")), "{info}");
}

/// `--rrd` records the service's SES as `ses run --rrd` does.
/// Puts three events (at 1.5, 2.5 and 3.5 s) and a clock at 6 s into the service of
/// `robot`, waits for its focus query to answer (so all were taken in), and stops it.
fn three_events_then_stop(server: Server, robot: &str) {
    let session = server.session();
    for (i, az) in [10.0, 12.0, -80.0].iter().enumerate() {
        let payload = format!(r#"{{"sensor": "ir", "az": {az}, "t": {}.5}}"#, i + 1);
        session
            .put(format!("ses/{robot}/event/ir"), payload.into_bytes())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .unwrap();
    }
    session.put(format!("ses/{robot}/clock"), br#"{"t": 6.0}"#.to_vec()).wait().unwrap();
    let replies = session.get(format!("ses/{robot}/focus")).timeout(Duration::from_secs(10)).wait().unwrap();
    assert!(replies.recv().unwrap().result().is_ok());
    session.close().wait().unwrap();
    assert!(server.stop().success());
}

#[test]
fn the_service_records_a_rerun_file_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("served.rrd");
    let server = Server::start(&["--clock", "events", "--name", "rec", "--rrd", rrd.to_str().unwrap()]);
    three_events_then_stop(server, "rec");
    let bytes = std::fs::read(&rrd).unwrap();
    assert!(bytes.len() > 1000 && bytes.starts_with(b"RRF"), "{} bytes", bytes.len());
}

/// `--rerun-connect` streams the service's SES to a running Rerun viewer: here Rerun's own
/// server, bound to loopback, saving what it receives (`rerun --save`), read back after the
/// service stopped. Needs the `rerun` of `SES_RERUN_PYTHON`'s venv
/// (`bash crates/ses_rerun/install-readback.sh`); without it the test says it skipped.
#[test]
fn rerun_connect_streams_the_ses_to_a_running_viewer() {
    let Some(python) = std::env::var_os("SES_RERUN_PYTHON").map(PathBuf::from) else {
        eprintln!("skipped: SES_RERUN_PYTHON is not set (bash crates/ses_rerun/install-readback.sh)");
        return;
    };
    // The viewer binary itself: the venv's `rerun` script runs it as a child, which killing
    // the script would leave behind.
    let found = Command::new(&python)
        .args(["-c", "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))"])
        .output()
        .unwrap();
    assert!(found.status.success(), "{}", String::from_utf8_lossy(&found.stderr));
    let rerun = PathBuf::from(String::from_utf8(found.stdout).unwrap().trim());
    assert!(rerun.exists(), "{}", rerun.display());
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("viewer.rrd");
    let port = free_port();
    let _viewer = Killed(
        Command::new(&rerun)
            .args(["--bind", "127.0.0.1", "--port", &port.to_string(), "--save", saved.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "rerun never listened on {port}");
        std::thread::sleep(Duration::from_millis(50));
    }
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let server = Server::start(&["--clock", "events", "--name", "live", "--rerun-connect", &url]);
    three_events_then_stop(server, "live");

    // What the viewer received: the dome, the three events' points, the focus.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ses_rerun/tests/readback.py");
    let deadline = Instant::now() + Duration::from_secs(30);
    let report = loop {
        let read = Command::new(&python).arg(&script).arg(&saved).output().unwrap();
        if read.status.success() {
            let report: serde_json::Value = serde_json::from_slice(&read.stdout).unwrap();
            if report["entities"]["ses/events"]["rows"].as_u64().is_some_and(|n| n > 0)
                && report["entities"].get("ses/focus").is_some()
            {
                break report;
            }
        }
        assert!(
            Instant::now() < deadline,
            "the viewer never had the events: {}",
            String::from_utf8_lossy(&read.stderr)
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    let events = &report["entities"]["ses/events"];
    assert_eq!(events["last"]["Points3D:positions"].as_u64(), Some(3), "{events}");
    assert!(report["entities"].get("ses/dome").is_some());
    assert!(report["blueprints"].as_u64().is_some_and(|n| n >= 1), "the viewer got a layout");
}

/// A Zenoh config with an access-control rule that denies incoming puts on the event keys is
/// honoured: an event put there never reaches the SES, while other keys still work.
#[test]
fn an_access_control_rule_denying_event_puts_is_honoured() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("zenoh.json5");
    std::fs::write(
        &config,
        r#"{
  mode: "peer",
  scouting: { multicast: { enabled: false } },
  access_control: {
    enabled: true,
    default_permission: "allow",
    rules: [
      { id: "no-events", messages: ["put"], flows: ["ingress"], permission: "deny", key_exprs: ["ses/acl/event/**"] },
    ],
    subjects: [ { id: "everyone" } ],
    policies: [ { rules: ["no-events"], subjects: ["everyone"] } ],
  },
}"#,
    )
    .unwrap();
    let served = dir.path().join("acl.jsonl");
    let server = Server::start(&[
        "--clock",
        "events",
        "--name",
        "acl",
        "--zenoh-config",
        config.to_str().unwrap(),
        "--out",
        served.to_str().unwrap(),
    ]);
    let session = server.session();
    std::thread::sleep(Duration::from_millis(300));
    session
        .put("ses/acl/event/ir", br#"{"sensor": "ir", "az": 10.0, "t": 1.0}"#.to_vec())
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .unwrap();
    session
        .put("ses/acl/task/look", br#"{"words": ["ir"], "value": 1.0}"#.to_vec())
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .unwrap();
    // The task reached the service (not denied); the event did not.
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let replies = session.get("ses/acl/query").timeout(Duration::from_secs(5)).wait().unwrap();
        let live: serde_json::Value =
            serde_json::from_slice(&replies.recv().unwrap().result().unwrap().payload().to_bytes()).unwrap();
        assert_eq!(live.as_array().unwrap().len(), 0, "a denied event reached the SES: {live}");
        let text = std::fs::read_to_string(&served).unwrap_or_default();
        if text.contains(r#""kind":"task""#) || Instant::now() > deadline {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    session.close().wait().unwrap();
    assert!(server.stop().success());
    let lines = stream_lines(&served);
    assert!(lines.iter().any(|l| l.contains(r#""kind":"task""#)), "the task got through: {lines:#?}");
    assert!(!lines.iter().any(|l| l.contains(r#""kind":"event""#)), "no event: {lines:#?}");
}

/// The SPM process of [`an_spm_killed_mid_stream_is_reported_gone_and_the_service_goes_on`]:
/// this test binary run again with `SES_SERVE_TEST_SPM_PORT` set. It declares a liveliness
/// token and puts events until it is killed. Run as an ordinary test it returns at once.
#[test]
fn vanishing_spm_process() {
    let Ok(port) = std::env::var("SES_SERVE_TEST_SPM_PORT") else { return };
    let mut config = zenoh::Config::default();
    config.insert_json5("mode", r#""client""#).unwrap();
    config.insert_json5("connect/endpoints", &format!(r#"["tcp/127.0.0.1:{port}"]"#)).unwrap();
    config.insert_json5("scouting/multicast/enabled", "false").unwrap();
    let session = zenoh::open(config).wait().unwrap();
    let _token = session.liveliness().declare_token("ses/vanish/spm/doomed_camera").wait().unwrap();
    for i in 0_u64.. {
        let payload = format!(r#"{{"sensor": "visual", "az": {}, "el": 5.0}}"#, (i % 90) as f64);
        session.put("ses/vanish/event/doomed_camera", payload.into_bytes()).wait().unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// A child process killed (SIGKILL) when dropped, if it still runs: a failing test leaves
/// nothing behind.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        self.0.kill().ok();
        self.0.wait().ok();
    }
}

/// An SPM process killed with SIGKILL in the middle of its stream (no goodbye, its TCP
/// connection cut by the kernel): the service reports it gone with an `spm` line, every
/// event it had received is in the SES, and it goes on serving other clients.
#[test]
fn an_spm_killed_mid_stream_is_reported_gone_and_the_service_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let served = dir.path().join("vanish.jsonl");
    let server = Server::start(&["--name", "vanish", "--out", served.to_str().unwrap()]);
    let session = server.session();
    let out = session.declare_subscriber("ses/vanish/out/**").wait().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let mut spm = Killed(
        Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "vanishing_spm_process", "--nocapture"])
            .env("SES_SERVE_TEST_SPM_PORT", server.port.to_string())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let appeared = wait_for(&out, &["spm"], 1);
    assert_eq!((appeared[0]["name"].as_str(), appeared[0]["alive"].as_bool()), (Some("doomed_camera"), Some(true)));
    wait_for(&out, &["event"], 50);
    spm.0.kill().unwrap();
    spm.0.wait().unwrap();
    let gone = wait_for(&out, &["spm"], 1);
    assert_eq!((gone[0]["name"].as_str(), gone[0]["alive"].as_bool()), (Some("doomed_camera"), Some(false)));

    // Another client is still served: its event is registered, and the focus query answers.
    session.put("ses/vanish/event/ir", br#"{"sensor": "ir", "az": -120.0}"#.to_vec()).wait().unwrap();
    let after = wait_for(&out, &["event"], 1);
    assert!(after.iter().any(|e| e["spm"] == "ir"), "{after:?}");
    let replies = session.get("ses/vanish/focus").timeout(Duration::from_secs(5)).wait().unwrap();
    assert!(replies.recv().is_ok_and(|r| r.result().is_ok()), "the focus query is answered");
    session.close().wait().unwrap();
    assert!(server.stop().success());

    // Each of the dead SPM's events that reached the service is a whole line of the stream.
    let lines = stream_lines(&served);
    let theirs: Vec<serde_json::Value> = lines
        .iter()
        .filter(|l| l.contains(r#""kind":"event""#) && l.contains("doomed_camera"))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(theirs.len() >= 50, "{} events of the killed SPM", theirs.len());
    assert!(theirs.iter().all(|e| e["sensor"] == "visual" && e["az"].as_f64().is_some()));
    assert!(lines.iter().any(|l| l.contains(r#""kind":"summary""#)), "the service ended with its summary");
}
