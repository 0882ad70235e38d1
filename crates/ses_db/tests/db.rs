//! The SES database against the run that wrote it (issue 19): its counts are the stream's,
//! the Activation table recomputes the stream's salience in SQL, a restore at any time
//! continues the run exactly, and bad files are refused and left as they were.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};

use ses_db::{Database, DbError, DbWriter, RunInfo, SCHEMA_VERSION};
use ses_sim::runner::{self, NoObserver, Run};
use ses_sim::scenario::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario(path: &str) -> Scenario {
    Scenario::load(&root().join(path)).unwrap()
}

/// Runs `scenario` into a database at `path`; the results stream.
fn run_with_db(scenario: &Scenario, path: &Path) -> Vec<serde_json::Value> {
    let seed = scenario.scenario.seed;
    let mut writer = DbWriter::create(path, false, RunInfo::of(scenario, seed)).unwrap();
    let mut out = Vec::new();
    let summary = runner::run(scenario, seed, None, &mut out, &mut writer).unwrap();
    writer.finish(&summary).unwrap();
    lines(&out)
}

fn lines(out: &[u8]) -> Vec<serde_json::Value> {
    String::from_utf8(out.to_vec()).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn stream_text(out: &[u8]) -> Vec<String> {
    // The summary's wall clock aside, every line as written.
    String::from_utf8(out.to_vec())
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with(r#"{"kind":"summary""#))
        .map(str::to_owned)
        .collect()
}

fn of_kind<'a>(stream: &'a [serde_json::Value], kind: &str) -> Vec<&'a serde_json::Value> {
    stream.iter().filter(|l| l["kind"] == kind).collect()
}

#[test]
fn the_tables_hold_what_the_stream_says() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("demo.sqlite");
    let stream = run_with_db(&scenario("scenarios/demo.toml"), &path);
    let db = Database::open_read_only(&path).unwrap();
    let info = db.info().unwrap();
    let summary = of_kind(&stream, "summary")[0];
    assert_eq!(info.schema_version, SCHEMA_VERSION);
    assert_eq!(info.status.as_deref(), Some("complete"));
    assert_eq!(info.events, summary["events"].as_u64().unwrap());
    assert_eq!(info.purged, summary["purged"].as_u64().unwrap());
    assert_eq!(info.rejected, summary["rejected"].as_u64().unwrap());
    assert_eq!(info.scans, summary["scans"].as_u64().unwrap());
    assert_eq!(info.focus_changes, summary["foa_changes"].as_u64().unwrap());
    assert_eq!(info.bindings, summary["bindings"].as_u64().unwrap());
    assert!(info.events > 100, "{info:?}");
    let conn = db.connection();
    // Each event line is a row with the same fields.
    for line in of_kind(&stream, "event") {
        let id = line["id"].as_i64().unwrap();
        let (spm, az, node, t_detect): (String, f64, i64, f64) = conn
            .query_row("SELECT spm, az, node, t_detect FROM ses WHERE id = ?1", [id], |r| {
                Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?))
            })
            .unwrap();
        assert_eq!(spm, line["spm"].as_str().unwrap());
        assert_eq!(az, line["az"].as_f64().unwrap());
        assert_eq!(node, line["node"].as_i64().unwrap());
        assert_eq!(t_detect, line["t_detect"].as_f64().unwrap());
    }
    // Purged events keep their rows, with the purge's time.
    for line in of_kind(&stream, "purge") {
        for id in line["events"].as_array().unwrap() {
            let purged_at: f64 = conn
                .query_row("SELECT purged_at FROM ses WHERE id = ?1", [id.as_i64().unwrap()], |r| r.get(0))
                .unwrap();
            assert_eq!(purged_at, line["t"].as_f64().unwrap());
        }
    }
    // The focus table is the stream's foa lines, contributors included.
    let foa = of_kind(&stream, "foa");
    let focus_rows: Vec<(f64, Option<i64>, f64)> = conn
        .prepare("SELECT t, node, salience FROM focus ORDER BY id")
        .unwrap()
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(focus_rows.len(), foa.len());
    for (row, line) in focus_rows.iter().zip(&foa) {
        assert_eq!(row.0, line["t"].as_f64().unwrap());
        assert_eq!(row.1, line["node"].as_i64());
        assert_eq!(row.2, line["salience"].as_f64().unwrap());
    }
    // Contributors and bound groups, row by row through the views, are the lines' lists.
    let focus_ids: Vec<i64> = conn
        .prepare("SELECT id FROM focus ORDER BY id")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    for (id, line) in focus_ids.iter().zip(&foa) {
        let rows: Vec<(i64, f64)> = conn
            .prepare("SELECT event, share FROM focus_contributors WHERE focus = ?1")
            .unwrap()
            .query_map([id], |r| Ok((r.get(0)?, r.get(1)?)))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let listed: Vec<(i64, f64)> = line["contributors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| (c["event"].as_i64().unwrap(), c["share"].as_f64().unwrap()))
            .collect();
        assert_eq!(rows, listed, "focus {id}");
    }
    let bindings = of_kind(&stream, "binding");
    let binding_rows: Vec<(i64, Option<i64>)> = conn
        .prepare("SELECT id, node FROM bindings ORDER BY id")
        .unwrap()
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(binding_rows.len(), bindings.len());
    for ((id, node), line) in binding_rows.iter().zip(&bindings) {
        assert_eq!(*node, line["node"].as_i64());
        let events: Vec<i64> = conn
            .prepare("SELECT event FROM binding_events WHERE binding = ?1")
            .unwrap()
            .query_map([id], |r| r.get(0))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let listed: Vec<i64> = line["events"].as_array().unwrap().iter().map(|e| e.as_i64().unwrap()).collect();
        assert_eq!(events, listed, "binding {id}");
    }
    // The robot's joints were recorded, and the head moved.
    let head_rows: i64 =
        conn.query_row("SELECT COUNT(*) FROM robot_pose WHERE joint = 'l_pan'", [], |r| r.get(0)).unwrap();
    assert!(head_rows > 1, "the head moved: {head_rows} rows");
    let posed: i64 = conn.query_row("SELECT COUNT(DISTINCT event) FROM event_pose", [], |r| r.get(0)).unwrap();
    assert!(posed > 0);
}

