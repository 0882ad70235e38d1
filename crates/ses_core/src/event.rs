//! Events as SPMs post them, and as the SES stores them (the seed's SES table, Fig. 5).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use ses_dome::NodeId;

/// Identifier of a registered event. Ids increase in posting order and are never reused;
/// the SES hands them out. A raw number read back (from a results stream, a database, a
/// wire message) becomes one with `EventId::try_from`.
///
/// # Example
/// ```
/// use ses_core::EventId;
/// let id = EventId::try_from(17).unwrap();
/// assert_eq!(id.get(), 17);
/// assert!(EventId::try_from(u64::MAX).is_err(), "reserved");
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "u64", into = "u64")]
pub struct EventId(u64);

impl EventId {
    /// The SES's own id `raw` (never `u64::MAX`).
    pub(crate) const fn new(raw: u64) -> Self {
        Self(raw)
    }

    /// The id as a number.
    #[must_use]
    pub const fn get(self) -> u64 {
        self.0
    }
}

/// `u64::MAX`, the one number that is not an event id (the SES keeps it for itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{0} is not an event id: u64::MAX is reserved")]
pub struct ReservedEventId(pub u64);

impl TryFrom<u64> for EventId {
    type Error = ReservedEventId;

    fn try_from(raw: u64) -> Result<Self, ReservedEventId> {
        if raw == u64::MAX { Err(ReservedEventId(raw)) } else { Ok(Self(raw)) }
    }
}

impl From<EventId> for u64 {
    fn from(id: EventId) -> u64 {
        id.0
    }
}

impl std::fmt::Display for EventId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// What a sensory processing module posts. Build one with [`EventInput::new`] and the
/// `with_*` setters, or fill the fields directly.
///
/// # Example
/// ```
/// use ses_core::EventInput;
/// let face = EventInput::new("face_detection", "visual", 20.0, Some(5.0))
///     .with_identifier("kim")
///     .with_tags(["face", "person"])
///     .with_latency(0.8)
///     .with_age_limit(60.0);
/// assert_eq!(face.tags.len(), 2);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventInput {
    /// Module name, e.g. `"ir_motion"`.
    pub spm: String,
    /// Modality, e.g. `"ir"`, `"visual"`, `"sound"`, `"hand"`, `"arm"`.
    pub sensor: String,
    /// Optional identity, e.g. `"kim"` or `"green"`.
    pub identifier: Option<String>,
    /// Words describing the event, e.g. `face`, `person`.
    pub tags: Vec<String>,
    /// Azimuth in degrees in the SES frame (wrapped into (-180, 180]).
    pub az_deg: f64,
    /// Elevation in degrees, [-90, 90]; `None` for one-dimensional sensors.
    pub el_deg: Option<f64>,
    /// Range in metres, when the sensor knows it.
    pub range_m: Option<f64>,
    /// Camera vergence angle in degrees, when a stereo head reports one.
    pub verge_deg: Option<f64>,
    /// Detection confidence in [0, 1] (default 1).
    pub confidence: f64,
    /// Seconds between detection and posting; `t_detect = t_posted - latency`.
    pub latency_secs: f64,
    /// Age limit `L_e` in seconds: the event expires when `(t - t_detect) / L_e >= 1`.
    pub age_limit_secs: f64,
    /// Free key-value attributes.
    pub attributes: BTreeMap<String, String>,
    /// Ground truth for scoring: the name of the source that caused the event, `None` for a
    /// false alarm or unknown. Attention and binding never read it.
    pub source: Option<String>,
}

impl EventInput {
    /// An event with the given module, modality and direction, confidence 1, no latency and
    /// an age limit of 30 s.
    #[must_use]
    pub fn new(spm: impl Into<String>, sensor: impl Into<String>, az_deg: f64, el_deg: Option<f64>) -> Self {
        Self {
            spm: spm.into(),
            sensor: sensor.into(),
            identifier: None,
            tags: Vec::new(),
            az_deg,
            el_deg,
            range_m: None,
            verge_deg: None,
            confidence: 1.0,
            latency_secs: 0.0,
            age_limit_secs: 30.0,
            attributes: BTreeMap::new(),
            source: None,
        }
    }

