//! Every option of the specification, with its default; all of them reachable from a
//! scenario file (the structs deserialize with unknown keys refused).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use ses_dome::{Frequency, Metric};

/// How incidence decays with an event's age (spec 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Decay {
    /// `I(t) = I(t0) * (1 - Age)` (eq 4.3, default).
    #[default]
    Linear,
    /// `I(t) = I(t0) * exp(-Age)` (eq 4.4).
    ///
    /// Events decay at rates set by their age limits, and rates do not combine: each distinct
    /// age limit among the live events keeps its own accumulator (16 bytes a node of the
    /// dome), and registration and the focus pay once per distinct limit. Meant for a few
    /// limits (one per SPM, one per binding rule), not a different one for every event.
    Exponential,
}

impl Decay {
    /// The decay of incidence at an age: eq 4.3 (`1 - Age`) or eq 4.4 (`exp(-Age)`).
    pub(crate) fn factor(self, age: f64) -> f64 {
        match self {
            Decay::Linear => 1.0 - age,
            Decay::Exponential => (-age).exp(),
        }
    }
}

/// How events with an azimuth but no elevation are spread (spec 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum OneD {
    /// Spread from every distinct nearest node along el in [-45, 10] at the event's azimuth,
    /// with `a_I` halved; registered once at el = 0 (the seed's first design, default).
    #[default]
    Band,
    /// Treat the event as two-dimensional at el = 0 (what the seed switched to).
    Horizon,
    /// The band, its summed spread divided by its largest weight, so that no node gets more
    /// from a one-dimensional event than a two-dimensional one gives its own node (1). The
    /// seed halved a_I "to account for" the band's many nodes; a plain sum still peaks at
    /// 3.5-4 on the N = 14 dome, and an azimuth-only event outweighs a seen one.
    NormalisedBand,
}

impl OneD {
    /// Whether a one-dimensional event spreads along the band (normalised or not).
    #[must_use]
    pub fn is_band(self) -> bool {
        matches!(self, Self::Band | Self::NormalisedBand)
    }
}

/// How incidence, task relevance and habituation combine into salience (spec 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SalienceForm {
    /// `S = (I + TR) * H` (eq 4.8, default).
    #[default]
    Paper,
    /// `S = I * H + TR` (eq 6.2): habituation cannot silence a task-relevant event.
    TrImmune,
    /// `S = I / H + TR` for habitual events that binding found co-occurring, `I * H + TR`
    /// otherwise (eq 6.3).
    HabitBoost,
}

/// How a current task's weight `a_TR` enters a matching event's salience (spec 5). The seed's
/// Table 7 and its Robonaut drill can be read either way: its text does not say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum TaskRelevanceForm {
    /// `TR = a_TR * g(E) * exp(-D^2 / a_I)` added to the incidence (the spec's decision: a_TR is
    /// a weight; default). TR does not decay.
    #[default]
    Additive,
    /// The matching event's incidence multiplied by `a_TR` (when `a_TR > 0`), with no
    /// separate term: `S = a_TR * I * H`. It decays with the incidence.
    Multiplicative,
}

impl TaskRelevanceForm {
    /// The task weight `a_TR` that leaves a matching event's salience as it is without the
    /// task: 0 when the weight adds, 1 when it multiplies.
    #[must_use]
    pub fn neutral_weight(self) -> f64 {
        match self {
            Self::Additive => 0.0,
            Self::Multiplicative => 1.0,
        }
    }
}

/// Habituation of repeated events (spec 5, eq 4.7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct HabituationOptions {
    /// Whether habituation applies at all (default: true).
    pub on: bool,
    /// Habituation rate `b_H` in `H = exp(-b_H * S)` (default: 1.0).
    pub b_h: f64,
    /// Window in seconds within which a repeat counts as habitual (default: 2.0).
    pub window: f64,
    /// Repeats before habituation applies: `H = exp(-b_H * max(0, S - min_repeats))`
    /// (default: 0, the seed's behaviour).
    pub min_repeats: u32,
    /// Width of a confidence band; a change of band resets the count (default: 0.25).
    pub confidence_band: f64,
}

impl HabituationOptions {
    /// The habituation factor `H` after `count` repeats (1 when habituation is off).
    #[must_use]
    pub fn value(&self, count: u32) -> f64 {
        if !self.on {
            return 1.0;
        }
        let effective = count.saturating_sub(self.min_repeats);
        (-self.b_h * f64::from(effective)).exp()
    }
}

impl Default for HabituationOptions {
    fn default() -> Self {
        Self { on: true, b_h: 1.0, window: 2.0, min_repeats: 0, confidence_band: 0.25 }
    }
}

