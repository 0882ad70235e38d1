//! Experiment 3, task relevance against incidence (seed Table 7).
//!
//! For each of the seed's five rows, two sources at least 15 deg apart are placed at random
//! in front of the simulated ISAC: one task-relevant (its events carry the tag "target",
//! which the task matches), the other making the row's other events. One run collects each
//! source's first event per modality; then the a_TR at which the task-relevant source becomes
//! the focus of attention (the source with the largest share of the winner's salience) is
//! found by bisection over replays of those events.

use std::sync::Arc;

use nalgebra::Point3;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use ses_core::{Dome, OneD, TaskRelevanceForm};
use ses_sim::scenario::{GazePoint, Interval, Scenario, ShapeSpec, SourceSpec, TaskSpec, Wave};
use ses_sim::sim::Simulation;

use super::position_m;
use ses_core::Event;
use ses_sim::scenario::ReplayEvent;

use crate::run_log::{log_run, replay_scenario};
use crate::stats::{Boundary, bisect, mean, sd};
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// What a source in a row is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Thing {
    /// A waving hand: IR only.
    Hand,
    /// A still coloured block: colour only.
    Block,
    /// A door closing: IR and sound.
    Door,
    /// A person: face, IR and sound.
    Person,
    /// A rattle without a colour the robot knows: IR and sound.
    Rattle,
    /// A coloured block in the robot's right hand: colour and hand proximity.
    BlockInHand,
    /// A coloured rattle: colour, IR and sound.
    ColouredRattle,
}

impl Thing {
    /// The modalities (event `sensor`s) it makes.
    #[must_use]
    pub fn sensors(self) -> &'static [&'static str] {
        match self {
            Self::Hand => &["ir"],
            Self::Block => &["visual"],
            Self::Door | Self::Rattle => &["ir", "sound"],
            Self::Person | Self::ColouredRattle => &["visual", "ir", "sound"],
            Self::BlockInHand => &["visual", "hand"],
        }
    }
}

/// A row of Table 7.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RowSpec {
    /// The seed's description of the task-relevant events.
    pub task_relevant: &'static str,
    /// The seed's description of the other events.
    pub other: &'static str,
    /// The task-relevant source.
    pub tr_thing: Thing,
    /// The other source.
    pub other_thing: Thing,
    /// The seed's boundary a_TR.
    pub seed_a_tr: f64,
}

/// The seed's Table 7.
pub const ROWS: [RowSpec; 5] = [
    RowSpec { task_relevant: "IR", other: "Visual", tr_thing: Thing::Hand, other_thing: Thing::Block, seed_a_tr: 1.4 },
    RowSpec {
        task_relevant: "Visual",
        other: "IR, Sound",
        tr_thing: Thing::Block,
        other_thing: Thing::Door,
        seed_a_tr: 1.4,
    },
    RowSpec {
        task_relevant: "Visual (color)",
        other: "Visual (face), IR, Sound",
        tr_thing: Thing::Block,
        other_thing: Thing::Person,
        seed_a_tr: 2.2,
    },
    RowSpec {
        task_relevant: "IR, Sound",
        other: "Visual, Hand",
        tr_thing: Thing::Rattle,
        other_thing: Thing::BlockInHand,
        seed_a_tr: 1.3,
    },
    RowSpec {
        task_relevant: "IR, Sound (right)",
        other: "Visual, IR, Sound (left)",
        tr_thing: Thing::Rattle,
        other_thing: Thing::ColouredRattle,
        seed_a_tr: 1.4,
    },
];

/// Largest a_TR the search tries.
pub const MAX_A_TR: f64 = 20.0;

/// One row's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The row.
    pub spec: RowSpec,
    /// Boundary per trial.
    pub boundaries: Vec<Boundary>,
    /// Mean boundary.
    pub mean: f64,
    /// Standard deviation of the boundary.
    pub sd: f64,
    /// Median boundary.
    pub median: f64,
    /// Trials in which the task-relevant source won with no task at all (boundary 0).
    pub won_without_task: usize,
    /// Trials dropped because a modality detected nothing.
    pub incomplete: usize,
    /// Median boundary with task relevance multiplying the incidence
    /// (`task_relevance = "multiplicative"`), on the same trials.
    pub median_multiplicative: f64,
    /// Its mean.
    pub mean_multiplicative: f64,
    /// Median boundary, additive, with one-dimensional events on the normalised band (the
    /// seed ran Table 7 on a band).
    pub median_normalised_band: f64,
}

/// Experiment 3's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskRelevanceResult {
    /// Table 7.
    pub rows: Vec<Row>,
}

