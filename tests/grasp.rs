//! Grasp events from the simulated robot itself (issue 3): the arm coming to rest, the hand
//! closing and opening, the arm's load rising; and a door turning on its hinge.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::Path;

use serde_json::Value;
use ses_testbed::ses_sim::runner::{self, NoObserver};
use ses_testbed::ses_sim::scenario::Scenario;

fn isac(mode: &str, duration: f64, body: &str) -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = format!(
        r#"
[scenario]
name = "grasp"
duration = {duration:?}
seed = 2

[robot]
urdf = "robots/isac.urdf"
mode = "{mode}"

[robot.head]
controller = "fixed"

{body}
"#
    );
    Scenario::parse(&text, &root.join("grasp.toml")).unwrap()
}

fn run(s: &Scenario) -> Vec<Value> {
    let mut out = Vec::new();
    runner::run(s, 2, None, &mut out, &mut NoObserver).unwrap();
    String::from_utf8(out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn events<'a>(lines: &'a [Value], spm: &str) -> Vec<&'a Value> {
    lines.iter().filter(|l| l["kind"] == "event" && l["spm"] == spm).collect()
}

const REACH: &str = r#"
[[robot.script]]
joint = "r_shoulder_pitch"
points = [{ at = 0.0, position = 0.0 }, { at = 1.0, position = -60.0 }]

[[robot.script]]
joint = "r_gripper"
points = [{ at = 0.0, position = 0.0 }, { at = 3.0, position = 85.0 }, { at = 6.0, position = 0.0 }]

[[robot.spm]]
name = "arm_velocity"
sensor = "arm"
detects = "arm_stopped"
link = "r_palm_proximity_link"
joints = ["r_shoulder_pitch", "r_shoulder_roll", "r_elbow_pitch"]
jitter = 0.0

[[robot.spm]]
name = "hand_state"
sensor = "hand"
detects = "gripper"
link = "r_palm_touch_link"
joints = ["r_gripper"]
jitter = 0.0

[[source]]
name = "wrench"
kind = "wrench"
shape = { type = "box", size = [0.04, 0.04, 0.2] }
position = [0.6, -0.33, -0.45]
"#;

#[test]
fn the_arm_coming_to_rest_is_an_event_at_the_hand() {
    let lines = run(&isac("kinematic", 8.0, REACH));
    let stops = events(&lines, "arm_velocity");
    assert_eq!(stops.len(), 1, "one reach, one stop: {stops:?}");
    let stop = stops[0];
    assert_eq!(stop["identifier"], "arm_stopped");
    // 60 deg at the shoulder's velocity limit (about 1.2-2 rad/s) takes 0.5-0.9 s after t = 1,
    // then the sample and the 0.5 s latency.
    let t_detect = stop["t_detect"].as_f64().unwrap();
    assert!((1.4..=2.2).contains(&t_detect), "detected when the arm stopped: {t_detect}");
    // Reported where the hand is: forward and to the right, below the shoulders.
    let (az, el) = (stop["az"].as_f64().unwrap(), stop["el"].as_f64().unwrap());
    assert!(az < -5.0 && el < 0.0, "at the hand: az {az}, el {el}");
    assert_eq!(stop["source"], "wrench", "what the hand reached is the ground-truth source");
}

#[test]
fn the_hand_closing_and_opening_are_events() {
    let lines = run(&isac("kinematic", 8.0, REACH));
    let hand = events(&lines, "hand_state");
    let ids: Vec<&str> = hand.iter().map(|e| e["identifier"].as_str().unwrap()).collect();
    assert_eq!(ids, ["closed", "opened"]);
    let closed = hand[0]["t_detect"].as_f64().unwrap();
    let opened = hand[1]["t_detect"].as_f64().unwrap();
    assert!((3.0..4.5).contains(&closed) && (6.0..7.5).contains(&opened), "{closed} {opened}");
    assert!(hand[0]["tags"].as_array().unwrap().iter().any(|t| t == "grasp"));
}

#[test]
fn an_arm_under_load_is_a_force_event_in_dynamic_mode() {
    let body = r#"
[[robot.script]]
joint = "r_shoulder_pitch"
points = [{ at = 0.0, position = 0.0 }, { at = 2.0, position = -90.0 }]

[[robot.spm]]
name = "arm_force"
sensor = "force"
detects = "force"
link = "r_wrist_ft_link"
joints = ["r_shoulder_pitch"]
threshold = 5.0
jitter = 0.0
"#;
    let dynamic = run(&isac("dynamic", 5.0, body));
    let force = events(&dynamic, "arm_force");
    // Hanging at rest the shoulder carries no load; raising it (the motor's push, then the
    // arm's weight held forward) is.
    assert!(!force.is_empty() && force.len() <= 3, "{force:?}");
    for e in &force {
        let t = e["t_detect"].as_f64().unwrap();
        assert!((2.0..4.0).contains(&t), "only once the arm starts to rise: {t}");
        assert_eq!(e["identifier"], "force");
    }
    // Kinematic mode exerts no force: the module stays silent.
    let kinematic = run(&isac("kinematic", 5.0, body));
    assert!(events(&kinematic, "arm_force").is_empty());
}

#[test]
fn a_door_on_a_hinge_moves_only_while_it_swings() {
    let body = r#"
[[robot.spm]]
name = "ir_motion_center"
sensor = "ir"
detects = "motion"
link = "ir_center_link"
fov = 90.0
range = 5.0
jitter = 0.0

[[source]]
name = "door"
kind = "door"
shape = { type = "box", size = [0.04, 0.8, 2.0] }
position = [2.0, 0.4, 0.0]
hinge = { origin = [2.0, 0.0, 0.0], angles = [{ at = 2.0, angle = 0.0 }, { at = 4.0, angle = 80.0 }] }
sound = [{ from = 2.0, to = 4.0 }]
"#;
    let scenario = isac("kinematic", 7.0, body);
    let lines = run(&scenario);
    let motion = events(&lines, "ir_motion_center");
    assert!(motion.len() >= 10, "the swing is seen: {}", motion.len());
    for e in &motion {
        let t = e["t_detect"].as_f64().unwrap();
        assert!((1.95..=4.1).contains(&t), "motion only while the door swings: {t}");
        assert_eq!(e["source"], "door");
    }
    // The leaf turns about the hinge: its centre stays 0.4 m from the hinge line.
    let mut sim = ses_testbed::ses_sim::sim::Simulation::new(&scenario, 2).unwrap();
    let steps = (5.0 * 240.0) as u32;
    for k in 1..=steps {
        sim.step(f64::from(k) / 240.0).unwrap();
    }
    let (_, centre) = sim.source_positions().into_iter().find(|(n, _)| *n == "door").unwrap();
    let from_hinge = (centre - nalgebra::Vector3::new(2.0, 0.0, 0.0)).norm();
    assert!((from_hinge - 0.4).abs() < 1e-9, "{from_hinge}");
    assert!(centre.x < 2.0 - 0.3, "turned 80 deg toward the robot's side: {centre:?}");
}