    /// Sets the identifier.
    #[must_use]
    pub fn with_identifier(mut self, identifier: impl Into<String>) -> Self {
        self.identifier = Some(identifier.into());
        self
    }

    /// Sets the tags.
    #[must_use]
    pub fn with_tags<S: Into<String>>(mut self, tags: impl IntoIterator<Item = S>) -> Self {
        self.tags = tags.into_iter().map(Into::into).collect();
        self
    }

    /// Sets the latency in seconds.
    #[must_use]
    pub fn with_latency(mut self, latency_secs: f64) -> Self {
        self.latency_secs = latency_secs;
        self
    }

    /// Sets the age limit in seconds.
    #[must_use]
    pub fn with_age_limit(mut self, age_limit_secs: f64) -> Self {
        self.age_limit_secs = age_limit_secs;
        self
    }

    /// Sets the confidence.
    #[must_use]
    pub fn with_confidence(mut self, confidence: f64) -> Self {
        self.confidence = confidence;
        self
    }

    /// Sets the ground-truth source name.
    #[must_use]
    pub fn with_source(mut self, source: impl Into<String>) -> Self {
        self.source = Some(source.into());
        self
    }

    /// The refusal [`crate::Ses::post`] would give this input posted at `t_posted`, without
    /// posting it: lets a caller check a whole batch before storing any of it.
    ///
    /// # Errors
    /// The [`Rejection`] `post` would return (its clock checks aside: whether `t_posted` is
    /// a valid next time for an SES is the SES's to say).
    pub fn check(&self, t_posted: f64) -> Result<(), Rejection> {
        validate(self, t_posted)
    }
}

/// A registered event (a row of the SES table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// The event's id.
    pub id: EventId,
    /// Module name.
    pub spm: String,
    /// Modality.
    pub sensor: String,
    /// Optional identity.
    pub identifier: Option<String>,
    /// Descriptive words, sorted and without duplicates.
    pub tags: Vec<String>,
    /// The actual azimuth in degrees, wrapped into (-180, 180].
    pub az_deg: f64,
    /// The actual elevation in degrees, `None` for one-dimensional events.
    pub el_deg: Option<f64>,
    /// Range in metres.
    pub range_m: Option<f64>,
    /// Vergence in degrees.
    pub verge_deg: Option<f64>,
    /// Confidence in [0, 1].
    pub confidence: f64,
    /// Detection time: the event's timestamp, seconds.
    pub t_detect: f64,
    /// Posting time, seconds.
    pub t_posted: f64,
    /// Age limit in seconds (binding rules may change it while the event lives).
    pub age_limit_secs: f64,
    /// Registration node (for one-dimensional events, the node at el = 0).
    pub node: NodeId,
    /// Free attributes.
    pub attributes: BTreeMap<String, String>,
    /// Ground-truth source name.
    pub source: Option<String>,
    /// Habituation count `S` the pre-filter assigned.
    pub habituation_count: u32,
    /// Habituation value `H = exp(-b_H * S)` the pre-filter assigned.
    pub habituation: f64,
    /// Whether binding found this habitual event co-occurring with others and boosted its
    /// incidence to `1 / H` (the habit-boost salience form, eq 6.3).
    pub boosted: bool,
}

impl Event {
    /// `Age(e, t) = (t - t_detect) / L_e` (eq 4.5); the event has expired at `Age >= 1`.
    #[must_use]
    #[inline]
    pub fn age(&self, t: f64) -> f64 {
        age(t, self.t_detect, self.age_limit_secs)
    }

    /// Whether the event carries `word` as its spm, sensor, identifier or one of its tags.
    #[must_use]
    pub fn has_word(&self, word: &str) -> bool {
        self.spm == word
            || self.sensor == word
            || self.identifier.as_deref() == Some(word)
            || self.tags.binary_search_by(|t| t.as_str().cmp(word)).is_ok()
    }
}

