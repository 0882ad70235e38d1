//! `ses report` as users run it: a complete report folder or none, exit statuses 0 / 2, and
//! every experiment scenario accepted by `ses check`.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ses(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ses")).args(args).output().expect("the ses binary runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ses-report-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}

#[test]
fn every_experiment_scenario_passes_ses_check() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/experiments");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.display().to_string())
        .collect();
    files.sort();
    assert!(files.len() >= 8, "{files:?}");
    let args: Vec<&str> = std::iter::once("check").chain(files.iter().map(String::as_str)).collect();
    let out = ses(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_reduced_report_writes_every_file_and_replaces_an_old_report() {
    let dir = temp_dir("ok");
    let out_dir = dir.join("report");
    let out = out_dir.display().to_string();
    let run = ses(&["report", "--out", &out, "--trials", "2"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for file in ["report.md", "report.json", "spatial_roc.png", "robonaut.png"] {
        assert!(out_dir.join(file).exists(), "{file}");
    }
    // Running again replaces the report, leaving no staging folders behind.
    std::fs::write(out_dir.join("stale.txt"), "old").unwrap();
    let again = ses(&["report", "--out", &out, "--trials", "2"]);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(!out_dir.join("stale.txt").exists());
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["report"], "only the report is left");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_arguments_exit_2_and_touch_nothing() {
    let dir = temp_dir("bad");
    let zero = ses(&["report", "--out", &dir.join("r").display().to_string(), "--trials", "0"]);
    assert_eq!(zero.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&zero.stderr).contains("--trials"));
    assert!(!dir.join("r").exists());
    // A folder that holds something else is not replaced.
    let other = dir.join("photos");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("cat.jpg"), "meow").unwrap();
    let refused = ses(&["report", "--out", &other.display().to_string(), "--trials", "1"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(other.join("cat.jpg").exists());
    let nonsense = ses(&["report", "--trials", "many"]);
    assert_eq!(nonsense.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}
