//! The arm as rapier bodies: the URDF inserted as one multibody (reduced coordinates, like the
//! real arm's joint space) whose joints are driven by position motors, under gravity.
//!
//! rapier3d-urdf builds bodies, colliders and joint frames; it ignores effort and velocity
//! limits and mimic, so those are applied here from the validated model. Multibody joints start
//! at zero, so the home pose is written into the joint coordinates before the first step.

use std::path::Path;

use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot, UrdfRobotHandles};

use super::{SceneConfig, WorldError};
use crate::geometry::to_rapier;
use crate::robot::{JointKind, Pose, Robot, RobotModel};

/// One driven joint of the physical arm.
#[derive(Clone, Debug)]
struct Drive {
    /// Index in the robot model's joints.
    model_joint: usize,
    handle: MultibodyJointHandle,
    axis: JointAxis,
    stiffness: f32,
    damping: f32,
    max_force: f32,
    /// For a mimic joint: the leader's drive, multiplier and offset.
    mimic: Option<(usize, f64, f64)>,
}

/// Handles of the arm's bodies and motors inside a rapier world.
#[derive(Clone, Debug)]
pub struct PhysicalArm {
    drives: Vec<Drive>,
    /// For each model dof: the drive index.
    dof_drive: Vec<Option<usize>>,
    /// `(link name, body)` of every link that has a body.
    pub links: Vec<(String, RigidBodyHandle)>,
    /// Colliders of each finger (the finger joint's child link and everything below it).
    pub finger_colliders: Vec<Vec<ColliderHandle>>,
    /// Every collider of the arm.
    pub colliders: Vec<ColliderHandle>,
    /// Model dof index of each arm joint and each finger joint.
    arm_dofs: Vec<usize>,
    finger_dofs: Vec<usize>,
    ndofs: usize,
}

/// Effort used when a URDF gives none (0): generous, so the joint still moves.
const DEFAULT_EFFORT: f64 = 1.0e3;

impl PhysicalArm {
    /// Inserts `robot` into `world` with its base at `world_from_base`, joints at `home`
    /// (arm) and the gripper open.
    pub fn insert(
        world: &mut PhysicsWorld,
        robot: &Robot,
        world_from_base: &Pose,
        scene: &SceneConfig,
    ) -> Result<Self, WorldError> {
        let model = robot.model();
        let config = &robot.config;
        let world_from_root = world_from_root(robot, world_from_base)?;
        let urdf_robot = urdf_bodies(robot, &world_from_root, scene);
        let link_ids: Vec<usize> = urdf_robot.links.iter().map(|l| l.urdf_link_index).collect();
        let joint_ids: Vec<usize> = urdf_robot
            .joints
            .iter()
            .map(|j| j.urdf_joint_index)
            .collect();
        let handles = urdf_robot.insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );

        let links: Vec<(String, RigidBodyHandle)> = handles
            .links
            .iter()
            .zip(&link_ids)
            .map(|(h, &l)| (model.links[l].name.clone(), h.body))
            .collect();
        let colliders: Vec<ColliderHandle> = handles
            .links
            .iter()
            .flat_map(|l| l.colliders.iter().map(|c| c.handle))
            .collect();

        let (drives, dof_drive) = drives(robot, &handles, &joint_ids)?;
        let arm_dofs = independent_dofs(model, &config.arm_joints)?;
        let finger_dofs = independent_dofs(model, &config.finger_joints)?;
        let finger_colliders = finger_colliders(robot, &handles, &link_ids);

