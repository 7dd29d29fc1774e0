//! A recording's own copy of its robot: the URDF and the mesh files attached to it, used when
//! the original files are gone (moved, deleted, another machine).
//!
//! Meshes are attached under names relative to the robot, never a path of the recording
//! machine (`attachment_name`): `package://NAME/REL` as `meshes/NAME/REL`; a path relative
//! to the URDF as `meshes/` + the path, below one `_` folder for each `..` that the deepest
//! relative mesh climbs that this one does not; an absolute path as `meshes/` + its file name.
//! (Recordings made before named meshes `meshes` + the absolute path they resolved to; they
//! read the same way.) To use them, they are extracted into a temporary folder kept alive with
//! the loaded URDF, and each mesh URI of the URDF is pointed at its copy by path suffix:
//! `package://NAME/REL` at the copy ending in `NAME/REL` (or `REL`), a relative `REL` at the
//! one ending in `REL` with its leading `..` taken off, the URDF's folder then as many `_`
//! folders below the copy's root as it climbed. An attachment name that would leave the folder
//! (`..`, a root, a prefix) is never written.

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
pub struct ExtractedMeshes {
    /// The folder; the URDF's mesh paths point into it, so it lives as long as the URDF.
    pub dir: Arc<tempfile::TempDir>,
    /// `package://` names mapped to their copies.
    pub packages: PackagePaths,
    /// The folder relative mesh paths resolve against.
    pub base_dir: PathBuf,
}

/// Extracts the `meshes…` attachments and maps `urdf_text`'s mesh URIs onto them; `None` when
/// there is nothing to extract or the URDF does not parse.
pub fn extract_meshes(
    urdf_text: &str,
    attachments: &[(String, String, Vec<u8>)],
) -> std::io::Result<Option<ExtractedMeshes>> {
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
        } else if !filename.starts_with("file://") && !Path::new(&filename).has_root() {
            let (ups, relative) = climb(&filename);
            if let Some(root) = copies
                .iter()
                .find(|c| c.ends_with(&relative))
                .and_then(|c| strip_suffix(c, &relative))
            {
                // `..` resolves against folders that exist: the URDF's stand-in is made.
                base_dir = (0..ups).fold(root, |dir, _| dir.join(UP));
                std::fs::create_dir_all(&base_dir)?;
            }
        }
    }
    Ok(Some(ExtractedMeshes {
        dir: Arc::new(dir),
        packages,
        base_dir,
    }))
}

/// The folder that stands for each level a relative mesh path climbs with `..`.
const UP: &str = "_";

/// How many levels a relative mesh path climbs (its `..`s), and the rest of it with them (and
/// any `.`) taken off.
fn climb(filename: &str) -> (usize, PathBuf) {
    let mut ups = 0;
    let mut rest = PathBuf::new();
    for c in Path::new(filename).components() {
        match c {
            Component::ParentDir if rest.as_os_str().is_empty() => ups += 1,
            Component::Normal(part) => rest.push(part),
            _ => {}
        }
    }
    (ups, rest)
}

/// The attachment names of a URDF's meshes, one per mesh of [`mesh_filenames`] (`written`: the
/// filenames as the URDF's text writes them), relative to the robot: see the module doc.
pub(crate) fn attachment_names(written: &[String]) -> Vec<String> {
    let relative = |f: &String| !f.contains("://") && !Path::new(f).has_root();
    let deepest = written
        .iter()
        .filter(|f| relative(f))
        .map(|f| climb(f).0)
        .max()
        .unwrap_or(0);
    written
        .iter()
        .map(|f| attachment_name(f, deepest))
        .collect()
}

/// One mesh's attachment name: `written` as the URDF writes it, `deepest` the most `..` any
/// relative mesh of the URDF climbs.
pub(crate) fn attachment_name(written: &str, deepest: usize) -> String {
    let plain = |p: &Path| -> PathBuf {
        p.components()
            .filter_map(|c| match c {
                Component::Normal(part) => Some(part),
                _ => None,
            })
            .collect()
    };
    let name = if let Some(rest) = written.strip_prefix("package://") {
        plain(Path::new(rest))
    } else if written.contains("://") || Path::new(written).has_root() {
        // A path of the recording machine: only its file name travels.
        Path::new(written.rsplit('/').next().unwrap_or(written)).to_path_buf()
    } else {
        let (ups, rest) = climb(written);
        (ups..deepest)
            .fold(PathBuf::new(), |p, _| p.join(UP))
            .join(rest)
    };
    let name = name.to_string_lossy().replace('\\', "/");
    format!("meshes/{name}")
}

/// Every mesh filename of a URDF, visual and collision, as written.
pub(crate) fn mesh_filenames(robot: &urdf_rs::Robot) -> Vec<String> {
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
        let e = extract_meshes(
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

    /// A URDF with a package mesh, a mesh beside it, one a level up and an absolute one.
    const FOUR_MESHES: &str = r#"<robot name="r"><link name="a">
        <visual><geometry><mesh filename="package://kit/meshes/v.stl"/></geometry></visual>
        <visual><geometry><mesh filename="./parts/c.stl"/></geometry></visual>
        <collision><geometry><mesh filename="../meshes/up.stl"/></geometry></collision>
        <collision><geometry><mesh filename="/home/someone/venv/abs.stl"/></geometry></collision>
    </link></robot>"#;

    #[test]
    fn attachment_names_are_relative_to_the_robot() {
        let robot = urdf_rs::read_from_string(FOUR_MESHES).unwrap();
        let names = attachment_names(&mesh_filenames(&robot));
        assert_eq!(
            names,
            [
                "meshes/kit/meshes/v.stl",
                "meshes/_/parts/c.stl",
                "meshes/meshes/up.stl",
                "meshes/abs.stl"
            ]
        );
        assert!(
            names
                .iter()
                .all(|n| !n.contains("home") && !n.contains(".."))
        );
    }

    #[test]
    fn relative_names_resolve_back_with_their_climb() {
        let robot = urdf_rs::read_from_string(FOUR_MESHES).unwrap();
        let attachments: Vec<_> = attachment_names(&mesh_filenames(&robot))
            .into_iter()
            .map(|n| (n, "model/stl".to_string(), b"x".to_vec()))
            .collect();
        let e = extract_meshes(FOUR_MESHES, &attachments).unwrap().unwrap();
        assert_eq!(e.packages.packages["kit"], e.dir.path().join("kit"));
        // The URDF's folder stands one `_` below the root; both relative meshes resolve.
        assert_eq!(e.base_dir, e.dir.path().join("_"));
        assert!(e.base_dir.join("./parts/c.stl").is_file());
        assert!(e.base_dir.join("../meshes/up.stl").is_file());
    }

    #[test]
    fn recordings_named_by_absolute_paths_still_resolve_a_climbing_mesh() {
        // Before: `meshes` + the absolute path each mesh resolved to.
        let urdf = r#"<robot name="r"><link name="a">
            <visual><geometry><mesh filename="../meshes/up.stl"/></geometry></visual>
        </link></robot>"#;
        let old = (
            "meshes/home/u/robot/meshes/up.stl".to_string(),
            String::new(),
            b"x".to_vec(),
        );
        let e = extract_meshes(urdf, &[old]).unwrap().unwrap();
        assert_eq!(e.base_dir, e.dir.path().join("home/u/robot/_"));
        assert!(e.base_dir.join("../meshes/up.stl").is_file());
    }
}
