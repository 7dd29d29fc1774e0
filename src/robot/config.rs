//! The robot config: what a URDF cannot say (which link is the base and which the tool, which
//! joints form the arm and which the fingers, the home pose, gripper positions, motor gains).
//! Writing one of these is all it takes to drive another URDF arm.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::model::{JointKind, Pose, RobotModel};
use super::{ConfigProblem, FingerProblem, RobotError};

/// What a URDF cannot say about an arm, read from TOML: base and tool links, which joints are
/// the arm and which the fingers, the home pose, gripper positions and motor gains. Check it
/// against its URDF with [`Self::validate`].
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// The URDF, relative to the config file, used when no URDF is given on the command line.
    pub urdf: Option<PathBuf>,
    /// The link the arm's chain starts from; tool poses and IK targets are in its frame.
    pub base_link: String,
    /// The link the arm's chain ends at (before `tool_offset`); must lie below `base_link`.
    /// With a mounted gripper ([`GripperConfig::mount`]) it defaults to the gripper's tool
    /// centre point.
    #[serde(default)]
    pub tool_link: String,
    /// Tool centre point relative to `tool_link` (default: identity).
    #[serde(default)]
    pub tool_offset: Option<OriginConfig>,
    /// The movable joints from `base_link` to `tool_link`, in chain order: the IK's joint vector,
    /// and the order `home` and arm targets use.
    pub arm_joints: Vec<String>,
    /// The gripper's joints (movable, none of them an arm joint; a mimic follower need not be
    /// listed, it follows its leader), in the order `gripper.open` and `gripper.closed` use.
    /// Empty, with no gripper mounted: the arm has no gripper and sessions run reach-only.
    #[serde(default)]
    pub finger_joints: Vec<String>,
    /// Home pose, in `arm_joints` order.
    pub home: Vec<f64>,
    /// Finger joint values for the open and closed gripper commands, or the gripper to mount.
    #[serde(default)]
    pub gripper: GripperConfig,
    /// Position-motor gains for the physics; defaults when the `[motors]` table is absent.
    #[serde(default)]
    pub motors: MotorConfig,
    /// `package://NAME` → directory, relative to the config file.
    #[serde(default)]
    pub packages: HashMap<String, PathBuf>,
}

/// A fixed offset written like a URDF `<origin>`: translation `xyz` (m) and fixed-axis
/// roll-pitch-yaw `rpy` (rad).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OriginConfig {
    /// Translation (m); zero when omitted.
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw about the fixed x, y, z axes (rad), as in URDF; zero when omitted.
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl OriginConfig {
    /// The offset as a `parent_from_child` pose, rotation Rz(yaw)·Ry(pitch)·Rx(roll) as in URDF.
    pub fn pose(&self) -> Pose {
        Pose::from_parts(
            nalgebra::Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            nalgebra::UnitQuaternion::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]),
        )
    }
}

/// Finger joint values for the two gripper commands; each within the URDF limits. Or, for an
/// arm without a gripper, the project's own parallel gripper to mount on one of its links
/// (see `add_on`): `finger_joints`, `open`, `closed` and `tool_link` then default to
/// the mounted gripper's.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GripperConfig {
    /// Finger joint values when open, in `finger_joints` order.
    #[serde(default)]
    pub open: Vec<f64>,
    /// Finger joint values when closed (on nothing), in `finger_joints` order.
    #[serde(default)]
    pub closed: Vec<f64>,
    /// Mount the project's parallel gripper on this link (an arm's flange).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<String>,
    /// Where on the mount link the gripper's palm sits (default: its origin, the palm along z).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount_origin: Option<OriginConfig>,
    /// Travel of each finger of the mounted gripper (m; default 0.04, an 8 cm opening).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke: Option<f64>,
    /// Each finger's effort limit on the mounted gripper (N; default 20).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grip_force: Option<f64>,
}

/// Position-motor gains. Acceleration-based motors make the gains independent of link mass,
/// so one pair fits every arm joint.
#[derive(Clone, Copy, Debug, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct MotorConfig {
    /// Arm joint position gain: commanded acceleration per unit position error (1/s²). The
    /// default 1e4 with the default damping is critically damped.
    #[serde(default = "MotorConfig::arm_stiffness")]
    pub arm_stiffness: f64,
    /// Arm joint velocity gain: commanded acceleration per unit velocity error (1/s); default 200.
    #[serde(default = "MotorConfig::arm_damping")]
    pub arm_damping: f64,
    /// Finger joint position gain (1/s²); the default 1e4 is stiff enough that closing on an
    /// object saturates at the URDF effort limit, a steady grip force.
    #[serde(default = "MotorConfig::finger_stiffness")]
    pub finger_stiffness: f64,
    /// Finger joint velocity gain (1/s); default 100 (damping ratio 0.5 with the default
    /// stiffness).
    #[serde(default = "MotorConfig::finger_damping")]
    pub finger_damping: f64,
}

