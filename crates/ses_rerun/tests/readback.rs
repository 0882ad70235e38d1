//! Public-API tests of the recorder: files land where asked and nowhere else, and what was
//! logged reads back (with rerun-sdk's Python reader, when one is installed).
//!
//! The read-back runs `tests/readback.py` with the Python named by `SES_RERUN_PYTHON`, or
//! else `python3` if it imports `rerun`; without one it prints why it was skipped. Install
//! one with `bash crates/ses_rerun/install-readback.sh`, which prints the path to export.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde_json::Value;
use ses_core::{BindingOptions, EventInput, Ses, SesOptions};
use ses_rerun::{RecordError, RecordStats, Recorder, Shape, paths};

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ses_rerun").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("test set-up");
    dir
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("test set-up")
        .map(|e| e.expect("test set-up").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// What the small run logged, for the read-back to compare with.
struct Logged {
    stats: RecordStats,
    scans: u64,
    posted: u64,
    purged: u64,
    live_at_end: usize,
}

/// A small SES run through the recorder: a person (IR, sound, face) at about az 20, a green
/// block later at az -40, a task that makes the person relevant, scans at 10 Hz for 6 s,
/// short age limits so most events are purged, and a robot with one link, a camera and a
/// source.
fn record_small_run(rec: &mut Recorder) -> Logged {
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).expect("test set-up");
    ses.define_task("look_at_person", &["person"]);
    rec.log_dome(ses.dome()).expect("test set-up");
    rec.log_link_geometry("base", Shape::Box { half_extents: [0.2, 0.2, 0.4] }).expect("test set-up");
    rec.log_link_geometry("head", Shape::Sphere { radius: 0.12 }).expect("test set-up");
    rec.log_link_geometry("arm", Shape::Capsule { radius: 0.05, half_length: 0.2 }).expect("test set-up");
    rec.log_link_geometry("mic", Shape::Cylinder { radius: 0.02, half_length: 0.05 }).expect("test set-up");

    let posts: Vec<(u32, EventInput)> = vec![
        (0, EventInput::new("ir_motion", "ir", 20.0, Some(0.0)).with_latency(0.2).with_age_limit(2.0)),
        (1, EventInput::new("sound_localisation", "sound", 22.0, None).with_latency(0.2).with_age_limit(2.0)),
        (
            3,
            EventInput::new("face_detection", "visual", 21.0, Some(3.0))
                .with_identifier("kim")
                .with_tags(["face", "person"])
                .with_latency(0.8)
                .with_age_limit(3.0),
        ),
        (
            20,
            EventInput::new("colour_segmentation", "visual", -40.0, Some(10.0))
                .with_identifier("green")
                .with_latency(0.5)
                .with_age_limit(2.5),
        ),
        (21, EventInput::new("ir_motion", "ir", -38.0, Some(0.0)).with_latency(0.2).with_age_limit(2.0)),
        (45, EventInput::new("ir_motion", "ir", 90.0, Some(0.0)).with_latency(0.2).with_age_limit(30.0)),
    ];
    let mut posted = 0;
    let mut purged = 0;
    let mut scans = 0;
    for step in 0..=60u32 {
        let t = f64::from(step) * 0.1;
        rec.set_time(t);
        for (_, input) in posts.iter().filter(|(s, _)| *s == step) {
            let id = ses.post(input.clone(), t).expect("test set-up");
            rec.log_event(ses.event(id).expect("test set-up")).expect("test set-up");
            posted += 1;
        }
        if step == 10 {
            ses.set_task_value("look_at_person", 3.0, t).expect("test set-up");
            rec.log_text("info", "task look_at_person: value 3").expect("test set-up");
        }
        let scan = ses.scan(t).expect("test set-up");
        let gone = ses.take_purged();
        purged += gone.len() as u64;
        rec.log_purge(&gone).expect("test set-up");
        rec.log_scan(&ses, &scan).expect("test set-up");
        scans += 1;

        let mut counts: BTreeMap<String, u64> = BTreeMap::new();
        for e in ses.events() {
            *counts.entry(e.sensor.clone()).or_default() += 1;
        }
        for modality in ["ir", "sound", "visual"] {
            counts.entry(modality.to_owned()).or_default();
        }
        rec.log_counts(&counts.into_iter().collect::<Vec<_>>()).expect("test set-up");

        let head_pan = UnitQuaternion::from_euler_angles(0.0, 0.0, t * 0.2);
        let head = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.6), head_pan);
        rec.log_link_poses(&[("base".into(), Isometry3::identity()), ("head".into(), head)]).expect("test set-up");
        rec.log_sensor_frustum("camera", &head, 60.0, 1.5).expect("test set-up");
        rec.log_source("person", [1.5, 0.55, 0.3]).expect("test set-up");
    }
    assert!(purged > 0, "the run should purge events");
    Logged { stats: rec.stats().clone(), scans, posted, purged, live_at_end: ses.live_count() }
}

