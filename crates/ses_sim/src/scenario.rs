//! Scenario files (TOML, `shared/spec/INTERFACES.md`): parsing and validation, with every
//! error naming the file, line, column and field, and what was expected.

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use ses_core::{BindingOptions, Event, EventInput, SesOptions};

mod noise;
mod overrides;
mod robot;
mod source;

pub use noise::NoiseSpec;
pub use robot::{
    Detects, FaultSpec, GazePoint, GazeSpec, HeadChainSpec, HeadController, HeadSpec, JointPoint, JointScript,
    OpticalAxis, PoseSpec, RobotModeSpec, RobotSpec, SpmSpec, Storm,
};
pub use source::{Hinge, HingeAngle, Interval, ShapeSpec, SourceSpec, Wave, Waypoint};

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
    /// A value given for a field (a sweep's grid point, [`Scenario::with_values`]) is refused.
    #[error("{path}: {field}: {message}")]
    Value {
        /// The scenario the value was for.
        path: PathBuf,
        /// The dotted field (or fields) given.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
}

/// One field of a scenario that is refused: its dotted name (`robot.spm[2].range`) and what is
/// wrong with it. [`ScenarioError::Invalid`] adds the file, line and column.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// Dotted name of the field.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl FieldError {
    pub(crate) fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { field: field.into(), message: message.into() }
    }
}

/// `[scenario]`.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TaskChange {
    /// Time of the change, seconds.
    pub at: f64,
    /// New value `a_TR` (0 stops the task).
    pub value: f64,
}

/// `[[task]]`.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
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

impl ScenarioSection {
    /// A scenario named `name` of `duration` seconds, seed 0 and the default physics rate.
    #[must_use]
    pub fn new(name: &str, duration: f64) -> Self {
        Self { name: name.to_owned(), duration, seed: 0, physics_hz: default_physics_hz() }
    }
}

impl TaskSpec {
    /// A task of these words at `value`, with no changes.
    #[must_use]
    pub fn new(name: &str, words: Vec<String>, value: f64) -> Self {
        Self { name: name.to_owned(), words, value, change: Vec::new() }
    }
}

fn one() -> f64 {
    1.0
}

fn thirty() -> f64 {
    30.0
}

impl ReplayEvent {
    /// The replayed event that posts `input` at `t` (the inverse of [`ReplayEvent::to_input`]).
    #[must_use]
    pub fn from_input(t: f64, input: &EventInput) -> Self {
        Self {
            t,
            spm: input.spm.clone(),
            sensor: input.sensor.clone(),
            az: input.az_deg,
            el: input.el_deg,
            identifier: input.identifier.clone(),
            tags: input.tags.clone(),
            confidence: input.confidence,
            latency: input.latency_secs,
            age_limit: input.age_limit_secs,
            range: input.range_m,
            source: input.source.clone(),
            attributes: input.attributes.clone(),
        }
    }

