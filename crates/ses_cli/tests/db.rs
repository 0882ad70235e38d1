//! `ses run --db` and `ses db info` as users script against them (issue 19): exit statuses,
//! files refused and left alone, and a run killed with SIGKILL leaving a database that opens
//! with every scan it committed.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn ses(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ses")).args(args).output().expect("the ses binary runs")
}

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name).display().to_string()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn run_writes_a_database_that_db_info_describes_and_an_existing_one_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("run.sqlite");
    let db_arg = db.to_str().unwrap();
    let out = ses(&["run", &scenario("two-events.toml"), "--db", db_arg, "--quiet"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let info = ses(&["db", "info", db_arg]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let printed = text(&info.stdout);
    for expected in ["schema version  2", "two-events (seed 1)", "complete", "events          2 (0 purged)"] {
        assert!(printed.contains(expected), "{expected:?} in:\n{printed}");
    }
    let json = ses(&["db", "info", db_arg, "--json"]);
    let value: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(value["events"], 2);
    assert_eq!(value["scans"], 51, "5 s at 10 Hz, t = 0 included");

    // Not overwritten unless asked.
    let before = std::fs::read(&db).unwrap();
    let again = ses(&["run", &scenario("two-events.toml"), "--db", db_arg, "--quiet"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(text(&again.stderr).contains("--db-overwrite"), "{}", text(&again.stderr));
    assert_eq!(std::fs::read(&db).unwrap(), before);
    let replaced = ses(&["run", &scenario("two-events.toml"), "--db", db_arg, "--db-overwrite", "--quiet"]);
    assert!(replaced.status.success(), "{}", text(&replaced.stderr));
}

#[test]
fn db_info_refuses_what_is_not_an_ses_database_with_exit_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let notes = dir.path().join("notes.txt");
    std::fs::write(&notes, "not a database\n".repeat(200)).unwrap();
    let out = ses(&["db", "info", notes.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("notes.txt") && err.contains("not an SES database"), "{err}");
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "not a database\n".repeat(200));
    let missing = dir.path().join("missing.sqlite");
    let out = ses(&["db", "info", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("missing.sqlite"));
    // And `ses run --db` will not replace it either.
    let out = ses(&["run", &scenario("two-events.toml"), "--db", notes.to_str().unwrap(), "--db-overwrite"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "not a database\n".repeat(200));
}

/// A replay long enough to be killed in the middle: a day of simulated time at 10 scans a
/// second (each its own transaction), an event every 20 s.
fn long_replay(dir: &Path) -> PathBuf {
    use std::fmt::Write as _;
    let mut toml = String::from("[scenario]\nname = \"long\"\nduration = 86400.0\nseed = 1\n\n[ses]\nfrequency = 14\n");
    for i in 0..4320 {
        let t = f64::from(i) * 20.0 + 0.5;
        let az = f64::from(i % 36) * 10.0 - 175.0;
        writeln!(
            toml,
            "[[event]]\nt = {t}\nspm = \"ir_motion\"\nsensor = \"ir\"\naz = {az}\nel = 0.0\nage_limit = 30.0\n"
        )
        .unwrap();
    }
    let path = dir.join("long.toml");
    std::fs::write(&path, toml).unwrap();
    path
}

fn scans_in(db: &Path) -> i64 {
    let Ok(conn) = rusqlite::Connection::open_with_flags(db, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY) else {
        return 0;
    };
    conn.query_row("SELECT COUNT(*) FROM scans", [], |r| r.get(0)).unwrap_or(0)
}

#[test]
fn a_run_killed_with_sigkill_leaves_a_database_with_every_scan_it_committed() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = long_replay(dir.path());
    let db = dir.path().join("killed.sqlite");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ses"))
        .args(["run", scenario.to_str().unwrap(), "--db", db.to_str().unwrap(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Until a few thousand scans are in (a second or two), then SIGKILL.
    let started = Instant::now();
    let mut seen = 0;
    while seen < 3_000 {
        assert!(started.elapsed() < Duration::from_secs(120), "the run never got going ({seen} scans)");
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended before it was killed: {status}");
        }
        std::thread::sleep(Duration::from_millis(50));
        seen = scans_in(&db);
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();

    let conn = rusqlite::Connection::open(&db).unwrap();
    let check: String = conn.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
    assert_eq!(check, "ok");
    drop(conn);
    let info = ses(&["db", "info", db.to_str().unwrap(), "--json"]);
    assert!(info.status.success(), "{}", text(&info.stderr));
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["status"], "running", "killed before it could say otherwise");
    let scans = info["scans"].as_i64().unwrap();
    assert!(scans >= seen, "{scans} scans after the kill, {seen} seen before it");
    assert!(scans < 864_001, "killed before the end");
    // Every scan committed holds what happened up to it: the events registered by the last
    // one are the replay's events up to then (one every 20 s from 0.5 s).
    let conn = rusqlite::Connection::open(&db).unwrap();
    let last: f64 = conn.query_row("SELECT MAX(t) FROM scans", [], |r| r.get(0)).unwrap();
    let events: i64 =
        conn.query_row("SELECT COUNT(*) FROM ses WHERE t_registered <= ?1", [last], |r| r.get(0)).unwrap();
    assert_eq!(events, ((last - 0.5) / 20.0).floor() as i64 + 1, "at {last} s");
    let in_order: i64 = conn.query_row("SELECT COUNT(*) FROM scans", [], |r| r.get(0)).unwrap();
    assert_eq!(in_order, scans);
    drop(conn);
    // And the SES restores from it at the last scan.
    let db = ses_db::Database::open_read_only(&db).unwrap();
    let restored = db.restore(last).unwrap();
    assert!(restored.live_count() >= 1);
}