fn source(name: &str, thing: Thing, position: [f64; 3], target: bool, duration: f64) -> SourceSpec {
    let moving = matches!(thing, Thing::Hand | Thing::Door | Thing::Person | Thing::Rattle | Thing::ColouredRattle);
    let sounding = matches!(thing, Thing::Door | Thing::Person | Thing::Rattle | Thing::ColouredRattle);
    let (kind, shape) = match thing {
        Thing::Hand => ("hand", ShapeSpec::Sphere { radius: 0.06 }),
        Thing::Block => ("block", ShapeSpec::Box { size: [0.08, 0.08, 0.08] }),
        Thing::BlockInHand => ("block", ShapeSpec::Box { size: [0.05, 0.05, 0.05] }),
        Thing::Door => ("door", ShapeSpec::Box { size: [0.05, 0.4, 0.6] }),
        Thing::Person => ("person", ShapeSpec::Sphere { radius: 0.12 }),
        Thing::Rattle | Thing::ColouredRattle => ("rattle", ShapeSpec::Cylinder { radius: 0.03, height: 0.15 }),
    };
    SourceSpec {
        name: name.to_owned(),
        kind: kind.to_owned(),
        shape,
        position,
        path: Vec::new(),
        wave: moving.then_some(Wave { amplitude: [0.0, 0.04, 0.03], period: 0.6 }),
        hinge: None,
        solid: false,
        colour: match thing {
            Thing::Block => Some(if target { "green" } else { "blue" }.to_owned()),
            Thing::BlockInHand => Some("red".to_owned()),
            Thing::ColouredRattle => Some("orange".to_owned()),
            _ => None,
        },
        face: (thing == Thing::Person).then(|| "kim".to_owned()),
        sound: if sounding { vec![Interval { from: 0.0, to: duration + 1.0 }] } else { Vec::new() },
        present: None,
        tags: if target { vec!["target".to_owned()] } else { Vec::new() },
    }
}

/// Where an object held in the right hand is, once the scripted reach has settled: just in
/// front of the palm proximity sensor.
fn in_hand_position(base: &Scenario) -> Result<[f64; 3], ReportError> {
    let mut s = base.clone();
    s.sources.clear();
    let mut sim = Simulation::new(&s, 0).map_err(|e| ReportError::Setup(format!("task-relevance.toml: {e}")))?;
    let dt = sim.timestep_secs();
    for k in 1..=(3.0 / dt).ceil() as u64 {
        sim.step(k as f64 * dt).map_err(|e| ReportError::Setup(format!("task-relevance.toml: {e}")))?;
    }
    let palm = sim
        .link_poses()
        .into_iter()
        .find(|(name, _)| name == "r_palm_proximity_link")
        .map(|(_, pose)| pose)
        .ok_or_else(|| ReportError::Setup("isac.urdf has no r_palm_proximity_link".into()))?;
    // In the world, where sources are placed (link poses are in the SES frame).
    let p = sim.world_from_ses() * palm * Point3::new(0.05, 0.0, 0.0);
    Ok([p.x, p.y, p.z])
}

fn az_el_of(p: [f64; 3]) -> (f64, f64) {
    let horizontal = p[0].hypot(p[1]);
    (p[1].atan2(p[0]).to_degrees(), p[2].atan2(horizontal).to_degrees())
}

/// One trial: the events of both sources, or `None` if a modality detected nothing.
fn collect(
    base: &Scenario,
    dome: &Arc<Dome>,
    row: &RowSpec,
    hand_position: [f64; 3],
    seed: u64,
) -> Result<Option<Vec<Event>>, ReportError> {
    let mut rng = StdRng::seed_from_u64(seed);
    let has_face = row.other_thing == Thing::Person;
    let duration = if has_face { 11.0 } else { 4.5 };
    let r_tr = rng.random_range(1.0..1.8);
    let r_other = rng.random_range(1.0..1.8);
    let el_tr = rng.random_range(-5.0..5.0);
    let el_other = rng.random_range(-5.0..5.0);
    let sep = rng.random_range(15.0..40.0);
    let (az_tr, az_other) = if row.other_thing == Thing::ColouredRattle {
        // Row 5: task-relevant on the right, the other on the left.
        let az_tr = rng.random_range(-60.0..(-5.0));
        (az_tr, az_tr + sep)
    } else {
        let az_tr = rng.random_range(-50.0..50.0);
        let sign = if az_tr + sep > 70.0 {
            -1.0
        } else if az_tr - sep < -70.0 || rng.random_bool(0.5) {
            1.0
        } else {
            -1.0
        };
        (az_tr, az_tr + sign * sep)
    };
    let tr_position = position_m(r_tr, az_tr, el_tr);
    let other_position =
        if row.other_thing == Thing::BlockInHand { hand_position } else { position_m(r_other, az_other, el_other) };
    let mut s = base.clone();
    s.scenario.duration = duration;
    s.tasks.clear();
    s.sources = vec![
        source("task-relevant", row.tr_thing, tr_position, true, duration),
        source("other", row.other_thing, other_position, false, duration),
    ];
    // The cameras look at what there is to see.
    let visual: Vec<(f64, f64)> = [(row.tr_thing, tr_position), (row.other_thing, other_position)]
        .iter()
        .filter(|(thing, _)| thing.sensors().contains(&"visual"))
        .map(|(_, p)| az_el_of(*p))
        .collect();
    let aim = if visual.is_empty() {
        (0.0, 0.0)
    } else {
        (mean(&visual.iter().map(|v| v.0).collect::<Vec<_>>()), mean(&visual.iter().map(|v| v.1).collect::<Vec<_>>()))
    };
    if let Some(robot) = &mut s.robot {
        robot.head.script = vec![GazePoint { at: 0.0, az: aim.0, el: aim.1 }];
    }
    let rec = log_run(&s, seed, dome)?;
    let mut events = Vec::new();
    for (name, thing) in [("task-relevant", row.tr_thing), ("other", row.other_thing)] {
        for sensor in thing.sensors() {
            match rec.events.iter().find(|e| e.sensor == *sensor && e.source.as_deref() == Some(name)) {
                Some(e) => events.push(e.clone()),
                None => return Ok(None),
            }
        }
    }
    Ok(Some(events))
}

