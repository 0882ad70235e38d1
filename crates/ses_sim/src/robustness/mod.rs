//! Randomized robustness: a seeded generator of scenarios with faults ([`generate`]), the
//! invariants checked throughout a run ([`invariants`]), and [`check_scenario`], which runs
//! a scenario under them and checks its results stream and its determinism.

pub mod generate;
pub mod invariants;

use std::collections::{BTreeMap, BTreeSet};
use std::panic::AssertUnwindSafe;
use std::sync::Arc;

use ses_core::Dome;

use crate::results::Counts;
use crate::runner::{self, NoObserver};
use crate::scenario::Scenario;
pub use generate::{GenerateOptions, Generated, generate};
pub use invariants::{InvariantChecker, Violation};

/// How hard [`check_scenario`] looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckOptions {
    /// Share of scans at which salience is recomputed from scratch and compared.
    pub from_scratch_probability: f64,
    /// Whether the scenario is run a second time and the two streams compared.
    pub determinism: bool,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self { from_scratch_probability: 0.05, determinism: true }
    }
}

/// What checking one scenario and seed found.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The scenario's name.
    pub scenario: String,
    /// The seed.
    pub seed: u64,
    /// Counts of the results stream (zero when the run did not finish).
    pub counts: Counts,
    /// Checks made, by invariant.
    pub checks: BTreeMap<&'static str, u64>,
    /// What broke (the first few in full).
    pub violations: Vec<Violation>,
    /// How many checks failed in all.
    pub violation_count: u64,
    /// Inputs posted by the SPMs and the replay.
    pub inputs: u64,
    /// Largest number of live events.
    pub peak_live: usize,
}

impl Outcome {
    /// Whether every invariant held.
    #[must_use]
    pub fn ok(&self) -> bool {
        self.violation_count == 0
    }

    /// Total checks made.
    #[must_use]
    pub fn total_checks(&self) -> u64 {
        self.checks.values().sum()
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Runs `scenario` with `seed` under the invariant checker, then checks its results stream
/// (time order, every input reported as an event or a rejection with a reason, purges only
/// of events that lived out their age) and, with `options.determinism`, that a second run
/// writes the same stream. A panic is caught and reported as a violation.
#[must_use]
pub fn check_scenario(scenario: &Scenario, seed: u64, dome: Option<Arc<Dome>>, options: CheckOptions) -> Outcome {
    let mut checker = InvariantChecker::new(seed, options.from_scratch_probability);
    let mut stream = Vec::new();
    let result = std::panic::catch_unwind(AssertUnwindSafe(|| {
        runner::run(scenario, seed, dome.clone(), &mut stream, &mut checker)
    }));
    let mut counts = Counts::default();
    let duration = scenario.scenario.duration;
    match result {
        Err(payload) => checker.record(duration, "no_panic", false, || panic_message(payload.as_ref())),
        Ok(Err(e)) => checker.record(duration, "run_completes", false, || e.to_string()),
        Ok(Ok(summary)) => {
            checker.record(duration, "no_panic", true, String::new);
            counts = summary.counts;
            check_stream(&mut checker, &stream, scenario);
            if options.determinism {
                let mut again = Vec::new();
                let rerun = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    runner::run(scenario, seed, dome.clone(), &mut again, &mut NoObserver)
                }));
                let same = matches!(rerun, Ok(Ok(_))) && without_wall_clock(&stream) == without_wall_clock(&again);
                checker.record(duration, "same_seed_same_stream", same, || first_difference(&stream, &again));
            }
        }
    }
    Outcome {
        scenario: scenario.scenario.name.clone(),
        seed,
        counts,
        checks: checker.checks.clone(),
        violations: checker.violations.clone(),
        violation_count: checker.violation_count,
        inputs: checker.inputs,
        peak_live: checker.peak_live,
    }
}

/// The stream with the summary's wall-clock figure taken out.
fn without_wall_clock(stream: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stream)
        .lines()
        .map(|line| match serde_json::from_str::<serde_json::Value>(line) {
            Ok(mut v) if v["kind"] == "summary" => {
                if let Some(o) = v.as_object_mut() {
                    o.remove("wall_clock_secs");
                }
                v.to_string()
            }
            _ => line.to_owned(),
        })
        .collect()
}

fn first_difference(a: &[u8], b: &[u8]) -> String {
    let (a, b) = (without_wall_clock(a), without_wall_clock(b));
    match a.iter().zip(&b).position(|(x, y)| x != y) {
        Some(i) => format!("line {} differs:\n  first:  {}\n  second: {}", i + 1, a[i], b[i]),
        None => format!("the streams have {} and {} lines", a.len(), b.len()),
    }
}

fn check_stream(checker: &mut InvariantChecker, stream: &[u8], scenario: &Scenario) {
    let text = String::from_utf8_lossy(stream);
    let mut last_t = f64::NEG_INFINITY;
    let (mut events, mut rejected) = (0u64, 0u64);
    // Event id -> earliest time it may expire (only known while no age rule can change it).
    let fixed_ages = scenario.binding.age_rules.is_empty();
    let mut expiry: BTreeMap<u64, f64> = BTreeMap::new();
    let mut purged = BTreeSet::new();
    for (n, line) in text.lines().enumerate() {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
            checker.record(last_t, "stream_is_json_lines", false, || format!("line {}: {line}", n + 1));
            continue;
        };
        let t = v["t"].as_f64().unwrap_or(f64::NAN);
        checker.record(t, "stream_in_time_order", t >= last_t, || format!("line {} at t = {t} after {last_t}", n + 1));
        last_t = last_t.max(t);
        match v["kind"].as_str() {
            Some("event") => {
                events += 1;
                if let (Some(id), Some(t_detect), Some(limit)) =
                    (v["id"].as_u64(), v["t_detect"].as_f64(), v["age_limit"].as_f64())
                {
                    expiry.insert(id, t_detect + limit);
                }
            }
            Some("rejected") => {
                let reason = v["reason"].as_str().unwrap_or("");
                checker
                    .record(t, "rejection_has_reason", !reason.is_empty() && v["spm"].is_string(), || line.to_owned());
                if v["spm"] != "task" {
                    rejected += 1;
                }
            }
            Some("purge") => {
                for id in v["events"].as_array().into_iter().flatten().filter_map(serde_json::Value::as_u64) {
                    let known = expiry.get(&id).copied();
                    checker.record(t, "purge_of_a_known_event_once", known.is_some() && purged.insert(id), || {
                        format!("event {id} purged at {t} (unknown or purged before)")
                    });
                    if let (true, Some(at)) = (fixed_ages, known) {
                        // Nothing is lost early: an event leaves only once its Age reached 1.
                        let slack = 1e-9 * at.abs().max(1.0);
                        checker.record(t, "no_early_purge", t + slack >= at, || {
                            format!("event {id} purged at {t}, its Age reaches 1 at {at}")
                        });
                    }
                }
            }
            _ => {}
        }
    }
    let inputs = checker.inputs;
    checker.record(last_t, "every_input_reported", events + rejected == inputs, || {
        format!("{inputs} inputs, but {events} event and {rejected} rejected lines")
    });
}
