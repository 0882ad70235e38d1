//! Hostile files (issue 6): arbitrary and mutated scenario files and URDFs give an error
//! naming where, or load; they never panic. Whatever loads is also set up (and a short
//! scenario run), so a file that passes the parser cannot panic further in.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use ses_sim::robot::{RobotMode, RobotModel, SimRobot, SimRobotOptions};
use ses_sim::runner::{self, NoObserver};
use ses_sim::scenario::{Scenario, ScenarioError};
use ses_sim::world::{PhysicsWorld, WorldOptions};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap()
}

/// Values a hostile file puts where a number or a word was.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e309",
    "1e-320",
    "99999999999999999999",
    "\"x\"",
    "",
    "[]",
    "{}",
    "true",
    "\"\"",
    "1.5e10",
    "-90.0",
    "360.0",
    "\"../nowhere.urdf\"",
    "\"base_link\"",
];

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    /// Replace the value after the n-th `=` (TOML) or the n-th attribute value (XML).
    Value(usize, usize),
    Truncate(usize),
    Insert(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(n, t)| Mutation::Value(n, t)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(n, t)| Mutation::Value(n, t)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(n, t)| Mutation::Value(n, t)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), "[ -~\n]{0,40}").prop_map(|(n, s)| Mutation::Insert(n, s)),
    ]
}

fn apply(text: &str, mutations: &[Mutation], xml: bool) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for m in mutations {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match m {
            Mutation::DeleteLine(i) => {
                lines.remove(i % n);
            }
            Mutation::DuplicateLine(i) => {
                let line = lines[i % n].clone();
                lines.insert(i % n, line);
            }
            Mutation::SwapLines(a, b) => lines.swap(a % n, b % n),
            Mutation::Value(k, t) => {
                let token = TOKENS[*t];
                let joined = lines.join("\n");
                let spots: Vec<(usize, usize)> = if xml {
                    // Attribute values: "...".
                    let mut spots = Vec::new();
                    let mut from = 0;
                    while let Some(q) = joined[from..].find("=\"") {
                        let start = from + q + 2;
                        let Some(len) = joined[start..].find('"') else { break };
                        spots.push((start, start + len));
                        from = start + len + 1;
                    }
                    spots
                } else {
                    joined
                        .match_indices(" = ")
                        .map(|(i, _)| {
                            let start = i + 3;
                            let end = joined[start..].find('\n').map_or(joined.len(), |e| start + e);
                            (start, end)
                        })
                        .collect()
                };
                if spots.is_empty() {
                    continue;
                }
                let (a, b) = spots[k % spots.len()];
                let token = if xml { token.trim_matches('"') } else { token };
                let replaced = format!("{}{}{}", &joined[..a], token, &joined[b..]);
                lines = replaced.lines().map(str::to_owned).collect();
            }
            Mutation::Truncate(i) => {
                let joined = lines.join("\n");
                let mut cut = i % (joined.len() + 1);
                while !joined.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = joined[..cut].lines().map(str::to_owned).collect();
            }
            Mutation::Insert(i, s) => lines.insert(i % (n + 1), s.clone()),
        }
    }
    lines.join("\n")
}

fn assert_names_where(e: &ScenarioError, path: &Path, text: &str) {
    let message = e.to_string();
    assert!(message.starts_with(&path.display().to_string()), "the error names the file: {message}");
    if let ScenarioError::Invalid { line, column, .. } = e {
        assert!(*line >= 1 && *column >= 1, "{message}");
        assert!(*line <= text.lines().count().max(1) + 1, "line {line} is in the file: {message}");
    }
}