/// Whether the task-relevant source is the focus after all events, with the task at `a_tr`.
fn wins(
    base: &Scenario,
    dome: &Arc<Dome>,
    events: &[Event],
    a_tr: f64,
    seed: u64,
    (form, one_d): (TaskRelevanceForm, Option<OneD>),
) -> Result<bool, ReportError> {
    let mut replay: Vec<_> = events.iter().map(ReplayEvent::from_event).collect();
    replay.sort_by(|a, b| a.t.total_cmp(&b.t));
    let task =
        TaskSpec { name: "look at the target".into(), words: vec!["target".into()], value: a_tr, change: Vec::new() };
    let mut s = replay_scenario(base, "task-relevance-replay", replay, vec![task], 0.0);
    s.ses.task_relevance = form;
    if let Some(one_d) = one_d {
        s.ses.one_d = one_d;
    }
    let rec = log_run(&s, seed, dome)?;
    Ok(rec.last_scan().and_then(|scan| scan.focus.as_ref()).and_then(|f| rec.focus_source(f)) == Some("task-relevant"))
}

/// Runs experiment 3.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<TaskRelevanceResult, ReportError> {
    let base = load_scenario("task-relevance.toml")?;
    let hand_position = in_hand_position(&base)?;
    let n = options.trials.task_relevance;
    let outcomes = par_map(ROWS.len() * n, options.jobs, |i| {
        let row = &ROWS[i / n];
        let seed = trial_seed(options.seed, "task-relevance", i);
        let Some(events) = collect(&base, dome, row, hand_position, seed)? else { return Ok(None) };
        let boundary = |how: (TaskRelevanceForm, Option<OneD>)| {
            bisect(super::robonaut::lower_end(how.0), MAX_A_TR, 0.005, |a| wins(&base, dome, &events, a, seed, how))
        };
        Ok(Some((
            boundary((TaskRelevanceForm::Additive, None))?,
            boundary((TaskRelevanceForm::Multiplicative, None))?,
            boundary((TaskRelevanceForm::Additive, Some(OneD::NormalisedBand)))?,
        )))
    })?;
    let rows = ROWS
        .iter()
        .enumerate()
        .map(|(r, spec)| {
            let chunk = &outcomes[r * n..(r + 1) * n];
            let boundaries: Vec<Boundary> = chunk.iter().flatten().map(|b| b.0).collect();
            let mut values: Vec<f64> = boundaries.iter().map(Boundary::value).collect();
            values.sort_by(f64::total_cmp);
            let median = if values.is_empty() { f64::NAN } else { values[values.len() / 2] };
            let mut multiplicative: Vec<f64> = chunk.iter().flatten().map(|b| b.1.value()).collect();
            multiplicative.sort_by(f64::total_cmp);
            let mut band: Vec<f64> = chunk.iter().flatten().map(|b| b.2.value()).collect();
            band.sort_by(f64::total_cmp);
            Row {
                spec: *spec,
                median_multiplicative: if multiplicative.is_empty() {
                    f64::NAN
                } else {
                    multiplicative[multiplicative.len() / 2]
                },
                mean_multiplicative: mean(&multiplicative),
                median_normalised_band: if band.is_empty() { f64::NAN } else { band[band.len() / 2] },
                mean: mean(&values),
                sd: sd(&values),
                median,
                won_without_task: boundaries.iter().filter(|b| matches!(b, Boundary::AtOrBelow(_))).count(),
                incomplete: chunk.iter().filter(|o| o.is_none()).count(),
                boundaries,
            }
        })
        .collect();
    Ok(TaskRelevanceResult { rows })
}
