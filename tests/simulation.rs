//! The simulation in the loop, through its public API: a simulated ISAC whose synthetic SPMs
//! feed the SES, asserted on the results stream against ground truth (issue 3).

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::Path;

use serde_json::Value;
use ses_testbed::ses_sim::runner::{self, NoObserver};
use ses_testbed::ses_sim::scenario::Scenario;

/// A scenario file placed at the repository root, so `../`-free paths resolve.
fn scenario(body: &str) -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = format!(
        r#"
[scenario]
name = "test"
duration = 8.0
seed = 3

[ses]
one_d = "horizon"

[robot]
urdf = "robots/isac.urdf"

[robot.head]
controller = "fixed"
pan = ["l_pan", "r_pan"]
tilt = ["l_tilt", "r_tilt"]

[[robot.spm]]
name = "sound_localization"
sensor = "sound"
detects = "sound"
link = "base_link"

[[robot.spm]]
name = "face_detection"
sensor = "visual"
detects = "face"
link = "l_camera_link"
fov = 60.0
rate = 5.0
tags = ["person"]

{body}
"#
    );
    Scenario::parse(&text, &root.join("test.toml")).expect("a valid scenario")
}

fn run(s: &Scenario, seed: u64) -> Vec<Value> {
    let mut out = Vec::new();
    runner::run(s, seed, None, &mut out, &mut NoObserver).expect("the run succeeds");
    String::from_utf8(out).expect("UTF-8").lines().map(|l| serde_json::from_str(l).expect("JSON")).collect()
}

fn kind<'a>(lines: &'a [Value], kind: &str) -> Vec<&'a Value> {
    lines.iter().filter(|v| v["kind"] == kind).collect()
}

const PERSON: &str = r#"
[[source]]
name = "kim"
kind = "person"
face = "kim"
shape = { type = "sphere", radius = 0.12 }
position = [1.5, 0.4, 0.1]
sound = [{ from = 1.0, to = 8.0 }]
"#;

#[test]
fn a_seen_and_heard_person_becomes_the_focus_and_is_bound() {
    // The sound module mislocates the person by a bias drawn per run (ISAC's 7.9 deg on
    // average): in most runs the focus is at the person and the sound lands near enough to
    // the face to be bound with it.
    let bound = (0..10).filter(|&seed| seen_and_heard(seed)).count();
    assert!(bound >= 7, "focused and bound in {bound} of 10 runs");
}