/// The seed's computed tables, checked with SQL: a node's salience at the time of each focus
/// change, summed from the `activation` rows of the events live then, equals the stream's
/// `foa` salience (linear decay, no inhibition: the demo's options).
#[test]
fn salience_recomputed_from_the_activation_table_in_sql_is_the_streams() {
    let additive = salience_from_sql_is_the_streams(&scenario("scenarios/demo.toml"));
    // Task relevance multiplying the incidence (the green block's task from 12 s on): the
    // Activation table holds that form's factors, and the same SQL sum gives the stream's.
    let mut multiplicative = scenario("scenarios/demo.toml");
    multiplicative.ses.task_relevance = ses_core::TaskRelevanceForm::Multiplicative;
    let other = salience_from_sql_is_the_streams(&multiplicative);
    assert_ne!(additive, other, "the form changes the Attention table once the task is current");
}

/// Checks every focus line's salience against the SQL sum over the Activation table, and the
/// Attention table at the last focus; returns the Attention table's last row.
fn salience_from_sql_is_the_streams(scenario: &Scenario) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("demo.sqlite");
    let stream = run_with_db(scenario, &path);
    let db = Database::open_read_only(&path).unwrap();
    let sql = "
        SELECT SUM(a.incidence * (1.0 - (?1 - e.t_detect) / COALESCE(
                   (SELECT c.age_limit FROM event_changes c WHERE c.event = e.id AND c.t <= ?1
                    ORDER BY c.t DESC LIMIT 1), e.age_limit))
               + a.task_relevance)
        FROM activation a JOIN ses e ON e.id = a.event
        WHERE a.node = ?2
          AND e.t_registered <= ?1 AND (e.purged_at IS NULL OR e.purged_at > ?1)
          AND a.t = (SELECT MAX(f.t) FROM event_factors f WHERE f.event = a.event AND f.t <= ?1)";
    let mut checked = 0;
    for line in of_kind(&stream, "foa").iter().filter(|l| !l["node"].is_null()) {
        let (t, node, salience) =
            (line["t"].as_f64().unwrap(), line["node"].as_i64().unwrap(), line["salience"].as_f64().unwrap());
        let sum: f64 = db.connection().query_row(sql, rusqlite::params![t, node], |r| r.get(0)).unwrap();
        assert!(
            (sum - salience).abs() <= 1e-9 * salience.abs().max(1.0),
            "node {node} at {t} s: SQL {sum}, stream {salience}"
        );
        checked += 1;
    }
    // The demo's focus moves a few times (its still sources stay on their nodes).
    assert!(checked >= 3, "{checked} focus changes checked");
    // The Attention table agrees with the stream at the focus too.
    let line = of_kind(&stream, "foa").into_iter().rfind(|l| !l["node"].is_null()).unwrap();
    let (t, node) = (line["t"].as_f64().unwrap(), line["node"].as_i64().unwrap());
    let stored: f64 = db
        .connection()
        .query_row(
            "SELECT salience FROM attention WHERE node = ?2 AND t <= ?1 ORDER BY t DESC LIMIT 1",
            rusqlite::params![t, node],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(stored, line["salience"].as_f64().unwrap());
    // The last scan (after the task became current): the SQL sum at its most salient nodes.
    let (t, last): (f64, String) = db
        .connection()
        .query_row("SELECT t, saliences FROM attention_scans ORDER BY t DESC LIMIT 1", [], |r| {
            Ok((r.get(0)?, r.get(1)?))
        })
        .unwrap();
    assert!(t > 12.0, "the last scan at {t} s");
    let saliences: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&last).unwrap();
    let mut top: Vec<(i64, f64)> =
        saliences.iter().map(|(node, s)| (node.parse().unwrap(), s.as_f64().unwrap())).collect();
    top.sort_by(|a, b| b.1.total_cmp(&a.1));
    for &(node, salience) in top.iter().take(3) {
        let sum: f64 = db.connection().query_row(sql, rusqlite::params![t, node], |r| r.get(0)).unwrap();
        assert!((sum - salience).abs() <= 1e-9 * salience.abs().max(1.0), "node {node} at {t} s: {sum} vs {salience}");
    }
    last
}

