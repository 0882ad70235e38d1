//! Entity paths of a recording. The README's table lists the same paths with what each holds;
//! the read-back test and the default blueprint address entities through these.
//!
//! Paths are written without the leading `/` rerun prints (`ses/dome` is `/ses/dome`). Names
//! from the caller (modalities, links, sensors, sources) become one path part each, escaped
//! by rerun's rules, so a name containing `/` or a space stays one part.

use rerun::{EntityPath, EntityPathPart};

/// Static: `ViewCoordinates` (x forward, y left, z up, as REP-103 and the SES frame).
pub const ROOT: &str = "/";
/// The dome: static `Mesh3D` of the unit sphere; per scan, its vertex colours show salience.
pub const DOME: &str = "ses/dome";
/// Incidence layer: a `Mesh3D` sharing the dome's geometry, coloured by incidence.
pub const LAYER_INCIDENCE: &str = "ses/layers/incidence";
/// Task-relevance layer: a `Mesh3D` sharing the dome's geometry, coloured by task relevance.
pub const LAYER_TASK_RELEVANCE: &str = "ses/layers/task_relevance";
/// Habituation layer: a `Mesh3D` sharing the dome's geometry, coloured by `1 - H`.
pub const LAYER_HABITUATION: &str = "ses/layers/habituation";
/// Every live event as one `Points3D` (class ids into its own `AnnotationContext`),
/// re-logged whenever the set of live events changed.
pub const EVENTS: &str = "ses/events";
/// Focus of attention: an `Arrows3D` from the origin through the focus node.
pub const FOCUS: &str = "ses/focus";
/// Focus node: a highlighted `Points3D` with its id, direction and salience as label.
pub const FOCUS_NODE: &str = "ses/focus/node";
/// Bound group: a `LineStrips3D` through the bound events' directions.
pub const BINDING: &str = "ses/binding";
/// `TextLog`: focus changes, bindings, and whatever the caller logs (task changes).
pub const LOG: &str = "ses/log";
/// `Scalars`: salience of the focus node at each scan (0 when nothing is salient).
pub const FOCUS_SALIENCE: &str = "plots/focus_salience";
/// Parent of the per-modality event counts, `plots/events/<modality>` (`Scalars`).
pub const EVENT_COUNTS: &str = "plots/events";
/// Parent of the robot links, `robot/<link>`: `Transform3D` per pose, static geometry.
pub const ROBOT: &str = "robot";
/// Parent of the sensor frusta, `world/sensors/<name>`: `Transform3D` and static lines.
pub const SENSORS: &str = "world/sensors";
/// Parent of the ground-truth sources, `world/sources/<name>`: `Points3D`.
pub const SOURCES: &str = "world/sources";

/// `parent/<name>` with `name` as one escaped path part.
#[must_use]
pub fn child(parent: &str, name: &str) -> EntityPath {
    let mut parts = EntityPath::from(parent).to_vec();
    parts.push(EntityPathPart::new(name));
    EntityPath::new(parts)
}

/// `plots/events/<modality>`.
#[must_use]
pub fn event_count(modality: &str) -> EntityPath {
    child(EVENT_COUNTS, modality)
}

/// `robot/<link>`.
#[must_use]
pub fn link(link: &str) -> EntityPath {
    child(ROBOT, link)
}

/// `world/sensors/<name>`.
#[must_use]
pub fn sensor(name: &str) -> EntityPath {
    child(SENSORS, name)
}

/// `world/sources/<name>`.
#[must_use]
pub fn source(name: &str) -> EntityPath {
    child(SOURCES, name)
}

/// The path as the recording's statistics and the read-back name it: rerun's printed form
/// without the leading `/`.
#[must_use]
pub fn key(path: &EntityPath) -> String {
    path.to_string().trim_start_matches('/').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_one_escaped_part() {
        assert_eq!(key(&event_count("ir")), "plots/events/ir");
        assert_eq!(key(&link("base_link")), "robot/base_link");
        let odd = source("red block/2");
        assert_eq!(odd.len(), 3);
        assert!(key(&odd).starts_with("world/sources/"));
    }

    #[test]
    fn constant_paths_print_as_written() {
        for path in [DOME, LAYER_INCIDENCE, EVENTS, FOCUS_NODE, FOCUS_SALIENCE] {
            assert_eq!(key(&EntityPath::from(path)), path);
        }
    }
}
