//! Mesh filenames of a URDF resolved (relative to the URDF, `package://` against a search path,
//! `file://`), rewritten to absolute paths and loaded once, so a missing or broken mesh is
//! reported by name.

use std::path::{Path, PathBuf};

use rapier3d_urdf::urdf_rs;

use super::{PackagePaths, limits};
use crate::robot::{MeshProblem, RobotError};

/// Most entries of a `ROS_PACKAGE_PATH`-style root listed when looking one level down for a
/// package folder (a workspace's `src/REPO/PACKAGE`): a root with more is not a workspace.
const MAX_ROOT_ENTRIES: usize = 1000;

/// Candidate paths for a mesh filename, most specific first. For `package://NAME/REL`, as the
/// ROS tools look: the config's `[packages]` entry, then each root (`--package-path`, then
/// `GLOVETWIN_PACKAGE_PATH` and `ROS_PACKAGE_PATH`) as the package itself, as holding it, or
/// holding it one folder down, then the URDF's own folder and each folder above it — when it
/// bears the package's name, or holds a folder that does.
fn mesh_candidates(filename: &str, base_dir: &Path, packages: &PackagePaths) -> Vec<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, relative) = rest.split_once('/').unwrap_or((rest, ""));
        let named = |dir: &Path| dir.file_name().is_some_and(|n| n == package);
        let mut out = Vec::new();
        if let Some(dir) = packages.packages.get(package) {
            out.push(dir.join(relative));
        }
        for root in &packages.roots {
            if named(root) {
                out.push(root.join(relative));
            }
            out.push(root.join(package).join(relative));
            out.extend(one_folder_down(root, package).map(|p| p.join(relative)));
        }
        for dir in base_dir.ancestors() {
            if named(dir) {
                out.push(dir.join(relative));
            }
            out.push(dir.join(package).join(relative));
        }
        out
    } else if let Some(path) = filename.strip_prefix("file://") {
        vec![PathBuf::from(path)]
    } else {
        vec![base_dir.join(filename)]
    }
}

/// `root/*/package` folders that exist (at most [`MAX_ROOT_ENTRIES`] entries of `root` looked
/// at), in name order.
fn one_folder_down(root: &Path, package: &str) -> impl Iterator<Item = PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(root)
        .into_iter()
        .flatten()
        .take(MAX_ROOT_ENTRIES)
        .flatten()
        .map(|e| e.path().join(package))
        .filter(|p| p.is_dir())
        .collect();
    found.sort();
    found.into_iter()
}

/// Rewrites every mesh filename to the absolute path of a file that exists and loads.
///
/// With `visuals` [`Visuals::Optional`], a visual whose mesh is missing is dropped and named in
/// the returned warnings instead (a collision mesh is always needed).
pub(super) fn resolve_meshes(
    robot: &mut urdf_rs::Robot,
    origin: &str,
    base_dir: &Path,
    packages: &PackagePaths,
    visuals: Visuals,
) -> Result<Vec<String>, RobotError> {
    let mut warnings = Vec::new();
    for link in &mut robot.links {
        let name = link.name.clone();
        let mut kept = Vec::with_capacity(link.visual.len());
        for mut visual in std::mem::take(&mut link.visual) {
            match resolve_geometry(&mut visual.geometry, origin, &name, base_dir, packages) {
                Err(e @ RobotError::MissingMesh { .. }) if visuals == Visuals::Optional => {
                    warnings.push(format!("{e}; the visual is left out"));
                }
                Err(e) => return Err(e),
                Ok(()) => kept.push(visual),
            }
        }
        link.visual = kept;
        for collision in &mut link.collision {
            resolve_geometry(&mut collision.geometry, origin, &name, base_dir, packages)?;
        }
    }
    Ok(warnings)
}

/// Whether a URDF's visual meshes must all be found (everything that draws or simulates the
/// robot) or may be missing (kinematics alone: `robot check`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Visuals {
    /// A missing visual mesh is an error.
    Required,
    /// A missing visual mesh leaves the visual out, with a warning.
    Optional,
}

