//! Everything a run did, as the experiments score it: the registered events with their
//! ground-truth sources, every attention scan with its focus and bound group, and the task
//! changes. Filled by an [`Observer`] of `ses_sim::runner::run`, so simulated and replayed
//! trials are recorded the same way.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use ses_core::{Dome, Event, EventId, NodeId, Scan, Ses};
use ses_sim::runner::{self, Observer, ObserverError};
use ses_sim::scenario::{ReplayEvent, Scenario, ScenarioSection, TaskSpec};

use crate::ReportError;

/// Whether `event` is live at `t`: posted and not yet expired.
#[must_use]
pub fn live_at(event: &Event, t: f64) -> bool {
    event.t_posted <= t && event.age(t) < 1.0
}

/// The focus of attention of one scan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FocusRecord {
    /// Winning node.
    pub node: NodeId,
    /// Its azimuth, degrees.
    pub az_deg: f64,
    /// Its elevation, degrees.
    pub el_deg: f64,
    /// Its salience.
    pub salience: f64,
    /// Contributing events and their shares, largest first (equal shares by id).
    pub contributors: Vec<(EventId, f64)>,
}

/// One attention scan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScanRecord {
    /// Time, seconds.
    pub t: f64,
    /// The focus, `None` when nothing was salient.
    pub focus: Option<FocusRecord>,
    /// The bound group (empty when nothing was bound).
    pub binding: Vec<EventId>,
}

/// A whole run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunLog {
    /// Registered events in posting order.
    pub events: Vec<Event>,
    /// Every scan in time order.
    pub scans: Vec<ScanRecord>,
    /// Task changes: time, name, value.
    pub tasks: Vec<(f64, String, f64)>,
    index: BTreeMap<EventId, usize>,
}

impl RunLog {
    /// The event with this id.
    #[must_use]
    pub fn event(&self, id: EventId) -> Option<&Event> {
        self.index.get(&id).map(|&i| &self.events[i])
    }

    /// The ground-truth source of an event (`None` for a false alarm or an unknown id).
    #[must_use]
    pub fn source_of(&self, id: EventId) -> Option<&str> {
        self.event(id).and_then(|e| e.source.as_deref())
    }

    /// The source a focus is on: the one whose events carry the largest share of the
    /// winning node's salience (ground truth; false alarms count for no source).
    #[must_use]
    pub fn focus_source(&self, focus: &FocusRecord) -> Option<&str> {
        let mut shares: BTreeMap<&str, f64> = BTreeMap::new();
        for &(id, share) in &focus.contributors {
            if let Some(source) = self.source_of(id) {
                *shares.entry(source).or_insert(0.0) += share;
            }
        }
        shares.into_iter().max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(a.0))).map(|(s, _)| s)
    }

    /// The source of the focus at each scan (`None` for no focus).
    #[must_use]
    pub fn focus_sources(&self) -> Vec<(f64, Option<&str>)> {
        self.scans.iter().map(|s| (s.t, s.focus.as_ref().and_then(|f| self.focus_source(f)))).collect()
    }

    /// The sequence of sources the focus was on, with repeats and empty scans removed.
    #[must_use]
    pub fn focus_sequence(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for (_, source) in self.focus_sources() {
            if let Some(source) = source
                && out.last().is_none_or(|last| last != source)
            {
                out.push(source.to_owned());
            }
        }
        out
    }

    /// The first event of each (sensor, source) pair, in posting order.
    #[must_use]
    pub fn first_per_sensor_and_source(&self) -> Vec<&Event> {
        let mut seen = std::collections::BTreeSet::new();
        self.events.iter().filter(|e| seen.insert((e.sensor.clone(), e.source.clone()))).collect()
    }

    /// The last scan.
    #[must_use]
    pub fn last_scan(&self) -> Option<&ScanRecord> {
        self.scans.last()
    }
}

/// The observer that fills a [`RunLog`].
#[derive(Debug, Default)]
struct RunLogger {
    recording: RunLog,
}

