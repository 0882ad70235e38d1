//! Experiment 1, spatial binding (seed Table 5, Fig. 10-12).
//!
//! Group A: one rattle makes an IR, a sound and a colour event; group B: three presentations
//! 15-30 deg apart make one each. Each trial runs the simulated ISAC once to collect the
//! events (first of each modality), then registers the three in a fresh SES for max_edges 1,
//! 2 and 3 and binds every event that reaches the winning node (temporal binding off), as the
//! seed did with its recorded events. The seed's probabilistic baseline (eq 5.1-5.2) is
//! evaluated on the same trials and drawn as an ROC curve with our points on it.

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use ses_core::{Dome, OneD};
use ses_sim::scenario::{GazePoint, Scenario};

use super::{angle_diff_deg, position_m};
use ses_core::Event;
use ses_sim::scenario::ReplayEvent;

use crate::run_log::{log_run, replay_scenario};
use crate::stats::{Rate, mean, normal_cdf, sd};
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// Column order of Table 5: (IR, vision), (sound, vision), (IR, sound, vision).
pub const PAIRS: [&str; 3] = ["IR + vision", "sound + vision", "IR + sound + vision"];
/// The seed's Table 5, group A (hits, %), rows max_edges 1..3.
pub const SEED_HITS: [[f64; 3]; 3] = [[75.0, 62.5, 37.5], [100.0, 93.75, 93.75], [100.0, 100.0, 100.0]];
/// The seed's Table 5, group B (false alarms, %).
pub const SEED_FALSE_ALARMS: [[f64; 3]; 3] = [[6.25, 12.5, 18.75], [31.25, 25.0, 50.0], [25.0, 12.5, 37.5]];
/// How one-dimensional events are spread: the horizon (what the seed switched to, and our
/// main table), the band (the seed's first design) and the band normalised to peak 1.
pub const MODES: [OneD; 3] = [OneD::Horizon, OneD::Band, OneD::NormalisedBand];
/// The seed's measured IR error magnitude, mean and sd, degrees.
pub const SEED_IR_ERROR: (f64, f64) = (6.658, 3.996);
/// The seed's measured sound error magnitude, mean and sd, degrees.
pub const SEED_SOUND_ERROR: (f64, f64) = (7.894, 4.63);

/// One trial's three events, as offsets from the visual event, and what each max_edges bound.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    /// 'A' (one source) or 'B' (three).
    pub group: char,
    /// IR azimuth minus visual azimuth, degrees.
    pub ir_offset_deg: f64,
    /// Sound azimuth minus visual azimuth, degrees.
    pub sound_offset_deg: f64,
    /// `bound[mode][m - 1][c]`: whether column `c` of [`PAIRS`] was bound at max_edges `m`,
    /// with one-dimensional events spread as [`MODES`]`[mode]`.
    pub bound: [[[bool; 3]; 3]; 3],
}

/// One row of Table 5.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// max_edges.
    pub max_edges: u32,
    /// Group A hit rates per column, all trials.
    pub hits: [Rate; 3],
    /// Group A hit rates, only trials whose IR and sound events lay within their 15 deg
    /// resolution of the visual one (the seed's selection of its group A).
    pub hits_within_resolution: [Rate; 3],
    /// Group B false-alarm rates per column.
    pub false_alarms: [Rate; 3],
    /// The baseline's hit rate at our false-alarm rate, per column (ROC interpolation).
    pub baseline_hit_at_our_false_alarm: [f64; 3],
}

/// Experiment 1's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialResult {
    /// Group A trials with all three events.
    pub trials_a: usize,
    /// Group B trials with all three events.
    pub trials_b: usize,
    /// Trials dropped because a modality detected nothing.
    pub incomplete: usize,
    /// Table 5, max_edges 1..3, one-dimensional events on the horizon.
    pub rows: Vec<Row>,
    /// The same with one-dimensional events spread along the elevation band.
    pub rows_band: Vec<Row>,
    /// Table 5 with the band normalised to peak 1 (`one_d = "normalised_band"`).
    pub rows_normalised_band: Vec<Row>,
    /// Our IR error magnitude against the visual event, mean and sd, degrees (group A).
    pub ir_error: (f64, f64),
    /// Our sound error magnitude, mean and sd, degrees (group A).
    pub sound_error: (f64, f64),
    /// Baseline ROC per column: (e deg, false-alarm probability, hit probability).
    pub roc: Vec<Vec<(f64, f64, f64)>>,
    /// Area under each baseline ROC curve.
    pub roc_auc: [f64; 3],
    /// Every trial.
    pub trials: Vec<Trial>,
}

