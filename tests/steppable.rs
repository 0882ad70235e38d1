//! The steppable run (issue 23): stepping a scenario to its end in pieces writes the same
//! stream as running it whole, and an agent acting between steps goes through the same paths
//! as the scenario's own inputs.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::Path;

use serde_json::Value;
use ses_testbed::ses_core::EventInput;
use ses_testbed::ses_sim::runner::{self, NoObserver, Run};
use ses_testbed::ses_sim::scenario::Scenario;

fn load(path: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
}

/// The stream's lines, the summary's wall clock removed.
fn lines(bytes: &[u8]) -> Vec<Value> {
    String::from_utf8(bytes.to_vec())
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_clock_secs");
            v
        })
        .collect()
}

#[test]
fn stepping_in_pieces_writes_the_stream_of_a_whole_run() {
    for path in ["scenarios/demo.toml", "tests/golden/demo-events.toml"] {
        let scenario = load(path);
        let mut whole = Vec::new();
        runner::run(&scenario, 7, None, &mut whole, &mut NoObserver).unwrap();
        let mut run = Run::new(&scenario, 7, None, Vec::new(), &mut NoObserver).unwrap();
        // Uneven steps, some on a scan or a physics step's time, one backwards (which does
        // nothing), and the stream read between them.
        let mut read = 0;
        for t in [0.0, 0.37, 1.0, 1.0, 0.5, 5.55, 12.0, 12.004_166, 19.99] {
            run.step_until(t, &mut NoObserver).unwrap();
            assert!(run.now() >= t.min(run.duration()) - 1e-12, "{path}: at {t}");
            assert!(run.ses().now() <= run.now());
            let so_far = run.output().unwrap().len();
            assert!(so_far >= read, "{path}: the stream only grows");
            read = so_far;
        }
        assert!(read > 0, "{path}: lines written before the end");
        let (_, stepped) = run.finish(&mut NoObserver).unwrap();
        assert_eq!(lines(&stepped), lines(&whole), "{path}");
    }
}

#[test]
fn an_agent_posts_events_and_changes_tasks_between_steps() {
    let scenario = load("scenarios/two-events.toml");
    let mut run = Run::new(&scenario, 1, None, Vec::new(), &mut NoObserver).unwrap();
    run.step_until(2.0, &mut NoObserver).unwrap();
    let before = run.ses().live_count();
    let mine = EventInput::new("my_spm", "visual", -40.0, Some(10.0)).with_tags(["cup"]);
    run.post(mine, &mut NoObserver).unwrap();
    assert_eq!(run.ses().live_count(), before + 1);
    let bad = EventInput::new("my_spm", "visual", f64::NAN, Some(10.0));
    run.post(bad, &mut NoObserver).unwrap();
    assert_eq!(run.ses().live_count(), before + 1, "a bad event stores nothing");
    run.set_task_value("no such task", 1.0, &mut NoObserver).unwrap();
    run.step_until(3.0, &mut NoObserver).unwrap();
    let lines = lines(run.output().unwrap());
    let mine = lines.iter().find(|l| l["kind"] == "event" && l["spm"] == "my_spm").expect("an event line");
    assert_eq!(mine["t"], 2.0);
    let rejected: Vec<&Value> = lines.iter().filter(|l| l["kind"] == "rejected").collect();
    assert_eq!(rejected.len(), 2, "{rejected:?}");
    assert!(rejected.iter().any(|l| l["spm"] == "my_spm"));
    assert!(rejected.iter().any(|l| l["spm"] == "task" && l["reason"].as_str().unwrap().contains("no such task")));
}

/// A task's initial value comes before its changes: a `[[task.change]]` at t = 0 overrides
/// the value, as the file says (it used to be applied first and overridden).
#[test]
fn a_task_change_at_the_start_overrides_the_initial_value() {
    let text = "[scenario]\nname = \"t0\"\nduration = 1.0\n\n[[task]]\nname = \"look\"\nwords = [\"person\"]\n\
                value = 2.0\n[[task.change]]\nat = 0.0\nvalue = 5.0\n[[task.change]]\nat = 0.5\nvalue = 1.0\n";
    let scenario = Scenario::parse(text, Path::new("t0.toml")).unwrap();
    let mut run = Run::new(&scenario, 1, None, Vec::new(), &mut NoObserver).unwrap();
    let value = |run: &Run<Vec<u8>>| run.ses().tasks().iter().find(|t| t.name == "look").unwrap().value;
    run.step_until(0.25, &mut NoObserver).unwrap();
    assert_eq!(value(&run), 5.0, "the change at t = 0 wins over the initial value");
    run.step_until(0.75, &mut NoObserver).unwrap();
    assert_eq!(value(&run), 1.0);
}
