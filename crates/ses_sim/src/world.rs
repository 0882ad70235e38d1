//! The physics world: rapier's sets and pipeline behind an f64, nalgebra, Z-up API, with
//! the queries the simulated sensors need (ray casts, proximity, contacts).
//!
//! Rapier 0.36 works in f32 glam types; everything here takes and returns f64 nalgebra
//! types and converts at the boundary. Queries see the world as it was after the last
//! [`PhysicsWorld::step`] (or [`PhysicsWorld::refresh_queries`]): rapier updates its
//! acceleration structure there, not when a body is moved.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::geometry::{
    ActiveCollisionTypes, Collider, ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode,
    Ray, SharedShape,
};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::pipeline::{QueryFilter, QueryFilterFlags};
use rapier3d::prelude::{RigidBodyBuilder, RigidBodyHandle, RigidBodyType};

/// Rapier's own all-in-one world, which [`PhysicsWorld`] wraps.
pub type RapierWorld = rapier3d::pipeline::PhysicsWorld;

/// Gravity of a Z-up world (m/s^2). Rapier's default points along -y.
pub const GRAVITY_Z_UP_M_PER_S2: [f64; 3] = [0.0, 0.0, -9.81];

/// The collision group of robot links. Robot colliders do not collide with each other (a
/// robot's adjacent links overlap at their joints); they do with everything else.
pub const ROBOT_COLLISION_GROUP: Group = Group::GROUP_32;

/// Settings of a [`PhysicsWorld`].
#[derive(Debug, Clone, PartialEq)]
pub struct WorldOptions {
    /// The fixed simulation step (default: 1/240 s).
    pub timestep_secs: f64,
    /// Gravity (default: (0, 0, -9.81) m/s^2, URDF's Z-up).
    pub gravity_m_per_s2: Vector3<f64>,
}

impl Default for WorldOptions {
    fn default() -> Self {
        Self { timestep_secs: 1.0 / 240.0, gravity_m_per_s2: Vector3::from(GRAVITY_Z_UP_M_PER_S2) }
    }
}

/// Identifies a robot added to a world (part of its colliders' tags).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RobotId(pub u32);

/// What a collider stands for, read back from its rapier `user_data`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColliderTag {
    /// A world object added with [`PhysicsWorld::add_object`], with the caller's tag (for
    /// example a source id).
    Object(u64),
    /// A link of a robot.
    RobotLink {
        /// The robot.
        robot: RobotId,
        /// Index of the link in the robot model's links.
        link: u32,
    },
}

const TAG_KIND_OBJECT: u128 = 1;
const TAG_KIND_ROBOT: u128 = 2;

impl ColliderTag {
    /// The rapier `user_data` value for this tag: the kind in the high 64 bits, the payload
    /// in the low 64, so an untagged collider (user data 0) decodes to nothing.
    #[must_use]
    pub fn to_user_data(self) -> u128 {
        match self {
            Self::Object(tag) => (TAG_KIND_OBJECT << 64) | u128::from(tag),
            Self::RobotLink { robot, link } => (TAG_KIND_ROBOT << 64) | (u128::from(robot.0) << 32) | u128::from(link),
        }
    }

    /// Decodes a rapier `user_data` value written by [`ColliderTag::to_user_data`].
    #[must_use]
    pub fn from_user_data(user_data: u128) -> Option<Self> {
        #[allow(clippy::cast_possible_truncation)] // the masks make the casts exact
        match user_data >> 64 {
            TAG_KIND_OBJECT => Some(Self::Object(user_data as u64)),
            TAG_KIND_ROBOT => {
                Some(Self::RobotLink { robot: RobotId((user_data >> 32) as u32), link: user_data as u32 })
            }
            _ => None,
        }
    }
}

pub use ses_shape::Shape;

/// The rapier shape of `shape` and its pose in the object's frame (rapier's axial shapes lie
/// along y, so a z cylinder or capsule is rotated).
fn to_rapier(shape: &Shape) -> Result<(SharedShape, Isometry3<f64>), WorldError> {
    if let Some(&(what, value)) = shape.dimensions().iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(WorldError::InvalidShape { what, value });
    }
    let along_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
    Ok(match *shape {
        Shape::Box { half_extents: [x, y, z] } => {
            (SharedShape::cuboid(to_f32(x), to_f32(y), to_f32(z)), Isometry3::identity())
        }
        Shape::Sphere { radius } => (SharedShape::ball(to_f32(radius)), Isometry3::identity()),
        Shape::Cylinder { radius, half_length } => {
            (SharedShape::cylinder(to_f32(half_length), to_f32(radius)), along_z)
        }
        Shape::Capsule { radius, half_length } => {
            (SharedShape::capsule_y(to_f32(half_length), to_f32(radius)), along_z)
        }
    })
}

