//! Loading a URDF file into a [`RobotModel`]: the whole link tree, massless frames included,
//! with forward kinematics over it.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d::geometry::SharedShape;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};
use urdf_rs::{Geometry, JointType};

use super::error::{LoadWarning, RobotError};
use super::mesh::{self, Fallback};
use super::{locate, sanitize};
use crate::world::iso_from_pose;

/// The smallest mass (kg) a simulated link may have: lighter links make a multibody go NaN
/// within tens of steps.
pub const MIN_LINK_MASS_KG: f64 = 1e-3;
/// The smallest diagonal inertia entry (kg m^2) a simulated link may have, for the same
/// reason.
pub const MIN_LINK_INERTIA_KG_M2: f64 = 1e-6;
/// Relative slack of the triangle inequality on principal moments (rounding in a file's
/// values, and flat links that meet it with equality).
const INERTIA_TRIANGLE_SLACK: f64 = 1e-3;

/// What kind of motion a joint allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// No motion; the child is rigidly attached.
    Fixed,
    /// Rotation about the axis within position limits (rad).
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis within position limits (m).
    Prismatic,
}

impl JointKind {
    /// Whether the joint has a degree of freedom that can be commanded.
    #[must_use]
    pub fn is_actuated(self) -> bool {
        self != Self::Fixed
    }
}

/// One URDF joint, as the kinematics uses it.
#[derive(Debug, Clone)]
pub struct JointInfo {
    /// The joint's name in the URDF.
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    /// Index (into [`RobotModel::links`]) of the parent link.
    pub parent_link: usize,
    /// Index (into [`RobotModel::links`]) of the child link.
    pub child_link: usize,
    /// The joint frame in the parent link's frame (the URDF `<origin>`).
    pub parent_from_joint: Isometry3<f64>,
    /// The unit motion axis in the joint frame (URDF `<axis>`, default +x).
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Velocity limit from the URDF (rad/s or m/s); 0 when the file gives none.
    pub velocity_limit: f64,
    /// Effort limit from the URDF (N m or N); 0 when the file gives none.
    pub effort_limit: f64,
}

impl JointInfo {
    /// The child link's frame in the parent link's frame at joint position `position`
    /// (rad for revolute and continuous joints, m for prismatic ones).
    #[must_use]
    pub fn parent_from_child(&self, position: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => self.parent_from_joint,
            JointKind::Revolute | JointKind::Continuous => {
                self.parent_from_joint * UnitQuaternion::from_axis_angle(&self.axis, position)
            }
            JointKind::Prismatic => self.parent_from_joint * Translation3::from(self.axis.into_inner() * position),
        }
    }

    /// `position` clamped into the joint's limits.
    #[must_use]
    pub fn clamp(&self, position: f64) -> f64 {
        if self.lower <= self.upper { position.clamp(self.lower, self.upper) } else { position }
    }
}

/// Where a collision shape came from.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeSource {
    /// A URDF primitive (box, cylinder, sphere, capsule).
    Primitive,
    /// A mesh file, resolved to this path.
    Mesh(PathBuf),
    /// A primitive standing in for a mesh that could not be used (see the load warnings).
    Fallback,
}

/// One collision shape of a link.
#[derive(Clone)]
pub struct CollisionShape {
    /// The shape's frame in its link's frame. Cylinders already include the rotation from
    /// rapier's y-up cylinder to URDF's z-up one.
    pub link_from_shape: Isometry3<f64>,
    /// The rapier shape (f32, as rapier stores it).
    pub shape: SharedShape,
    /// Where it came from.
    pub source: ShapeSource,
}

impl std::fmt::Debug for CollisionShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionShape")
            .field("link_from_shape", &self.link_from_shape)
            .field("shape_type", &self.shape.shape_type())
            .field("source", &self.source)
            .finish()
    }
}