        let arm = Self {
            drives,
            dof_drive,
            links,
            finger_colliders,
            colliders,
            arm_dofs,
            finger_dofs,
            ndofs: model.dofs.len(),
        };
        arm.go_home(world, robot)?;
        arm.couple_mimics(world, model)?;
        Ok(arm)
    }

    /// Sets joints and motor targets to `home` and the gripper open (multibody joints start at 0).
    fn go_home(&self, world: &mut PhysicsWorld, robot: &Robot) -> Result<(), WorldError> {
        let config = &robot.config;
        let mut q = vec![0.0; self.ndofs];
        for (&dof, &v) in self.arm_dofs.iter().zip(&config.home) {
            q[dof] = v;
        }
        for (&dof, &v) in self.finger_dofs.iter().zip(&config.gripper.open) {
            q[dof] = v;
        }
        let values = robot.model().joint_values(&q).map_err(WorldError::Robot)?;
        self.teleport(world, &values);
        self.set_targets(world, &values);
        Ok(())
    }

    /// Writes joint values (one per model joint) straight into the multibody: only for set-up,
    /// before the first step; afterwards the arm moves through its motors only.
    fn teleport(&self, world: &mut PhysicsWorld, values: &[f64]) {
        let mut touched = Vec::new();
        for drive in &self.drives {
            let Some((mb, link_id)) = world.multibody_joints.get_mut(drive.handle) else {
                continue;
            };
            if let Some(link) = mb.link_mut(link_id) {
                let current = link.joint.coords()[coord_index(drive.axis)];
                let delta = values[drive.model_joint] as f32 - current;
                link.joint.apply_displacement(&[delta]);
            }
            if !touched.contains(&drive.handle) {
                touched.push(drive.handle);
            }
        }
        for handle in touched {
            if let Some((mb, _)) = world.multibody_joints.get_mut(handle) {
                mb.forward_kinematics(&world.bodies, true);
                mb.update_rigid_bodies(&mut world.bodies, true);
            }
        }
    }

    /// Sets motor position targets, one value per model joint (mimic joints included).
    fn set_targets(&self, world: &mut PhysicsWorld, values: &[f64]) {
        for drive in &self.drives {
            let Some((mb, link_id)) = world.multibody_joints.get_mut(drive.handle) else {
                continue;
            };
            if let Some(link) = mb.link_mut(link_id) {
                link.joint
                    .data
                    .set_motor_model(drive.axis, MotorModel::AccelerationBased)
                    .set_motor_position(
                        drive.axis,
                        values[drive.model_joint] as f32,
                        drive.stiffness,
                        drive.damping,
                    )
                    .set_motor_max_force(drive.axis, drive.max_force);
            }
        }
    }

    /// Drives the arm joints (config order) and fingers (config order) to these targets;
    /// mimic joints follow their leaders.
    pub fn command(&self, world: &mut PhysicsWorld, robot: &Robot, arm: &[f64], fingers: &[f64]) {
        let mut q = self.dof_values(world);
        for (&dof, &v) in self.arm_dofs.iter().zip(arm) {
            q[dof] = v;
        }
        for (&dof, &v) in self.finger_dofs.iter().zip(fingers) {
            q[dof] = v;
        }
        // Joints that are neither arm nor finger hold where they are.
        if let Ok(values) = robot.model().joint_values(&q) {
            self.set_targets(world, &values);
        }
    }

    /// Joint position and velocity of every model dof.
    fn dof_state(&self, world: &PhysicsWorld) -> (Vec<f64>, Vec<f64>) {
        let mut q = vec![0.0; self.ndofs];
        let mut qd = vec![0.0; self.ndofs];
        for (dof, drive) in self.dof_drive.iter().enumerate() {
            let Some(drive) = drive.map(|d| &self.drives[d]) else {
                continue;
            };
            if let Some((position, rate)) = coordinate_and_rate(world, drive) {
                q[dof] = position;
                qd[dof] = rate;
            }
        }
        (q, qd)
    }

    fn dof_values(&self, world: &PhysicsWorld) -> Vec<f64> {
        self.dof_state(world).0
    }

    /// Arm joint positions and velocities (config order).
    pub fn arm_state(&self, world: &PhysicsWorld) -> (Vec<f64>, Vec<f64>) {
        let (q, qd) = self.dof_state(world);
        (
            self.arm_dofs.iter().map(|&d| q[d]).collect(),
            self.arm_dofs.iter().map(|&d| qd[d]).collect(),
        )
    }

    /// Each multibody's per-dof inverse inertia (with the other dofs free): rapier assembles
    /// and inverts the mass matrix for it, so callers refresh it only now and then.
    pub fn inverse_inertia(
        &self,
        world: &mut PhysicsWorld,
    ) -> Vec<(MultibodyJointHandle, Vec<f32>)> {
        let mut out: Vec<(MultibodyJointHandle, Vec<f32>)> = Vec::new();
        for drive in &self.drives {
            if out.iter().any(|(h, _)| *h == drive.handle) {
                continue;
            }
            if let Some((mb, _)) = world.multibody_joints.get_mut(drive.handle) {
                let values = mb
                    .dof_inverse_inertia(&world.bodies)
                    .iter()
                    .copied()
                    .collect();
                out.push((drive.handle, values));
            }
        }
        out
    }

    /// Motor efforts of the arm and finger joints (config order; N·m or N), estimated from the
    /// motor law and the joint-space inertia: rapier does not report the impulses of a
    /// multibody's internal motor constraints, so this is `clamp(I·(k·(q* − q) − d·q̇), ±max)`
    /// with `I` the inertia the joint sees with the others free (from `inverse_inertia`).
    pub fn efforts(
        &self,
        world: &PhysicsWorld,
        inverse_inertia: &[(MultibodyJointHandle, Vec<f32>)],
    ) -> Vec<f64> {
        let (q, qd) = self.dof_state(world);
        self.arm_dofs
            .iter()
            .chain(&self.finger_dofs)
            .map(|&dof| {
                let Some(drive) = self.dof_drive[dof].map(|d| &self.drives[d]) else {
                    return 0.0;
                };
                let Some((_, inv)) = inverse_inertia.iter().find(|(h, _)| *h == drive.handle)
                else {
                    return 0.0;
                };
                let Some((mb, link_id)) = world.multibody_joints.get(drive.handle) else {
                    return 0.0;
                };
                let Some(link) = mb.link(link_id) else {
                    return 0.0;
                };
                let Some(motor) = link.joint.data.motor(drive.axis) else {
                    return 0.0;
                };
                let Some(&inv) = inv.get(link.assembly_id()).filter(|v| **v > 0.0) else {
                    return 0.0;
                };
                let accel = motor.stiffness as f64 * (motor.target_pos as f64 - q[dof])
                    - motor.damping as f64 * qd[dof];
                let max = motor.max_force as f64;
                (accel / inv as f64).clamp(-max, max)
            })
            .collect()
    }

    /// Couples every mimic joint to its leader inside the multibody: rapier's holonomic DoF
    /// coupling, `follower = multiplier · leader + offset`, solved as an equality constraint
    /// with the contacts. It works both ways, as a linkage does: what presses on a follower
    /// (a mimic finger on the ball, an xArm-like four-bar's knuckles and fingers) is carried
    /// back to the leader's motor, and the follower has no motor of its own.
    ///
    /// Measured before, with a stiff follower motor aimed at the leader's measured position
    /// every step (one way): an xArm-like four-bar's light finger links sat 41–54 mrad off
    /// their rule under the grip (an acceleration-based motor on 2·10⁻⁵ kg·m² of inertia is
    /// weak), the follower side squeezed with 10× the leader's effort, and the ball slipped
    /// 28–47 mm.
    fn couple_mimics(
        &self,
        world: &mut PhysicsWorld,
        model: &RobotModel,
    ) -> Result<(), WorldError> {
        for drive in &self.drives {
            let Some((leader, multiplier, offset)) = drive.mimic else {
                continue;
            };
            let lead = &self.drives[leader];
            let pair = world
                .multibody_joints
                .get(lead.handle)
                .zip(world.multibody_joints.get(drive.handle));
            let Some(((_, link1), (_, link2))) =
                pair.filter(|((a, _), (b, _))| std::ptr::eq(*a, *b))
            else {
                return Err(WorldError::MimicApart {
                    joint: model.joints[drive.model_joint].name.clone(),
                    leader: model.joints[lead.model_joint].name.clone(),
                });
            };
            if let Some((mb, _)) = world.multibody_joints.get_mut(drive.handle) {
                mb.add_dof_coupling(MultibodyDofCoupling {
                    link1,
                    dof1: 0,
                    axis1: coord_index(lead.axis),
                    link2,
                    dof2: 0,
                    axis2: coord_index(drive.axis),
                    coeff: multiplier as Real,
                    offset: offset as Real,
                });
            }
        }
        Ok(())
    }

    /// The largest distance of a mimic joint from `multiplier · leader + offset` (m or rad;
    /// 0 without mimic joints).
    pub fn mimic_error(&self, world: &PhysicsWorld) -> f64 {
        self.drives
            .iter()
            .filter_map(|drive| {
                let (leader, multiplier, offset) = drive.mimic?;
                let q = coordinate(world, drive)?;
                let q_leader = coordinate(world, &self.drives[leader])?;
                Some((q - (multiplier * q_leader + offset)).abs())
            })
            .fold(0.0, f64::max)
    }

    /// Finger joint positions (config order).
    pub fn finger_positions(&self, world: &PhysicsWorld) -> Vec<f64> {
        let q = self.dof_values(world);
        self.finger_dofs.iter().map(|&d| q[d]).collect()
    }
}

