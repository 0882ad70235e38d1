//! Runs a scenario headlessly, faster than real time: replayed events, task changes and
//! attention scans in time order through one SES, written as the results stream.
//!
//! Time comes from the scenario, never from the OS clock (the wall-clock figure in the
//! summary line is the one exception), so the same scenario and seed give the same stream.

use std::io::Write;
use std::sync::Arc;
use std::time::Instant;

use ses_core::{Binding, Dome, EventId, EventInput, NodeId, Scan, Ses};

use crate::results::{Counts, ResultsWriter};
use crate::scenario::Scenario;
use crate::sim::Simulation;

/// Why a run failed (exit status 1 at the command line).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario's options were refused by the SES.
    #[error("invalid options: {0}")]
    Options(#[from] ses_core::OptionError),
    /// Writing the results stream failed.
    #[error("cannot write the results stream: {0}")]
    Write(#[from] std::io::Error),
    /// The simulated world could not be set up (a robot, a sensor mount, a source).
    #[error("{0}")]
    Setup(String),
    /// An observer (a recorder, say) failed.
    #[error("{0}")]
    Observer(String),
}

/// Hooks for what watches a run besides the results stream: progress bars, recorders, the
/// event recorder of `ses run --record-events`. Every method has a default that does nothing.
pub trait Observer {
    /// Called once before the first step.
    ///
    /// # Errors
    /// A message that stops the run.
    fn start(&mut self, _ses: &Ses) -> Result<(), String> {
        Ok(())
    }
    /// Something the loaders repaired or ignored while setting up the world (also written to
    /// the stream as a `warning` line).
    fn warning(&mut self, _message: &str) {}
    /// An input an SPM (or the replay) posted, accepted or not.
    fn input(&mut self, _t: f64, _input: &EventInput) {}
    /// An event was registered.
    ///
    /// # Errors
    /// A message that stops the run.
    fn event(&mut self, _t: f64, _ses: &Ses, _id: EventId) -> Result<(), String> {
        Ok(())
    }
    /// Events were purged.
    ///
    /// # Errors
    /// A message that stops the run.
    fn purge(&mut self, _t: f64, _ids: &[EventId]) -> Result<(), String> {
        Ok(())
    }
    /// A task changed value.
    ///
    /// # Errors
    /// A message that stops the run.
    fn task(&mut self, _t: f64, _name: &str, _value: f64) -> Result<(), String> {
        Ok(())
    }
    /// The SES just before an attention scan at `t`, with the clock already at `t`: the map
    /// the scan's focus is chosen from (binding effects may change it during the scan).
    fn before_scan(&mut self, _t: f64, _ses: &Ses) {}
    /// An attention scan ran.
    ///
    /// # Errors
    /// A message that stops the run.
    fn scan(&mut self, _t: f64, _ses: &Ses, _scan: &Scan) -> Result<(), String> {
        Ok(())
    }
    /// The simulated world after a scan (robot poses, sensors, sources), when there is one.
    ///
    /// # Errors
    /// A message that stops the run.
    fn world(&mut self, _t: f64, _sim: &Simulation) -> Result<(), String> {
        Ok(())
    }
    /// Simulated time reached `t` of `duration`.
    fn progress(&mut self, _t: f64, _duration: f64) {}
}

/// An observer that observes nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// The scenario's name.
    pub scenario: String,
    /// The seed used.
    pub seed: u64,
    /// Simulated seconds.
    pub sim_secs: f64,
    /// Wall-clock seconds.
    pub wall_clock_secs: f64,
    /// Where the wall-clock time went (physics and SPMs, the SES, observers).
    pub wall: WallShares,
    /// Counts of lines and scans.
    pub counts: Counts,
}

/// Wall-clock seconds by part of the loop (not in the results stream: it is not
/// deterministic).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WallShares {
    /// Physics steps (sources moving, the robot, Rapier), the SPMs' sampling excluded.
    pub physics_secs: f64,
    /// The SPMs' sampling: detection, ray casts, measurement, faults.
    pub spm_secs: f64,
    /// The SES: posting, scans (focus and binding), task changes.
    pub ses_secs: f64,
    /// Observers (a recording, the invariant checker) and writing the results stream.
    pub output_secs: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Task,
    Event,
}