/// One URDF link.
#[derive(Debug, Clone)]
pub struct LinkInfo {
    /// The link's name in the URDF.
    pub name: String,
    /// The joint (index into [`RobotModel::joints`]) that attaches it to its parent; `None`
    /// for the root.
    pub parent_joint: Option<usize>,
    /// The joints that attach its children.
    pub child_joints: Vec<usize>,
    /// Mass after clamping (kg); 0 for a massless frame.
    pub mass_kg: f64,
    /// Whether the link is a pure frame: no geometry, no mass, no rigid body in dynamic mode
    /// (rapier3d-urdf drops such links; the model keeps them for sensor mounting).
    pub is_massless_frame: bool,
    /// Collision shapes (empty for frames).
    pub collision: Vec<CollisionShape>,
}

/// A robot read from a URDF file: its link tree (massless frames and fixed joints included)
/// and the repaired URDF that the dynamic simulation is built from.
#[derive(Debug, Clone)]
pub struct RobotModel {
    name: String,
    source_path: PathBuf,
    urdf: urdf_rs::Robot,
    links: Vec<LinkInfo>,
    joints: Vec<JointInfo>,
    link_by_name: HashMap<String, usize>,
    joint_by_name: HashMap<String, usize>,
    root: usize,
    /// Link indices, each parent before its children.
    topological_order: Vec<usize>,
}

/// A loaded model and what was repaired while loading it.
#[derive(Debug, Clone)]
pub struct LoadedModel {
    /// The model.
    pub model: RobotModel,
    /// Repairs made (mesh fallbacks, clamped masses, stripped elements), in file order.
    pub warnings: Vec<LoadWarning>,
}

