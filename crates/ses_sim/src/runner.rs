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
use crate::sim::{SimError, Simulation};

/// Why a run failed (exit status 1 at the command line). Each variant keeps its cause as
/// its `source`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The scenario's options were refused by the SES.
    #[error("invalid options: {0}")]
    Options(#[from] ses_core::OptionError),
    /// Writing the results stream failed.
    #[error("cannot write the results stream: {0}")]
    Write(#[from] std::io::Error),
    /// The simulated world could not be set up (a robot, a sensor mount, a source).
    #[error("{0}")]
    Setup(#[from] SimError),
    /// The simulated world refused a step (a source's object could not be moved).
    #[error("{0}")]
    Step(#[source] Box<SimError>),
    /// The SES refused a scan (a time out of order: a defect of the run loop).
    #[error("scan at {t} s: {source}")]
    Scan {
        /// The scan's time, seconds.
        t: f64,
        /// What the SES said.
        #[source]
        source: ses_core::UsageError,
    },
    /// An observer (a recorder, say) failed.
    #[error("{0}")]
    Observer(#[from] ObserverError),
}

/// Why an [`Observer`] stopped a run: a message, or the error it came from.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ObserverError(Box<dyn std::error::Error + Send + Sync>);

impl ObserverError {
    /// An observer error caused by `error`.
    pub fn new(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self(Box::new(error))
    }
}

impl From<String> for ObserverError {
    fn from(message: String) -> Self {
        Self(message.into())
    }
}

impl From<&str> for ObserverError {
    fn from(message: &str) -> Self {
        Self(message.into())
    }
}

/// Hooks for what watches a run besides the results stream: progress bars, recorders, the
/// event recorder of `ses run --record-events`. Every method has a default that does nothing.
pub trait Observer {
    /// Called once before the first step.
    ///
    /// # Errors
    /// A message that stops the run.
    fn start(&mut self, _ses: &Ses) -> Result<(), ObserverError> {
        Ok(())
    }
    /// Something the loaders repaired or ignored while setting up the world (also written to
    /// the stream as a `warning` line).
    fn warning(&mut self, _message: &str) {}
    /// An input an SPM (or the replay) posted, accepted or not.
    fn input(&mut self, _t: f64, _input: &EventInput) {}
    /// An input was refused: what `spm` (or `"task"`, for a task change) sent, the kind of
    /// refusal and why (also written to the stream as a `rejected` line).
    fn rejected(&mut self, _t: f64, _spm: &str, _kind: &'static str, _reason: &str) {}
    /// An event was registered.
    ///
    /// # Errors
    /// A message that stops the run.
    fn event(&mut self, _t: f64, _ses: &Ses, _id: EventId) -> Result<(), ObserverError> {
        Ok(())
    }
    /// Events were purged.
    ///
    /// # Errors
    /// A message that stops the run.
    fn purge(&mut self, _t: f64, _ids: &[EventId]) -> Result<(), ObserverError> {
        Ok(())
    }
    /// A task changed value (`ses` as the change left it).
    ///
    /// # Errors
    /// A message that stops the run.
    fn task(&mut self, _t: f64, _ses: &Ses, _name: &str, _value: f64) -> Result<(), ObserverError> {
        Ok(())
    }
    /// The SES just before an attention scan at `t`, with the clock already at `t`: the map
    /// the scan's focus is chosen from (binding effects may change it during the scan).
    fn before_scan(&mut self, _t: f64, _ses: &Ses) {}
    /// An attention scan ran.
    ///
    /// # Errors
    /// A message that stops the run.
    fn scan(&mut self, _t: f64, _ses: &Ses, _scan: &Scan) -> Result<(), ObserverError> {
        Ok(())
    }
    /// The winning node changed (the stream's `foa` line): the new focus, `None` when nothing
    /// is salient.
    ///
    /// # Errors
    /// A message that stops the run.
    fn focus_changed(&mut self, _t: f64, _focus: Option<&ses_core::Focus>) -> Result<(), ObserverError> {
        Ok(())
    }
    /// The bound group at the focus changed (the stream's `binding` line): the new group,
    /// `None` when nothing is bound any more.
    ///
    /// # Errors
    /// A message that stops the run.
    fn binding_changed(&mut self, _t: f64, _binding: Option<&Binding>) -> Result<(), ObserverError> {
        Ok(())
    }
    /// The simulated world after a scan (robot poses, sensors, sources), when there is one.
    ///
    /// # Errors
    /// A message that stops the run.
    fn world(&mut self, _t: f64, _sim: &Simulation) -> Result<(), ObserverError> {
        Ok(())
    }
    /// Simulated time reached `t` of `duration`.
    fn progress(&mut self, _t: f64, _duration: f64) {}
    /// Makes what was observed so far durable (a database journal commits): a live
    /// service calls it before it publishes.
    ///
    /// # Errors
    /// A message that stops the run.
    fn sync(&mut self) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Two observers, each told everything, the first first.
pub struct Pair<'a> {
    /// Told first.
    pub first: &'a mut dyn Observer,
    /// Told second.
    pub second: &'a mut dyn Observer,
}

impl Observer for Pair<'_> {
    fn start(&mut self, ses: &Ses) -> Result<(), ObserverError> {
        self.first.start(ses)?;
        self.second.start(ses)
    }
    fn warning(&mut self, message: &str) {
        self.first.warning(message);
        self.second.warning(message);
    }
    fn input(&mut self, t: f64, input: &EventInput) {
        self.first.input(t, input);
        self.second.input(t, input);
    }
    fn rejected(&mut self, t: f64, spm: &str, kind: &'static str, reason: &str) {
        self.first.rejected(t, spm, kind, reason);
        self.second.rejected(t, spm, kind, reason);
    }
    fn event(&mut self, t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        self.first.event(t, ses, id)?;
        self.second.event(t, ses, id)
    }
    fn purge(&mut self, t: f64, ids: &[EventId]) -> Result<(), ObserverError> {
        self.first.purge(t, ids)?;
        self.second.purge(t, ids)
    }
    fn task(&mut self, t: f64, ses: &Ses, name: &str, value: f64) -> Result<(), ObserverError> {
        self.first.task(t, ses, name, value)?;
        self.second.task(t, ses, name, value)
    }
    fn before_scan(&mut self, t: f64, ses: &Ses) {
        self.first.before_scan(t, ses);
        self.second.before_scan(t, ses);
    }
    fn scan(&mut self, t: f64, ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        self.first.scan(t, ses, scan)?;
        self.second.scan(t, ses, scan)
    }
    fn focus_changed(&mut self, t: f64, focus: Option<&ses_core::Focus>) -> Result<(), ObserverError> {
        self.first.focus_changed(t, focus)?;
        self.second.focus_changed(t, focus)
    }
    fn binding_changed(&mut self, t: f64, binding: Option<&Binding>) -> Result<(), ObserverError> {
        self.first.binding_changed(t, binding)?;
        self.second.binding_changed(t, binding)
    }
    fn world(&mut self, t: f64, sim: &Simulation) -> Result<(), ObserverError> {
        self.first.world(t, sim)?;
        self.second.world(t, sim)
    }
    fn progress(&mut self, t: f64, duration: f64) {
        self.first.progress(t, duration);
        self.second.progress(t, duration);
    }
    fn sync(&mut self) -> Result<(), ObserverError> {
        self.first.sync()?;
        self.second.sync()
    }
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

/// Something scheduled by the scenario besides physics and scans.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Action {
    /// Task `task` of the scenario takes `value`.
    Task {
        /// Index into the scenario's tasks.
        task: usize,
        /// The value it takes.
        value: f64,
    },
    /// Replayed event `index` of the scenario.
    Event {
        /// Index into the scenario's events.
        index: usize,
    },
}

/// An action at its time, with the key that orders actions at equal times: task changes
/// before replayed events, tasks in file order, a task's changes in file order and its
/// initial value after them, events in file order.
#[derive(Debug, Clone, Copy)]
struct Scheduled {
    t: f64,
    order: (u8, usize, usize),
    action: Action,
}

/// Runs `scenario` with `seed`, writing the results stream into `out`: [`Run::new`], then
/// [`Run::finish`].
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
    Run::new(scenario, seed, dome, out, observer)?.finish(observer).map(|(summary, _)| summary)
}

/// A run that can be stepped: the simulation, the SES and the results stream advance to a
/// time of the caller's choosing ([`Run::step_until`]), and in between the caller can read
/// them and act (post its own events, change a task) through the same paths the scenario's
/// inputs take. Stepping to the end in any number of steps writes the same stream as
/// [`run`], bit for bit, when the caller only reads.
///
/// # Example
/// ```
/// use std::path::Path;
/// use ses_sim::runner::{NoObserver, Run};
/// use ses_sim::scenario::Scenario;
///
/// let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/two-events.toml");
/// let scenario = Scenario::load(&path)?;
/// let mut run = Run::new(&scenario, 1, None, Vec::new(), &mut NoObserver)?;
/// run.step_until(1.5, &mut NoObserver)?;
/// assert_eq!(run.ses().live_count(), 2);
/// let (summary, stream) = run.finish(&mut NoObserver)?;
/// assert_eq!(summary.counts.events, 2);
/// assert!(String::from_utf8(stream)?.ends_with("}\n"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Run<W: Write> {
    scenario: Scenario,
    seed: u64,
    ses: Ses,
    results: ResultsWriter<std::io::BufWriter<W>>,
    actions: Vec<Scheduled>,
    next_action: usize,
    sim: Option<Simulation>,
    step_secs: f64,
    step_index: u64,
    scan_index: u64,
    last_focus: Option<NodeId>,
    last_binding: Option<Binding>,
    last_progress: f64,
    /// The time stepped to.
    now: f64,
    /// The time the run's schedule starts at (0, or a live service's start on the system
    /// clock): scans, task changes and the duration count from it.
    origin: f64,
    shares: WallShares,
    started: Instant,
}

impl<W: Write> std::fmt::Debug for Run<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Run")
            .field("scenario", &self.scenario.scenario.name)
            .field("seed", &self.seed)
            .field("now", &self.now)
            .finish_non_exhaustive()
    }
}