/// Shortest age limit accepted, seconds.
pub const MIN_AGE_LIMIT_SECS: f64 = 1e-6;
/// Longest age limit accepted, seconds.
pub const MAX_AGE_LIMIT_SECS: f64 = 1e12;

/// The single definition of age used for purging and for every check of it.
#[inline]
pub(crate) fn age(t: f64, t_detect: f64, age_limit_secs: f64) -> f64 {
    (t - t_detect) / age_limit_secs
}

/// Why an input was refused: what an SPM reported cannot be stored (spec 3). Refusals are
/// counted ([`crate::Ses::rejected`]), reported on the results stream, and leave the store
/// untouched. A mistake in the call itself is a [`UsageError`] instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Rejection {
    /// A required text field is empty.
    #[error("field `{field}` is empty")]
    EmptyField {
        /// The field.
        field: &'static str,
    },
    /// A number is NaN or infinite.
    #[error("field `{field}` is {value}: expected a finite number")]
    NotFinite {
        /// The field.
        field: &'static str,
        /// The value, printed.
        value: String,
    },
    /// A number is outside its range.
    #[error("field `{field}` is {value}: expected {expected}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
    /// The event was detected after the SES's current time.
    #[error("t_detect {t_detect} is in the future of the SES clock {now}")]
    Future {
        /// Detection time of the refused event.
        t_detect: f64,
        /// The SES's time.
        now: f64,
    },
    /// The event was already expired when it arrived (latency >= age limit).
    #[error("the event expired before it was posted (latency {latency_secs} s >= age limit {age_limit_secs} s)")]
    ExpiredOnArrival {
        /// Latency.
        latency_secs: f64,
        /// Age limit.
        age_limit_secs: f64,
    },
}

impl Rejection {
    /// A short stable name of the kind of refusal, for counting and for the results stream.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::EmptyField { .. } => "empty_field",
            Self::NotFinite { .. } => "not_finite",
            Self::OutOfRange { .. } => "out_of_range",
            Self::Future { .. } => "future",
            Self::ExpiredOnArrival { .. } => "expired_on_arrival",
        }
    }
}

/// A call the SES cannot carry out as asked: the caller's mistake (its clock, a name or id
/// it does not hold, a value out of range), not a refused input. Nothing changes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UsageError {
    /// The caller's clock went backwards.
    #[error("time {t} is before the SES clock {now}: time must not go backwards")]
    ClockBackwards {
        /// The refused time.
        t: f64,
        /// The SES's time.
        now: f64,
    },
    /// A time that is not finite or beyond [`crate::MAX_TIME_SECS`].
    #[error("time {t} is not a number of seconds within +-1e12")]
    BadTime {
        /// The refused time.
        t: f64,
    },
    /// A task name the task table does not hold.
    #[error("unknown task `{name}`")]
    UnknownTask {
        /// The name.
        name: String,
    },
    /// An event id the SES does not hold (expired, or never registered).
    #[error("no live event with id {0}")]
    UnknownEvent(EventId),
    /// An argument outside its range.
    #[error("`{field}` is {value}: expected {expected}")]
    BadValue {
        /// The argument.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
}

impl UsageError {
    /// A short stable name of the kind of error, as [`Rejection::kind`].
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::ClockBackwards { .. } => "clock_backwards",
            Self::BadTime { .. } => "bad_time",
            Self::UnknownTask { .. } => "unknown_task",
            Self::UnknownEvent(_) => "unknown_event",
            Self::BadValue { .. } => "out_of_range",
        }
    }
}

/// Why [`crate::Ses::post`] stored nothing: the input was refused, or the call was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PostError {
    /// The input was refused (counted).
    #[error(transparent)]
    Rejected(#[from] Rejection),
    /// The call was wrong (its time).
    #[error(transparent)]
    Usage(#[from] UsageError),
}

impl PostError {
    /// The kind of the refusal or error ([`Rejection::kind`], [`UsageError::kind`]).
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Rejected(r) => r.kind(),
            Self::Usage(u) => u.kind(),
        }
    }
}