impl RobotModel {
    /// Reads a URDF file.
    ///
    /// Mesh URIs (`package://`, `package:///`, `file://`, relative or absolute) are resolved
    /// against the URDF's folder, its two parents and then `search_path`; a collision mesh
    /// that cannot be found or read becomes a primitive sized from the link's inertia. Tiny
    /// masses and inertias of simulated links are raised to [`MIN_LINK_MASS_KG`] and
    /// [`MIN_LINK_INERTIA_KG_M2`]. Each repair is reported in the returned warnings.
    ///
    /// # Errors
    /// [`RobotError::Io`] if the file cannot be read, [`RobotError::Parse`] if it is not URDF
    /// XML, [`RobotError::InvalidTree`] if its links and joints do not form one tree.
    ///
    /// # Example
    /// ```no_run
    /// use ses_sim::robot::RobotModel;
    /// let loaded = RobotModel::load("robots/isac.urdf", &[])?;
    /// for warning in &loaded.warnings {
    ///     eprintln!("{warning}");
    /// }
    /// let pose = loaded.model.frame_pose_in_base(
    ///     &loaded.model.neutral_positions(),
    ///     "l_camera_link",
    ///     &nalgebra::Isometry3::identity(),
    /// )?;
    /// # Ok::<(), ses_sim::robot::RobotError>(())
    /// ```
    pub fn load(path: impl AsRef<Path>, search_path: &[PathBuf]) -> Result<LoadedModel, RobotError> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|source| RobotError::Io { path: path.to_path_buf(), source })?;
        Self::from_urdf_str(&text, path, search_path)
    }

    /// Parses URDF text as if it had been read from `source_path` (used for error messages
    /// and to resolve relative mesh URIs).
    ///
    /// # Errors
    /// As [`RobotModel::load`], except that there is no I/O error.
    pub fn from_urdf_str(text: &str, source_path: &Path, search_path: &[PathBuf]) -> Result<LoadedModel, RobotError> {
        let mut warnings = Vec::new();
        let (text, textures) = sanitize::strip_textures_without_filename(text);
        if textures > 0 {
            warnings.push(LoadWarning::TexturesStripped { count: textures });
        }
        let (text, empty_geometries) = sanitize::fill_empty_geometry(&text);
        if empty_geometries > 0 {
            warnings.push(LoadWarning::EmptyGeometry { count: empty_geometries });
        }
        let mut urdf = urdf_rs::read_from_string(&text).map_err(|e| RobotError::Parse {
            path: source_path.to_path_buf(),
            message: locate::describe_parse_error(&text, &e.to_string()),
        })?;
        let tree = Tree::check(&urdf, source_path)?;
        locate::check_values(&urdf, &text, source_path)?;

        for joint in &mut urdf.joints {
            if matches!(joint.joint_type, JointType::Floating | JointType::Planar | JointType::Spherical) {
                warnings.push(LoadWarning::UnsupportedJoint {
                    joint: joint.name.clone(),
                    kind: format!("{:?}", joint.joint_type).to_lowercase(),
                });
                joint.joint_type = JointType::Fixed;
            }
        }

        let urdf_dir = source_path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        let collision = resolve_geometry(&mut urdf, &urdf_dir, search_path, &mut warnings);
        let body_links = simulated_links(&urdf, &urdf_dir);
        clamp_mass_properties(&mut urdf, &body_links, &mut warnings);

        let joints: Vec<JointInfo> = urdf.joints.iter().map(|j| joint_info(j, &tree.link_by_name)).collect();
        let links: Vec<LinkInfo> = urdf
            .links
            .iter()
            .zip(collision)
            .enumerate()
            .map(|(i, (link, collision))| LinkInfo {
                name: link.name.clone(),
                parent_joint: tree.parent_joint[i],
                child_joints: tree.child_joints[i].clone(),
                mass_kg: if body_links.contains(&i) { link.inertial.mass.value } else { 0.0 },
                is_massless_frame: !body_links.contains(&i),
                collision,
            })
            .collect();

        let model = Self {
            name: urdf.name.clone(),
            source_path: source_path.to_path_buf(),
            urdf,
            links,
            joints,
            link_by_name: tree.link_by_name,
            joint_by_name: tree.joint_by_name,
            root: tree.root,
            topological_order: tree.topological_order,
        };
        Ok(LoadedModel { model, warnings })
    }

    /// The robot's name (the URDF `<robot name>`).
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file the model was read from.
    #[must_use]
    pub fn source_path(&self) -> &Path {
        &self.source_path
    }

    /// The repaired URDF: mesh file names resolved to real paths, fallbacks in place of
    /// unusable collision meshes, clamped masses, unsupported joints made fixed. The dynamic
    /// simulation is built from this.
    #[must_use]
    pub fn urdf(&self) -> &urdf_rs::Robot {
        &self.urdf
    }

    /// Every link, in file order (massless frames included).
    #[must_use]
    pub fn links(&self) -> &[LinkInfo] {
        &self.links
    }

    /// Every joint, in file order (fixed joints included). Joint-position slices given to
    /// this model are indexed like this.
    #[must_use]
    pub fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    /// The root link: the base, whose frame is the SES frame.
    #[must_use]
    pub fn root_link(&self) -> &LinkInfo {
        &self.links[self.root]
    }

    /// Link indices in an order where every parent comes before its children.
    #[must_use]
    pub fn topological_order(&self) -> &[usize] {
        &self.topological_order
    }

    /// The index of a link by name.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`], listing the links the robot has.
    pub fn link_index(&self, name: &str) -> Result<usize, RobotError> {
        self.link_by_name.get(name).copied().ok_or_else(|| RobotError::UnknownLink {
            name: name.to_owned(),
            available: self.links.iter().map(|l| l.name.clone()).collect(),
        })
    }

    /// The index of a joint by name.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`], listing the joints the robot has.
    pub fn joint_index(&self, name: &str) -> Result<usize, RobotError> {
        self.joint_by_name.get(name).copied().ok_or_else(|| RobotError::UnknownJoint {
            name: name.to_owned(),
            available: self.joints.iter().map(|j| j.name.clone()).collect(),
        })
    }

    /// The names of the joints that can be commanded, in file order.
    pub fn actuated_joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().filter(|j| j.kind.is_actuated()).map(|j| j.name.as_str())
    }

    /// One position per joint: zero, clamped into each joint's limits.
    #[must_use]
    pub fn neutral_positions(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.clamp(0.0)).collect()
    }

    /// The pose of every link in the base frame for these joint positions (one per joint,
    /// rad or m; fixed joints' entries are ignored). Indexed like [`RobotModel::links`].
    ///
    /// # Errors
    /// [`RobotError::JointCountMismatch`] if `joint_positions` has the wrong length.
    pub fn link_poses_in_base(&self, joint_positions: &[f64]) -> Result<Vec<Isometry3<f64>>, RobotError> {
        self.check_positions(joint_positions)?;
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        for &link in &self.topological_order {
            if let Some(j) = self.links[link].parent_joint {
                let joint = &self.joints[j];
                poses[link] = poses[joint.parent_link] * joint.parent_from_child(joint_positions[j]);
            }
        }
        Ok(poses)
    }

    /// The pose, in the base (SES) frame, of a frame at `link_from_frame` in link `link`,
    /// for these joint positions. Works for every link, massless frames included.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] naming the link, or [`RobotError::JointCountMismatch`].
    pub fn frame_pose_in_base(
        &self,
        joint_positions: &[f64],
        link: &str,
        link_from_frame: &Isometry3<f64>,
    ) -> Result<Isometry3<f64>, RobotError> {
        let index = self.link_index(link)?;
        self.check_positions(joint_positions)?;
        Ok(self.base_from_link(joint_positions, index) * link_from_frame)
    }

    /// The pose of link `index` in the base frame, walking up the tree (no allocation).
    pub(crate) fn base_from_link(&self, joint_positions: &[f64], index: usize) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        let mut link = index;
        while let Some(j) = self.links[link].parent_joint {
            let joint = &self.joints[j];
            pose = joint.parent_from_child(joint_positions[j]) * pose;
            link = joint.parent_link;
        }
        pose
    }

    fn check_positions(&self, joint_positions: &[f64]) -> Result<(), RobotError> {
        if joint_positions.len() == self.joints.len() {
            Ok(())
        } else {
            Err(RobotError::JointCountMismatch { expected: self.joints.len(), got: joint_positions.len() })
        }
    }
}

