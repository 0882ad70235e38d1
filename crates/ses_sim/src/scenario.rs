//! Scenario files (TOML, `shared/spec/INTERFACES.md`): parsing and validation, with every
//! error naming the file, line, column and field, and what was expected.

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use ses_core::{BindingOptions, EventInput, SesOptions};

/// Why a scenario file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read the scenario: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The file is not a valid scenario: bad TOML, a wrong type, an unknown or missing key, or
    /// a value out of range.
    #[error("{path}:{line}:{column}: {field}{message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted name of the field, with a trailing ": ", or empty when the parser did not
        /// say.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
}

/// `[scenario]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSection {
    /// Name of the run.
    pub name: String,
    /// Simulated seconds.
    pub duration: f64,
    /// Seed of every random stream (overridden by `ses run --seed`).
    #[serde(default)]
    pub seed: u64,
    /// Physics steps per second (default: 240).
    #[serde(default = "default_physics_hz")]
    pub physics_hz: f64,
}

fn default_physics_hz() -> f64 {
    240.0
}

/// `[[task.change]]`: when a task becomes current, changes priority or stops.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskChange {
    /// Time of the change, seconds.
    pub at: f64,
    /// New value `a_TR` (0 stops the task).
    pub value: f64,
}

/// `[[task]]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Unique name.
    pub name: String,
    /// Match words: an event matches when its spm, sensor, identifier or a tag is one of them.
    pub words: Vec<String>,
    /// Value from the start (default: 0, not current).
    #[serde(default)]
    pub value: f64,
    /// Later changes of value.
    #[serde(default)]
    pub change: Vec<TaskChange>,
}

/// `[[event]]`: an SPM event replayed as if the SPM had posted it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayEvent {
    /// Posting time, seconds.
    pub t: f64,
    /// Module name.
    pub spm: String,
    /// Modality.
    pub sensor: String,
    /// Azimuth, degrees.
    pub az: f64,
    /// Elevation, degrees; absent for a one-dimensional event.
    pub el: Option<f64>,
    /// Identity.
    pub identifier: Option<String>,
    /// Words.
    #[serde(default)]
    pub tags: Vec<String>,
    /// Confidence (default 1).
    #[serde(default = "one")]
    pub confidence: f64,
    /// Latency, seconds (default 0).
    #[serde(default)]
    pub latency: f64,
    /// Age limit, seconds (default 30).
    #[serde(default = "thirty")]
    pub age_limit: f64,
    /// Range, metres.
    pub range: Option<f64>,
    /// Ground truth: the source's name.
    pub source: Option<String>,
    /// Free attributes.
    #[serde(default)]
    pub attributes: std::collections::BTreeMap<String, String>,
}

fn one() -> f64 {
    1.0
}

fn thirty() -> f64 {
    30.0
}