#[test]
fn finish_leaves_the_recording_and_no_temp_file() {
    let dir = scratch("finish");
    let target = dir.join("run.rrd");
    let mut rec = Recorder::create(&target, "ses_rerun_test").unwrap();
    let temp = rec.temp_path().expect("a file recording").to_owned();
    assert!(temp.exists(), "rerun opens the temporary file at once");
    assert!(!target.exists(), "nothing under the target name before finish");
    let logged = record_small_run(&mut rec);
    let path = rec.finish().unwrap();
    assert_eq!(path, Some(target.clone()));
    assert!(target.metadata().unwrap().len() > 0);
    assert!(!temp.exists());
    assert_eq!(files_in(&dir), ["run.rrd"]);
    assert_eq!(logged.stats.scans, logged.scans);
    assert_eq!(logged.stats.events_logged, logged.posted);
    assert_eq!(logged.stats.events_purged, logged.purged);
}

#[test]
fn a_recorder_dropped_without_finish_leaves_nothing() {
    let dir = scratch("dropped");
    let target = dir.join("run.rrd");
    {
        let mut rec = Recorder::create(&target, "ses_rerun_test").unwrap();
        record_small_run(&mut rec);
        // Dropped here, as on an error or a panic.
    }
    assert!(!target.exists());
    assert_eq!(files_in(&dir), Vec::<String>::new(), "no temporary file either");
}

#[test]
fn a_failed_run_keeps_an_older_recording_intact() {
    let dir = scratch("older");
    let target = dir.join("run.rrd");
    std::fs::write(&target, b"older").unwrap();
    drop(Recorder::create(&target, "ses_rerun_test").unwrap());
    assert_eq!(std::fs::read(&target).unwrap(), b"older");
    assert_eq!(files_in(&dir), ["run.rrd"]);
}

#[test]
fn creating_into_a_missing_folder_is_an_error_naming_it() {
    let dir = scratch("missing");
    let target = dir.join("no_such_folder").join("run.rrd");
    let err = Recorder::create(&target, "ses_rerun_test").unwrap_err();
    assert!(matches!(err, RecordError::MissingFolder { .. }), "{err:?}");
    let message = err.to_string();
    assert!(message.contains(&target.display().to_string()), "{message}");
    assert!(message.contains("no_such_folder"), "{message}");
    assert_eq!(files_in(&dir), Vec::<String>::new());
}

#[test]
fn creating_onto_a_folder_is_an_error() {
    let dir = scratch("onto_folder");
    let err = Recorder::create(&dir, "ses_rerun_test").unwrap_err();
    assert!(matches!(err, RecordError::NotAFile { .. }), "{err:?}");
}

