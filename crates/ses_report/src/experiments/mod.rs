//! The eight experiments of the seed's chapter V (spec section 9), one module each, and the
//! report they make together.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use ses_sim::scenario::{Detects, ReplayEvent};

use crate::{ReportError, ReportOptions};

pub mod attention;
pub mod deniz;
pub mod habituation;
pub mod lang;
mod plots;
pub mod robonaut;
pub mod spatial;
pub mod task_relevance;
pub mod temporal;
pub mod verdict;

/// Everything the report shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The options it was made with.
    pub options: ReportOptions,
    /// Wall-clock seconds per experiment.
    pub timings_secs: Vec<(String, f64)>,
    /// Experiment 1.
    pub spatial: spatial::SpatialResult,
    /// Experiment 2.
    pub temporal: temporal::TemporalResult,
    /// Experiment 3.
    pub task_relevance: task_relevance::TaskRelevanceResult,
    /// Experiment 4.
    pub habituation: habituation::HabituationResult,
    /// Experiment 5.
    pub attention: attention::AttentionResult,
    /// Experiment 6.
    pub lang: lang::LangResult,
    /// Experiment 7.
    pub deniz: deniz::DenizResult,
    /// Experiment 8.
    pub robonaut: robonaut::RobonautResult,
    /// Each experiment reproduced or not, from the figures above ([`verdict`]'s rules).
    pub verdicts: Vec<verdict::Verdict>,
}

fn timed<T>(
    timings: &mut Vec<(String, f64)>,
    progress: &mut dyn FnMut(usize, usize, &str),
    name: &str,
    f: impl FnOnce() -> Result<T, ReportError>,
) -> Result<T, ReportError> {
    progress(timings.len(), EXPERIMENTS, name);
    let start = Instant::now();
    let out = f()?;
    timings.push((name.to_owned(), start.elapsed().as_secs_f64()));
    Ok(out)
}

/// How many experiments [`run_all`] runs (what its progress counts to).
pub const EXPERIMENTS: usize = 8;

/// Runs all eight, calling `progress(done, total, next)` before each (and once at the end).
///
/// # Errors
/// The first failure.
pub fn run_all(options: &ReportOptions, progress: &mut dyn FnMut(usize, usize, &str)) -> Result<Report, ReportError> {
    let dome = crate::dome(14)?;
    let mut t = Vec::new();
    let spatial = timed(&mut t, progress, "spatial binding", || spatial::run(options, &dome))?;
    let temporal = timed(&mut t, progress, "temporal binding", || temporal::run(options, &dome))?;
    let task_relevance = timed(&mut t, progress, "task relevance", || task_relevance::run(options, &dome))?;
    let habituation = timed(&mut t, progress, "habituation", || habituation::run(options, &dome))?;
    let attention = timed(&mut t, progress, "attention vs database", || attention::run(options, &dome))?;
    let lang = timed(&mut t, progress, "Lang et al.", || lang::run(options, &dome))?;
    let deniz = timed(&mut t, progress, "Deniz et al.", || deniz::run(options, &dome))?;
    let robonaut = timed(&mut t, progress, "Robonaut", || robonaut::run(options, &dome))?;
    progress(EXPERIMENTS, EXPERIMENTS, "done");
    let mut report = Report {
        options: options.clone(),
        timings_secs: t,
        spatial,
        temporal,
        task_relevance,
        habituation,
        attention,
        lang,
        deniz,
        robonaut,
        verdicts: Vec::new(),
    };
    report.verdicts = verdict::all(&report);
    Ok(report)
}

/// Writes every plot into `dir`.
///
/// # Errors
/// [`ReportError::Plot`].
pub fn plot_all(report: &Report, dir: &Path) -> Result<(), ReportError> {
    plots::all(report, dir)
}

/// The names of the PNG files [`plot_all`] writes.
pub const PLOTS: [&str; 8] = [
    "spatial_roc.png",
    "temporal_binding.png",
    "task_relevance.png",
    "habituation.png",
    "attention_vs_database.png",
    "lang.png",
    "deniz.png",
    "robonaut.png",
];

