//! Experiment 8, Robonaut (seed ch. V): a reach and grasp of a wrench, replayed, then the same
//! with a drill inserted more than 15 deg away; the a_TR of the drill task at which the drill
//! becomes the focus of attention is found by bisection. Variants move the wrench and the
//! drill and change the timing of the force, the opening and the drill's appearance.

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use ses_core::{Dome, TaskRelevanceForm, TemporalBinder};
use ses_sim::scenario::{ReplayEvent, Scenario};

use super::attention::Timeline;
use crate::run_log::{RunLog, log_run};
use crate::score::{self, BindingScore};
use crate::stats::{Boundary, Rate, bisect, mean, sd};
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// The seed's boundary.
pub const SEED_A_TR: f64 = 1.4;
/// Largest a_TR the search tries.
pub const MAX_A_TR: f64 = 10.0;
/// The drill must become the focus within this many seconds of its posting.
pub const WINDOW_SECS: f64 = 2.0;

/// What the wrench trial showed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct WrenchChecks {
    /// The focus was on the wrench at every scan after its first event.
    pub focus_on_wrench: bool,
    /// After the force event, some scan bound the visual and the force events.
    pub visual_with_force: bool,
    /// After the hand event, some scan bound the visual and the hand events.
    pub visual_with_hand: bool,
}

impl WrenchChecks {
    fn of(rec: &RunLog) -> Self {
        let t0 = rec.events.first().map_or(0.0, |e| e.t_posted);
        let focus_on_wrench = rec
            .scans
            .iter()
            .filter(|s| s.t >= t0)
            .all(|s| s.focus.as_ref().and_then(|f| rec.focus_source(f)) == Some("wrench"));
        let posted =
            |sensor: &str| rec.events.iter().find(|e| e.sensor == sensor).map_or(f64::INFINITY, |e| e.t_posted);
        let bound_after = |sensor: &str| {
            let t = posted(sensor);
            rec.scans.iter().filter(|s| s.t >= t).any(|s| {
                let has = |which: &str| s.binding.iter().any(|&id| rec.event(id).is_some_and(|e| e.sensor == which));
                has("visual") && has(sensor)
            })
        };
        Self { focus_on_wrench, visual_with_force: bound_after("arm"), visual_with_hand: bound_after("hand") }
    }

    /// All three held.
    #[must_use]
    pub fn all(&self) -> bool {
        self.focus_on_wrench && self.visual_with_force && self.visual_with_hand
    }
}

/// Experiment 8's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobonautResult {
    /// The wrench file's run.
    pub network: Timeline,
    /// Its checks, the seed's binder then ours.
    pub checks: [WrenchChecks; 2],
    /// Binding scores of the wrench run, the seed's binder then ours.
    pub binding: [BindingScore; 2],
    /// The drill file's run at its a_TR (1.4), for the timeline.
    pub drill_network: Timeline,
    /// The boundary on the drill file's events.
    pub boundary: Boundary,
    /// Boundaries of the variants.
    pub variant_boundaries: Vec<Boundary>,
    /// Their mean.
    pub mean: f64,
    /// Their standard deviation.
    pub sd: f64,
    /// Variants passing all wrench checks, the seed's binder then ours.
    pub variants_checks: [Rate; 2],
    /// The drill file's events at a_TR 1.4, as the timeline marks them: (detection time,
    /// module, source).
    pub drill_events: Vec<(f64, String, Option<String>)>,
    /// The drill's boundary on the file with task relevance multiplying the incidence
    /// (`task_relevance = "multiplicative"`).
    pub boundary_multiplicative: Boundary,
    /// Its mean over the variants.
    pub mean_multiplicative: f64,
    /// Its standard deviation over the variants.
    pub sd_multiplicative: f64,
}

/// The drill file's events, moved and retimed.
fn variant(base: &Scenario, seed: u64) -> Vec<ReplayEvent> {
    let mut rng = StdRng::seed_from_u64(seed);
    let wrench = (rng.random_range(-40.0..0.0), rng.random_range(-35.0..(-15.0)));
    let sep = rng.random_range(15.0..40.0);
    let drill = (wrench.0 + if rng.random_bool(0.5) { sep } else { -sep }, rng.random_range(-35.0..(-10.0)));
    let t_wrench = rng.random_range(0.5..1.5);
    let t_force = t_wrench + rng.random_range(2.5..4.5);
    let t_open = t_force + rng.random_range(2.0..3.0);
    let t_drill = t_open + rng.random_range(0.5..2.5);
    let mut out = Vec::new();
    for e in &base.events {
        let mut e = e.clone();
        // Hand and arm events lie at the hand, within their 5 deg resolution of the wrench.
        let hand_error = |rng: &mut StdRng| (rng.random_range(-2.5..2.5), rng.random_range(-2.5..2.5));
        match (e.sensor.as_str(), e.source.as_deref()) {
            ("visual", Some("drill")) => {
                e.az = drill.0;
                e.el = Some(drill.1);
                e.t = t_drill;
            }
            ("visual", _) => {
                e.az = wrench.0;
                e.el = Some(wrench.1);
                e.t = t_wrench;
            }
            (sensor, _) => {
                let (da, de) = hand_error(&mut rng);
                e.az = wrench.0 + da;
                e.el = Some(wrench.1 + de);
                e.t = if sensor == "arm" { t_force } else { t_open };
            }
        }
        out.push(e);
    }
    out
}