#[test]
fn invalid_input_is_skipped_and_counted() {
    let dir = scratch("invalid");
    let mut rec = Recorder::create(&dir.join("run.rrd"), "ses_rerun_test").unwrap();
    rec.set_time(f64::NAN);
    rec.log_source("ghost", [f64::INFINITY, 0.0, 0.0]).unwrap();
    rec.log_link_geometry("bad", Shape::Sphere { radius: -1.0 }).unwrap();
    let mut pose = Isometry3::identity();
    pose.translation.vector.z = f64::NAN;
    rec.log_link_poses(&[("bad".into(), pose)]).unwrap();
    rec.log_sensor_frustum("bad", &Isometry3::identity(), f64::NAN, 1.0).unwrap();
    assert_eq!(rec.stats().skipped_invalid, 5);
    assert!(rec.stats().rows.is_empty() && rec.stats().static_rows.is_empty());
    rec.finish().unwrap();
}

// ----- read-back ----------------------------------------------------------------------------

/// The Python to read back with, or why there is none.
fn readback_python() -> Result<PathBuf, String> {
    if let Some(python) = std::env::var_os("SES_RERUN_PYTHON") {
        let python = PathBuf::from(python);
        let out = Command::new(&python).args(["-c", "import rerun; print(rerun.__version__)"]).output();
        return match out {
            Ok(o) if o.status.success() => Ok(python),
            // Asked for explicitly: a broken one is a failure, not a skip.
            Ok(o) => panic!(
                "SES_RERUN_PYTHON={} cannot import rerun: {}",
                python.display(),
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => panic!("SES_RERUN_PYTHON={} does not run: {e}", python.display()),
        };
    }
    match Command::new("python3").args(["-c", "import rerun"]).output() {
        Ok(o) if o.status.success() => Ok(PathBuf::from("python3")),
        Ok(_) => Err("SES_RERUN_PYTHON is not set and python3 cannot import rerun".into()),
        Err(e) => Err(format!("SES_RERUN_PYTHON is not set and python3 does not run ({e})")),
    }
}

/// The `rerun` CLI: beside the Python (a venv's bin), else on PATH.
fn rerun_cli(python: &Path) -> Option<PathBuf> {
    let beside = python.parent().map(|dir| dir.join("rerun")).filter(|p| p.is_file());
    let mut candidates = beside.into_iter().chain(std::iter::once(PathBuf::from("rerun")));
    candidates.find(|cli| Command::new(cli).arg("--version").output().is_ok_and(|o| o.status.success()))
}

fn entity<'a>(report: &'a Value, path: &str) -> &'a Value {
    let e = &report["entities"][path];
    assert!(
        e.is_object(),
        "entity {path} missing from the recording; found {:?}",
        report["entities"].as_object().map(|m| m.keys().cloned().collect::<Vec<_>>())
    );
    e
}

fn count(v: &Value, field: &str) -> u64 {
    v[field].as_u64().unwrap_or(0)
}

fn instances(v: &Value, column: &str) -> u64 {
    v["instances"][column].as_u64().unwrap_or(0)
}

