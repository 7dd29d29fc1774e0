//! A recording's own copy of its robot: the URDF and the mesh files attached to it, used when
//! the original files are gone (moved, deleted, another machine).
//!
//! Meshes are attached under `meshes` + the absolute path they resolved to when recorded. To
//! use them, they are extracted into a temporary folder kept alive with the loaded URDF, and
//! each mesh URI of the URDF is pointed at its copy by path suffix: `package://NAME/REL` at
//! the copy ending in `NAME/REL` (or `REL`), a relative `REL` at the one ending in `REL`. An
//! attachment name that would leave the folder (`..`, a root, a prefix) is never written.

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use rapier3d_urdf::urdf_rs;

use crate::robot::PackagePaths;

/// Where a recording's robot meshes came from, for what `info` and replays report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshSource {
    /// The robot has no mesh, or every mesh was found where it was when recorded.
    OriginalFiles,
    /// Some were gone: every mesh was taken from the recording's attachments.
    Attachments,
}

/// The recording's meshes extracted into a temporary folder, and how to resolve the URDF's
/// URIs into it.
pub struct Extracted {
    /// The folder; the URDF's mesh paths point into it, so it lives as long as the URDF.
    pub dir: Arc<tempfile::TempDir>,
    /// `package://` names mapped to their copies.
    pub packages: PackagePaths,
    /// The folder relative mesh paths resolve against.
    pub base_dir: PathBuf,
}

/// Extracts the `meshes…` attachments and maps `urdf_text`'s mesh URIs onto them; `None` when
/// there is nothing to extract or the URDF does not parse.
pub fn extract(
    urdf_text: &str,
    attachments: &[(String, String, Vec<u8>)],
) -> std::io::Result<Option<Extracted>> {
    let meshes: Vec<(PathBuf, &[u8])> = attachments
        .iter()
        .filter_map(|(name, _, data)| {
            Some((safe_relative(name.strip_prefix("meshes")?)?, &data[..]))
        })
        .collect();
    let Ok(robot) = urdf_rs::read_from_string(urdf_text) else {
        return Ok(None);
    };
    if meshes.is_empty() {
        return Ok(None);
    }
    let dir = tempfile::Builder::new()
        .prefix("glovetwin-meshes-")
        .tempdir()?;
    for (relative, data) in &meshes {
        let path = dir.path().join(relative);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(&path, data)?;
    }
    let copies: Vec<PathBuf> = meshes.iter().map(|(r, _)| dir.path().join(r)).collect();
    let mut packages = PackagePaths::default();
    let mut base_dir = dir.path().to_path_buf();
    for filename in mesh_filenames(&robot) {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (name, relative) = rest.split_once('/').unwrap_or((rest, ""));
            let within = Path::new(name).join(relative);
            let found = copies
                .iter()
                .find(|c| c.ends_with(&within))
                .or_else(|| copies.iter().find(|c| c.ends_with(relative)));
            if let Some(root) = found.and_then(|c| strip_suffix(c, Path::new(relative))) {
                packages.packages.entry(name.to_string()).or_insert(root);
            }
        } else if !filename.starts_with("file://")
            && let Some(root) = copies
                .iter()
                .find(|c| c.ends_with(&filename))
                .and_then(|c| strip_suffix(c, Path::new(&filename)))
        {
            base_dir = root;
        }
    }
    Ok(Some(Extracted {
        dir: Arc::new(dir),
        packages,
        base_dir,
    }))
}

/// Every mesh filename of a URDF, visual and collision, as written.
fn mesh_filenames(robot: &urdf_rs::Robot) -> Vec<String> {
    robot
        .links
        .iter()
        .flat_map(|l| {
            l.visual
                .iter()
                .map(|v| &v.geometry)
                .chain(l.collision.iter().map(|c| &c.geometry))
        })
        .filter_map(|g| match g {
            urdf_rs::Geometry::Mesh { filename, .. } => Some(filename.clone()),
            _ => None,
        })
        .collect()
}

/// `path` without the trailing components `suffix`.
fn strip_suffix(path: &Path, suffix: &Path) -> Option<PathBuf> {
    let keep = path
        .components()
        .count()
        .checked_sub(suffix.components().count())?;
    Some(path.components().take(keep).collect())
}

/// An attachment's path made relative, or `None` when it holds anything but plain names
/// (`..`, `.`, a drive prefix): a crafted recording cannot write outside the folder.
fn safe_relative(name: &str) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in Path::new(name).components() {
        match c {
            Component::RootDir => {}
            Component::Normal(part) => out.push(part),
            _ => return None,
        }
    }
    (!out.as_os_str().is_empty()).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attachment_names_never_leave_the_folder() {
        assert_eq!(
            safe_relative("/home/u/pkg/meshes/a.stl"),
            Some(PathBuf::from("home/u/pkg/meshes/a.stl"))
        );
        for bad in [
            "/home/../../etc/passwd",
            "../x.stl",
            "/a/b/../../../c",
            "",
            "/",
        ] {
            assert_eq!(safe_relative(bad), None, "{bad}");
        }
    }

    #[test]
    fn uris_map_onto_their_copies_by_suffix() {
        let urdf = r#"<robot name="r"><link name="a">
            <visual><geometry><mesh filename="package://kit/meshes/v.stl"/></geometry></visual>
            <collision><geometry><mesh filename="parts/c.stl"/></geometry></collision>
        </link></robot>"#;
        let attach = |p: &str| (format!("meshes{p}"), "model/stl".to_string(), b"x".to_vec());
        let e = extract(
            urdf,
            &[
                attach("/ws/src/kit/meshes/v.stl"),
                attach("/robots/r/parts/c.stl"),
            ],
        )
        .unwrap()
        .unwrap();
        assert_eq!(e.packages.packages["kit"], e.dir.path().join("ws/src/kit"));
        assert_eq!(e.base_dir, e.dir.path().join("robots/r"));
        assert!(e.dir.path().join("ws/src/kit/meshes/v.stl").is_file());
    }
}
