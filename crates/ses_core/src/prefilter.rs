//! The pre-filter (spec 5, eq 4.7; seed IV.B): the habituation count `S` of an event, from
//! the last event of the same SPM in the seed's History table. A repeat (same node,
//! identifier and confidence band, within the window, and no task concerning it made
//! current since) counts one more; anything else starts again from 0.

use ses_dome::NodeId;

use crate::event::Event;
use crate::expiry::floor_to_i64;
use crate::options::HabituationOptions;
use crate::tasks::TaskTable;

/// An SPM's entry in the History table: its last event, as the next one is compared with it.
#[derive(Debug, Clone)]
pub(crate) struct History {
    pub(crate) node: NodeId,
    pub(crate) identifier: Option<String>,
    pub(crate) band: i64,
    pub(crate) t_detect: f64,
    pub(crate) t_posted: f64,
    pub(crate) count: u32,
}

/// The pre-filter: the habituation count `S` for this event, given the SPM's last event in
/// the History table (`last`), which it then becomes.
pub(crate) fn prefilter(
    last: &mut Option<History>,
    tasks: &TaskTable,
    options: &HabituationOptions,
    event: &Event,
) -> u32 {
    let band = floor_to_i64(event.confidence / options.confidence_band);
    let window = options.window;
    let Some(h) = last else {
        *last = Some(History {
            node: event.node,
            identifier: event.identifier.clone(),
            band,
            t_detect: event.t_detect,
            t_posted: event.t_posted,
            count: 0,
        });
        return 0;
    };
    let repeated = h.node == event.node
        && h.identifier == event.identifier
        && h.band == band
        && event.t_detect - h.t_detect <= window
        && event.t_detect >= h.t_detect - window
        && !task_became_current_since(tasks, event, h.t_posted);
    let count = if repeated { h.count.saturating_add(1) } else { 0 };
    h.node = event.node;
    h.identifier.clone_from(&event.identifier);
    h.band = band;
    h.t_detect = event.t_detect;
    h.t_posted = event.t_posted;
    h.count = count;
    count
}

/// Whether a task that `event` matches is current and had its value changed after `since`:
/// a change of task resets habituation.
fn task_became_current_since(tasks: &TaskTable, event: &Event, since: f64) -> bool {
    tasks
        .tasks()
        .iter()
        .any(|task| task.value > 0.0 && task.changed_at > since && task.words.iter().any(|w| event.has_word(w)))
}