/// Inhibition of return, as the iCub egoSphere has it (beyond the seed; off by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct InhibitionOptions {
    /// Whether inhibition of return applies (default: false).
    pub on: bool,
    /// Seconds the focus must dwell on a node before its region is inhibited (default: 3.0).
    pub dwell: f64,
    /// Seconds the region stays inhibited (default: 5.0).
    pub duration: f64,
    /// Region radius in edges around the dwelt-on node (default: 2).
    pub radius_edges: u32,
    /// Salience in the region is multiplied by `1 - strength` (default: 0.9).
    pub strength: f64,
}

impl Default for InhibitionOptions {
    fn default() -> Self {
        Self { on: false, dwell: 3.0, duration: 5.0, radius_edges: 2, strength: 0.9 }
    }
}

/// Per-SPM settings the attention network and the binder use.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct SpmAttention {
    /// Incidence width `a_I` for this SPM in degrees squared (default: the SES-wide `a_i`).
    pub a_i: Option<f64>,
    /// Standard deviation of this SPM's latency in seconds, used by the gated binder
    /// (default: the binding-wide `default_jitter`).
    pub jitter: Option<f64>,
    /// Degrees within which the pre-filter counts a reading as the same place as the one that
    /// began the SPM's current habituation streak, besides the same node (default: 0, the
    /// spec's "same node" alone). Set it to one quantisation step of the module: a sensor
    /// cannot tell places closer than that apart, so its jitter across a node boundary is not
    /// a new place. One-dimensional events compare azimuths only, so their step is the
    /// resolution; a module that quantises azimuth and elevation can move a step in both at
    /// once (sqrt(2) steps), so about 1.5 times its resolution.
    pub same_place_deg: Option<f64>,
}

/// The attention network's options (`[ses]` in a scenario file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct SesOptions {
    /// Dome frequency N (default: 14, 1962 nodes).
    pub frequency: Frequency,
    /// Distance metric (default: "sphere").
    pub metric: Metric,
    /// Incidence and task relevance spread to nodes within this many edges (default: 2).
    pub max_edges: u32,
    /// Whether incidence is divided by the hop count `E` (eq 4.1; default: true).
    pub edge_factor: bool,
    /// Incidence width `a_I` in degrees squared (default: 200).
    pub a_i: f64,
    /// Decay of incidence (default: "linear").
    pub decay: Decay,
    /// Spread of one-dimensional events (default: "band").
    pub one_d: OneD,
    /// Salience form (default: "paper").
    pub salience: SalienceForm,
    /// How task relevance combines with incidence (default: "additive").
    pub task_relevance: TaskRelevanceForm,
    /// Habituation.
    pub habituation: HabituationOptions,
    /// Attention scans per second (default: 10).
    pub scan_hz: f64,
    /// Inhibition of return (off by default).
    pub inhibition: InhibitionOptions,
    /// Per-SPM overrides, keyed by SPM name.
    pub spm: BTreeMap<String, SpmAttention>,
}

impl Default for SesOptions {
    fn default() -> Self {
        Self {
            frequency: Frequency::SEED,
            metric: Metric::Sphere,
            max_edges: 2,
            edge_factor: true,
            a_i: 200.0,
            decay: Decay::Linear,
            one_d: OneD::Band,
            salience: SalienceForm::Paper,
            task_relevance: TaskRelevanceForm::Additive,
            habituation: HabituationOptions::default(),
            scan_hz: 10.0,
            inhibition: InhibitionOptions::default(),
            spm: BTreeMap::new(),
        }
    }
}

/// Which temporal binder groups the spatially bound events (spec 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum TemporalBinder {
    /// The seed's k-th difference algorithm (Fig. 9) (default: spec 6 makes another binder
    /// the default only once it measurably beats this one on the seed's own experiments).
    #[default]
    Dissertation,
    /// The project's binder: latency-corrected detection times split into groups wherever
    /// consecutive times are further apart than their SPMs' latency jitter allows (capped by
    /// `t_b`), and the group carrying most of the focus's salience wins. It does not yet beat
    /// the seed's binder on temporal binding, and binds nothing in the Lang experiment.
    Gated,
    /// No temporal step: every spatially bound event is bound.
    None,
}

/// A pair of event kinds that cannot share a source (the context evaluator).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ContextRule {
    /// A word matched against spm, sensor, identifier and tags.
    pub a: String,
    /// The other word.
    pub b: String,
}

/// A change of age limit for events bound together (the seed's future work).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AgeRule {
    /// Every word must match some event of the bound group (spm, sensor, identifier or tag);
    /// the special word `"task"` matches a task-relevant event.
    pub when: Vec<String>,
    /// Age limits of the group's events are multiplied by this factor, once per event.
    pub factor: f64,
}

/// The binder's options (`[binding]` in a scenario file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct BindingOptions {
    /// Which temporal binder runs (default: "dissertation", the seed's).
    pub temporal: TemporalBinder,
    /// Temporal binding threshold `T_B` in seconds (default: 3.0).
    pub t_b: f64,
    /// Events contributing less than this share of the focus's salience are not bound
    /// (default: 0, the seed's behaviour).
    pub min_share: f64,
    /// Latency jitter in seconds assumed for SPMs that do not declare one (default: 0.1).
    pub default_jitter: f64,
    /// Gate width in standard deviations of the combined jitter (default: 3.0).
    pub gate_sigmas: f64,
    /// Pairs of event kinds that cannot share a source.
    pub context: Vec<ContextRule>,
    /// Age limits that depend on what was bound (at most [`MAX_AGE_RULES`]).
    pub age_rules: Vec<AgeRule>,
}

