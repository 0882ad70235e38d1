//! Experiment 4, habituation (seed Fig. 13): a hand waving at a constant rate in front of the
//! simulated ISAC's infrared sensors, run once per habituation rate b_H (and once with
//! habituation off) in each of several trials (each trial its own seed, so its own per-source
//! sensor bias; the same events for every rate).
//!
//! The seed's figure shows "the decay of salience for a habitual IR event": the salience each
//! new registration of the hand's event brings, I * H with H = exp(-b_H S) (eq 4.7), over
//! time. That is what [`Series::newest`] holds: at every 0.1 s, the H of the hand's newest
//! event (its activation at its own node, where the incidence is 1), the median over trials.
//! It is measured, not computed from the formula: the pre-filter in the loop decides S.
//!
//! The scenario file gives each IR module `same_place_deg` = its 15-deg resolution: the seed's
//! IR sensors reported a fixed direction each, so a still hand was one place, while ours add
//! a reading error that moves a reading across a node boundary now and then. The spec's rule
//! alone (same node) is run beside it at b_H = 1 ([`HabituationResult::node_only`]), so the
//! report shows what that choice changes.

use std::sync::Arc;

use serde::Serialize;
use ses_core::Dome;
use ses_sim::scenario::Scenario;

use crate::run_log::log_run;
use crate::stats::mean;
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// The rates compared.
pub const RATES: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// The sampling step of the curves, seconds.
pub const STEP_SECS: f64 = 0.1;

/// An event whose salience is below this share of a fresh one's counts as habituated.
pub const HABITUATED: f64 = 0.1;

/// One rate over all trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// b_H, or `None` for habituation off.
    pub b_h: Option<f64>,
    /// (time since the hand's first event, median over trials of the newest event's H) every
    /// [`STEP_SECS`]: the habitual event's salience, as in the seed's figure.
    pub newest: Vec<(f64, f64)>,
    /// (time, salience at the focus) at every scan of the first trial: every live event of
    /// the hand summed, old ones included.
    pub focus_salience: Vec<(f64, f64)>,
    /// Mean H of the events posted more than 1 s after the first, over all trials.
    pub mean_h: f64,
    /// Median over trials of the time from the hand's first event to its first event with
    /// H below [`HABITUATED`]; `None` when most trials never got there.
    pub habituated_after: Option<f64>,
    /// Median over trials of the newest event's H over the last 5 s of the run.
    pub late_h: f64,
    /// Events posted, all trials.
    pub events: usize,
    /// Times the pre-filter's count was reset (an event with H = 1 after the first), all trials.
    pub resets: usize,
    /// Trials in which no event after the first was reset.
    pub trials_without_reset: usize,
}

/// Experiment 4's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HabituationResult {
    /// Trials run per rate.
    pub trials: usize,
    /// One series per rate, then habituation off.
    pub series: Vec<Series>,
    /// b_H = 1 with the spec's same-node rule alone (`same_place_deg` removed): what the
    /// resets of a reading that moves to another node do to the curve.
    pub node_only: Series,
}

impl HabituationResult {
    /// The series with a rate, in the order of [`RATES`].
    pub fn rated(&self) -> impl Iterator<Item = &Series> {
        self.series.iter().filter(|s| s.b_h.is_some())
    }

    /// Whether the seed's trend holds: with every rate the habitual event's salience falls
    /// over time (the newest event's median H 1 s after the first is below 1, and so is it
    /// over the last 5 s), faster as b_H grows (strictly lower on the mean H after 1 s, no
    /// higher after 0.5 s and lower at the largest rate than at the smallest), and with habituation off it stays at 1.
    #[must_use]
    pub fn trend_holds(&self) -> bool {
        let rated: Vec<&Series> = self.rated().collect();
        let falls = rated.iter().all(|s| s.at(1.0) < 1.0 && s.late_h < 1.0);
        let faster = rated.windows(2).all(|w| w[1].mean_h < w[0].mean_h && w[1].at(0.5) <= w[0].at(0.5))
            && rated.last().map(|s| s.at(0.5)) < rated.first().map(|s| s.at(0.5));
        let off_stays = self.series.iter().filter(|s| s.b_h.is_none()).all(|s| s.late_h >= 1.0 - 1e-9);
        !rated.is_empty() && falls && faster && off_stays
    }
}

impl Series {
    /// The newest event's median H at `t` seconds after the first (the last sample when the
    /// curve ends earlier).
    #[must_use]
    pub fn at(&self, t: f64) -> f64 {
        self.newest.iter().find(|p| p.0 >= t - 1e-9).or(self.newest.last()).map_or(f64::NAN, |p| p.1)
    }
}

