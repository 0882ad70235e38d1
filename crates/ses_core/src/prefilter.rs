//! The pre-filter (spec 5, eq 4.7; seed IV.B): the habituation count `S` of an event, from
//! the last event of the same SPM in the seed's History table. A repeat (same place,
//! identifier and confidence band, within the window, and no task concerning it made
//! current since) counts one more; anything else starts again from 0.
//!
//! The same place is the same node (the spec), or, when the SPM's `same_place_deg` is set,
//! within that many degrees of the reading that began the current streak (its anchor). The
//! anchor, not the last reading, so that a source moving slowly in small steps still leaves
//! the place and is novel again.

use ses_dome::{NodeId, unit_from_az_el, wrap_az_deg};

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
    /// Where the current streak began: azimuth and elevation in degrees (`None` elevation for
    /// a one-dimensional event). `None` when restored from a snapshot that did not keep it;
    /// then only the node decides until the next streak begins.
    pub(crate) anchor: Option<(f64, Option<f64>)>,
}

/// Slack on the same-place test, degrees: an angle computed from unit vectors is off by up to
/// about 1e-12 deg, so a reading exactly one resolution step from the anchor (what a
/// quantised module gives) is not left to rounding.
const SAME_PLACE_SLACK_DEG: f64 = 1e-9;

/// Whether the event's direction lies within `radius_deg` of `anchor` (azimuths only when
/// either is one-dimensional).
fn within(anchor: (f64, Option<f64>), event: &Event, radius_deg: f64) -> bool {
    let (az, el) = anchor;
    let degrees = match (el, event.el_deg) {
        (Some(el), Some(event_el)) => {
            let cos = unit_from_az_el(az, el).dot(&unit_from_az_el(event.az_deg, event_el)).clamp(-1.0, 1.0);
            cos.acos().to_degrees()
        }
        _ => wrap_az_deg(event.az_deg - az).abs(),
    };
    degrees <= radius_deg + SAME_PLACE_SLACK_DEG
}

/// The pre-filter: the habituation count `S` for this event, given the SPM's last event in
/// the History table (`last`), which it then becomes.
pub(crate) fn prefilter(
    last: &mut Option<History>,
    tasks: &TaskTable,
    options: &HabituationOptions,
    event: &Event,
    same_place_deg: f64,
) -> u32 {
    let band = floor_to_i64(event.confidence / options.confidence_band);
    let window = options.window;
    let here = Some((event.az_deg, event.el_deg));
    let Some(h) = last else {
        *last = Some(History {
            node: event.node,
            identifier: event.identifier.clone(),
            band,
            t_detect: event.t_detect,
            t_posted: event.t_posted,
            count: 0,
            anchor: here,
        });
        return 0;
    };
    let same_place = h.node == event.node
        || (same_place_deg > 0.0 && h.anchor.is_some_and(|anchor| within(anchor, event, same_place_deg)));
    let repeated = same_place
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
    if !repeated {
        h.anchor = here;
    }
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