impl MotorConfig {
    fn arm_stiffness() -> f64 {
        1.0e4
    }
    fn arm_damping() -> f64 {
        200.0
    }
    fn finger_stiffness() -> f64 {
        1.0e4
    }
    fn finger_damping() -> f64 {
        100.0
    }
}

impl Default for MotorConfig {
    fn default() -> Self {
        Self {
            arm_stiffness: Self::arm_stiffness(),
            arm_damping: Self::arm_damping(),
            finger_stiffness: Self::finger_stiffness(),
            finger_damping: Self::finger_damping(),
        }
    }
}

impl RobotConfig {
    /// Parses config TOML; `origin` names it in errors. Paths stay as written and nothing is
    /// checked against a URDF yet (see [`Self::validate`]).
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, RobotError> {
        let mut config: Self = toml::from_str(text).map_err(|e| RobotError::Config {
            origin: origin.to_string(),
            problem: ConfigProblem::Toml(Box::new(e)),
        })?;
        config.fill_from_mounted_gripper();
        Ok(config)
    }

    /// With a gripper mounted, what the config leaves out comes from it: its finger joints,
    /// open at the stroke and closed at 0, and its tool centre point as the tool link.
    fn fill_from_mounted_gripper(&mut self) {
        if self.gripper.mount.is_none() {
            return;
        }
        let stroke = self.gripper.stroke.unwrap_or(super::add_on::DEFAULT_STROKE);
        if self.finger_joints.is_empty() {
            self.finger_joints = super::add_on::FINGERS.map(String::from).to_vec();
        }
        if self.gripper.open.is_empty() {
            self.gripper.open = vec![stroke; self.finger_joints.len()];
        }
        if self.gripper.closed.is_empty() {
            self.gripper.closed = vec![0.0; self.finger_joints.len()];
        }
        if self.tool_link.is_empty() {
            self.tool_link = super::add_on::TCP.to_string();
        }
    }

    /// Whether the arm has a gripper: false runs sessions reach-only.
    pub fn has_gripper(&self) -> bool {
        !self.finger_joints.is_empty()
    }

    /// Reads a config file and resolves its `urdf` and `packages` paths against the file's
    /// directory. Not validated yet: see [`Self::validate`].
    pub fn from_file(path: &Path) -> Result<Self, RobotError> {
        let text =
            crate::lines::read_text(path, crate::lines::MAX_TOML_BYTES).map_err(|source| {
                RobotError::Io {
                    path: path.to_path_buf(),
                    source,
                }
            })?;
        let mut config = Self::from_toml(&text, &path.display().to_string())?;
        let dir = path.parent().unwrap_or(Path::new("."));
        config.urdf = config.urdf.map(|u| dir.join(u));
        for p in config.packages.values_mut() {
            *p = dir.join(&*p);
        }
        Ok(config)
    }

    /// `tool_link_from_tcp`: the tool centre point relative to `tool_link` (identity when
    /// `tool_offset` is not given).
    pub fn tool_offset(&self) -> Pose {
        self.tool_offset
            .as_ref()
            .map(OriginConfig::pose)
            .unwrap_or_else(Pose::identity)
    }

    /// Checks the config against the robot it is meant for: names exist, the arm joints are
    /// exactly the movable joints between base and tool, values are within the URDF limits.
    pub fn validate(&self, model: &RobotModel, origin: &str) -> Result<(), RobotError> {
        let err = |problem: ConfigProblem| RobotError::Config {
            origin: origin.to_string(),
            problem,
        };
        self.validate_arm_joints(model, &err)?;
        if let Some(o) = &self.tool_offset
            && let Some(v) = o.xyz.iter().chain(&o.rpy).find(|v| !v.is_finite())
        {
            // A NaN offset once ran the whole session with every tick unreachable.
            return Err(err(ConfigProblem::ToolOffset { value: *v }));
        }
        self.validate_home(model, &err)?;
        self.validate_gripper(model, &err)?;
        self.validate_motors(&err)
    }