fn drill_boundary(
    base: &Scenario,
    events: &[ReplayEvent],
    dome: &Arc<Dome>,
    seed: u64,
    form: TaskRelevanceForm,
) -> Result<Boundary, ReportError> {
    let t_drill = events.iter().find(|e| e.source.as_deref() == Some("drill")).map_or(0.0, |e| e.t);
    bisect(lower_end(form), MAX_A_TR, 0.005, |a| {
        let mut s = base.clone();
        s.ses.task_relevance = form;
        s.events = events.to_vec();
        s.scenario.duration = s.scenario.duration.max(t_drill + WINDOW_SECS + 0.5);
        for task in &mut s.tasks {
            task.value = a;
        }
        let rec = log_run(&s, seed, dome)?;
        Ok(rec
            .scans
            .iter()
            .filter(|sc| t_drill <= sc.t && sc.t <= t_drill + WINDOW_SECS)
            .any(|sc| sc.focus.as_ref().and_then(|f| rec.focus_source(f)) == Some("drill")))
    })
}

/// Where a bisection of the task weight starts: 0 when task relevance adds (any weight
/// helps), 1 when it multiplies (below 1 a current task can only lower the target's
/// incidence, and 0 means no current task at all, so the predicate is not monotone there).
pub(crate) fn lower_end(form: TaskRelevanceForm) -> f64 {
    form.neutral_weight()
}

fn wrench_only(drill_events: &[ReplayEvent]) -> Vec<ReplayEvent> {
    drill_events.iter().filter(|e| e.source.as_deref() != Some("drill")).cloned().collect()
}

/// Runs experiment 8.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<RobonautResult, ReportError> {
    let wrench = load_scenario("robonaut-wrench.toml")?;
    let drill = load_scenario("robonaut-drill.toml")?;
    let seed = trial_seed(options.seed, "robonaut", 0);
    let mut gated = wrench.clone();
    gated.binding.temporal = TemporalBinder::Gated;
    let rec = log_run(&wrench, seed, dome)?;
    let rec_gated = log_run(&gated, seed, dome)?;
    let drill_rec = log_run(&drill, seed, dome)?;
    let boundary = drill_boundary(&drill, &drill.events, dome, seed, TaskRelevanceForm::Additive)?;
    let boundary_multiplicative = drill_boundary(&drill, &drill.events, dome, seed, TaskRelevanceForm::Multiplicative)?;
    let variants = par_map(options.trials.variants, options.jobs, |i| {
        let seed = trial_seed(options.seed, "robonaut-variant", i);
        let events = variant(&drill, seed);
        let mut checks = [false; 2];
        for (k, scenario) in [&wrench, &gated].iter().enumerate() {
            let mut s = (*scenario).clone();
            s.events = wrench_only(&events);
            s.scenario.duration = s.events.iter().map(|e| e.t).fold(0.0, f64::max) + 2.0;
            checks[k] = WrenchChecks::of(&log_run(&s, seed, dome)?).all();
        }
        let additive = drill_boundary(&drill, &events, dome, seed, TaskRelevanceForm::Additive)?;
        let multiplicative = drill_boundary(&drill, &events, dome, seed, TaskRelevanceForm::Multiplicative)?;
        Ok((additive, checks, multiplicative))
    })?;
    let variant_boundaries: Vec<Boundary> = variants.iter().map(|v| v.0).collect();
    let values: Vec<f64> = variant_boundaries.iter().map(Boundary::value).collect();
    let multiplicative: Vec<f64> = variants.iter().map(|v| v.2.value()).collect();
    Ok(RobonautResult {
        network: Timeline::of(&rec),
        checks: [WrenchChecks::of(&rec), WrenchChecks::of(&rec_gated)],
        binding: [score::binding(&rec), score::binding(&rec_gated)],
        drill_network: Timeline::of(&drill_rec),
        drill_events: drill_rec.events.iter().map(|e| (e.t_detect, e.spm.clone(), e.source.clone())).collect(),
        boundary,
        mean: mean(&values),
        sd: sd(&values),
        variants_checks: [0, 1].map(|k| Rate::of(variants.iter().map(|v| v.1[k]))),
        variant_boundaries,
        boundary_multiplicative,
        mean_multiplicative: mean(&multiplicative),
        sd_multiplicative: sd(&multiplicative),
    })
}
