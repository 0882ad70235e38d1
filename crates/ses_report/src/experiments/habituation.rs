//! Experiment 4, habituation (seed Fig. 13): a hand waving at a constant rate in front of the
//! simulated ISAC's infrared sensors, run once per habituation rate b_H (and once with
//! habituation off), recording the salience at the focus of attention (the hand's area: it is
//! the only source) at every scan and the habituation `H` of every event.

use std::sync::Arc;

use serde::Serialize;
use ses_core::Dome;

use crate::record::record;
use crate::stats::mean;
use crate::{ReportError, ReportOptions, load_scenario, trial_seed};

/// The rates compared.
pub const RATES: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// One run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// b_H, or `None` for habituation off.
    pub b_h: Option<f64>,
    /// (time, salience at the focus) at every scan.
    pub salience: Vec<(f64, f64)>,
    /// (posting time, H) of every event.
    pub habituation: Vec<(f64, f64)>,
    /// Mean salience at the focus over the last 8 s.
    pub mean_salience: f64,
    /// Mean H of the events posted after the first second.
    pub mean_h: f64,
    /// Events posted.
    pub events: usize,
    /// Times the pre-filter's count was reset (an event with H = 1 after the first).
    pub resets: usize,
}

/// Experiment 4's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HabituationResult {
    /// One series per rate, then habituation off.
    pub series: Vec<Series>,
}

/// Runs experiment 4.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<HabituationResult, ReportError> {
    let base = load_scenario("habituation.toml")?;
    let seed = trial_seed(options.seed, "habituation", 0);
    let mut series = Vec::new();
    for b_h in RATES.iter().map(|&b| Some(b)).chain([None]) {
        let mut s = base.clone();
        match b_h {
            Some(b) => s.ses.habituation.b_h = b,
            None => s.ses.habituation.on = false,
        }
        let rec = record(&s, seed, dome)?;
        let salience: Vec<(f64, f64)> =
            rec.scans.iter().map(|scan| (scan.t, scan.focus.as_ref().map_or(0.0, |f| f.salience))).collect();
        let habituation: Vec<(f64, f64)> = rec.events.iter().map(|e| (e.t_posted, e.habituation)).collect();
        let duration = s.scenario.duration;
        let late: Vec<f64> = salience.iter().filter(|(t, _)| *t >= duration - 8.0).map(|(_, v)| *v).collect();
        let after_first: Vec<f64> = habituation.iter().filter(|(t, _)| *t >= 1.0).map(|(_, h)| *h).collect();
        let resets = habituation.iter().skip(1).filter(|(_, h)| *h >= 1.0).count();
        series.push(Series {
            b_h,
            mean_salience: mean(&late),
            mean_h: mean(&after_first),
            events: habituation.len(),
            resets,
            salience,
            habituation,
        });
    }
    Ok(HabituationResult { series })
}
