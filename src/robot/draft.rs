//! A first robot config for a URDF, for its user to review (`glovetwin robot init`): base, arm
//! and finger joints, mimics, the tool point, a home pose over the table found by IK, and the
//! gripper's open and closed values from the finger limits.
//!
//! The guesses, each said in the draft's comments:
//! - the base is the URDF's root link;
//! - the gripper's palm is the deepest link with at least two movable joints in the subtrees
//!   below it that are not on the way to the deepest leaf, or with one whose name says
//!   `finger`, `gripper` or `jaw`, and with an independent joint below it (an xArm's knuckle,
//!   whose finger joint is a mimic, is not a palm); its independent joints are the fingers (mimics follow), and
//!   the tool point is the pads' mid-point ([`super::tool_point`]). No palm: reach-only, the
//!   tool at the deepest leaf;
//! - a prismatic finger opens at its upper limit, a revolute one at its lower (a Panda's
//!   fingers, a Robotiq's or an xArm's drive joint);
//! - home puts the tool pointing down, ahead of the base and above it, at a third and a fifth
//!   of the arm's reach (from 256 random poses).

use std::fmt::Write as _;

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng, rngs::SmallRng};

use super::config::{GripperConfig, RobotConfig};
use super::ik::{IkOptions, IkSolver, IkWeights};
use super::kinematics::Chain;
use super::model::{JointKind, Pose, RobotModel};
use super::{RobotError, Urdf, tool_point};

/// The draft: the config's TOML, with comments on every guess.
pub fn draft_config(urdf: &Urdf, urdf_file: &str) -> Result<String, RobotError> {
    let model = &urdf.model;
    let palm = find_palm(model);
    let fingers: Vec<usize> = palm.map_or_else(Vec::new, |p| subtree_independent_joints(model, p));
    let tool = palm.unwrap_or_else(|| model.deepest_leaf());
    let arm: Vec<usize> = model
        .chain_joints(model.root, tool)
        .unwrap_or_default()
        .into_iter()
        .filter(|&j| model.joints[j].kind.is_movable() && model.joints[j].mimic.is_none())
        .collect();
    let config = guessed_config(model, &arm, &fingers)?;
    let derived = if fingers.is_empty() {
        None
    } else {
        tool_point::tool_point_from_fingers(urdf, &config, "draft").ok()
    };
    let offset = derived.as_ref().map_or([0.0; 3], |d| d.offset);
    let tool_offset = Pose::from_parts(
        Translation3::new(offset[0], offset[1], offset[2]),
        UnitQuaternion::identity(),
    );
    let chain = Chain::between(model, model.root, tool, tool_offset)?;
    let (home, home_note) = home_pose(&chain);
    let d = Draft {
        model,
        urdf_file,
        palm,
        tool,
        derived,
        config,
        home,
        home_note,
    };
    Ok(d.render())
}

/// The guessed base, arm and finger joints, and the gripper values from the finger limits.
fn guessed_config(
    model: &RobotModel,
    arm: &[usize],
    fingers: &[usize],
) -> Result<RobotConfig, RobotError> {
    let mut config = RobotConfig::from_toml(
        &format!(
            "base_link = \"{}\"\narm_joints = []\nhome = []\n",
            model.links[model.root].name
        ),
        "draft",
    )?;
    let name = |&j: &usize| model.joints[j].name.clone();
    config.arm_joints = arm.iter().map(name).collect();
    config.finger_joints = fingers.iter().map(name).collect();
    let open_closed: Vec<(f64, f64)> = fingers
        .iter()
        .map(|&j| {
            let l = &model.joints[j].limits;
            match model.joints[j].kind {
                JointKind::Prismatic => (l.upper, l.lower),
                _ => (l.lower, l.upper),
            }
        })
        .collect();
    config.gripper = GripperConfig {
        open: open_closed.iter().map(|v| v.0).collect(),
        closed: open_closed.iter().map(|v| v.1).collect(),
        ..GripperConfig::default()
    };
    Ok(config)
}

/// What the draft found, to write out.
struct Draft<'a> {
    model: &'a RobotModel,
    urdf_file: &'a str,
    palm: Option<usize>,
    tool: usize,
    derived: Option<tool_point::DerivedTool>,
    config: RobotConfig,
    home: Vec<f64>,
    home_note: String,
}

