//! Randomized robustness (issue 6): seeded random scenarios with faults, each run under the
//! invariant checker and run twice to compare the streams; and the faults themselves, each
//! shown to reach the results stream as the fault it is.
//!
//! `SES_ROBUSTNESS_SEEDS=A..B` changes the seeds (default `0..300`, about two minutes on two
//! cores in release); the long soak (a simulated day at high event rates) is ignored by
//! default: `cargo test --release --test robustness -- --ignored soak`, or
//! `ses batch --generate --soak --seeds 0..1`.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;
use ses_testbed::ses_sim::robustness::{self, CheckOptions, GenerateOptions, Outcome};
use ses_testbed::ses_sim::runner::{self, NoObserver};
use ses_testbed::ses_sim::scenario::Scenario;

fn isac() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/isac.urdf")
}

fn seeds() -> std::ops::Range<u64> {
    let text = std::env::var("SES_ROBUSTNESS_SEEDS").unwrap_or_else(|_| "0..300".into());
    let (a, b) = text.split_once("..").expect("SES_ROBUSTNESS_SEEDS is A..B");
    a.parse().unwrap()..b.parse().unwrap()
}

fn check_generated(seed: u64, options: &GenerateOptions, check: CheckOptions) -> (Outcome, Vec<(&'static str, u64)>) {
    let generated = robustness::generate(seed, options);
    let scenario = generated
        .scenario(seed)
        .unwrap_or_else(|e| panic!("seed {seed}: the generator wrote an invalid scenario: {e}\n{}", generated.text));
    (robustness::check_scenario(&scenario, seed, None, check), generated.faults)
}

#[test]
fn generated_scenarios_with_faults_keep_every_invariant() {
    let options = GenerateOptions { robot_urdf: Some(isac()), ..GenerateOptions::default() };
    let seeds: Vec<u64> = seeds().collect();
    let results = ses_testbed::ses_sim::par::par_map(seeds.len(), 2, |k| {
        (seeds[k], check_generated(seeds[k], &options, CheckOptions::default()))
    });
    let mut faults: BTreeMap<&str, u64> = BTreeMap::new();
    let mut checks: BTreeMap<&str, u64> = BTreeMap::new();
    let mut failures = Vec::new();
    for (seed, (outcome, injected)) in &results {
        for (k, n) in injected {
            *faults.entry(k).or_default() += n;
        }
        for (k, n) in &outcome.checks {
            *checks.entry(k).or_default() += n;
        }
        if !outcome.ok() {
            let first: Vec<String> = outcome.violations.iter().take(5).map(ToString::to_string).collect();
            failures.push(format!(
                "seed {seed}: {} checks failed:\n    {}\n  reproduce: ses generate --seed {seed} --out random-{seed}.toml && ses run random-{seed}.toml --check",
                outcome.violation_count,
                first.join("\n    ")
            ));
        }
    }
    println!("{} seeds; faults injected: {faults:?}; checks: {checks:?}", results.len());
    assert!(failures.is_empty(), "{} of {} seeds failed:\n{}", failures.len(), results.len(), failures.join("\n"));
    // Not vacuous: over the default seeds every fault kind was injected and every invariant
    // was checked.
    if seeds.len() >= 100 {
        for kind in [
            "dropout",
            "stuck",
            "spm_storm",
            "spm_non_finite",
            "spm_duplicate",
            "spm_future",
            "spm_disorder",
            "non_finite",
            "future",
            "duplicate",
            "stuck_repeats",
            "event_storm",
            "source_inside_robot",
        ] {
            assert!(faults.get(kind).copied().unwrap_or(0) > 0, "no `{kind}` fault was injected: {faults:?}");
        }
        for name in [
            "no_panic",
            "salience_finite_nonnegative",
            "focus_valid",
            "focus_most_salient",
            "no_live_event_past_its_age",
            "live_memory_bounded",
            "salience_matches_from_scratch",
            "every_input_reported",
            "rejection_has_reason",
            "no_early_purge",
            "same_seed_same_stream",
        ] {
            assert!(checks.get(name).copied().unwrap_or(0) > 0, "`{name}` was never checked: {checks:?}");
        }
    }
}

#[test]
fn the_generator_is_a_function_of_its_seed() {
    let options = GenerateOptions { robot_urdf: Some(isac()), ..GenerateOptions::default() };
    assert_eq!(robustness::generate(5, &options), robustness::generate(5, &options));
    assert_ne!(robustness::generate(5, &options).text, robustness::generate(6, &options).text);
}

/// The long soak: a simulated day with every ISAC SPM raising false alarms.
#[test]
#[ignore = "a simulated day: minutes; run with --ignored"]
fn soak_a_simulated_day() {
    let options = GenerateOptions::soak(Some(isac()));
    let check = CheckOptions { from_scratch_probability: 0.001, determinism: false };
    let (outcome, _) = check_generated(1, &options, check);
    println!(
        "soak: {} inputs, {} events, peak live {}, {} checks",
        outcome.inputs,
        outcome.counts.events,
        outcome.peak_live,
        outcome.total_checks()
    );
    assert!(outcome.ok(), "{:#?}", outcome.violations);
    assert!(outcome.counts.events > 1_000_000, "a soak at high rates: {} events", outcome.counts.events);
}

/// One ISAC SPM with `faults`, detecting a speaking person in front of it.
fn faulty(faults: &str) -> (Scenario, Vec<Value>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = format!(
        r#"
[scenario]
name = "faulty"
duration = 10.0
seed = 4

[robot]
urdf = "robots/isac.urdf"

[[robot.spm]]
name = "sound_localization"
sensor = "sound"
detects = "sound"
link = "base_link"
rate = 10.0
jitter = 0.0
[robot.spm.faults]
{faults}

[[source]]
name = "kim"
kind = "person"
position = [1.5, 0.3, 0.2]
sound = [{{ from = 0.0, to = 10.0 }}]
"#
    );
    let scenario = Scenario::parse(&text, &root.join("faulty.toml")).unwrap();
    let mut out = Vec::new();
    runner::run(&scenario, 4, None, &mut out, &mut NoObserver).unwrap();
    let lines = String::from_utf8(out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    (scenario, lines)
}

fn of_kind<'a>(lines: &'a [Value], kind: &str) -> Vec<&'a Value> {
    lines.iter().filter(|l| l["kind"] == kind).collect()
}

