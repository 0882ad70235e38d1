//! What a simulation built from a scenario made in code (not a checked file) does with values
//! a file would have been refused for: an error naming the field or the source, at build time
//! when it can be seen then, at the step otherwise; never a value silently dropped.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::Path;

use ses_sim::scenario::{JointPoint, Scenario, Waypoint};
use ses_sim::sim::{SimError, Simulation};

fn robonaut() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/robonaut.toml")).unwrap()
}

#[test]
fn a_joint_script_with_a_target_that_is_not_a_number_is_refused_when_the_simulation_is_built() {
    let mut scenario = robonaut();
    let script = &mut scenario.robot.as_mut().unwrap().script[1];
    script.points.push(JointPoint { at: 2.0, position: f64::NAN });
    let Err(err) = Simulation::new(&scenario, 1) else { panic!("a NaN target was accepted") };
    assert!(matches!(err, SimError::World { ref field, .. } if field == "robot.script[1].points"), "{err}");
    assert!(err.to_string().contains("NaN"), "{err}");
}

#[test]
fn a_source_whose_path_leads_to_a_position_that_is_not_a_number_stops_the_step_naming_it() {
    let mut scenario = robonaut();
    let source = &mut scenario.sources[0];
    source.path =
        vec![Waypoint { at: 0.0, position: [1.0, 0.0, 1.0] }, Waypoint { at: 0.5, position: [f64::NAN, 0.0, 1.0] }];
    let name = source.name.clone();
    // A file with this path is refused when parsed; one made in code is built, then stopped.
    let mut sim = Simulation::new(&scenario, 1).unwrap();
    let dt = sim.timestep_secs();
    let err = (1..200).find_map(|k| sim.step(f64::from(k) * dt).err()).expect("the step accepted a NaN pose");
    assert!(matches!(err, SimError::Step { t, .. } if t > 0.0), "{err}");
    let text = err.to_string();
    assert!(text.contains(&format!("source `{name}`")) && text.contains("finite"), "{text}");
}
