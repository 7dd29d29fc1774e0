//! The clearance model against geometry measured independently: floors under the shapes'
//! lowest points, the cutoff, own pairs at home and folded.

use super::*;
use rapier3d::math::Vector;
use rapier3d::parry::shape::Cuboid;
use rapier3d_urdf::urdf_rs::Geometry;

fn floor(top: f64) -> Obstacle {
    // A slab 20 m wide whose top face is at z = `top` in the base frame.
    Obstacle {
        name: "floor".into(),
        shape: SharedShape::new(Cuboid::new(Vector::new(10.0, 10.0, 0.5))),
        base_from_obstacle: Pose::translation(0.0, 0.0, top - 0.5),
        work_surface: false,
    }
}

/// The lowest z of a URDF collision geometry placed at `base_from_shape`, worked out from
/// the URDF's numbers (not from parry): a box's lowest corner, a cylinder's lowest rim point.
fn lowest_z(geometry: &Geometry, base_from_shape: &Pose) -> f64 {
    let z = base_from_shape.translation.vector.z;
    let r = base_from_shape.rotation.to_rotation_matrix();
    let row = r.matrix().row(2);
    match geometry {
        Geometry::Box { size } => z - (0..3).map(|i| row[i].abs() * 0.5 * size.0[i]).sum::<f64>(),
        Geometry::Cylinder { radius, length } => {
            let axis_z = row[2];
            z - axis_z.abs() * 0.5 * length - radius * (1.0 - axis_z * axis_z).max(0.0).sqrt()
        }
        Geometry::Sphere { radius } => z - radius,
        other => panic!("no analytic lowest point for {other:?}"),
    }
}

fn random_dofs(robot: &Robot, seed: u64) -> Vec<f64> {
    let model = robot.model();
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let arm: Vec<f64> = robot
        .config
        .arm_joints
        .iter()
        .map(|name| {
            let l = model.joints[model.joint_index(name).unwrap()].limits;
            let (lo, hi) = if l.is_bounded() {
                (l.lower, l.upper)
            } else {
                (-3.0, 3.0)
            };
            lo + (hi - lo) * next()
        })
        .collect();
    robot.dof_vector(&arm, &robot.config.gripper.open)
}

#[test]
fn the_distance_to_a_floor_is_the_lowest_point_of_the_shapes() {
    let robot = Robot::default_arm().unwrap();
    let clearance = ClearanceModel::new(&robot).unwrap();
    let model = robot.model();
    let root_from_base = model
        .link_pose(&robot.config.base_link, &random_dofs(&robot, 0))
        .unwrap();
    let mut checked = 0;
    for seed in 0..200 {
        let dofs = random_dofs(&robot, seed);
        let root_from_link = model.link_poses(&dofs).unwrap();
        let mut lowest = f64::INFINITY;
        for link in &robot.urdf.description.links {
            let i = model.link_index(&link.name).unwrap();
            if clearance.mounted[i] {
                continue; // the mounted base is not checked against obstacles
            }
            for c in &link.collision {
                let link_from_shape = crate::robot::OriginConfig {
                    xyz: c.origin.xyz.0,
                    rpy: c.origin.rpy.0,
                }
                .pose();
                let base_from_shape =
                    root_from_base.inverse() * root_from_link[i] * link_from_shape;
                lowest = lowest.min(lowest_z(&c.geometry, &base_from_shape));
            }
        }
        let top = -0.3;
        if lowest <= top + 0.01 {
            continue; // the arm reaches into the slab: no distance to compare
        }
        let c = clearance.query(&robot, &dofs, &[floor(top)], 10.0).unwrap();
        let nearest = [c.arm, c.gripper]
            .into_iter()
            .flatten()
            .map(|n| n.distance)
            .fold(f64::INFINITY, f64::min);
        assert!(
            (nearest - (lowest - top)).abs() < 2e-4,
            "seed {seed}: parry {nearest:.5} m, the URDF's lowest point {:.5} m above the floor",
            lowest - top
        );
        checked += 1;
    }
    assert!(checked > 50, "only {checked} poses clear of the floor");
}

#[test]
fn beyond_the_cutoff_nothing_is_reported_and_the_gripper_counts_apart() {
    let robot = Robot::default_arm().unwrap();
    let clearance = ClearanceModel::new(&robot).unwrap();
    let home = robot.dof_vector(&robot.config.home, &robot.config.gripper.open);
    let far = clearance.query(&robot, &home, &[floor(-5.0)], 0.5).unwrap();
    assert_eq!((far.arm, far.gripper), (None, None));
    // A box just below the tool point: the gripper is nearer to it than the arm.
    let base_from_tool = robot.chain.forward(&robot.config.home);
    let below = Obstacle {
        name: "block".into(),
        shape: SharedShape::new(Cuboid::new(Vector::new(0.05, 0.05, 0.05))),
        base_from_obstacle: Pose::translation(0.0, 0.0, -0.12) * base_from_tool,
        work_surface: false,
    };
    let c = clearance.query(&robot, &home, &[below], 1.0).unwrap();
    let (arm, gripper) = (c.arm.unwrap(), c.gripper.unwrap());
    assert!(gripper.distance < arm.distance, "{gripper:?} vs {arm:?}");
    assert_eq!(gripper.other, "block");
}

#[test]
fn own_links_are_clear_at_home_and_near_when_folded() {
    for name in ["assist6", "panda7", "xarm6", "iiwa7"] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(name);
        let urdf = dir.join(format!("{name}.urdf"));
        let robot = Robot::load(Some(&urdf), None, &[]).unwrap();
        let clearance = ClearanceModel::new(&robot).unwrap();
        let (shapes, pairs) = clearance.counts();
        assert!(
            shapes >= 8 && pairs > 0,
            "{name}: {shapes} shapes, {pairs} own pairs"
        );
        let home = robot.dof_vector(&robot.config.home, &robot.config.gripper.open);
        let at_home = clearance.query(&robot, &home, &[], 1.0).unwrap().own;
        assert!(
            at_home.as_ref().is_none_or(|n| n.distance > 0.0),
            "{name}: {at_home:?}"
        );
        // Somewhere over random poses the arm folds into itself (within 1 cm).
        let touching = (0..1000).any(|seed| {
            let c = clearance
                .query(&robot, &random_dofs(&robot, seed), &[], 0.1)
                .unwrap();
            c.own.is_some_and(|n| n.distance < 0.01)
        });
        assert!(touching, "{name}: no random pose folds the arm into itself");
    }
}

#[test]
fn own_pairs_are_three_movable_joints_apart() {
    let robot = Robot::default_arm().unwrap();
    let clearance = ClearanceModel::new(&robot).unwrap();
    let model = robot.model();
    let link = |n: &str| model.link_index(n).unwrap();
    // assist6: base_link -(pan)- shoulder -(lift)- upper arm -(elbow)- forearm.
    let names: Vec<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
    assert!(names.len() > 4, "{names:?}");
    for &(a, b) in &clearance.own_pairs {
        let (la, lb) = (clearance.shapes[a].link, clearance.shapes[b].link);
        assert!(movable_joints_between(model, la, lb) >= MIN_JOINTS_APART);
    }
    let tool = link(&robot.config.tool_link);
    assert_eq!(movable_joints_between(model, tool, tool), 0);
    let root = model.root;
    assert_eq!(
        movable_joints_between(model, root, tool),
        robot.config.arm_joints.len()
    );
}
