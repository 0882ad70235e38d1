//! The simulated world in the loop: sources as bodies in a Rapier world, a robot loaded from
//! URDF, synthetic SPMs that detect from the world with the resolution, noise, latency and
//! detection model they are configured with, and a head controller that the focus of
//! attention drives.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use ses_core::EventInput;
use ses_dome::unit_from_az_el;

use crate::robot::{RobotError, RobotMode, RobotModel, SimRobot, SimRobotOptions};
use crate::scenario::{Detects, HeadController, RobotModeSpec, Scenario};
use crate::world::{PhysicsWorld, WorldError, WorldOptions};

/// Why the simulation could not be set up, or a step could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The robot could not be loaded or a sensor or joint does not exist on it.
    #[error("{field}: {source}")]
    Robot {
        /// The scenario field, e.g. `robot.spm[2].link`.
        field: String,
        /// What the robot loader said.
        #[source]
        source: RobotError,
    },
    /// The world refused an object.
    #[error("{field}: {message}")]
    World {
        /// The scenario field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The world refused a change during a step.
    #[error("step at {t} s: {what}: {error}")]
    Step {
        /// The step's time, seconds.
        t: f64,
        /// What the step was doing, naming the source.
        what: String,
        /// What the world said.
        #[source]
        error: WorldError,
    },
}

pub use ses_shape::Shape;

mod delivery;
mod faults;
mod head;
mod noise;
mod sources;
mod spm;
mod views;

pub use views::{RobotShape, SensorMount};

use delivery::Delivery;
use faults::{Faults, Gate};
use sources::{SourceState, shape_of, source_motion, source_pose};
use spm::{Scene, Sensing, SpmCore};

/// Head targets closer than this to the current ones are left alone (0.5 deg).
const HEAD_DEADBAND_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// How far away a focus without a known range is aimed at, metres: far enough that every
/// head looks parallel to the direction the SES frame sees it in.
const FAR_M: f64 = 1000.0;

/// A sensor's pose at one sample.
#[derive(Debug, Clone, Copy)]
struct SensorPose {
    /// In the world, where sources and colliders are.
    world: Isometry3<f64>,
    /// In the SES frame, where it reports.
    ses: Isometry3<f64>,
}

/// A joint script with its joint resolved to an index of the robot's model.
struct ScriptedJoint {
    joint: usize,
    points: Vec<crate::scenario::JointPoint>,
}

/// Queues a report of an SPM sensed at `t`: released after its latency and jitter,
/// remembered for a stuck fault, and passed through its other faults.
fn report(core: &mut SpmCore, faults: &mut Faults, delivery: &mut Delivery, t: f64, input: EventInput) {
    let jitter = Normal::new(0.0, core.spec.jitter).map_or(0.0, |n| n.sample(&mut core.rng));
    let mut release = t + (core.latency_secs + jitter).max(0.0);
    faults.remember(&input);
    for input in faults.corrupt(&mut release, input) {
        delivery.push(release, input);
    }
}

/// An SPM: what it has, what it senses, and its faults around both.
struct SpmState {
    core: SpmCore,
    /// Its injected faults, around what it senses.
    faults: Faults,
    sensing: Box<dyn Sensing>,
}

/// The world, the robot and the SPMs of one run.
pub struct Simulation {
    world: PhysicsWorld,
    robot: Option<SimRobot>,
    sources: Vec<SourceState>,
    spms: Vec<SpmState>,
    /// Reports waiting out their latency.
    delivery: Delivery,
    head: crate::scenario::HeadSpec,
    gaze: crate::scenario::GazeSpec,
    gaze_spms: Vec<usize>,
    /// Scripted joints, resolved when the simulation was built.
    scripts: Vec<ScriptedJoint>,
    time_secs: f64,
    ses_frame: String,
    /// The SES frame in the `ses_frame` link (`ses_frame_offset`, `ses_frame_rpy`).
    link_from_ses: Isometry3<f64>,
    /// The heads the controller aims, solved through the robot's kinematics.
    chains: Vec<crate::gaze::HeadChain>,
    recoveries: u64,
    warnings: Vec<String>,
    sensing_secs: f64,
}

