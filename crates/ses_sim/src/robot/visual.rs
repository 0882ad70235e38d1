//! The robot as the URDF draws it: each link's `<visual>` geometry (meshes in the formats the
//! URDF names, STL, COLLADA and OBJ, found on the same search path as the simulation's; and
//! primitives) with its material's colour, as plain triangles and shapes for a recorder.
//! Simulation never reads these; they are loaded when asked for, once per recording.

use nalgebra::Isometry3;
use rapier3d_meshloader::mesh_loader;
use ses_shape::Shape;
use urdf_rs::Geometry;

use super::model::{RobotModel, iso_from_urdf};

/// Triangles of one visual mesh, in the visual's frame (its URDF scale applied).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VisualMesh {
    /// Vertex positions, metres.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals (empty when the file has none: a viewer computes flat shading).
    pub normals: Vec<[f32; 3]>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// The file's own diffuse colour, RGBA in [0, 1], when it has one.
    pub rgba: Option<[f32; 4]>,
}

/// What a visual draws.
#[derive(Debug, Clone, PartialEq)]
pub enum VisualGeometry {
    /// A box, sphere, cylinder or capsule.
    Primitive(Shape),
    /// The meshes of one mesh file.
    Meshes(Vec<VisualMesh>),
}

/// One `<visual>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkVisual {
    /// The link's index in [`RobotModel::links`].
    pub link: usize,
    /// The visual's frame in the link's frame (its `<origin>`).
    pub link_from_visual: Isometry3<f64>,
    /// What it draws.
    pub geometry: VisualGeometry,
    /// The URDF material's colour (inline, or by name from the robot's materials), RGBA.
    pub rgba: Option<[f32; 4]>,
}

/// The visuals of a model, and why some could not be drawn.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Visuals {
    /// Every visual that could be loaded, link by link in the model's order.
    pub visuals: Vec<LinkVisual>,
    /// What was left out: `link `x`: mesh `m`: reason`.
    pub warnings: Vec<String>,
}

fn rgba_of(c: &urdf_rs::Color) -> [f32; 4] {
    [c.rgba[0] as f32, c.rgba[1] as f32, c.rgba[2] as f32, c.rgba[3] as f32]
}

/// Loads a mesh file for drawing, `scale` applied.
fn load(path: &std::path::Path, scale: [f64; 3]) -> Result<Vec<VisualMesh>, String> {
    let scene = mesh_loader::Loader::default().load(path).map_err(|e| e.to_string())?;
    let mut materials = scene.materials.into_iter();
    let s = [scale[0] as f32, scale[1] as f32, scale[2] as f32];
    // Normals turn by the inverse-transpose of a scale: divide, then renormalise.
    let mirrored = s.iter().filter(|x| **x < 0.0).count() % 2 == 1;
    let mut out = Vec::new();
    for mesh in scene.meshes {
        let material = materials.next().unwrap_or_default();
        let positions: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| [v[0] * s[0], v[1] * s[1], v[2] * s[2]]).collect();
        let normals: Vec<[f32; 3]> = if mesh.normals.len() == positions.len() {
            mesh.normals
                .iter()
                .map(|n| {
                    let m = [n[0] / s[0], n[1] / s[1], n[2] / s[2]];
                    let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
                    if len > 0.0 && len.is_finite() { [m[0] / len, m[1] / len, m[2] / len] } else { [0.0, 0.0, 1.0] }
                })
                .collect()
        } else {
            Vec::new()
        };
        let count = positions.len() as u32;
        let triangles: Vec<[u32; 3]> = mesh
            .faces
            .iter()
            .filter(|f| f.iter().all(|&i| i < count))
            .map(|f| if mirrored { [f[0], f[2], f[1]] } else { *f })
            .collect();
        if triangles.is_empty() || positions.iter().flatten().any(|x| !x.is_finite()) {
            continue;
        }
        out.push(VisualMesh { positions, normals, triangles, rgba: material.color.diffuse });
    }
    if out.is_empty() {
        return Err("no triangles in it".into());
    }
    Ok(out)
}

impl RobotModel {
    /// The robot's visual geometry (`<visual>` elements), meshes read from disk now. A link
    /// without any `<visual>` is drawn by nothing here (its collision shapes are the
    /// recorder's to show); a mesh that cannot be read is left out with a warning.
    #[must_use]
    pub fn visuals(&self) -> Visuals {
        let urdf = self.urdf();
        let named: std::collections::HashMap<&str, [f32; 4]> =
            urdf.materials.iter().filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), rgba_of(c)))).collect();
        let mut out = Visuals::default();
        for link in &urdf.links {
            let Ok(index) = self.link_index(&link.name) else { continue };
            for visual in &link.visual {
                let rgba = visual
                    .material
                    .as_ref()
                    .and_then(|m| m.color.as_ref().map(rgba_of).or_else(|| named.get(m.name.as_str()).copied()));
                let geometry = match &visual.geometry {
                    Geometry::Box { size } => VisualGeometry::Primitive(Shape::Box {
                        half_extents: [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0],
                    }),
                    Geometry::Sphere { radius } => VisualGeometry::Primitive(Shape::Sphere { radius: *radius }),
                    Geometry::Cylinder { radius, length } => {
                        VisualGeometry::Primitive(Shape::Cylinder { radius: *radius, half_length: length / 2.0 })
                    }
                    Geometry::Capsule { radius, length } => {
                        VisualGeometry::Primitive(Shape::Capsule { radius: *radius, half_length: length / 2.0 })
                    }
                    Geometry::Mesh { filename, scale } => {
                        // The loader has already put the resolved path in place of the URI
                        // (or warned that it found none).
                        let scale = scale.map_or([1.0; 3], |s| s.0);
                        match load(std::path::Path::new(filename), scale) {
                            Ok(meshes) => VisualGeometry::Meshes(meshes),
                            Err(reason) => {
                                out.warnings.push(format!("link `{}`: visual mesh `{filename}`: {reason}", link.name));
                                continue;
                            }
                        }
                    }
                };
                out.visuals.push(LinkVisual {
                    link: index,
                    link_from_visual: iso_from_urdf(&visual.origin),
                    geometry,
                    rgba,
                });
            }
        }
        out
    }
}
