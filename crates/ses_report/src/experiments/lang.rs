//! Experiment 6, against Lang et al. (seed Fig. 15): four people, each speaking 10 s in
//! turn; the focus must be on the speaker in every interval, with face and sound bound.
//!
//! The file replays the seed's condition (everyone detected at the given angles). Variants
//! jitter the timing; a second set also draws every sound event's error from the sound
//! module's model (15 deg resolution, the seed's ISAC error), which the seed's replay did not
//! have. Both binders are run: the seed's with T_B = 180 min, and ours.

use std::sync::Arc;

use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::Serialize;
use ses_core::{Dome, TemporalBinder};
use ses_sim::scenario::Scenario;

use super::attention::Timeline;
use super::perturb;
use crate::run_log::{RunLog, log_run};
use crate::score::{self, BindingScore};
use crate::stats::{Rate, mean};
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// The speakers and their intervals: (name, az, from, to).
pub const INTERVALS: [(&str, f64, f64, f64); 4] =
    [("P1", 45.0, 2.0, 12.0), ("P2", 0.0, 12.0, 22.0), ("P3", -30.0, 22.0, 32.0), ("P4", -60.0, 32.0, 42.0)];

/// How one run went, interval by interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Intervals {
    /// Share of each interval's scans with the focus on its speaker.
    pub dwell: [f64; 4],
    /// Seconds from each interval's start to the focus on its speaker (`None`: never).
    pub to_focus_secs: [Option<f64>; 4],
    /// Whether, in each interval, some scan with the focus on the speaker bound the
    /// speaker's face with a sound of theirs.
    pub face_and_sound_bound: [bool; 4],
}

impl Intervals {
    fn of(rec: &RunLog) -> Self {
        let mut out = Self { dwell: [0.0; 4], to_focus_secs: [None; 4], face_and_sound_bound: [false; 4] };
        for (k, &(who, _, from, to)) in INTERVALS.iter().enumerate() {
            out.dwell[k] = score::dwell(rec, who, from, to);
            let scans = rec.scans.iter().filter(|s| from <= s.t && s.t < to);
            for scan in scans {
                let on = scan.focus.as_ref().and_then(|f| rec.focus_source(f)) == Some(who);
                if !on {
                    continue;
                }
                if out.to_focus_secs[k].is_none() {
                    out.to_focus_secs[k] = Some(scan.t - from);
                }
                let bound = |sensor: &str| {
                    scan.binding.iter().any(|&id| {
                        rec.event(id).is_some_and(|e| e.sensor == sensor && e.source.as_deref() == Some(who))
                    })
                };
                if bound("visual") && bound("sound") {
                    out.face_and_sound_bound[k] = true;
                }
            }
        }
        out
    }

    /// On the speaker for most of every interval, and face and sound bound in every one.
    #[must_use]
    pub fn as_expected(&self) -> bool {
        self.dwell.iter().all(|&d| d > 0.5) && self.face_and_sound_bound.iter().all(|&b| b)
    }
}

/// A set of variants, summarised.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantSummary {
    /// Variants with the focus on the speaker for most of every interval and face and sound
    /// bound in each.
    pub as_expected: Rate,
    /// Mean share of interval time on the speaker.
    pub mean_dwell: f64,
    /// Mean onset-to-focus time over the intervals where it was reached, seconds.
    pub mean_to_focus_secs: f64,
    /// Intervals in which face and sound were bound.
    pub bound_intervals: Rate,
}

/// Experiment 6's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LangResult {
    /// The file's run (the seed's binder).
    pub network: Timeline,
    /// Its intervals.
    pub intervals: Intervals,
    /// The file's events with our binder instead.
    pub intervals_gated: Intervals,
    /// Binding scores of the file's run, the seed's binder then ours.
    pub binding: [BindingScore; 2],
    /// Timing-jitter variants, the seed's binder.
    pub variants_exact: VariantSummary,
    /// Variants with sound errors drawn from the sound module's model, the seed's binder.
    pub variants_sound_error: VariantSummary,
}

fn summarise(runs: &[Intervals]) -> VariantSummary {
    let dwell: Vec<f64> = runs.iter().flat_map(|r| r.dwell).collect();
    let to_focus: Vec<f64> = runs.iter().flat_map(|r| r.to_focus_secs).flatten().collect();
    VariantSummary {
        as_expected: Rate::of(runs.iter().map(Intervals::as_expected)),
        mean_dwell: mean(&dwell),
        mean_to_focus_secs: mean(&to_focus),
        bound_intervals: Rate::of(runs.iter().flat_map(|r| r.face_and_sound_bound)),
    }
}

fn with_binder(base: &Scenario, binder: TemporalBinder) -> Scenario {
    let mut s = base.clone();
    s.binding.temporal = binder;
    s
}

/// Runs experiment 6.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<LangResult, ReportError> {
    let base = load_scenario("lang.toml")?;
    let seed = trial_seed(options.seed, "lang", 0);
    let rec = log_run(&base, seed, dome)?;
    let gated = log_run(&with_binder(&base, TemporalBinder::Gated), seed, dome)?;
    let n = options.trials.variants;
    let runs = par_map(2 * n, options.jobs, |i| {
        let seed = trial_seed(options.seed, "lang-variant", i);
        let mut rng = StdRng::seed_from_u64(seed);
        let mut s = base.clone();
        s.events = perturb(&base.events, &mut rng, 0.0, 0.1, i >= n);
        Ok(Intervals::of(&log_run(&s, seed, dome)?))
    })?;
    Ok(LangResult {
        network: Timeline::of(&rec),
        intervals: Intervals::of(&rec),
        intervals_gated: Intervals::of(&gated),
        binding: [score::binding(&rec), score::binding(&gated)],
        variants_exact: summarise(&runs[..n]),
        variants_sound_error: summarise(&runs[n..]),
    })
}