/// One trial at one rate: the hand's events (of the module that reported it first) as
/// (time since the first, H), and the focus salience at every scan.
struct Run {
    events: Vec<(f64, f64)>,
    focus: Vec<(f64, f64)>,
}

/// Runs experiment 4: `max(variants / 2, 1)` trials.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<HabituationResult, ReportError> {
    let base = load_scenario("habituation.toml")?;
    let trials = (options.trials.variants / 2).max(1);
    let rates: Vec<Option<f64>> = RATES.iter().map(|&b| Some(b)).chain([None]).collect();
    // The runs of each trial: every rate, habituation off, then b_H = 1 by node alone.
    let mut node_only = base.clone();
    node_only.ses.habituation.b_h = 1.0;
    for spm in node_only.ses.spm.values_mut() {
        spm.same_place_deg = None;
    }
    let variants: Vec<Scenario> = rates
        .iter()
        .map(|b_h| {
            let mut s = base.clone();
            match b_h {
                Some(b) => s.ses.habituation.b_h = *b,
                None => s.ses.habituation.on = false,
            }
            s
        })
        .chain([node_only])
        .collect();
    let runs: Vec<Vec<Run>> = par_map(trials, options.jobs, |i| {
        let seed = trial_seed(options.seed, "habituation", i);
        variants
            .iter()
            .map(|s| {
                let rec = log_run(s, seed, dome)?;
                let first = rec.events.first();
                let spm = first.map(|e| e.spm.clone());
                let t0 = first.map_or(0.0, |e| e.t_posted);
                let events = rec
                    .events
                    .iter()
                    .filter(|e| Some(&e.spm) == spm.as_ref())
                    .map(|e| (e.t_posted - t0, e.habituation))
                    .collect();
                let focus =
                    rec.scans.iter().map(|scan| (scan.t, scan.focus.as_ref().map_or(0.0, |f| f.salience))).collect();
                Ok(Run { events, focus })
            })
            .collect()
    })?;
    let span = base.scenario.duration - 1.0;
    let of_variant = |k: usize| -> Vec<&Run> { runs.iter().map(|r| &r[k]).collect() };
    let series = rates.iter().enumerate().map(|(k, &b_h)| summarise(b_h, &of_variant(k), span)).collect();
    let node_only = summarise(Some(1.0), &of_variant(rates.len()), span);
    Ok(HabituationResult { trials, series, node_only })
}

fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 { values[n / 2] } else { f64::midpoint(values[n / 2 - 1], values[n / 2]) }
}

/// The newest event's H at `t` (0 before the first event).
fn newest_at(events: &[(f64, f64)], t: f64) -> f64 {
    let k = events.partition_point(|e| e.0 <= t + 1e-9);
    if k == 0 { 0.0 } else { events[k - 1].1 }
}

#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss)]
fn summarise(b_h: Option<f64>, runs: &[&Run], span: f64) -> Series {
    let steps = (span / STEP_SECS).round() as usize;
    let newest = (0..=steps)
        .map(|i| {
            let t = i as f64 * STEP_SECS;
            (t, median(runs.iter().map(|r| newest_at(&r.events, t)).collect()))
        })
        .collect();
    let late_h = median(
        runs.iter()
            .flat_map(|r| (0..=50).map(move |i| newest_at(&r.events, span - 5.0 + f64::from(i) * STEP_SECS)))
            .collect(),
    );
    let after_first: Vec<f64> = runs.iter().flat_map(|r| r.events.iter().filter(|e| e.0 >= 1.0).map(|e| e.1)).collect();
    let times: Vec<Option<f64>> =
        runs.iter().map(|r| r.events.iter().find(|e| e.1 < HABITUATED).map(|e| e.0)).collect();
    let reached: Vec<f64> = times.iter().flatten().copied().collect();
    let habituated_after = (2 * reached.len() > runs.len()).then(|| {
        // Trials that never got there count as later than any that did.
        let mut all: Vec<f64> = times.iter().map(|t| t.unwrap_or(f64::INFINITY)).collect();
        all.sort_by(f64::total_cmp);
        all[(all.len() - 1) / 2]
    });
    let resets_of = |r: &Run| r.events.iter().skip(1).filter(|e| e.1 >= 1.0).count();
    Series {
        b_h,
        newest,
        focus_salience: runs.first().map(|r| r.focus.clone()).unwrap_or_default(),
        mean_h: mean(&after_first),
        habituated_after,
        late_h,
        events: runs.iter().map(|r| r.events.len()).sum(),
        resets: runs.iter().map(|r| resets_of(r)).sum(),
        trials_without_reset: runs.iter().filter(|r| resets_of(r) == 0).count(),
    }
}
