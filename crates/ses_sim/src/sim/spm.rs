//! An SPM at run time: what every module has (its specification, random stream, error
//! model, mount) and its kind of sensing, a [`Sensing`]: an [`Exteroceptive`] module senses
//! the sources around it (in range, in its field of view, in line of sight, for as long as
//! its `acquire` time asks), a [`Proprioceptive`] one the robot's own joints. Faults
//! ([`super::faults`]) wrap either.

use nalgebra::{Isometry3, Point3, Vector3};
use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Poisson};
use rapier3d::geometry::ColliderHandle;
use ses_core::EventInput;
use ses_dome::{az_el_from_unit, unit_from_az_el};

use super::sources::SourceState;
use super::{SensorPose, noise, quantise};
use crate::robot::SimRobot;
use crate::scenario::{Detects, SpmSpec};
use crate::world::{ColliderTag, HitFilter, PhysicsWorld};

/// Speed above which a source counts as moving for motion detection, m/s.
const MOTION_SPEED_M_PER_S: f64 = 0.02;

/// What an SPM senses in: the sources, the world's colliders (for line of sight) and the
/// robot (for its joints).
pub(super) struct Scene<'a> {
    pub(super) sources: &'a [SourceState],
    pub(super) world: &'a PhysicsWorld,
    pub(super) robot: &'a SimRobot,
}

/// What every SPM has, whatever it senses.
pub(super) struct SpmCore {
    pub(super) spec: SpmSpec,
    pub(super) rng: StdRng,
    pub(super) next_sample: f64,
    pub(super) link_from_sensor: Isometry3<f64>,
    /// The colliders of its own link and those rigidly attached, which do not block its view.
    pub(super) exclude: Vec<ColliderHandle>,
    pub(super) resolution_deg: f64,
    pub(super) noise: noise::ErrorModel,
    pub(super) latency_secs: f64,
    pub(super) age_limit_secs: f64,
    pub(super) one_d: bool,
}

/// A kind of sensing (`Send + Sync`: a run moves between threads, e.g. out of Python's lock).
pub(super) trait Sensing: Send + Sync {
    /// One sample at `t` with the sensor at `pose`: every report, handed to `report` as it is
    /// made (its latency and faults come after). `storm` holds false alarms of a fault, points
    /// in the world, reported like detections.
    fn sense(
        &mut self,
        core: &mut SpmCore,
        scene: &Scene<'_>,
        t: f64,
        pose: &SensorPose,
        storm: Vec<Vector3<f64>>,
        report: &mut dyn FnMut(&mut SpmCore, EventInput),
    );

    /// Forgets what it was tracking (it lost the head, or dropped out): a target is acquired
    /// afresh.
    fn reset(&mut self);

    /// Whether it has a field of view for a storm of false alarms to fill.
    fn has_field_of_view(&self) -> bool;
}

/// The sensing of an SPM of this kind.
pub(super) fn sensing_for(detects: Detects) -> Box<dyn Sensing> {
    if detects.is_proprioceptive() {
        Box::new(Proprioceptive { active: None })
    } else {
        Box::new(Exteroceptive { in_view_since: Vec::new() })
    }
}

/// A module that senses the sources around it.
pub(super) struct Exteroceptive {
    /// By source index, since when the source has been detectable without a break (kept
    /// only for an SPM with an `acquire` time).
    in_view_since: Vec<Option<f64>>,
}