/// Restored from the database at several times and swapped into a run stepped to the same
/// time, the SES continues exactly as the uninterrupted run: the same stream, line for line.
fn restore_continues_the_run(path: &str, times: &[f64]) {
    let scenario = scenario(path);
    let seed = scenario.scenario.seed;
    let dir = tempfile::tempdir().unwrap();
    let db_path = dir.path().join("run.sqlite");
    let mut writer = DbWriter::create(&db_path, false, RunInfo::of(&scenario, seed)).unwrap();
    let mut out = Vec::new();
    let summary = runner::run(&scenario, seed, None, &mut out, &mut writer).unwrap();
    writer.finish(&summary).unwrap();
    let uninterrupted = stream_text(&out);
    let db = Database::open_read_only(&db_path).unwrap();
    for &t in times {
        let mut run = Run::new(&scenario, seed, None, Vec::new(), &mut NoObserver).unwrap();
        run.step_until(t, &mut NoObserver).unwrap();
        let restored = db.restore(t).unwrap();
        let original = run.swap_ses(restored).unwrap();
        assert!(original.live_count() > 0, "{path} at {t} s: something to restore");
        assert_eq!(run.ses().live_count(), original.live_count(), "{path} at {t} s");
        let (_, continued) = run.finish(&mut NoObserver).unwrap();
        let continued = stream_text(&continued);
        assert_eq!(continued.len(), uninterrupted.len(), "{path} restored at {t} s");
        for (i, (a, b)) in continued.iter().zip(&uninterrupted).enumerate() {
            assert_eq!(a, b, "{path} restored at {t} s: line {i} differs");
        }
    }
}

#[test]
fn a_restore_of_the_demo_continues_it_exactly() {
    restore_continues_the_run("scenarios/demo.toml", &[2.0, 7.35, 12.0, 12.05, 17.9]);
}

#[test]
fn a_restore_continues_exactly_under_exponential_decay_inhibition_and_habit_boost() {
    restore_continues_the_run("tests/golden/demo-events.toml", &[3.0, 9.5, 12.0, 15.55, 19.0]);
}