/// Where a drive's joint is now.
fn coordinate(world: &PhysicsWorld, drive: &Drive) -> Option<f64> {
    coordinate_and_rate(world, drive).map(|(q, _)| q)
}

/// Where a drive's joint is now, and how fast it moves.
fn coordinate_and_rate(world: &PhysicsWorld, drive: &Drive) -> Option<(f64, f64)> {
    let (mb, link_id) = world.multibody_joints.get(drive.handle)?;
    let link = mb.link(link_id)?;
    let q = link.joint.coords()[coord_index(drive.axis)] as f64;
    let qd = mb.joint_velocity(link).get(0).copied().unwrap_or(0.0) as f64;
    Some((q, qd))
}

/// The generalized coordinate of a one-dof joint along `axis`.
fn coord_index(axis: JointAxis) -> usize {
    match axis {
        JointAxis::LinX => 0,
        JointAxis::LinY => 1,
        JointAxis::LinZ => 2,
        JointAxis::AngX => 3,
        JointAxis::AngY => 4,
        JointAxis::AngZ => 5,
    }
}

/// Where the URDF root goes for the base link to be at `world_from_base` (base fixed to root).
fn world_from_root(robot: &Robot, world_from_base: &Pose) -> Result<Pose, WorldError> {
    let model = robot.model();
    let config = &robot.config;
    let base = model
        .link_index(&config.base_link)
        .ok_or_else(|| WorldError::NoBaseLink {
            link: config.base_link.clone(),
        })?;
    let above_base = model.chain_joints(model.root, base).unwrap_or_default();
    if above_base
        .iter()
        .any(|&j| model.joints[j].kind.is_movable())
    {
        return Err(WorldError::BaseBelowJoints {
            link: config.base_link.clone(),
        });
    }
    let zeros = vec![0.0; model.dofs.len()];
    let poses = model.link_poses(&zeros).map_err(WorldError::Robot)?;
    let world_from_root = world_from_base * poses[base].inverse();
    Ok(world_from_root)
}