/// The tree structure of a URDF, checked.
struct Tree {
    link_by_name: HashMap<String, usize>,
    joint_by_name: HashMap<String, usize>,
    parent_joint: Vec<Option<usize>>,
    child_joints: Vec<Vec<usize>>,
    root: usize,
    topological_order: Vec<usize>,
}

impl Tree {
    fn check(urdf: &urdf_rs::Robot, path: &Path) -> Result<Self, RobotError> {
        let invalid = |message: String| RobotError::InvalidTree { path: path.to_path_buf(), message };
        let mut link_by_name = HashMap::new();
        for (i, link) in urdf.links.iter().enumerate() {
            if link_by_name.insert(link.name.clone(), i).is_some() {
                return Err(invalid(format!("link `{}` is defined twice", link.name)));
            }
        }
        if urdf.links.is_empty() {
            return Err(invalid("the robot has no links".to_owned()));
        }
        let mut joint_by_name = HashMap::new();
        let mut parent_joint = vec![None; urdf.links.len()];
        let mut child_joints = vec![Vec::new(); urdf.links.len()];
        for (j, joint) in urdf.joints.iter().enumerate() {
            if joint_by_name.insert(joint.name.clone(), j).is_some() {
                return Err(invalid(format!("joint `{}` is defined twice", joint.name)));
            }
            let find = |name: &str, role: &str| {
                link_by_name.get(name).copied().ok_or_else(|| {
                    invalid(format!("joint `{}` names {role} link `{name}`, which is not defined", joint.name))
                })
            };
            let parent = find(&joint.parent.link, "parent")?;
            let child = find(&joint.child.link, "child")?;
            if let Some(other) = parent_joint[child] {
                let other: &urdf_rs::Joint = &urdf.joints[other];
                return Err(invalid(format!(
                    "link `{}` is the child of both joint `{}` and joint `{}`",
                    joint.child.link, other.name, joint.name
                )));
            }
            parent_joint[child] = Some(j);
            child_joints[parent].push(j);
        }
        let roots: Vec<usize> = (0..urdf.links.len()).filter(|&i| parent_joint[i].is_none()).collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => return Err(invalid("every link has a parent: the joints form a loop".to_owned())),
            many => {
                let names: Vec<&str> = many.iter().map(|&i| urdf.links[i].name.as_str()).collect();
                return Err(invalid(format!("expected one root link, found {}: {}", names.len(), names.join(", "))));
            }
        };
        let mut topological_order = Vec::with_capacity(urdf.links.len());
        let mut stack = vec![root];
        while let Some(link) = stack.pop() {
            topological_order.push(link);
            for &j in child_joints[link].iter().rev() {
                let child = link_by_name[&urdf.joints[j].child.link];
                stack.push(child);
            }
        }
        if topological_order.len() != urdf.links.len() {
            let reached: HashSet<usize> = topological_order.iter().copied().collect();
            let unreached: Vec<&str> =
                (0..urdf.links.len()).filter(|i| !reached.contains(i)).map(|i| urdf.links[i].name.as_str()).collect();
            return Err(invalid(format!("links not reachable from the root (a loop?): {}", unreached.join(", "))));
        }
        Ok(Self { link_by_name, joint_by_name, parent_joint, child_joints, root, topological_order })
    }
}

