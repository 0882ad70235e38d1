//! The robot in a recording: its link tree as entity paths (`robot/<root>/<child>/...`, one
//! part per link, so a link's transform is the joint's and moves everything below it), the
//! URDF's visual meshes and primitives once as static rows, the collision shapes as a layer of
//! their own (hidden by the default blueprint), and each sensor's frame and field of view
//! under the link it is mounted on. Per frame only the transforms of joints that moved are
//! written.

use nalgebra::Isometry3;
use rerun::{AsComponents, EntityPath, EntityPathPart, LineStrips3D, Mesh3D, TransformAxes3D};

use crate::paths;
use crate::shapes::{Shape, archetype, frustum_strips};
use crate::{FRUSTUM_COLOUR, LINK_COLOUR, RecordError, Recorder, SENSOR_AXIS_LENGTH, rgb, transform_of};

/// One link of the robot's tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RobotLink {
    /// The link's name (one entity path part).
    pub name: String,
    /// Its parent link's index in the same list; `None` for the root.
    pub parent: Option<usize>,
}

/// What one visual draws, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VisualShape<'a> {
    /// A triangle mesh.
    Mesh {
        /// Vertex positions, metres.
        positions: &'a [[f32; 3]],
        /// Vertex normals (empty: none).
        normals: &'a [[f32; 3]],
        /// Triangles as vertex indices.
        triangles: &'a [[u32; 3]],
    },
    /// A primitive.
    Shape(Shape),
}

/// Path part under a link for its visuals.
pub const VISUAL: &str = "visual";
/// Path part under a link for its collision shapes (a layer the default blueprint hides).
pub const COLLISION: &str = "collision";
/// Path part under a link for the sensors mounted on it.
pub const SENSORS: &str = "sensors";
/// Path part under the SES frame's link for the SES frame's axes.
pub const SES_FRAME: &str = "ses_frame";

fn colour_of(rgba: Option<[f32; 4]>) -> rerun::Color {
    match rgba {
        Some([r, g, b, a]) if [r, g, b, a].iter().all(|x| x.is_finite()) => {
            let byte = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
            rerun::Color::from_unmultiplied_rgba(byte(r), byte(g), byte(b), byte(a))
        }
        _ => rgb(LINK_COLOUR),
    }
}

impl Recorder {
    /// Declares the robot's link tree: every later call names links by their index here.
    /// Links whose parent index is out of range or forms a cycle hang from `robot/` directly.
    pub fn set_robot(&mut self, links: &[RobotLink]) {
        let mut paths: Vec<Option<EntityPath>> = vec![None; links.len()];
        for i in 0..links.len() {
            // Walk up to the root (or a link already placed), then place the chain downwards.
            let mut chain = vec![i];
            let mut here = i;
            while paths[here].is_none() {
                match links[here].parent {
                    Some(p) if p < links.len() && !chain.contains(&p) => {
                        chain.push(p);
                        here = p;
                    }
                    _ => break,
                }
            }
            for &link in chain.iter().rev() {
                if paths[link].is_some() {
                    continue;
                }
                let parent = links[link].parent.and_then(|p| paths.get(p).cloned().flatten());
                let mut parts = parent.map_or_else(|| EntityPath::from(crate::paths::ROBOT).to_vec(), |p| p.to_vec());
                parts.push(EntityPathPart::new(&links[link].name));
                paths[link] = Some(EntityPath::new(parts));
            }
        }
        self.robot_paths =
            paths.into_iter().map(|p| p.unwrap_or_else(|| EntityPath::from(crate::paths::ROBOT))).collect();
        self.robot_transforms = vec![None; self.robot_paths.len()];
    }

    /// The entity path of link `link` (after [`Recorder::set_robot`]).
    #[must_use]
    pub fn link_path(&self, link: usize) -> Option<&EntityPath> {
        self.robot_paths.get(link)
    }

    fn under(&self, link: usize, group: &str, name: &str) -> Option<EntityPath> {
        let mut parts = self.robot_paths.get(link)?.to_vec();
        parts.push(EntityPathPart::new(group));
        parts.push(EntityPathPart::new(name));
        Some(EntityPath::new(parts))
    }

    /// Link `link`'s frame in its parent link's frame (the root's: in the SES frame, the
    /// recording's world), written only when it differs from the last one written. Returns
    /// whether a row was written.
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_link_transform(&mut self, link: usize, parent_from_link: &Isometry3<f64>) -> Result<bool, RecordError> {
        self.take_pending()?;
        let Some(path) = self.robot_paths.get(link).cloned() else { return Ok(false) };
        if !crate::moved(self.robot_transforms[link].as_ref(), parent_from_link) {
            return Ok(false);
        }
        let Some(transform) = transform_of(parent_from_link) else {
            self.stats.skipped_invalid += 1;
            return Ok(false);
        };
        self.log_row(&path, &transform, false)?;
        self.robot_transforms[link] = Some(*parent_from_link);
        Ok(true)
    }