/// How a world object moves.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ObjectMotion {
    /// Never moves (a table, a wall).
    #[default]
    Static,
    /// Moved by the caller with [`PhysicsWorld::set_object_pose`] (a waving hand, a door);
    /// pushes dynamic bodies but is not pushed.
    Kinematic,
    /// Moved by physics (a ball that can be knocked over).
    Dynamic {
        /// Density (kg/m^3).
        density_kg_per_m3: f64,
    },
    /// Moved by the caller, seen by scene queries (rays, distances), and touching nothing:
    /// a collider without a rigid body, which no contact detection or solver step visits
    /// (a person who walks through the robot's arm and through other people). A world of
    /// many of them costs the queries that reach them, not a pair of contacts each.
    Passive,
}

/// The rapier handles of a world object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ObjectHandle {
    /// Its rigid body (`None` for an [`ObjectMotion::Passive`] object).
    pub body: Option<RigidBodyHandle>,
    /// Its collider.
    pub collider: ColliderHandle,
}

/// Errors of world operations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// A pose with a NaN or infinite component.
    #[error("{what} pose must be finite")]
    NonFinitePose {
        /// Which pose.
        what: &'static str,
    },
    /// A shape size that is not a positive finite number.
    #[error("{what} must be positive and finite, got {value}")]
    InvalidShape {
        /// Which dimension.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A density that is not a positive finite number.
    #[error("density must be positive and finite, got {value} kg/m^3")]
    InvalidDensity {
        /// The offending value.
        value: f64,
    },
    /// A timestep that is not a positive finite number.
    #[error("timestep must be positive and finite, got {value} s")]
    InvalidTimestep {
        /// The offending value.
        value: f64,
    },
    /// An object handle that is not (or no longer) in this world.
    #[error("no such object in this world")]
    UnknownObject,
}

/// Which colliders a query may report.
///
/// The default reports every solid (non-sensor) collider.
#[derive(Debug, Clone, Copy, Default)]
pub struct HitFilter<'a> {
    /// Colliders to ignore, e.g. the camera housing a camera ray starts inside.
    pub exclude_colliders: &'a [ColliderHandle],
    /// A robot whose colliders are all ignored.
    pub exclude_robot: Option<RobotId>,
    /// Whether sensor colliders (rapier trigger volumes) are reported (default: false).
    pub include_sensors: bool,
}

impl<'a> HitFilter<'a> {
    /// A filter that ignores these colliders.
    #[must_use]
    pub fn excluding(colliders: &'a [ColliderHandle]) -> Self {
        Self { exclude_colliders: colliders, ..Self::default() }
    }

    /// Whether the filter lets this collider through.
    fn accepts(&self, handle: ColliderHandle, collider: &Collider) -> bool {
        if self.exclude_colliders.contains(&handle) {
            return false;
        }
        if let Some(robot) = self.exclude_robot
            && let Some(ColliderTag::RobotLink { robot: owner, .. }) = ColliderTag::from_user_data(collider.user_data)
        {
            return owner != robot;
        }
        true
    }

    fn flags(&self) -> QueryFilterFlags {
        if self.include_sensors { QueryFilterFlags::empty() } else { QueryFilterFlags::EXCLUDE_SENSORS }
    }
}

/// The first collider a ray hits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// The collider hit.
    pub collider: ColliderHandle,
    /// Its tag, if it has one.
    pub tag: Option<ColliderTag>,
    /// Distance along the ray to the hit (m).
    pub distance_m: f64,
    /// The hit point (world frame).
    pub point: Point3<f64>,
    /// The surface normal at the hit (world frame, unit).
    pub normal: Vector3<f64>,
}

/// The collider closest to a point or shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProximityHit {
    /// The closest collider.
    pub collider: ColliderHandle,
    /// Its tag, if it has one.
    pub tag: Option<ColliderTag>,
    /// Distance to it (m); 0 when touching or overlapping.
    pub distance_m: f64,
}