/// Converts a URDF `<origin>` to an isometry. URDF rpy are fixed-axis roll, pitch, yaw:
/// R = Rz(yaw) Ry(pitch) Rx(roll), which is what nalgebra's `from_euler_angles` builds.
pub(crate) fn iso_from_urdf(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(pose.xyz[0], pose.xyz[1], pose.xyz[2]),
        UnitQuaternion::from_euler_angles(pose.rpy[0], pose.rpy[1], pose.rpy[2]),
    )
}

fn joint_info(joint: &urdf_rs::Joint, link_by_name: &HashMap<String, usize>) -> JointInfo {
    let kind = match joint.joint_type {
        JointType::Revolute => JointKind::Revolute,
        JointType::Continuous => JointKind::Continuous,
        JointType::Prismatic => JointKind::Prismatic,
        // Unsupported types were made fixed before this point.
        JointType::Fixed | JointType::Floating | JointType::Planar | JointType::Spherical => JointKind::Fixed,
    };
    let axis = Vector3::new(joint.axis.xyz[0], joint.axis.xyz[1], joint.axis.xyz[2]);
    let axis = Unit::try_new(axis, 1e-12).unwrap_or_else(Vector3::x_axis);
    let (lower, upper) = match kind {
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        JointKind::Fixed => (0.0, 0.0),
        JointKind::Revolute | JointKind::Prismatic => (joint.limit.lower, joint.limit.upper),
    };
    JointInfo {
        name: joint.name.clone(),
        kind,
        parent_link: link_by_name[&joint.parent.link],
        child_link: link_by_name[&joint.child.link],
        parent_from_joint: iso_from_urdf(&joint.origin),
        axis,
        lower,
        upper,
        velocity_limit: joint.limit.velocity.max(0.0),
        effort_limit: joint.limit.effort.max(0.0),
    }
}