impl Sensing for Exteroceptive {
    fn sense(
        &mut self,
        core: &mut SpmCore,
        scene: &Scene<'_>,
        t: f64,
        pose: &SensorPose,
        storm: Vec<Vector3<f64>>,
        report: &mut dyn FnMut(&mut SpmCore, EventInput),
    ) {
        // Geometry in the world's frame, where the sources and the colliders are.
        let world_from_sensor = pose.world;
        let sensor_origin = Point3::from(world_from_sensor.translation.vector);
        let axis = world_from_sensor.rotation * Vector3::x();
        let mut detections: Vec<(Vector3<f64>, Option<usize>)> = Vec::new();
        let mut seen = Vec::new();
        for (s, source) in scene.sources.iter().enumerate() {
            if source.object.is_none() || !detectable(core.spec.detects, source, t) {
                continue;
            }
            let offset = source.position - sensor_origin.coords;
            let distance = offset.norm();
            let spec = &core.spec;
            let surface_distance = (distance - source.radius_m).max(0.0);
            let in_range = match spec.detects {
                Detects::Touch => surface_distance <= 0.01,
                _ => surface_distance <= spec.range,
            };
            if !in_range || distance <= 1e-9 {
                continue;
            }
            let cos_half = (spec.fov / 2.0).to_radians().cos();
            if spec.fov < 360.0 && offset.dot(&axis) < cos_half * distance {
                continue;
            }
            // Sound goes round obstacles; light does not.
            if spec.detects != Detects::Sound
                && !line_of_sight(scene.world, &core.exclude, &sensor_origin, &offset, source)
            {
                continue;
            }
            if core.spec.acquire > 0.0 {
                seen.push(s);
            }
            detections.push((source.position, Some(s)));
        }
        let spm = &mut *core;
        if spm.spec.acquire > 0.0 {
            // A target is reported once it has stayed in view for `acquire` seconds.
            let since = &mut self.in_view_since;
            since.resize(scene.sources.len(), None);
            // `seen` is in source order: one pass, not a search per source.
            let mut in_view = seen.iter().copied().peekable();
            for (k, slot) in since.iter_mut().enumerate() {
                *slot = if in_view.next_if_eq(&k).is_some() { Some(slot.unwrap_or(t)) } else { None };
            }
            let acquire = spm.spec.acquire;
            detections.retain(|d| d.1.is_some_and(|k| since[k].is_some_and(|from| t - from >= acquire - 1e-9)));
        }
        detections.retain(|_| spm.rng.random_bool(spm.spec.detection_probability));
        if spm.spec.false_alarm_rate > 0.0
            && let Ok(poisson) = Poisson::new(spm.spec.false_alarm_rate / spm.spec.rate)
        {
            let count = poisson.sample(&mut spm.rng) as u64;
            for _ in 0..count.min(10_000) {
                // A direction inside the field of view, at a nominal range.
                let half = (spm.spec.fov / 2.0).min(180.0);
                let az = spm.rng.random_range(-half..=half);
                let el = spm.rng.random_range(-half.min(90.0)..=half.min(90.0));
                let in_sensor = unit_from_az_el(az, el) * spm.spec.range.min(3.0);
                detections.push(((world_from_sensor * Point3::from(in_sensor)).coords, None));
            }
        }
        detections.extend(storm.into_iter().map(|p| (p, None)));
        for (position, source) in detections {
            let input = measure(core, scene.sources, t, pose, &position, source);
            report(core, input);
        }
    }

    fn reset(&mut self) {
        self.in_view_since.clear();
    }

    fn has_field_of_view(&self) -> bool {
        true
    }
}

/// A module that reads the robot's own joints.
pub(super) struct Proprioceptive {
    /// Its state at its last sample (moving, closed, loaded), `None` before the first.
    active: Option<bool>,
}