    /// The replayed event that registers as `event` did: posted at the same time with the
    /// same latency, so it gets the same detection time.
    #[must_use]
    pub fn from_event(event: &Event) -> Self {
        Self {
            t: event.t_posted,
            spm: event.spm.clone(),
            sensor: event.sensor.clone(),
            az: event.az_deg,
            el: event.el_deg,
            identifier: event.identifier.clone(),
            tags: event.tags.clone(),
            confidence: event.confidence,
            latency: event.t_posted - event.t_detect,
            age_limit: event.age_limit_secs,
            range: event.range_m,
            source: event.source.clone(),
            attributes: event.attributes.clone(),
        }
    }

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

/// A scenario file: one run of the Sensory Ego-Sphere testbed (`shared/spec/INTERFACES.md`).
#[derive(Debug, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[schemars(title = "SES testbed scenario file")]
#[serde(deny_unknown_fields)]
struct RawScenario {
    scenario: ScenarioSection,
    #[serde(default)]
    ses: SesOptions,
    #[serde(default)]
    binding: BindingOptions,
    robot: Option<RobotSpec>,
    #[serde(default)]
    source: Vec<SourceSpec>,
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
    /// `[robot]`, absent for a replay-only scenario.
    pub robot: Option<RobotSpec>,
    /// `[[source]]`.
    pub sources: Vec<SourceSpec>,
    /// `[[task]]`.
    pub tasks: Vec<TaskSpec>,
    /// `[[event]]`, in file order.
    pub events: Vec<ReplayEvent>,
}

/// serde's message for a misspelt key (``unknown field `x`, expected one of `a`, `b` ``) with
/// the nearest valid name added when one is close (`frequncy` -> "did you mean `frequency`?").
fn with_suggestion(message: &str) -> String {
    let Some(rest) = message.strip_prefix("unknown field `") else { return message.to_owned() };
    let Some((unknown, expected)) = rest.split_once('`') else { return message.to_owned() };
    let nearest = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(|name| (strsim::jaro_winkler(unknown, name), name))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    match nearest {
        Some((score, name)) if score >= 0.8 => format!("{message}; did you mean `{name}`?"),
        _ => message.to_owned(),
    }
}

/// One step of a dotted field path.
#[derive(Debug, Clone, Copy)]
enum Part<'a> {
    Key(&'a str),
    Index(usize),
}

/// The JSON Schema of scenario files, made from the same serde types the parser reads them
/// with, so it cannot drift from the parser: misspelt fields (every section denies unknown
/// ones), wrong types and unknown enum values fail it. Ranges the parser checks after
/// reading (a positive duration, say) are not all in it. Editors read it for TOML through
/// taplo / Even Better TOML.
#[must_use]
pub fn json_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(RawScenario)).unwrap_or_default()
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
        let syntax = |e: toml::de::Error, field: String| {
            let (line, column) = e.span().map_or((1, 1), |span| line_column(text, span.start));
            let field = if field.is_empty() || field == "." { String::new() } else { format!("{field}: ") };
            ScenarioError::Invalid {
                path: path.to_owned(),
                line,
                column,
                field,
                message: with_suggestion(e.message().trim_end()),
            }
        };
        // Through serde_path_to_error, so that a wrong type names its field as validation
        // errors do (`ses.scan_hz: invalid type ...`), not only its line and column.
        let deserializer = toml::Deserializer::parse(text).map_err(|e| syntax(e, String::new()))?;
        let raw: RawScenario = serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let field = e.path().to_string();
            syntax(e.into_inner(), field)
        })?;
        let scenario = Self {
            path: path.to_owned(),
            scenario: raw.scenario,
            ses: raw.ses,
            binding: raw.binding,
            robot: raw.robot,
            sources: raw.source,
            tasks: raw.task,
            events: raw.event,
        };
        scenario.validate().map_err(|FieldError { field, message }| {
            let (line, column) = locate(text, &field).map_or((1, 1), |span| line_column(text, span.start));
            ScenarioError::Invalid { path: path.to_owned(), line, column, field: format!("{field}: "), message }
        })?;
        Ok(scenario)
    }

    /// Semantic checks; the error names the dotted field.
    fn validate(&self) -> Result<(), FieldError> {
        let s = &self.scenario;
        let bad = |field: &str, message: String| Err(FieldError::new(field.to_owned(), message));
        if s.name.trim().is_empty() {
            return bad("scenario.name", "is empty: expected a name".into());
        }
        if !(s.duration.is_finite() && s.duration > 0.0 && s.duration <= 1e9) {
            return bad("scenario.duration", format!("is {}: expected seconds in (0, 1e9]", s.duration));
        }
        if !(s.physics_hz.is_finite() && s.physics_hz > 0.0 && s.physics_hz <= 10_000.0) {
            return bad("scenario.physics_hz", format!("is {}: expected a rate in (0, 10000] Hz", s.physics_hz));
        }
        self.ses
            .validate()
            .map_err(|e| FieldError::new(e.field.clone(), format!("is {}: expected {}", e.value, e.expected)))?;
        self.binding
            .validate()
            .map_err(|e| FieldError::new(e.field.clone(), format!("is {}: expected {}", e.value, e.expected)))?;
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
        self.validate_world()?;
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

impl Scenario {
    /// Resolves a path written in the scenario file against the file's folder.
    #[must_use]
    pub fn resolve(&self, path: &Path) -> PathBuf {
        if path.is_absolute() {
            path.to_owned()
        } else {
            self.path.parent().unwrap_or_else(|| Path::new(".")).join(path)
        }
    }

    fn validate_world(&self) -> Result<(), FieldError> {
        let bad = |field: String, message: String| Err(FieldError::new(field, message));
        let finite3 = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
        if let Some(robot) = &self.robot {
            if robot.head.pan.len() != robot.head.tilt.len() {
                return bad("robot.head.tilt".into(), "expected one tilt joint for every pan joint".into());
            }
            let mut vectors = vec![
                ("robot.ses_frame_offset".to_owned(), robot.ses_frame_offset),
                ("robot.ses_frame_rpy".to_owned(), robot.ses_frame_rpy),
                ("robot.pose.position".to_owned(), robot.pose.position),
                ("robot.pose.rpy".to_owned(), robot.pose.rpy),
            ];
            for (i, chain) in robot.head.chain.iter().enumerate() {
                vectors.push((format!("robot.head.chain[{i}].camera_offset"), chain.camera_offset));
                vectors.push((format!("robot.head.chain[{i}].camera_rpy"), chain.camera_rpy));
            }
            for (field, v) in vectors {
                if v.iter().any(|x| !x.is_finite()) {
                    return bad(field, format!("is {v:?}: expected three finite numbers"));
                }
            }
            if !(robot.gaze.hold.is_finite() && robot.gaze.hold > 0.0) {
                return bad("robot.gaze.hold".into(), format!("is {}: expected seconds > 0", robot.gaze.hold));
            }
            if !(robot.gaze.handover.is_finite() && robot.gaze.handover >= 0.0) {
                return bad("robot.gaze.handover".into(), format!("is {}: expected seconds >= 0", robot.gaze.handover));
            }
            let mut names = std::collections::BTreeSet::new();
            for (i, spm) in robot.spm.iter().enumerate() {
                let field = |f: &str| format!("robot.spm[{i}].{f}");
                if spm.name.is_empty() || !names.insert(spm.name.as_str()) {
                    return bad(field("name"), format!("`{}`: expected a unique, non-empty name", spm.name));
                }
                if spm.sensor.is_empty() {
                    return bad(field("sensor"), "is empty: expected a modality".into());
                }
                if !finite3(&spm.offset) || !finite3(&spm.rpy) {
                    return bad(field("offset"), "expected finite numbers".into());
                }
                if let Some((name, value)) = spm.noise.invalid() {
                    return bad(field(&format!("noise.{name}")), format!("is {value}: out of range"));
                }
                let checks: [(&str, Option<f64>, bool); 10] = [
                    ("acquire", Some(spm.acquire), spm.acquire.is_finite() && spm.acquire >= 0.0),
                    ("resolution", spm.resolution, spm.resolution.is_none_or(|x| x.is_finite() && x >= 0.0)),
                    ("bias", Some(spm.bias), spm.bias.is_finite()),
                    ("latency", spm.latency, spm.latency.is_none_or(|x| x.is_finite() && x >= 0.0)),
                    ("jitter", Some(spm.jitter), spm.jitter.is_finite() && spm.jitter >= 0.0),
                    ("age_limit", spm.age_limit, spm.age_limit.is_none_or(|x| x.is_finite() && x > 0.0)),
                    (
                        "detection_probability",
                        Some(spm.detection_probability),
                        (0.0..=1.0).contains(&spm.detection_probability),
                    ),
                    (
                        "false_alarm_rate",
                        Some(spm.false_alarm_rate),
                        spm.false_alarm_rate.is_finite() && (0.0..=1e5).contains(&spm.false_alarm_rate),
                    ),
                    ("fov", Some(spm.fov), spm.fov.is_finite() && spm.fov > 0.0 && spm.fov <= 360.0),
                    ("rate", Some(spm.rate), spm.rate.is_finite() && spm.rate > 0.0 && spm.rate <= 1000.0),
                ];
                for (name, value, ok) in checks {
                    if !ok {
                        return bad(field(name), format!("is {}: out of range", value.unwrap_or(f64::NAN)));
                    }
                }
                if !(spm.range.is_finite() && spm.range > 0.0) {
                    return bad(field("range"), format!("is {}: expected metres > 0", spm.range));
                }
                validate_faults(&spm.faults, &format!("robot.spm[{i}].faults"))?;
                if spm.detects.is_proprioceptive() && spm.joints.is_empty() {
                    return bad(field("joints"), "is empty: expected the joints this module reads".into());
                }
                if let Some(x) = spm.threshold
                    && !(x.is_finite() && x >= 0.0)
                {
                    return bad(field("threshold"), format!("is {x}: expected a finite number >= 0"));
                }
            }
            for (i, script) in robot.script.iter().enumerate() {
                if script.points.iter().any(|p| !p.at.is_finite() || !p.position.is_finite()) {
                    return bad(format!("robot.script[{i}].points"), "expected finite times and positions".into());
                }
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, source) in self.sources.iter().enumerate() {
            let field = |f: &str| format!("source[{i}].{f}");
            if source.name.is_empty() || !names.insert(source.name.as_str()) {
                return bad(field("name"), format!("`{}`: expected a unique, non-empty name", source.name));
            }
            let shape_ok = match source.shape {
                ShapeSpec::Sphere { radius } => radius.is_finite() && radius > 0.0,
                ShapeSpec::Box { size } => size.iter().all(|x| x.is_finite() && *x > 0.0),
                ShapeSpec::Cylinder { radius, height } => {
                    radius.is_finite() && radius > 0.0 && height.is_finite() && height > 0.0
                }
            };
            if !shape_ok {
                return bad(field("shape"), "expected finite, positive sizes".into());
            }
            if !finite3(&source.position) {
                return bad(field("position"), "expected finite metres".into());
            }
            for (j, w) in source.path.iter().enumerate() {
                if !w.at.is_finite() || !finite3(&w.position) {
                    return bad(format!("source[{i}].path[{j}]"), "expected a finite time and position".into());
                }
                if j > 0 && w.at < source.path[j - 1].at {
                    return bad(format!("source[{i}].path[{j}].at"), "expected waypoints in time order".into());
                }
            }
            if let Some(wave) = &source.wave
                && !(finite3(&wave.amplitude) && wave.period.is_finite() && wave.period > 0.0)
            {
                return bad(field("wave"), "expected a finite amplitude and a positive period".into());
            }
            if let Some(h) = &source.hinge {
                let axis_norm = h.axis.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(finite3(&h.origin) && finite3(&h.axis) && axis_norm > 1e-9) {
                    return bad(field("hinge"), "expected a finite origin and a non-zero axis".into());
                }
                for (j, a) in h.angles.iter().enumerate() {
                    if !(a.at.is_finite() && a.angle.is_finite()) || (j > 0 && a.at < h.angles[j - 1].at) {
                        return bad(
                            format!("source[{i}].hinge.angles[{j}]"),
                            "expected finite times in order and finite angles".into(),
                        );
                    }
                }
            }
            for (j, iv) in source.sound.iter().chain(source.present.iter()).enumerate() {
                if !(iv.from.is_finite() && iv.to.is_finite() && iv.from <= iv.to) {
                    return bad(format!("source[{i}].sound[{j}]"), "expected finite from <= to".into());
                }
            }
        }
        Ok(())
    }
}

fn validate_faults(f: &FaultSpec, field: &str) -> Result<(), FieldError> {
    let interval_ok = |iv: &Interval| iv.from.is_finite() && iv.to.is_finite() && iv.from <= iv.to;
    for (name, list) in [("dropout", &f.dropout), ("stuck", &f.stuck)] {
        if let Some(j) = list.iter().position(|iv| !interval_ok(iv)) {
            return Err(FieldError::new(format!("{field}.{name}[{j}]"), "expected finite from <= to"));
        }
    }
    for (j, storm) in f.storm.iter().enumerate() {
        if !interval_ok(&Interval { from: storm.from, to: storm.to }) {
            return Err(FieldError::new(format!("{field}.storm[{j}]"), "expected finite from <= to"));
        }
        if !(storm.rate.is_finite() && (0.0..=1e5).contains(&storm.rate)) {
            return Err(FieldError::new(
                format!("{field}.storm[{j}].rate"),
                format!("is {}: expected events/s in [0, 1e5]", storm.rate),
            ));
        }
    }
    for (name, p) in [("non_finite", f.non_finite), ("duplicate", f.duplicate), ("future", f.future)] {
        if !(0.0..=1.0).contains(&p) {
            return Err(FieldError::new(
                format!("{field}.{name}"),
                format!("is {p}: expected a probability in [0, 1]"),
            ));
        }
    }
    if !(f.disorder.is_finite() && f.disorder >= 0.0) {
        return Err(FieldError::new(format!("{field}.disorder"), format!("is {}: expected seconds >= 0", f.disorder)));
    }
    Ok(())
}

/// A float as TOML writes it, exactly (shortest round-trip digits; nan and inf spelled out).
#[must_use]
pub fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        let s = format!("{x:?}");
        if s.contains('.') || s.contains('e') { s } else { format!("{s}.0") }
    }
}

