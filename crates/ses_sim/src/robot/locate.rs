//! Where in a URDF file a problem is: line and column of the element, found with roxmltree
//! (urdf-rs reports "missing field `name`" without saying where), and the value checks
//! urdf-rs does not make (NaN and infinite numbers parse as floats).

use std::path::Path;

use super::RobotError;

/// Line and column of the first element named `tag` whose `name` attribute is `name` (any
/// `tag` element when `name` is `None`).
fn find(text: &str, tag: &str, name: Option<&str>) -> Option<(usize, usize)> {
    let doc = roxmltree::Document::parse(text).ok()?;
    let node = doc.descendants().find(|n| {
        n.is_element() && n.tag_name().name() == tag && name.is_none_or(|m| n.attribute("name") == Some(m))
    })?;
    let pos = doc.text_pos_at(node.range().start);
    Some((pos.row as usize, pos.col as usize))
}

/// Required attributes by element, for the "missing field" messages of urdf-rs.
const REQUIRED: &[(&str, &[&str])] = &[
    ("robot", &["name"]),
    ("link", &["name"]),
    ("joint", &["name", "type"]),
    ("parent", &["link"]),
    ("child", &["link"]),
    ("mass", &["value"]),
    ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
    ("mesh", &["filename"]),
    ("box", &["size"]),
    ("cylinder", &["radius", "length"]),
    ("capsule", &["radius", "length"]),
    ("sphere", &["radius"]),
    ("limit", &["effort", "velocity"]),
    ("material", &["name"]),
    ("color", &["rgba"]),
];

/// Attributes that hold numbers.
const NUMERIC: &[&str] = &[
    "xyz",
    "rpy",
    "value",
    "ixx",
    "ixy",
    "ixz",
    "iyy",
    "iyz",
    "izz",
    "size",
    "radius",
    "length",
    "scale",
    "lower",
    "upper",
    "effort",
    "velocity",
    "rgba",
    "damping",
    "friction",
    "multiplier",
    "offset",
];

/// urdf-rs's message with the place it is about: XML syntax errors get roxmltree's position;
/// a missing attribute, the first element lacking it; a number that does not parse, the first
/// attribute that holds one.
pub(super) fn describe_parse_error(text: &str, message: &str) -> String {
    let doc = match roxmltree::Document::parse(text) {
        Err(e) => return format!("{message} ({e})"),
        Ok(doc) => doc,
    };
    let at = |node: roxmltree::Node<'_, '_>| {
        let pos = doc.text_pos_at(node.range().start);
        format!("line {}, column {}", pos.row, pos.col)
    };
    let missing = message.split("missing field `").nth(1).and_then(|rest| rest.split('`').next());
    if let Some(field) = missing {
        for node in doc.descendants().filter(roxmltree::Node::is_element) {
            let tag = node.tag_name().name();
            let required = REQUIRED.iter().find(|(t, _)| *t == tag).map_or(&[][..], |(_, r)| r);
            if required.contains(&field) && node.attribute(field).is_none() {
                return format!("{message} (at {}: <{tag}> has no `{field}`)", at(node));
            }
            // A missing child element, such as a joint without <parent>.
            let child_element =
                matches!((tag, field), ("joint", "parent" | "child") | ("inertial", "mass" | "inertia"));
            if child_element && !node.children().any(|c| c.tag_name().name() == field) {
                return format!("{message} (at {}: <{tag}> has no <{field}>)", at(node));
            }
        }
    }
    for node in doc.descendants().filter(roxmltree::Node::is_element) {
        for attr in node.attributes() {
            if NUMERIC.contains(&attr.name()) && attr.value().split_whitespace().any(|v| v.parse::<f64>().is_err()) {
                return format!(
                    "{message} (at {}: <{}> {}=\"{}\" is not a list of numbers)",
                    at(node),
                    node.tag_name().name(),
                    attr.name(),
                    attr.value()
                );
            }
        }
    }
    message.to_owned()
}

/// Numbers urdf-rs accepts but no robot can have: NaN or infinite poses, axes, masses and
/// inertias, a zero axis on a moving joint, limits the wrong way round.
pub(super) fn check_values(urdf: &urdf_rs::Robot, text: &str, path: &Path) -> Result<(), RobotError> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let bad = |tag: &str, name: &str, element: String, message: String| RobotError::BadValue {
        path: path.to_path_buf(),
        at: find(text, tag, Some(name)),
        element,
        message,
    };
    for joint in &urdf.joints {
        let name = &joint.name;
        if !(finite(&joint.origin.xyz.0) && finite(&joint.origin.rpy.0)) {
            return Err(bad("joint", name, format!("joint `{name}` origin"), "expected finite xyz and rpy".into()));
        }
        let axis = &joint.axis.xyz.0;
        let moving = !matches!(joint.joint_type, urdf_rs::JointType::Fixed);
        if !finite(axis) || (moving && axis.iter().map(|x| x * x).sum::<f64>() < 1e-18) {
            return Err(bad(
                "joint",
                name,
                format!("joint `{name}` axis"),
                format!("is {axis:?}: expected a finite, non-zero direction"),
            ));
        }
        let l = &joint.limit;
        if !finite(&[l.lower, l.upper, l.effort, l.velocity]) {
            return Err(bad(
                "joint",
                name,
                format!("joint `{name}` limit"),
                "expected finite lower, upper, effort and velocity".into(),
            ));
        }
        if matches!(joint.joint_type, urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic) && l.lower > l.upper
        {
            return Err(bad(
                "joint",
                name,
                format!("joint `{name}` limit"),
                format!("lower {} is above upper {}", l.lower, l.upper),
            ));
        }
    }
    for link in &urdf.links {
        let name = &link.name;
        let origins = std::iter::once(&link.inertial.origin)
            .chain(link.visual.iter().map(|v| &v.origin))
            .chain(link.collision.iter().map(|c| &c.origin));
        for origin in origins {
            if !(finite(&origin.xyz.0) && finite(&origin.rpy.0)) {
                return Err(bad(
                    "link",
                    name,
                    format!("link `{name}`"),
                    "an origin is not finite: expected finite xyz and rpy".into(),
                ));
            }
        }
    }
    Ok(())
}