/// Rewrites a mesh geometry's filename to the absolute path of a file that exists and loads.
fn resolve_geometry(
    geometry: &mut urdf_rs::Geometry,
    origin: &str,
    link: &str,
    base_dir: &Path,
    packages: &PackagePaths,
) -> Result<(), RobotError> {
    let urdf_rs::Geometry::Mesh { filename, .. } = geometry else {
        return Ok(());
    };
    let candidates = mesh_candidates(filename, base_dir, packages);
    let Some(found) = candidates.iter().find(|p| p.is_file()) else {
        return Err(RobotError::MissingMesh {
            origin: origin.to_string(),
            link: link.to_string(),
            filename: filename.clone(),
            tried: if candidates.is_empty() {
                "no package path (add one with --package-path or the config's [packages])".into()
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
    check_mesh_loads(&found, origin, link)?;
    *filename = found.display().to_string();
    Ok(())
}

/// Mesh formats the loader reads, by file extension.
const MESH_EXTENSIONS: [&str; 3] = ["stl", "obj", "dae"];

/// rapier3d-urdf drops meshes it cannot load without an error; load each once here so a bad
/// mesh is reported instead of silently missing from the world. The file is held to
/// [`limits`] first (size, and for COLLADA nesting, counts and indices), the loader runs
/// behind `catch_unwind` for what those checks cannot foresee, and every vertex must be
/// finite (NaN vertices were accepted by the physics).
fn check_mesh_loads(path: &Path, origin: &str, link: &str) -> Result<(), RobotError> {
    load_mesh_file(path).map_err(|problem| RobotError::MeshLoad {
        origin: origin.to_string(),
        link: link.to_string(),
        path: path.to_path_buf(),
        problem: Box::new(problem),
    })
}

/// [`check_mesh_loads`]'s checks, on the file alone.
fn load_mesh_file(path: &Path) -> Result<(), MeshProblem> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !MESH_EXTENSIONS.contains(&extension.as_str()) {
        return Err(MeshProblem::Format { extension });
    }
    let size = std::fs::metadata(path)?.len();
    if size > limits::MAX_MESH_BYTES {
        return Err(MeshProblem::TooBig {
            size,
            limit: limits::MAX_MESH_BYTES,
        });
    }
    let bytes = std::fs::read(path)?;
    if extension == "dae" {
        let text = std::str::from_utf8(&bytes).map_err(MeshProblem::NotUtf8)?;
        limits::check_collada(text)?;
    }
    let loader = rapier3d_meshloader::mesh_loader::Loader::default();
    let load = std::panic::AssertUnwindSafe(|| loader.load_from_slice(&bytes, path));
    let scene = std::panic::catch_unwind(load).map_err(|_| MeshProblem::LoaderPanic)??;
    if scene.meshes.is_empty() {
        return Err(MeshProblem::Empty);
    }
    for mesh in &scene.meshes {
        check_raw_mesh(mesh)?;
        rapier3d_meshloader::load_from_raw_mesh(
            mesh,
            &rapier3d::geometry::MeshConverter::TriMesh,
            rapier3d::math::Vector::splat(1.0),
        )?;
    }
    Ok(())
}

/// Finite vertices, faces that index them.
fn check_raw_mesh(mesh: &rapier3d_meshloader::mesh_loader::Mesh) -> Result<(), MeshProblem> {
    if let Some(v) = mesh
        .vertices
        .iter()
        .find(|v| v.iter().any(|c| !c.is_finite()))
    {
        return Err(MeshProblem::NotFinite {
            mesh: mesh.name.clone(),
            vertex: *v,
        });
    }
    let n = mesh.vertices.len();
    if let Some(f) = mesh
        .faces
        .iter()
        .find(|f| f.iter().any(|&i| i as usize >= n))
    {
        return Err(MeshProblem::FaceIndex {
            mesh: mesh.name.clone(),
            face: *f,
            vertices: n,
        });
    }
    Ok(())
}