/// Whether the run with `seed` ends with the focus at the person and binds its face with its
/// sound (every event is the person's in any case).
fn seen_and_heard(seed: u64) -> bool {
    let lines = run(&scenario(PERSON), seed);
    let events = kind(&lines, "event");
    assert!(events.iter().any(|e| e["spm"] == "face_detection" && e["identifier"] == "kim"));
    assert!(events.iter().any(|e| e["spm"] == "sound_localization" && e["el"].is_null()));
    assert!(events.iter().all(|e| e["source"] == "kim"), "no false alarms configured");
    let person_az = 0.4_f64.atan2(1.5).to_degrees();
    let foa = kind(&lines, "foa");
    let last = foa.last().expect("a focus");
    if (last["az"].as_f64().unwrap() - person_az).abs() >= 8.0 {
        // The sound, read far off, can outweigh the face: not this run's focus.
        return false;
    }
    let binding = kind(&lines, "binding").into_iter().rev().find(|b| !b["events"].as_array().unwrap().is_empty());
    let bound: Vec<u64> =
        binding.expect("a binding")["events"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    let spm_of = |id: u64| events.iter().find(|e| e["id"] == id).map(|e| e["spm"].as_str().unwrap().to_owned());
    let spms: Vec<String> = bound.iter().filter_map(|&id| spm_of(id)).collect();
    spms.iter().any(|s| s == "face_detection") && spms.iter().any(|s| s == "sound_localization")
}

#[test]
fn an_occluder_hides_a_source_from_the_cameras_but_not_from_the_microphones() {
    let wall = r#"
[[source]]
name = "screen"
kind = "occluder"
shape = { type = "box", size = [0.05, 1.0, 1.0] }
position = [0.8, 0.2, 0.1]
"#;
    let seen = run(&scenario(PERSON), 3);
    let hidden = run(&scenario(&format!("{PERSON}{wall}")), 3);
    let faces = |lines: &[Value]| kind(lines, "event").iter().filter(|e| e["spm"] == "face_detection").count();
    let sounds = |lines: &[Value]| kind(lines, "event").iter().filter(|e| e["spm"] == "sound_localization").count();
    assert!(faces(&seen) > 10, "{}", faces(&seen));
    assert_eq!(faces(&hidden), 0, "the screen blocks the camera's line of sight");
    assert_eq!(sounds(&hidden), sounds(&seen), "sound goes round it");
}

#[test]
fn latency_shows_up_in_t_detect() {
    let lines = run(&scenario(PERSON), 3);
    for e in kind(&lines, "event") {
        let lag = e["t"].as_f64().unwrap() - e["t_detect"].as_f64().unwrap();
        let nominal = if e["spm"] == "face_detection" { 0.8 } else { 0.2 };
        assert!((lag - nominal).abs() < 1e-9, "t - t_detect is the SPM's nominal latency: {lag}");
    }
    // The true detection (sampling) time differs from t_detect by the latency jitter only
    // (0.02 s standard deviation by default).
    struct Sampled(Vec<f64>);
    impl runner::Observer for Sampled {
        fn input(&mut self, t: f64, input: &ses_testbed::ses_core::EventInput) {
            let sampled: f64 = input.attributes["t_sampled"].parse().unwrap();
            self.0.push(t - input.latency_secs - sampled);
        }
    }
    let mut observer = Sampled(Vec::new());
    runner::run(&scenario(PERSON), 3, None, std::io::sink(), &mut observer).unwrap();
    let errors = observer.0;
    assert!(errors.len() > 20);
    assert!(errors.iter().all(|e| e.abs() < 0.1), "{errors:?}");
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    assert!((0.01..0.03).contains(&rms), "jitter rms {rms}");
}

#[test]
fn the_same_seed_gives_the_same_stream_and_another_seed_another() {
    let s = scenario(&format!(
        "{PERSON}\n[[robot.spm]]\nname = \"ir\"\nsensor = \"ir\"\ndetects = \"motion\"\nlink = \"ir_center_link\"\nfalse_alarm_rate = 2.0\n"
    ));
    let strip = |lines: Vec<Value>| -> Vec<String> {
        lines.into_iter().filter(|v| v["kind"] != "summary").map(|v| v.to_string()).collect()
    };
    let a = strip(run(&s, 11));
    let b = strip(run(&s, 11));
    let c = strip(run(&s, 12));
    assert_eq!(a, b);
    assert_ne!(a, c, "false alarms and noise follow the seed");
}

#[test]
fn adding_an_spm_does_not_change_what_the_others_report() {
    let base = scenario(PERSON);
    let more = scenario(&format!(
        "{PERSON}\n[[robot.spm]]\nname = \"ir\"\nsensor = \"ir\"\ndetects = \"motion\"\nlink = \"ir_center_link\"\nfalse_alarm_rate = 3.0\n"
    ));
    let faces = |lines: Vec<Value>| -> Vec<(String, String)> {
        kind(&lines, "event")
            .iter()
            .filter(|e| e["spm"] == "face_detection")
            .map(|e| (e["az"].to_string(), e["t_detect"].to_string()))
            .collect()
    };
    assert_eq!(faces(run(&base, 5)), faces(run(&more, 5)));
}

#[test]
fn a_sensor_on_a_link_that_does_not_exist_is_an_error_naming_it() {
    let s = scenario("[[robot.spm]]\nname = \"x\"\nsensor = \"ir\"\ndetects = \"motion\"\nlink = \"no_such_link\"\n");
    let err = runner::run(&s, 1, None, std::io::sink(), &mut NoObserver).unwrap_err().to_string();
    assert!(err.contains("robot.spm[2].link") && err.contains("no_such_link"), "{err}");
}

#[test]
fn the_head_follows_the_focus() {
    let mut s = scenario(PERSON);
    s.robot.as_mut().unwrap().head.controller = ses_testbed::ses_sim::scenario::HeadController::Follow;
    let mut sim = ses_testbed::ses_sim::sim::Simulation::new(&s, 1).unwrap();
    let focus = ses_testbed::ses_core::Focus {
        t: 0.0,
        node: ses_testbed::ses_core::NodeId::try_from(0).unwrap(),
        az_deg: 30.0,
        el_deg: 10.0,
        salience: 1.0,
        contributors: Vec::new(),
    };
    sim.on_focus(Some(&focus));
    let dt = sim.timestep_secs();
    for i in 1..=480 {
        sim.step(f64::from(i) * dt).unwrap();
    }
    let pan = sim.joint_position_deg("l_pan").unwrap();
    let tilt = sim.joint_position_deg("l_tilt").unwrap();
    assert!((pan - 30.0).abs() < 0.5 && (tilt - 10.0).abs() < 0.5, "pan {pan} tilt {tilt}");
}

#[test]
fn a_module_with_an_acquisition_time_reports_a_source_only_after_it_has_stayed_in_view() {
    let face_times = |acquire: f64| -> Vec<f64> {
        let mut s = scenario(
            r#"
[[source]]
name = "kim"
kind = "person"
face = "kim"
shape = { type = "sphere", radius = 0.12 }
position = [1.5, 0.2, 0.1]
present = { from = 1.0, to = 3.0 }

[[source]]
name = "lee"
kind = "person"
face = "lee"
shape = { type = "sphere", radius = 0.12 }
position = [1.5, -0.2, 0.1]
present = { from = 2.0, to = 7.0 }
"#,
        );
        let robot = s.robot.as_mut().unwrap();
        robot.spm.iter_mut().filter(|m| m.name == "face_detection").for_each(|m| m.acquire = acquire);
        let lines = run(&s, 1);
        let firsts = ["kim", "lee"].map(|who| {
            kind(&lines, "event")
                .iter()
                .filter(|e| e["source"] == who && e["spm"] == "face_detection")
                .map(|e| e["t_detect"].as_f64().unwrap())
                .fold(f64::INFINITY, f64::min)
        });
        firsts.to_vec()
    };
    let at_once = face_times(0.0);
    assert!(at_once[0] < 1.3 && at_once[1] < 2.3, "seen as they appear: {at_once:?}");
    let late = face_times(1.5);
    // Each person is reported 1.5 s after it appears (to the next 5-Hz sample), not before.
    assert!((2.5..2.8).contains(&late[0]), "{late:?}");
    assert!((3.5..3.8).contains(&late[1]), "{late:?}");
    // Kim is in view for 2 s: with 2.5 s to acquire, Kim is never reported.
    assert!(face_times(2.5)[0].is_infinite());
}
