//! The `ses` binary as users script against it: exit statuses, error messages that say
//! where, outputs that are complete or absent, identical streams for identical seeds.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ses(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ses")).args(args).output().expect("the ses binary runs")
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario(name: &str) -> String {
    repo().join("scenarios").join(name).display().to_string()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ses-cli-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}

fn lines(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).expect("the results stream");
    text.lines().map(|l| serde_json::from_str(l).expect("one JSON object a line")).collect()
}

fn without_wall_clock(path: &Path) -> String {
    let mut values = lines(path);
    for v in &mut values {
        if let Some(o) = v.as_object_mut() {
            o.remove("wall_clock_secs");
        }
    }
    values.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n")
}

#[test]
fn dome_prints_statistics_as_json() {
    let out = ses(&["dome", "--frequency", "14", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["nodes"], 1962);
    assert_eq!(v["edges"], 5880);
    assert_eq!(v["faces"], 3920);
    assert_eq!(v["five_neighbour_nodes"], 12);
    let (min, max) = (v["edge_min_deg"].as_f64().unwrap(), v["edge_max_deg"].as_f64().unwrap());
    assert!((3.7..3.9).contains(&min) && (5.3..5.5).contains(&max), "{min} {max}");
    let bad = ses(&["dome", "--frequency", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("frequency"));
}

#[test]
fn a_replayed_stream_gives_the_expected_focus_and_binding() {
    let dir = temp_dir("replay");
    let out = dir.join("r.jsonl");
    let status = ses(&["run", &scenario("two-events.toml"), "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let values = lines(&out);
    assert_eq!(values.last().unwrap()["kind"], "summary");
    let kinds: Vec<&str> = values.iter().map(|v| v["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds.iter().filter(|k| **k == "event").count(), 2);
    // Time order.
    let ts: Vec<f64> = values.iter().map(|v| v["t"].as_f64().unwrap()).collect();
    assert!(ts.windows(2).all(|w| w[0] <= w[1]), "{ts:?}");
    // The face and the sound end up bound together at the focus (the sound's band spread
    // first wins alone, below the horizon, until the face's and the sound's sum overtakes).
    let last_binding = values.iter().rev().find(|v| v["kind"] == "binding").unwrap();
    assert_eq!(last_binding["events"], serde_json::json!([0, 1]));
    let event0 = &values.iter().find(|v| v["kind"] == "event").unwrap();
    assert!((event0["t_detect"].as_f64().unwrap() - 0.2).abs() < 1e-12, "latency shows in t_detect");
}

#[test]
fn the_same_seed_gives_the_same_stream_and_recorded_events_replay_the_same() {
    let dir = temp_dir("determinism");
    let (a, b, c) = (dir.join("a.jsonl"), dir.join("b.jsonl"), dir.join("c.jsonl"));
    let recorded = dir.join("recorded.toml");
    let s = scenario("two-events.toml");
    assert!(
        ses(&["run", &s, "--out", a.to_str().unwrap(), "--quiet", "--record-events", recorded.to_str().unwrap()])
            .status
            .success()
    );
    assert!(ses(&["run", &s, "--out", b.to_str().unwrap(), "--quiet"]).status.success());
    assert_eq!(without_wall_clock(&a), without_wall_clock(&b));
    let replay = ses(&["run", recorded.to_str().unwrap(), "--out", c.to_str().unwrap(), "--quiet"]);
    assert!(replay.status.success(), "{}", String::from_utf8_lossy(&replay.stderr));
    let pick = |path: &Path| -> Vec<String> {
        lines(path)
            .into_iter()
            .filter(|v| v["kind"] == "foa" || v["kind"] == "binding")
            .map(|v| v.to_string())
            .collect()
    };
    assert_eq!(pick(&a), pick(&c), "the recorded events give the same focus and bindings");
}

#[test]
fn a_bad_scenario_exits_2_naming_line_and_field_and_writes_nothing() {
    let dir = temp_dir("bad");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[scenario]\nname = \"x\"\nduration = 5.0\n\n[ses]\nmax_edges = 2\na_i = -1.0\n").unwrap();
    let out = dir.join("never.jsonl");
    let result = ses(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(stderr.contains("bad.toml:7:1: ses.a_i"), "{stderr}");
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no partial file left behind");

    std::fs::write(&bad, "[scenario]\nname = \"x\"\nduration = 5.0\nsurprise = 1\n").unwrap();
    let result = ses(&["check", bad.to_str().unwrap()]);
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(stderr.contains("bad.toml:4:1") && stderr.contains("surprise"), "{stderr}");

    assert_eq!(ses(&["run", "/nonexistent/s.toml"]).status.code(), Some(2));
    assert_eq!(ses(&["run"]).status.code(), Some(2), "missing argument");
    assert_eq!(ses(&["check", &scenario("two-events.toml")]).status.code(), Some(0));
}

#[test]
fn replayed_bad_events_are_rejected_in_the_stream_not_fatal() {
    let dir = temp_dir("faults");
    let s = dir.join("faults.toml");
    std::fs::write(
        &s,
        "[scenario]\nname = \"faults\"\nduration = 3.0\n\n\
         [[event]]\nt = 1.0\nspm = \"ir\"\nsensor = \"ir\"\naz = nan\nel = 0.0\n\n\
         [[event]]\nt = 1.5\nspm = \"ir\"\nsensor = \"ir\"\naz = 10.0\nel = 95.0\n\n\
         [[event]]\nt = 2.0\nspm = \"ir\"\nsensor = \"ir\"\naz = 10.0\nel = 0.0\nlatency = -1.0\n\n\
         [[event]]\nt = 2.5\nspm = \"ir\"\nsensor = \"ir\"\naz = 370.0\nel = 0.0\n",
    )
    .unwrap();
    let out = dir.join("r.jsonl");
    let result = ses(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    let values = lines(&out);
    let rejected: Vec<&serde_json::Value> = values.iter().filter(|v| v["kind"] == "rejected").collect();
    assert_eq!(rejected.len(), 3);
    assert!(rejected[0]["reason"].as_str().unwrap().contains("az"));
    assert!(rejected[1]["reason"].as_str().unwrap().contains("el"));
    assert_eq!(rejected[2]["reason_kind"], "future");
    let event = values.iter().find(|v| v["kind"] == "event").unwrap();
    assert!((event["az"].as_f64().unwrap() - 10.0).abs() < 1e-9, "azimuth wrapped");
    assert_eq!(values.last().unwrap()["rejected"], 3);
}

#[test]
fn batch_runs_seeds_in_parallel_and_writes_one_stream_each() {
    let dir = temp_dir("batch");
    let result =
        ses(&["batch", &scenario("two-events.toml"), "--seeds", "1..4", "--jobs", "2", "--out", dir.to_str().unwrap()]);
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    for seed in 1..4 {
        assert!(dir.join(format!("seed-{seed}.jsonl")).exists());
    }
    assert!(String::from_utf8_lossy(&result.stdout).contains("3 seeds"));
    assert_eq!(ses(&["batch", &scenario("two-events.toml"), "--seeds", "5..2"]).status.code(), Some(2));
}

/// `ses` with `args`, its stdout and stderr each a pipe the test holds.
fn spawn_piped(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_ses"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the ses binary runs")
}

#[test]
fn an_error_with_stderr_gone_still_ends_with_its_status() {
    // `ses ... 2>&1 | head` with the reader gone: the diagnostic is lost, not turned into a panic.
    let mut child = spawn_piped(&["run", "no/such/scenario.toml"]);
    drop(child.stderr.take());
    let output = child.wait_with_output().expect("the command ends");
    assert_eq!(output.status.code(), Some(2), "bad input keeps its exit status: {:?}", output.status);
}

#[test]
fn a_reader_that_goes_away_ends_the_command_quietly() {
    // `ses ... | head`: the read end of stdout closes before the command writes.
    for args in [&["dome", "--frequency", "64"][..], &["generate", "--seed", "3"][..]] {
        let mut child = spawn_piped(args);
        drop(child.stdout.take());
        let output = child.wait_with_output().expect("the command ends");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(output.status.success(), "{args:?}: {:?}, stderr: {stderr}", output.status);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

/// Issue 23: `ses generate` started outside the repository root silently generated
/// replay-only scenarios (its default robot was a path relative to the working directory).
/// It now finds ISAC in the source tree it was built from; `--robot none` still opts out.
#[test]
fn generate_outside_the_repository_still_simulates_the_robot() {
    let dir = temp_dir("generate-elsewhere");
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_ses")).args(args).current_dir(&dir).output().unwrap();
    let out = run(&["generate", "--seed", "5"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("\n[robot]\n"), "a simulated robot: {}", &text[..text.len().min(400)]);
    assert!(text.contains("isac.urdf"));
    let out = run(&["generate", "--seed", "5", "--robot", "none"]);
    assert!(out.status.success());
    assert!(!String::from_utf8(out.stdout).unwrap().contains("\n[robot]\n"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Outputs are written to a temporary file and renamed into place; they end with the
/// permissions of a file made the ordinary way in the same folder (not the temporary file's
/// owner-only ones).
#[cfg(unix)]
#[test]
fn outputs_have_the_permissions_of_an_ordinary_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = temp_dir("permissions");
    let probe = dir.join("probe");
    std::fs::File::create(&probe).unwrap();
    let ordinary = std::fs::metadata(&probe).unwrap().permissions().mode() & 0o777;
    let out = dir.join("out.jsonl");
    let status = ses(&["run", &scenario("two-events.toml"), "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    assert_eq!(std::fs::metadata(&out).unwrap().permissions().mode() & 0o777, ordinary);
    std::fs::remove_dir_all(&dir).ok();
}

/// `ses --version` names the crate version and the git revision it was built from; `ses
/// completions SHELL` prints a script that knows the subcommands (issue 24).
#[test]
fn version_names_the_revision_and_completions_know_the_subcommands() {
    let out = ses(&["--version"]);
    assert!(out.status.success());
    let version = String::from_utf8(out.stdout).unwrap();
    let expected_start = format!("ses {} (git ", env!("CARGO_PKG_VERSION"));
    assert!(version.starts_with(&expected_start), "{version}");
    let revision = version.trim().trim_start_matches(&expected_start).trim_end_matches(')');
    let commit = revision.trim_end_matches("-dirty");
    assert!(commit == "unknown" || (commit.len() == 12 && commit.chars().all(|c| c.is_ascii_hexdigit())), "{version}");
    for shell in ["bash", "zsh", "fish"] {
        let out = ses(&["completions", shell]);
        assert!(out.status.success(), "{shell}");
        let script = String::from_utf8(out.stdout).unwrap();
        for subcommand in ["run", "check", "batch", "report", "generate", "dome", "completions"] {
            assert!(script.contains(subcommand), "{shell}: {subcommand} missing");
        }
    }
    let out = ses(&["completions", "tcsh"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values"));
}

/// `ses batch` shows a progress bar over the seeds only when stderr is a terminal: piped, as
/// in CI logs, stderr carries no bar (issue 24).
#[test]
fn batch_draws_no_progress_bar_into_a_pipe() {
    let out = ses(&["batch", &scenario("two-events.toml"), "--seeds", "0..6", "--jobs", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("elapsed") && !stderr.contains('\r'), "{stderr}");
    let out = ses(&["batch", "--generate", "--robot", "none", "--seeds", "0..4", "--jobs", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("elapsed"));
    let dir = temp_dir("report-pipe");
    let report = dir.join("report");
    let out = ses(&["report", "--out", report.to_str().unwrap(), "--trials", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("elapsed"));
    assert!(report.join("report.md").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn schema_prints_the_json_schema_editors_read() {
    let out = ses(&["schema"]);
    assert!(out.status.success());
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(repo().join("schemas/scenario.schema.json")).unwrap()).unwrap();
    assert_eq!(printed, stored);
    assert_eq!(printed["title"], "SES testbed scenario file");
}

/// The statistics `ses batch` printed, wall-clock rows aside (they differ run to run).
fn statistics(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| !l.contains("wall clock") && !l.starts_with("shard "))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A sweep over a grid and seeds cut into shards (as a cluster's job array runs it) and merged
/// gives what the unsharded sweep prints, and every trial's stream is the same file.
#[test]
fn batch_shards_merge_to_the_unsharded_statistics() {
    let dir = temp_dir("shards");
    let grid = dir.join("grid.toml");
    std::fs::write(&grid, "[grid]\n\"binding.t_b\" = [0.5, 3.0]\n\"ses.max_edges\" = [1, 2]\n").unwrap();
    let (grid, demo) = (grid.to_str().unwrap(), scenario("demo.toml"));
    let whole = dir.join("whole");
    let sweep = |extra: &[&str]| {
        let mut args = vec!["batch", demo.as_str(), "--seeds", "0..3", "--grid", grid, "--jobs", "2"];
        args.extend_from_slice(extra);
        ses(&args)
    };
    let unsharded = sweep(&["--out", whole.to_str().unwrap()]);
    assert!(unsharded.status.success(), "{}", String::from_utf8_lossy(&unsharded.stderr));
    let expected = statistics(&unsharded);
    assert_eq!(expected.matches(": 3 seeds").count(), 4, "one block per grid point:\n{expected}");
    assert!(expected.contains("demo [binding.t_b = 0.5, ses.max_edges = 1]"), "{expected}");

    // Five shards of twelve trials into one shared folder; shard 4 gets two trials.
    let shards = dir.join("shards");
    for index in 0..5 {
        let shard = format!("{index}/5");
        let out = sweep(&["--out", shards.to_str().unwrap(), "--shard", &shard]);
        assert!(out.status.success(), "shard {shard}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let merged = ses(&["batch", "merge", shards.to_str().unwrap()]);
    assert!(merged.status.success(), "{}", String::from_utf8_lossy(&merged.stderr));
    assert_eq!(statistics(&merged), expected);
    for point in 0..4 {
        for seed in 0..3 {
            let name = format!("point-{point}/seed-{seed}.jsonl");
            assert_eq!(without_wall_clock(&whole.join(&name)), without_wall_clock(&shards.join(&name)), "{name}");
        }
    }
    // An unsharded batch's folder merges too (one shard of one).
    assert_eq!(statistics(&ses(&["batch", "merge", whole.to_str().unwrap()])), expected);

    // A missing shard, a shard given twice and a shard of another batch are refused by name.
    let shard_file = |i: u32| shards.join(format!("batch-shard-{i}-of-5.json")).display().to_string();
    let missing = ses(&["batch", "merge", &shard_file(0), &shard_file(1), &shard_file(3), &shard_file(4)]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("missing shards: 2/5"), "{missing:?}");
    let twice = ses(&["batch", "merge", shards.to_str().unwrap(), &shard_file(2)]);
    assert!(String::from_utf8_lossy(&twice.stderr).contains("shard 2/5 is given twice"), "{twice:?}");
    let other = dir.join("other");
    let out =
        ses(&["batch", &demo, "--seeds", "0..4", "--grid", grid, "--out", other.to_str().unwrap(), "--shard", "2/5"]);
    assert!(out.status.success());
    let mixed = ses(&[
        "batch",
        "merge",
        &shard_file(0),
        &shard_file(1),
        &other.join("batch-shard-2-of-5.json").display().to_string(),
    ]);
    assert_eq!(mixed.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&mixed.stderr).contains("from different batches"), "{mixed:?}");
    // A shard count edited to billions is refused without listing (or allocating) them all.
    let edited = dir.join("edited.json");
    let text =
        std::fs::read_to_string(shard_file(0)).unwrap().replace("\"shard_count\": 5", "\"shard_count\": 4000000000");
    std::fs::write(&edited, text).unwrap();
    let huge = ses(&["batch", "merge", edited.to_str().unwrap()]);
    assert_eq!(huge.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&huge.stderr);
    assert!(stderr.contains("missing shards: 1/4000000000") && stderr.contains("more"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A grid naming a field the scenario lacks, or a value it refuses, fails before any run,
/// naming the grid point and the field.
#[test]
fn batch_grid_errors_name_the_point_and_field() {
    let dir = temp_dir("grid-errors");
    let grid = dir.join("grid.toml");
    for (text, wanted) in [
        ("[grid]\n\"binding.t_bee\" = [1.0]\n", "did you mean `t_b`?"),
        ("[grid]\n\"binding.t_b\" = [1.0, -2.0]\n", "grid point 1 (binding.t_b = -2.0)"),
        ("[grid]\n\"binding.t_b\" = 1.0\n", "expected a list of values"),
        ("[grid]\n\"source[7].face\" = [\"x\"]\n", "past the end"),
        ("[sweep]\n", "no [grid] table"),
    ] {
        std::fs::write(&grid, text).unwrap();
        let out = ses(&["batch", &scenario("demo.toml"), "--seeds", "0..2", "--grid", grid.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{text}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(wanted), "{text}: {stderr}");
        assert!(out.stdout.is_empty(), "nothing ran: {}", String::from_utf8_lossy(&out.stdout));
    }
    let no_out = ses(&["batch", &scenario("demo.toml"), "--seeds", "0..2", "--shard", "0/2"]);
    assert_eq!(no_out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&no_out.stderr).contains("--out"));
    let _ = std::fs::remove_dir_all(&dir);
}
