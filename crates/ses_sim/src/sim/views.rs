//! What the simulation shows of itself, for recorders, reports and tests: the robot's joints,
//! links, shapes, visuals and sensor mounts, and the sources, each in the SES frame.

use nalgebra::{Isometry3, Point3, Vector3};

use super::{Shape, Simulation};

/// One collision shape of a robot link, to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotShape {
    /// The link's name.
    pub link: String,
    /// Which of the link's collision shapes (0, 1, ...).
    pub index: usize,
    /// The shape. Cylinders and capsules lie along the z axis of `link_from_drawn`.
    pub shape: Shape,
    /// The shape's frame in the link's.
    pub link_from_drawn: Isometry3<f64>,
}

/// Where an SPM is mounted on the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorMount {
    /// The SPM's name.
    pub name: String,
    /// The index of its link, in the robot model's order.
    pub link: usize,
    /// The sensor's frame in the link's.
    pub link_from_sensor: Isometry3<f64>,
    /// Its full field-of-view angle, degrees.
    pub fov_deg: f64,
    /// Its range, metres.
    pub range_m: f64,
}

impl Simulation {
    /// How far, in degrees, each head's camera points from a point in the SES frame with the
    /// joints where they are now (for tests and tuning): one figure per head chain.
    #[must_use]
    pub fn gaze_error_deg(&self, target_in_ses: &Point3<f64>) -> Vec<f64> {
        let Some(robot) = &self.robot else { return Vec::new() };
        let Ok(base_from_ses) = robot.frame_pose(&self.ses_frame, &self.link_from_ses) else { return Vec::new() };
        let target = base_from_ses * target_in_ses;
        self.chains.iter().map(|c| c.pointing_error_deg(robot.model(), robot.joint_positions(), &target)).collect()
    }

    /// Every joint's current position (radians, or metres for a prismatic joint), by name in
    /// the URDF's order; empty without a robot.
    #[must_use]
    pub fn joint_positions(&self) -> Vec<(&str, f64)> {
        let Some(robot) = &self.robot else { return Vec::new() };
        robot.model().joints().iter().map(|j| j.name.as_str()).zip(robot.joint_positions().iter().copied()).collect()
    }

    /// Current positions of the joints, by name (for tests and logging).
    #[must_use]
    pub fn joint_position_deg(&self, joint: &str) -> Option<f64> {
        self.robot.as_ref()?.joint_position(joint).ok().map(f64::to_degrees)
    }

    /// Drawable shapes of the robot's links, one per collision shape.
    #[must_use]
    pub fn robot_shapes(&self) -> Vec<RobotShape> {
        let Some(robot) = &self.robot else { return Vec::new() };
        // Rapier's cylinders and capsules lie along y; the drawing's along z.
        let z_along_y = Isometry3::rotation(Vector3::x() * -std::f64::consts::FRAC_PI_2);
        let mut out = Vec::new();
        for link in robot.model().links() {
            for (i, c) in link.collision.iter().enumerate() {
                let shape = &c.shape;
                let (kind, drawn) = if let Some(b) = shape.as_cuboid() {
                    let h = b.half_extents;
                    (Shape::Box { half_extents: [f64::from(h.x), f64::from(h.y), f64::from(h.z)] }, c.link_from_shape)
                } else if let Some(b) = shape.as_ball() {
                    (Shape::Sphere { radius: f64::from(b.radius) }, c.link_from_shape)
                } else if let Some(cyl) = shape.as_cylinder() {
                    let kind =
                        Shape::Cylinder { radius: f64::from(cyl.radius), half_length: f64::from(cyl.half_height) };
                    (kind, c.link_from_shape * z_along_y)
                } else if let Some(cap) = shape.as_capsule() {
                    let half = f64::from((cap.segment.b - cap.segment.a).length()) / 2.0;
                    (Shape::Capsule { radius: f64::from(cap.radius), half_length: half }, c.link_from_shape * z_along_y)
                } else {
                    continue;
                };
                out.push(RobotShape { link: link.name.clone(), index: i, shape: kind, link_from_drawn: drawn });
            }
        }
        out
    }