#[test]
fn the_recording_reads_back() {
    let python = match readback_python() {
        Ok(p) => p,
        Err(why) => {
            // Written to the stderr handle, not with `eprintln!`, so the test harness's output
            // capture does not hide it.
            let _ = writeln!(
                std::io::stderr(),
                "READ-BACK SKIPPED: {why}. Install the reader with \
                 `bash crates/ses_rerun/install-readback.sh` and set SES_RERUN_PYTHON to the path it prints."
            );
            return;
        }
    };
    let dir = scratch("readback");
    let target = dir.join("run.rrd");
    let mut rec = Recorder::create(&target, "ses_rerun_test").unwrap();
    let logged = record_small_run(&mut rec);
    rec.finish().unwrap();

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("readback.py");
    let out = Command::new(&python).arg(&script).arg(&target).output().unwrap();
    assert!(out.status.success(), "readback.py failed: {}", String::from_utf8_lossy(&out.stderr));
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let version = report["version"].as_str().unwrap_or("?");
    if version != "0.36.3" {
        let _ = writeln!(std::io::stderr(), "warning: read back with rerun-sdk {version}, not 0.36.3");
    }
    let _ = writeln!(std::io::stderr(), "read back with rerun-sdk {version} ({})", python.display());

    assert_eq!(report["recordings"], 1);
    assert!(count(&report, "blueprints") >= 1, "the default blueprint is in the file");
    // The layout: a viewport, three containers, seven views, an eye on each of the five 3D views.
    let bp: Vec<&str> = report["blueprint_entities"].as_array().unwrap().iter().filter_map(Value::as_str).collect();
    let kind = |prefix: &str, suffix: &str| {
        bp.iter().filter(|p| p.starts_with(prefix) && p.ends_with(suffix) && p.matches('/').count() == 2).count()
    };
    assert!(bp.contains(&"/viewport"), "{bp:?}");
    assert_eq!(kind("/container/", ""), 3, "{bp:?}");
    assert_eq!(kind("/view/", ""), 7, "{bp:?}");
    assert_eq!(bp.iter().filter(|p| p.ends_with("/EyeControls3D")).count(), 5, "{bp:?}");
    assert!(report["timelines"].as_array().unwrap().iter().any(|t| t == "sim_time"));

    // Every path the README promises for this run.
    let expected = [
        paths::DOME,
        paths::LAYER_INCIDENCE,
        paths::LAYER_TASK_RELEVANCE,
        paths::LAYER_HABITUATION,
        paths::EVENTS,
        paths::FOCUS,
        paths::FOCUS_NODE,
        paths::BINDING,
        paths::LOG,
        paths::FOCUS_SALIENCE,
        "plots/events/ir",
        "plots/events/sound",
        "plots/events/visual",
        "robot/base",
        "robot/head",
        "robot/arm",
        "robot/mic",
        "world/sensors/camera",
        "world/sources/person",
    ];
    for path in expected {
        entity(&report, path);
    }

    // Row counts equal what the recorder says it logged, entity by entity.
    for (path, rows) in &logged.stats.rows {
        assert_eq!(count(entity(&report, path), "rows"), *rows, "temporal rows of {path}");
    }
    for (path, rows) in &logged.stats.static_rows {
        assert_eq!(count(entity(&report, path), "static_rows"), *rows, "static rows of {path}");
    }

    // The sensor's field of view and frame axes, once (static).
    let camera = entity(&report, "world/sensors/camera");
    assert_eq!(instances(camera, "TransformAxes3D:axis_length (static)"), 1, "{camera}");
    assert!(instances(camera, "LineStrips3D:strips (static)") >= 1, "{camera}");

    // And what the run did, independently of the recorder's bookkeeping.
    let salience = entity(&report, paths::FOCUS_SALIENCE);
    assert_eq!(count(salience, "rows"), logged.scans, "one focus salience per scan");
    assert_eq!(instances(salience, "Scalars:scalars"), logged.scans);
    for modality in ["ir", "sound", "visual"] {
        // A row whenever the count changed (at a scan after events of that modality).
        let rows = count(entity(&report, &format!("plots/events/{modality}")), "rows");
        assert!((1..=logged.scans).contains(&rows), "{modality}: {rows} rows");
    }

    let dome = entity(&report, paths::DOME);
    assert_eq!(count(dome, "static_rows"), 1);
    assert_eq!(instances(dome, "Mesh3D:vertex_positions (static)"), 1962);
    assert_eq!(instances(dome, "Mesh3D:triangle_indices (static)"), 3920);
    let colour_rows = count(dome, "rows");
    assert!(colour_rows > 10 && colour_rows <= logged.scans, "salience colours: {colour_rows} rows");
    assert_eq!(instances(dome, "Mesh3D:vertex_colors"), colour_rows * 1962);
    for layer in [paths::LAYER_INCIDENCE, paths::LAYER_TASK_RELEVANCE, paths::LAYER_HABITUATION] {
        let e = entity(&report, layer);
        assert_eq!(count(e, "static_rows"), 1, "{layer}");
        assert!(count(e, "rows") >= 1, "{layer} was coloured");
        assert_eq!(instances(e, "Mesh3D:vertex_colors"), count(e, "rows") * 1962, "{layer}");
    }

    // Events: every post and every purge changed the live set, and each change was a row.
    let events = entity(&report, paths::EVENTS);
    assert_eq!(instances(events, "Points3D:positions"), logged.stats.event_points);
    assert_eq!(instances(events, "Points3D:class_ids"), logged.stats.event_points);
    assert!(count(events, "rows") >= 6, "at least one row per post step");
    assert_eq!(logged.stats.events_logged, logged.posted);
    assert_eq!(logged.stats.events_purged, logged.purged);
    assert_eq!(logged.posted - logged.purged, logged.live_at_end as u64);
    assert!(instances(events, "AnnotationContext:context (static)") >= 1, "labels and colours of the events");
    assert_eq!(
        events["last"]["Points3D:positions"].as_u64(),
        Some(logged.live_at_end as u64),
        "the latest row holds exactly the events still alive: purges show"
    );
    assert!(logged.live_at_end < logged.posted as usize);
    let labels: Vec<&str> =
        events["class_labels"].as_array().expect("class labels").iter().filter_map(Value::as_str).collect();
    for label in ["ir_motion", "sound_localisation", "face_detection kim", "colour_segmentation green"] {
        assert!(labels.contains(&label), "event label {label:?} in {labels:?}");
    }

    assert!(count(entity(&report, paths::FOCUS), "rows") >= 2, "the focus moved");
    assert!(instances(entity(&report, paths::FOCUS), "Arrows3D:vectors") >= 2);
    assert!(count(entity(&report, paths::LOG), "rows") >= 3, "focus changes and the task");
    assert!(instances(entity(&report, paths::BINDING), "LineStrips3D:strips") >= 1, "a group was bound");
    assert_eq!(count(entity(&report, "robot/head"), "rows"), logged.scans);
    assert_eq!(count(entity(&report, "robot/head"), "static_rows"), 1);

    match rerun_cli(&python) {
        Some(cli) => {
            let out = Command::new(&cli).args(["rrd", "verify"]).arg(&target).output().unwrap();
            assert!(
                out.status.success(),
                "{} rrd verify failed:\n{}{}",
                cli.display(),
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            let _ = writeln!(std::io::stderr(), "{} rrd verify: ok", cli.display());
        }
        None => {
            let _ = writeln!(
                std::io::stderr(),
                "`rerun rrd verify` skipped: no rerun CLI beside {} or on PATH",
                python.display()
            );
        }
    }
}

#[test]
fn event_points_are_written_at_most_every_tenth_of_a_second_without_scans() {
    let dir = scratch("event_rows");
    let mut rec = Recorder::create(&dir.join("run.rrd"), "ses_rerun_test").unwrap();
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
    // An event every 10 ms for 2 s, no scans: 200 changes of the live set.
    for step in 0..200u32 {
        let t = f64::from(step) * 0.01;
        rec.set_time(t);
        let az = f64::from(step % 90) * 4.0 - 180.0;
        let id = ses.post(EventInput::new("ir_motion", "ir", az, Some(0.0)), t).unwrap();
        rec.log_event(ses.event(id).unwrap()).unwrap();
    }
    // Moving the clock on writes what is pending.
    rec.set_time(2.5);
    let rows = rec.stats().rows.get(paths::EVENTS).copied().unwrap_or(0);
    // One row per 0.1 s of changes (the first at t = 0), not one per change.
    assert!((15..=25).contains(&rows), "{rows} rows of event points");
    rec.finish().unwrap();
}