struct Collected {
    ir: Event,
    sound: Event,
    visual: Event,
}

fn first(events: &[Event], sensor: &str, source: Option<&str>) -> Option<Event> {
    events.iter().find(|e| e.sensor == sensor && source.is_none_or(|s| e.source.as_deref() == Some(s))).cloned()
}

fn aim_head(s: &mut Scenario, az_deg: f64, el_deg: f64) {
    if let Some(robot) = &mut s.robot {
        robot.head.script = vec![GazePoint { at: 0.0, az: az_deg, el: el_deg }];
    }
}

/// Group A: the rattle somewhere in front of ISAC.
fn collect_a(base: &Scenario, dome: &Arc<Dome>, seed: u64) -> Result<Option<Collected>, ReportError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let az = rng.random_range(-60.0..60.0);
    let el = rng.random_range(-5.0..5.0);
    let r = rng.random_range(0.9..1.6);
    let mut s = base.clone();
    for source in &mut s.sources {
        source.position = position_m(r, az, el);
    }
    aim_head(&mut s, az, el);
    let rec = log_run(&s, seed, dome)?;
    Ok(match (first(&rec.events, "ir", None), first(&rec.events, "sound", None), first(&rec.events, "visual", None)) {
        (Some(ir), Some(sound), Some(visual)) => Some(Collected { ir, sound, visual }),
        _ => None,
    })
}

/// Group B: three presentations 15-30 deg apart pairwise (great-circle, between their true
/// directions), one event each. Three points pairwise 15-30 deg apart cannot all lie on one
/// azimuth line (one distance would be the sum of the others), so they spread in elevation
/// too (within 15 deg of the colour one, inside the IR modules' field of view); the IR and
/// sound modules report azimuth only.
fn collect_b(base: &Scenario, dome: &Arc<Dome>, seed: u64) -> Result<Option<Collected>, ReportError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let colour_az = rng.random_range(-45.0..45.0);
    let colour_el = rng.random_range(-5.0..5.0);
    let apart = |a: (f64, f64), b: (f64, f64)| {
        let (u, v) = (ses_dome::unit_from_az_el(a.0, a.1), ses_dome::unit_from_az_el(b.0, b.1));
        u.dot(&v).clamp(-1.0, 1.0).acos().to_degrees()
    };
    let ok = |d: f64| (15.0..=30.0).contains(&d);
    let near =
        |rng: &mut StdRng| (colour_az + rng.random_range(-30.0..30.0), colour_el + rng.random_range(-15.0..15.0));
    let colour = (colour_az, colour_el);
    let (mut ir, mut sound) = (near(&mut rng), near(&mut rng));
    for _ in 0..10_000 {
        if ok(apart(ir, colour)) && ok(apart(sound, colour)) && ok(apart(ir, sound)) {
            break;
        }
        (ir, sound) = (near(&mut rng), near(&mut rng));
    }
    let r = rng.random_range(0.9..1.6);
    let directions = [ir, sound, colour];
    let mut s = base.clone();
    let names = ["rattle ir", "rattle sound", "rattle colour"];
    for (k, name) in names.iter().enumerate() {
        let (az, el) = directions[k];
        let source = s
            .sources
            .iter_mut()
            .find(|src| src.name == *name)
            .ok_or_else(|| ReportError::Setup(format!("spatial-binding-b.toml has no source `{name}`")))?;
        source.position = position_m(r, az, el);
    }
    aim_head(&mut s, colour_az, colour_el);
    let rec = log_run(&s, seed, dome)?;
    Ok(
        match (
            first(&rec.events, "ir", Some("rattle ir")),
            first(&rec.events, "sound", Some("rattle sound")),
            first(&rec.events, "visual", Some("rattle colour")),
        ) {
            (Some(ir), Some(sound), Some(visual)) => Some(Collected { ir, sound, visual }),
            _ => None,
        },
    )
}

