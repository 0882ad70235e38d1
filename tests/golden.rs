//! Golden digests of two results streams: the demo scenario (the whole simulation in the loop)
//! and a replay of recorded events with other attention options (the SES alone). A change
//! that alters what the testbed computes changes a digest and fails here, so a refactor that
//! was meant to change nothing is seen to. When a change of behaviour is intended, run the
//! test, take the new digest it prints, and say in the commit message why the stream changed.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::Path;

use ses_testbed::ses_sim::runner::{self, NoObserver};
use ses_testbed::ses_sim::scenario::Scenario;
use sha2::{Digest, Sha256};

/// The stream of `path` at its own seed, less the summary's wall-clock figure, hashed.
fn digest(path: &str) -> (String, usize) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = Scenario::load(&root.join(path)).unwrap();
    let mut out = Vec::new();
    runner::run(&scenario, scenario.scenario.seed, None, &mut out, &mut NoObserver).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut hasher = Sha256::new();
    let mut lines = 0;
    for line in text.lines() {
        // The lines as written, bit for bit; only the summary is re-encoded, without its
        // wall-clock figure (a parse and re-encoding of the other lines would hash what the
        // JSON parser rounds, not what the testbed wrote).
        if line.starts_with(r#"{"kind":"summary""#) {
            let mut value: serde_json::Value = serde_json::from_str(line).unwrap();
            value.as_object_mut().unwrap().remove("wall_clock_secs");
            hasher.update(serde_json::to_string(&value).unwrap().as_bytes());
        } else {
            hasher.update(line.as_bytes());
        }
        hasher.update(b"\n");
        lines += 1;
    }
    let hex = hasher.finalize().iter().map(|b| format!("{b:02x}")).collect();
    (hex, lines)
}

fn check(path: &str, expected: &str) {
    let (found, lines) = digest(path);
    assert_eq!(
        found, expected,
        "the results stream of {path} ({lines} lines) changed; if that is intended, put the new digest \
         here and say why in the commit message"
    );
}

#[test]
fn the_demo_scenarios_stream_is_unchanged() {
    check("scenarios/demo.toml", "68b1e12981003ed7f76494374e736c002b4c5747a3f202d8bcddd273bbe5593a");
}

#[test]
fn a_replay_of_the_demos_events_is_unchanged() {
    check("tests/golden/demo-events.toml", "81f99297d7afed9c8540ff4e79060497b1aad22445b05f9baf7d559ead1f1343");
}