/// A contact between a collider and another one, from the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The other collider.
    pub other: ColliderHandle,
    /// The other collider's tag, if it has one.
    pub other_tag: Option<ColliderTag>,
    /// The smallest signed distance between the two (m): negative when they overlap.
    /// Rapier keeps pairs a little before they touch, so a touch sensor should threshold
    /// this (a millimetre is a good default).
    pub gap_m: f64,
    /// The deepest contact point on the queried collider (world frame).
    pub point: Point3<f64>,
    /// The contact normal, pointing from the queried collider to the other (world frame).
    pub normal: Vector3<f64>,
}

/// A rapier world set up for the testbed: Z-up gravity, a fixed timestep, f64 queries.
///
/// # Example
/// ```
/// use nalgebra::{Isometry3, Point3, Vector3};
/// use ses_sim::world::{HitFilter, ObjectMotion, PhysicsWorld, Shape, WorldOptions};
///
/// let mut world = PhysicsWorld::new(WorldOptions::default())?;
/// let ball = world.add_object(
///     &Shape::Sphere { radius: 0.1 },
///     &Isometry3::translation(2.0, 0.0, 0.0),
///     ObjectMotion::Static,
///     7,
/// )?;
/// world.refresh_queries();
/// let hit = world
///     .cast_ray(&Point3::origin(), &Vector3::x(), 10.0, &HitFilter::default())
///     .expect("the ball is straight ahead");
/// assert_eq!(hit.collider, ball.collider);
/// assert!((hit.distance_m - 1.9).abs() < 1e-4);
/// # Ok::<(), ses_sim::world::WorldError>(())
/// ```
pub struct PhysicsWorld {
    rapier: RapierWorld,
    timestep_secs: f64,
    time_secs: f64,
    next_robot_id: u32,
    /// `object_from_shape` of each passive object's collider (which has no body to carry it),
    /// by the collider's index in its set.
    passive_shape_offsets: Vec<Option<(ColliderHandle, Isometry3<f64>)>>,
}

impl std::fmt::Debug for PhysicsWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhysicsWorld")
            .field("timestep_secs", &self.timestep_secs)
            .field("time_secs", &self.time_secs)
            .field("bodies", &self.rapier.bodies.len())
            .field("colliders", &self.rapier.colliders.len())
            .finish_non_exhaustive()
    }
}