/// Runs `scenario` with `seed`, writing the results stream into `out`.
///
/// # Errors
/// [`RunError`] when the options are refused, the stream cannot be written, or an observer
/// stops the run.
pub fn run(
    scenario: &Scenario,
    seed: u64,
    dome: Option<Arc<Dome>>,
    out: impl Write,
    observer: &mut dyn Observer,
) -> Result<RunSummary, RunError> {
    let wall = Instant::now();
    let mut ses = match dome {
        Some(dome) if dome.frequency() == scenario.ses.frequency => {
            Ses::with_dome(dome, scenario.ses.clone(), scenario.binding.clone())?
        }
        _ => Ses::new(scenario.ses.clone(), scenario.binding.clone())?,
    };
    let mut results = ResultsWriter::new(std::io::BufWriter::new(out));
    let duration = scenario.scenario.duration;
    observer.start(&ses).map_err(RunError::Observer)?;

    // Everything that happens at a given time, in a fixed order: task changes, then events in
    // file order, then the scan.
    let mut actions: Vec<(f64, Kind, usize, usize)> = Vec::new();
    for (i, task) in scenario.tasks.iter().enumerate() {
        let words: Vec<&str> = task.words.iter().map(String::as_str).collect();
        ses.define_task(&task.name, &words);
        if task.value > 0.0 {
            actions.push((0.0, Kind::Task, i, usize::MAX));
        }
        for (j, change) in task.change.iter().enumerate() {
            actions.push((change.at, Kind::Task, i, j));
        }
    }
    for (i, event) in scenario.events.iter().enumerate() {
        actions.push((event.t, Kind::Event, i, 0));
    }
    actions.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)).then(a.3.cmp(&b.3)));

    let scan_hz = scenario.ses.scan_hz;
    let mut scan_index: u64 = 0;
    let mut last_focus: Option<NodeId> = None;
    let mut last_binding: Option<Binding> = None;
    let mut next = actions.iter().peekable();
    let mut last_progress = 0.0;
    let mut sim = if scenario.robot.is_some() || !scenario.sources.is_empty() {
        Some(Simulation::new(scenario, seed).map_err(|e| RunError::Setup(e.to_string()))?)
    } else {
        None
    };
    for warning in sim.as_ref().map_or(&[][..], Simulation::warnings) {
        results.warning(0.0, warning)?;
        observer.warning(warning);
    }
    let step_secs = sim.as_ref().map_or(f64::INFINITY, Simulation::timestep_secs);
    let mut step_index: u64 = 0;
    let mut shares = WallShares::default();
    loop {
        // The next thing to happen, with ties in a fixed order: a physics step, an SPM's
        // input whose latency has passed, a task change, a replayed event, the scan.
        // Dividing indices (rather than adding periods) keeps times exact: 12 / 10 = 1.2.
        let scan_t = scan_index as f64 / scan_hz;
        let step_t = if sim.is_some() { (step_index + 1) as f64 * step_secs } else { f64::INFINITY };
        let release_t = sim.as_ref().and_then(Simulation::next_release).unwrap_or(f64::INFINITY);
        let action_t = next.peek().map_or(f64::INFINITY, |a| a.0);
        let candidates =
            [(step_t, Next::Step), (release_t, Next::Release), (action_t, Next::Action), (scan_t, Next::Scan)];
        let Some(&(t, what)) =
            candidates.iter().filter(|(t, _)| *t <= duration).min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        else {
            break;
        };
        match what {
            Next::Step => {
                let started = Instant::now();
                if let Some(sim) = &mut sim {
                    sim.step(t);
                }
                shares.physics_secs += started.elapsed().as_secs_f64();
                step_index += 1;
            }
            Next::Release => {
                let Some((t, input)) = sim.as_mut().and_then(|s| s.pop_release(t)) else { continue };
                post(&mut ses, &mut results, observer, t, input, &mut shares)?;
            }
            Next::Scan => {
                let started = Instant::now();
                ses.advance(t).map_err(|e| RunError::Observer(format!("scan at {t}: {e}")))?;
                observer.before_scan(t, &ses);
                let scan = ses.scan(t).map_err(|e| RunError::Observer(format!("scan at {t}: {e}")))?;
                shares.ses_secs += started.elapsed().as_secs_f64();
                results.scanned();
                emit_purges(&mut ses, &mut results, observer, t)?;
                let node = scan.focus.as_ref().map(|f| f.node);
                if node != last_focus || (scan_index == 0 && node.is_none()) {
                    results.foa(t, scan.focus.as_ref())?;
                    last_focus = node;
                }
                let binding = scan.binding.clone();
                if binding.as_ref().map(|b| (&b.events, b.node)) != last_binding.as_ref().map(|b| (&b.events, b.node)) {
                    results.binding(t, binding.as_ref())?;
                    last_binding = binding;
                }
                observer.scan(t, &ses, &scan).map_err(RunError::Observer)?;
                if let Some(sim) = &mut sim {
                    sim.on_focus_at(scan.focus.as_ref(), scan.focus.as_ref().and_then(|f| focus_range(&ses, f)));
                    observer.world(t, sim).map_err(RunError::Observer)?;
                }
                if t - last_progress >= 1.0 {
                    observer.progress(t, duration);
                    last_progress = t;
                }
                scan_index += 1;
            }
            Next::Action => {
                let Some(&(t, kind, i, j)) = next.next() else { continue };
                match kind {
                    Kind::Task => {
                        let task = &scenario.tasks[i];
                        let value = if j == usize::MAX { task.value } else { task.change[j].value };
                        match ses.set_task_value(&task.name, value, t) {
                            Ok(()) => {
                                emit_purges(&mut ses, &mut results, observer, t)?;
                                results.task(t, &task.name, value)?;
                                observer.task(t, &task.name, value).map_err(RunError::Observer)?;
                            }
                            Err(e) => results.rejected(t, "task", e.kind(), &e)?,
                        }
                    }
                    Kind::Event => {
                        post(&mut ses, &mut results, observer, t, scenario.events[i].to_input(), &mut shares)?;
                    }
                }
            }
        }
    }
    observer.progress(duration, duration);
    results.robot_recoveries(sim.as_ref().map_or(0, Simulation::robot_recoveries));
    let wall_clock_secs = wall.elapsed().as_secs_f64();
    shares.spm_secs = sim.as_ref().map_or(0.0, Simulation::sensing_secs);
    shares.physics_secs = (shares.physics_secs - shares.spm_secs).max(0.0);
    shares.output_secs = (wall_clock_secs - shares.physics_secs - shares.spm_secs - shares.ses_secs).max(0.0);
    let counts = results.counts();
    let mut out = results.finish(duration, &scenario.scenario.name, seed, wall_clock_secs)?;
    out.flush()?;
    Ok(RunSummary {
        scenario: scenario.scenario.name.clone(),
        seed,
        sim_secs: duration,
        wall_clock_secs,
        wall: shares,
        counts,
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Next {
    Step,
    Release,
    Action,
    Scan,
}

/// The range of a focus: the share-weighted mean range of its contributing events that
/// carry one (`None` when none does).
fn focus_range(ses: &Ses, focus: &ses_core::Focus) -> Option<f64> {
    let (sum, weight) = focus
        .contributors
        .iter()
        .filter_map(|c| ses.event(c.event).and_then(|e| e.range_m).map(|r| (r, c.share)))
        .filter(|(r, w)| r.is_finite() && *r > 0.0 && *w > 0.0)
        .fold((0.0, 0.0), |(s, w), (r, share)| (s + r * share, w + share));
    (weight > 0.0).then(|| sum / weight)
}

/// Posts one input through the same path whatever produced it: replay or simulated SPM.
fn post<W: Write>(
    ses: &mut Ses,
    results: &mut ResultsWriter<W>,
    observer: &mut dyn Observer,
    t: f64,
    input: EventInput,
    shares: &mut WallShares,
) -> Result<(), RunError> {
    observer.input(t, &input);
    let spm = input.spm.clone();
    let started = Instant::now();
    let posted = ses.post(input, t);
    shares.ses_secs += started.elapsed().as_secs_f64();
    match posted {
        Ok(id) => {
            emit_purges(ses, results, observer, t)?;
            if let Some(e) = ses.event(id) {
                results.event(t, e)?;
            }
            observer.event(t, ses, id).map_err(RunError::Observer)?;
        }
        Err(e) => results.rejected(t, &spm, e.kind(), &e)?,
    }
    Ok(())
}

fn emit_purges<W: Write>(
    ses: &mut Ses,
    results: &mut ResultsWriter<W>,
    observer: &mut dyn Observer,
    t: f64,
) -> Result<(), RunError> {
    let purged = ses.take_purged();
    if !purged.is_empty() {
        results.purge(t, &purged)?;
        observer.purge(t, &purged).map_err(RunError::Observer)?;
    }
    Ok(())
}