/// A point `r_m` metres away at (az, el) degrees, in the SES frame (x forward, y left, z up).
#[must_use]
pub fn position_m(r_m: f64, az_deg: f64, el_deg: f64) -> [f64; 3] {
    let (az, el) = (az_deg.to_radians(), el_deg.to_radians());
    [r_m * el.cos() * az.cos(), r_m * el.cos() * az.sin(), r_m * el.sin()]
}

/// `a - b` wrapped into (-180, 180], degrees.
#[must_use]
pub fn angle_diff_deg(a: f64, b: f64) -> f64 {
    ses_dome::wrap_az_deg(a - b)
}

fn quantise(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}

/// A replayed event stream as another trial of the same presentation would give it: each
/// source moved by up to `offset_deg` and shifted in time by up to `jitter_secs` (every event
/// of a source alike), and, with `sensor_error`, every event's direction redrawn from its
/// sensor's error model around the source's direction: `ses_sim`'s defaults, a bias per
/// source and sensor plus jitter at every event (infrared and sound quantised to 15 deg, hand
/// and arm to 5 deg, visual not at all). A source's direction is that of its first two-dimensional event (else its
/// first event).
pub fn perturb(
    events: &[ReplayEvent],
    rng: &mut StdRng,
    offset_deg: f64,
    jitter_secs: f64,
    sensor_error: bool,
) -> Vec<ReplayEvent> {
    let mut truth: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    for e in events {
        let key = e.source.clone().unwrap_or_default();
        if let Some(el) = e.el {
            truth.entry(key).or_insert((e.az, el));
        }
    }
    for e in events {
        truth.entry(e.source.clone().unwrap_or_default()).or_insert((e.az, 0.0));
    }
    let mut shift: BTreeMap<String, (f64, f64, f64)> = BTreeMap::new();
    for key in truth.keys() {
        let u = |rng: &mut StdRng, w: f64| if w > 0.0 { rng.random_range(-w..w) } else { 0.0 };
        let s = (u(rng, offset_deg), u(rng, offset_deg), u(rng, jitter_secs));
        shift.insert(key.clone(), s);
    }
    // The simulator's default error model (`Detects::noise_defaults`): a bias per source and
    // sensor, drawn at the source's first event, and jitter at every event.
    let mut biases: BTreeMap<(String, String), (f64, f64)> = BTreeMap::new();
    let mut out: Vec<ReplayEvent> = events
        .iter()
        .map(|e| {
            let key = e.source.clone().unwrap_or_default();
            let (az0, el0) = truth.get(&key).copied().unwrap_or((e.az, 0.0));
            let (daz, del, dt) = shift.get(&key).copied().unwrap_or((0.0, 0.0, 0.0));
            let mut e = e.clone();
            e.t = (e.t + dt).max(0.0);
            if sensor_error {
                let (kind, step) = match e.sensor.as_str() {
                    "ir" => (Detects::Motion, 15.0),
                    "sound" => (Detects::Sound, 15.0),
                    "hand" | "arm" => (Detects::Proximity, 5.0),
                    _ => (Detects::Face, 0.0),
                };
                let (jitter, bias_sd) = kind.noise_defaults();
                let draw = |sd: f64, rng: &mut StdRng| Normal::new(0.0, sd).map_or(0.0, |d| d.sample(rng));
                let (bias_az, bias_el) =
                    *biases.entry((key, e.sensor.clone())).or_insert_with(|| (draw(bias_sd, rng), draw(bias_sd, rng)));
                let az = az0 + daz + bias_az + draw(jitter, rng);
                e.az = if step > 0.0 { quantise(az, step) } else { az };
                if e.el.is_some() {
                    let el = el0 + del + bias_el + draw(jitter, rng);
                    e.el = Some((if step > 0.0 { quantise(el, step) } else { el }).clamp(-90.0, 90.0));
                }
            } else {
                e.az += daz;
                e.el = e.el.map(|el| (el + del).clamp(-90.0, 90.0));
            }
            e
        })
        .collect();
    out.sort_by(|a, b| a.t.total_cmp(&b.t));
    out
}
