//! Experiment 2, temporal binding (seed Table 6).
//!
//! Persons A and B, each moving, speaking and seen (IR, sound, face), 5, 10 or 15 deg apart;
//! B appears first, A 1-4 s later. Each trial runs the simulated ISAC to collect each
//! person's first event per modality, then replays the six through the whole SES (max_edges
//! 2, T_B below the gap, habituation off) once with the seed's temporal binder and once with
//! ours. Success: A's three events bound and none of B's, as the seed counts it. The face
//! module reports a person only after its `acquire` time (ISAC's head shift); the same
//! placements run again with none, to show what that changes.

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use ses_core::{Dome, TemporalBinder};
use ses_sim::scenario::{GazePoint, Interval, Scenario};

use super::position_m;
use ses_core::Event;
use ses_sim::scenario::ReplayEvent;

use crate::run_log::{log_run, replay_scenario};
use crate::stats::Rate;
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// Separations of Table 6, degrees.
pub const SEPARATIONS_DEG: [f64; 3] = [5.0, 10.0, 15.0];
/// The seed's success rates (%), per separation.
pub const SEED_SUCCESS: [f64; 3] = [50.0, 75.0, 100.0];
/// The seed's rates of trials with falsely bound events (%).
pub const SEED_FALSELY_BOUND: [f64; 3] = [50.0, 25.0, 0.0];
/// The module whose events are the persons' visual events.
pub const FACE_SPM: &str = "face_detection";
/// The binders compared: the seed's and ours.
pub const BINDERS: [TemporalBinder; 2] = [TemporalBinder::Dissertation, TemporalBinder::Gated];

/// What one binder bound at the focus after the six events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Bound {
    /// Events of person A in the bound group.
    pub a: usize,
    /// Events of person B in the bound group.
    pub b: usize,
}

impl Bound {
    /// The seed's success: A's three events and none of B's.
    #[must_use]
    pub fn success(&self) -> bool {
        self.a == 3 && self.b == 0
    }

    /// The seed's "falsely bound": events of both persons in one group.
    #[must_use]
    pub fn mixed(&self) -> bool {
        self.a > 0 && self.b > 0
    }

    /// Against ground truth: the bound group is the whole of the focused person's events
    /// and nothing else.
    #[must_use]
    pub fn focused_person_whole(&self, focus_on_a: bool) -> bool {
        if focus_on_a { self.a == 3 && self.b == 0 } else { self.a == 0 && self.b == 3 }
    }
}

/// One trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    /// Separation between the persons, degrees.
    pub separation_deg: f64,
    /// Time between the presentations, seconds.
    pub gap_secs: f64,
    /// T_B used, seconds (below the gap).
    pub t_b_secs: f64,
    /// What the seed's binder and ours bound.
    pub bound: [Bound; 2],
    /// Whether the focus was on person A (the seed's premise: A, the newer, is the focus).
    pub focus_on_a: bool,
}

/// One row of Table 6.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Separation, degrees.
    pub separation_deg: f64,
    /// The seed's success (A alone bound), seed's binder then ours.
    pub success: [Rate; 2],
    /// The same, only trials with the focus on A (the seed's premise).
    pub success_focus_on_a: [Rate; 2],
    /// Trials with events of both persons bound together.
    pub mixed: [Rate; 2],
    /// Trials whose bound group is the focused person's three events and nothing else.
    pub focused_person_whole: [Rate; 2],
    /// How often the focus was on A.
    pub focus_on_a: Rate,
}

/// Experiment 2's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TemporalResult {
    /// Table 6.
    pub rows: Vec<Row>,
    /// Success rates by gap (1-2, 2-3, 3-4 s), all separations, seed's binder then ours.
    pub by_gap: Vec<(String, [Rate; 2])>,
    /// Trials dropped because a modality detected nothing.
    pub incomplete: usize,
    /// Every trial.
    pub trials: Vec<Trial>,
    /// The face module's acquisition time in these trials (the file's: ISAC's head), seconds.
    pub acquire_secs: f64,
    /// Table 6 again on the same placements with the head already on each person (no
    /// acquisition time): what the hand-over changes.
    pub on_target: Vec<Row>,
    /// Every trial of that table.
    pub on_target_trials: Vec<Trial>,
    /// Table 6 again with one-dimensional events on the normalised band (the seed ran it on
    /// a band), with the file's acquisition time.
    pub normalised_band: Vec<Row>,
}