/// Refused inputs counted by kind (see [`Rejection::kind`] for the names).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct RejectionCounts {
    /// [`Rejection::EmptyField`].
    pub empty_field: u64,
    /// [`Rejection::NotFinite`].
    pub not_finite: u64,
    /// [`Rejection::OutOfRange`].
    pub out_of_range: u64,
    /// [`Rejection::Future`].
    pub future: u64,
    /// [`Rejection::ExpiredOnArrival`].
    pub expired_on_arrival: u64,
}

impl RejectionCounts {
    /// Counts one refusal.
    pub(crate) fn count(&mut self, rejection: &Rejection) {
        let counter = match rejection {
            Rejection::EmptyField { .. } => &mut self.empty_field,
            Rejection::NotFinite { .. } => &mut self.not_finite,
            Rejection::OutOfRange { .. } => &mut self.out_of_range,
            Rejection::Future { .. } => &mut self.future,
            Rejection::ExpiredOnArrival { .. } => &mut self.expired_on_arrival,
        };
        *counter += 1;
    }

    /// Every refusal counted.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.iter().map(|(_, n)| n).sum()
    }

    /// Each kind's name (as [`Rejection::kind`] gives it) with its count, in a fixed order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, u64)> {
        [
            ("empty_field", self.empty_field),
            ("not_finite", self.not_finite),
            ("out_of_range", self.out_of_range),
            ("future", self.future),
            ("expired_on_arrival", self.expired_on_arrival),
        ]
        .into_iter()
    }
}

#[inline]
fn finite(field: &'static str, x: f64) -> Result<(), Rejection> {
    if x.is_finite() { Ok(()) } else { Err(not_finite(field, x)) }
}

#[cold]
#[inline(never)]
fn not_finite(field: &'static str, x: f64) -> Rejection {
    Rejection::NotFinite { field, value: x.to_string() }
}

/// Checks an input against the spec's rules (spec 3), given the SES's time `now`.
pub(crate) fn validate(input: &EventInput, now: f64) -> Result<(), Rejection> {
    if input.spm.is_empty() {
        return Err(Rejection::EmptyField { field: "spm" });
    }
    if input.sensor.is_empty() {
        return Err(Rejection::EmptyField { field: "sensor" });
    }
    finite("az", input.az_deg)?;
    if let Some(el) = input.el_deg {
        finite("el", el)?;
        if !(-90.0..=90.0).contains(&el) {
            return Err(Rejection::OutOfRange { field: "el", value: el, expected: "degrees in [-90, 90]" });
        }
    }
    if let Some(r) = input.range_m {
        finite("range", r)?;
        if r < 0.0 {
            return Err(Rejection::OutOfRange { field: "range", value: r, expected: "metres >= 0" });
        }
    }
    if let Some(v) = input.verge_deg {
        finite("verge", v)?;
    }
    finite("confidence", input.confidence)?;
    if !(0.0..=1.0).contains(&input.confidence) {
        return Err(Rejection::OutOfRange {
            field: "confidence",
            value: input.confidence,
            expected: "a number in [0, 1]",
        });
    }
    finite("latency", input.latency_secs)?;
    if input.latency_secs < 0.0 {
        let t_detect = now - input.latency_secs;
        return Err(Rejection::Future { t_detect, now });
    }
    finite("age_limit", input.age_limit_secs)?;
    if !(MIN_AGE_LIMIT_SECS..=MAX_AGE_LIMIT_SECS).contains(&input.age_limit_secs) {
        return Err(Rejection::OutOfRange {
            field: "age_limit",
            value: input.age_limit_secs,
            expected: "seconds in [1e-6, 1e12]",
        });
    }
    let t_detect = now - input.latency_secs;
    if age(now, t_detect, input.age_limit_secs) >= 1.0 {
        return Err(Rejection::ExpiredOnArrival {
            latency_secs: input.latency_secs,
            age_limit_secs: input.age_limit_secs,
        });
    }
    Ok(())
}