impl Default for BindingOptions {
    fn default() -> Self {
        Self {
            temporal: TemporalBinder::Dissertation,
            t_b: 3.0,
            min_share: 0.0,
            default_jitter: 0.1,
            gate_sigmas: 3.0,
            context: Vec::new(),
            age_rules: Vec::new(),
        }
    }
}

/// Most age rules a [`BindingOptions`] may hold: each event records in one 64-bit mask which
/// rules have changed its age limit, so that none applies twice.
pub const MAX_AGE_RULES: usize = 64;

/// Why a set of options was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("option `{field}` is {value}: expected {expected}")]
pub struct OptionError {
    /// Dotted name of the option, as in a scenario file (e.g. `ses.a_i`).
    pub field: String,
    /// The refused value, printed.
    pub value: String,
    /// What would have been accepted.
    pub expected: &'static str,
}

fn check(ok: bool, field: &str, value: impl std::fmt::Display, expected: &'static str) -> Result<(), OptionError> {
    if ok { Ok(()) } else { Err(OptionError { field: field.to_owned(), value: value.to_string(), expected }) }
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

impl SesOptions {
    /// Checks every value against its allowed range.
    ///
    /// # Errors
    /// The first option out of range, named as in a scenario file.
    pub fn validate(&self) -> Result<(), OptionError> {
        check(self.max_edges <= 3 * self.frequency.get(), "ses.max_edges", self.max_edges, "at most 3 * frequency")?;
        check(positive(self.a_i), "ses.a_i", self.a_i, "a positive number of square degrees")?;
        check(positive(self.scan_hz), "ses.scan_hz", self.scan_hz, "a positive rate in Hz")?;
        let h = &self.habituation;
        check(h.b_h.is_finite() && h.b_h >= 0.0, "ses.habituation.b_h", h.b_h, "a finite number >= 0")?;
        check(h.window.is_finite() && h.window >= 0.0, "ses.habituation.window", h.window, "seconds >= 0")?;
        check(positive(h.confidence_band), "ses.habituation.confidence_band", h.confidence_band, "a positive width")?;
        let i = &self.inhibition;
        check(i.dwell.is_finite() && i.dwell >= 0.0, "ses.inhibition.dwell", i.dwell, "seconds >= 0")?;
        check(i.duration.is_finite() && i.duration >= 0.0, "ses.inhibition.duration", i.duration, "seconds >= 0")?;
        check((0.0..=1.0).contains(&i.strength), "ses.inhibition.strength", i.strength, "a number in [0, 1]")?;
        for (name, spm) in &self.spm {
            if let Some(a_i) = spm.a_i {
                check(positive(a_i), &format!("ses.spm.{name}.a_i"), a_i, "a positive number of square degrees")?;
            }
            if let Some(j) = spm.jitter {
                check(j.is_finite() && j >= 0.0, &format!("ses.spm.{name}.jitter"), j, "seconds >= 0")?;
            }
            if let Some(d) = spm.same_place_deg {
                check(
                    d.is_finite() && (0.0..=180.0).contains(&d),
                    &format!("ses.spm.{name}.same_place_deg"),
                    d,
                    "degrees in [0, 180]",
                )?;
            }
        }
        Ok(())
    }
}

impl BindingOptions {
    /// Checks every value against its allowed range.
    ///
    /// # Errors
    /// The first option out of range, named as in a scenario file.
    pub fn validate(&self) -> Result<(), OptionError> {
        check(self.t_b.is_finite() && self.t_b >= 0.0, "binding.t_b", self.t_b, "seconds >= 0")?;
        check((0.0..=1.0).contains(&self.min_share), "binding.min_share", self.min_share, "a share in [0, 1]")?;
        check(
            self.default_jitter.is_finite() && self.default_jitter >= 0.0,
            "binding.default_jitter",
            self.default_jitter,
            "seconds >= 0",
        )?;
        check(positive(self.gate_sigmas), "binding.gate_sigmas", self.gate_sigmas, "a positive number")?;
        check(
            self.age_rules.len() <= MAX_AGE_RULES,
            "binding.age_rules",
            format!("a list of {} rules", self.age_rules.len()),
            "at most 64 rules",
        )?;
        for (i, rule) in self.age_rules.iter().enumerate() {
            check(positive(rule.factor), &format!("binding.age_rules[{i}].factor"), rule.factor, "a positive factor")?;
            check(!rule.when.is_empty(), &format!("binding.age_rules[{i}].when"), "[]", "at least one word")?;
        }
        Ok(())
    }
}
