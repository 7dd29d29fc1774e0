//! A robot description from another project, with that project's own collision meshes:
//! Franka's Panda from example-robot-data (`tests/fixtures/foreign/`). The clearance guard
//! measures meshes as their convex hulls; these tests hold the hulls to the STL files read here
//! byte by byte (not by the mesh loader), to the meshes themselves (a hull never reads farther),
//! and run the guard end to end on the arm.

use std::path::{Path, PathBuf};

use glovetwin::robot::Robot;
use glovetwin::robot::{ClearanceModel, MeshProxy, Obstacle, Pair};
use nalgebra::Point3;
use rapier3d::math::Vector;
use rapier3d::parry::shape::{Cuboid, SharedShape};

use crate::common::clearance::{PRESS, demo_with, nearest_to};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/foreign")
}

fn panda() -> Robot {
    Robot::load(None, Some(&fixture().join("panda.toml")), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// A binary STL's vertices (80-byte header, a triangle count, 50 bytes a triangle).
fn stl_vertices(path: &Path) -> Vec<Point3<f64>> {
    let bytes = std::fs::read(path).unwrap();
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(
        bytes.len(),
        84 + 50 * n,
        "{} is not binary STL",
        path.display()
    );
    let f = |at: usize| f64::from(f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()));
    (0..n)
        .flat_map(|t| (0..3).map(move |v| 84 + 50 * t + 12 + 12 * v))
        .map(|at| Point3::new(f(at), f(at + 4), f(at + 8)))
        .collect()
}

/// A slab whose top face is at z = `top` in the base frame.
fn floor(top: f64) -> Obstacle {
    Obstacle {
        name: "floor".into(),
        shape: SharedShape::new(Cuboid::new(Vector::new(10.0, 10.0, 0.5))),
        base_from_obstacle: glovetwin::robot::Pose::translation(0.0, 0.0, top - 0.5),
        work_surface: false,
    }
}

/// Joint values spread over the middle of each range, one pose per `k`.
fn pose(robot: &Robot, k: usize) -> Vec<f64> {
    let arm: Vec<f64> = robot
        .chain
        .limits
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let u = ((k * 7919 + i * 104_729) % 1000) as f64 / 1000.0;
            l.lower + (0.15 + 0.7 * u) * (l.upper - l.lower)
        })
        .collect();
    robot.dof_vector(&arm, &robot.config.gripper.open)
}

#[test]
fn the_hull_of_each_link_sits_as_low_as_its_stl_says() {
    let robot = panda();
    let hulls = ClearanceModel::new(&robot).unwrap();
    assert_eq!(hulls.meshes(), 9, "link0–7 and the hand are meshes");
    let meshes = fixture().join("example-robot-data/robots/panda_description/meshes/collision");
    let top = -1.0;
    let floor = [floor(top)];
    for k in 0..20 {
        let dofs = pose(&robot, k);
        let root_from_link = robot.model().link_poses(&dofs).unwrap();
        let pairs = hulls.pairs(&robot, &dofs, &floor, 5.0).unwrap();
        // link0 is mounted and not checked; the hand also carries boxes for its fingers' pads.
        for i in 1..=7 {
            let link = format!("panda_link{i}");
            let at = robot.model().link_index(&link).unwrap();
            let lowest = stl_vertices(&meshes.join(format!("link{i}.stl")))
                .iter()
                .map(|v| (root_from_link[at] * v).z)
                .fold(f64::INFINITY, f64::min);
            let d: Vec<f64> = pairs
                .iter()
                .filter(|p| matches!(p.pair, Pair::Obstacle { .. }))
                .filter(|p| hulls.names(p.pair, &floor).0 == link)
                .map(|p| p.distance)
                .collect();
            assert_eq!(d.len(), 1, "{link}: {d:?}");
            // Never farther than the truth (but f32 rounding), and near it: the guard's bound
            // along GJK's direction gives up a little.
            let truth = lowest - top;
            assert!(
                d[0] <= truth + 1e-5 && d[0] >= truth - 1e-3,
                "pose {k}, {link}: hull {:.5} m above the floor, the STL's lowest vertex {truth:.5}",
                d[0],
            );
        }
    }
}

