//! A robot in a [`PhysicsWorld`]: joints that follow commands, link poses, and the
//! link-to-collider map the sensors need.

use std::collections::HashMap;

use nalgebra::Isometry3;
use rapier3d::dynamics::{JointAxis, MotorModel, MultibodyJointHandle, RigidBodyBuilder};
use rapier3d::geometry::{ActiveCollisionTypes, ColliderBuilder, ColliderHandle};
use rapier3d::prelude::RigidBodyHandle;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

use super::error::RobotError;
use super::model::{JointKind, RobotModel};
use crate::world::{
    ColliderTag, PhysicsWorld, RobotId, is_finite_iso, iso_from_pose, pose_to_rapier, robot_interaction_groups, to_f32,
};

/// How a [`SimRobot`] moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RobotMode {
    /// Joints follow their commands exactly, within velocity and position limits; link
    /// poses come from forward kinematics and the links are kinematic bodies, so ray casts
    /// and proximity queries see them, but gravity and contacts do not move them. Cheap
    /// and deterministic; what the attention experiments need.
    #[default]
    Kinematic,
    /// A rapier multibody built by rapier3d-urdf with a fixed root: gravity, contacts and
    /// joint motors, and an effort estimate per joint for the arm force sensors.
    Dynamic,
}

/// Settings of a [`SimRobot`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimRobotOptions {
    /// Kinematic or dynamic (default: kinematic).
    pub mode: RobotMode,
    /// Where the base (SES) frame sits in the world (default: the world origin).
    pub world_from_base: Isometry3<f64>,
    /// Velocity limit used for joints whose URDF gives none, rad/s or m/s (default: 1).
    pub default_velocity_limit: f64,
    /// Effort limit used for joints whose URDF gives none, N m or N (default: 10).
    pub default_effort_limit: f64,
    /// Dynamic mode: the position error at which a joint motor reaches its effort limit,
    /// which sets its stiffness as effort / error (default: 0.05 rad).
    pub motor_full_effort_error_rad: f64,
    /// Dynamic mode: motor damping as a time constant, damping = stiffness * this
    /// (default: 0.05 s).
    pub motor_damping_secs: f64,
}

impl Default for SimRobotOptions {
    fn default() -> Self {
        Self {
            mode: RobotMode::Kinematic,
            world_from_base: Isometry3::identity(),
            default_velocity_limit: 1.0,
            default_effort_limit: 10.0,
            motor_full_effort_error_rad: 0.05,
            motor_damping_secs: 0.05,
        }
    }
}

/// A joint motor's gains, force-based so that the effort estimate is in N m.
#[derive(Debug, Clone, Copy)]
struct MotorGains {
    stiffness: f64,
    damping: f64,
    max_effort: f64,
}

/// What only the dynamic mode has.
#[derive(Debug, Clone)]
struct DynamicParts {
    /// The multibody joint of each model joint (`None` for fixed or merged joints).
    joint_handles: Vec<Option<MultibodyJointHandle>>,
    gains: Vec<MotorGains>,
    /// For each link, the nearest link at or above it that has a rigid body; massless
    /// frames take their pose from it.
    anchors: Vec<Option<usize>>,
    efforts: Vec<f64>,
}

/// A URDF robot in a [`PhysicsWorld`].
///
/// Drive it with [`SimRobot::set_joint_target`] and [`SimRobot::step`]; read the pose of any
/// link or sensor frame with [`SimRobot::frame_pose`]. Positions are rad for revolute joints
/// and m for prismatic ones.
///
/// # Example
/// ```no_run
/// use nalgebra::Isometry3;
/// use ses_sim::robot::{RobotModel, SimRobot, SimRobotOptions};
/// use ses_sim::world::{PhysicsWorld, WorldOptions};
///
/// let model = RobotModel::load("robots/isac.urdf", &[])?.model;
/// let mut world = PhysicsWorld::new(WorldOptions::default()).expect("valid timestep");
/// let mut robot = SimRobot::new(model, &mut world, &SimRobotOptions::default())?;
/// robot.set_joint_target("l_pan", 30_f64.to_radians())?;
/// for _ in 0..240 {
///     robot.step(&mut world, 1.0 / 240.0);
/// }
/// let base_from_camera = robot.frame_pose("l_camera_link", &Isometry3::identity())?;
/// # Ok::<(), ses_sim::robot::RobotError>(())
/// ```
///
/// Not `Clone`: a copy would share the original's rapier bodies.
#[derive(Debug)]
pub struct SimRobot {
    model: RobotModel,
    id: RobotId,
    mode: RobotMode,
    world_from_base: Isometry3<f64>,
    base_from_world: Isometry3<f64>,
    velocity_limits: Vec<f64>,
    targets: Vec<f64>,
    /// The command ramped toward the target at the velocity limit: what the joints follow.
    setpoints: Vec<f64>,
    setpoint_velocities: Vec<f64>,
    positions: Vec<f64>,
    velocities: Vec<f64>,
    link_poses_in_base: Vec<Isometry3<f64>>,
    link_bodies: Vec<Option<RigidBodyHandle>>,
    link_colliders: Vec<Vec<ColliderHandle>>,
    collider_links: HashMap<ColliderHandle, usize>,
    colliders: Vec<ColliderHandle>,
    dynamic: Option<DynamicParts>,
}