/// rapier3d-urdf's bodies for the robot: root fixed at `world_from_root`, arm contact settings.
fn urdf_bodies(robot: &Robot, world_from_root: &Pose, scene: &SceneConfig) -> UrdfRobot {
    let options = UrdfLoaderOptions {
        make_roots_fixed: true,
        shift: to_rapier(world_from_root),
        // The joint controllers' gravity compensation, as the links' weight taken off.
        rigid_body_blueprint: RigidBodyBuilder::dynamic()
            .can_sleep(false)
            .gravity_scale((1.0 - scene.gravity_compensation) as f32),
        // Rubber-like pads and links; no bounce off the arm.
        collider_blueprint: ColliderBuilder::default()
            .density(0.0)
            .friction(scene.arm_friction as f32)
            .friction_combine_rule(scene.friction_rule())
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Min),
        ..UrdfLoaderOptions::default()
    };
    // Mesh paths are absolute after validation, so the mesh directory is unused.
    UrdfRobot::from_robot(&robot.urdf.description, options, Path::new(""))
}

/// A motor per movable joint (its role's gains, its URDF effort) and each model dof's drive.
fn drives(
    robot: &Robot,
    handles: &UrdfRobotHandles<Option<MultibodyJointHandle>>,
    joint_ids: &[usize],
) -> Result<(Vec<Drive>, Vec<Option<usize>>), WorldError> {
    let model = robot.model();
    let config = &robot.config;
    let motors = &config.motors;
    let finger_names: Vec<&str> = config.finger_joints.iter().map(String::as_str).collect();
    let mut drives = Vec::new();
    let mut dof_drive = vec![None; model.dofs.len()];
    for (h, &j) in handles.joints.iter().zip(joint_ids) {
        let joint = &model.joints[j];
        if !joint.kind.is_movable() {
            continue;
        }
        let Some(handle) = h.joint else {
            return Err(WorldError::NotMultibody {
                joint: joint.name.clone(),
            });
        };
        // A mimic follows its leader's role (a mimic finger is a finger).
        let leader = joint.mimic.map(|m| m.leader).unwrap_or(j);
        let is_finger = finger_names.contains(&model.joints[leader].name.as_str());
        let (stiffness, damping) = if is_finger {
            (motors.finger_stiffness, motors.finger_damping)
        } else {
            (motors.arm_stiffness, motors.arm_damping)
        };
        let effort = if joint.limits.effort > 0.0 {
            joint.limits.effort
        } else {
            DEFAULT_EFFORT
        };
        let axis = match joint.kind {
            JointKind::Prismatic => JointAxis::LinX,
            _ => JointAxis::AngX,
        };
        if let Some(dof) = joint.dof {
            dof_drive[dof] = Some(drives.len());
        }
        // A mimic joint has no motor: the coupling moves it (see `couple_mimics`).
        let (stiffness, damping, effort) = if joint.mimic.is_some() {
            (0.0, 0.0, 0.0)
        } else {
            (stiffness as f32, damping as f32, effort)
        };
        drives.push(Drive {
            model_joint: j,
            handle,
            axis,
            stiffness,
            damping,
            max_force: effort as f32,
            mimic: None,
        });
    }
    // Each mimic's leader drive, now that every drive exists.
    for k in 0..drives.len() {
        if let Some(m) = model.joints[drives[k].model_joint].mimic {
            let leader = drives.iter().position(|d| d.model_joint == m.leader);
            drives[k].mimic = leader.map(|l| (l, m.multiplier, m.offset));
        }
    }
    Ok((drives, dof_drive))
}

