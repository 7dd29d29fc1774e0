//! The robot stage: a URDF arm as data (kinematic tree, limits, config), forward kinematics,
//! inverse kinematics, the clearance of its collision shapes, and the controller that turns
//! tool targets into joint targets within the joints' limits (`motion_limits`), away from
//! singularities (`singularity`) and obstacles (`guard`). Nothing here simulates: the
//! world stage builds its bodies from the same description.

mod config;
mod controller;
mod error;
mod ik;
mod kinematics;
mod model;
mod urdf;

mod motion_limits;
mod singularity;

mod add_on;
mod clearance;
mod draft;
mod guard;
mod slide;
mod tool_point;
pub use add_on::TCP;
pub use clearance::{ClearanceModel, MeshProxy, Nearest, Obstacle, Pair};
pub use config::{GripperConfig, MotorConfig, OriginConfig, RobotConfig};
pub use controller::{ArmController, ControlOutput, GripperCommand};
pub use draft::draft_config;
pub use error::{
    ConfigProblem, FingerProblem, MeshProblem, RobotError, ToolPointProblem, UrdfProblem,
    ValueProblem,
};
pub use guard::{Guard, GuardConfig, MAX_SUBSTEP};
pub use ik::{IkMode, IkOptions, IkSolution, IkSolver, IkStatus, IkWeights};
pub use kinematics::Chain;
pub use model::{Joint, JointKind, JointLimits, Link, Mimic, Pose, RobotModel};
pub use motion_limits::MotionLimitsConfig;
pub use singularity::{MAX_DAMPING, SingularityConfig, inverse_condition};
pub use tool_point::{DerivedTool, fill_tool_point, tool_point_from_fingers};
pub use urdf::{
    MAX_LINKS, MAX_MESH_BYTES, MAX_URDF_BYTES, MAX_XML_DEPTH, PackagePaths, Urdf, Visuals,
    XmlLimitError,
};

use std::path::{Path, PathBuf};

/// The default robot, embedded so `glovetwin demo` runs from anywhere.
pub const DEFAULT_URDF: &str = include_str!("../../robots/assist6/assist6.urdf");
/// The config of the embedded default robot, matching [`DEFAULT_URDF`].
pub const DEFAULT_CONFIG: &str = include_str!("../../robots/assist6/assist6.toml");

/// A URDF with its config, validated together: everything the later stages need.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The validated URDF: the kinematic model, and the description the physics builds from.
    pub urdf: Urdf,
    /// The config, validated against `urdf`.
    pub config: RobotConfig,
    /// The arm's chain from `base_link` to the tool centre point (tool offset included), in
    /// `arm_joints` order.
    pub chain: Chain,
    /// Where the tool point came from when the config named no tool link (see
    /// `tool_point`).
    pub derived_tool: Option<tool_point::DerivedTool>,
}

impl Robot {
    /// The embedded default arm (assist6).
    pub fn default_arm() -> Result<Self, RobotError> {
        let urdf = Urdf::from_str(
            DEFAULT_URDF,
            "assist6.urdf (embedded)",
            Path::new("."),
            &PackagePaths::default(),
        )?;
        let config = RobotConfig::from_toml(DEFAULT_CONFIG, "assist6.toml (embedded)")?;
        Self::new(urdf, config, "assist6.toml (embedded)")
    }

    /// Loads a robot from files. With no URDF, the config's `urdf` entry is used; with no config,
    /// `NAME.toml` beside the URDF.
    pub fn load(
        urdf_path: Option<&Path>,
        config_path: Option<&Path>,
        extra_packages: &[PathBuf],
    ) -> Result<Self, RobotError> {
        let config_path: PathBuf = match (config_path, urdf_path) {
            (Some(c), _) => c.to_path_buf(),
            (None, Some(u)) => u.with_extension("toml"),
            (None, None) => {
                return Err(RobotError::Config {
                    origin: "command line".into(),
                    problem: ConfigProblem::NothingGiven,
                });
            }
        };
        let config = RobotConfig::from_file(&config_path)?;
        let urdf_path = match (urdf_path, &config.urdf) {
            (Some(u), _) => u.to_path_buf(),
            (None, Some(u)) => u.clone(),
            (None, None) => {
                return Err(RobotError::Config {
                    origin: config_path.display().to_string(),
                    problem: ConfigProblem::NoUrdf,
                });
            }
        };
        let packages = PackagePaths {
            packages: config.packages.clone(),
            roots: extra_packages.to_vec(),
        }
        .with_env();
        let urdf = read_urdf(&urdf_path, &packages, Visuals::Required, &config.gripper)?;
        Self::new(urdf, config, &config_path.display().to_string())
    }

    /// Validates `config` against `urdf` (`config_origin` names the config in errors) and builds
    /// the arm's chain.
    pub fn new(
        urdf: Urdf,
        mut config: RobotConfig,
        config_origin: &str,
    ) -> Result<Self, RobotError> {
        let derived_tool = tool_point::fill_tool_point(&urdf, &mut config, config_origin)?;
        config.validate(&urdf.model, config_origin)?;
        let chain = Chain::from_config(&urdf.model, &config)?;
        Ok(Self {
            urdf,
            config,
            chain,
            derived_tool,
        })
    }

    /// The URDF's kinematic tree.
    pub fn model(&self) -> &RobotModel {
        &self.urdf.model
    }

    /// The model's independent joint vector (in [`RobotModel::dof_names`] order) for arm
    /// joint values in `arm_joints` order and finger values in `finger_joints` order; other
    /// joints stay at zero.
    pub fn dof_vector(&self, arm: &[f64], fingers: &[f64]) -> Vec<f64> {
        let value = |name: &str| {
            let find = |names: &[String], values: &[f64]| {
                names
                    .iter()
                    .position(|n| n == name)
                    .and_then(|i| values.get(i).copied())
            };
            find(&self.config.arm_joints, arm)
                .or_else(|| find(&self.config.finger_joints, fingers))
                .unwrap_or(0.0)
        };
        self.model().dof_names().into_iter().map(value).collect()
    }
}

/// Reads a URDF file, with the project's gripper mounted into it where `gripper` says so
/// (`add_on`).
pub fn read_urdf(
    path: &Path,
    packages: &PackagePaths,
    visuals: Visuals,
    gripper: &GripperConfig,
) -> Result<Urdf, RobotError> {
    if gripper.mount.is_none() {
        return Urdf::from_file_with(path, packages, visuals);
    }
    let origin = path.display().to_string();
    let text = add_on::splice(&Urdf::read_text(path)?, gripper, &origin)?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    Urdf::from_str_with(&text, &origin, base_dir, packages, visuals)
}
