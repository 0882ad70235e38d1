//! The `[robot]` section of a scenario file: the URDF and where it stands, the SES frame, the
//! head controller and its chains, gaze arbitration, scripted joints, and the synthetic SPMs
//! with their faults.

use std::path::PathBuf;

use serde::Deserialize;

use super::{Interval, NoiseSpec, one};

/// What a synthetic SPM detects (spec 8, seed Table 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Detects {
    /// Moving sources (infrared or visual motion detection).
    Motion,
    /// Sources that are sounding (sound localisation).
    Sound,
    /// Sources with a face identity (face detection / recognition).
    Face,
    /// Sources with a colour (colour segmentation).
    Colour,
    /// Objects recognised by kind (Robonaut's object recognition: a wrench, a drill); the
    /// identifier is the source's `kind`. Occluders are not objects.
    Object,
    /// Sources near the sensor (hand proximity).
    Proximity,
    /// Sources touching the sensor (palm touch).
    Touch,
    /// The arm coming to rest after moving (grasp: "arm velocity stopped"): an event at the
    /// mount when the fastest of `joints` falls below `threshold` rad/s.
    ArmStopped,
    /// The hand closing or opening: an event at the mount when `joints` pass `threshold` of
    /// their range (identifier "closed" or "opened").
    Gripper,
    /// Arm force/torque (dynamic mode): an event at the mount when the largest effort of
    /// `joints` rises above `threshold` N m.
    Force,
}

impl Detects {
    /// The seed's numbers for this kind of module (spec 8): resolution (deg), latency (s) and
    /// age limit (s).
    #[must_use]
    pub fn defaults(self) -> (f64, f64, f64) {
        match self {
            Self::Motion | Self::Sound => (15.0, 0.2, 30.0),
            Self::Face => (0.3, 0.8, 60.0),
            Self::Colour | Self::Object => (0.3, 0.5, 60.0),
            Self::Proximity | Self::Touch | Self::ArmStopped | Self::Gripper | Self::Force => (5.0, 0.5, 60.0),
        }
    }

    /// The default error model of this kind of module: per-reading standard deviation and
    /// per-source bias standard deviation, degrees.
    ///
    /// The total, sqrt(stddev^2 + bias_stddev^2), is 6.8 deg for IR and 8.5 deg for sound:
    /// with the 15-deg quantisation that gives a mean error magnitude across trials near
    /// ISAC's measured 6.658 and 7.894 deg (spec 8). Most of it is the bias: a 15-deg module
    /// reads a still source at one node, as the seed's did, with 1 deg of jitter to move it
    /// across a node's edge now and then. Cameras: 0.5 deg in all, 0.1 of it jitter; the
    /// hand's modules: 2 deg, 0.5 of it jitter.
    #[must_use]
    pub fn noise_defaults(self) -> (f64, f64) {
        let split = |total: f64, jitter: f64| (jitter, (total * total - jitter * jitter).sqrt());
        match self {
            Self::Motion => split(6.8, 1.0),
            Self::Sound => split(8.5, 1.0),
            Self::Face | Self::Colour | Self::Object => split(0.5, 0.1),
            Self::Proximity | Self::Touch | Self::ArmStopped | Self::Gripper | Self::Force => split(2.0, 0.5),
        }
    }

    /// Whether it reads the robot's own joints rather than the world.
    #[must_use]
    pub fn is_proprioceptive(self) -> bool {
        matches!(self, Self::ArmStopped | Self::Gripper | Self::Force)
    }

    /// The default threshold of a proprioceptive module: rad/s, share of range, N m.
    #[must_use]
    pub fn default_threshold(self) -> f64 {
        match self {
            Self::ArmStopped => 0.05,
            Self::Gripper => 0.8,
            Self::Force => 5.0,
            _ => 0.0,
        }
    }
}