impl Observer for RunLogger {
    fn event(&mut self, _t: f64, ses: &Ses, id: EventId) -> Result<(), ObserverError> {
        if let Some(e) = ses.event(id) {
            let r = &mut self.recording;
            r.index.insert(id, r.events.len());
            r.events.push(e.clone());
        }
        Ok(())
    }

    fn task(&mut self, t: f64, _ses: &Ses, name: &str, value: f64) -> Result<(), ObserverError> {
        self.recording.tasks.push((t, name.to_owned(), value));
        Ok(())
    }

    fn scan(&mut self, t: f64, _ses: &Ses, scan: &Scan) -> Result<(), ObserverError> {
        let focus = scan.focus.as_ref().map(|f| {
            let mut by_share = f.clone();
            by_share.sort_by_share();
            FocusRecord {
                node: f.node,
                az_deg: f.az_deg,
                el_deg: f.el_deg,
                salience: f.salience,
                contributors: by_share.contributors.iter().map(|c| (c.event, c.share)).collect(),
            }
        });
        let binding = scan.binding.as_ref().map(|b| b.events.clone()).unwrap_or_default();
        self.recording.scans.push(ScanRecord { t, focus, binding });
        Ok(())
    }
}

/// Runs a scenario through `ses_sim::runner::run` and records it.
///
/// # Errors
/// [`ReportError::Run`] when the run fails.
pub fn log_run(scenario: &Scenario, seed: u64, dome: &Arc<Dome>) -> Result<RunLog, ReportError> {
    let mut recorder = RunLogger::default();
    runner::run(scenario, seed, Some(Arc::clone(dome)), std::io::sink(), &mut recorder)
        .map_err(|e| ReportError::Run { scenario: scenario.scenario.name.clone(), message: e.to_string() })?;
    Ok(recorder.recording)
}

/// A replay-only scenario: `events` posted as recorded, `tasks` as given, options from
/// `base`, and a duration that ends with the first scan after the last event (plus `extra`
/// seconds).
#[must_use]
pub fn replay_scenario(
    base: &Scenario,
    name: &str,
    events: Vec<ReplayEvent>,
    tasks: Vec<TaskSpec>,
    extra: f64,
) -> Scenario {
    let last = events.iter().map(|e| e.t).fold(0.0, f64::max);
    // The runner scans at k / scan_hz; end at the first such time after the last event.
    let k = (last * base.ses.scan_hz).floor() + 1.0;
    let duration = k / base.ses.scan_hz + extra;
    Scenario {
        path: PathBuf::from(format!("{name}.toml")),
        scenario: ScenarioSection { name: name.to_owned(), duration, seed: base.scenario.seed, physics_hz: 60.0 },
        ses: base.ses.clone(),
        binding: base.binding.clone(),
        robot: None,
        sources: Vec::new(),
        tasks,
        events,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ses_core::{BindingOptions, EventInput, SesOptions};

    #[test]
    fn recorded_contributors_are_largest_share_first() {
        let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).expect("valid options");
        // The older event, registered first at the node, has decayed: the focus gathers it
        // first, with the smaller share.
        for (spm, az_deg, t) in [("ir", 30.0, 1.0), ("colour", 30.0, 5.0), ("sound", 31.0, 5.0)] {
            ses.post(EventInput::new(spm, spm, az_deg, Some(0.0)), t).expect("valid event");
        }
        let scan = ses.scan(5.0).expect("time moves forward");
        let mut recorder = RunLogger::default();
        recorder.scan(5.0, &ses, &scan).expect("recorded");
        let focus = recorder.recording.scans[0].focus.as_ref().expect("a focus");
        let shares: Vec<f64> = focus.contributors.iter().map(|c| c.1).collect();
        assert!(shares.len() >= 2 && shares.windows(2).all(|w| w[0] >= w[1]), "{shares:?}");
    }
}