#[test]
fn a_dropout_silences_the_sensor_for_its_interval() {
    let (_, lines) = faulty("dropout = [{ from = 3.0, to = 6.0 }]");
    let events = of_kind(&lines, "event");
    assert!(events.len() > 50, "{} events", events.len());
    let in_gap = events.iter().filter(|e| (3.3..=6.0).contains(&e["t"].as_f64().unwrap())).count();
    assert_eq!(in_gap, 0, "nothing arrives during the dropout (plus latency)");
    assert!(events.iter().any(|e| e["t"].as_f64().unwrap() > 6.3), "it reports again afterwards");
}

#[test]
fn a_stuck_sensor_repeats_its_last_report() {
    let (_, lines) = faulty("stuck = [{ from = 4.0, to = 7.0 }]");
    let events = of_kind(&lines, "event");
    let stuck: Vec<f64> = events
        .iter()
        .filter(|e| (4.3..7.1).contains(&e["t"].as_f64().unwrap()))
        .map(|e| e["az"].as_f64().unwrap())
        .collect();
    assert!(stuck.len() >= 25, "it keeps posting while stuck: {}", stuck.len());
    assert!(stuck.windows(2).all(|w| w[0] == w[1]), "the same direction again and again: {stuck:?}");
}

#[test]
fn non_finite_and_future_reports_are_rejected_and_reported() {
    let (_, lines) = faulty("non_finite = 1.0");
    assert!(of_kind(&lines, "event").is_empty());
    let rejected = of_kind(&lines, "rejected");
    assert!(rejected.len() > 50);
    assert!(rejected.iter().all(|r| r["reason_kind"] == "not_finite"), "{:?}", rejected[0]);
    let (_, lines) = faulty("future = 1.0");
    let rejected = of_kind(&lines, "rejected");
    assert!(of_kind(&lines, "event").is_empty() && rejected.len() > 50);
    assert!(rejected.iter().all(|r| r["reason_kind"] == "future"), "{:?}", rejected[0]);
}

