//! An event payload as a client puts it on `event/<spm>`: the `[[event]]` fields of a
//! scenario file, with `spm` (default: the key's last chunk) and `t` (default: the service's
//! clock) optional.
//!
//! [`fast`] reads a well-formed payload straight into its fields. Anything it refuses goes to
//! the service's careful path, which reads the payload as JSON first and names what is wrong
//! with it, so a refusal says the same whichever path saw the payload first.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use ses_sim::scenario::ReplayEvent;

/// [`ReplayEvent`]'s fields with `t` and `spm` optional. A test checks that the two have the
/// same fields.
#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct WireEvent {
    // Absent: the default; present, it must be a value (a `null` goes the careful way, which
    // refuses it, as a scenario file would).
    #[serde(default, deserialize_with = "present")]
    t: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    spm: Option<String>,
    sensor: String,
    az: f64,
    el: Option<f64>,
    identifier: Option<String>,
    #[serde(default)]
    tags: Vec<String>,
    #[serde(default = "one")]
    confidence: f64,
    #[serde(default)]
    latency: f64,
    #[serde(default = "thirty")]
    age_limit: f64,
    range: Option<f64>,
    source: Option<String>,
    #[serde(default)]
    attributes: BTreeMap<String, String>,
}

fn present<'de, D: serde::Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

fn one() -> f64 {
    1.0
}

fn thirty() -> f64 {
    30.0
}

/// The event of a well-formed payload, its `spm` defaulting to `spm` and its `t` to `now`;
/// `None` when the payload is not (the careful path then says why).
pub(crate) fn fast(payload: &[u8], spm: &str, now: f64) -> Option<(f64, ReplayEvent)> {
    // serde reads a struct from a JSON array too (its fields in order): the wire's is an
    // object, and the careful path says so.
    if payload.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        return None;
    }
    let w: WireEvent = serde_json::from_slice(payload).ok()?;
    let t = w.t.unwrap_or(now);
    if !t.is_finite() {
        return None;
    }
    let event = ReplayEvent {
        t,
        spm: w.spm.unwrap_or_else(|| spm.to_owned()),
        sensor: w.sensor,
        az: w.az,
        el: w.el,
        identifier: w.identifier,
        tags: w.tags,
        confidence: w.confidence,
        latency: w.latency,
        age_limit: w.age_limit,
        range: w.range,
        source: w.source,
        attributes: w.attributes,
    };
    Some((t, event))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a test fails loudly on purpose
mod tests {
    use super::*;

    fn fields<T: Serialize>(value: &T) -> Vec<String> {
        let serde_json::Value::Object(map) = serde_json::to_value(value).unwrap() else { panic!("not an object") };
        map.keys().cloned().collect()
    }

    /// The wire payload has exactly the `[[event]]` fields, so the two cannot drift apart.
    #[test]
    fn the_wire_event_has_the_replay_events_fields() {
        let (_, event) = fast(br#"{"sensor": "ir", "az": 1.0}"#, "ir_motion", 2.5).unwrap();
        let wire: WireEvent = serde_json::from_slice(br#"{"sensor": "ir", "az": 1.0}"#).unwrap();
        assert_eq!(fields(&wire), fields(&event));
    }

    /// Defaults as a scenario file's: the key's SPM, the clock's time, confidence 1, age 30 s;
    /// given values win; a bad payload is left to the careful path.
    #[test]
    fn defaults_and_refusals() {
        let (t, e) = fast(br#"{"sensor": "ir", "az": 1.0}"#, "ir_motion", 2.5).unwrap();
        assert_eq!((t, e.t, e.spm.as_str(), e.confidence, e.age_limit), (2.5, 2.5, "ir_motion", 1.0, 30.0));
        let (t, e) = fast(br#"{"sensor": "ir", "az": 1.0, "t": 4.0, "spm": "other"}"#, "ir_motion", 2.5).unwrap();
        assert_eq!((t, e.spm.as_str()), (4.0, "other"));
        for bad in [
            &br#"{"sensor": "ir"}"#[..],
            br#"{"sensor": "ir", "az": 1.0, "colour": 1}"#,
            br#"{"sensor": "ir", "az": 1.0, "t": null}"#,
            br#"{"sensor": "ir", "az": 1.0, "spm": null}"#,
            b"[1]",
            br#"[0.5, "ir_motion", "ir", 10.0, null, null, [], 1.0, 0.0, 30.0, null, null, {}]"#,
            b"nope",
        ] {
            assert!(fast(bad, "ir", 0.0).is_none(), "{}", String::from_utf8_lossy(bad));
        }
    }
}