#[test]
fn a_hull_never_reads_farther_than_its_mesh() {
    let robot = panda();
    let hulls = ClearanceModel::new(&robot).unwrap();
    let exact = ClearanceModel::with_meshes_as(&robot, MeshProxy::TriMesh).unwrap();
    // A box beside the arm, at the height of its elbow: near some links, far from others.
    let obstacles = [Obstacle {
        name: "box".into(),
        shape: SharedShape::new(Cuboid::new(Vector::new(0.1, 0.1, 0.1))),
        base_from_obstacle: glovetwin::robot::Pose::translation(0.35, 0.2, 0.5),
        work_surface: false,
    }];
    let (mut compared, mut nearer, mut slack) = (0, 0, Vec::new());
    for k in 0..200 {
        let dofs = pose(&robot, k);
        let h = hulls.pairs(&robot, &dofs, &obstacles, 0.3).unwrap();
        let e = exact.pairs(&robot, &dofs, &obstacles, 0.3).unwrap();
        for p in e.iter().filter(|p| matches!(p.pair, Pair::Obstacle { .. })) {
            // Every mesh pair within the cutoff is also one for the hull, and no farther.
            let hull = h.iter().find(|q| q.pair == p.pair).map(|q| q.distance);
            assert!(
                hull.is_some_and(|d| d <= p.distance + 1e-4),
                "pose {k}, {:?}: hull {hull:?}, mesh {:.5}",
                hulls.names(p.pair, &obstacles),
                p.distance
            );
            compared += 1;
            nearer += usize::from(hull.is_some_and(|d| d < p.distance - 1e-4));
            slack.extend(hull.map(|d| p.distance - d));
        }
    }
    slack.sort_by(f64::total_cmp);
    eprintln!(
        "{compared} pairs; the hull nearer by median {:.2} mm, at most {:.2} mm",
        1e3 * slack[slack.len() / 2],
        1e3 * slack[slack.len() - 1]
    );
    // (1e-4: both are f32 GJK runs.) The check can fail only where the two differ: some pairs
    // are measured, and on some the hull reads nearer (a link's concave side).
    assert!(
        compared > 50 && nearer > 0,
        "{compared} pairs, {nearer} nearer"
    );
}

#[test]
fn the_mesh_arm_pressed_into_the_table_keeps_its_margin() {
    let dir = tempfile::tempdir().unwrap();
    let config = fixture().join("panda.toml");
    let config = config.to_str().unwrap();
    let run = |label: &str, scene: &str| {
        let out = demo_with(dir.path(), label, scene, Some(PRESS), &["--config", config]);
        (nearest_to(&out, "table"), out)
    };
    // Measured on the meshes: the guard, working on the hulls, keeps the links' targets 2 cm
    // and the fingers' 5 mm from the table, and the measured arm, its weight compensated as
    // a real arm's controllers do, keeps them too (5.07 mm measured, 2026-12-24).
    let (on, recording) = run("on", "[safety]\nenabled = true\n");
    eprintln!("guard on: {on:?}");
    assert!(
        on.arm_target >= 0.02 - 1e-4 && on.gripper_target >= 0.005 - 1e-4,
        "{on:?}"
    );
    assert!(
        on.arm >= 0.02 - 1e-4 && on.gripper >= 0.005 - 1e-4,
        "{on:?}"
    );
    // The measured joints stay within 1.05x their speed limits through the press (0.998x,
    // 2026-12-24), where the targets run at the limits.
    let rec = glovetwin::record::read(&recording).unwrap();
    let score = glovetwin::analysis::score_recording(&rec).unwrap();
    assert!(
        score
            .joint_speed_ratio_max
            .is_some_and(|r| r > 0.9 && r <= 1.05),
        "{:?}",
        score.joint_speed_ratio_max
    );
    // Without the compensation this arm's heavy hand sags more than 5 mm below its targets
    // and its pads rest on the table top for the whole hold (0 mm, targets 5.1 mm).
    let (sags, _) = run(
        "sags",
        "gravity_compensation = 0.0\n[safety]\nenabled = true\n",
    );
    eprintln!("no compensation: {sags:?}");
    assert!(
        sags.gripper_target >= 0.005 - 1e-4 && sags.gripper < 0.001,
        "{sags:?}"
    );
    // Without the guard the same press drives the fingers' targets into the table.
    let (off, _) = run("off", "[safety]\nenabled = false\n");
    assert!(off.gripper_target < 0.001, "{off:?}");
}
