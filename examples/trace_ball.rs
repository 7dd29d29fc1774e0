//! Prints the ball, the tool target and the fingers through a direct demo run every 50 ms:
//! a debugging aid for grasp failures.
//!
//!     cargo run --release --example trace_ball -- X Y
use anyhow::Result;
use glovetwin::robot::{ArmController, IkOptions, Robot};
use glovetwin::scenario::{Scenario, ScriptedDriver};
use glovetwin::world::{JointTargets, SceneConfig, World};

fn main() -> Result<()> {
    let xy: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let robot = Robot::default_arm()?;
    let mut scene = SceneConfig::default();
    if let [x, y] = xy[..] {
        scene.ball.position = [x, y];
    }
    let mut controller = ArmController::new(&robot, IkOptions::default());
    let home = robot.chain.forward(&robot.config.home);
    let mut world = World::new(robot, scene)?;
    let world_from_base = *world.world_from_base();
    let driver = ScriptedDriver::new(
        Scenario::default_scenario()?,
        world.world_from_ball().translation.vector,
        world_from_base * home,
    );
    while world.time() < driver.scenario().duration() {
        let target = driver.sample(world.time());
        let state = world.state();
        let out = controller.update(
            &(world_from_base.inverse() * target.world_from_tool),
            &target.weights,
            target.gripper,
            &state.arm_q,
            0.01,
        );
        world.command(&JointTargets {
            arm: out.arm,
            fingers: out.fingers,
        });
        for _ in 0..5 {
            world.step();
        }
        if (world.time() * 100.0).round() as i64 % 5 == 0 {
            let b = world.world_from_ball().translation.vector;
            let t = target.world_from_tool.translation.vector;
            let q: Vec<f64> = world
                .state()
                .arm_q
                .iter()
                .map(|v| (v * 100.0).round() / 100.0)
                .collect();
            println!(
                "{:6.2} {:<9} ball ({:.3} {:.3} {:.3}) target ({:.3} {:.3} {:.3}) q {q:?}",
                world.time(),
                target.phase,
                b.x,
                b.y,
                b.z,
                t.x,
                t.y,
                t.z
            );
        }
    }
    Ok(())
}