/// The model dof of each named joint, which must be an independent (movable, not mimic) joint.
fn independent_dofs(model: &RobotModel, names: &[String]) -> Result<Vec<usize>, WorldError> {
    let dof_of = |name: &str| -> Result<usize, WorldError> {
        model
            .joint_index(name)
            .and_then(|j| model.joints[j].dof)
            .ok_or_else(|| WorldError::NotIndependent {
                joint: name.to_string(),
            })
    };
    names
        .iter()
        .map(|n| dof_of(n))
        .collect::<Result<Vec<_>, _>>()
}

/// For each finger joint, the colliders of its subtree: what touches an object when it grips.
fn finger_colliders(
    robot: &Robot,
    handles: &UrdfRobotHandles<Option<MultibodyJointHandle>>,
    link_ids: &[usize],
) -> Vec<Vec<ColliderHandle>> {
    let model = robot.model();
    // Fingers: the colliders of each finger joint's subtree.
    robot
        .config
        .finger_joints
        .iter()
        .map(|name| {
            let j = model.joint_index(name).unwrap_or_default();
            let subtree = model.subtree(model.joints[j].child_link);
            handles
                .links
                .iter()
                .zip(link_ids)
                .filter(|(_, l)| subtree.contains(l))
                .flat_map(|(h, _)| h.colliders.iter().map(|c| c.handle))
                .collect()
        })
        .collect()
}