impl TemporalResult {
    /// Whether the seed's trend holds with the seed's binder (the default): success rises
    /// with the separation (no lower at each step, higher at 15 than at 5 deg) and mixing
    /// falls (no higher at each step, lower at 15 than at 5 deg).
    #[must_use]
    pub fn trend_holds(&self) -> bool {
        self.success_rises() && self.mixing_falls()
    }

    /// The seed's binder's success is no lower at each larger separation, and higher at the
    /// largest than at the smallest.
    #[must_use]
    pub fn success_rises(&self) -> bool {
        let success: Vec<f64> = self.rows.iter().map(|r| r.success[0].p).collect();
        success.windows(2).all(|w| w[1] >= w[0]) && success.last() > success.first()
    }

    /// The seed's binder's mixing is no higher at each larger separation, and lower at the
    /// largest than at the smallest.
    #[must_use]
    pub fn mixing_falls(&self) -> bool {
        let mixed: Vec<f64> = self.rows.iter().map(|r| r.mixed[0].p).collect();
        mixed.windows(2).all(|w| w[1] <= w[0]) && mixed.last() < mixed.first()
    }
}

fn collect(base: &Scenario, dome: &Arc<Dome>, seed: u64, sep: f64) -> Result<Option<(Trial, Vec<Event>)>, ReportError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let gap = rng.random_range(1.0..4.0);
    let t_b = gap * rng.random_range(0.5..0.9);
    let az_b = rng.random_range(-45.0..45.0);
    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let az_a = az_b + sign * sep;
    let el = rng.random_range(-3.0..3.0);
    let r = rng.random_range(1.2..2.0);
    // The face module reports a person `acquire` seconds (2 s, ISAC's head) after it
    // appears, so the run goes on until A's face has been seen.
    let acquire = face_acquire(base);
    let onset_b = 0.5;
    let onset_a = onset_b + gap;
    let end = onset_a + acquire + 1.5;
    let mut s = base.clone();
    s.scenario.duration = end;
    for source in &mut s.sources {
        let (az, onset) = if source.name == "person A" { (az_a, onset_a) } else { (az_b, onset_b) };
        source.position = position_m(r, az, el);
        source.present = Some(Interval { from: onset, to: end + 1.0 });
        source.sound = vec![Interval { from: onset, to: end + 1.0 }];
    }
    if let Some(robot) = &mut s.robot {
        robot.head.script = vec![GazePoint { at: 0.0, az: (az_a + az_b) / 2.0, el }];
    }
    let rec = log_run(&s, seed, dome)?;
    let mut events = Vec::new();
    for person in ["person A", "person B"] {
        for spm in [Some("ir"), Some("sound"), None] {
            // IR and sound by sensor (any of the five IR modules); the face by its module.
            let of_spm = |e: &&Event| match spm {
                Some(sensor) => e.sensor == sensor,
                None => e.spm == FACE_SPM,
            };
            match rec.events.iter().filter(of_spm).find(|e| e.source.as_deref() == Some(person)) {
                Some(e) => events.push(e.clone()),
                None => return Ok(None),
            }
        }
    }
    let trial = Trial {
        separation_deg: sep,
        gap_secs: gap,
        t_b_secs: t_b,
        bound: [Bound { a: 0, b: 0 }; 2],
        focus_on_a: false,
    };
    Ok(Some((trial, events)))
}

