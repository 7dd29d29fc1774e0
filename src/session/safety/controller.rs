//! The clearance guard of a session: the scene's table, floor, pedestal and keep-out volumes as
//! the robot stage's obstacles (in the arm's base frame), and the scene's `[safety]` distances.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use rapier3d::math::Vector;
use rapier3d::parry::shape::{Capsule, Cuboid, Cylinder, SharedShape};

use crate::robot::MotionLimitsConfig;
use crate::robot::Obstacle;
use crate::robot::SingularityConfig;
use crate::robot::{ArmController, IkOptions, Pose, Robot, RobotError};
use crate::robot::{Guard, GuardConfig};
use crate::world::{KeepOut, SceneConfig};

/// The session's controller for `robot` in `scene`: IK with `ik`, and, unless the scene's
/// safety is off, the joint margins, acceleration limits, singularity slow-down and the
/// clearance guard of its `[safety]`.
pub fn controller_for(
    robot: &Robot,
    scene: &SceneConfig,
    ik: IkOptions,
) -> Result<ArmController, RobotError> {
    let controller = ArmController::new(robot, ik);
    if !scene.safety.enabled {
        return Ok(controller);
    }
    let (limits, singularity) = limits_for(scene);
    let controller = controller.with_limits(robot, limits, singularity);
    Ok(match guard_for(robot, scene)? {
        Some(guard) => controller.with_guard(guard),
        None => controller,
    })
}

/// The joint limits and the singularity slow-down of the scene's `[safety]`.
pub fn limits_for(scene: &SceneConfig) -> (MotionLimitsConfig, SingularityConfig) {
    let s = &scene.safety;
    let limits = MotionLimitsConfig {
        position_margin: s.joint_margin,
        accel_per_velocity: s.joint_accel,
    };
    let singularity = SingularityConfig {
        slow_below: s.singular_slow,
        hold_below: s.singular_hold,
        fall_rate: s.singular_rate,
    };
    (limits, singularity)
}

/// The guard for `robot` in `scene`, or `None` when the scene's safety is off.
pub fn guard_for(robot: &Robot, scene: &SceneConfig) -> Result<Option<Guard>, RobotError> {
    let s = &scene.safety;
    if !s.enabled {
        return Ok(None);
    }
    let config = GuardConfig {
        margin: s.margin,
        gripper_margin: s.gripper_margin,
        own_margin: s.own_margin,
        slow_zone: s.slow_zone,
        approach_speed: s.approach_speed,
        slide: s.slide,
    };
    Guard::new(robot, obstacles(scene), config).map(Some)
}

fn cuboid(half: [f64; 3]) -> SharedShape {
    let h = |i: usize| half[i] as f32;
    SharedShape::new(Cuboid::new(Vector::new(h(0), h(1), h(2))))
}

/// The table top, the floor (a slab under z = 0), the pedestal under a raised base (as the
/// renderer draws it) and every keep-out, in the base frame.
pub fn obstacles(scene: &SceneConfig) -> Vec<Obstacle> {
    let base_from_world = scene.world_from_base().inverse();
    let at = |p: [f64; 3]| base_from_world * Pose::translation(p[0], p[1], p[2]);
    let t = &scene.table;
    let mut out = vec![
        Obstacle {
            name: "table".into(),
            shape: cuboid(t.size.map(|v| 0.5 * v)),
            base_from_obstacle: at(t.center),
            work_surface: true,
        },
        Obstacle {
            name: "floor".into(),
            shape: cuboid([20.0, 20.0, 0.5]),
            base_from_obstacle: at([0.0, 0.0, -0.5]),
            work_surface: false,
        },
    ];
    if let Some((centre, height)) = scene.pedestal() {
        // parry's cylinders stand along y; the pedestal along z.
        let upright =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let radius = crate::world::PEDESTAL_RADIUS as f32;
        out.push(Obstacle {
            name: "pedestal".into(),
            shape: SharedShape::new(Cylinder::new(0.5 * height as f32, radius)),
            base_from_obstacle: at(centre) * upright,
            work_surface: false,
        });
    }
    for k in &scene.keep_out {
        let name = format!("keep-out '{}'", k.name());
        out.push(match k {
            KeepOut::Box { center, size, .. } => Obstacle {
                name,
                shape: cuboid(size.map(|v| 0.5 * v)),
                base_from_obstacle: at(*center),
                work_surface: false,
            },
            KeepOut::Capsule {
                from, to, radius, ..
            } => {
                let point = |p: &[f64; 3]| {
                    let q = base_from_world * Point3::from(*p);
                    Vector::new(q.x as f32, q.y as f32, q.z as f32)
                };
                Obstacle {
                    name,
                    shape: SharedShape::new(Capsule::new(point(from), point(to), *radius as f32)),
                    base_from_obstacle: Pose::identity(),
                    work_surface: false,
                }
            }
        });
    }
    out
}