    /// Visual `index` of link `link`, static at `<link>/visual/<index>`, placed by
    /// `link_from_visual`, in `rgba` (the link colour when `None`). Invalid geometry is skipped
    /// (and counted).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_link_visual(
        &mut self,
        link: usize,
        index: usize,
        link_from_visual: &Isometry3<f64>,
        shape: VisualShape<'_>,
        rgba: Option<[f32; 4]>,
    ) -> Result<(), RecordError> {
        self.take_pending()?;
        let Some(path) = self.under(link, VISUAL, &index.to_string()) else { return Ok(()) };
        self.log_shape(&path, link_from_visual, shape, colour_of(rgba))
    }

    /// Collision shape `index` of link `link`, static at `<link>/collision/<index>`: a layer
    /// the default blueprint leaves out (add `robot/**/collision/**` to a view to see it).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_link_collision(
        &mut self,
        link: usize,
        index: usize,
        link_from_shape: &Isometry3<f64>,
        shape: Shape,
    ) -> Result<(), RecordError> {
        self.take_pending()?;
        let Some(path) = self.under(link, COLLISION, &index.to_string()) else { return Ok(()) };
        self.log_shape(
            &path,
            link_from_shape,
            VisualShape::Shape(shape),
            rerun::Color::from_unmultiplied_rgba(120, 200, 120, 110),
        )
    }

    fn log_shape(
        &mut self,
        path: &EntityPath,
        placement: &Isometry3<f64>,
        shape: VisualShape<'_>,
        colour: rerun::Color,
    ) -> Result<(), RecordError> {
        let Some(transform) = transform_of(placement) else {
            self.stats.skipped_invalid += 1;
            return Ok(());
        };
        match shape {
            VisualShape::Shape(s) => {
                if !s.is_valid() {
                    self.stats.skipped_invalid += 1;
                    return Ok(());
                }
                let row = archetype(&s, colour);
                self.log_row(path, &[&transform as &dyn AsComponents, row.as_ref()], true)
            }
            VisualShape::Mesh { positions, normals, triangles } => {
                let count = positions.len() as u32;
                if triangles.is_empty()
                    || positions.iter().flatten().any(|x| !x.is_finite())
                    || triangles.iter().flatten().any(|&i| i >= count)
                {
                    self.stats.skipped_invalid += 1;
                    return Ok(());
                }
                let mut mesh = Mesh3D::new(positions.iter().copied())
                    .with_triangle_indices(triangles.iter().copied())
                    .with_albedo_factor(colour.0);
                if normals.len() == positions.len() {
                    mesh = mesh.with_vertex_normals(normals.iter().copied());
                }
                self.stats.mesh_vertices += u64::from(count);
                self.log_row(path, &[&transform as &dyn AsComponents, &mesh], true)
            }
        }
    }

    /// The SES frame's place on the robot, static at `<link>/ses_frame`: its axes (x forward,
    /// y left, z up), placed by `link_from_ses` in link `link`, so a click on it says which
    /// link carries the SES (the recording's world is that frame).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_ses_frame(&mut self, link: usize, link_from_ses: &Isometry3<f64>) -> Result<(), RecordError> {
        self.take_pending()?;
        let Some(mut parts) = self.robot_paths.get(link).map(EntityPath::to_vec) else { return Ok(()) };
        parts.push(EntityPathPart::new(SES_FRAME));
        let Some(transform) = transform_of(link_from_ses) else {
            self.stats.skipped_invalid += 1;
            return Ok(());
        };
        let axes = TransformAxes3D::new(2.0 * SENSOR_AXIS_LENGTH);
        self.log_row(&EntityPath::new(parts), &[&transform as &dyn AsComponents, &axes], true)
    }

    /// Frames the default blueprint's world view on a scene in the sphere at `centre` with
    /// `radius` (SES frame), and leaves the robot's collision layer out of it. A file's
    /// blueprint is sent once, by [`Recorder::finish`], with the last framing given; a
    /// viewer's is sent again now.
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the blueprint (to a viewer).
    pub fn frame_world(&mut self, centre: [f64; 3], radius: f64) -> Result<(), RecordError> {
        self.take_pending()?;
        if !centre.iter().all(|x| x.is_finite()) || !radius.is_finite() {
            self.stats.skipped_invalid += 1;
            return Ok(());
        }
        let excluded = self
            .robot_paths
            .iter()
            .map(|p| {
                let mut parts = p.to_vec();
                parts.push(EntityPathPart::new(COLLISION));
                crate::paths::key(&EntityPath::new(parts))
            })
            .collect();
        let view = crate::WorldView::framing(centre, radius, excluded);
        if self.streaming
            && let Some(stream) = &self.stream
        {
            crate::blueprint_to(stream, &self.application_id, &view)?;
        }
        self.world_view = Some(view);
        Ok(())
    }

    /// A sensor mounted on link `link`: static at `<link>/sensors/<name>`, its frame placed by
    /// `link_from_sensor` (axes, x red along its line of sight) and the outline of its field
    /// of view (see [`frustum_strips`]). It moves with the link; nothing is written per frame.
    /// Its name shows when the pointer is on it, not as a label over the robot.
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_sensor_mount(
        &mut self,
        name: &str,
        link: usize,
        link_from_sensor: &Isometry3<f64>,
        fov_deg: f64,
        range_m: f64,
    ) -> Result<(), RecordError> {
        self.take_pending()?;
        let Some(path) = self.under(link, SENSORS, name) else { return Ok(()) };
        let Some(transform) = transform_of(link_from_sensor) else {
            self.stats.skipped_invalid += 1;
            return Ok(());
        };
        if !fov_deg.is_finite() || !range_m.is_finite() || range_m < 0.0 {
            self.stats.skipped_invalid += 1;
            return Ok(());
        }
        let outline =
            LineStrips3D::new(frustum_strips(fov_deg, range_m)).with_colors([rgb(FRUSTUM_COLOUR)]).with_radii([0.003]);
        let axes = TransformAxes3D::new(SENSOR_AXIS_LENGTH);
        self.log_row(&path, &[&transform as &dyn AsComponents, &outline, &axes], true)
    }

    // The flat layout, for callers without a link tree: poses in the world frame per call.

    /// The robot's link poses in the world frame, one `Transform3D` at `robot/<link>` each.
    /// Poses with a non-finite number are skipped (and counted).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses a row.
    pub fn log_link_poses(&mut self, poses: &[(String, Isometry3<f64>)]) -> Result<(), RecordError> {
        self.take_pending()?;
        for (link, pose) in poses {
            let Some(transform) = transform_of(pose) else {
                self.stats.skipped_invalid += 1;
                continue;
            };
            self.log_row(&paths::link(link), &transform, false)?;
        }
        Ok(())
    }

    /// A link's shape, static at `robot/<link>`, drawn in the link's frame (so it follows the
    /// link's poses). Call once per link. An invalid shape is skipped (and counted).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses the row.
    pub fn log_link_geometry(&mut self, link: &str, shape: Shape) -> Result<(), RecordError> {
        self.take_pending()?;
        if !shape.is_valid() {
            self.stats.skipped_invalid += 1;
            return Ok(());
        }
        let row = archetype(&shape, rgb(LINK_COLOUR));
        self.log_row(&paths::link(link), row.as_ref(), true)
    }

    /// A sensor's pose in the world frame (`Transform3D` at `world/sensors/<name>`, each call)
    /// and the outline of its field of view (see [`frustum_strips`]) with its frame's axes
    /// (static, logged again only when `fov_deg` or `range_m` change). The sensor looks along
    /// its local x axis.
    /// Non-finite input is skipped (and counted).
    ///
    /// # Errors
    /// [`RecordError::Log`] when rerun refuses a row.
    pub fn log_sensor_frustum(
        &mut self,
        name: &str,
        pose: &Isometry3<f64>,
        fov_deg: f64,
        range_m: f64,
    ) -> Result<(), RecordError> {
        self.take_pending()?;
        let Some(transform) = transform_of(pose) else {
            self.stats.skipped_invalid += 1;
            return Ok(());
        };
        if !fov_deg.is_finite() || !range_m.is_finite() || range_m < 0.0 {
            self.stats.skipped_invalid += 1;
            return Ok(());
        }
        let path = paths::sensor(name);
        if self.frusta.get(name) != Some(&(fov_deg, range_m)) {
            let outline = LineStrips3D::new(frustum_strips(fov_deg, range_m))
                .with_colors([rgb(FRUSTUM_COLOUR)])
                .with_radii([0.003])
                .with_labels([name]);
            // The sensor's frame, drawn as axes (x red along the line of sight).
            let axes = TransformAxes3D::new(SENSOR_AXIS_LENGTH);
            self.log_row(&path, &[&outline as &dyn AsComponents, &axes], true)?;
            self.frusta.insert(name.to_owned(), (fov_deg, range_m));
        }
        self.log_row(&path, &transform, false)
    }
}
