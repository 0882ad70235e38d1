//! The task table as the attention network sees it (spec 5): a task's words and value change
//! the task relevance of every live event they concern, at once.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use ses_core::{BindingOptions, EventInput, Ses, SesOptions};

fn ses() -> Ses {
    let mut options = SesOptions::default();
    options.habituation.on = false;
    Ses::new(options, BindingOptions::default()).unwrap()
}

/// Found by reading (issue 21): redefining the words of a current task refreshed only the
/// events matching the new words, so an event that matched only the old words kept its task
/// relevance for the rest of its life.
#[test]
fn redefining_a_current_tasks_words_drops_the_relevance_of_events_that_matched_only_the_old_words() {
    let mut ses = ses();
    ses.define_task("look", &["block"]);
    ses.set_task_value("look", 2.0, 0.0).unwrap();
    let block = ses.post(EventInput::new("colour", "visual", 40.0, Some(0.0)).with_tags(["block"]), 1.0).unwrap();
    let rattle = ses.post(EventInput::new("colour", "visual", -60.0, Some(0.0)).with_tags(["rattle"]), 1.0).unwrap();
    let node = |id| ses.event(id).unwrap().node;
    let (block_node, rattle_node) = (node(block), node(rattle));
    // Fresh events at their own nodes: incidence 1, plus the task's 2 for the block.
    assert!((ses.node_salience(block_node) - 3.0).abs() < 1e-12);
    assert!((ses.node_salience(rattle_node) - 1.0).abs() < 1e-12);

    ses.define_task("look", &["rattle"]);
    assert!(
        (ses.node_salience(block_node) - 1.0).abs() < 1e-12,
        "the block no longer matches the task: {}",
        ses.node_salience(block_node)
    );
    assert!((ses.node_salience(rattle_node) - 3.0).abs() < 1e-12);
    let scan = ses.scan(1.0).unwrap();
    assert_eq!(scan.focus.unwrap().node, rattle_node);
}

/// Redefining a task that is not current changes nothing now, and its new words apply when
/// it becomes current.
#[test]
fn redefining_a_task_that_is_not_current_applies_its_new_words_when_it_becomes_current() {
    let mut ses = ses();
    ses.define_task("look", &["block"]);
    let block = ses.post(EventInput::new("colour", "visual", 40.0, Some(0.0)).with_tags(["block"]), 1.0).unwrap();
    let rattle = ses.post(EventInput::new("colour", "visual", -60.0, Some(0.0)).with_tags(["rattle"]), 1.0).unwrap();
    ses.define_task("look", &["rattle"]);
    let (block_node, rattle_node) = (ses.event(block).unwrap().node, ses.event(rattle).unwrap().node);
    assert!((ses.node_salience(block_node) - 1.0).abs() < 1e-12);
    assert!((ses.node_salience(rattle_node) - 1.0).abs() < 1e-12);
    ses.set_task_value("look", 2.0, 1.0).unwrap();
    assert!((ses.node_salience(block_node) - 1.0).abs() < 1e-12);
    assert!((ses.node_salience(rattle_node) - 3.0).abs() < 1e-12);
}