impl PhysicsWorld {
    /// A world with no bodies.
    ///
    /// # Errors
    /// [`WorldError::InvalidTimestep`] if the timestep is not positive and finite.
    pub fn new(options: WorldOptions) -> Result<Self, WorldError> {
        let dt = options.timestep_secs;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(WorldError::InvalidTimestep { value: dt });
        }
        let mut rapier = RapierWorld { gravity: vec_to_rapier(&options.gravity_m_per_s2), ..RapierWorld::default() };
        rapier.integration_parameters.dt = to_f32(dt);
        Ok(Self { rapier, timestep_secs: dt, time_secs: 0.0, next_robot_id: 0, passive_shape_offsets: Vec::new() })
    }

    /// The fixed step (s).
    #[must_use]
    pub fn timestep_secs(&self) -> f64 {
        self.timestep_secs
    }

    /// Simulated time since creation (s): steps taken times the timestep.
    #[must_use]
    pub fn time_secs(&self) -> f64 {
        self.time_secs
    }

    /// Advances the simulation by one timestep.
    pub fn step(&mut self) {
        self.rapier.step();
        self.time_secs += self.timestep_secs;
    }

    /// How many fixed steps cover `dt_secs` (at least one).
    #[must_use]
    pub fn steps_for(&self, dt_secs: f64) -> usize {
        let steps = (dt_secs / self.timestep_secs).round();
        if steps.is_finite() && steps >= 1.0 {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // checked >= 1
            let steps = steps as usize;
            steps
        } else {
            1
        }
    }

    /// Updates the query structures and contacts without advancing time, so queries see
    /// bodies added or moved since the last step.
    pub fn refresh_queries(&mut self) {
        self.rapier.detect_collisions(&(), &());
        // Rapier 0.36's collision pipeline consumes the bodies' modification records
        // without registering new bodies with the island manager, so a dynamic body added
        // before this call would never be simulated (it hangs in mid-air). Marking every
        // non-fixed body modified again lets the next physics step register them.
        let movable: Vec<RigidBodyHandle> =
            self.rapier.bodies.iter().filter(|(_, body)| !body.is_fixed()).map(|(handle, _)| handle).collect();
        for handle in movable {
            // `get_mut` is what records the modification.
            let _ = self.rapier.bodies.get_mut(handle);
        }
    }

    /// Rapier's world, for what this wrapper does not cover.
    #[must_use]
    pub fn rapier(&self) -> &RapierWorld {
        &self.rapier
    }

    /// Rapier's world, mutably. Moving bodies here bypasses this wrapper's checks.
    pub fn rapier_mut(&mut self) -> &mut RapierWorld {
        &mut self.rapier
    }

    /// A fresh robot id for colliders' tags.
    pub(crate) fn allocate_robot_id(&mut self) -> RobotId {
        let id = RobotId(self.next_robot_id);
        self.next_robot_id += 1;
        id
    }

    /// Adds a world object with one collider tagged `tag` (read back with
    /// [`PhysicsWorld::collider_tag`] as [`ColliderTag::Object`]).
    ///
    /// # Errors
    /// A non-finite pose, a non-positive size or density.
    pub fn add_object(
        &mut self,
        shape: &Shape,
        world_from_object: &Isometry3<f64>,
        motion: ObjectMotion,
        tag: u64,
    ) -> Result<ObjectHandle, WorldError> {
        if !is_finite_iso(world_from_object) {
            return Err(WorldError::NonFinitePose { what: "object" });
        }
        let (rapier_shape, object_from_shape) = to_rapier(shape)?;
        let (body, density) = match motion {
            ObjectMotion::Passive => {
                let collider = ColliderBuilder::new(rapier_shape)
                    .position(pose_to_rapier(&(world_from_object * object_from_shape)))
                    .user_data(ColliderTag::Object(tag).to_user_data())
                    .active_collision_types(ActiveCollisionTypes::empty())
                    .collision_groups(InteractionGroups::new(Group::ALL, Group::NONE, InteractionTestMode::And))
                    .build();
                let collider = self.rapier.insert_collider(collider, None);
                let index = collider_index(collider);
                if self.passive_shape_offsets.len() <= index {
                    self.passive_shape_offsets.resize(index + 1, None);
                }
                self.passive_shape_offsets[index] = Some((collider, object_from_shape));
                return Ok(ObjectHandle { body: None, collider });
            }
            ObjectMotion::Static => (RigidBodyBuilder::fixed(), 0.0),
            ObjectMotion::Kinematic => (RigidBodyBuilder::kinematic_position_based(), 0.0),
            ObjectMotion::Dynamic { density_kg_per_m3 } => {
                if !(density_kg_per_m3.is_finite() && density_kg_per_m3 > 0.0) {
                    return Err(WorldError::InvalidDensity { value: density_kg_per_m3 });
                }
                (RigidBodyBuilder::dynamic(), density_kg_per_m3)
            }
        };
        let body = body.pose(pose_to_rapier(world_from_object)).build();
        let collider = ColliderBuilder::new(rapier_shape)
            .position(pose_to_rapier(&object_from_shape))
            .density(to_f32(density))
            .user_data(ColliderTag::Object(tag).to_user_data())
            // Kinematic objects must report contacts with the (kinematic) robot hands too.
            .active_collision_types(ActiveCollisionTypes::all())
            .build();
        let (body, collider) = self.rapier.insert(body, collider);
        Ok(ObjectHandle { body: Some(body), collider })
    }

    /// Whether an object meets the robot's links at all (default: yes). When it does not, it
    /// passes through them: no contacts between the two are computed or solved, while ray
    /// casts and distance queries still see it.
    ///
    /// # Errors
    /// An object not in this world.
    pub fn set_object_pushes_robot(&mut self, object: ObjectHandle, pushes: bool) -> Result<(), WorldError> {
        let collider = self.rapier.colliders.get_mut(object.collider).ok_or(WorldError::UnknownObject)?;
        let filter = if pushes { Group::ALL } else { Group::ALL.difference(ROBOT_COLLISION_GROUP) };
        collider.set_collision_groups(InteractionGroups::new(Group::ALL, filter, InteractionTestMode::And));
        Ok(())
    }

    /// Moves an object. Kinematic objects get there during the next step (with the matching
    /// velocity, so they push what they meet); static and dynamic ones are teleported.
    ///
    /// # Errors
    /// A non-finite pose, or an object not in this world.
    pub fn set_object_pose(
        &mut self,
        object: ObjectHandle,
        world_from_object: &Isometry3<f64>,
    ) -> Result<(), WorldError> {
        if !is_finite_iso(world_from_object) {
            return Err(WorldError::NonFinitePose { what: "object" });
        }
        let Some(body) = object.body else {
            let offset = self.passive_offset(object.collider).ok_or(WorldError::UnknownObject)?;
            let collider = self.rapier.colliders.get_mut(object.collider).ok_or(WorldError::UnknownObject)?;
            collider.set_position(pose_to_rapier(&(world_from_object * offset)));
            return Ok(());
        };
        let body = self.rapier.bodies.get_mut(body).ok_or(WorldError::UnknownObject)?;
        let pose = pose_to_rapier(world_from_object);
        if body.body_type() == RigidBodyType::KinematicPositionBased {
            body.set_next_kinematic_position(pose);
        } else {
            body.set_position(pose, true);
        }
        Ok(())
    }

    /// The current pose of an object's body, if it is in this world.
    #[must_use]
    pub fn object_pose(&self, object: ObjectHandle) -> Option<Isometry3<f64>> {
        match object.body {
            Some(body) => self.rapier.bodies.get(body).map(|b| iso_from_pose(b.position())),
            None => {
                let offset = self.passive_offset(object.collider)?;
                let collider = self.rapier.colliders.get(object.collider)?;
                Some(iso_from_pose(collider.position()) * offset.inverse())
            }
        }
    }

    /// Removes an object and its collider.
    ///
    /// # Errors
    /// [`WorldError::UnknownObject`] if it is not in this world.
    pub fn remove_object(&mut self, object: ObjectHandle) -> Result<(), WorldError> {
        match object.body {
            Some(body) => self.rapier.remove_body(body).map(|_| ()).ok_or(WorldError::UnknownObject),
            None => {
                if let Some(entry) = self.passive_shape_offsets.get_mut(collider_index(object.collider)) {
                    *entry = None;
                }
                self.rapier.remove_collider(object.collider).map(|_| ()).ok_or(WorldError::UnknownObject)
            }
        }
    }

    /// The shape offset of a passive object's collider.
    fn passive_offset(&self, collider: ColliderHandle) -> Option<Isometry3<f64>> {
        match self.passive_shape_offsets.get(collider_index(collider)) {
            Some(Some((handle, offset))) if *handle == collider => Some(*offset),
            _ => None,
        }
    }

    /// The tag of a collider, if it has one.
    #[must_use]
    pub fn collider_tag(&self, collider: ColliderHandle) -> Option<ColliderTag> {
        self.rapier.colliders.get(collider).and_then(|c| ColliderTag::from_user_data(c.user_data))
    }

    /// The current world pose of a collider, if it exists.
    #[must_use]
    pub fn collider_pose(&self, collider: ColliderHandle) -> Option<Isometry3<f64>> {
        self.rapier.colliders.get(collider).map(|c| iso_from_pose(c.position()))
    }

    /// The first collider along a ray from `origin` in direction `dir` (need not be unit),
    /// up to `max_dist_m`. A ray starting inside a collider hits it at distance 0. Returns
    /// `None` for a zero or non-finite direction.
    #[must_use]
    pub fn cast_ray(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        max_dist_m: f64,
        filter: &HitFilter<'_>,
    ) -> Option<RayHit> {
        let dir = dir.try_normalize(1e-12)?;
        if !(origin.coords.iter().all(|v| v.is_finite()) && max_dist_m.is_finite()) {
            return None;
        }
        let predicate = |h: ColliderHandle, c: &Collider| filter.accepts(h, c);
        let query_filter = QueryFilter::from(filter.flags()).predicate(&predicate);
        let ray = Ray::new(vec_to_rapier(&origin.coords), vec_to_rapier(&dir));
        let (collider, hit) =
            self.rapier.cast_ray_and_get_normal(&ray, to_f32(max_dist_m.max(0.0)), true, query_filter)?;
        let distance_m = f64::from(hit.time_of_impact);
        Some(RayHit {
            collider,
            tag: self.collider_tag(collider),
            distance_m,
            point: origin + dir * distance_m,
            normal: vec_from_rapier(hit.normal),
        })
    }

    /// The collider closest to a point, within `max_dist_m`. A point inside a collider is
    /// at distance 0 from it.
    #[must_use]
    pub fn closest_to_point(
        &self,
        point: &Point3<f64>,
        max_dist_m: f64,
        filter: &HitFilter<'_>,
    ) -> Option<ProximityHit> {
        if !(point.coords.iter().all(|v| v.is_finite()) && max_dist_m.is_finite()) {
            return None;
        }
        let predicate = |h: ColliderHandle, c: &Collider| filter.accepts(h, c);
        let query_filter = QueryFilter::from(filter.flags()).predicate(&predicate);
        let p = vec_to_rapier(&point.coords);
        let (collider, projection) = self.rapier.project_point(p, to_f32(max_dist_m.max(0.0)), true, query_filter)?;
        let distance_m = if projection.is_inside { 0.0 } else { f64::from((projection.point - p).length()) };
        (distance_m <= max_dist_m).then(|| ProximityHit { collider, tag: self.collider_tag(collider), distance_m })
    }

    /// The collider closest to a shape at `world_from_shape`, within `max_dist_m` (for a
    /// hand's proximity sensor: the palm's volume against the scene).
    ///
    /// # Errors
    /// An invalid shape or a non-finite pose.
    pub fn closest_to_shape(
        &self,
        shape: &Shape,
        world_from_shape: &Isometry3<f64>,
        max_dist_m: f64,
        filter: &HitFilter<'_>,
    ) -> Result<Option<ProximityHit>, WorldError> {
        if !is_finite_iso(world_from_shape) {
            return Err(WorldError::NonFinitePose { what: "query shape" });
        }
        let (rapier_shape, object_from_shape) = to_rapier(shape)?;
        let pose = pose_to_rapier(&(world_from_shape * object_from_shape));
        let margin = to_f32(max_dist_m.max(0.0));
        let aabb = rapier_shape.compute_aabb(&pose).loosened(margin);
        let predicate = |h: ColliderHandle, c: &Collider| filter.accepts(h, c);
        let query_filter = QueryFilter::from(filter.flags()).predicate(&predicate);
        let mut best: Option<ProximityHit> = None;
        for (handle, collider) in self.rapier.intersect_aabb_conservative(aabb, query_filter) {
            let Ok(found) =
                rapier3d::parry::query::distance(&pose, rapier_shape.as_ref(), collider.position(), collider.shape())
            else {
                // Shape pairs parry cannot measure (none among the testbed's shapes).
                continue;
            };
            let distance_m = f64::from(found.distance);
            if distance_m <= max_dist_m && best.is_none_or(|b| distance_m < b.distance_m) {
                best = Some(ProximityHit {
                    collider: handle,
                    tag: ColliderTag::from_user_data(collider.user_data),
                    distance_m,
                });
            }
        }
        Ok(best)
    }

    /// The contacts of a collider from the last step, one per other collider it touches or
    /// nearly touches (see [`Contact::gap_m`]).
    #[must_use]
    pub fn contacts_with(&self, collider: ColliderHandle) -> Vec<Contact> {
        let mut contacts = Vec::new();
        for pair in self.rapier.contact_pairs_with(collider) {
            let queried_is_first = pair.collider1 == collider;
            let other = if queried_is_first { pair.collider2 } else { pair.collider1 };
            let mut deepest: Option<(f32, Vector, Vector)> = None;
            for manifold in pair.manifolds() {
                for point in &manifold.points {
                    if deepest.is_none_or(|(d, _, _)| point.dist < d) {
                        let (local, normal) = if queried_is_first {
                            (point.local_p1, manifold.data.normal)
                        } else {
                            (point.local_p2, -manifold.data.normal)
                        };
                        deepest = Some((point.dist, local, normal));
                    }
                }
            }
            let Some((dist, local_point, normal)) = deepest else {
                continue;
            };
            let Some(queried) = self.rapier.colliders.get(collider) else {
                continue;
            };
            let world_point = queried.position() * local_point;
            contacts.push(Contact {
                other,
                other_tag: self.collider_tag(other),
                gap_m: f64::from(dist),
                point: Point3::from(vec_from_rapier(world_point)),
                normal: vec_from_rapier(normal),
            });
        }
        contacts
    }
}

