//! Randomized robustness: a seeded generator of scenarios with faults ([`generate`]), the
//! invariants checked throughout a run ([`invariants`]), and [`check_scenario`], which runs
//! a scenario under them and checks its results stream and its determinism.

pub mod generate;
pub mod invariants;

use std::collections::BTreeMap;
use std::panic::AssertUnwindSafe;
use std::sync::Arc;

use ses_core::Dome;

use crate::results::Counts;
use crate::runner::{self, NoObserver};
use crate::scenario::Scenario;
pub use generate::{GenerateOptions, Generated, generate, generate_value};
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
/// of events that lived out their age) as it is written, and, with `options.determinism`,
/// that a second run writes the same stream (compared line by line through hashes, so a
/// day-long soak needs no memory for its stream). A panic is caught and reported as a
/// violation.
#[must_use]
pub fn check_scenario(scenario: &Scenario, seed: u64, dome: Option<Arc<Dome>>, options: CheckOptions) -> Outcome {
    let mut checker = InvariantChecker::new(seed, options.from_scratch_probability);
    let mut stream = StreamCheck::new(scenario);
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
            stream.finish(&mut checker);
            if options.determinism {
                let mut again = StreamCheck::new(scenario);
                let rerun = std::panic::catch_unwind(AssertUnwindSafe(|| {
                    runner::run(scenario, seed, dome.clone(), &mut again, &mut NoObserver)
                }));
                let same = matches!(rerun, Ok(Ok(_))) && again.hashes == stream.hashes;
                checker.record(duration, "same_seed_same_stream", same, || {
                    match stream.hashes.iter().zip(&again.hashes).position(|(a, b)| a != b) {
                        Some(i) => format!("line {} differs", i + 1),
                        None => format!("the streams have {} and {} lines", stream.hashes.len(), again.hashes.len()),
                    }
                });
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

/// Checks the results stream line by line as the runner writes it, keeping only what the
/// live events need, and a hash of every line (the summary's wall-clock figure left out).
struct StreamCheck {
    partial: Vec<u8>,
    checks: InvariantChecker,
    hashes: Vec<u64>,
    line: usize,
    last_t: f64,
    events: u64,
    rejected: u64,
    fixed_ages: bool,
    /// Live event id -> earliest time it may expire.
    expiry: BTreeMap<u64, f64>,
}

impl StreamCheck {
    fn new(scenario: &Scenario) -> Self {
        Self {
            partial: Vec::new(),
            checks: InvariantChecker::new(0, 0.0),
            hashes: Vec::new(),
            line: 0,
            last_t: f64::NEG_INFINITY,
            events: 0,
            rejected: 0,
            fixed_ages: scenario.binding.age_rules.is_empty(),
            expiry: BTreeMap::new(),
        }
    }

    fn hash(text: &str) -> u64 {
        // FNV-1a: the same in every process, unlike the std hasher's contract.
        text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
    }

    fn check_line(&mut self, line: &str) {
        self.line += 1;
        let n = self.line;
        let c = &mut self.checks;
        let Ok(mut v) = serde_json::from_str::<serde_json::Value>(line) else {
            c.record(self.last_t, "stream_is_json_lines", false, || format!("line {n}: {line}"));
            self.hashes.push(Self::hash(line));
            return;
        };
        let t = v["t"].as_f64().unwrap_or(f64::NAN);
        let last_t = self.last_t;
        c.record(t, "stream_in_time_order", t >= last_t, || format!("line {n} at t = {t} after {last_t}"));
        self.last_t = last_t.max(t);
        match v["kind"].as_str() {
            Some("event") => {
                self.events += 1;
                if let (Some(id), Some(t_detect), Some(limit)) =
                    (v["id"].as_u64(), v["t_detect"].as_f64(), v["age_limit"].as_f64())
                {
                    self.expiry.insert(id, t_detect + limit);
                }
            }
            Some("rejected") => {
                let reason = v["reason"].as_str().unwrap_or("");
                c.record(t, "rejection_has_reason", !reason.is_empty() && v["spm"].is_string(), || line.to_owned());
                if v["spm"] != "task" {
                    self.rejected += 1;
                }
            }
            Some("purge") => {
                for id in v["events"].as_array().into_iter().flatten().filter_map(serde_json::Value::as_u64) {
                    // Removed when purged: a second purge of it, or of an id never seen, is
                    // not found.
                    let known = self.expiry.remove(&id);
                    c.record(t, "purge_of_a_known_event_once", known.is_some(), || {
                        format!("event {id} purged at {t} (unknown or purged before)")
                    });
                    if let (true, Some(at)) = (self.fixed_ages, known) {
                        // Nothing is lost early: an event leaves only once its Age reached 1.
                        let slack = 1e-9 * at.abs().max(1.0);
                        c.record(t, "no_early_purge", t + slack >= at, || {
                            format!("event {id} purged at {t}, its Age reaches 1 at {at}")
                        });
                    }
                }
            }
            Some("summary") => {
                if let Some(o) = v.as_object_mut() {
                    o.remove("wall_clock_secs");
                }
                self.hashes.push(Self::hash(&v.to_string()));
                return;
            }
            _ => {}
        }
        self.hashes.push(Self::hash(line));
    }

    /// Hands what was found to `checker`, with the count of inputs reported.
    fn finish(&mut self, checker: &mut InvariantChecker) {
        if !self.partial.is_empty() {
            let rest = String::from_utf8_lossy(&std::mem::take(&mut self.partial)).into_owned();
            self.check_line(&rest);
        }
        let (events, rejected, inputs) = (self.events, self.rejected, checker.inputs);
        checker.record(self.last_t, "every_input_reported", events + rejected == inputs, || {
            format!("{inputs} inputs, but {events} event and {rejected} rejected lines")
        });
        checker.absorb(&self.checks);
    }
}

impl std::io::Write for StreamCheck {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut start = 0;
        for (i, &b) in buf.iter().enumerate() {
            if b == b'\n' {
                self.partial.extend_from_slice(&buf[start..i]);
                let line = String::from_utf8_lossy(&std::mem::take(&mut self.partial)).into_owned();
                self.check_line(&line);
                start = i + 1;
            }
        }
        self.partial.extend_from_slice(&buf[start..]);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::io::Write;
    use std::path::Path;

    use super::*;

    /// The stream checks catch what they are for (a checker that never fails proves nothing).
    #[test]
    fn the_stream_checks_catch_broken_streams() {
        let scenario = Scenario::parse("[scenario]\nname = \"s\"\nduration = 5.0\n", Path::new("s.toml")).unwrap();
        let mut stream = StreamCheck::new(&scenario);
        let lines = [
            r#"{"kind":"event","t":1.0,"id":0,"t_detect":0.9,"age_limit":2.0}"#,
            r#"{"kind":"event","t":0.5,"id":1,"t_detect":0.4,"age_limit":2.0}"#,
            r#"{"kind":"purge","t":1.5,"events":[0]}"#,
            r#"{"kind":"purge","t":3.0,"events":[0,7]}"#,
            r#"{"kind":"rejected","t":3.0,"spm":"ir","reason":""}"#,
        ];
        for line in lines {
            // Written in pieces, as a buffered writer would.
            let (a, b) = line.split_at(line.len() / 2);
            stream.write_all(a.as_bytes()).unwrap();
            stream.write_all(b.as_bytes()).unwrap();
            stream.write_all(b"\n").unwrap();
        }
        let mut checker = InvariantChecker::new(0, 0.0);
        checker.inputs = 4;
        stream.finish(&mut checker);
        let broke: Vec<&str> = checker.violations.iter().map(|v| v.invariant).collect();
        assert_eq!(
            broke,
            [
                "every_input_reported",        // 4 inputs, 2 events and 1 rejection
                "stream_in_time_order",        // 0.5 after 1.0
                "no_early_purge",              // event 0 purged at 1.5, Age 1 at 2.9
                "purge_of_a_known_event_once", // event 0 again
                "purge_of_a_known_event_once", // event 7, never seen
                "rejection_has_reason",
            ]
        );
    }
}