impl ReplayEvent {
    /// The SPM input this replayed event stands for.
    #[must_use]
    pub fn to_input(&self) -> EventInput {
        EventInput {
            spm: self.spm.clone(),
            sensor: self.sensor.clone(),
            identifier: self.identifier.clone(),
            tags: self.tags.clone(),
            az_deg: self.az,
            el_deg: self.el,
            range_m: self.range,
            verge_deg: None,
            confidence: self.confidence,
            latency_secs: self.latency,
            age_limit_secs: self.age_limit,
            attributes: self.attributes.clone(),
            source: self.source.clone(),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    scenario: ScenarioSection,
    #[serde(default)]
    ses: SesOptions,
    #[serde(default)]
    binding: BindingOptions,
    #[serde(default)]
    task: Vec<TaskSpec>,
    #[serde(default)]
    event: Vec<ReplayEvent>,
}

/// A parsed and validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it came from (relative paths inside it resolve against its folder).
    pub path: PathBuf,
    /// `[scenario]`.
    pub scenario: ScenarioSection,
    /// `[ses]`.
    pub ses: SesOptions,
    /// `[binding]`.
    pub binding: BindingOptions,
    /// `[[task]]`.
    pub tasks: Vec<TaskSpec>,
    /// `[[event]]`, in file order.
    pub events: Vec<ReplayEvent>,
}

/// One step of a dotted field path.
#[derive(Debug, Clone, Copy)]
enum Part<'a> {
    Key(&'a str),
    Index(usize),
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, and for invalid content the line, column and field.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io { path: path.to_owned(), message: e.to_string() })?;
        Self::parse(&text, path)
    }

    /// Parses and validates scenario text; `path` names it in errors.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] with line, column and field.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |span| line_column(text, span.start));
            ScenarioError::Invalid {
                path: path.to_owned(),
                line,
                column,
                field: String::new(),
                message: e.message().trim_end().to_owned(),
            }
        })?;
        let scenario = Self {
            path: path.to_owned(),
            scenario: raw.scenario,
            ses: raw.ses,
            binding: raw.binding,
            tasks: raw.task,
            events: raw.event,
        };
        scenario.validate().map_err(|(field, message)| {
            let (line, column) = locate(text, &field).map_or((1, 1), |span| line_column(text, span.start));
            ScenarioError::Invalid { path: path.to_owned(), line, column, field: format!("{field}: "), message }
        })?;
        Ok(scenario)
    }

    /// Semantic checks; the error is (dotted field, message).
    fn validate(&self) -> Result<(), (String, String)> {
        let s = &self.scenario;
        let bad = |field: &str, message: String| Err((field.to_owned(), message));
        if s.name.trim().is_empty() {
            return bad("scenario.name", "is empty: expected a name".into());
        }
        if !(s.duration.is_finite() && s.duration > 0.0 && s.duration <= 1e9) {
            return bad("scenario.duration", format!("is {}: expected seconds in (0, 1e9]", s.duration));
        }
        if !(s.physics_hz.is_finite() && s.physics_hz > 0.0 && s.physics_hz <= 10_000.0) {
            return bad("scenario.physics_hz", format!("is {}: expected a rate in (0, 10000] Hz", s.physics_hz));
        }
        self.ses.validate().map_err(|e| (e.field.clone(), format!("is {}: expected {}", e.value, e.expected)))?;
        self.binding.validate().map_err(|e| (e.field.clone(), format!("is {}: expected {}", e.value, e.expected)))?;
        let mut names = std::collections::BTreeSet::new();
        for (i, task) in self.tasks.iter().enumerate() {
            if task.name.trim().is_empty() || !names.insert(task.name.as_str()) {
                return bad(&format!("task[{i}].name"), format!("`{}`: expected a unique, non-empty name", task.name));
            }
            if task.words.is_empty() {
                return bad(&format!("task[{i}].words"), "is empty: expected at least one match word".into());
            }
            if !(task.value.is_finite() && task.value >= 0.0) {
                return bad(&format!("task[{i}].value"), format!("is {}: expected a weight >= 0", task.value));
            }
            for (j, change) in task.change.iter().enumerate() {
                if !(change.at.is_finite() && (0.0..=s.duration).contains(&change.at)) {
                    return bad(
                        &format!("task[{i}].change[{j}].at"),
                        format!("is {}: expected a time within the scenario's duration", change.at),
                    );
                }
                if !(change.value.is_finite() && change.value >= 0.0) {
                    return bad(
                        &format!("task[{i}].change[{j}].value"),
                        format!("is {}: expected a weight >= 0", change.value),
                    );
                }
            }
        }
        for (i, event) in self.events.iter().enumerate() {
            // Only the posting time is the scenario's business; a replayed event's values are
            // the SPM's, and bad ones are refused by the SES and reported in the stream, as a
            // faulty sensor's would be.
            if !(event.t.is_finite() && (0.0..=s.duration).contains(&event.t)) {
                return bad(
                    &format!("event[{i}].t"),
                    format!("is {}: expected a posting time within the scenario's duration", event.t),
                );
            }
        }
        Ok(())
    }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |nl| offset - nl - 1) + 1;
    (line, column)
}

