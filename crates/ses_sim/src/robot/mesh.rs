//! Mesh URIs and mesh loading, with primitive fallbacks for meshes that cannot be used.

use std::path::{Path, PathBuf};

use rapier3d::geometry::{MeshConverter, SharedShape};
use rapier3d::math::Vector;

/// Finds the file a URDF mesh URI names.
///
/// rapier3d-urdf only joins a mesh name to one folder, so `package://` URIs (the ROS norm,
/// sometimes written `package:///` with three slashes) never load there. This tries, in
/// order, the URDF's folder, its parent and grandparent (the usual `pkg/urdf/robot.urdf`
/// layout), then each `search_path` entry; under each root it tries the path as written and
/// the path without its first component (the package name). Returns the first existing
/// file, or the candidates tried.
/// Why a mesh was not found, and what to do: the paths tried and the `search_path` they came
/// from.
pub(crate) fn not_found(uri: &str, tried: &[PathBuf], search_path: &[PathBuf]) -> String {
    let tried = tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ");
    let searched = if search_path.is_empty() {
        "the scenario's `[robot] search_path` is empty".to_owned()
    } else {
        format!(
            "`[robot] search_path` is {}",
            search_path.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        )
    };
    let package = uri.strip_prefix("package://").and_then(|rest| rest.split('/').next()).filter(|p| !p.is_empty());
    let hint = match package {
        Some(package) => format!("add the folder that holds the package `{package}` to `[robot] search_path`"),
        None => "add the folder that holds it to `[robot] search_path`".to_owned(),
    };
    format!("file not found; tried {tried} ({searched}): {hint}")
}

pub(crate) fn resolve_mesh_uri(uri: &str, urdf_dir: &Path, search_path: &[PathBuf]) -> Result<PathBuf, Vec<PathBuf>> {
    let mut roots: Vec<PathBuf> = vec![urdf_dir.to_path_buf()];
    if let Some(parent) = urdf_dir.parent() {
        roots.push(parent.to_path_buf());
        if let Some(grandparent) = parent.parent() {
            roots.push(grandparent.to_path_buf());
        }
    }
    roots.extend(search_path.iter().cloned());

    let mut candidates = Vec::new();
    if let Some(rest) = uri.strip_prefix("package://") {
        let rest = rest.trim_start_matches('/');
        let relative = Path::new(rest);
        let without_package: PathBuf = relative.components().skip(1).collect();
        for root in &roots {
            candidates.push(root.join(relative));
            if !without_package.as_os_str().is_empty() {
                candidates.push(root.join(&without_package));
            }
        }
    } else if let Some(rest) = uri.strip_prefix("file://") {
        let path = Path::new(rest);
        if path.is_absolute() {
            candidates.push(path.to_path_buf());
        } else {
            candidates.extend(roots.iter().map(|root| root.join(path)));
        }
    } else {
        let path = Path::new(uri);
        if path.is_absolute() {
            candidates.push(path.to_path_buf());
        } else {
            candidates.extend(roots.iter().map(|root| root.join(path)));
        }
    }
    match candidates.iter().find(|c| c.is_file()) {
        Some(found) => Ok(found.clone()),
        None => Err(candidates),
    }
}

/// Loads a mesh file as triangle-mesh shapes with their poses in the mesh's frame.
///
/// A plain [`MeshConverter::TriMesh`] is used rather than rapier3d-urdf's default of all
/// topology flags: real meshes are often not 2-manifold, and ray casts and distance queries,
/// which are what the sensors use, do not need the flags.
pub(crate) fn load_mesh(path: &Path, scale: [f64; 3]) -> Result<Vec<(SharedShape, rapier3d::math::Pose)>, String> {
    #[allow(clippy::cast_possible_truncation)] // rapier works in f32
    let scale = Vector::new(scale[0] as f32, scale[1] as f32, scale[2] as f32);
    let loaded =
        rapier3d_meshloader::load_from_path(path, &MeshConverter::TriMesh, scale).map_err(|e| e.to_string())?;
    let mut shapes = Vec::new();
    let mut last_error = None;
    for item in loaded {
        match item {
            Ok(shape) => shapes.push((shape.shape, shape.pose)),
            Err(e) => last_error = Some(e.to_string()),
        }
    }
    if shapes.is_empty() {
        return Err(last_error.unwrap_or_else(|| "the file holds no mesh".to_owned()));
    }
    Ok(shapes)
}

