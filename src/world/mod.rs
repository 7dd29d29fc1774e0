//! The physics stage: a rapier3d world with the arm on its mount, a table and a graspable
//! ball, stepped at a fixed rate, and grasp detection on top; where the ball may be put
//! ([`random_ball_place`]: random places within the arm's reach, which [`reachable_placement`] probes by running
//! the scenario's IK at candidate places).
//!
//! What keeps a pinched ball still is tuned in [`SceneConfig`] (docs/architecture.md, "How it
//! works", has the measurements): a length unit of the ball's scale, stiff contacts, PGS
//! iterations rather than substeps, CCD on the ball, high-friction pads without restitution,
//! finger motors capped at the URDF effort so they squeeze with a bounded force, and every
//! contact pair combining its two surfaces' coefficients by one rule (`friction_combine`, the
//! lower of the two by default) so that the scene's coefficients are the pairs'.

mod arm;
mod error;
mod grasp;
mod keep_out;
mod placement;
mod rolling;
mod scene;
mod workspace;

pub use crate::geometry::{from_rapier, to_rapier};
pub use arm::PhysicalArm;
pub use error::{SceneProblem, WorldError};
pub use grasp::{
    GraspCriteria, GraspEvent, GraspEventKind, GraspMonitor, GraspObservation, GraspSummary,
};
pub use keep_out::{
    KeepOut, MAX_KEEP_OUTS, MAX_SAFETY_DISTANCE, SINGULAR_HOLD, SINGULAR_SLOW, SafetyConfig,
};
pub use placement::{
    CARRY_BACK, OTHER_BALL_SPACING, balls_beside, corners, is_valid_place, placement_for,
    random_ball_place,
};
pub use scene::{
    BallConfig, FrictionCombine, MAX_OTHER_BALLS, PEDESTAL_RADIUS, PlacementConfig, SceneConfig,
    TableConfig,
};
pub use workspace::reachable_placement;

use nalgebra::Vector3;
use rapier3d::prelude::*;

use crate::robot::{Pose, Robot};

/// Joint targets for one control tick: arm joints and finger joints, in config order.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTargets {
    /// Arm joint position targets (rad for revolute joints, m for prismatic ones).
    pub arm: Vec<f64>,
    /// Finger joint position targets (m for prismatic fingers); mimic joints follow their
    /// leaders.
    pub fingers: Vec<f64>,
}

/// What can be observed of the world after a step: plain data for the later stages.
#[derive(Clone, Debug)]
pub struct WorldState {
    /// Session time (s): physics steps / rate.
    pub t: f64,
    /// Arm joint positions (config order; rad or m).
    pub arm_q: Vec<f64>,
    /// Arm joint velocities (config order; rad/s or m/s).
    pub arm_qd: Vec<f64>,
    /// Finger joint positions (config order; rad or m).
    pub fingers_q: Vec<f64>,
    /// The ball's pose in the world frame.
    pub world_from_ball: Pose,
    /// Linear velocity of the ball centre in the world frame (m/s).
    pub ball_velocity: Vector3<f64>,
    /// Which fingers touch the ball.
    pub finger_contacts: Vec<bool>,
    /// Normal force of each finger on the ball (N).
    pub finger_forces: Vec<f64>,
    /// The other balls' poses in the world frame ([`SceneConfig::other_balls`] order).
    pub world_from_other_balls: Vec<Pose>,
}

/// A ball of the scene's ball's kind resting on the table at `xy`: its body and collider.
fn insert_ball(
    physics: &mut PhysicsWorld,
    scene: &SceneConfig,
    xy: [f64; 2],
) -> (RigidBodyHandle, ColliderHandle) {
    let b = &scene.ball;
    let body = physics.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(
                xy[0] as f32,
                xy[1] as f32,
                scene.ball_rest_z() as f32,
            ))
            .ccd_enabled(true)
            .can_sleep(false)
            // Air and the spin about the contact's normal; the roll is resisted in
            // `rolling`.
            .angular_damping(0.5),
    );
    let collider = physics.colliders.insert_with_parent(
        ColliderBuilder::ball(b.radius as f32)
            .mass(b.mass as f32)
            .friction(b.friction as f32)
            .friction_combine_rule(scene.friction_rule())
            .restitution(b.restitution as f32)
            .restitution_combine_rule(CoefficientCombineRule::Min),
        body,
        &mut physics.bodies,
    );
    (body, collider)
}