/// A collider's index in its set (its generation aside).
fn collider_index(collider: ColliderHandle) -> usize {
    collider.into_raw_parts().0 as usize
}

/// The collision groups of robot links (see [`ROBOT_COLLISION_GROUP`]).
pub(crate) fn robot_interaction_groups() -> InteractionGroups {
    InteractionGroups::new(
        ROBOT_COLLISION_GROUP,
        Group::ALL.difference(ROBOT_COLLISION_GROUP),
        InteractionTestMode::And,
    )
}

pub(crate) fn is_finite_iso(iso: &Isometry3<f64>) -> bool {
    iso.translation.vector.iter().all(|v| v.is_finite()) && iso.rotation.coords.iter().all(|v| v.is_finite())
}

#[allow(clippy::cast_possible_truncation)] // rapier works in f32: the loss is the point
pub(crate) fn to_f32(v: f64) -> f32 {
    v as f32
}

pub(crate) fn vec_to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(to_f32(v.x), to_f32(v.y), to_f32(v.z))
}

pub(crate) fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

/// An f64 nalgebra isometry as rapier's f32 glam pose.
pub(crate) fn pose_to_rapier(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    let rotation = Rotation::from_xyzw(to_f32(q.i), to_f32(q.j), to_f32(q.k), to_f32(q.w))
        // Renormalise after rounding to f32 so rapier gets a unit quaternion.
        .normalize();
    Pose::from_parts(vec_to_rapier(&iso.translation.vector), rotation)
}