/// Parses, and if the file is valid and short, sets it up and runs it: nothing may panic.
fn parse_and_run(text: &str, path: &Path) {
    match Scenario::parse(text, path) {
        Err(e) => assert_names_where(&e, path, text),
        Ok(s) => {
            if s.scenario.duration <= 5.0 && s.scenario.physics_hz <= 1000.0 && s.ses.frequency.get() <= 32 {
                // Runs or fails with an error; a panic fails the test.
                let _ = runner::run(&s, 1, None, std::io::sink(), &mut NoObserver);
            } else if s.robot.is_some() {
                let _ = ses_sim::sim::Simulation::new(&s, 1);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_is_refused_with_a_place(text in "\\PC{0,300}") {
        let path = Path::new("hostile.toml");
        if let Err(e) = Scenario::parse(&text, path) {
            assert_names_where(&e, path, &text);
        }
    }

    #[test]
    fn mutated_replay_scenarios_parse_or_name_where(mutations in prop::collection::vec(mutation(), 1..6)) {
        let text = apply(&read("scenarios/two-events.toml").replace("duration = 5.0", "duration = 3.0"), &mutations, false);
        parse_and_run(&text, &root().join("scenarios/mutated.toml"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_robot_scenarios_parse_or_name_where(mutations in prop::collection::vec(mutation(), 1..5)) {
        let text = read("scenarios/demo.toml").replace("duration = 20.0", "duration = 2.0");
        let text = apply(&text, &mutations, false);
        parse_and_run(&text, &root().join("scenarios/mutated.toml"));
    }

    #[test]
    fn mutated_urdfs_load_or_name_the_file(mutations in prop::collection::vec(mutation(), 1..5)) {
        let path = root().join("robots/isac.urdf");
        let text = apply(&read("robots/isac.urdf"), &mutations, true);
        match RobotModel::from_urdf_str(&text, &path, &[]) {
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.contains("isac.urdf"), "the error names the file: {}", message);
            }
            Ok(loaded) => {
                // What loads must also simulate without a panic, in both modes.
                for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
                    let mut world = PhysicsWorld::new(WorldOptions::default()).unwrap();
                    if let Ok(mut robot) =
                        SimRobot::new(loaded.model.clone(), &mut world, &SimRobotOptions { mode, ..SimRobotOptions::default() })
                    {
                        for _ in 0..5 {
                            robot.step(&mut world, 1.0 / 240.0);
                        }
                        let pose = robot.frame_pose("l_camera_link", &nalgebra::Isometry3::identity());
                        if let Ok(p) = pose {
                            let _ = p.translation.vector.norm();
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn generated_scenarios_round_trip_through_the_parser() {
    // The generator writes every fault as file text; whatever it writes parses.
    for seed in 0..50 {
        let options = ses_sim::robustness::GenerateOptions {
            robot_urdf: Some(root().join("robots/isac.urdf")),
            ..Default::default()
        };
        let g = ses_sim::robustness::generate(seed, &options);
        Scenario::parse(&g.text, Path::new("generated.toml"))
            .unwrap_or_else(|e| panic!("seed {seed}: {e}\n{}", g.text));
    }
}

#[test]
fn urdf_errors_say_where() {
    let path = root().join("robots/isac.urdf");
    let text = read("robots/isac.urdf");
    let message = |text: &str| RobotModel::from_urdf_str(text, &path, &[]).map(|_| ()).unwrap_err().to_string();
    // A link without a name: urdf-rs says only "missing field `name`".
    let nameless = text.replacen("<link name=\"l_camera_link\"", "<link nam=\"l_camera_link\"", 1);
    let line = nameless.lines().position(|l| l.contains("<link nam=")).unwrap() + 1;
    let m = message(&nameless);
    assert!(m.contains(&format!("line {line}, column")) && m.contains("<link> has no `name`"), "{m}");
    // A number that is not one.
    let m = message(&text.replacen("effort=\"", "effort=\"lots", 1));
    assert!(m.contains("effort=\"lots"), "{m}");
    // NaN parses as a float: the loader refuses it, naming the joint and its line.
    let start = text.find("<joint name=\"l_pan\"").unwrap();
    let xyz = start + text[start..].find("xyz=\"").unwrap() + 5;
    let end = xyz + text[xyz..].find('"').unwrap();
    let nan = format!("{}nan 0 0{}", &text[..xyz], &text[end..]);
    let line = text[..start].matches('\n').count() + 1;
    let m = message(&nan);
    assert!(m.contains(&format!("isac.urdf:{line}:")) && m.contains("joint `l_pan` origin"), "{m}");
    // Limits the wrong way round.
    let m = message(&text.replacen("lower=\"-2.7\" upper=\"2.7\"", "lower=\"2.7\" upper=\"-2.7\"", 1));
    assert!(m.contains("lower 2.7 is above upper -2.7"), "{m}");
}

#[test]
fn repairs_reach_the_results_stream_as_warnings() {
    let dir = std::env::temp_dir().join(format!("ses-warn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = read("robots/isac.urdf").replacen("<mass value=\"0.6\"", "<mass value=\"0\"", 1);
    std::fs::write(dir.join("light.urdf"), urdf).unwrap();
    let text = "[scenario]\nname = \"w\"\nduration = 0.5\n\n[robot]\nurdf = \"light.urdf\"\n";
    let scenario = Scenario::parse(text, &dir.join("w.toml")).unwrap();
    let mut out = Vec::new();
    runner::run(&scenario, 1, None, &mut out, &mut NoObserver).unwrap();
    let stream = String::from_utf8(out).unwrap();
    let first = stream.lines().next().unwrap();
    assert!(first.contains("\"kind\":\"warning\"") && first.contains("mass"), "{first}");
    let _ = std::fs::remove_dir_all(&dir);
}
