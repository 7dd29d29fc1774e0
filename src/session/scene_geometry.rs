//! The scene as Foxglove primitives: the arm's URDF visuals (boxes, cylinders, spheres), the
//! table and the ball, for the recording's `/scene` topic.

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, SceneEntity, SpherePrimitive, Vector3,
};
use rapier3d_urdf::urdf_rs;

use crate::record::foxglove::pose_to_foxglove;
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

/// One entity per link with visuals (meshes are left out: they would need embedding), plus the
/// table (in `world`) and the ball (in `ball`).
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
                .unwrap_or(crate::render::scene_model::DEFAULT_LINK_COLOR);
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
                urdf_rs::Geometry::Mesh { .. } => {}
            }
        }
        if !(e.cubes.is_empty() && e.cylinders.is_empty() && e.spheres.is_empty()) {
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
            color: color(crate::render::scene_model::TABLE_COLOR),
        }],
        ..Default::default()
    });
    let d = 2.0 * scene.ball.radius;
    out.push(SceneEntity {
        frame_id: "ball".into(),
        id: "ball".into(),
        spheres: vec![SpherePrimitive {
            pose: Some(identity(0.0, 0.0, 0.0)),
            size: Some(Vector3 { x: d, y: d, z: d }),
            color: color(crate::render::scene_model::BALL_COLOR),
        }],
        ..Default::default()
    });
    out
}