    /// The arm joints are exactly the movable joints from base to tool, in order, none a mimic.
    fn validate_arm_joints(
        &self,
        model: &RobotModel,
        err: &impl Fn(ConfigProblem) -> RobotError,
    ) -> Result<(), RobotError> {
        let link = |name: &str, key: &'static str| {
            model.link_index(name).ok_or_else(|| {
                err(ConfigProblem::NotALink {
                    key,
                    link: name.to_string(),
                    robot: model.name.clone(),
                })
            })
        };
        let base = link(&self.base_link, "base_link")?;
        let tool = link(&self.tool_link, "tool_link")?;
        let chain = model.chain_joints(base, tool).ok_or_else(|| {
            err(ConfigProblem::NotBelow {
                tool: self.tool_link.clone(),
                base: self.base_link.clone(),
            })
        })?;
        let movable: Vec<&str> = chain
            .iter()
            .filter(|&&j| model.joints[j].kind.is_movable())
            .map(|&j| model.joints[j].name.as_str())
            .collect();
        if movable.is_empty() {
            return Err(err(ConfigProblem::NoMovableJoint {
                base: self.base_link.clone(),
                tool: self.tool_link.clone(),
            }));
        }
        if movable
            != self
                .arm_joints
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>()
        {
            return Err(err(ConfigProblem::ArmJoints {
                expected: movable.iter().map(|s| s.to_string()).collect(),
            }));
        }
        for name in &self.arm_joints {
            let j = &model.joints[model.joint_index(name).ok_or_else(|| {
                err(ConfigProblem::ArmJoints {
                    expected: movable.iter().map(|s| s.to_string()).collect(),
                })
            })?];
            if j.mimic.is_some() {
                return Err(err(ConfigProblem::MimicArmJoint { name: name.clone() }));
            }
        }
        Ok(())
    }

    /// `home` has one value per arm joint, each finite and within that joint's limits.
    fn validate_home(
        &self,
        model: &RobotModel,
        err: &impl Fn(ConfigProblem) -> RobotError,
    ) -> Result<(), RobotError> {
        if self.home.len() != self.arm_joints.len() {
            return Err(err(ConfigProblem::Count {
                key: "home",
                got: self.home.len(),
                want: self.arm_joints.len(),
                of: "arm",
            }));
        }
        for (name, &q) in self.arm_joints.iter().zip(&self.home) {
            let j = &model.joints[model.joint_index(name).unwrap_or_default()];
            if !q.is_finite() || j.limits.clamp(q) != q {
                return Err(err(ConfigProblem::OutsideLimits {
                    what: "home",
                    value: q,
                    joint: name.clone(),
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                }));
            }
        }
        Ok(())
    }

    /// Finger joints exist, move and are not arm joints; open and closed values fit their limits.
    fn validate_gripper(
        &self,
        model: &RobotModel,
        err: &impl Fn(ConfigProblem) -> RobotError,
    ) -> Result<(), RobotError> {
        if let Some(stroke) = self.gripper.stroke
            && !(stroke.is_finite() && stroke > 0.0 && stroke <= 0.2)
        {
            return Err(err(ConfigProblem::Stroke { value: stroke }));
        }
        if let Some(force) = self.gripper.grip_force
            && !(force.is_finite() && force > 0.0)
        {
            return Err(err(ConfigProblem::GripForce { value: force }));
        }
        if self.finger_joints.is_empty() {
            // No gripper: reach-only, and nothing to open or close.
            if !self.gripper.open.is_empty() || !self.gripper.closed.is_empty() {
                return Err(err(ConfigProblem::ValuesWithoutFingers));
            }
            return Ok(());
        }
        for (key, values) in [
            ("gripper.open", &self.gripper.open),
            ("gripper.closed", &self.gripper.closed),
        ] {
            if values.len() != self.finger_joints.len() {
                return Err(err(ConfigProblem::Count {
                    key,
                    got: values.len(),
                    want: self.finger_joints.len(),
                    of: "finger",
                }));
            }
        }
        if self.gripper.open == self.gripper.closed {
            return Err(err(ConfigProblem::GripperNeverMoves {
                values: self.gripper.open.clone(),
            }));
        }
        for (i, name) in self.finger_joints.iter().enumerate() {
            let finger = |problem| {
                err(ConfigProblem::Finger {
                    name: name.clone(),
                    problem,
                })
            };
            let index = model
                .joint_index(name)
                .ok_or_else(|| finger(FingerProblem::NotAJoint))?;
            let j = &model.joints[index];
            if j.kind == JointKind::Fixed {
                return Err(finger(FingerProblem::Fixed));
            }
            if self.finger_joints[..i].contains(name) {
                return Err(finger(FingerProblem::Twice));
            }
            if let Some(m) = &j.mimic {
                return Err(finger(FingerProblem::Mimic {
                    leader: model.joints[m.leader].name.clone(),
                }));
            }
            if self.arm_joints.contains(name) {
                return Err(err(ConfigProblem::ArmAndFinger { name: name.clone() }));
            }
            for q in [self.gripper.open[i], self.gripper.closed[i]] {
                if !q.is_finite() || j.limits.clamp(q) != q {
                    return Err(err(ConfigProblem::OutsideLimits {
                        what: "gripper",
                        value: q,
                        joint: name.clone(),
                        lower: j.limits.lower,
                        upper: j.limits.upper,
                    }));
                }
            }
        }
        Ok(())
    }

    /// Every motor gain is finite and non-negative.
    fn validate_motors(
        &self,
        err: &impl Fn(ConfigProblem) -> RobotError,
    ) -> Result<(), RobotError> {
        let m = &self.motors;
        for (key, v) in [
            ("arm_stiffness", m.arm_stiffness),
            ("arm_damping", m.arm_damping),
            ("finger_stiffness", m.finger_stiffness),
            ("finger_damping", m.finger_damping),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(err(ConfigProblem::Motor { key, value: v }));
            }
        }
        Ok(())
    }
}
