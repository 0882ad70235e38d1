//! The results stream (JSON Lines, `shared/spec/INTERFACES.md`): one object a line, in time
//! order, every line with `kind` and `t`.

use std::io::Write;

use serde::{Deserialize, Serialize};
use ses_core::{Binding, Event, EventId, Focus, NodeId};

/// Counts for the closing `summary` line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Events registered.
    pub events: u64,
    /// Inputs refused.
    pub rejected: u64,
    /// Times the winning node changed (including to and from "nothing salient").
    pub foa_changes: u64,
    /// Times the bound group at the focus changed to a non-empty group.
    pub bindings: u64,
    /// Events purged.
    pub purged: u64,
    /// Task value changes.
    pub task_changes: u64,
    /// Attention scans run.
    pub scans: u64,
    /// Times the dynamic solver diverged and the robot was put back at rest (should be 0).
    pub robot_recoveries: u64,
}

#[derive(Serialize)]
struct EventLine<'a> {
    kind: &'static str,
    t: f64,
    id: EventId,
    spm: &'a str,
    sensor: &'a str,
    az: f64,
    el: Option<f64>,
    node: NodeId,
    t_detect: f64,
    identifier: Option<&'a str>,
    tags: &'a [String],
    source: Option<&'a str>,
    confidence: f64,
    age_limit: f64,
    habituation: f64,
}

#[derive(Serialize)]
struct RejectedLine<'a> {
    kind: &'static str,
    t: f64,
    spm: &'a str,
    reason: String,
    reason_kind: &'static str,
}

#[derive(Serialize)]
struct TaskLine<'a> {
    kind: &'static str,
    t: f64,
    name: &'a str,
    value: f64,
}

#[derive(Serialize)]
struct WarningLine<'a> {
    kind: &'static str,
    t: f64,
    message: &'a str,
}

#[derive(Serialize)]
struct ContributorLine {
    event: EventId,
    share: f64,
}

#[derive(Serialize)]
struct FoaLine {
    kind: &'static str,
    t: f64,
    node: Option<NodeId>,
    az: Option<f64>,
    el: Option<f64>,
    salience: f64,
    contributors: Vec<ContributorLine>,
}

#[derive(Serialize)]
struct BindingLine<'a> {
    kind: &'static str,
    t: f64,
    node: Option<NodeId>,
    events: &'a [EventId],
    t_first: Option<f64>,
    t_last: Option<f64>,
}

#[derive(Serialize)]
struct PurgeLine<'a> {
    kind: &'static str,
    t: f64,
    events: &'a [EventId],
}

#[derive(Serialize)]
struct SummaryLine<'a> {
    kind: &'static str,
    t: f64,
    scenario: &'a str,
    seed: u64,
    #[serde(flatten)]
    counts: Counts,
    wall_clock_secs: f64,
}

/// Writes the results stream and keeps the counts.
pub struct ResultsWriter<W: Write> {
    out: W,
    counts: Counts,
}

impl<W: Write> ResultsWriter<W> {
    /// A writer into `out`.
    pub fn new(out: W) -> Self {
        Self { out, counts: Counts::default() }
    }

    /// The counts so far.
    #[must_use]
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The writer the lines go to.
    #[must_use]
    pub fn get_ref(&self) -> &W {
        &self.out
    }