/// Resolves mesh URIs, loads collision meshes, replaces unusable ones by primitives (in the
/// URDF too, so the dynamic simulation sees the same shapes) and builds every link's
/// collision shapes.
fn resolve_geometry(
    urdf: &mut urdf_rs::Robot,
    urdf_dir: &Path,
    search_path: &[PathBuf],
    warnings: &mut Vec<LoadWarning>,
) -> Vec<Vec<CollisionShape>> {
    let mut all = Vec::with_capacity(urdf.links.len());
    for link in &mut urdf.links {
        for visual in &mut link.visual {
            if let Geometry::Mesh { filename, .. } = &mut visual.geometry {
                match mesh::resolve_mesh_uri(filename, urdf_dir, search_path) {
                    Ok(path) => *filename = path.to_string_lossy().into_owned(),
                    Err(tried) => warnings.push(LoadWarning::VisualMeshMissing {
                        link: link.name.clone(),
                        uri: filename.clone(),
                        reason: mesh::not_found(filename, &tried, search_path),
                    }),
                }
            }
        }

        let inertial = &link.inertial;
        let fallback = mesh::fallback_from_inertia(
            inertial.mass.value,
            [inertial.inertia.ixx, inertial.inertia.iyy, inertial.inertia.izz],
        );
        let com_origin = inertial.origin.clone();
        let mut shapes = Vec::new();
        let mut used_fallback = false;
        let mut kept = Vec::with_capacity(link.collision.len());
        for mut collision in std::mem::take(&mut link.collision) {
            let link_from_origin = iso_from_urdf(&collision.origin);
            match &mut collision.geometry {
                Geometry::Mesh { filename, scale } => {
                    let scale = scale.map_or([1.0; 3], |s| s.0);
                    let loaded = mesh::resolve_mesh_uri(filename, urdf_dir, search_path)
                        .map_err(|tried| mesh::not_found(filename, &tried, search_path))
                        .and_then(|path| {
                            mesh::load_mesh(&path, scale)
                                .map(|shapes| (path.clone(), shapes))
                                .map_err(|e| format!("cannot read {}: {e}", path.display()))
                        });
                    match loaded {
                        Ok((path, meshes)) => {
                            for (shape, pose) in meshes {
                                shapes.push(CollisionShape {
                                    link_from_shape: link_from_origin * iso_from_pose(&pose),
                                    shape,
                                    source: ShapeSource::Mesh(path.clone()),
                                });
                            }
                            *filename = path.to_string_lossy().into_owned();
                            kept.push(collision);
                        }
                        Err(reason) => {
                            warnings.push(LoadWarning::MeshFallback {
                                link: link.name.clone(),
                                uri: filename.clone(),
                                reason,
                                fallback: fallback.describe(),
                            });
                            // One stand-in per link: several missing meshes of one link would
                            // otherwise stack identical boxes at its centre of mass.
                            if !used_fallback {
                                used_fallback = true;
                                let (geometry, origin) = match fallback {
                                    Fallback::Box(size) => {
                                        (Geometry::Box { size: urdf_rs::Vec3(size) }, com_origin.clone())
                                    }
                                    Fallback::Sphere(radius) => (Geometry::Sphere { radius }, collision.origin.clone()),
                                };
                                collision.geometry = geometry;
                                collision.origin = origin;
                                if let Some(shape) = primitive_shape(&collision) {
                                    shapes.push(CollisionShape { source: ShapeSource::Fallback, ..shape });
                                }
                                kept.push(collision);
                            }
                        }
                    }
                }
                _ => {
                    if let Some(shape) = primitive_shape(&collision) {
                        shapes.push(shape);
                    }
                    kept.push(collision);
                }
            }
        }
        link.collision = kept;
        all.push(shapes);
    }
    all
}

/// The collider shape of a URDF primitive; `None` for the zero-size placeholder of an
/// empty `<geometry>`, for degenerate sizes, and for meshes.
fn primitive_shape(collision: &urdf_rs::Collision) -> Option<CollisionShape> {
    let link_from_origin = iso_from_urdf(&collision.origin);
    let positive = |v: f64| v.is_finite() && v > 0.0;
    #[allow(clippy::cast_possible_truncation)] // rapier works in f32
    let (shape, origin_from_shape) = match &collision.geometry {
        Geometry::Box { size } => {
            if !size.0.iter().all(|v| positive(*v)) {
                return None;
            }
            (
                SharedShape::cuboid((size[0] / 2.0) as f32, (size[1] / 2.0) as f32, (size[2] / 2.0) as f32),
                Isometry3::identity(),
            )
        }
        Geometry::Cylinder { radius, length } => {
            if !positive(*radius) || !positive(*length) {
                return None;
            }
            // rapier's cylinder axis is y; URDF's is z.
            (
                SharedShape::cylinder((length / 2.0) as f32, *radius as f32),
                Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2),
            )
        }
        Geometry::Capsule { radius, length } => {
            if !(positive(*radius) && length.is_finite() && *length >= 0.0) {
                return None;
            }
            (SharedShape::capsule_z((length / 2.0) as f32, *radius as f32), Isometry3::identity())
        }
        Geometry::Sphere { radius } => {
            if !positive(*radius) {
                return None;
            }
            (SharedShape::ball(*radius as f32), Isometry3::identity())
        }
        Geometry::Mesh { .. } => return None,
    };
    Some(CollisionShape {
        link_from_shape: link_from_origin * origin_from_shape,
        shape,
        source: ShapeSource::Primitive,
    })
}