impl Draft<'_> {
    /// The config's TOML with a comment on every guess.
    fn render(&self) -> String {
        let (model, c) = (self.model, &self.config);
        let quoted = |v: &[String]| {
            v.iter()
                .map(|n| format!("\"{n}\""))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let list = |v: &[f64], digits: usize| {
            v.iter()
                .map(|x| format!("{x:.digits$}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut t = String::new();
        let _ = writeln!(
            t,
            "# Drafted by `glovetwin robot init` from {}: review every line before use.",
            self.urdf_file
        );
        let _ = writeln!(t, "urdf = \"{}\"", self.urdf_file);
        let _ = writeln!(
            t,
            "# The URDF's root link.\nbase_link = \"{}\"",
            c.base_link
        );
        match &self.derived {
            Some(d) => {
                let _ = writeln!(t, "# No tool_link: the tool point is {}", d.how);
                let _ = writeln!(
                    t,
                    "# (found at {:.4}, {:.4}, {:.4} m; set tool_link/tool_offset to override).",
                    d.offset[0], d.offset[1], d.offset[2]
                );
            }
            None => {
                let _ = writeln!(
                    t,
                    "# No gripper found: the tool is the deepest leaf, and sessions run reach-only."
                );
                let _ = writeln!(t, "tool_link = \"{}\"", model.links[self.tool].name);
            }
        }
        let _ = writeln!(t, "# The movable joints from the base to the tool.");
        let _ = writeln!(t, "arm_joints = [{}]", quoted(&c.arm_joints));
        let mimics: Vec<String> = model
            .joints
            .iter()
            .filter_map(|j| {
                let m = j.mimic?;
                let leader = &model.joints[m.leader].name;
                Some(format!(
                    "{} = {} × {leader} + {}",
                    j.name, m.multiplier, m.offset
                ))
            })
            .collect();
        if !mimics.is_empty() {
            let _ = writeln!(
                t,
                "# Mimic joints, which follow their leaders (not listed): {}.",
                mimics.join("; ")
            );
        }
        let _ = writeln!(t, "# {}\nhome = [{}]", self.home_note, list(&self.home, 4));
        if let Some(palm) = self.palm.filter(|_| c.has_gripper()) {
            let _ = writeln!(
                t,
                "# The gripper's independent joints, under '{}'.",
                model.links[palm].name
            );
            let _ = writeln!(t, "finger_joints = [{}]", quoted(&c.finger_joints));
            let _ = writeln!(t, "\n[gripper]");
            let _ = writeln!(
                t,
                "# From the limits: a prismatic finger opens at its upper limit, a revolute one at its lower."
            );
            let _ = writeln!(t, "open = [{}]", list(&c.gripper.open, 4));
            let _ = writeln!(t, "closed = [{}]", list(&c.gripper.closed, 4));
        }
        t
    }
}

/// The deepest link with two movable joints below it off the way to the deepest leaf, or one
/// named like a finger.
fn find_palm(model: &RobotModel) -> Option<usize> {
    let depth = |mut l: usize| {
        let mut d = 0;
        while let Some(j) = model.links[l].parent_joint {
            l = model.joints[j].parent_link;
            d += 1;
        }
        d
    };
    let named = |j: usize| {
        let n = model.joints[j].name.to_ascii_lowercase();
        ["finger", "gripper", "jaw"].iter().any(|w| n.contains(w))
    };
    (0..model.links.len())
        .filter(|&l| {
            let moving: Vec<usize> = model.links[l]
                .child_joints
                .iter()
                .copied()
                .filter(|&j| model.joints[j].kind.is_movable())
                .collect();
            // A palm drives something: a link whose movable joints are all mimics (a four-bar's
            // knuckle carrying its finger) is part of a gripper, not its palm.
            (moving.len() >= 2 || moving.iter().any(|&j| named(j)))
                && !subtree_independent_joints(model, l).is_empty()
        })
        .max_by_key(|&l| depth(l))
}

/// The independent movable joints in the subtree below `link`.
fn subtree_independent_joints(model: &RobotModel, link: usize) -> Vec<usize> {
    let mut out: Vec<usize> = model
        .subtree(link)
        .into_iter()
        .flat_map(|l| model.links[l].child_joints.iter().copied())
        .filter(|&j| model.joints[j].kind.is_movable() && model.joints[j].mimic.is_none())
        .collect();
    out.sort_unstable();
    out
}

/// A home pose: the tool pointing down, ahead of the base at a third of the reach and a fifth
/// above it; the joints' mid-range when IK finds none.
fn home_pose(chain: &Chain) -> (Vec<f64>, String) {
    let mid: Vec<f64> = chain
        .limits
        .iter()
        .map(|l| {
            if l.lower.is_finite() && l.upper.is_finite() {
                (l.lower + l.upper) / 2.0
            } else {
                0.0
            }
        })
        .collect();
    let mut rng = SmallRng::seed_from_u64(0x2545_f491_4f6c_dd1d);
    let mut reach: f64 = 0.0;
    for _ in 0..256 {
        let q: Vec<f64> = chain
            .limits
            .iter()
            .map(|l| {
                let (lo, hi) = (
                    l.lower.max(-std::f64::consts::PI),
                    l.upper.min(std::f64::consts::PI),
                );
                lo + (hi - lo) * rng.random::<f64>()
            })
            .collect();
        reach = reach.max(chain.forward(&q).translation.vector.norm());
    }
    let solver = IkSolver::new(chain.clone(), IkOptions::default());
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    for (ahead, above) in [(1.0 / 3.0, 0.2), (0.4, 0.25), (0.3, 0.3), (0.45, 0.15)] {
        let target = Pose::from_parts(Translation3::new(ahead * reach, 0.0, above * reach), down);
        // Pointing down, any turn about the tool's own axis.
        let weights = IkWeights {
            rotation: [1.0, 1.0, 0.0],
            ..IkWeights::default()
        };
        let s = solver.solve(&target, &weights, &mid);
        if s.converged() {
            return (
                s.q,
                format!(
                    "Home: the tool pointing down, {:.2} m ahead of the base and {:.2} m above it (IK; the arm reaches about {reach:.2} m).",
                    ahead * reach,
                    above * reach
                ),
            );
        }
    }
    (mid, "Home: IK found no pose with the tool pointing down over the table; these are the joints' mid-ranges — set a home yourself.".into())
}