/// A stream seed for one named part of the run, so that adding an SPM does not change what
/// the others draw (FNV-1a of the name, mixed with the run's seed).
pub(crate) fn stream_seed(seed: u64, name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

pub(crate) fn iso_from(offset: &[f64; 3], rpy_deg: &[f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(offset[0], offset[1], offset[2]),
        UnitQuaternion::from_euler_angles(rpy_deg[0].to_radians(), rpy_deg[1].to_radians(), rpy_deg[2].to_radians()),
    )
}

fn quantise(x_deg: f64, resolution_deg: f64) -> f64 {
    if resolution_deg > 0.0 { (x_deg / resolution_deg).round() * resolution_deg } else { x_deg }
}

impl Simulation {
    /// Sets up the world, the robot and the SPMs of `scenario` with `seed`.
    ///
    /// # Errors
    /// [`SimError`] naming the scenario field that refers to something missing, or holds a
    /// value a file would have been refused for (a script's target that is not a number).
    pub fn new(scenario: &Scenario, seed: u64) -> Result<Self, SimError> {
        let timestep = 1.0 / scenario.scenario.physics_hz;
        let mut world = PhysicsWorld::new(WorldOptions { timestep_secs: timestep, ..WorldOptions::default() })
            .map_err(|e| SimError::World { field: "scenario.physics_hz".into(), message: e.to_string() })?;
        let mut sources = Vec::new();
        for (i, spec) in scenario.sources.iter().enumerate() {
            let (shape, radius_m) = shape_of(&spec.shape);
            let pose = source_pose(spec, 0.0);
            let position = pose.translation.vector;
            let tag = i as u64;
            let present = spec.present.is_none_or(|p| p.contains(0.0));
            let object = world
                .add_object(&shape, &pose, source_motion(spec), tag)
                .map_err(|e| SimError::World { field: format!("source[{i}]"), message: e.to_string() })?;
            let mut state = SourceState {
                spec: spec.clone(),
                object: Some(object),
                position,
                velocity: Vector3::zeros(),
                radius_m,
                tag,
            };
            if !present {
                Self::hide(&mut world, &mut state)
                    .map_err(|e| SimError::World { field: format!("source[{i}]"), message: e.to_string() })?;
            }
            sources.push(state);
        }
        let mut robot = None;
        let mut warnings = Vec::new();
        let mut spms = Vec::new();
        let mut head = crate::scenario::HeadSpec::default();
        let mut gaze = crate::scenario::GazeSpec::default();
        let mut scripts = Vec::new();
        let mut ses_frame = "base_link".to_owned();
        let mut link_from_ses = Isometry3::identity();
        let mut chains = Vec::new();
        if let Some(spec) = &scenario.robot {
            let path = scenario.resolve(&spec.urdf);
            let search: Vec<_> = spec.search_path.iter().map(|p| scenario.resolve(p)).collect();
            let loaded = RobotModel::load(&path, &search)
                .map_err(|source| SimError::Robot { field: "robot.urdf".into(), source })?;
            let mode = match spec.mode {
                RobotModeSpec::Kinematic => RobotMode::Kinematic,
                RobotModeSpec::Dynamic => RobotMode::Dynamic,
            };
            warnings.extend(loaded.warnings.iter().map(|w| format!("robot.urdf: {w}")));
            let options = SimRobotOptions {
                mode,
                world_from_base: iso_from(&spec.pose.position, &spec.pose.rpy),
                ..SimRobotOptions::default()
            };
            let sim_robot = SimRobot::new(loaded.model, &mut world, &options)
                .map_err(|source| SimError::Robot { field: "robot".into(), source })?;
            sim_robot
                .frame_pose(&spec.ses_frame, &Isometry3::identity())
                .map_err(|source| SimError::Robot { field: "robot.ses_frame".into(), source })?;
            chains = crate::gaze::chains(sim_robot.model(), &spec.head, &spec.spm)
                .map_err(|crate::scenario::FieldError { field, message }| SimError::World { field, message })?;
            if spec.head.controller != HeadController::Fixed
                && let Ok(ses_link) = sim_robot.model().link_index(&spec.ses_frame)
                && let Some(j) = crate::gaze::moved_by_chains(&chains, sim_robot.model(), ses_link)
            {
                return Err(SimError::World {
                    field: "robot.ses_frame".into(),
                    message: format!(
                        "link `{}` is turned by the head joint `{}`: the SES frame must not move with the head it steers (put it on a link before the head's joints, or set [robot.head] controller = \"fixed\")",
                        spec.ses_frame,
                        sim_robot.model().joints()[j].name
                    ),
                });
            }
            // A joint that a script drives must exist and move, and its targets be numbers:
            // checked here, once, so that a step has nothing to refuse.
            for (i, script) in spec.script.iter().enumerate() {
                let joint = sim_robot
                    .actuated_joint_index(&script.joint)
                    .map_err(|source| SimError::Robot { field: format!("robot.script[{i}].joint"), source })?;
                if let Some(p) = script.points.iter().find(|p| !p.at.is_finite() || !p.position.is_finite()) {
                    return Err(SimError::World {
                        field: format!("robot.script[{i}].points"),
                        message: format!(
                            "expected finite times and positions, found at = {}, position = {}",
                            p.at, p.position
                        ),
                    });
                }
                scripts.push(ScriptedJoint { joint, points: script.points.clone() });
            }
            for (i, s) in spec.spm.iter().enumerate() {
                let exclude = sim_robot
                    .rigidly_attached_colliders(&s.link)
                    .map_err(|source| SimError::Robot { field: format!("robot.spm[{i}].link"), source })?;
                for joint in &s.joints {
                    sim_robot
                        .joint_position(joint)
                        .map_err(|source| SimError::Robot { field: format!("robot.spm[{i}].joints"), source })?;
                }
                let (resolution, latency, age_limit) = s.detects.defaults();
                spms.push(SpmState {
                    core: SpmCore {
                        rng: StdRng::seed_from_u64(stream_seed(seed, &s.name)),
                        next_sample: 0.0,
                        link_from_sensor: iso_from(&s.offset, &s.rpy),
                        exclude,
                        resolution_deg: s.resolution.unwrap_or(resolution),
                        noise: noise::ErrorModel::new(&s.noise, s.detects, seed, &s.name),
                        latency_secs: s.latency.unwrap_or(latency),
                        age_limit_secs: s.age_limit.unwrap_or(age_limit),
                        one_d: s.one_d.unwrap_or(s.detects == Detects::Sound),
                        spec: s.clone(),
                    },
                    faults: Faults::new(
                        s.faults.clone(),
                        StdRng::seed_from_u64(stream_seed(seed, &format!("{}/faults", s.name))),
                    ),
                    sensing: spm::sensing_for(s.detects),
                });
            }
            head = spec.head.clone();
            gaze = spec.gaze.clone();
            ses_frame = spec.ses_frame.clone();
            link_from_ses = iso_from(&spec.ses_frame_offset, &spec.ses_frame_rpy);
            robot = Some(sim_robot);
        }
        world.refresh_queries();
        let gaze_spms = spms.iter().enumerate().filter(|(_, s)| s.core.spec.needs_gaze).map(|(i, _)| i).collect();
        Ok(Self {
            world,
            robot,
            sources,
            spms,
            delivery: Delivery::default(),
            head,
            gaze,
            gaze_spms,
            scripts,
            time_secs: 0.0,
            ses_frame,
            link_from_ses,
            chains,
            recoveries: 0,
            warnings,
            sensing_secs: 0.0,
        })
    }

    /// Takes a source out of the world (it left, or its `present` interval ended).
    fn hide(world: &mut PhysicsWorld, source: &mut SourceState) -> Result<(), WorldError> {
        source.object.take().map_or(Ok(()), |object| world.remove_object(object))
    }

    /// The physics step, seconds.
    #[must_use]
    pub fn timestep_secs(&self) -> f64 {
        self.world.timestep_secs()
    }

    /// Advances the world by one physics step, ending at time `t`: sources move along their
    /// paths, scripted joints get their targets, the robot and the world step, and every SPM
    /// whose sample is due detects.
    ///
    /// # Errors
    /// [`SimError::Step`] when the world refuses to move or remove a source's object (a pose
    /// that is not finite, from a path built in code rather than a checked file).
    pub fn step(&mut self, t: f64) -> Result<(), SimError> {
        let dt = t - self.time_secs;
        for (i, source) in self.sources.iter_mut().enumerate() {
            let present = source.spec.present.is_none_or(|p| p.contains(t));
            let pose = source_pose(&source.spec, t);
            let position = pose.translation.vector;
            source.velocity = if dt > 0.0 { (position - source.position) / dt } else { Vector3::zeros() };
            source.position = position;
            match (present, source.object) {
                (true, Some(object)) => {
                    self.world.set_object_pose(object, &pose).map_err(|error| SimError::Step {
                        t,
                        what: format!("moving source `{}`", source.spec.name),
                        error,
                    })?;
                }
                (true, None) => {
                    let (shape, _) = shape_of(&source.spec.shape);
                    let object = self.world.add_object(&shape, &pose, source_motion(&source.spec), i as u64);
                    source.object = Some(object.map_err(|error| SimError::Step {
                        t,
                        what: format!("adding source `{}`", source.spec.name),
                        error,
                    })?);
                }
                (false, Some(_)) => Self::hide(&mut self.world, source).map_err(|error| SimError::Step {
                    t,
                    what: format!("removing source `{}`", source.spec.name),
                    error,
                })?,
                (false, None) => {}
            }
        }
        if let Some(robot) = &mut self.robot {
            for script in &self.scripts {
                if let Some(point) = script.points.iter().rev().find(|p| p.at <= t) {
                    // Resolved and checked finite when built: nothing to refuse.
                    robot.set_joint_target_at(script.joint, point.position.to_radians()).ok();
                }
            }
            if self.head.controller == HeadController::Scripted
                && let Some(point) = self.head.script.iter().rev().find(|p| p.at <= t)
            {
                let target = unit_from_az_el(point.az, point.el) * FAR_M;
                Self::aim(robot, &self.chains, &self.ses_frame, &self.link_from_ses, &Point3::from(target));
            }
            // Rapier's multibody solver can diverge (a solid source driven deep into an arm)
            // and then panics inside its own step: catch it and put the robot back.
            let world = &mut self.world;
            let stepped =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| robot.step(world, dt.max(0.0)))).is_ok();
            if !stepped || (robot.mode() == RobotMode::Dynamic && !robot.state_is_finite()) {
                self.recover_robot();
            }
        } else {
            self.world.step();
        }
        self.time_secs = t;
        let sensing = std::time::Instant::now();
        for i in 0..self.spms.len() {
            if self.spms[i].core.next_sample <= t {
                let period = 1.0 / self.spms[i].core.spec.rate;
                while self.spms[i].core.next_sample <= t {
                    self.spms[i].core.next_sample += period;
                }
                if self.holds_gaze(i, t) {
                    self.sample(i, t);
                } else {
                    // Without the head it sees nothing: a target is acquired afresh.
                    self.spms[i].sensing.reset();
                }
            }
        }
        self.sensing_secs += sensing.elapsed().as_secs_f64();
        Ok(())
    }

    /// The dynamic solver diverged (NaN or infinite joint state, as a source driven deep into
    /// the multibody can cause): the robot is put back, at rest at its neutral posture with
    /// its targets kept, rather than letting the next step panic inside the solver.
    fn recover_robot(&mut self) {
        let Some(broken) = self.robot.take() else { return };
        let model = broken.model().clone();
        let mode = broken.mode();
        let world_from_base = broken.world_from_base();
        let targets = broken.joint_targets().to_vec();
        broken.remove_from(&mut self.world);
        // Put back where it stood ([robot.pose]), not at the world's origin.
        let options = SimRobotOptions { mode, world_from_base, ..SimRobotOptions::default() };
        if let Ok(mut robot) = SimRobot::new(model, &mut self.world, &options) {
            for (j, target) in targets.into_iter().enumerate() {
                // Refused for a fixed joint (no target to keep) and a diverged one (none worth
                // keeping): the others keep theirs.
                robot.set_joint_target_at(j, target).ok();
            }
            self.robot = Some(robot);
        }
        self.recoveries += 1;
        for spm in &mut self.spms {
            spm.core.exclude = self
                .robot
                .as_ref()
                .and_then(|r| r.rigidly_attached_colliders(&spm.core.spec.link).ok())
                .unwrap_or_default();
        }
        self.world.refresh_queries();
    }

    /// What the loaders repaired or ignored while setting up (a mesh replaced by a
    /// primitive, a clamped mass), one message each.
    #[must_use]
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Wall-clock seconds the SPMs spent sampling (detection, ray casts, measurement) so far;
    /// the rest of [`Simulation::step`] is physics.
    #[must_use]
    pub fn sensing_secs(&self) -> f64 {
        self.sensing_secs
    }

    /// How often the dynamic solver diverged and the robot was put back.
    #[must_use]
    pub fn robot_recoveries(&self) -> u64 {
        self.recoveries
    }

    /// Whether SPM `i` may detect now: SPMs that need the gaze take turns holding the head,
    /// with a hand-over gap between holders.
    fn holds_gaze(&self, i: usize, t: f64) -> bool {
        if !self.spms[i].core.spec.needs_gaze {
            return true;
        }
        let n = self.gaze_spms.len();
        if n <= 1 {
            return true;
        }
        let turn = self.gaze.hold + self.gaze.handover;
        let k = (t / turn).floor();
        let within = t - k * turn;
        let holder = self.gaze_spms[(k as usize) % n];
        holder == i && within < self.gaze.hold
    }

    /// The SES frame in the world now (the world's origin without a robot).
    #[must_use]
    pub fn world_from_ses(&self) -> Isometry3<f64> {
        self.robot
            .as_ref()
            .and_then(|r| r.frame_pose_in_world(&self.ses_frame, &self.link_from_ses).ok())
            .unwrap_or_else(Isometry3::identity)
    }

    /// The pose of SPM `i` now: in the world (where its rays and fields of view are tested
    /// against the sources) and in the SES frame (where it reports).
    fn sensor_pose(&self, i: usize) -> Option<SensorPose> {
        let robot = self.robot.as_ref()?;
        let spm = &self.spms[i];
        let world_from_sensor = robot.frame_pose_in_world(&spm.core.spec.link, &spm.core.link_from_sensor).ok()?;
        let ses_from_world = self.world_from_ses().inverse();
        Some(SensorPose { world: world_from_sensor, ses: ses_from_world * world_from_sensor })
    }

    fn sample(&mut self, i: usize, t: f64) {
        match self.spms[i].faults.gate(t) {
            Gate::Working => {}
            Gate::Dropped => {
                // A dead sensor sees nothing: a target is acquired afresh after it.
                self.spms[i].sensing.reset();
                return;
            }
            Gate::Stuck => {
                if let Some(input) = self.spms[i].faults.last_report().cloned() {
                    let release = t + self.spms[i].core.latency_secs;
                    self.delivery.push(release, input);
                }
                return;
            }
        }
        let Some(pose) = self.sensor_pose(i) else { return };
        let Self { spms, sources, world, robot, delivery, .. } = self;
        let Some(robot) = robot.as_ref() else { return };
        let SpmState { core, faults, sensing } = &mut spms[i];
        let storm = if sensing.has_field_of_view() {
            faults.storm(t, core.spec.rate, core.spec.fov, core.spec.range, &pose.world)
        } else {
            Vec::new()
        };
        let scene = Scene { sources, world, robot };
        sensing.sense(core, &scene, t, &pose, storm, &mut |core, input| report(core, faults, delivery, t, input));
    }

    /// Release time of the next input waiting out its latency.
    #[must_use]
    pub fn next_release(&self) -> Option<f64> {
        self.delivery.next_release()
    }

    /// The next input whose latency has passed by `t`.
    pub fn pop_release(&mut self, t: f64) -> Option<(f64, EventInput)> {
        self.delivery.pop_until(t)
    }
}