/// `[[robot.spm]]`: a synthetic sensory processing module mounted on the robot.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpmSpec {
    /// Module name, e.g. `"ir_motion"` (the events' `spm`).
    pub name: String,
    /// Modality, e.g. `"ir"`, `"sound"`, `"visual"`, `"hand"` (the events' `sensor`).
    pub sensor: String,
    /// What it detects.
    pub detects: Detects,
    /// The link it is mounted on; it senses along the mount's +x axis.
    pub link: String,
    /// Mount offset in the link's frame, metres.
    #[serde(default)]
    pub offset: [f64; 3],
    /// Mount rotation in the link's frame, roll-pitch-yaw in degrees.
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Angular resolution (quantisation), degrees (default: by kind, spec 8).
    pub resolution: Option<f64>,
    /// The angular error model (`noise = 6.8`, a per-reading standard deviation in degrees as
    /// in the first releases, or `[robot.spm.noise]` with SDFormat's fields: `stddev`,
    /// `bias_mean`, `bias_stddev`, `dynamic_bias_stddev`, `dynamic_bias_correlation_time`;
    /// default: by kind, mostly a bias drawn once per source).
    #[serde(default)]
    #[schemars(with = "super::noise::NoiseSchema")]
    pub noise: NoiseSpec,
    /// A fixed offset added to the azimuth, degrees (default: 0): a sensor mounted turned.
    #[serde(default)]
    pub bias: f64,
    /// Mean latency, seconds (default: by kind).
    pub latency: Option<f64>,
    /// Standard deviation of the latency, seconds (default: 0.02).
    #[serde(default = "default_jitter")]
    pub jitter: f64,
    /// Age limit of its events, seconds (default: by kind).
    pub age_limit: Option<f64>,
    /// Probability of detecting a detectable source at a sample (default: 1).
    #[serde(default = "one")]
    pub detection_probability: f64,
    /// False alarms per second, Poisson (default: 0).
    #[serde(default)]
    pub false_alarm_rate: f64,
    /// Full opening angle of the field of view, degrees (default: 360, everywhere).
    #[serde(default = "full_circle")]
    pub fov: f64,
    /// Range, metres (default: 10).
    #[serde(default = "ten")]
    pub range: f64,
    /// Samples per second (default: 10).
    #[serde(default = "ten")]
    pub rate: f64,
    /// Detects only while it holds the gaze (visual modules; default: false).
    #[serde(default)]
    pub needs_gaze: bool,
    /// Seconds a source must stay detectable (in view, in range, unhidden, and for a gaze
    /// module with the head held) before the module reports it: the time a camera takes to
    /// centre a new target (default: 0). The seed's ISAC took about 2 s to turn its head to a
    /// visual module's target. A dropout restarts it; proprioceptive modules (arm_stopped,
    /// gripper, force) report changes of the robot's own state and ignore it.
    #[serde(default)]
    pub acquire: f64,
    /// Reports azimuth only (default: true for sound, false otherwise).
    pub one_d: Option<bool>,
    /// Extra tags on every event it posts.
    #[serde(default)]
    pub tags: Vec<String>,
    /// The joints a proprioceptive module (arm_stopped, gripper, force) reads.
    #[serde(default)]
    pub joints: Vec<String>,
    /// Its threshold (default by kind: 0.05 rad/s, 0.8 of the range, 5 N m).
    pub threshold: Option<f64>,
    /// Injected faults (`[robot.spm.faults]`, default: none), for robustness tests.
    #[serde(default)]
    pub faults: FaultSpec,
}

/// A burst of false alarms.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Storm {
    /// Start, seconds.
    pub from: f64,
    /// End, seconds.
    pub to: f64,
    /// False alarms per second during the burst (up to 100,000).
    pub rate: f64,
}

/// `[robot.spm.faults]`: what a broken sensor does. Faults draw from their own random stream,
/// so adding them does not change what the SPM reports when it works.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Intervals in which the SPM reports nothing.
    #[serde(default)]
    pub dropout: Vec<Interval>,
    /// Intervals in which the SPM repeats its last report at every sample.
    #[serde(default)]
    pub stuck: Vec<Interval>,
    /// Bursts of false alarms.
    #[serde(default)]
    pub storm: Vec<Storm>,
    /// Probability that a report's azimuth or elevation is NaN or infinite.
    #[serde(default)]
    pub non_finite: f64,
    /// Probability that a report is posted twice.
    #[serde(default)]
    pub duplicate: f64,
    /// Probability that a report's detection time lies in the future (a negative latency).
    #[serde(default)]
    pub future: f64,
    /// Extra standard deviation of the delivery delay, seconds: reports arrive out of order.
    #[serde(default)]
    pub disorder: f64,
}