#[test]
fn duplicates_and_disorder_reach_the_ses() {
    let (_, clean) = faulty("");
    let (_, lines) = faulty("duplicate = 1.0");
    assert_eq!(of_kind(&lines, "event").len(), 2 * of_kind(&clean, "event").len(), "every report twice");
    let (_, lines) = faulty("disorder = 1.0");
    let detect: Vec<f64> = of_kind(&lines, "event").iter().map(|e| e["t_detect"].as_f64().unwrap()).collect();
    assert!(detect.windows(2).any(|w| w[1] < w[0]), "detection times arrive out of order");
}

#[test]
fn a_storm_raises_false_alarms_at_its_rate() {
    let (_, lines) = faulty("storm = [{ from = 2.0, to = 3.0, rate = 10000.0 }]");
    let alarms = of_kind(&lines, "event").iter().filter(|e| e["source"].is_null()).count();
    // 10,000 a second for one second (Poisson): within 5 %.
    assert!((9_500..=10_500).contains(&alarms), "{alarms} false alarms");
}

#[test]
fn faults_draw_from_their_own_stream() {
    // Duplicating every report leaves the reports themselves as they were.
    let (_, clean) = faulty("");
    let (_, dup) = faulty("duplicate = 1.0");
    let az =
        |lines: &[Value]| -> Vec<f64> { of_kind(lines, "event").iter().map(|e| e["az"].as_f64().unwrap()).collect() };
    let once: Vec<f64> = az(&dup).chunks(2).map(|c| c[0]).collect();
    assert_eq!(once, az(&clean));
}

/// Generated seed 49: ISAC in dynamic mode with kinematic sources driven into its arm made
/// Rapier's multibody solver go NaN and panic (seeds 58 and 193 too). Sources now pass
/// through the robot unless `solid = true`, and a robot whose state goes non-finite is put
/// back rather than stepped again.
#[test]
fn seed_49_a_source_inside_the_dynamic_arm_does_not_crash_the_solver() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions/seed-49-source-in-dynamic-arm.toml");
    let scenario = Scenario::load(&path).unwrap();
    assert!(scenario.robot.as_ref().is_some_and(|r| r.mode == ses_testbed::ses_sim::scenario::RobotModeSpec::Dynamic));
    let outcome = robustness::check_scenario(&scenario, 49, None, CheckOptions::default());
    assert!(outcome.ok(), "{:#?}", outcome.violations);
    assert!(outcome.counts.events > 100, "the run went on: {} events", outcome.counts.events);
}

/// With every source solid, the same run still makes the solver diverge: it panics inside
/// Rapier's step, which the simulation catches, putting the robot back at rest (counted in
/// the summary's `robot_recoveries`) so the run goes on.
#[test]
fn seed_49_with_solid_sources_the_robot_is_put_back_when_the_solver_diverges() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions/seed-49-source-in-dynamic-arm.toml");
    let text: String = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(|l| if l.starts_with("kind = ") { format!("{l}\nsolid = true\n") } else { format!("{l}\n") })
        .collect();
    let scenario = Scenario::parse(&text, &path).unwrap();
    let outcome = robustness::check_scenario(&scenario, 49, None, CheckOptions::default());
    assert!(outcome.ok(), "{:#?}", outcome.violations);
    assert!(
        outcome.counts.robot_recoveries >= 1,
        "this input makes Rapier diverge (if it no longer does, drop this test)"
    );
    assert!(outcome.counts.events > 100, "the run went on: {} events", outcome.counts.events);
}
