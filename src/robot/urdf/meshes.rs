//! Mesh filenames of a URDF resolved (relative to the URDF, `package://` against a search path,
//! `file://`), rewritten to absolute paths and loaded once, so a missing or broken mesh is
//! reported by name.

use std::path::{Path, PathBuf};

use rapier3d_urdf::urdf_rs;

use super::PackagePaths;
use crate::robot::RobotError;

/// Candidate paths for a mesh filename, most specific first.
fn mesh_candidates(filename: &str, base_dir: &Path, packages: &PackagePaths) -> Vec<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, relative) = rest.split_once('/').unwrap_or((rest, ""));
        let mut out = Vec::new();
        if let Some(dir) = packages.packages.get(package) {
            out.push(dir.join(relative));
        }
        out.extend(
            packages
                .roots
                .iter()
                .map(|r| r.join(package).join(relative)),
        );
        // A URDF inside its own package (PKG/urdf/robot.urdf) finds PKG by walking up.
        out.extend(
            base_dir
                .ancestors()
                .filter(|a| a.file_name().is_some_and(|n| n == package))
                .map(|a| a.join(relative)),
        );
        out
    } else if let Some(path) = filename.strip_prefix("file://") {
        vec![PathBuf::from(path)]
    } else {
        vec![base_dir.join(filename)]
    }
}

/// Rewrites every mesh filename to the absolute path of a file that exists and loads.
pub(super) fn resolve_meshes(
    robot: &mut urdf_rs::Robot,
    origin: &str,
    base_dir: &Path,
    packages: &PackagePaths,
) -> Result<(), RobotError> {
    for link in &mut robot.links {
        let geometries = link
            .visual
            .iter_mut()
            .map(|v| &mut v.geometry)
            .chain(link.collision.iter_mut().map(|c| &mut c.geometry));
        for geometry in geometries {
            let urdf_rs::Geometry::Mesh { filename, .. } = geometry else {
                continue;
            };
            let candidates = mesh_candidates(filename, base_dir, packages);
            let Some(found) = candidates.iter().find(|p| p.is_file()) else {
                return Err(RobotError::MissingMesh {
                    origin: origin.to_string(),
                    link: link.name.clone(),
                    filename: filename.clone(),
                    tried: if candidates.is_empty() {
                        "no package path (add one with --package-path or the config's [packages])"
                            .into()
                    } else {
                        candidates
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                });
            };
            let found = std::path::absolute(found).unwrap_or_else(|_| found.clone());
            check_mesh_loads(&found, origin, &link.name)?;
            *filename = found.display().to_string();
        }
    }
    Ok(())
}

/// rapier3d-urdf drops meshes it cannot load without an error; load each once here so a bad
/// mesh is reported instead of silently missing from the world.
fn check_mesh_loads(path: &Path, origin: &str, link: &str) -> Result<(), RobotError> {
    let fail = |message: String| RobotError::MeshLoad {
        origin: origin.to_string(),
        link: link.to_string(),
        path: path.to_path_buf(),
        message,
    };
    let shapes = rapier3d_meshloader::load_from_path(
        path,
        &rapier3d::geometry::MeshConverter::TriMesh,
        rapier3d::math::Vector::splat(1.0),
    )
    .map_err(|e| fail(e.to_string()))?;
    if shapes.is_empty() {
        return Err(fail("the file holds no mesh".into()));
    }
    for shape in shapes {
        shape.map_err(|e| fail(e.to_string()))?;
    }
    Ok(())
}