    /// Flushes the writer.
    ///
    /// # Errors
    /// The writer's.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    fn line(&mut self, value: &impl Serialize) -> std::io::Result<()> {
        serde_json::to_writer(&mut self.out, value)?;
        self.out.write_all(b"\n")
    }

    /// An `event` line for a registered event.
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn event(&mut self, t: f64, e: &Event) -> std::io::Result<()> {
        self.counts.events += 1;
        self.line(&EventLine {
            kind: "event",
            t,
            id: e.id,
            spm: &e.spm,
            sensor: &e.sensor,
            az: e.az_deg,
            el: e.el_deg,
            node: e.node,
            t_detect: e.t_detect,
            identifier: e.identifier.as_deref(),
            tags: &e.tags,
            source: e.source.as_deref(),
            confidence: e.confidence,
            age_limit: e.age_limit_secs,
            habituation: e.habituation,
        })
    }

    /// A `rejected` line: what `spm` sent was refused, for `reason`, of kind `reason_kind`
    /// (a [`ses_core::Rejection::kind`] or [`ses_core::UsageError::kind`]).
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn rejected(
        &mut self,
        t: f64,
        spm: &str,
        reason_kind: &'static str,
        reason: &dyn std::fmt::Display,
    ) -> std::io::Result<()> {
        self.counts.rejected += 1;
        self.line(&RejectedLine { kind: "rejected", t, spm, reason: reason.to_string(), reason_kind })
    }

    /// A `task` line.
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn task(&mut self, t: f64, name: &str, value: f64) -> std::io::Result<()> {
        self.counts.task_changes += 1;
        self.line(&TaskLine { kind: "task", t, name, value })
    }

    /// A `warning` line: something the loader repaired or ignored (a mesh replaced by a
    /// primitive, a clamped mass), so results can be read knowing it.
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn warning(&mut self, t: f64, message: &str) -> std::io::Result<()> {
        self.line(&WarningLine { kind: "warning", t, message })
    }

    /// A `foa` line (`None`: nothing is salient).
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn foa(&mut self, t: f64, focus: Option<&Focus>) -> std::io::Result<()> {
        self.counts.foa_changes += 1;
        let line = match focus {
            Some(f) => {
                // Largest share first, for whoever reads the line.
                let mut by_share = f.clone();
                by_share.sort_by_share();
                FoaLine {
                    kind: "foa",
                    t,
                    node: Some(f.node),
                    az: Some(f.az_deg),
                    el: Some(f.el_deg),
                    salience: f.salience,
                    contributors: by_share
                        .contributors
                        .iter()
                        .map(|c| ContributorLine { event: c.event, share: c.share })
                        .collect(),
                }
            }
            None => FoaLine { kind: "foa", t, node: None, az: None, el: None, salience: 0.0, contributors: Vec::new() },
        };
        self.line(&line)
    }

    /// A `binding` line (`None`: no group is bound any more).
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn binding(&mut self, t: f64, binding: Option<&Binding>) -> std::io::Result<()> {
        let line = match binding {
            Some(b) => {
                self.counts.bindings += 1;
                BindingLine {
                    kind: "binding",
                    t,
                    node: Some(b.node),
                    events: &b.events,
                    t_first: Some(b.t_first),
                    t_last: Some(b.t_last),
                }
            }
            None => BindingLine { kind: "binding", t, node: None, events: &[], t_first: None, t_last: None },
        };
        self.line(&line)
    }

    /// A `purge` line.
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn purge(&mut self, t: f64, ids: &[EventId]) -> std::io::Result<()> {
        self.counts.purged += ids.len() as u64;
        self.line(&PurgeLine { kind: "purge", t, events: ids })
    }

    /// A line of a kind of the caller's (`fields`, an object, beside `kind` and `t`).
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn note(&mut self, t: f64, kind: &'static str, fields: serde_json::Value) -> std::io::Result<()> {
        #[derive(Serialize)]
        struct Head {
            kind: &'static str,
            t: f64,
        }
        // `kind` and `t` first, as on every other line, then the fields.
        let head = serde_json::to_string(&Head { kind, t })?;
        let rest = match &fields {
            serde_json::Value::Object(map) if !map.is_empty() => serde_json::to_string(&fields)?,
            _ => String::new(),
        };
        self.out.write_all(head.trim_end_matches('}').as_bytes())?;
        match rest.strip_prefix('{') {
            Some(rest) => {
                self.out.write_all(b",")?;
                self.out.write_all(rest.as_bytes())?;
            }
            None => self.out.write_all(b"}")?,
        }
        self.out.write_all(b"\n")
    }

    /// Records how often the robot was put back after the solver diverged (summary only).
    pub fn robot_recoveries(&mut self, n: u64) {
        self.counts.robot_recoveries = n;
    }

    /// Counts a scan (no line).
    pub fn scanned(&mut self) {
        self.counts.scans += 1;
    }

    /// The closing `summary` line; returns the writer.
    ///
    /// # Errors
    /// The underlying writer's.
    pub fn finish(mut self, t: f64, scenario: &str, seed: u64, wall_clock_secs: f64) -> std::io::Result<W> {
        let counts = self.counts;
        self.line(&SummaryLine { kind: "summary", t, scenario, seed, counts, wall_clock_secs })?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ses_core::Contributor;

    #[test]
    fn a_foa_line_lists_contributors_largest_share_first() {
        let contributors = [(3, 0.2), (1, 0.5), (2, 0.2), (0, 0.1)]
            .map(|(id, share)| Contributor { event: EventId::try_from(id).expect("an id"), share })
            .to_vec();
        let focus = Focus {
            t: 1.0,
            node: NodeId::try_from(7).expect("a node"),
            az_deg: 10.0,
            el_deg: 0.0,
            salience: 2.0,
            contributors,
        };
        let mut writer = ResultsWriter::new(Vec::new());
        writer.foa(1.0, Some(&focus)).expect("written to memory");
        let line: serde_json::Value = serde_json::from_slice(&writer.out).expect("one JSON line");
        let order: Vec<u64> = line["contributors"]
            .as_array()
            .expect("a list")
            .iter()
            .map(|c| c["event"].as_u64().expect("an id"))
            .collect();
        assert_eq!(order, [1, 2, 3, 0], "largest share first, equal shares by id");
    }
}