impl Sensing for Proprioceptive {
    /// A module that reads the robot's own joints (grasp: the arm stopping, the hand closing
    /// or opening; arm force): an event at its mount when its state changes. The source is
    /// the one nearest the mount within 0.3 m (what the hand is grasping), if any.
    fn sense(
        &mut self,
        core: &mut SpmCore,
        scene: &Scene<'_>,
        t: f64,
        pose: &SensorPose,
        _storm: Vec<Vector3<f64>>,
        report: &mut dyn FnMut(&mut SpmCore, EventInput),
    ) {
        let robot = scene.robot;
        let spec = &core.spec;
        let threshold = spec.threshold.unwrap_or_else(|| spec.detects.default_threshold());
        let joints = spec.joints.iter().filter_map(|j| robot.model().joint_index(j).ok());
        let (now, fires_on) = match spec.detects {
            Detects::ArmStopped => {
                let fastest = joints.map(|j| robot.joint_velocities()[j].abs()).fold(0.0, f64::max);
                // Fires when the arm stops: moving -> still.
                (fastest > threshold, Some(false))
            }
            Detects::Gripper => {
                let (sum, n) = joints.fold((0.0, 0usize), |(sum, n), j| {
                    let info = &robot.model().joints()[j];
                    let span = info.upper - info.lower;
                    let share = if span > 0.0 { (robot.joint_positions()[j] - info.lower) / span } else { 0.0 };
                    (sum + share, n + 1)
                });
                // Fires on closing and on opening.
                (n > 0 && sum / n as f64 >= threshold, None)
            }
            Detects::Force => {
                let names = spec.joints.iter();
                let largest = names
                    .filter_map(|j| robot.joint_effort_estimate(j).ok().flatten())
                    .map(f64::abs)
                    .fold(0.0, f64::max);
                // Hysteresis: loaded above the threshold, unloaded only below half of it, so
                // the swing of a moving arm's effort around the threshold is one event.
                let was_loaded = self.active.unwrap_or(false);
                let loaded = if was_loaded { largest > threshold / 2.0 } else { largest > threshold };
                (loaded, Some(true))
            }
            _ => return,
        };
        let before = self.active.replace(now);
        let changed = before.is_some_and(|b| b != now);
        if !changed || fires_on.is_some_and(|f| f != now) {
            return;
        }
        let mount = pose.ses.translation.vector;
        let mount_in_world = pose.world.translation.vector;
        let source = scene
            .sources
            .iter()
            .enumerate()
            .filter(|(_, s)| s.object.is_some())
            .map(|(k, s)| (k, ((s.position - mount_in_world).norm() - s.radius_m).max(0.0)))
            .filter(|&(_, d)| d <= 0.3)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k);
        let spm = &mut *core;
        let (az, el) = az_el_from_unit(&mount);
        // The event is located at the mount, not at the source: no per-source bias.
        let (az_noise, el_noise) = spm.noise.sample(&mut spm.rng, None, t);
        let az = quantise(az + spm.spec.bias + az_noise, spm.resolution_deg);
        let el = quantise(el + el_noise, spm.resolution_deg).clamp(-90.0, 90.0);
        let mut input = EventInput::new(spm.spec.name.clone(), spm.spec.sensor.clone(), az, Some(el));
        let word = match spm.spec.detects {
            Detects::ArmStopped => "arm_stopped",
            Detects::Gripper if now => "closed",
            Detects::Gripper => "opened",
            _ => "force",
        };
        input.identifier = Some(word.to_owned());
        input.tags = spm.spec.tags.clone();
        input.tags.extend(["grasp".to_owned(), word.to_owned()]);
        input.range_m = Some(mount.norm());
        input.latency_secs = spm.latency_secs;
        input.age_limit_secs = spm.age_limit_secs;
        if let Some(k) = source {
            let src = &scene.sources[k].spec;
            input.tags.extend(src.tags.iter().cloned());
            input.source = Some(src.name.clone());
        }
        input.attributes.insert("t_sampled".into(), format!("{t}"));
        report(core, input);
    }

    fn reset(&mut self) {}

    fn has_field_of_view(&self) -> bool {
        false
    }
}

/// Whether a source is something an SPM that detects `detects` can sense now.
fn detectable(detects: Detects, source: &SourceState, t: f64) -> bool {
    match detects {
        Detects::Motion => source.velocity.norm() > MOTION_SPEED_M_PER_S,
        Detects::Sound => source.spec.sound.iter().any(|iv| iv.contains(t)),
        Detects::Face => source.spec.face.is_some(),
        Detects::Colour => source.spec.colour.is_some(),
        Detects::Object => source.spec.kind != "occluder",
        Detects::Proximity | Detects::Touch => true,
        Detects::ArmStopped | Detects::Gripper | Detects::Force => false,
    }
}

/// Whether the first thing a ray from the sensor toward the source hits is the source.
fn line_of_sight(
    world: &PhysicsWorld,
    exclude: &[ColliderHandle],
    origin: &Point3<f64>,
    offset: &Vector3<f64>,
    source: &SourceState,
) -> bool {
    let filter = HitFilter::excluding(exclude);
    match world.cast_ray(origin, offset, offset.norm() + source.radius_m, &filter) {
        Some(hit) => matches!(hit.tag, Some(ColliderTag::Object(tag)) if tag == source.tag),
        None => true,
    }
}