/// A replay that exercises what the demo does not: events expiring all through it, band
/// events, refusals, task changes, an age rule, and the pre-filter's same-place radius (whose
/// anchors a restore must find in the `ses` table).
fn busy_replay(dir: &Path) -> PathBuf {
    use std::fmt::Write as _;
    let mut text = String::from(
        "[scenario]\nname = \"busy\"\nduration = 30.0\nseed = 3\n\n[ses]\nfrequency = 14\none_d = \"band\"\n\
         [ses.spm.ir_motion]\nsame_place_deg = 8.0\n[ses.spm.sound_localization]\nsame_place_deg = 8.0\n\n\
         [binding]\ntemporal = \"dissertation\"\n[[binding.age_rules]]\nwhen = [\"person\"]\nfactor = 1.5\n\n\
         [[task]]\nname = \"look\"\nwords = [\"person\"]\nvalue = 1.0\n[[task.change]]\nat = 11.0\nvalue = 0.0\n\
         [[task.change]]\nat = 17.5\nvalue = 2.5\n",
    );
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..600 {
        let t = f64::from(i) * 0.05;
        let az = [-70.0, 0.0, 50.0][(next() * 3.0) as usize % 3] + next() * 6.0;
        let (spm, sensor, el) = match i % 4 {
            0 => ("sound_localization", "sound", String::new()),
            1 => ("ir_motion", "ir", format!("el = {}\n", next() * 20.0)),
            2 => ("face_detection", "visual", format!("el = {}\ntags = [\"person\"]\n", next() * 20.0)),
            // Every eighth input a confidence out of range: refused.
            _ => ("colour", "visual", format!("el = 5.0\nconfidence = {}\n", if i % 8 == 3 { 1.5 } else { 0.8 })),
        };
        let age = 1.0 + next() * 4.0;
        writeln!(text, "[[event]]\nt = {t}\nspm = \"{spm}\"\nsensor = \"{sensor}\"\naz = {az}\n{el}latency = 0.1\nage_limit = {age}\n")
            .unwrap();
    }
    let path = dir.join("busy.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_restore_continues_exactly_through_purges_bands_refusals_and_task_changes() {
    let dir = tempfile::tempdir().unwrap();
    let path = busy_replay(dir.path());
    let scenario = Scenario::load(&path).unwrap();
    let db_path = dir.path().join("busy.sqlite");
    let stream = run_with_db(&scenario, &db_path);
    let summary = of_kind(&stream, "summary")[0];
    assert!(summary["purged"].as_u64().unwrap() > 300, "{summary}");
    assert!(summary["rejected"].as_u64().unwrap() > 50, "{summary}");
    let db = Database::open_read_only(&db_path).unwrap();
    let info = db.info().unwrap();
    assert_eq!(info.purged, summary["purged"].as_u64().unwrap());
    assert_eq!(info.rejected, summary["rejected"].as_u64().unwrap());
    let changed: i64 = db.connection().query_row("SELECT COUNT(*) FROM event_changes", [], |r| r.get(0)).unwrap();
    assert!(changed > 0, "the age rule changed events");
    drop(db);
    restore_continues_the_run(path.to_str().unwrap(), &[4.0, 10.95, 11.0, 17.5, 22.3]);
}

#[test]
fn an_existing_file_is_not_overwritten_unless_asked_and_never_if_it_is_not_a_database_of_ours() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario("scenarios/two-events.toml");
    let info = || RunInfo::of(&scenario, 1);
    let path = dir.path().join("run.sqlite");
    run_with_db(&scenario, &path);
    let before = std::fs::read(&path).unwrap();
    let err = DbWriter::create(&path, false, info()).unwrap_err();
    assert!(matches!(err, DbError::Exists { .. }) && err.is_bad_input(), "{err}");
    assert!(err.to_string().contains("--db-overwrite") && err.to_string().contains("run.sqlite"), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), before, "left untouched");
    // Asked to: replaced.
    DbWriter::create(&path, true, info()).unwrap();
    // A text file, or another program's SQLite database, is never replaced.
    let text = dir.path().join("notes.sqlite");
    std::fs::write(&text, "my notes, not a database\n".repeat(100)).unwrap();
    let err = DbWriter::create(&text, true, info()).unwrap_err();
    assert!(matches!(err, DbError::NotSes { .. }), "{err}");
    assert!(err.to_string().contains("notes.sqlite") && err.to_string().contains("not an SQLite file"), "{err}");
    assert_eq!(std::fs::read_to_string(&text).unwrap(), "my notes, not a database\n".repeat(100));
    let other = dir.path().join("other.sqlite");
    let conn = rusqlite::Connection::open(&other).unwrap();
    conn.execute_batch("CREATE TABLE mine (x INTEGER); INSERT INTO mine VALUES (42);").unwrap();
    drop(conn);
    let err = Database::open_read_only(&other).unwrap_err();
    assert!(err.to_string().contains("application id"), "{err}");
    let err = DbWriter::create(&other, true, info()).unwrap_err();
    assert!(matches!(err, DbError::NotSes { .. }), "{err}");
    let conn = rusqlite::Connection::open(&other).unwrap();
    let x: i64 = conn.query_row("SELECT x FROM mine", [], |r| r.get(0)).unwrap();
    assert_eq!(x, 42, "the other database is as it was");
}

