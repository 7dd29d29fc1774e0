//! The scene as Foxglove primitives: the arm's URDF visuals (boxes, cylinders, spheres, and
//! meshes as indexed triangle lists), the table and the ball, for the recording's `/scene`
//! topic.
//!
//! Meshes go in as `TriangleListPrimitive`s, their vertices and indices embedded: Foxglove reads
//! no MCAP attachment, so a mesh the recording only attaches is never drawn (a Panda's 11
//! links, an xArm's 14 were missing). Indexed, a mesh costs 24 bytes per vertex and 12 per
//! triangle once per recording, since `/scene` is written once.

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, Point3, SceneEntity, SpherePrimitive,
    TriangleListPrimitive, Vector3,
};
use rapier3d_urdf::urdf_rs;

use crate::record::pose_to_foxglove;
use crate::robot::{OriginConfig, Pose, Robot};
use crate::world::SceneConfig;

fn pose(origin: &urdf_rs::Pose) -> foxglove::messages::Pose {
    pose_to_foxglove(
        &OriginConfig {
            xyz: origin.xyz.0,
            rpy: origin.rpy.0,
        }
        .pose(),
    )
}

fn color(rgba: [f64; 4]) -> Option<Color> {
    Some(Color {
        r: rgba[0],
        g: rgba[1],
        b: rgba[2],
        a: rgba[3],
    })
}

/// One entity per link with visuals, plus the table (in `world`) and the ball (in `ball`).
pub fn entities(robot: &Robot, scene: &SceneConfig) -> Vec<SceneEntity> {
    let description = &robot.urdf.description;
    let mut out = Vec::new();
    for link in &description.links {
        let mut e = SceneEntity {
            frame_id: link.name.clone(),
            id: format!("link/{}", link.name),
            ..Default::default()
        };
        for v in &link.visual {
            let rgba = robot
                .urdf
                .visual_color(v)
                .unwrap_or(crate::render::DEFAULT_LINK_COLOR);
            let p = Some(pose(&v.origin));
            match &v.geometry {
                urdf_rs::Geometry::Box { size } => e.cubes.push(CubePrimitive {
                    pose: p,
                    size: Some(Vector3 {
                        x: size.0[0],
                        y: size.0[1],
                        z: size.0[2],
                    }),
                    color: color(rgba),
                }),
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => {
                    e.cylinders.push(CylinderPrimitive {
                        pose: p,
                        size: Some(Vector3 {
                            x: 2.0 * radius,
                            y: 2.0 * radius,
                            z: *length,
                        }),
                        bottom_scale: 1.0,
                        top_scale: 1.0,
                        color: color(rgba),
                    })
                }
                urdf_rs::Geometry::Sphere { radius } => e.spheres.push(SpherePrimitive {
                    pose: p,
                    size: Some(Vector3 {
                        x: 2.0 * radius,
                        y: 2.0 * radius,
                        z: 2.0 * radius,
                    }),
                    color: color(rgba),
                }),
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.map_or([1.0; 3], |s| s.0);
                    match triangles(filename, scale) {
                        Some((points, indices)) => e.triangles.push(TriangleListPrimitive {
                            pose: p,
                            points,
                            color: color(rgba),
                            colors: Vec::new(),
                            indices,
                        }),
                        None => tracing::warn!("mesh {filename} left out of /scene: unreadable"),
                    }
                }
            }
        }
        let drawn = e.cubes.len() + e.cylinders.len() + e.spheres.len() + e.triangles.len();
        if drawn > 0 {
            out.push(e);
        }
    }
    let t = &scene.table;
    let identity = |x: f64, y: f64, z: f64| pose_to_foxglove(&Pose::translation(x, y, z));
    out.push(SceneEntity {
        frame_id: "world".into(),
        id: "table".into(),
        cubes: vec![CubePrimitive {
            pose: Some(identity(t.center[0], t.center[1], t.center[2])),
            size: Some(Vector3 {
                x: t.size[0],
                y: t.size[1],
                z: t.size[2],
            }),
            color: color(crate::render::TABLE_COLOR),
        }],
        ..Default::default()
    });
    let d = 2.0 * scene.ball.radius;
    let ball = |frame: String, rgba| SceneEntity {
        id: frame.clone(),
        frame_id: frame,
        spheres: vec![SpherePrimitive {
            pose: Some(identity(0.0, 0.0, 0.0)),
            size: Some(Vector3 { x: d, y: d, z: d }),
            color: color(rgba),
        }],
        ..Default::default()
    };
    out.push(ball("ball".into(), crate::render::BALL_COLOR));
    for i in 0..scene.other_balls.len() {
        out.push(ball(
            crate::record::other_ball_frame(i),
            crate::render::OTHER_BALL_COLOR,
        ));
    }
    out
}

/// A mesh file's parts as one indexed triangle list, scaled, in the visual's frame; `None`
/// when it cannot be read (the URDF loader already checked it, so only if it changed since).
fn triangles(filename: &str, scale: [f64; 3]) -> Option<(Vec<Point3>, Vec<u32>)> {
    let scene = rapier3d_meshloader::mesh_loader::Loader::default()
        .load(filename)
        .ok()?;
    let (mut points, mut indices) = (Vec::new(), Vec::new());
    for part in &scene.meshes {
        let base = u32::try_from(points.len()).ok()?;
        points.extend(part.vertices.iter().map(|v| Point3 {
            x: f64::from(v[0]) * scale[0],
            y: f64::from(v[1]) * scale[1],
            z: f64::from(v[2]) * scale[2],
        }));
        for f in &part.faces {
            indices.extend(f.iter().map(|&i| base + i));
        }
    }
    (!indices.is_empty()).then_some((points, indices))
}