/// What the SPM reports of a point (in the world): the direction in its own frame with
/// bias, noise and quantisation, brought into the SES frame with the sensor's pose at
/// detection time and the range (spec 7, known range).
fn measure(
    core: &mut SpmCore,
    sources: &[SourceState],
    t: f64,
    pose: &SensorPose,
    position: &Vector3<f64>,
    source: Option<usize>,
) -> EventInput {
    let ses_from_sensor = &pose.ses;
    let in_sensor = pose.world.inverse() * Point3::from(*position);
    let range = in_sensor.coords.norm();
    let (az, el) = az_el_from_unit(&in_sensor.coords);
    let spm = core;
    let named = source.map(|k| (k, sources[k].spec.name.as_str()));
    let (az_noise, el_noise) = spm.noise.sample(&mut spm.rng, named, t);
    let az = quantise(az + spm.spec.bias + az_noise, spm.resolution_deg);
    let el = quantise((el + el_noise).clamp(-90.0, 90.0), spm.resolution_deg).clamp(-90.0, 90.0);
    let measured = ses_core::frames::known_range(ses_from_sensor, &Point3::from(unit_from_az_el(az, el) * range));
    let (az_ses, el_ses) = az_el_from_unit(&measured.coords);
    // The range of the point the event stands for, from the SES frame's origin (as its
    // direction is), not from the sensor.
    let range = measured.coords.norm();
    let mut tags = spm.spec.tags.clone();
    let mut identifier = None;
    let mut source_name = None;
    if let Some(s) = source {
        let src = &sources[s].spec;
        tags.extend(src.tags.iter().cloned());
        tags.push(src.kind.clone());
        identifier = match spm.spec.detects {
            Detects::Face => src.face.clone(),
            Detects::Colour => src.colour.clone(),
            Detects::Object => Some(src.kind.clone()),
            _ => None,
        };
        source_name = Some(src.name.clone());
    }
    if spm.spec.detects == Detects::Face {
        tags.push("face".into());
    }
    let mut input =
        EventInput::new(spm.spec.name.clone(), spm.spec.sensor.clone(), az_ses, (!spm.one_d).then_some(el_ses));
    input.identifier = identifier;
    input.tags = tags;
    input.range_m = Some(range);
    input.latency_secs = spm.latency_secs;
    input.age_limit_secs = spm.age_limit_secs;
    input.source = source_name;
    input.attributes.insert("t_sampled".into(), format!("{t}"));
    input
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Interval, SourceSpec};

    fn source(spec: SourceSpec, velocity: Vector3<f64>) -> SourceState {
        SourceState { spec, object: None, position: Vector3::zeros(), velocity, radius_m: 0.1, tag: 0 }
    }

    #[test]
    fn each_kind_of_module_detects_its_own_kind_of_source() {
        let mut person = SourceSpec::new("p", "person");
        person.face = Some("kim".into());
        person.sound = vec![Interval { from: 1.0, to: 2.0 }];
        let still = source(person.clone(), Vector3::zeros());
        let walking = source(person, Vector3::new(0.5, 0.0, 0.0));
        assert!(!detectable(Detects::Motion, &still, 0.0));
        assert!(detectable(Detects::Motion, &walking, 0.0));
        assert!(detectable(Detects::Face, &still, 0.0));
        assert!(!detectable(Detects::Colour, &still, 0.0), "no colour given");
        assert!(!detectable(Detects::Sound, &still, 0.5) && detectable(Detects::Sound, &still, 1.5));
        assert!(!detectable(Detects::Object, &source(SourceSpec::new("w", "occluder"), Vector3::zeros()), 0.0));
        assert!(!detectable(Detects::Gripper, &still, 0.0), "a joint reader senses no source");
    }

    #[test]
    fn a_storm_fills_the_field_of_view_of_an_exteroceptive_module_only() {
        assert!(sensing_for(Detects::Face).has_field_of_view());
        assert!(!sensing_for(Detects::Gripper).has_field_of_view());
        assert!(!sensing_for(Detects::ArmStopped).has_field_of_view());
    }
}
