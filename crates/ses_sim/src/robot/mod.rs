//! URDF robots: loading real-world URDF files into a full link tree (massless sensor frames
//! included), and simulating them in a [`PhysicsWorld`](crate::world::PhysicsWorld) in
//! kinematic or dynamic mode.
//!
//! The base (root) link's frame is the SES frame: REP-103, x forward, y left, z up. Sensor
//! frames sense along their +x axis (cameras: the optical axis).

mod error;
mod locate;
mod mesh;
mod model;
mod sanitize;
mod sim_robot;
mod visual;

pub use error::{LoadWarning, RobotError};
pub use model::{
    CollisionShape, JointInfo, JointKind, LinkInfo, LoadedModel, MIN_LINK_INERTIA_KG_M2, MIN_LINK_MASS_KG, RobotModel,
    ShapeSource,
};
pub use ses_shape::Shape;
pub use sim_robot::{RobotMode, SimRobot, SimRobotOptions};
pub use visual::{LinkVisual, VisualGeometry, VisualMesh, Visuals};