fn bind(base: &Scenario, dome: &Arc<Dome>, seed: u64, trial: &mut Trial, events: &[Event]) -> Result<(), ReportError> {
    let mut replay: Vec<_> = events.iter().map(ReplayEvent::from_event).collect();
    replay.sort_by(|a, b| a.t.total_cmp(&b.t));
    for (k, binder) in BINDERS.iter().enumerate() {
        let mut s = replay_scenario(base, "temporal-binding-replay", replay.clone(), Vec::new(), 0.0);
        s.binding.temporal = *binder;
        s.binding.t_b = trial.t_b_secs;
        // The seed ran Table 6 before it had habituation; with it on, A's IR and sound events
        // are habituated whenever they land on the node B's did within the window.
        s.ses.habituation.on = false;
        let rec = log_run(&s, seed, dome)?;
        let Some(scan) = rec.last_scan() else { continue };
        let count = |person: &str| scan.binding.iter().filter(|&&id| rec.source_of(id) == Some(person)).count();
        trial.bound[k] = Bound { a: count("person A"), b: count("person B") };
        trial.focus_on_a = scan.focus.as_ref().and_then(|f| rec.focus_source(f)) == Some("person A");
    }
    Ok(())
}

/// Runs experiment 2: the trials with the file's acquisition time, then the same placements
/// with none.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<TemporalResult, ReportError> {
    let base = load_scenario("temporal-binding.toml")?;
    let acquire_secs = face_acquire(&base);
    let (trials, incomplete) = trials_with(options, dome, &base)?;
    let mut on_target = base.clone();
    if let Some(robot) = &mut on_target.robot {
        robot.spm.iter_mut().filter(|s| s.name == FACE_SPM).for_each(|s| s.acquire = 0.0);
    }
    let (on_target_trials, _) = trials_with(options, dome, &on_target)?;
    // The seed ran Table 6 with one-dimensional events on a band: the normalised one.
    let mut band = base.clone();
    band.ses.one_d = ses_core::OneD::NormalisedBand;
    let (band_trials, _) = trials_with(options, dome, &band)?;
    let by_gap = [(1.0, 2.0), (2.0, 3.0), (3.0, 4.0)]
        .iter()
        .map(|&(lo, hi)| {
            let rates = [0, 1].map(|k| {
                Rate::of(trials.iter().filter(|t| lo <= t.gap_secs && t.gap_secs < hi).map(|t| t.bound[k].success()))
            });
            (format!("{lo:.0}-{hi:.0} s"), rates)
        })
        .collect();
    Ok(TemporalResult {
        rows: rows(&trials),
        by_gap,
        incomplete,
        trials,
        acquire_secs,
        on_target: rows(&on_target_trials),
        on_target_trials,
        normalised_band: rows(&band_trials),
    })
}

fn face_acquire(base: &Scenario) -> f64 {
    base.robot.as_ref().and_then(|r| r.spm.iter().find(|s| s.name == FACE_SPM)).map_or(0.0, |s| s.acquire)
}

/// The trials of every separation with `base`, and how many were dropped.
fn trials_with(options: &ReportOptions, dome: &Arc<Dome>, base: &Scenario) -> Result<(Vec<Trial>, usize), ReportError> {
    let n = options.trials.temporal;
    let outcomes = par_map(3 * n, options.jobs, |i| {
        let sep = SEPARATIONS_DEG[i / n];
        let seed = trial_seed(options.seed, "temporal", i);
        let Some((mut trial, events)) = collect(base, dome, seed, sep)? else { return Ok(None) };
        bind(base, dome, seed, &mut trial, &events)?;
        Ok(Some(trial))
    })?;
    let incomplete = outcomes.iter().filter(|o| o.is_none()).count();
    Ok((outcomes.into_iter().flatten().collect(), incomplete))
}

fn rows(trials: &[Trial]) -> Vec<Row> {
    SEPARATIONS_DEG
        .iter()
        .map(|&sep| {
            let of = |f: &dyn Fn(&Trial) -> bool| Rate::of(trials.iter().filter(|t| t.separation_deg == sep).map(f));
            let on_a = |k: usize| {
                Rate::of(
                    trials.iter().filter(|t| t.separation_deg == sep && t.focus_on_a).map(|t| t.bound[k].success()),
                )
            };
            Row {
                separation_deg: sep,
                success: [0, 1].map(|k| of(&|t| t.bound[k].success())),
                success_focus_on_a: [0, 1].map(on_a),
                mixed: [0, 1].map(|k| of(&|t| t.bound[k].mixed())),
                focused_person_whole: [0, 1].map(|k| of(&|t| t.bound[k].focused_person_whole(t.focus_on_a))),
                focus_on_a: of(&|t| t.focus_on_a),
            }
        })
        .collect()
}