/// Registers the three events with max_edges 1..3 and reads what the winner bound.
fn bind(
    base: &Scenario,
    dome: &Arc<Dome>,
    c: &Collected,
    seed: u64,
    one_d: OneD,
) -> Result<[[bool; 3]; 3], ReportError> {
    let mut out = [[false; 3]; 3];
    for (m, row) in out.iter_mut().enumerate() {
        let events =
            vec![ReplayEvent::from_event(&c.ir), ReplayEvent::from_event(&c.sound), ReplayEvent::from_event(&c.visual)];
        let mut s = replay_scenario(base, "spatial-binding-replay", events, Vec::new(), 0.0);
        s.ses.max_edges = m as u32 + 1;
        s.ses.one_d = one_d;
        let rec = log_run(&s, seed, dome)?;
        let bound: Vec<&str> = rec
            .last_scan()
            .map(|scan| scan.binding.iter().filter_map(|&id| rec.event(id).map(|e| e.sensor.as_str())).collect())
            .unwrap_or_default();
        let (ir, sound, visual) = (bound.contains(&"ir"), bound.contains(&"sound"), bound.contains(&"visual"));
        *row = [ir && visual, sound && visual, ir && sound && visual];
    }
    Ok(out)
}

/// Eq 5.1-5.2 for one sensor: the probability that its event actually lay within `e_deg` of
/// the visual event, given the detected offset `d_deg`. The seed models the error as normal
/// with the measured mean and sd of its magnitude; the error's sign is unknown, so both signs
/// are taken with probability 1/2.
#[must_use]
pub fn within_probability(d_deg: f64, e_deg: f64, error: (f64, f64)) -> f64 {
    let (mu, sigma) = error;
    let band = |lo: f64, hi: f64| normal_cdf((hi - mu) / sigma) - normal_cdf((lo - mu) / sigma);
    // Actual offset d - r (error r added to the truth) or d + r.
    0.5 * (band(d_deg - e_deg, d_deg + e_deg) + band(-e_deg - d_deg, e_deg - d_deg))
}

/// The baseline's hit rate at false-alarm rate `x`, by linear interpolation along the curve.
fn hit_at(curve: &[(f64, f64, f64)], x: f64) -> f64 {
    for w in curve.windows(2) {
        let (a, b) = (w[0], w[1]);
        if (a.1 <= x && x <= b.1) || (b.1 <= x && x <= a.1) {
            let span = b.1 - a.1;
            let u = if span.abs() < 1e-12 { 0.0 } else { (x - a.1) / span };
            return a.2 + u * (b.2 - a.2);
        }
    }
    curve.last().map_or(0.0, |c| c.2)
}

