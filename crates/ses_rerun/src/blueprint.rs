//! The default layout sent with a recording: the dome and its layers, the robot's world, the
//! plots and the text log.

use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, Tabs, TextLogView, TimeSeriesView, Vertical};

use crate::paths;

/// The default blueprint:
///
/// ```text
/// +---------------------------------+----------------------+
/// | tabs: SES salience | incidence  | world (robot,        |
/// |       | task relevance |        |   sensors, sources)  |
/// |       | habituation             +----------------------+
/// |                                 | plots                |
/// |                                 +----------------------+
/// |                                 | SES log              |
/// +---------------------------------+----------------------+
/// ```
///
/// Every 3D view has the root as its origin, so the root's `ViewCoordinates` (z up) apply;
/// the views differ by their contents queries. The layer meshes share the dome's geometry,
/// so each one has a view of its own instead of being drawn over the salience mesh.
#[must_use]
pub fn default_blueprint() -> Blueprint {
    let focus_and_binding = [format!("+ /{}/**", paths::FOCUS), format!("+ /{}", paths::BINDING)];
    let salience = Spatial3DView::new("SES salience").with_origin("/").with_contents(
        [format!("+ /{}", paths::DOME), format!("+ /{}", paths::EVENTS)].into_iter().chain(focus_and_binding.clone()),
    );
    let layer_view = |name: &str, path: &str| {
        Spatial3DView::new(name)
            .with_origin("/")
            .with_contents(std::iter::once(format!("+ /{path}")).chain(focus_and_binding.clone()))
    };
    let dome_tabs = Tabs::new([
        salience.into(),
        layer_view("incidence", paths::LAYER_INCIDENCE).into(),
        layer_view("task relevance", paths::LAYER_TASK_RELEVANCE).into(),
        layer_view("habituation", paths::LAYER_HABITUATION).into(),
    ]);
    let world = Spatial3DView::new("world")
        .with_origin("/")
        .with_contents([format!("+ /{}/**", paths::ROBOT), "+ /world/**".to_owned()]);
    let plots = TimeSeriesView::new("plots").with_origin("/plots");
    let log = TextLogView::new("SES log").with_origin(format!("/{}", paths::LOG));
    let right = Vertical::new([world.into(), plots.into(), log.into()]).with_row_shares([0.5, 0.3, 0.2]);
    Blueprint::new(Horizontal::new([dome_tabs.into(), right.into()]).with_column_shares([0.55, 0.45]))
}