    /// Current pose in the SES frame of every link, by name (massless frames included).
    #[must_use]
    pub fn link_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        let Some(robot) = &self.robot else { return Vec::new() };
        let links = robot.model().links();
        links.iter().zip(self.link_poses_in_order()).filter_map(|(l, pose)| pose.map(|p| (l.name.clone(), p))).collect()
    }

    /// The robot's base (root link) frame in the SES frame now.
    fn ses_from_base(&self) -> Isometry3<f64> {
        self.robot
            .as_ref()
            .and_then(|r| r.frame_pose(&self.ses_frame, &self.link_from_ses).ok())
            .map_or_else(Isometry3::identity, |p| p.inverse())
    }

    /// Current pose in the SES frame of every link, in the order of the robot model's links
    /// (what [`Simulation::link_poses`] gives, without the names). A link whose pose cannot
    /// be computed gets `None`.
    #[must_use]
    pub fn link_poses_in_order(&self) -> Vec<Option<Isometry3<f64>>> {
        let Some(robot) = &self.robot else { return Vec::new() };
        let ses_from_base = self.ses_from_base();
        robot
            .model()
            .links()
            .iter()
            .map(|l| robot.frame_pose(&l.name, &Isometry3::identity()).ok().map(|p| ses_from_base * p))
            .collect()
    }

    /// The robot's link tree: each link's name and its parent link's index, in model order
    /// (the root's parent is `None`); empty without a robot.
    #[must_use]
    pub fn robot_links(&self) -> Vec<(String, Option<usize>)> {
        let Some(robot) = &self.robot else { return Vec::new() };
        let model = robot.model();
        model.links().iter().map(|l| (l.name.clone(), l.parent_joint.map(|j| model.joints()[j].parent_link))).collect()
    }

    /// Each link's frame in its parent link's frame now (the joint's transform at its
    /// position), the root's in the SES frame, in model order: what a recording's link tree
    /// moves by.
    #[must_use]
    pub fn link_local_poses(&self) -> Vec<Isometry3<f64>> {
        let Some(robot) = &self.robot else { return Vec::new() };
        let model = robot.model();
        let q = robot.joint_positions();
        let ses_from_base = self.ses_from_base();
        model
            .links()
            .iter()
            .map(|l| match l.parent_joint {
                Some(j) => model.joints()[j].parent_from_child(q[j]),
                None => ses_from_base,
            })
            .collect()
    }

    /// The robot's visual geometry (the URDF's `<visual>` meshes, read from disk now, and
    /// primitives, with their materials' colours), for a recording; `None` without a robot.
    #[must_use]
    pub fn robot_visuals(&self) -> Option<crate::robot::Visuals> {
        self.robot.as_ref().map(|r| r.model().visuals())
    }

    /// Where the SES frame is on the robot: its link's index (model order) and its frame in
    /// that link; `None` without a robot.
    #[must_use]
    pub fn ses_frame_mount(&self) -> Option<(usize, Isometry3<f64>)> {
        let link = self.robot.as_ref()?.model().link_index(&self.ses_frame).ok()?;
        Some((link, self.link_from_ses))
    }

    /// Every SPM's mount on the robot.
    #[must_use]
    pub fn sensor_mounts(&self) -> Vec<SensorMount> {
        let Some(robot) = &self.robot else { return Vec::new() };
        self.spms
            .iter()
            .filter_map(|s| {
                let link = robot.model().link_index(&s.core.spec.link).ok()?;
                Some(SensorMount {
                    name: s.core.spec.name.clone(),
                    link,
                    link_from_sensor: s.core.link_from_sensor,
                    fov_deg: s.core.spec.fov,
                    range_m: s.core.spec.range,
                })
            })
            .collect()
    }

    /// Names of the robot's links, in model order.
    #[must_use]
    pub fn link_names(&self) -> Vec<&str> {
        self.robot.as_ref().map_or_else(Vec::new, |r| r.model().links().iter().map(|l| l.name.as_str()).collect())
    }

    /// True position of every present source in the SES frame, by name (the world's
    /// positions seen from the robot).
    #[must_use]
    pub fn source_positions(&self) -> Vec<(&str, Vector3<f64>)> {
        let ses_from_world = self.world_from_ses().inverse();
        self.sources
            .iter()
            .filter(|s| s.object.is_some())
            .map(|s| (s.spec.name.as_str(), (ses_from_world * Point3::from(s.position)).coords))
            .collect()
    }
}