#[test]
fn a_database_of_a_newer_schema_is_refused_and_left_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("future.sqlite");
    run_with_db(&scenario("scenarios/two-events.toml"), &path);
    let conn = rusqlite::Connection::open(&path).unwrap();
    conn.pragma_update(None, "user_version", SCHEMA_VERSION + 1).unwrap();
    drop(conn);
    let before = std::fs::read(&path).unwrap();
    for err in [Database::open_read_only(&path).unwrap_err(), Database::open_and_migrate(&path).unwrap_err()] {
        assert!(matches!(err, DbError::Newer { found, .. } if found == SCHEMA_VERSION + 1), "{err}");
        assert!(err.to_string().contains("newer") && err.to_string().contains("future.sqlite"), "{err}");
    }
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

/// A file of schema version 1 (`tests/fixtures/schema-v1.sql`, a dump of such a file with a
/// few rows) is migrated to the current version when opened for writing: its rows stay, the
/// new tables appear, and it reads as any other.
#[test]
fn a_file_of_schema_version_1_is_migrated_with_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v1.sqlite");
    let conn = rusqlite::Connection::open(&path).unwrap();
    conn.execute_batch(include_str!("fixtures/schema-v1.sql")).unwrap();
    drop(conn);
    let old = Database::open_read_only(&path).unwrap();
    assert_eq!(old.schema_version(), 1);
    let info = old.info().unwrap();
    assert_eq!((info.events, info.scans, info.rejected), (2, 0, 0), "v1 kept no scans or refusals");
    drop(old);
    let db = Database::open_and_migrate(&path).unwrap();
    assert_eq!(db.schema_version(), SCHEMA_VERSION);
    drop(db);
    let db = Database::open_read_only(&path).unwrap();
    assert_eq!(db.schema_version(), SCHEMA_VERSION);
    let info = db.info().unwrap();
    assert_eq!(info.events, 2);
    assert_eq!(info.scenario.as_deref(), Some("two-events"));
    let scans: i64 = db.connection().query_row("SELECT COUNT(*) FROM scans", [], |r| r.get(0)).unwrap();
    assert_eq!(scans, 0, "the new tables exist");
    let ses = db.restore(1.5).unwrap();
    assert_eq!(ses.live_count(), 2, "and the SES restores from the old rows");
}

#[test]
fn a_file_that_cannot_be_written_gives_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario("scenarios/two-events.toml");
    let path = dir.path().join("no-such-dir").join("run.sqlite");
    let err = DbWriter::create(&path, false, RunInfo::of(&scenario, 1)).unwrap_err();
    assert!(err.to_string().contains("no-such-dir"), "{err}");
    let missing = dir.path().join("missing.sqlite");
    let err = Database::open_read_only(&missing).unwrap_err();
    assert!(err.to_string().contains("missing.sqlite"), "{err}");
}

