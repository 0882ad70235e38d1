//! Experiment 5, the attention network against a database search (seed Table 8, Fig. 14).
//!
//! The scenario file replays the eight sources' events; randomised variants shift each
//! source's direction and timing and redraw every event's sensor error. The seed's database
//! search runs on the same events: it looks up the current task of highest value in the SES
//! and holds the first matching event it finds until that event is purged or the task
//! changes.

use std::sync::Arc;

use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::Serialize;
use ses_core::{Dome, OneD};
use ses_sim::scenario::Scenario;

use super::perturb;
use crate::run_log::{RunLog, live_at, log_run};
use crate::score::{self, BindingScore, Onset};
use crate::stats::Rate;
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// The sequence of spec 9.5 without the rattle's brief capture.
pub const EXPECTED: [&str; 8] =
    ["green block", "red block", "blue block", "face A", "person B", "green block", "red block", "grasp"];
/// The sequence as the seed reports it: the rattle takes the focus for one pass.
pub const EXPECTED_SEED: [&str; 10] = [
    "green block",
    "red block",
    "blue block",
    "face A",
    "person B",
    "rattle",
    "person B",
    "green block",
    "red block",
    "grasp",
];
/// The database search's sequence in the seed.
pub const EXPECTED_DATABASE: [&str; 3] = ["face A", "green block", "red block"];

/// The focus over time of one run, by source, for the timeline plot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timeline {
    /// (scan time, source the focus is on).
    pub points: Vec<(f64, Option<String>)>,
}

impl AttentionResult {
    /// Whether the file's run gives the seed's sequence, the rattle's brief capture included.
    #[must_use]
    pub fn reproduced(&self) -> bool {
        is_seeds(&self.network.sequence())
    }
}

impl Timeline {
    /// The focus sources of a recording.
    #[must_use]
    pub fn of(rec: &RunLog) -> Self {
        Self { points: rec.focus_sources().into_iter().map(|(t, s)| (t, s.map(str::to_owned))).collect() }
    }

    /// The sequence of sources, repeats removed.
    #[must_use]
    pub fn sequence(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for (_, s) in &self.points {
            if let Some(s) = s
                && out.last() != Some(s)
            {
                out.push(s.clone());
            }
        }
        out
    }
}

/// Experiment 5's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AttentionResult {
    /// The file's run: the attention network's focus.
    pub network: Timeline,
    /// The database search on the same events.
    pub database: Timeline,
    /// When each source was presented (detection of its first event).
    pub onsets: Vec<Onset>,
    /// Binding scores of the file's run.
    pub binding: BindingScore,
    /// Share of time on each task's target while it was the current task: (task, target,
    /// network, database).
    pub dwell: Vec<(String, String, f64, f64)>,
    /// Variants whose network sequence is [`EXPECTED`] (the seed's without the rattle).
    pub variants_expected: Rate,
    /// Variants whose sequence is exactly the seed's, with the rattle.
    pub variants_seed_sequence: Rate,
    /// Variants in which the door ever took the focus.
    pub variants_door_took_focus: Rate,
    /// Variants in which the rattle took the focus at all.
    pub variants_rattle_took_focus: Rate,
    /// Variants in which the rattle took the focus from person B and gave it back to B (the
    /// seed's brief capture), whatever else happened.
    pub variants_rattle_gave_back: Rate,
    /// The most salience person B's events, then the rattle's, could give one node when the
    /// rattle's last event was posted in the file's run: every live event's incidence (1) plus
    /// its task relevance under the current tasks, times its habituation, as if all fell on
    /// one node, before decay.
    pub ceiling_person_rattle: (f64, f64),
    /// The file's network sequence with one-dimensional events on the plain band (the seed's
    /// design when it began this experiment), then on the normalised band.
    pub sequence_band: [Vec<String>; 2],
    /// Variants whose database sequence is [`EXPECTED_DATABASE`].
    pub variants_database_expected: Rate,
    /// Binding scores over all variants.
    pub variants_binding: BindingScore,
    /// The sequences of the variants that were not as expected (at most 10).
    pub unexpected: Vec<Vec<String>>,
}

/// The seed's database search over a recorded run, scan by scan.
#[must_use]
pub fn database_search(scenario: &Scenario, rec: &RunLog) -> Timeline {
    let mut held: Option<(String, usize)> = None;
    let mut points = Vec::new();
    for scan in &rec.scans {
        let t = scan.t;
        // The current task of highest value at t (ties: the first in the file).
        let mut best: Option<(&str, &[String], f64)> = None;
        for task in &scenario.tasks {
            let mut value = task.value;
            for change in &task.change {
                if change.at <= t {
                    value = change.value;
                }
            }
            if value > 0.0 && best.is_none_or(|b| value > b.2) {
                best = Some((&task.name, &task.words, value));
            }
        }
        let Some((name, words, _)) = best else {
            held = None;
            points.push((t, None));
            continue;
        };
        if let Some((task, i)) = &held
            && (task != name || !live_at(&rec.events[*i], t))
        {
            held = None;
        }
        if held.is_none() {
            let matches = |i: &usize| {
                let e = &rec.events[*i];
                live_at(e, t)
                    && words.iter().any(|w| {
                        e.spm == *w || e.sensor == *w || e.identifier.as_deref() == Some(w) || e.tags.contains(w)
                    })
            };
            held = (0..rec.events.len()).find(matches).map(|i| (name.to_owned(), i));
        }
        points.push((t, held.as_ref().and_then(|(_, i)| rec.events[*i].source.clone())));
    }
    Timeline { points }
}