/// A string as a TOML basic string (JSON's escapes are valid TOML).
#[must_use]
pub fn toml_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// Writes one `[[event]]` entry that replays `input` posted at `t`: replaying it goes through
/// the same path and gives the same event.
///
/// # Errors
/// What the writer says.
pub fn write_replay_event(out: &mut impl std::io::Write, t: f64, e: &EventInput) -> std::io::Result<()> {
    writeln!(out, "\n[[event]]")?;
    writeln!(out, "t = {}", toml_float(t))?;
    writeln!(out, "spm = {}", toml_string(&e.spm))?;
    writeln!(out, "sensor = {}", toml_string(&e.sensor))?;
    writeln!(out, "az = {}", toml_float(e.az_deg))?;
    if let Some(el) = e.el_deg {
        writeln!(out, "el = {}", toml_float(el))?;
    }
    if let Some(i) = &e.identifier {
        writeln!(out, "identifier = {}", toml_string(i))?;
    }
    if !e.tags.is_empty() {
        let tags: Vec<String> = e.tags.iter().map(|t| toml_string(t)).collect();
        writeln!(out, "tags = [{}]", tags.join(", "))?;
    }
    writeln!(out, "confidence = {}", toml_float(e.confidence))?;
    writeln!(out, "latency = {}", toml_float(e.latency_secs))?;
    writeln!(out, "age_limit = {}", toml_float(e.age_limit_secs))?;
    if let Some(r) = e.range_m {
        writeln!(out, "range = {}", toml_float(r))?;
    }
    if let Some(s) = &e.source {
        writeln!(out, "source = {}", toml_string(s))?;
    }
    if !e.attributes.is_empty() {
        let pairs: Vec<String> =
            e.attributes.iter().map(|(k, v)| format!("{} = {}", toml_string(k), toml_string(v))).collect();
        writeln!(out, "attributes = {{ {} }}", pairs.join(", "))?;
    }
    Ok(())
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

    #[test]
    fn the_constructors_give_what_a_file_of_only_the_required_fields_gives() {
        let text = r#"
[scenario]
name = "c"
duration = 5.0

[robot]
urdf = "r.urdf"

[[robot.spm]]
name = "s"
sensor = "ir"
detects = "motion"
link = "l"

[[source]]
name = "p"
kind = "person"

[[task]]
name = "t"
words = ["person"]
"#;
        let parsed = Scenario::parse(text, Path::new("/nowhere/c.toml")).unwrap();
        assert_eq!(parsed.scenario, ScenarioSection::new("c", 5.0));
        let robot = parsed.robot.clone().unwrap();
        let mut built = RobotSpec::new(robot.urdf.clone());
        built.spm.push(SpmSpec::new("s", "ir", Detects::Motion, "l"));
        assert_eq!(robot, built);
        assert_eq!(parsed.sources, vec![SourceSpec::new("p", "person")]);
        assert_eq!(parsed.tasks, vec![TaskSpec::new("t", vec!["person".into()], 0.0)]);
    }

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
        // The frequency is a validated type: refused as it is read, at its line.
        let e = err(&SMALLEST.replace("frequency = 14", "frequency = 0"));
        assert!(e.to_string().starts_with("s.toml:8:13:"), "{e}");
        assert!(e.to_string().contains("ses.frequency: dome frequency 0 is out of range: expected 1..=256"), "{e}");
        // A wrong type names its field too, in a table and in an array of tables.
        let e = err(&SMALLEST.replace("max_edges = 2", "max_edges = \"two\""));
        assert!(e.to_string().starts_with("s.toml:9:13: ses.max_edges: invalid type: string \"two\""), "{e}");
        let e = err(&SMALLEST.replace("az = 20.0", "az = \"north\""));
        assert!(e.to_string().contains("event[0].az: invalid type"), "{e}");
    }

    #[test]
    fn a_misspelt_field_suggests_the_nearest_valid_name() {
        let e = err(&SMALLEST.replace("frequency = 14", "frequncy = 14"));
        assert!(e.to_string().starts_with("s.toml:8:1: ses.frequncy: unknown field `frequncy`"), "{e}");
        assert!(e.to_string().ends_with("did you mean `frequency`?"), "{e}");
        let e = err(&SMALLEST.replace("frequency = 14", "zzz = 14"));
        assert!(!e.to_string().contains("did you mean"), "nothing is near `zzz`: {e}");
    }

    #[test]
    fn syntax_errors_point_at_the_line() {
        let e = err("[scenario]\nname = \"x\"\nduration = = 3\n");
        assert!(e.to_string().starts_with("s.toml:3:"), "{e}");
    }
}