#[test]
fn a_run_that_fills_its_disk_stops_with_an_error_naming_the_file_and_keeps_what_it_committed() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario("scenarios/demo.toml");
    let path = dir.path().join("full.sqlite");
    // Committing at every scan, in a file capped below what the demo writes (about 1 MB).
    let mut writer = DbWriter::create(&path, false, RunInfo::of(&scenario, 1))
        .unwrap()
        .commit_every(std::time::Duration::ZERO)
        .limit_size(400 * 1024)
        .unwrap();
    let err = runner::run(&scenario, 1, None, std::io::sink(), &mut writer).unwrap_err().to_string();
    assert!(err.contains("full.sqlite"), "{err}");
    assert!(err.contains("disk is full"), "SQLite's reason is kept: {err}");
    // Ending a writer that stopped gives its first error again, and touches nothing.
    let err = writer.fail("disk full").unwrap_err().to_string();
    assert!(err.contains("full.sqlite") && err.contains("disk is full"), "{err}");
    let db = Database::open_read_only(&path).unwrap();
    let scans: i64 = db.connection().query_row("SELECT count(*) FROM scans", [], |r| r.get(0)).unwrap();
    assert!(scans > 10, "the scans committed before the disk filled are there: {scans}");
    let integrity: String = db.connection().query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
    assert_eq!(integrity, "ok");
    // Every committed scan is whole: its events are all there (the last scan's time bounds them).
    let last: f64 = db.connection().query_row("SELECT max(t) FROM scans", [], |r| r.get(0)).unwrap();
    let orphans: i64 =
        db.connection().query_row("SELECT count(*) FROM attention_scans WHERE t > ?1", [last], |r| r.get(0)).unwrap();
    assert_eq!(orphans, 0, "nothing of a scan after the last committed one");
}

/// Every row of the tables a run fills, as text, sorted.
fn table_rows(path: &Path) -> Vec<String> {
    let db = Database::open_read_only(path).unwrap();
    let mut rows = Vec::new();
    for table in ["ses", "history", "kernels", "attention_scans", "focus", "bindings", "scans", "restore_state"] {
        let conn = db.connection();
        let mut statement = conn.prepare(&format!("SELECT * FROM {table}")).unwrap();
        let columns = statement.column_count();
        let mut query = statement.query([]).unwrap();
        while let Some(row) = query.next().unwrap() {
            let values: Vec<String> = (0..columns).map(|k| format!("{:?}", row.get_ref(k).unwrap())).collect();
            rows.push(format!("{table}: {}", values.join(", ")));
        }
    }
    rows.sort();
    rows
}

/// The writer's thread commits and checkpoints as the machine's timing lets it (earlier when
/// it is idle): what the file holds must not depend on that.
#[test]
fn the_file_holds_the_same_rows_however_the_writers_thread_was_timed() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario("scenarios/demo.toml");
    let (a, b) = (dir.path().join("a.sqlite"), dir.path().join("b.sqlite"));
    run_with_db(&scenario, &a);
    // The second run commits at every scan: as different a timing as there is.
    let seed = scenario.scenario.seed;
    let mut writer =
        DbWriter::create(&b, false, RunInfo::of(&scenario, seed)).unwrap().commit_every(std::time::Duration::ZERO);
    let summary = runner::run(&scenario, seed, None, std::io::sink(), &mut writer).unwrap();
    writer.finish(&summary).unwrap();
    let (rows_a, rows_b) = (table_rows(&a), table_rows(&b));
    assert!(rows_a.len() > 1_000, "{}", rows_a.len());
    assert_eq!(rows_a, rows_b);
}

/// A writer dropped in the middle of a run (the run failed elsewhere) leaves a file that opens,
/// with every scan it synced, and no `-wal` work lost before that.
#[test]
fn a_writer_dropped_mid_run_keeps_every_scan_it_synced() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario("scenarios/demo.toml");
    let path = dir.path().join("dropped.sqlite");
    let seed = scenario.scenario.seed;
    let mut writer = DbWriter::create(&path, false, RunInfo::of(&scenario, seed)).unwrap();
    let mut run = ses_sim::runner::Run::new(&scenario, seed, None, std::io::sink(), &mut writer).unwrap();
    run.step_until(8.0, &mut writer).unwrap();
    writer.sync().unwrap();
    let synced = run.now();
    run.step_until(12.0, &mut writer).unwrap();
    drop(run);
    drop(writer);
    let db = Database::open_read_only(&path).unwrap();
    let last: f64 = db.connection().query_row("SELECT max(t) FROM scans", [], |r| r.get(0)).unwrap();
    assert!(last >= synced - 0.2, "scans up to {synced} s were synced; the file holds them to {last} s");
    let integrity: String = db.connection().query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
    assert_eq!(integrity, "ok");
    let status: String =
        db.connection().query_row("SELECT value FROM meta WHERE key = 'status'", [], |r| r.get(0)).unwrap();
    assert_eq!(status, "running", "a writer that never finished does not say complete");
}