fn is_expected(seq: &[String]) -> bool {
    seq.iter().map(String::as_str).eq(EXPECTED)
}

fn is_seeds(seq: &[String]) -> bool {
    seq.iter().map(String::as_str).eq(EXPECTED_SEED)
}

fn dwell_on_tasks(scenario: &Scenario, network: &RunLog, database: &Timeline) -> Vec<(String, String, f64, f64)> {
    let periods = [
        ("look at person", "person B", 17.0, 28.0),
        ("look at green block", "green block", 28.0, 34.0),
        ("look at red block", "red block", 34.0, scenario.scenario.duration),
    ];
    periods
        .iter()
        .map(|&(task, target, from, to)| {
            let db: Vec<_> = database.points.iter().filter(|(t, _)| from <= *t && *t < to).collect();
            let db_share = if db.is_empty() {
                0.0
            } else {
                db.iter().filter(|(_, s)| s.as_deref() == Some(target)).count() as f64 / db.len() as f64
            };
            (task.to_owned(), target.to_owned(), score::dwell(network, target, from, to), db_share)
        })
        .collect()
}

/// The largest value of the tasks an event matches at `t`, as the SES takes it (spec 5: a match word equal to its spm,
/// sensor, identifier or one of its tags; a task's value at `t` after its changes).
fn task_weight(scenario: &Scenario, event: &ses_core::Event, t: f64) -> f64 {
    scenario
        .tasks
        .iter()
        .filter(|task| task.words.iter().any(|w| event.has_word(w)))
        .map(|task| task.change.iter().rfind(|c| c.at <= t).map_or(task.value, |c| c.value))
        .fold(0.0, f64::max)
}

/// The most salience `source`'s live events could give one node at `t`: each event's
/// incidence at its own node (1) plus its task relevance, times its habituation.
fn ceiling(scenario: &Scenario, rec: &RunLog, source: &str, t: f64) -> f64 {
    rec.events
        .iter()
        .filter(|e| e.source.as_deref() == Some(source) && live_at(e, t))
        .map(|e| (1.0 + task_weight(scenario, e, t)) * e.habituation)
        .sum()
}

/// Runs experiment 5.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<AttentionResult, ReportError> {
    let base = load_scenario("attention-vs-database.toml")?;
    let seed = trial_seed(options.seed, "attention", 0);
    let rec = log_run(&base, seed, dome)?;
    let database = database_search(&base, &rec);
    let mut sequence_band = [Vec::new(), Vec::new()];
    for (k, one_d) in [OneD::Band, OneD::NormalisedBand].into_iter().enumerate() {
        let mut s = base.clone();
        s.ses.one_d = one_d;
        sequence_band[k] = log_run(&s, seed, dome)?.focus_sequence();
    }
    let dwell = dwell_on_tasks(&base, &rec, &database);
    let variants = par_map(options.trials.variants, options.jobs, |i| {
        let seed = trial_seed(options.seed, "attention-variant", i);
        let mut rng = StdRng::seed_from_u64(seed);
        let mut s = base.clone();
        s.events = perturb(&base.events, &mut rng, 5.0, 0.5, true);
        let rec = log_run(&s, seed, dome)?;
        let seq = rec.focus_sequence();
        let db = database_search(&s, &rec).sequence();
        Ok((seq, db, score::binding(&rec)))
    })?;
    let unexpected: Vec<Vec<String>> = variants
        .iter()
        .filter(|(seq, _, _)| !is_expected(seq) && !is_seeds(seq))
        .take(10)
        .map(|(seq, _, _)| seq.clone())
        .collect();
    Ok(AttentionResult {
        network: Timeline::of(&rec),
        onsets: score::onsets(&rec),
        binding: score::binding(&rec),
        database,
        dwell,
        variants_expected: Rate::of(variants.iter().map(|(seq, _, _)| is_expected(seq))),
        variants_seed_sequence: Rate::of(variants.iter().map(|(seq, _, _)| is_seeds(seq))),
        variants_door_took_focus: Rate::of(variants.iter().map(|(seq, _, _)| seq.iter().any(|s| s == "door"))),
        variants_rattle_took_focus: Rate::of(variants.iter().map(|(seq, _, _)| seq.iter().any(|s| s == "rattle"))),
        variants_rattle_gave_back: Rate::of(
            variants.iter().map(|(seq, _, _)| seq.windows(3).any(|w| w == ["person B", "rattle", "person B"])),
        ),
        ceiling_person_rattle: {
            let t = rec
                .events
                .iter()
                .filter(|e| e.source.as_deref() == Some("rattle"))
                .map(|e| e.t_posted)
                .fold(0.0, f64::max);
            (ceiling(&base, &rec, "person B", t), ceiling(&base, &rec, "rattle", t))
        },
        variants_database_expected: Rate::of(
            variants.iter().map(|(_, db, _)| db.iter().map(String::as_str).eq(EXPECTED_DATABASE)),
        ),
        variants_binding: variants.iter().fold(BindingScore::default(), |acc, (_, _, b)| acc.plus(*b)),
        sequence_band,
        unexpected,
    })
}