/// The primitive that stands in for a collision mesh that cannot be used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Fallback {
    /// A box with these full edge lengths (m), at the link's centre of mass.
    Box([f64; 3]),
    /// A sphere of this radius (m), at the mesh's origin.
    Sphere(f64),
}

/// Radius of the fallback sphere when the inertia says nothing about the link's size.
pub(crate) const DEFAULT_FALLBACK_RADIUS_M: f64 = 0.05;

/// The box whose uniform-density inertia matches the link's, when that is meaningful.
///
/// A solid box of mass m and edges (a, b, c) has ixx = m (b^2 + c^2) / 12 and so on, so
/// a^2 = 6 (iyy + izz - ixx) / m. Edges are kept between 1 cm and 1 m so that a bad inertia
/// cannot make a huge collider.
pub(crate) fn fallback_from_inertia(mass_kg: f64, diagonal_kg_m2: [f64; 3]) -> Fallback {
    let [ixx, iyy, izz] = diagonal_kg_m2;
    let all_finite = mass_kg.is_finite() && diagonal_kg_m2.iter().all(|v| v.is_finite());
    if !all_finite || mass_kg <= 0.0 || diagonal_kg_m2.iter().any(|v| *v <= 0.0) {
        return Fallback::Sphere(DEFAULT_FALLBACK_RADIUS_M);
    }
    let edge = |a: f64, b: f64, c: f64| {
        let squared = 6.0 * (b + c - a) / mass_kg;
        if squared > 0.0 { Some(squared.sqrt().clamp(0.01, 1.0)) } else { None }
    };
    match (edge(ixx, iyy, izz), edge(iyy, ixx, izz), edge(izz, ixx, iyy)) {
        (Some(x), Some(y), Some(z)) => Fallback::Box([x, y, z]),
        _ => Fallback::Sphere(DEFAULT_FALLBACK_RADIUS_M),
    }
}

impl Fallback {
    /// A short description for warnings.
    pub(crate) fn describe(self) -> String {
        match self {
            Self::Box([x, y, z]) => format!("box {x:.3} x {y:.3} x {z:.3} m"),
            Self::Sphere(r) => format!("sphere of radius {r:.3} m"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_of_a_box_gives_the_box_back() {
        let (m, a, b, c) = (2.0, 0.1, 0.2, 0.3);
        let diag = [m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0];
        let Fallback::Box(edges) = fallback_from_inertia(m, diag) else {
            panic!("expected a box");
        };
        for (got, want) in edges.iter().zip([a, b, c]) {
            assert!((got - want).abs() < 1e-9, "{edges:?}");
        }
    }

    #[test]
    fn zero_inertia_gives_the_default_sphere() {
        assert_eq!(fallback_from_inertia(0.0, [0.0; 3]), Fallback::Sphere(DEFAULT_FALLBACK_RADIUS_M));
    }

    #[test]
    fn package_uris_resolve_with_and_without_package_name() {
        let dir = std::env::temp_dir().join(format!("ses_sim_mesh_uri_{}", std::process::id()));
        let urdf_dir = dir.join("pkg").join("urdf");
        let mesh_dir = dir.join("pkg").join("meshes");
        std::fs::create_dir_all(&urdf_dir).unwrap();
        std::fs::create_dir_all(&mesh_dir).unwrap();
        std::fs::write(mesh_dir.join("a.stl"), "solid a\nendsolid a\n").unwrap();
        let want = mesh_dir.join("a.stl");
        assert_eq!(resolve_mesh_uri("package://pkg/meshes/a.stl", &urdf_dir, &[]).unwrap(), want);
        assert_eq!(resolve_mesh_uri("package:///meshes/a.stl", &urdf_dir, &[]).unwrap(), want);
        assert_eq!(resolve_mesh_uri("../meshes/a.stl", &urdf_dir, &[]).unwrap(), urdf_dir.join("../meshes/a.stl"));
        assert!(resolve_mesh_uri("package://other/none.stl", &urdf_dir, &[]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