impl FaultSpec {
    /// Whether any fault is configured.
    #[must_use]
    pub fn any(&self) -> bool {
        *self != Self::default()
    }
}

impl SpmSpec {
    /// An SPM named `name` on `link`, every other field as a file that gives only these four
    /// gets it: for scenarios built in code (`ses generate`, a sweep written as a program).
    #[must_use]
    pub fn new(name: &str, sensor: &str, detects: Detects, link: &str) -> Self {
        Self {
            name: name.to_owned(),
            sensor: sensor.to_owned(),
            detects,
            link: link.to_owned(),
            offset: [0.0; 3],
            rpy: [0.0; 3],
            resolution: None,
            noise: NoiseSpec::default(),
            bias: 0.0,
            latency: None,
            jitter: default_jitter(),
            age_limit: None,
            detection_probability: one(),
            false_alarm_rate: 0.0,
            fov: full_circle(),
            range: ten(),
            rate: ten(),
            needs_gaze: false,
            acquire: 0.0,
            one_d: None,
            tags: Vec::new(),
            joints: Vec::new(),
            threshold: None,
            faults: FaultSpec::default(),
        }
    }
}

fn default_jitter() -> f64 {
    0.02
}

fn full_circle() -> f64 {
    360.0
}

fn ten() -> f64 {
    10.0
}

/// How the head moves (`[robot.head]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HeadController {
    /// Turns toward the focus of attention (default).
    #[default]
    Follow,
    /// Stays where it is.
    Fixed,
    /// Follows `[[robot.head.script]]`.
    Scripted,
}

/// A scripted gaze direction.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GazePoint {
    /// From this time, seconds.
    pub at: f64,
    /// Azimuth, degrees.
    pub az: f64,
    /// Elevation, degrees.
    pub el: f64,
}

/// Which axis of a camera frame it looks along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum OpticalAxis {
    /// +x, as REP-103's body frames (and every SPM mount here) do (default).
    #[default]
    X,
    /// +z, as REP-103's `_optical` frames do.
    Z,
}

/// `[[robot.head.chain]]`: one head given joint by joint.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HeadChainSpec {
    /// The joints that turn this head, from the SES frame outwards (a waist, a neck yaw, a
    /// head pitch, ...): revolute or continuous joints on the way to the camera.
    pub joints: Vec<String>,
    /// The link whose optical axis is aimed (default: the first gaze-holding SPM mounted on
    /// a link the chain moves, along its mount's +x; else the last joint's child link).
    pub camera: Option<String>,
    /// The camera frame's optical axis (default: `[robot.head] optical_axis`).
    pub optical_axis: Option<OpticalAxis>,
    /// Camera frame offset in the camera link, metres (default: 0).
    #[serde(default)]
    pub camera_offset: [f64; 3],
    /// Camera frame rotation in the camera link, roll-pitch-yaw degrees (default: 0).
    #[serde(default)]
    pub camera_rpy: [f64; 3],
}

/// `[robot.head]`: which joints turn the head(s) and which camera they aim. The controller
/// solves the joints through the robot's kinematics so that the camera's optical axis points
/// at the focus of attention, whatever the joints' axes and signs.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HeadSpec {
    /// The controller (default: "follow").
    #[serde(default)]
    pub controller: HeadController,
    /// Pan joints (one per head; ISAC has two): each pan/tilt pair is a two-joint chain.
    #[serde(default)]
    pub pan: Vec<String>,
    /// Tilt joints, paired with `pan`.
    #[serde(default)]
    pub tilt: Vec<String>,
    /// Camera links aimed by the pan/tilt pairs, one per pair (default: as for a chain).
    #[serde(default)]
    pub camera: Vec<String>,
    /// The camera links' optical axis (default: "x").
    #[serde(default)]
    pub optical_axis: OpticalAxis,
    /// Heads given joint by joint, any number of joints each.
    #[serde(default)]
    pub chain: Vec<HeadChainSpec>,
    /// Scripted gaze for `controller = "scripted"`.
    #[serde(default)]
    pub script: Vec<GazePoint>,
}