/// Rapier's f32 glam pose as an f64 nalgebra isometry.
pub(crate) fn iso_from_pose(pose: &Pose) -> Isometry3<f64> {
    let r = pose.rotation;
    let rotation = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        f64::from(r.w),
        f64::from(r.x),
        f64::from(r.y),
        f64::from(r.z),
    ));
    Isometry3::from_parts(Translation3::from(vec_from_rapier(pose.translation)), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_round_trip() {
        for tag in [
            ColliderTag::Object(0),
            ColliderTag::Object(u64::MAX),
            ColliderTag::RobotLink { robot: RobotId(3), link: 17 },
        ] {
            assert_eq!(ColliderTag::from_user_data(tag.to_user_data()), Some(tag));
        }
        assert_eq!(ColliderTag::from_user_data(0), None);
    }

    #[test]
    fn poses_round_trip_through_f32() {
        let iso = Isometry3::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, -0.2, 1.1));
        let back = iso_from_pose(&pose_to_rapier(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-6);
    }

    #[test]
    fn gravity_is_z_up_and_objects_fall() {
        let mut world = PhysicsWorld::new(WorldOptions::default()).unwrap();
        let ball = world
            .add_object(
                &Shape::Sphere { radius: 0.05 },
                &Isometry3::translation(0.0, 0.0, 1.0),
                ObjectMotion::Dynamic { density_kg_per_m3: 1000.0 },
                1,
            )
            .unwrap();
        for _ in 0..24 {
            world.step();
        }
        let z = world.object_pose(ball).unwrap().translation.z;
        // 0.1 s of free fall: 1 - 0.5 * 9.81 * 0.01 = 0.951 m.
        assert!((z - 0.951).abs() < 0.01, "z = {z}");
    }

    /// Axial shapes lie along z, as the shared `Shape` says: a ray down onto a capsule
    /// meets its top cap at `half_length + radius`, one across it meets its side at `radius`;
    /// a shape with a zero or non-finite dimension is refused, naming the dimension.
    #[test]
    fn capsules_lie_along_z_and_bad_shapes_are_named() {
        let mut world = PhysicsWorld::new(WorldOptions::default()).unwrap();
        let capsule = Shape::Capsule { radius: 0.1, half_length: 0.3 };
        world.add_object(&capsule, &Isometry3::translation(0.0, 0.0, 0.0), ObjectMotion::Passive, 9).unwrap();
        world.refresh_queries();
        let down = world.cast_ray(&Point3::new(0.0, 0.0, 2.0), &-Vector3::z(), 5.0, &HitFilter::default()).unwrap();
        assert!((down.distance_m - 1.6).abs() < 1e-5, "top of the cap at 0.4 m: {}", down.distance_m);
        let across = world.cast_ray(&Point3::new(2.0, 0.0, 0.25), &-Vector3::x(), 5.0, &HitFilter::default()).unwrap();
        assert!((across.distance_m - 1.9).abs() < 1e-5, "side at 0.1 m: {}", across.distance_m);
        let flat = Shape::Capsule { radius: 0.1, half_length: 0.0 };
        let err = world.add_object(&flat, &Isometry3::identity(), ObjectMotion::Passive, 10).unwrap_err();
        assert_eq!(err, WorldError::InvalidShape { what: "capsule half length", value: 0.0 });
    }

    /// A passive object (a source that is not solid) is a collider without a body: rays see
    /// it where it was last put, with its shape's offset; it takes part in no contact, even
    /// with a solid object it overlaps; and it is removed cleanly.
    #[test]
    fn passive_objects_are_seen_by_queries_and_touch_nothing() {
        let mut world = PhysicsWorld::new(WorldOptions::default()).unwrap();
        let upright = Shape::Cylinder { radius: 0.1, half_length: 0.4 };
        let person =
            world.add_object(&upright, &Isometry3::translation(2.0, 0.0, 0.0), ObjectMotion::Passive, 5).unwrap();
        assert_eq!(person.body, None);
        let wall = world
            .add_object(
                &Shape::Box { half_extents: [0.5, 0.5, 0.5] },
                &Isometry3::translation(2.0, 0.0, 0.0),
                ObjectMotion::Kinematic,
                6,
            )
            .unwrap();
        world.set_object_pose(wall, &Isometry3::translation(2.0, 0.3, 0.0)).unwrap();
        for _ in 0..3 {
            world.step();
        }
        assert!(world.contacts_with(person.collider).is_empty(), "a passive object touches nothing");
        world.remove_object(wall).unwrap();
        world.refresh_queries();
        let hit = world.cast_ray(&Point3::origin(), &Vector3::x(), 10.0, &HitFilter::default()).unwrap();
        assert_eq!(hit.tag, Some(ColliderTag::Object(5)));
        assert!((hit.distance_m - 1.9).abs() < 1e-5, "{}", hit.distance_m);

        let moved = Isometry3::translation(0.0, 3.0, 0.0);
        world.set_object_pose(person, &moved).unwrap();
        world.refresh_queries();
        assert!((world.object_pose(person).unwrap().translation.vector - moved.translation.vector).norm() < 1e-6);
        assert!(world.cast_ray(&Point3::origin(), &Vector3::x(), 10.0, &HitFilter::default()).is_none());
        let hit = world.cast_ray(&Point3::origin(), &Vector3::y(), 10.0, &HitFilter::default()).unwrap();
        assert!((hit.distance_m - 2.9).abs() < 1e-5, "{}", hit.distance_m);

        world.remove_object(person).unwrap();
        assert_eq!(world.remove_object(person), Err(WorldError::UnknownObject));
        assert_eq!(world.set_object_pose(person, &moved), Err(WorldError::UnknownObject));
        assert!(world.object_pose(person).is_none());
    }

    #[test]
    fn queries_find_tagged_objects_and_respect_filters() {
        let mut world = PhysicsWorld::new(WorldOptions::default()).unwrap();
        let near = world
            .add_object(
                &Shape::Box { half_extents: [0.1, 0.1, 0.1] },
                &Isometry3::translation(1.0, 0.0, 0.0),
                ObjectMotion::Static,
                11,
            )
            .unwrap();
        let far = world
            .add_object(
                &Shape::Cylinder { radius: 0.1, half_length: 0.5 },
                &Isometry3::translation(3.0, 0.0, 0.0),
                ObjectMotion::Kinematic,
                22,
            )
            .unwrap();
        world.refresh_queries();
        let hit = world.cast_ray(&Point3::origin(), &Vector3::x(), 10.0, &HitFilter::default()).unwrap();
        assert_eq!(hit.tag, Some(ColliderTag::Object(11)));
        assert!((hit.distance_m - 0.9).abs() < 1e-5);
        assert!((hit.normal - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-5);
        let excluded = [near.collider];
        let hit = world.cast_ray(&Point3::origin(), &Vector3::x(), 10.0, &HitFilter::excluding(&excluded)).unwrap();
        assert_eq!(hit.collider, far.collider);
        assert!((hit.distance_m - 2.9).abs() < 1e-5);

        let close = world.closest_to_point(&Point3::new(1.0, 0.5, 0.0), 1.0, &HitFilter::default()).unwrap();
        assert_eq!(close.collider, near.collider);
        assert!((close.distance_m - 0.4).abs() < 1e-5);
        let sphere = Shape::Sphere { radius: 0.1 };
        let close = world
            .closest_to_shape(&sphere, &Isometry3::translation(3.0, 0.5, 0.0), 1.0, &HitFilter::default())
            .unwrap()
            .unwrap();
        assert_eq!(close.collider, far.collider);
        assert!((close.distance_m - 0.3).abs() < 1e-4, "{}", close.distance_m);
        assert!(world.closest_to_point(&Point3::new(10.0, 10.0, 10.0), 1.0, &HitFilter::default()).is_none());
    }
}