/// The simulated world: rapier bodies for the arm, table, floor and ball, stepped at
/// [`SceneConfig::physics_hz`]; its clock is the step count, never the wall clock.
pub struct World {
    physics: PhysicsWorld,
    /// The arm's bodies, joints and motors in the physics world.
    pub arm: PhysicalArm,
    robot: Robot,
    ball: RigidBodyHandle,
    ball_collider: ColliderHandle,
    /// [`SceneConfig::other_balls`], in order.
    other_balls: Vec<(RigidBodyHandle, ColliderHandle)>,
    /// What the balls roll on: the table and the floor.
    supports: [ColliderHandle; 2],
    world_from_base: Pose,
    scene: SceneConfig,
    steps: u64,
    inverse_inertia: Vec<(MultibodyJointHandle, Vec<f32>)>,
    inertia_at: Option<u64>,
}

/// Bodies farther than this from the origin, or faster than [`MAX_SPEED`], count as exploded.
pub const MAX_EXTENT: f64 = 10.0;
/// Bodies faster than this (m/s) count as exploded (see [`World::is_sane`]).
pub const MAX_SPEED: f64 = 50.0;
/// A finger touches the ball when it presses with more than this (N).
pub const CONTACT_FORCE: f64 = 0.01;

impl World {
    /// Builds the world: validates `scene`, adds the table, a floor at z = 0, the ball resting on
    /// the table, and the arm on its mount at `world_from_base`; session time starts at 0.
    pub fn new(robot: Robot, scene: SceneConfig) -> Result<Self, WorldError> {
        scene.validate()?;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, scene.gravity as f32);
        physics.integration_parameters.dt = (1.0 / scene.physics_hz) as f32;
        physics.integration_parameters.num_solver_iterations = scene.solver_iterations;
        physics.integration_parameters.num_internal_pgs_iterations = scene.pgs_iterations;
        physics.integration_parameters.length_unit = scene.length_unit as f32;
        physics
            .integration_parameters
            .contact_softness
            .natural_frequency = scene.contact_hz as f32;

        let table = &scene.table;
        let table_collider = ColliderBuilder::cuboid(
            (table.size[0] / 2.0) as f32,
            (table.size[1] / 2.0) as f32,
            (table.size[2] / 2.0) as f32,
        )
        .translation(Vector::new(
            table.center[0] as f32,
            table.center[1] as f32,
            table.center[2] as f32,
        ))
        .friction(table.friction as f32)
        .friction_combine_rule(scene.friction_rule())
        .restitution(table.restitution as f32);
        let table = physics.colliders.insert(table_collider);
        // The floor, so a dropped ball comes to rest instead of falling for ever.
        let floor = physics.colliders.insert(
            ColliderBuilder::cuboid(20.0, 20.0, 0.05)
                .translation(Vector::new(0.0, 0.0, -0.05))
                .friction(0.8)
                .friction_combine_rule(scene.friction_rule())
                .restitution(0.2),
        );