impl<W: Write> Run<W> {
    /// Sets the run up at t = 0: the SES (on `dome` when it has the scenario's frequency),
    /// the tasks, the simulated world if the scenario has one (its repair warnings written
    /// to the stream), and the schedule.
    ///
    /// # Errors
    /// Options the SES refuses, a world that cannot be built, a stream that cannot be
    /// written, an observer that refuses to start.
    pub fn new(
        scenario: &Scenario,
        seed: u64,
        dome: Option<Arc<Dome>>,
        out: W,
        observer: &mut dyn Observer,
    ) -> Result<Self, RunError> {
        let started = Instant::now();
        let mut ses = match dome {
            Some(dome) if dome.frequency() == scenario.ses.frequency => {
                Ses::with_dome(dome, scenario.ses.clone(), scenario.binding.clone())?
            }
            _ => Ses::new(scenario.ses.clone(), scenario.binding.clone())?,
        };
        let mut results = ResultsWriter::new(std::io::BufWriter::new(out));
        let mut actions = Vec::new();
        for (i, task) in scenario.tasks.iter().enumerate() {
            let words: Vec<&str> = task.words.iter().map(String::as_str).collect();
            ses.define_task(&task.name, &words);
            // The initial value first, then the changes in the file's order: a change at
            // t = 0 overrides the initial value, as it says.
            if task.value > 0.0 {
                let action = Action::Task { task: i, value: task.value };
                actions.push(Scheduled { t: 0.0, order: (0, i, 0), action });
            }
            for (j, change) in task.change.iter().enumerate() {
                let action = Action::Task { task: i, value: change.value };
                actions.push(Scheduled { t: change.at, order: (0, i, j + 1), action });
            }
        }
        for (i, event) in scenario.events.iter().enumerate() {
            actions.push(Scheduled { t: event.t, order: (1, i, 0), action: Action::Event { index: i } });
        }
        actions.sort_by(|a, b| a.t.total_cmp(&b.t).then(a.order.cmp(&b.order)));
        // Started with the tasks defined (not yet current: their values come as actions).
        observer.start(&ses).map_err(RunError::Observer)?;
        let sim = if scenario.robot.is_some() || !scenario.sources.is_empty() {
            Some(Simulation::new(scenario, seed)?)
        } else {
            None
        };
        for warning in sim.as_ref().map_or(&[][..], Simulation::warnings) {
            results.warning(0.0, warning)?;
            observer.warning(warning);
        }
        let step_secs = sim.as_ref().map_or(f64::INFINITY, Simulation::timestep_secs);
        Ok(Self {
            scenario: scenario.clone(),
            seed,
            ses,
            results,
            actions,
            next_action: 0,
            sim,
            step_secs,
            step_index: 0,
            scan_index: 0,
            last_focus: None,
            last_binding: None,
            last_progress: 0.0,
            now: 0.0,
            origin: 0.0,
            shares: WallShares::default(),
            started,
        })
    }