impl SimRobot {
    /// Adds a robot to a world, at its neutral posture (every joint at 0, clamped into its
    /// limits).
    ///
    /// # Errors
    /// [`RobotError::NonFinite`] for a non-finite base pose or option.
    pub fn new(model: RobotModel, world: &mut PhysicsWorld, options: &SimRobotOptions) -> Result<Self, RobotError> {
        if !is_finite_iso(&options.world_from_base) {
            return Err(RobotError::NonFinite { what: "world_from_base".to_owned(), value: f64::NAN });
        }
        for (what, value) in [
            ("default_velocity_limit", options.default_velocity_limit),
            ("default_effort_limit", options.default_effort_limit),
            ("motor_full_effort_error_rad", options.motor_full_effort_error_rad),
            ("motor_damping_secs", options.motor_damping_secs),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(RobotError::NonFinite { what: format!("{what} (must be positive)"), value });
            }
        }
        let id = world.allocate_robot_id();
        let joint_count = model.joints().len();
        let link_count = model.links().len();
        let positions = model.neutral_positions();
        let link_poses_in_base = model.link_poses_in_base(&positions)?;
        let velocity_limits = model
            .joints()
            .iter()
            .map(|j| if j.velocity_limit > 0.0 { j.velocity_limit } else { options.default_velocity_limit })
            .collect();
        let mut robot = Self {
            id,
            mode: options.mode,
            world_from_base: options.world_from_base,
            base_from_world: options.world_from_base.inverse(),
            velocity_limits,
            targets: positions.clone(),
            setpoints: positions.clone(),
            setpoint_velocities: vec![0.0; joint_count],
            velocities: vec![0.0; joint_count],
            positions,
            link_poses_in_base,
            link_bodies: vec![None; link_count],
            link_colliders: vec![Vec::new(); link_count],
            collider_links: HashMap::new(),
            colliders: Vec::new(),
            dynamic: None,
            model,
        };
        match options.mode {
            RobotMode::Kinematic => robot.insert_kinematic_bodies(world),
            RobotMode::Dynamic => robot.insert_multibody(world, options),
        }
        robot.insert_colliders(world);
        world.refresh_queries();
        Ok(robot)
    }

    fn insert_kinematic_bodies(&mut self, world: &mut PhysicsWorld) {
        for (i, link) in self.model.links().iter().enumerate() {
            if link.collision.is_empty() {
                continue;
            }
            let pose = self.world_from_base * self.link_poses_in_base[i];
            let body = RigidBodyBuilder::kinematic_position_based().pose(pose_to_rapier(&pose)).build();
            self.link_bodies[i] = Some(world.rapier_mut().bodies.insert(body));
        }
    }

    fn insert_multibody(&mut self, world: &mut PhysicsWorld, options: &SimRobotOptions) {
        let loader_options = UrdfLoaderOptions {
            // Colliders come from the model, where meshes were loaded once and unusable
            // ones replaced; rapier3d-urdf would reload them and drop the missing ones.
            create_colliders_from_collision_shapes: false,
            create_colliders_from_visual_shapes: false,
            apply_imported_mass_props: true,
            make_roots_fixed: true,
            ..UrdfLoaderOptions::default()
        };
        let mesh_dir = self
            .model
            .source_path()
            .parent()
            .map_or_else(|| std::path::PathBuf::from("."), std::path::Path::to_path_buf);
        let mut urdf_robot = UrdfRobot::from_robot(self.model.urdf(), loader_options, &mesh_dir);
        // Place every body at its link's pose for zero joint coordinates (where rapier3d-urdf
        // starts the multibody joints). rapier3d-urdf itself loses the origin of a removed
        // empty root's fixed joint (a `world` link 1 m under the base puts the robot 1 m too
        // low), and the multibody's joint frames are relative, so absolute poses from our
        // forward kinematics are both right and consistent with them.
        let zero_positions = vec![0.0; self.model.joints().len()];
        if let Ok(base_from_link_at_zero) = self.model.link_poses_in_base(&zero_positions) {
            for link in &mut urdf_robot.links {
                let pose = self.world_from_base * base_from_link_at_zero[link.urdf_link_index];
                link.body.set_position(pose_to_rapier(&pose), false);
            }
        }
        // Insertion consumes the robot: record which URDF link and joint each element came
        // from first (rapier3d-urdf drops massless links and merges their joints).
        let link_sources: Vec<usize> = urdf_robot.links.iter().map(|l| l.urdf_link_index).collect();
        let joint_sources: Vec<usize> =
            urdf_robot.joints.iter().map(rapier3d_urdf::UrdfJoint::source_urdf_joint_index).collect();
        let rapier = world.rapier_mut();
        let handles = urdf_robot.insert_using_multibody_joints(
            &mut rapier.bodies,
            &mut rapier.colliders,
            &mut rapier.multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        for (link_handles, &link) in handles.links.iter().zip(&link_sources) {
            self.link_bodies[link] = Some(link_handles.body);
        }
        let mut joint_handles = vec![None; self.model.joints().len()];
        for (joint_handles_k, &joint) in handles.joints.iter().zip(&joint_sources) {
            if self.model.joints()[joint].kind.is_actuated() {
                joint_handles[joint] = joint_handles_k.joint;
            }
        }

        let gains: Vec<MotorGains> = self
            .model
            .joints()
            .iter()
            .map(|j| {
                let max_effort = if j.effort_limit > 0.0 { j.effort_limit } else { options.default_effort_limit };
                let stiffness = max_effort / options.motor_full_effort_error_rad;
                MotorGains { stiffness, damping: stiffness * options.motor_damping_secs, max_effort }
            })
            .collect();

        let mut anchors = vec![None; self.model.links().len()];
        for &link in self.model.topological_order() {
            anchors[link] = if self.link_bodies[link].is_some() {
                Some(link)
            } else {
                self.model.links()[link].parent_joint.and_then(|j| anchors[self.model.joints()[j].parent_link])
            };
        }

        // rapier3d-urdf starts every multibody joint at coordinate 0.
        self.positions.fill(0.0);
        self.dynamic =
            Some(DynamicParts { joint_handles, gains, anchors, efforts: vec![0.0; self.model.joints().len()] });
        self.apply_motor_commands(world);
        self.read_dynamic_state(world);
    }

    fn insert_colliders(&mut self, world: &mut PhysicsWorld) {
        let rapier = world.rapier_mut();
        for (i, link) in self.model.links().iter().enumerate() {
            let Some(body) = self.link_bodies[i] else {
                continue;
            };
            #[allow(clippy::cast_possible_truncation)] // link counts are far below u32::MAX
            let tag = ColliderTag::RobotLink { robot: self.id, link: i as u32 };
            for shape in &link.collision {
                let collider = ColliderBuilder::new(shape.shape.clone())
                    .position(pose_to_rapier(&shape.link_from_shape))
                    // The URDF inertials are the mass; colliders must not add to them.
                    .density(0.0)
                    .user_data(tag.to_user_data())
                    .collision_groups(robot_interaction_groups())
                    // Kinematic links must report contacts with static and kinematic
                    // objects too, for the touch sensors.
                    .active_collision_types(ActiveCollisionTypes::all())
                    .build();
                let handle = rapier.colliders.insert_with_parent(collider, body, &mut rapier.bodies);
                self.link_colliders[i].push(handle);
                self.collider_links.insert(handle, i);
                self.colliders.push(handle);
            }
        }
    }

    /// The robot's model.
    #[must_use]
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The id in this robot's collider tags.
    #[must_use]
    pub fn id(&self) -> RobotId {
        self.id
    }

    /// Kinematic or dynamic.
    #[must_use]
    pub fn mode(&self) -> RobotMode {
        self.mode
    }

    /// Where the base (SES) frame sits in the world.
    #[must_use]
    pub fn world_from_base(&self) -> Isometry3<f64> {
        self.world_from_base
    }

    fn actuated_joint(&self, name: &str) -> Result<usize, RobotError> {
        let index = self.model.joint_index(name)?;
        if self.model.joints()[index].kind == JointKind::Fixed {
            return Err(RobotError::FixedJoint { name: name.to_owned() });
        }
        Ok(index)
    }

    /// The index (of [`RobotModel::joints`]) of a joint that can be commanded.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`] or [`RobotError::FixedJoint`].
    pub fn actuated_joint_index(&self, name: &str) -> Result<usize, RobotError> {
        self.actuated_joint(name)
    }

    /// Commands a joint to a position (rad or m), clamped into its limits. The joint moves
    /// there at no more than its velocity limit over the following steps.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`], [`RobotError::FixedJoint`], or
    /// [`RobotError::NonFinite`] for a NaN or infinite target.
    pub fn set_joint_target(&mut self, name: &str, position: f64) -> Result<(), RobotError> {
        let index = self.actuated_joint(name)?;
        self.set_joint_target_at(index, position)
    }

    /// Sets the target of joint `index` (of [`RobotModel::joints`]), clamped to its limits:
    /// for callers that resolved the joint once (a script, the gaze solver). A fixed joint,
    /// an index out of range or a position that is not finite is refused.
    ///
    /// # Errors
    /// [`RobotError::FixedJoint`], [`RobotError::UnknownJoint`] or [`RobotError::NonFinite`].
    pub fn set_joint_target_at(&mut self, index: usize, position: f64) -> Result<(), RobotError> {
        let joint = self.model.joints().get(index).ok_or_else(|| RobotError::UnknownJoint {
            name: format!("#{index}"),
            available: self.model.joints().iter().map(|j| j.name.clone()).collect(),
        })?;
        if joint.kind == JointKind::Fixed {
            return Err(RobotError::FixedJoint { name: joint.name.clone() });
        }
        if !position.is_finite() {
            return Err(RobotError::NonFinite { what: format!("target of joint `{}`", joint.name), value: position });
        }
        self.targets[index] = joint.clamp(position);
        Ok(())
    }

    /// Every joint's commanded (clamped) target, indexed like [`RobotModel::joints`].
    #[must_use]
    pub fn joint_targets(&self) -> &[f64] {
        &self.targets
    }

    /// The commanded (clamped) target of a joint.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`].
    pub fn joint_target(&self, name: &str) -> Result<f64, RobotError> {
        Ok(self.targets[self.model.joint_index(name)?])
    }

    /// A joint's current position (rad or m); 0 for fixed joints.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`].
    pub fn joint_position(&self, name: &str) -> Result<f64, RobotError> {
        Ok(self.positions[self.model.joint_index(name)?])
    }

    /// A joint's current velocity (rad/s or m/s).
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`].
    pub fn joint_velocity(&self, name: &str) -> Result<f64, RobotError> {
        Ok(self.velocities[self.model.joint_index(name)?])
    }

    /// Every joint's position, indexed like [`RobotModel::joints`].
    #[must_use]
    pub fn joint_positions(&self) -> &[f64] {
        &self.positions
    }

    /// Whether every joint position and velocity and every link pose is finite (a diverged
    /// dynamic solver gives NaN).
    #[must_use]
    pub fn state_is_finite(&self) -> bool {
        self.positions.iter().chain(&self.velocities).all(|x| x.is_finite())
            && self.link_poses_in_base.iter().all(is_finite_iso)
    }

    /// Every joint's velocity, indexed like [`RobotModel::joints`].
    #[must_use]
    pub fn joint_velocities(&self) -> &[f64] {
        &self.velocities
    }

    /// Dynamic mode: an estimate of the effort (N m or N) a joint's motor applied in the
    /// last step; `None` in kinematic mode, where nothing exerts force.
    ///
    /// Rapier 0.36 does not write multibody motor impulses back (its internal joint
    /// constraints have no impulse writeback), so this evaluates the motor's own force
    /// law, stiffness * position error + damping * velocity error, clamped to the effort
    /// limit. At rest it balances the load on the joint (gravity, a held object, a push),
    /// which is what an arm force sensor reads.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`].
    pub fn joint_effort_estimate(&self, name: &str) -> Result<Option<f64>, RobotError> {
        let index = self.model.joint_index(name)?;
        Ok(self.dynamic.as_ref().map(|d| d.efforts[index]))
    }

    /// The current pose, in the base (SES) frame, of a frame at `link_from_frame` in link
    /// `link`. Works for every link, massless sensor frames included.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] naming the link.
    pub fn frame_pose(&self, link: &str, link_from_frame: &Isometry3<f64>) -> Result<Isometry3<f64>, RobotError> {
        Ok(self.link_poses_in_base[self.model.link_index(link)?] * link_from_frame)
    }

    /// As [`SimRobot::frame_pose`], in the world frame.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] naming the link.
    pub fn frame_pose_in_world(
        &self,
        link: &str,
        link_from_frame: &Isometry3<f64>,
    ) -> Result<Isometry3<f64>, RobotError> {
        Ok(self.world_from_base * self.frame_pose(link, link_from_frame)?)
    }

    /// Every collider of the robot.
    #[must_use]
    pub fn colliders(&self) -> &[ColliderHandle] {
        &self.colliders
    }

    /// The colliders of one link (empty for massless frames).
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] naming the link.
    pub fn link_colliders(&self, link: &str) -> Result<&[ColliderHandle], RobotError> {
        Ok(&self.link_colliders[self.model.link_index(link)?])
    }

    /// The colliders of every link rigidly attached (through fixed joints only) to `link`,
    /// itself included: for a camera frame, its housing; for a touch pad, the palm. A
    /// sensor's rays should exclude these.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] naming the link.
    pub fn rigidly_attached_colliders(&self, link: &str) -> Result<Vec<ColliderHandle>, RobotError> {
        let links = self.model.links();
        let joints = self.model.joints();
        let mut top = self.model.link_index(link)?;
        while let Some(j) = links[top].parent_joint {
            if joints[j].kind != JointKind::Fixed {
                break;
            }
            top = joints[j].parent_link;
        }
        let mut found = Vec::new();
        let mut stack = vec![top];
        while let Some(l) = stack.pop() {
            found.extend_from_slice(&self.link_colliders[l]);
            for &j in &links[l].child_joints {
                if joints[j].kind == JointKind::Fixed {
                    stack.push(joints[j].child_link);
                }
            }
        }
        Ok(found)
    }

    /// The name of the link a collider belongs to, if it is one of this robot's.
    #[must_use]
    pub fn collider_link(&self, collider: ColliderHandle) -> Option<&str> {
        self.collider_links.get(&collider).map(|&i| self.model.links()[i].name.as_str())
    }

    /// The rigid body of a link (`None` for massless frames, and in kinematic mode for links
    /// without collision geometry).
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] naming the link.
    pub fn link_body(&self, link: &str) -> Result<Option<RigidBodyHandle>, RobotError> {
        Ok(self.link_bodies[self.model.link_index(link)?])
    }

    /// Advances the robot and the world by `dt_secs`, in as many fixed world steps as cover
    /// it (see [`PhysicsWorld::steps_for`]). For several robots in one world, call
    /// [`SimRobot::pre_step`] on each, then [`PhysicsWorld::step`] once, then
    /// [`SimRobot::post_step`] on each.
    pub fn step(&mut self, world: &mut PhysicsWorld, dt_secs: f64) {
        for _ in 0..world.steps_for(dt_secs) {
            self.pre_step(world);
            world.step();
            self.post_step(world);
            // A diverged solver panics on its next step: stop here and let the caller see
            // it in `state_is_finite`.
            if !self.state_is_finite() {
                break;
            }
        }
    }

    /// Moves the setpoints one world timestep toward the targets and hands them to the
    /// world: kinematic link bodies get their next poses, dynamic motors their new targets.
    pub fn pre_step(&mut self, world: &mut PhysicsWorld) {
        let dt_secs = world.timestep_secs();
        for (j, joint) in self.model.joints().iter().enumerate() {
            if !joint.kind.is_actuated() {
                continue;
            }
            let max_step = self.velocity_limits[j] * dt_secs;
            let step = (self.targets[j] - self.setpoints[j]).clamp(-max_step, max_step);
            self.setpoints[j] += step;
            self.setpoint_velocities[j] = step / dt_secs;
        }
        match self.mode {
            RobotMode::Kinematic => {
                self.positions.copy_from_slice(&self.setpoints);
                self.velocities.copy_from_slice(&self.setpoint_velocities);
                self.update_kinematic_poses();
                let rapier = world.rapier_mut();
                for (i, body) in self.link_bodies.iter().enumerate() {
                    let Some(body) = body.and_then(|b| rapier.bodies.get_mut(b)) else {
                        continue;
                    };
                    let pose = self.world_from_base * self.link_poses_in_base[i];
                    body.set_next_kinematic_position(pose_to_rapier(&pose));
                }
            }
            RobotMode::Dynamic => self.apply_motor_commands(world),
        }
    }

    /// Reads the joint state and link poses back after a world step (dynamic mode; in
    /// kinematic mode the state was already set by [`SimRobot::pre_step`]).
    pub fn post_step(&mut self, world: &PhysicsWorld) {
        if self.mode == RobotMode::Dynamic {
            self.read_dynamic_state(world);
        }
    }

    fn update_kinematic_poses(&mut self) {
        let model = &self.model;
        for &link in model.topological_order() {
            if let Some(j) = model.links()[link].parent_joint {
                let joint = &model.joints()[j];
                self.link_poses_in_base[link] =
                    self.link_poses_in_base[joint.parent_link] * joint.parent_from_child(self.positions[j]);
            }
        }
    }

    fn apply_motor_commands(&self, world: &mut PhysicsWorld) {
        let Some(dynamic) = &self.dynamic else {
            return;
        };
        let rapier = world.rapier_mut();
        let mut moving_body = None;
        for (j, handle) in dynamic.joint_handles.iter().enumerate() {
            let Some(handle) = *handle else {
                continue;
            };
            let axis = match self.model.joints()[j].kind {
                JointKind::Prismatic => JointAxis::LinX,
                JointKind::Revolute | JointKind::Continuous | JointKind::Fixed => JointAxis::AngX,
            };
            let gains = dynamic.gains[j];
            let Some((multibody, link_id)) = rapier.multibody_joints.get_mut(handle) else {
                continue;
            };
            let Some(link) = multibody.link_mut(link_id) else {
                continue;
            };
            link.joint
                .data
                .set_motor_model(axis, MotorModel::ForceBased)
                .set_motor(
                    axis,
                    to_f32(self.setpoints[j]),
                    to_f32(self.setpoint_velocities[j]),
                    to_f32(gains.stiffness),
                    to_f32(gains.damping),
                )
                .set_motor_max_force(axis, to_f32(gains.max_effort));
            if self.setpoint_velocities[j] != 0.0 {
                moving_body = Some(link.rigid_body_handle());
            }
        }
        // A resting multibody falls asleep and ignores new motor targets until woken.
        if let Some(body) = moving_body {
            rapier.wake_up(body, true);
        }
    }

    fn read_dynamic_state(&mut self, world: &PhysicsWorld) {
        let Some(dynamic) = &mut self.dynamic else {
            return;
        };
        let rapier = world.rapier();
        for (j, handle) in dynamic.joint_handles.iter().enumerate() {
            let Some((multibody, link_id)) = handle.and_then(|h| rapier.multibody_joints.get(h)) else {
                continue;
            };
            let Some(link) = multibody.link(link_id) else {
                continue;
            };
            // Revolute joints free AngX (coordinate 3), prismatic ones LinX (coordinate 0).
            let coordinate = if self.model.joints()[j].kind == JointKind::Prismatic { 0 } else { 3 };
            let position = f64::from(link.joint().coords()[coordinate]);
            let velocity = multibody.joint_velocity(link).get(0).map_or(0.0, |v| f64::from(*v));
            self.positions[j] = position;
            self.velocities[j] = velocity;
            let gains = dynamic.gains[j];
            let effort = gains.stiffness * (self.setpoints[j] - position)
                + gains.damping * (self.setpoint_velocities[j] - velocity);
            dynamic.efforts[j] = effort.clamp(-gains.max_effort, gains.max_effort);
        }
        let Ok(kinematic_poses) = self.model.link_poses_in_base(&self.positions) else {
            return;
        };
        for (link, anchor) in dynamic.anchors.iter().enumerate() {
            self.link_poses_in_base[link] = match anchor {
                Some(anchor) => {
                    let Some(body) = self.link_bodies[*anchor].and_then(|b| rapier.bodies.get(b)) else {
                        continue;
                    };
                    let base_from_anchor = self.base_from_world * iso_from_pose(body.position());
                    // The fixed (and merged) joints between the body and the frame, at the
                    // measured joint positions.
                    base_from_anchor * kinematic_poses[*anchor].inverse() * kinematic_poses[link]
                }
                None => kinematic_poses[link],
            };
        }
    }

    /// Removes the robot's bodies, colliders and joints from the world.
    pub fn remove_from(self, world: &mut PhysicsWorld) {
        let rapier = world.rapier_mut();
        for body in self.link_bodies.into_iter().flatten() {
            rapier.remove_body(body);
        }
    }
}