/// The links that become rigid bodies when rapier3d-urdf builds the robot. It drops empty
/// links joined by fixed joints but keeps some empty links (between two moving joints) as
/// massless bodies, which then need clamping; asking it directly (without colliders, so no
/// mesh is read) gives the exact set.
fn simulated_links(urdf: &urdf_rs::Robot, urdf_dir: &Path) -> HashSet<usize> {
    let options = UrdfLoaderOptions {
        create_colliders_from_collision_shapes: false,
        create_colliders_from_visual_shapes: false,
        apply_imported_mass_props: false,
        ..UrdfLoaderOptions::default()
    };
    UrdfRobot::from_robot(urdf, options, urdf_dir).links.iter().map(|l| l.urdf_link_index).collect()
}

fn clamp_mass_properties(urdf: &mut urdf_rs::Robot, body_links: &HashSet<usize>, warnings: &mut Vec<LoadWarning>) {
    for (i, link) in urdf.links.iter_mut().enumerate() {
        if !body_links.contains(&i) {
            continue;
        }
        let inertial = &mut link.inertial;
        let mass = inertial.mass.value;
        if !(mass.is_finite() && mass >= MIN_LINK_MASS_KG) {
            warnings.push(LoadWarning::MassClamped {
                link: link.name.clone(),
                mass_kg: mass,
                clamped_kg: MIN_LINK_MASS_KG,
            });
            inertial.mass.value = MIN_LINK_MASS_KG;
        }
        let inertia = &mut inertial.inertia;
        for (axis, value) in [("ixx", &mut inertia.ixx), ("iyy", &mut inertia.iyy), ("izz", &mut inertia.izz)] {
            if !(value.is_finite() && *value >= MIN_LINK_INERTIA_KG_M2) {
                warnings.push(LoadWarning::InertiaClamped {
                    link: link.name.clone(),
                    axis,
                    value_kg_m2: *value,
                    clamped_kg_m2: MIN_LINK_INERTIA_KG_M2,
                });
                *value = MIN_LINK_INERTIA_KG_M2;
            }
        }
        let tensor = Matrix3::new(
            inertia.ixx,
            inertia.ixy,
            inertia.ixz,
            inertia.ixy,
            inertia.iyy,
            inertia.iyz,
            inertia.ixz,
            inertia.iyz,
            inertia.izz,
        );
        let eigenvalues = tensor.symmetric_eigenvalues();
        let positive_definite = tensor.iter().all(|v| v.is_finite()) && eigenvalues.min() > 0.0;
        // A rigid body's principal moments obey the triangle inequality (each at most the sum
        // of the other two; equal for a flat plate). One far above it (a mistyped `ixx`)
        // leaves the multibody solver an ill-conditioned mass matrix and makes it go NaN.
        let sum: f64 = eigenvalues.iter().sum();
        let physical =
            positive_definite && eigenvalues.iter().all(|&m| m <= (sum - m) * (1.0 + INERTIA_TRIANGLE_SLACK));
        if !physical {
            warnings.push(LoadWarning::InertiaProductsDropped { link: link.name.clone() });
            inertia.ixy = 0.0;
            inertia.ixz = 0.0;
            inertia.iyz = 0.0;
        }
        if !physical {
            // Without products the principal moments are the diagonal: lower each that
            // exceeds the sum of the other two to that sum (one at most can).
            let [ixx, iyy, izz] = [inertia.ixx, inertia.iyy, inertia.izz];
            for (axis, value, others) in [
                ("ixx", &mut inertia.ixx, iyy + izz),
                ("iyy", &mut inertia.iyy, ixx + izz),
                ("izz", &mut inertia.izz, ixx + iyy),
            ] {
                if *value > others {
                    warnings.push(LoadWarning::InertiaLowered {
                        link: link.name.clone(),
                        axis,
                        value_kg_m2: *value,
                        lowered_kg_m2: others,
                    });
                    *value = others;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain with non-trivial roll, pitch and yaw at every joint.
    const TWISTED: &str = r#"<robot name="twisted">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="frame"/>
  <joint name="ja" type="revolute"><origin xyz="0.1 0.2 0.3" rpy="0.3 -0.5 0.7"/>
    <parent link="base"/><child link="a"/><axis xyz="0 1 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="jb" type="fixed"><origin xyz="-0.2 0.1 0.05" rpy="-1.1 0.2 2.5"/>
    <parent link="a"/><child link="b"/></joint>
  <joint name="jf" type="fixed"><origin xyz="0.0 0.0 0.1" rpy="0.0 1.5 0.0"/>
    <parent link="b"/><child link="frame"/></joint>
</robot>"#;

    #[test]
    fn forward_kinematics_matches_rapier3d_urdf_at_zero() {
        // rapier3d-urdf places every body at its link frame for zero joint positions; our
        // forward kinematics must agree, which pins down the rpy convention.
        let loaded = RobotModel::from_urdf_str(TWISTED, Path::new("twisted.urdf"), &[]).unwrap();
        let model = loaded.model;
        let poses = model.link_poses_in_base(&model.neutral_positions()).unwrap();
        let rapier_robot = UrdfRobot::from_robot(model.urdf(), UrdfLoaderOptions::default(), Path::new("."));
        assert_eq!(rapier_robot.links.len(), 3, "the frame link is dropped");
        for link in &rapier_robot.links {
            let rapier_pose = iso_from_pose(link.body.position());
            let ours = poses[link.urdf_link_index];
            assert!((rapier_pose.translation.vector - ours.translation.vector).norm() < 1e-6);
            assert!(rapier_pose.rotation.angle_to(&ours.rotation) < 1e-6);
        }
    }

    #[test]
    fn revolute_joints_rotate_about_their_normalised_axis() {
        let model = RobotModel::from_urdf_str(TWISTED, Path::new("twisted.urdf"), &[]).unwrap().model;
        let ja = model.joint_index("ja").unwrap();
        let mut q = model.neutral_positions();
        q[ja] = 0.6;
        let a = model.link_index("a").unwrap();
        let at_zero = model.link_poses_in_base(&model.neutral_positions()).unwrap()[a];
        let moved = model.link_poses_in_base(&q).unwrap()[a];
        let relative = at_zero.inverse() * moved;
        assert!(relative.translation.vector.norm() < 1e-12);
        assert!((relative.rotation.angle() - 0.6).abs() < 1e-12);
        let axis = relative.rotation.axis().unwrap();
        assert!((axis.into_inner() - Vector3::new(0.0, 1.0, 1.0).normalize()).norm() < 1e-12);
        // The fixed frame hangs off `b` at its origin: it moves with the joint too.
        let frame = model.frame_pose_in_base(&q, "frame", &Isometry3::identity()).unwrap();
        let b = model.frame_pose_in_base(&q, "b", &Isometry3::identity()).unwrap();
        assert!(((b.inverse() * frame).translation.vector - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-12);
    }

    #[test]
    fn joint_cycles_and_double_parents_are_rejected() {
        let text = r#"<robot name="r"><link name="a"/><link name="b"/>
  <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#;
        let err = RobotModel::from_urdf_str(text, Path::new("loop.urdf"), &[]).unwrap_err();
        assert!(matches!(err, RobotError::InvalidTree { .. }), "{err}");
        let text = r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="fixed"><parent link="a"/><child link="c"/></joint>
  <joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint></robot>"#;
        let err = RobotModel::from_urdf_str(text, Path::new("two.urdf"), &[]).unwrap_err();
        assert!(err.to_string().contains("child of both"), "{err}");
    }

    #[test]
    fn unsupported_joint_types_become_fixed_with_a_warning() {
        let text = r#"<robot name="r"><link name="a"/><link name="b"/>
  <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#;
        let loaded = RobotModel::from_urdf_str(text, Path::new("f.urdf"), &[]).unwrap();
        assert_eq!(loaded.model.joints()[0].kind, JointKind::Fixed);
        assert!(matches!(&loaded.warnings[..], [LoadWarning::UnsupportedJoint { joint, kind }]
            if joint == "free" && kind == "floating"));
    }
}
