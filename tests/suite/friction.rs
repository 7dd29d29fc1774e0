//! The grasp against the textbook: a ball of mass m pinched between two pads pressing with a
//! normal force F each holds while 2·μ·F ≥ m·g, and slips when that is clearly short. The
//! grasp tests in CI are only as true as this.

use crate::common::shipped;

use std::path::Path;

use glovetwin::robot::{DEFAULT_CONFIG, DEFAULT_URDF, PackagePaths, Robot, RobotConfig, Urdf};
use glovetwin::scenario::Scenario;
use glovetwin::session::{SessionInput, SessionOptions, SessionReport};
use glovetwin::world::FrictionCombine;

const G: f64 = 9.81;

/// The shipped assist6 with both fingers' effort limit (the grip force the motors squeeze
/// with) set to `effort` N.
fn assist6_gripping_with(effort: f64) -> Robot {
    let shipped = r#"effort="20" velocity="0.15""#;
    assert_eq!(
        DEFAULT_URDF.matches(shipped).count(),
        2,
        "assist6's finger limits changed"
    );
    let text = DEFAULT_URDF.replace(shipped, &format!(r#"effort="{effort}" velocity="0.15""#));
    let urdf = Urdf::from_str(
        &text,
        "assist6.urdf",
        Path::new("."),
        &PackagePaths::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let config = RobotConfig::from_toml(DEFAULT_CONFIG, "assist6.toml").unwrap();
    Robot::new(urdf, config, "assist6.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The scripted grasp, lift, hold and carry of a ball of `mass` kg and friction `mu` (the
/// pads' coefficient is 1, so `mu` is the pair's) with fingers of `effort` N.
fn grasp(effort: f64, mu: f64, mass: f64) -> SessionReport {
    grasp_with(effort, mu, mass, FrictionCombine::Min)
}

fn grasp_with(effort: f64, mu: f64, mass: f64, rule: FrictionCombine) -> SessionReport {
    let mut options = SessionOptions::default();
    options.scene.friction_combine = rule;
    options.scene.ball.mass = mass;
    options.scene.ball.friction = mu;
    let scenario = Scenario::default_scenario().unwrap();
    glovetwin::session::run(
        assist6_gripping_with(effort),
        &options,
        SessionInput::Scripted(scenario),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Held: lifted and carried without a drop.
fn held(r: &SessionReport) -> bool {
    r.grasp.success && r.grasp.drops == 0
}

#[test]
fn a_pinched_ball_holds_when_friction_carries_its_weight_and_slips_when_it_cannot() {
    let mut table = Vec::new();
    for (effort, mu) in [(5.0, 0.9), (10.0, 0.5), (20.0, 0.2), (20.0, 0.4)] {
        // The grip the motors really press with, measured on a ball that cannot slip.
        let f = grasp(effort, 1.0, 0.08)
            .grip_force
            .unwrap_or_else(|| panic!("{effort} N fingers never gripped"));
        for margin in [0.85, 1.15] {
            let mass = 2.0 * mu * f / (G * margin);
            let r = grasp(effort, mu, mass);
            let grip = r.grip_force.unwrap_or(f);
            let ratio = 2.0 * mu * grip / (mass * G);
            table.push(format!(
                "effort {effort:>4} N  grip {grip:5.1} N  mu {mu:.2}  mass {mass:.3} kg  2·mu·F/(m·g) {ratio:.2}  held {}  lift {:.3} m  slip {:.1} mm",
                held(&r),
                r.grasp.max_lift,
                r.max_slip * 1e3
            ));
            let expected = margin > 1.0;
            assert!(
                held(&r) == expected,
                "effort {effort} N, mu {mu}, {mass:.3} kg (2·mu·F = {:.2} of m·g): {} where the textbook says {}\n{}",
                ratio,
                if held(&r) { "held" } else { "slipped" },
                if expected { "it holds" } else { "it slips" },
                table.join("\n")
            );
        }
    }
    eprintln!("{}", table.join("\n"));
}

#[test]
fn under_the_average_rule_a_slippery_ball_held_where_the_textbook_says_it_slips() {
    // What the test above guards against: rapier's default rule averages the ball's 0.2 with
    // the pads' 1.0, so a ball 15 % too heavy for its friction was lifted and carried anyway.
    let f = grasp(20.0, 1.0, 0.08).grip_force.unwrap();
    let mass = 2.0 * 0.2 * f / (G * 0.85);
    assert!(!held(&grasp(20.0, 0.2, mass)), "slips under the min rule");
    assert!(
        held(&grasp_with(20.0, 0.2, mass, FrictionCombine::Average)),
        "held under the average rule (its pair coefficient is 0.6)"
    );
}

#[test]
fn the_grip_is_the_finger_effort_until_the_motor_gains_run_out() {
    // The fingers' position motors press with k·e·m (stiffness, the pad's distance to its
    // closed target, the finger's mass), capped at the URDF effort: on the 7 cm ball the shipped
    // gains give about 19 N, so an effort above that buys no more grip.
    let grip = |effort: f64| grasp(effort, 1.0, 0.08).grip_force.unwrap();
    let (five, ten, forty) = (grip(5.0), grip(10.0), grip(40.0));
    assert!(
        (five - 5.0).abs() < 0.5,
        "5 N fingers grip with {five:.1} N"
    );
    assert!(
        (ten - 10.0).abs() < 1.0,
        "10 N fingers grip with {ten:.1} N"
    );
    assert!(
        (15.0..25.0).contains(&forty),
        "40 N fingers grip with {forty:.1} N, the gains' limit"
    );
}

/// The scripted grasp by a shipped robot, the ball in the middle of its reach straight ahead.
fn shipped_grasp(name: &str, mu: f64, mass: f64) -> SessionReport {
    let robot = shipped(name);
    let mut options = SessionOptions::default();
    let scenario = Scenario::default_scenario().unwrap();
    let p = glovetwin::world::placement_for(&robot, &options.scene, &scenario)
        .unwrap_or_else(|e| panic!("{e}"));
    options.scene.ball.position = [
        options.scene.base_xyz[0] + 0.5 * (p.min_radius + p.max_radius),
        options.scene.base_xyz[1],
    ];
    options.scene.ball.mass = mass;
    options.scene.ball.friction = mu;
    glovetwin::session::run(robot, &options, SessionInput::Scripted(scenario))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn every_shipped_gripper_holds_and_slips_where_the_textbook_says() {
    // The Panda-like mimic gripper (one motor for both fingers), the xArm-like four-bar (its
    // pads on parallel links) and the add-on gripper on the iiwa-like arm: 15 % either side of
    // 2·μ·F = m·g, with F each one's measured grip.
    for name in ["panda7", "xarm6", "iiwa7"] {
        let f = shipped_grasp(name, 1.0, 0.08)
            .grip_force
            .unwrap_or_else(|| panic!("{name} never gripped"));
        let mu = 0.4;
        for margin in [0.85, 1.15] {
            let mass = 2.0 * mu * f / (G * margin);
            let r = shipped_grasp(name, mu, mass);
            let expected = margin > 1.0;
            eprintln!(
                "{name}: grip {f:.1} N, mu {mu}, {mass:.3} kg ({margin} × the weight friction carries): held {}",
                held(&r)
            );
            assert!(
                held(&r) == expected,
                "{name}: grip {f:.1} N, mu {mu}, {mass:.3} kg: {} where the textbook says {}",
                if held(&r) { "held" } else { "slipped" },
                if expected { "it holds" } else { "it slips" }
            );
        }
    }
}