    /// The time the run has been stepped to, seconds.
    #[must_use]
    pub fn now(&self) -> f64 {
        self.now
    }

    /// The scenario's duration, seconds.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.scenario.scenario.duration
    }

    /// The SES, as the run has left it.
    #[must_use]
    pub fn ses(&self) -> &Ses {
        &self.ses
    }

    /// The simulated world, when the scenario has one.
    #[must_use]
    pub fn simulation(&self) -> Option<&Simulation> {
        self.sim.as_ref()
    }

    /// Puts `ses` in the place of the run's SES and returns the one it replaces: an SES
    /// restored from a snapshot of this run at [`Run::now`] continues the run exactly as the
    /// original would.
    ///
    /// # Errors
    /// [`RunError::Scan`] when `ses`'s clock is past the run's (the run cannot go back).
    pub fn swap_ses(&mut self, ses: Ses) -> Result<Ses, RunError> {
        if ses.now() > self.now {
            return Err(RunError::Scan {
                t: self.now,
                source: ses_core::UsageError::ClockBackwards { t: self.now, now: ses.now() },
            });
        }
        Ok(std::mem::replace(&mut self.ses, ses))
    }

    /// The results stream written so far (flushed first).
    ///
    /// # Errors
    /// The writer's.
    pub fn output(&mut self) -> std::io::Result<&W> {
        self.results.flush()?;
        Ok(self.results.get_ref().get_ref())
    }

    /// Runs everything that happens up to `t` (and no further than the duration), in time
    /// order: physics steps, SPM inputs whose latency has passed, task changes, replayed
    /// events, attention scans. A `t` at or before [`Run::now`] does nothing.
    ///
    /// # Errors
    /// A stream that cannot be written, an observer that stops the run.
    pub fn step_until(&mut self, t: f64, observer: &mut dyn Observer) -> Result<(), RunError> {
        self.step(t, Next::Scan, observer)
    }

    /// Runs everything that happens before `t`, and at `t` what comes before a replayed
    /// event does (physics, released inputs, task changes; not the scan), so that an event
    /// posted at `t` next lands where a replayed one would.
    fn step_before_event(&mut self, t: f64, observer: &mut dyn Observer) -> Result<(), RunError> {
        self.step(t, Next::Action, observer)
    }

    /// The loop of [`Run::step_until`]: at `t` itself, only what comes up to `last` in the
    /// order of ties.
    fn step(&mut self, t: f64, last: Next, observer: &mut dyn Observer) -> Result<(), RunError> {
        let limit = t.min(self.origin + self.duration());
        loop {
            // The next thing to happen, with ties in a fixed order: a physics step, an SPM's
            // input whose latency has passed, a task change, a replayed event, the scan.
            // Dividing indices (rather than adding periods) keeps times exact: 12 / 10 = 1.2.
            let scan_t = self.origin + self.scan_index as f64 / self.scenario.ses.scan_hz;
            let step_t = if self.sim.is_some() { (self.step_index + 1) as f64 * self.step_secs } else { f64::INFINITY };
            let release_t = self.sim.as_ref().and_then(Simulation::next_release).unwrap_or(f64::INFINITY);
            let action_t = self.actions.get(self.next_action).map_or(f64::INFINITY, |a| self.origin + a.t);
            let candidates =
                [(step_t, Next::Step), (release_t, Next::Release), (action_t, Next::Action), (scan_t, Next::Scan)];
            let Some(&(t, what)) = candidates
                .iter()
                .filter(|(t, what)| *t < limit || (*t == limit && *what <= last))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            else {
                break;
            };
            self.now = self.now.max(t);
            match what {
                Next::Step => {
                    let started = Instant::now();
                    if let Some(sim) = &mut self.sim {
                        sim.step(t).map_err(|e| RunError::Step(Box::new(e)))?;
                    }
                    self.shares.physics_secs += started.elapsed().as_secs_f64();
                    self.step_index += 1;
                }
                Next::Release => {
                    let Some((t, input)) = self.sim.as_mut().and_then(|s| s.pop_release(t)) else { continue };
                    post(&mut self.ses, &mut self.results, observer, t, input, &mut self.shares)?;
                }
                Next::Scan => self.scan(t, observer)?,
                Next::Action => {
                    let Some(scheduled) = self.actions.get(self.next_action).copied() else { continue };
                    self.next_action += 1;
                    match scheduled.action {
                        Action::Task { task, value } => {
                            let name = self.scenario.tasks[task].name.clone();
                            self.task_value(&name, value, t, observer)?;
                        }
                        Action::Event { index } => {
                            let input = self.scenario.events[index].to_input();
                            post(&mut self.ses, &mut self.results, observer, t, input, &mut self.shares)?;
                        }
                    }
                }
            }
        }
        self.now = self.now.max(limit);
        Ok(())
    }

    /// One attention scan at `t`: the `foa` and `binding` lines when they change, purges,
    /// the head following the focus.
    fn scan(&mut self, t: f64, observer: &mut dyn Observer) -> Result<(), RunError> {
        let started = Instant::now();
        self.ses.advance(t).map_err(|source| RunError::Scan { t, source })?;
        observer.before_scan(t, &self.ses);
        let scan = self.ses.scan(t).map_err(|source| RunError::Scan { t, source })?;
        self.shares.ses_secs += started.elapsed().as_secs_f64();
        self.results.scanned();
        emit_purges(&mut self.ses, &mut self.results, observer, t)?;
        let node = scan.focus.as_ref().map(|f| f.node);
        if node != self.last_focus || (self.scan_index == 0 && node.is_none()) {
            self.results.foa(t, scan.focus.as_ref())?;
            observer.focus_changed(t, scan.focus.as_ref()).map_err(RunError::Observer)?;
            self.last_focus = node;
        }
        let binding = scan.binding.clone();
        if binding.as_ref().map(|b| (&b.events, b.node)) != self.last_binding.as_ref().map(|b| (&b.events, b.node)) {
            self.results.binding(t, binding.as_ref())?;
            observer.binding_changed(t, binding.as_ref()).map_err(RunError::Observer)?;
            self.last_binding = binding;
        }
        observer.scan(t, &self.ses, &scan).map_err(RunError::Observer)?;
        if let Some(sim) = &mut self.sim {
            sim.on_focus_at(scan.focus.as_ref(), scan.focus.as_ref().and_then(|f| focus_range(&self.ses, f)));
            observer.world(t, sim).map_err(RunError::Observer)?;
        }
        if t - self.last_progress >= 1.0 {
            observer.progress(t, self.duration());
            self.last_progress = t;
        }
        self.scan_index += 1;
        Ok(())
    }

    /// A task's value changes at `t`: a `task` line, or a `rejected` line naming the task.
    fn task_value(&mut self, name: &str, value: f64, t: f64, observer: &mut dyn Observer) -> Result<(), RunError> {
        match self.ses.set_task_value(name, value, t) {
            Ok(()) => {
                emit_purges(&mut self.ses, &mut self.results, observer, t)?;
                self.results.task(t, name, value)?;
                observer.task(t, &self.ses, name, value).map_err(RunError::Observer)?;
            }
            Err(e) => {
                observer.rejected(t, "task", e.kind(), &e.to_string());
                self.results.rejected(t, "task", e.kind(), &e)?;
            }
        }
        Ok(())
    }

    /// Starts the run's schedule (scans, the scenario's task changes, its duration) at `t0`
    /// instead of 0: a live service on the system clock starts at the present. Only before
    /// the first step, and only without a simulated world (whose time starts at 0).
    ///
    /// # Errors
    /// [`RunError::Scan`] when the run has stepped already, has a world, or `t0` is not a
    /// usable time.
    pub fn start_at(&mut self, t0: f64) -> Result<(), RunError> {
        if self.scan_index > 0 || self.sim.is_some() || !t0.is_finite() || t0.abs() > ses_core::MAX_TIME_SECS {
            return Err(RunError::Scan { t: t0, source: ses_core::UsageError::BadTime { t: t0 } });
        }
        self.origin = t0;
        self.now = t0;
        self.last_progress = t0;
        Ok(())
    }

    /// Continues the run with `ses` (an SES restored from a journal, whose clock is at or
    /// after the run's): the run's clock moves to the SES's, and what the run had scheduled
    /// up to then (scans, task changes) is taken as done.
    ///
    /// # Errors
    /// [`RunError::Scan`] when the run has a simulated world (which cannot be restored).
    pub fn resume(&mut self, ses: Ses) -> Result<(), RunError> {
        let t = ses.now();
        if self.sim.is_some() || !t.is_finite() {
            return Err(RunError::Scan { t, source: ses_core::UsageError::BadTime { t } });
        }
        self.ses = ses;
        if t > self.now {
            self.now = t;
        }
        let hz = self.scenario.ses.scan_hz;
        while self.origin + self.scan_index as f64 / hz <= self.now {
            self.scan_index += 1;
        }
        while self.actions.get(self.next_action).is_some_and(|a| self.origin + a.t <= self.now) {
            self.next_action += 1;
        }
        Ok(())
    }

    /// Posts an input at time `t` (a live service's event), after everything the run has
    /// scheduled before it, as a replayed event at `t` would be: the scans before `t` run
    /// first, the scan at `t` after. An input stamped before [`Run::now`] is posted now with
    /// its latency lengthened by the difference, so that it keeps its own detection time
    /// (and is refused if that has expired).
    ///
    /// # Errors
    /// A stream that cannot be written, an observer that stops the run.
    pub fn post_at(&mut self, t: f64, mut input: EventInput, observer: &mut dyn Observer) -> Result<(), RunError> {
        if t < self.now {
            input.latency_secs += self.now - t;
        } else {
            self.step_to_input(t, observer)?;
        }
        let now = self.now;
        post(&mut self.ses, &mut self.results, observer, now, input, &mut self.shares)
    }

    /// Moves the run to `t` as an input stamped `t` would (everything before it, and at `t`
    /// what comes before a replayed event; not the scan at `t`): a live service's task change
    /// at `t`. A `t` at or before [`Run::now`] does nothing.
    ///
    /// # Errors
    /// A stream that cannot be written, an observer that stops the run.
    pub fn step_to_input(&mut self, t: f64, observer: &mut dyn Observer) -> Result<(), RunError> {
        if t > self.now {
            self.step_before_event(t, observer)?;
            self.now = self.now.max(t);
        }
        Ok(())
    }

    /// Moves the run to `t` (a live service's clock), running what is due.
    ///
    /// # Errors
    /// A stream that cannot be written, an observer that stops the run.
    pub fn advance_to(&mut self, t: f64, observer: &mut dyn Observer) -> Result<(), RunError> {
        self.step(t, Next::Scan, observer)
    }

    /// Writes a `rejected` line at [`Run::now`] for an input refused before it reached the
    /// SES (a payload that is not an event, say).
    ///
    /// # Errors
    /// A stream that cannot be written.
    pub fn reject(
        &mut self,
        spm: &str,
        kind: &'static str,
        reason: &str,
        observer: &mut dyn Observer,
    ) -> Result<(), RunError> {
        observer.rejected(self.now, spm, kind, reason);
        self.results.rejected(self.now, spm, kind, &reason)?;
        Ok(())
    }

    /// Defines a task (or replaces its words) at [`Run::now`]: not current until its value
    /// is set.
    pub fn define_task(&mut self, name: &str, words: &[&str]) {
        self.ses.define_task(name, words);
    }

    /// Writes a line of a kind the scenario cannot cause (a live service's `spm` presence
    /// and `dropped` counts): `fields` beside `kind` and `t` = [`Run::now`].
    ///
    /// # Errors
    /// A stream that cannot be written.
    pub fn note(&mut self, kind: &'static str, fields: serde_json::Value) -> Result<(), RunError> {
        self.results.note(self.now, kind, fields)?;
        Ok(())
    }

    /// Ends the run at [`Run::now`] without stepping to the scenario's duration (a live
    /// service that stops): the summary line, the stream flushed.
    ///
    /// # Errors
    /// A stream that cannot be written.
    pub fn finish_now(self, observer: &mut dyn Observer) -> Result<(RunSummary, W), RunError> {
        let now = self.now;
        self.finish_at(now, observer)
    }

    /// Posts an input of the caller's at [`Run::now`], through the same path as the SPMs'
    /// and the replay's: an `event` or a `rejected` line.
    ///
    /// # Errors
    /// A stream that cannot be written, an observer that stops the run.
    pub fn post(&mut self, input: EventInput, observer: &mut dyn Observer) -> Result<(), RunError> {
        let t = self.now;
        post(&mut self.ses, &mut self.results, observer, t, input, &mut self.shares)
    }

    /// Changes a task's value at [`Run::now`] (a `task` line, or a `rejected` line for an
    /// unknown task or a bad value).
    ///
    /// # Errors
    /// A stream that cannot be written, an observer that stops the run.
    pub fn set_task_value(&mut self, name: &str, value: f64, observer: &mut dyn Observer) -> Result<(), RunError> {
        let t = self.now;
        self.task_value(name, value, t, observer)
    }

    /// Runs to the end of the scenario, writes the summary line and flushes the stream;
    /// returns the summary and the writer.
    ///
    /// # Errors
    /// A stream that cannot be written, an observer that stops the run.
    pub fn finish(mut self, observer: &mut dyn Observer) -> Result<(RunSummary, W), RunError> {
        let end = self.origin + self.duration();
        self.step_until(end, observer)?;
        self.finish_at(end, observer)
    }

    fn finish_at(self, end: f64, observer: &mut dyn Observer) -> Result<(RunSummary, W), RunError> {
        let duration = self.duration();
        observer.progress(end - self.origin, duration);
        let Self { scenario, seed, results, sim, mut shares, started, origin, .. } = self;
        let mut results = results;
        results.robot_recoveries(sim.as_ref().map_or(0, Simulation::robot_recoveries));
        let wall_clock_secs = started.elapsed().as_secs_f64();
        shares.spm_secs = sim.as_ref().map_or(0.0, Simulation::sensing_secs);
        shares.physics_secs = (shares.physics_secs - shares.spm_secs).max(0.0);
        shares.output_secs = (wall_clock_secs - shares.physics_secs - shares.spm_secs - shares.ses_secs).max(0.0);
        let counts = results.counts();
        let buffered = results.finish(end, &scenario.scenario.name, seed, wall_clock_secs)?;
        let out = buffered.into_inner().map_err(std::io::IntoInnerError::into_error)?;
        let summary = RunSummary {
            scenario: scenario.scenario.name.clone(),
            seed,
            sim_secs: end - origin,
            wall_clock_secs,
            wall: shares,
            counts,
        };
        Ok((summary, out))
    }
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
        Err(e) => {
            observer.rejected(t, &spm, e.kind(), &e.to_string());
            results.rejected(t, &spm, e.kind(), &e)?;
        }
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
