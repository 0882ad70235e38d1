//! Third-party humanoids (public URDFs with their meshes, from PyPI wheels: JVRC-1, iCub,
//! Fourier GR-3, Booster T1, Talos) and our two: in `scenarios/robots/`, a person speaks 50 deg
//! to the robot's left, outside the camera's view. In kinematic and dynamic mode the voice
//! draws the focus, the head turns through the robot's own kinematics, and the camera's face
//! detector sees the person within a few seconds, at the person's true direction. With the
//! head held still it never does, so the turn is what makes it see.
//!
//! The third-party models come from `bash robots/third-party/install.sh`; a robot whose URDF
//! is missing is skipped with a message, unless `SES_HUMANOIDS_REQUIRED` is set (as `.ci/run`
//! sets it), which makes a missing model a failure.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::Path;

use ses_testbed::ses_sim::runner::{self, NoObserver};
use ses_testbed::ses_sim::scenario::Scenario;

/// The face detector's events of a run: (t, az, el).
fn faces(scenario: &Scenario) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    runner::run(scenario, scenario.scenario.seed, None, &mut out, &mut NoObserver).unwrap();
    String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["kind"] == "event" && v["spm"] == "face_detection" && v["identifier"] == "kim")
        .map(|v| (v["t"].as_f64().unwrap(), v["az"].as_f64().unwrap(), v["el"].as_f64().unwrap()))
        .collect()
}

#[test]
fn every_humanoid_turns_its_head_to_a_voice_and_sees_the_speaker() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let required = std::env::var_os("SES_HUMANOIDS_REQUIRED").is_some();
    let mut paths: Vec<_> = std::fs::read_dir(root.join("scenarios/robots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 7, "four third-party humanoids at least, and our two: {paths:?}");
    let mut ran = 0;
    for path in &paths {
        let base = Scenario::load(path).unwrap();
        let urdf = base.resolve(&base.robot.as_ref().unwrap().urdf);
        if !urdf.exists() {
            assert!(
                !required,
                "{}: {} is missing: run bash robots/third-party/install.sh",
                path.display(),
                urdf.display()
            );
            eprintln!("skipped {}: {} is missing (bash robots/third-party/install.sh)", path.display(), urdf.display());
            continue;
        }
        // Where the person truly is, seen from the SES frame: 2 m away at azimuth 50.
        for mode in ["kinematic", "dynamic"] {
            let value = toml::Value::String(mode.into());
            let scenario = base.with_values([("robot.mode", &value)]).unwrap();
            let seen = faces(&scenario);
            let name = format!("{} ({mode})", path.display());
            let (first, az, _) = *seen.first().unwrap_or_else(|| panic!("{name}: the camera never saw the speaker"));
            assert!(
                first > 0.5 && first <= 4.0,
                "{name}: first seen at {first:.2} s, expected within 4 s of the voice"
            );
            assert!((az - 50.0).abs() < 3.0, "{name}: the face was reported at azimuth {az:.1}, truly 50");
            assert!(seen.len() >= 10, "{name}: the camera kept the speaker in view for only {} samples", seen.len());
        }
        let fixed = toml::Value::String("fixed".into());
        let still = base.with_values([("robot.head.controller", &fixed)]).unwrap();
        assert!(faces(&still).is_empty(), "{}: with the head still the speaker is out of view", path.display());
        ran += 1;
    }
    assert!(ran >= 2, "at least our own two robots ran");
}