/// Span of a dotted field like `ses.habituation.b_h` or `task[2].change[0].at` in the text;
/// for a missing key, the span of the closest enclosing table that exists.
fn locate(text: &str, field: &str) -> Option<Range<usize>> {
    let mut parts = Vec::new();
    for piece in field.split('.') {
        match piece.split_once('[') {
            Some((key, rest)) => {
                parts.push(Part::Key(key));
                for index in rest.split('[') {
                    let index = index.trim_end_matches(']').parse().ok()?;
                    parts.push(Part::Index(index));
                }
            }
            None => parts.push(Part::Key(piece)),
        }
    }
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut span = root.span();
    let mut table = Some(root.get_ref());
    let mut array: Option<&[toml::Spanned<toml::de::DeValue<'_>>]> = None;
    for part in parts {
        let value = match part {
            Part::Key(key) => table.and_then(|t| t.iter().find(|(k, _)| k.get_ref() == key)).map(|(k, v)| {
                span = k.span();
                v
            }),
            Part::Index(i) => array.and_then(|a| a.get(i)).inspect(|v| span = v.span()),
        };
        let Some(value) = value else { break };
        table = None;
        array = None;
        match value.get_ref() {
            toml::de::DeValue::Table(t) => table = Some(t),
            toml::de::DeValue::Array(a) => array = Some(a),
            _ => {}
        }
    }
    Some(span)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALLEST: &str = r#"
[scenario]
name = "two-events"
duration = 5.0
seed = 1

[ses]
frequency = 14
max_edges = 2

[binding]
temporal = "dissertation"
t_b = 3.0

[[event]]
t = 1.0
spm = "face_detection"
sensor = "visual"
az = 20.0
el = 5.0
identifier = "kim"
tags = ["face", "person"]
latency = 0.8
age_limit = 60.0

[[event]]
t = 1.2
spm = "sound_localization"
sensor = "sound"
az = 22.0          # no el: a one-dimensional event
latency = 0.2
age_limit = 30.0
"#;

    fn err(text: &str) -> ScenarioError {
        Scenario::parse(text, Path::new("s.toml")).unwrap_err()
    }

    #[test]
    fn the_interfaces_example_parses() {
        let s = Scenario::parse(SMALLEST, Path::new("s.toml")).unwrap();
        assert_eq!(s.events.len(), 2);
        assert_eq!(s.events[1].el, None);
        assert_eq!(s.binding.temporal, ses_core::TemporalBinder::Dissertation);
        assert_eq!(s.ses.a_i, 200.0, "defaults fill what is left out");
    }

    #[test]
    fn unknown_keys_are_errors_with_line_and_column() {
        let text = SMALLEST.replace("max_edges = 2", "max_edgez = 2");
        let e = err(&text);
        let ScenarioError::Invalid { line, message, .. } = &e else { panic!("{e}") };
        assert_eq!(*line, 9, "{e}");
        assert!(message.contains("max_edgez"), "{e}");
    }

    #[test]
    fn wrong_types_and_missing_fields_are_errors() {
        let e = err(&SMALLEST.replace("duration = 5.0", "duration = \"five\""));
        assert!(e.to_string().starts_with("s.toml:4:"), "{e}");
        let e = err(&SMALLEST.replace("spm = \"face_detection\"\n", ""));
        assert!(e.to_string().contains("spm"), "{e}");
    }

    #[test]
    fn out_of_range_values_name_their_field_and_line() {
        let e = err(&SMALLEST.replace("max_edges = 2", "max_edges = 2\na_i = -5.0"));
        assert_eq!(e.to_string(), "s.toml:10:1: ses.a_i: is -5: expected a positive number of square degrees");
        let e = err(&SMALLEST.replace("t = 1.2", "t = 9.0"));
        assert!(e.to_string().starts_with("s.toml:27:1: event[1].t: is 9"), "{e}");
        let e = err(&format!(
            "{SMALLEST}\n[[task]]\nname = \"a\"\nwords = [\"x\"]\n[[task.change]]\nat = -1.0\nvalue = 1.0\n"
        ));
        assert!(e.to_string().contains("task[0].change[0].at: is -1"), "{e}");
        let e = err(&SMALLEST.replace("frequency = 14", "frequency = 0"));
        assert!(e.to_string().contains("ses.frequency"), "{e}");
    }

    #[test]
    fn syntax_errors_point_at_the_line() {
        let e = err("[scenario]\nname = \"x\"\nduration = = 3\n");
        assert!(e.to_string().starts_with("s.toml:3:"), "{e}");
    }
}