/// `[robot.pose]`: where the robot's root link stands in the world.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position of the root link in the world, metres (default: the origin).
    #[serde(default)]
    pub position: [f64; 3],
    /// Rotation of the root link, roll-pitch-yaw degrees (default: 0). A y-up model stands
    /// upright with `rpy = [90, 0, 0]`; gravity stays the world's -z.
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// `[robot.gaze]`: the pan-tilt head is held by one visual SPM at a time.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GazeSpec {
    /// Seconds one SPM holds the head (default: 4).
    #[serde(default = "four")]
    pub hold: f64,
    /// Seconds a hand-over takes, with no holder (default: 2, the seed's).
    #[serde(default = "two")]
    pub handover: f64,
}

impl Default for GazeSpec {
    fn default() -> Self {
        Self { hold: 4.0, handover: 2.0 }
    }
}

fn four() -> f64 {
    4.0
}

fn two() -> f64 {
    2.0
}

/// A scripted joint position.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointPoint {
    /// From this time, seconds.
    pub at: f64,
    /// Target, degrees (or metres for a prismatic joint).
    pub position: f64,
}

/// `[[robot.script]]`: a joint following timed targets (reach and grasp).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointScript {
    /// The joint.
    pub joint: String,
    /// Targets in time order.
    pub points: Vec<JointPoint>,
}

/// How the robot is simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RobotModeSpec {
    /// Joints follow commands within limits; poses by forward kinematics (default).
    #[default]
    Kinematic,
    /// Multibody with motors, for contact dynamics.
    Dynamic,
}

/// `[robot]`.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// URDF file, relative to the scenario file.
    pub urdf: PathBuf,
    /// Folders searched for `package://` and relative mesh paths, relative to the scenario.
    #[serde(default)]
    pub search_path: Vec<PathBuf>,
    /// The link whose frame is the SES frame (default: "base_link"); any link.
    #[serde(default = "base_link")]
    pub ses_frame: String,
    /// The SES frame's offset in that link, metres (default: 0).
    #[serde(default)]
    pub ses_frame_offset: [f64; 3],
    /// The SES frame's rotation in that link, roll-pitch-yaw degrees (default: 0), e.g.
    /// `[0, 0, 180]` to face the SES forward on a robot whose link faces backward.
    #[serde(default)]
    pub ses_frame_rpy: [f64; 3],
    /// Where the root link stands in the world (default: at the origin, unturned).
    #[serde(default)]
    pub pose: PoseSpec,
    /// Simulation mode (default: "kinematic").
    #[serde(default)]
    pub mode: RobotModeSpec,
    /// The head controller.
    #[serde(default)]
    pub head: HeadSpec,
    /// Gaze arbitration between visual SPMs.
    #[serde(default)]
    pub gaze: GazeSpec,
    /// The SPMs.
    #[serde(default)]
    pub spm: Vec<SpmSpec>,
    /// Scripted joints.
    #[serde(default)]
    pub script: Vec<JointScript>,
}

impl RobotSpec {
    /// The robot of the URDF at `urdf`, with no SPMs and every other field as a file that
    /// gives only `urdf` gets it.
    #[must_use]
    pub fn new(urdf: PathBuf) -> Self {
        Self {
            urdf,
            search_path: Vec::new(),
            ses_frame: base_link(),
            ses_frame_offset: [0.0; 3],
            ses_frame_rpy: [0.0; 3],
            pose: PoseSpec::default(),
            mode: RobotModeSpec::default(),
            head: HeadSpec::default(),
            gaze: GazeSpec::default(),
            spm: Vec::new(),
            script: Vec::new(),
        }
    }
}

fn base_link() -> String {
    "base_link".into()
}
