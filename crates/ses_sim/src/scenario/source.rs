//! The `[[source]]` entries of a scenario file: things in the simulated world, their shapes,
//! paths, waves and hinges, and when they sound or are present.

use serde::Deserialize;
use ses_shape::Shape;

/// A source's shape as a scenario file writes it (edge lengths and heights); [`ShapeSpec::shape`]
/// gives the [`Shape`] the simulation builds.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "snake_case")]
pub enum ShapeSpec {
    /// A sphere of this radius (m).
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A box with these edge lengths (m).
    Box {
        /// Edge lengths x, y, z, metres.
        size: [f64; 3],
    },
    /// An upright cylinder.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Height, metres.
        height: f64,
    },
}

impl ShapeSpec {
    /// The shape this describes, centred on the source's position (a cylinder upright).
    #[must_use]
    pub fn shape(&self) -> Shape {
        match *self {
            Self::Sphere { radius } => Shape::Sphere { radius },
            Self::Box { size } => Shape::Box { half_extents: [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0] },
            Self::Cylinder { radius, height } => Shape::Cylinder { radius, half_length: height / 2.0 },
        }
    }
}

impl Default for ShapeSpec {
    fn default() -> Self {
        Self::Sphere { radius: 0.1 }
    }
}

/// A position at a time.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time, seconds.
    pub at: f64,
    /// Position in the world (the robot's base at the origin), metres.
    pub position: [f64; 3],
}

/// Periodic motion about the source's position (a waving hand).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Wave {
    /// Amplitude along x, y, z, metres.
    pub amplitude: [f64; 3],
    /// Period, seconds.
    pub period: f64,
}

/// A timed hinge angle.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HingeAngle {
    /// Time, seconds.
    pub at: f64,
    /// Angle about the axis, degrees (right-handed), linear between entries.
    pub angle: f64,
}

/// `hinge = { origin, axis, angles }`: a source (a door) turning about a line.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Hinge {
    /// A point on the hinge line, world metres.
    pub origin: [f64; 3],
    /// The hinge's direction (default: vertical).
    #[serde(default = "up")]
    pub axis: [f64; 3],
    /// Angles over time, held before the first and after the last.
    pub angles: Vec<HingeAngle>,
}

impl SourceSpec {
    /// A source named `name` of kind `kind`: a still, silent sphere of 0.1 m at the origin,
    /// every other field as a file that gives only these two gets it.
    #[must_use]
    pub fn new(name: &str, kind: &str) -> Self {
        Self {
            name: name.to_owned(),
            kind: kind.to_owned(),
            shape: ShapeSpec::default(),
            position: [0.0; 3],
            path: Vec::new(),
            wave: None,
            hinge: None,
            solid: false,
            colour: None,
            face: None,
            sound: Vec::new(),
            present: None,
            tags: Vec::new(),
        }
    }
}

fn up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A time interval.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Interval {
    /// Start, seconds.
    pub from: f64,
    /// End, seconds.
    pub to: f64,
}

impl Interval {
    /// Whether `t` lies in `[from, to)`.
    #[must_use]
    pub fn contains(&self, t: f64) -> bool {
        self.from <= t && t < self.to
    }
}

/// `[[source]]`: a thing in the simulated world.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SourceSpec {
    /// Unique name (the ground truth on events).
    pub name: String,
    /// What it is, e.g. "person", "rattle", "block", "door", "occluder".
    pub kind: String,
    /// Shape (default: a sphere of 0.1 m).
    #[serde(default)]
    pub shape: ShapeSpec,
    /// Position, metres, when there is no path.
    #[serde(default)]
    pub position: [f64; 3],
    /// Timed path: linear between waypoints, held before the first and after the last.
    #[serde(default)]
    pub path: Vec<Waypoint>,
    /// Periodic motion added to the position.
    pub wave: Option<Wave>,
    /// A hinge the source turns on (a door): its pose is turned about the hinge's axis.
    pub hinge: Option<Hinge>,
    /// Whether it pushes the robot's links when they meet (dynamic mode; default: false, it
    /// passes through them, contacts still detected). A kinematic source driven deep into a
    /// multibody can make the solver diverge.
    #[serde(default)]
    pub solid: bool,
    /// Colour name, seen by colour segmentation.
    pub colour: Option<String>,
    /// Face identity, seen by face detection.
    pub face: Option<String>,
    /// Intervals when it makes sound.
    #[serde(default)]
    pub sound: Vec<Interval>,
    /// When it is in the world at all (default: always).
    pub present: Option<Interval>,
    /// Words added to the events it causes (e.g. "person").
    #[serde(default)]
    pub tags: Vec<String>,
}