/// Runs experiment 1.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<SpatialResult, ReportError> {
    let base_a = load_scenario("spatial-binding-a.toml")?;
    let base_b = load_scenario("spatial-binding-b.toml")?;
    let n = options.trials.spatial;
    let outcomes = par_map(2 * n, options.jobs, |i| {
        let group = if i < n { 'A' } else { 'B' };
        let seed = trial_seed(options.seed, if group == 'A' { "spatial-a" } else { "spatial-b" }, i % n);
        let collected = if group == 'A' { collect_a(&base_a, dome, seed)? } else { collect_b(&base_b, dome, seed)? };
        let Some(c) = collected else { return Ok(None) };
        let bound = [
            bind(&base_a, dome, &c, seed, MODES[0])?,
            bind(&base_a, dome, &c, seed, MODES[1])?,
            bind(&base_a, dome, &c, seed, MODES[2])?,
        ];
        Ok(Some(Trial {
            group,
            ir_offset_deg: angle_diff_deg(c.ir.az_deg, c.visual.az_deg),
            sound_offset_deg: angle_diff_deg(c.sound.az_deg, c.visual.az_deg),
            bound,
        }))
    })?;
    let incomplete = outcomes.iter().filter(|o| o.is_none()).count();
    let trials: Vec<Trial> = outcomes.into_iter().flatten().collect();
    let a: Vec<&Trial> = trials.iter().filter(|t| t.group == 'A').collect();
    let b: Vec<&Trial> = trials.iter().filter(|t| t.group == 'B').collect();

    let ir_mag: Vec<f64> = a.iter().map(|t| t.ir_offset_deg.abs()).collect();
    let sound_mag: Vec<f64> = a.iter().map(|t| t.sound_offset_deg.abs()).collect();
    let ir_error = (mean(&ir_mag), sd(&ir_mag));
    let sound_error = (mean(&sound_mag), sd(&sound_mag));

    // The baseline with the error statistics measured on our own group A, as the seed took
    // its from its own data.
    let p = |t: &Trial, c: usize, e: f64| -> f64 {
        let ir = within_probability(t.ir_offset_deg, e, ir_error);
        let sound = within_probability(t.sound_offset_deg, e, sound_error);
        match c {
            0 => ir,
            1 => sound,
            _ => ir * sound,
        }
    };
    let mut roc = Vec::new();
    let mut roc_auc = [0.0; 3];
    for (c, auc) in roc_auc.iter_mut().enumerate() {
        let mut curve: Vec<(f64, f64, f64)> = Vec::new();
        for k in 0..=248 {
            let e = f64::from(k) * 0.25;
            let hit = a.iter().map(|t| p(t, c, e)).sum::<f64>() / a.len().max(1) as f64;
            let fa = b.iter().map(|t| p(t, c, e)).sum::<f64>() / b.len().max(1) as f64;
            curve.push((e, fa, hit));
        }
        // Close the curve at (0, 0) and (1, 1) for the area.
        let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
        pts.extend(curve.iter().map(|c| (c.1, c.2)));
        pts.push((1.0, 1.0));
        *auc = pts.windows(2).map(|w| (w[1].0 - w[0].0) * (w[1].1 + w[0].1) / 2.0).sum();
        roc.push(curve);
    }

    let within = |t: &&&Trial| t.ir_offset_deg.abs() <= 15.0 && t.sound_offset_deg.abs() <= 15.0;
    let table = |mode: usize| -> Vec<Row> {
        (0..3)
            .map(|m| {
                let hits = [0, 1, 2].map(|c| Rate::of(a.iter().map(|t| t.bound[mode][m][c])));
                let hits_within_resolution =
                    [0, 1, 2].map(|c| Rate::of(a.iter().filter(within).map(|t| t.bound[mode][m][c])));
                let false_alarms = [0, 1, 2].map(|c| Rate::of(b.iter().map(|t| t.bound[mode][m][c])));
                let baseline_hit_at_our_false_alarm = [0, 1, 2].map(|c| hit_at(&roc[c], false_alarms[c].p));
                Row {
                    max_edges: m as u32 + 1,
                    hits,
                    hits_within_resolution,
                    false_alarms,
                    baseline_hit_at_our_false_alarm,
                }
            })
            .collect()
    };
    let rows = table(0);
    let rows_band = table(1);
    let rows_normalised_band = table(2);
    Ok(SpatialResult {
        trials_a: a.len(),
        trials_b: b.len(),
        incomplete,
        rows,
        rows_band,
        rows_normalised_band,
        ir_error,
        sound_error,
        roc,
        roc_auc,
        trials: trials.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_baseline_probability_grows_with_the_range_and_falls_with_the_offset() {
        let err = SEED_IR_ERROR;
        assert!(within_probability(0.0, 0.0, err) < 1e-12);
        assert!(within_probability(0.0, 62.0, err) > 0.999_999);
        let near = within_probability(2.0, 10.0, err);
        let far = within_probability(25.0, 10.0, err);
        assert!(near > far, "{near} {far}");
        // Symmetric in the sign of the offset.
        assert!((within_probability(7.0, 5.0, err) - within_probability(-7.0, 5.0, err)).abs() < 1e-12);
    }

    #[test]
    fn interpolation_along_the_curve() {
        let curve = [(0.0, 0.0, 0.0), (1.0, 0.5, 0.9), (2.0, 1.0, 1.0)];
        assert!((hit_at(&curve, 0.25) - 0.45).abs() < 1e-12);
        assert!((hit_at(&curve, 0.75) - 0.95).abs() < 1e-12);
    }
}