        let (ball, ball_collider) = insert_ball(&mut physics, &scene, scene.ball.position);
        let world_from_base = scene.world_from_base();
        let arm = PhysicalArm::insert(&mut physics, &robot, &world_from_base, &scene)?;
        // After the arm, so a scene without them builds body for body as before.
        let other_balls = scene
            .other_balls
            .iter()
            .map(|xy| insert_ball(&mut physics, &scene, *xy))
            .collect();
        Ok(Self {
            physics,
            arm,
            robot,
            ball,
            ball_collider,
            other_balls,
            supports: [table, floor],
            world_from_base,
            scene,
            steps: 0,
            inverse_inertia: Vec::new(),
            inertia_at: None,
        })
    }

    /// The robot model the arm was built from.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The scene settings the world was built with.
    pub fn scene(&self) -> &SceneConfig {
        &self.scene
    }

    /// Where the arm's base link is mounted in the world frame.
    pub fn world_from_base(&self) -> &Pose {
        &self.world_from_base
    }

    /// The physics step (s), exactly 1 / rate (rapier itself steps with its f32 rounding).
    pub fn dt(&self) -> f64 {
        1.0 / self.scene.physics_hz
    }

    /// Session time: steps / rate, never the wall clock.
    pub fn time(&self) -> f64 {
        self.steps as f64 / self.scene.physics_hz
    }

    /// Sets the joint motors' position targets; they act from the next [`World::step`] on.
    pub fn command(&mut self, targets: &JointTargets) {
        self.arm.command(
            &mut self.physics,
            &self.robot,
            &targets.arm,
            &targets.fingers,
        );
    }

    /// Advances the physics by one step of [`World::dt`] and session time with it.
    pub fn step(&mut self) {
        self.physics.step();
        let b = &self.scene.ball;
        let balls = std::iter::once((self.ball, self.ball_collider))
            .chain(self.other_balls.iter().copied());
        for ball in balls {
            rolling::resist_rolling(
                &mut self.physics,
                &rolling::Rolling {
                    ball,
                    supports: &self.supports,
                    coefficient: b.rolling_resistance,
                    radius: b.radius,
                    // rapier's ball collider is a solid sphere.
                    inertia: 0.4 * b.mass * b.radius * b.radius,
                },
            );
        }
        self.steps += 1;
    }

    /// Normal force (N) each finger presses on the ball with, from the last step's contact
    /// impulses. Predicted (speculative) contacts that carry no impulse count as zero.
    pub fn finger_forces(&self) -> Vec<f64> {
        let dt = self.dt();
        self.arm
            .finger_colliders
            .iter()
            .map(|colliders| {
                colliders
                    .iter()
                    .filter_map(|&c| {
                        self.physics
                            .narrow_phase
                            .contact_pair(c, self.ball_collider)
                    })
                    .map(|pair| pair.total_impulse_magnitude() as f64 / dt)
                    .sum()
            })
            .collect()
    }

    /// How far the arm's mimic joints are from their rule (m or rad; see
    /// [`PhysicalArm::mimic_error`]).
    pub fn mimic_error(&self) -> f64 {
        self.arm.mimic_error(&self.physics)
    }

    /// Deepest overlap (m, ≥ 0) between any finger collider and the ball in the last step.
    pub fn finger_penetration(&self) -> f64 {
        self.arm
            .finger_colliders
            .iter()
            .flatten()
            .filter_map(|&c| {
                self.physics
                    .narrow_phase
                    .contact_pair(c, self.ball_collider)
            })
            .flat_map(|pair| pair.manifolds().iter().flat_map(|m| m.points.iter()))
            .map(|p| -(p.dist as f64))
            .fold(0.0, f64::max)
    }

    /// Which fingers touch the ball: press on it with more than [`CONTACT_FORCE`].
    /// Estimated motor efforts, arm then finger joints (see [`PhysicalArm::efforts`]); the
    /// joint-space inertia behind them is refreshed every 50 ms of session time.
    pub fn motor_efforts(&mut self) -> Vec<f64> {
        let refresh_every = (0.05 * self.scene.physics_hz).round().max(1.0) as u64;
        if self
            .inertia_at
            .is_none_or(|at| self.steps >= at + refresh_every)
        {
            self.inverse_inertia = self.arm.inverse_inertia(&mut self.physics);
            self.inertia_at = Some(self.steps);
        }
        self.arm.efforts(&self.physics, &self.inverse_inertia)
    }

    /// Per finger (config order): it presses on the ball with more than [`CONTACT_FORCE`].
    pub fn finger_contacts(&self) -> Vec<bool> {
        self.finger_forces()
            .iter()
            .map(|&f| f > CONTACT_FORCE)
            .collect()
    }

    /// The ball's current pose in the world frame.
    pub fn world_from_ball(&self) -> Pose {
        from_rapier(self.physics.bodies[self.ball].position())
    }

    /// Ball centre height above its resting height on the table (m).
    pub fn ball_lift(&self) -> f64 {
        self.world_from_ball().translation.z - self.scene.ball_rest_z()
    }

    /// Everything observable after the last step, as plain data.
    pub fn state(&self) -> WorldState {
        let (arm_q, arm_qd) = self.arm.arm_state(&self.physics);
        let ball = &self.physics.bodies[self.ball];
        WorldState {
            t: self.time(),
            arm_q,
            arm_qd,
            fingers_q: self.arm.finger_positions(&self.physics),
            world_from_ball: from_rapier(ball.position()),
            ball_velocity: crate::geometry::vec_from_rapier(ball.linvel()),
            finger_forces: self.finger_forces(),
            finger_contacts: self.finger_contacts(),
            world_from_other_balls: self.world_from_other_balls(),
        }
    }

    /// The other balls' poses in the world frame ([`SceneConfig::other_balls`] order).
    pub fn world_from_other_balls(&self) -> Vec<Pose> {
        self.other_balls
            .iter()
            .map(|(h, _)| from_rapier(self.physics.bodies[*h].position()))
            .collect()
    }

    /// `world_from_link` of every arm link with a body.
    pub fn link_poses(&self) -> Vec<(String, Pose)> {
        self.arm
            .links
            .iter()
            .map(|(name, h)| {
                (
                    name.clone(),
                    from_rapier(self.physics.bodies[*h].position()),
                )
            })
            .collect()
    }

    /// True while every body is finite, within [`MAX_EXTENT`] of the origin and slower than
    /// [`MAX_SPEED`]: the world has not exploded.
    pub fn is_sane(&self) -> bool {
        self.physics.bodies.iter().all(|(_, b)| {
            let p = b.translation();
            let v = b.linvel();
            p.is_finite()
                && v.is_finite()
                && b.angvel().is_finite()
                && (p.length() as f64) < MAX_EXTENT
                && (v.length() as f64) < MAX_SPEED
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> World {
        let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
        World::new(robot, SceneConfig::default()).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn motors_hold_the_home_pose_against_gravity() {
        let mut w = world();
        let home = w.robot().config.home.clone();
        let fingers = w.robot().config.gripper.open.clone();
        w.command(&JointTargets {
            arm: home.clone(),
            fingers,
        });
        for _ in 0..500 {
            w.step();
        }
        let s = w.state();
        for (q, h) in s.arm_q.iter().zip(&home) {
            assert!((q - h).abs() < 0.02, "joint sagged to {q} from {h}");
        }
        assert!(
            s.arm_qd.iter().all(|v| v.abs() < 0.05),
            "arm still moving: {:?}",
            s.arm_qd
        );
        assert!((w.time() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn motors_move_the_arm_and_the_ball_rests_on_the_table() {
        let mut w = world();
        let mut target = w.robot().config.home.clone();
        target[0] += 0.3;
        let fingers = w.robot().config.gripper.closed.clone();
        w.command(&JointTargets {
            arm: target.clone(),
            fingers,
        });
        for _ in 0..1000 {
            w.step();
        }
        let s = w.state();
        assert!(
            (s.arm_q[0] - target[0]).abs() < 0.02,
            "pan reached {}",
            s.arm_q[0]
        );
        assert!(
            s.fingers_q.iter().all(|&f| f < 0.005),
            "fingers closed on nothing: {:?}",
            s.fingers_q
        );
        assert!(w.ball_lift().abs() < 1e-3, "ball at lift {}", w.ball_lift());
        assert!(s.finger_contacts.iter().all(|c| !c));
        assert!(w.is_sane());
    }

    /// How far (m) the ball, launched rolling along x at `v0` (m/s) from its place, has gone
    /// when it comes to rest (under 1 mm/s), within `seconds`; and its speed a second later.
    fn roll(rolling_resistance: f64, v0: f64, seconds: f64) -> (f64, f64) {
        let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
        let mut scene = SceneConfig::default();
        scene.ball.rolling_resistance = rolling_resistance;
        let r = scene.ball.radius as f32;
        let mut w = World::new(robot, scene).unwrap_or_else(|e| panic!("{e}"));
        for _ in 0..100 {
            w.step();
        }
        let start = w.state().world_from_ball.translation.vector;
        let ball = &mut w.physics.bodies[w.ball];
        ball.set_linvel(Vector::new(v0 as f32, 0.0, 0.0), true);
        ball.set_angvel(Vector::new(0.0, v0 as f32 / r, 0.0), true);
        let steps = (seconds * w.scene.physics_hz) as usize;
        let mut gone = None;
        for _ in 0..steps {
            w.step();
            let s = w.state();
            if gone.is_none() && s.ball_velocity.norm() < 1e-3 {
                gone = Some((s.world_from_ball.translation.vector - start).norm());
            }
        }
        let s = w.state();
        let gone = gone.unwrap_or((s.world_from_ball.translation.vector - start).norm());
        (gone, s.ball_velocity.norm())
    }

    #[test]
    fn a_rolling_ball_stops_where_rolling_resistance_and_damping_say() {
        // The oracle: a solid sphere rolling without slip decelerates at μ·g/1.4 under a
        // resisting couple μ·N·r, and the body's angular damping (0.5/s on ω) adds k·v with
        // k = 0.5 · (2/5) / (7/5); the distance to rest is v0/k − (a/k²)·ln(1 + k·v0/a).
        let (mu, v0) = (0.02, 0.1);
        let a = mu * 9.81 / 1.4;
        let k = 0.5 * 0.4 / 1.4;
        let expected = v0 / k - a / (k * k) * (1.0 + k * v0 / a).ln();
        let (gone, after) = roll(mu, v0, 3.0);
        assert!(
            (gone - expected).abs() < 0.05 * expected,
            "rolled {gone:.4} m, the textbook says {expected:.4} m"
        );
        assert!(after < 1e-3, "still rolling at {after} m/s");
        // Without it, the same ball is still rolling 3 s on, 5 times as far.
        let (free, still) = roll(0.0, v0, 3.0);
        assert!(
            free > 5.0 * expected && still > 0.05,
            "{free} m, {still} m/s"
        );
    }

    #[test]
    fn bad_scenes_are_rejected() {
        let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
        let mut scene = SceneConfig::default();
        scene.ball.radius = f64::NAN;
        assert!(World::new(robot.clone(), scene).is_err());
        let scene = SceneConfig {
            physics_hz: 0.0,
            ..SceneConfig::default()
        };
        assert!(World::new(robot, scene).is_err());
    }
}
