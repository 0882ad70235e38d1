//! Errors and load warnings of the robot module.

use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong while loading or driving a robot.
///
/// Each variant says where (file, link or joint) and what was expected, so a user can fix a
/// scenario or URDF file from the message alone.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The URDF file could not be read (missing, unreadable, not UTF-8).
    #[error("cannot read URDF file {}", path.display())]
    Io {
        /// The file that could not be read.
        path: PathBuf,
        /// Why the read failed.
        #[source]
        source: std::io::Error,
    },
    /// The file is not well-formed URDF XML (syntax error, missing required element or
    /// attribute, a value that is not a number).
    #[error("URDF file {} is not valid URDF XML: {message}", path.display())]
    Parse {
        /// The file that failed to parse.
        path: PathBuf,
        /// The parser's description of the problem.
        message: String,
    },
    /// The file parses but does not describe one kinematic tree (duplicate names, a joint
    /// naming a link that does not exist, several roots, a loop).
    #[error("URDF file {} does not describe a robot tree: {message}", path.display())]
    InvalidTree {
        /// The offending file.
        path: PathBuf,
        /// What is wrong with the tree.
        message: String,
    },
    /// A number in the file that cannot describe a robot (NaN or infinite poses, a zero
    /// axis, limits the wrong way round), with where it is.
    #[error("URDF file {}{}: {element}: {message}", path.display(), at.map_or(String::new(), |(l, c)| format!(":{l}:{c}")))]
    BadValue {
        /// The offending file.
        path: PathBuf,
        /// Line and column of the element, when found.
        at: Option<(usize, usize)>,
        /// The element, e.g. "joint `l_pan` origin".
        element: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A link name that the robot does not have (for example a sensor mounted on a link that
    /// is not in the URDF).
    #[error("unknown link `{name}`; the robot's links are: {}", available.join(", "))]
    UnknownLink {
        /// The name that was asked for.
        name: String,
        /// Every link name the robot has, in file order.
        available: Vec<String>,
    },
    /// A joint name that the robot does not have.
    #[error("unknown joint `{name}`; the robot's joints are: {}", available.join(", "))]
    UnknownJoint {
        /// The name that was asked for.
        name: String,
        /// Every joint name the robot has, in file order.
        available: Vec<String>,
    },
    /// A command sent to a joint that cannot move (a fixed joint).
    #[error("joint `{name}` is fixed and cannot be commanded")]
    FixedJoint {
        /// The fixed joint's name.
        name: String,
    },
    /// A NaN or infinite number given as input.
    #[error("{what} must be finite, got {value}")]
    NonFinite {
        /// What the number was meant to be.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A joint-position vector of the wrong length.
    #[error("expected one position per joint ({expected} values), got {got}")]
    JointCountMismatch {
        /// The robot's joint count.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
}

/// Something in a URDF file that was repaired or ignored while loading it.
///
/// Loading goes on after each of these: they are returned in
/// [`LoadedModel::warnings`](super::LoadedModel::warnings), never printed, so the caller
/// decides whether to show, log or reject them.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadWarning {
    /// A collision mesh was missing or unreadable and was replaced by a primitive.
    MeshFallback {
        /// The link that owns the mesh.
        link: String,
        /// The mesh URI as written in the URDF.
        uri: String,
        /// Why the mesh could not be used.
        reason: String,
        /// The primitive used instead, e.g. `box 0.10 x 0.05 x 0.05 m`.
        fallback: String,
    },
    /// A visual mesh could not be found; visuals are not simulated, so only the URI is kept.
    VisualMeshMissing {
        /// The link that owns the mesh.
        link: String,
        /// The mesh URI as written in the URDF.
        uri: String,
        /// The paths tried, and what to do.
        reason: String,
    },
    /// A link's mass was below the simulable minimum and was raised.
    MassClamped {
        /// The link.
        link: String,
        /// The mass in the file.
        mass_kg: f64,
        /// The mass used.
        clamped_kg: f64,
    },
    /// A diagonal inertia entry was below the simulable minimum and was raised.
    InertiaClamped {
        /// The link.
        link: String,
        /// `ixx`, `iyy` or `izz`.
        axis: &'static str,
        /// The value in the file (kg m^2).
        value_kg_m2: f64,
        /// The value used (kg m^2).
        clamped_kg_m2: f64,
    },
    /// An inertia tensor was not positive definite even after clamping its diagonal, or its
    /// principal moments broke the triangle inequality; its products of inertia were dropped.
    InertiaProductsDropped {
        /// The link.
        link: String,
    },
    /// A diagonal inertia entry exceeded the sum of the other two (no rigid body has such
    /// moments) and was lowered to that sum.
    InertiaLowered {
        /// The link.
        link: String,
        /// `ixx`, `iyy` or `izz`.
        axis: &'static str,
        /// The value in the file (kg m^2).
        value_kg_m2: f64,
        /// The value used (kg m^2).
        lowered_kg_m2: f64,
    },
    /// `<texture/>` elements without a file name were removed before parsing (urdf-rs rejects
    /// them).
    TexturesStripped {
        /// How many were removed.
        count: usize,
    },
    /// Empty `<geometry></geometry>` blocks were replaced by an empty placeholder (urdf-rs
    /// rejects them); they produce no collider.
    EmptyGeometry {
        /// How many were replaced.
        count: usize,
    },
    /// A joint type the simulator does not support (floating, planar, spherical) was turned
    /// into a fixed joint.
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type in the file.
        kind: String,
    },
}

impl fmt::Display for LoadWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MeshFallback { link, uri, reason, fallback } => {
                write!(f, "link `{link}`: collision mesh `{uri}` not used ({reason}); using a {fallback} instead")
            }
            Self::VisualMeshMissing { link, uri, reason } => {
                write!(f, "link `{link}`: visual mesh `{uri}` not used ({reason})")
            }
            Self::MassClamped { link, mass_kg, clamped_kg } => {
                write!(f, "link `{link}`: mass {mass_kg} kg raised to {clamped_kg} kg (too small to simulate)")
            }
            Self::InertiaClamped { link, axis, value_kg_m2, clamped_kg_m2 } => write!(
                f,
                "link `{link}`: inertia {axis} {value_kg_m2} kg m^2 raised to {clamped_kg_m2} kg m^2 (too small to simulate)"
            ),
            Self::InertiaProductsDropped { link } => {
                write!(f, "link `{link}`: inertia tensor is not physical; products of inertia dropped")
            }
            Self::InertiaLowered { link, axis, value_kg_m2, lowered_kg_m2 } => write!(
                f,
                "link `{link}`: inertia {axis} {value_kg_m2} kg m^2 lowered to {lowered_kg_m2} kg m^2 (the sum of the other two)"
            ),
            Self::TexturesStripped { count } => {
                write!(f, "removed {count} <texture/> element(s) without a filename")
            }
            Self::EmptyGeometry { count } => {
                write!(f, "ignored {count} empty <geometry> element(s)")
            }
            Self::UnsupportedJoint { joint, kind } => {
                write!(f, "joint `{joint}`: type `{kind}` is not supported; treated as fixed")
            }
        }
    }
}
