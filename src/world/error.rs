//! Why a world cannot be built: a scene setting (named as a scene file writes it) or the robot
//! (the joint or link at fault).

use crate::robot::RobotError;

/// Why a world could not be built: a scene setting or the robot, each naming the field or the
/// joint at fault.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A scene setting the physics cannot run with.
    #[error("scene: {field} {problem}")]
    Scene {
        /// The setting (or settings) at fault, as written in a scene file (`ball.mass`,
        /// `safety.margin`, `length_unit and contact_hz`, …).
        field: String,
        /// What is wrong with it.
        problem: SceneProblem,
    },
    /// More keep-out volumes than [`MAX_KEEP_OUTS`](super::keep_out::MAX_KEEP_OUTS).
    #[error("scene: {count} keep_out volumes, over the limit of {limit}")]
    TooManyKeepOuts {
        /// The volumes given.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// A keep-out volume the guard cannot use.
    #[error("scene: keep_out '{name}': {problem}")]
    KeepOut {
        /// The volume's name.
        name: String,
        /// What is wrong with it.
        problem: SceneProblem,
    },
    /// A `[placement]` whose radii or bearing are out of order or range.
    #[error(
        "scene: placement needs 0 <= min_radius < max_radius and max_bearing within 0..pi (got {min_radius}, {max_radius}, {max_bearing})"
    )]
    Placement {
        /// `min_radius` as given (m).
        min_radius: f64,
        /// `max_radius` as given (m).
        max_radius: f64,
        /// `max_bearing` as given (rad).
        max_bearing: f64,
    },
    /// No ball placement in which the robot can perform the scenario.
    #[error(
        "{robot} cannot perform the scenario anywhere straight ahead of its base over the table (check its home pose and the scene's base_xyz), or set [placement] in the scene"
    )]
    NoPlacement {
        /// The robot's name.
        robot: String,
    },
    /// The robot's model cannot be posed (its home, its base link's place).
    #[error("robot cannot be placed in the world: {0}")]
    Robot(#[source] RobotError),
    /// The config's `base_link` is not a link of the robot.
    #[error("robot cannot be placed in the world: no base link '{link}'")]
    NoBaseLink {
        /// The config's `base_link`.
        link: String,
    },
    /// The config's `base_link` hangs below movable joints of the URDF's root.
    #[error(
        "robot cannot be placed in the world: base_link '{link}' sits below movable joints of the URDF root; mount the arm at its root or at a link rigidly attached to it"
    )]
    BaseBelowJoints {
        /// The config's `base_link`.
        link: String,
    },
    /// A movable joint rapier did not build as a multibody joint.
    #[error(
        "robot cannot be placed in the world: joint '{joint}' did not become a multibody joint"
    )]
    NotMultibody {
        /// The joint.
        joint: String,
    },
    /// An arm or finger joint of the config that is fixed, a mimic or not in the URDF.
    #[error("robot cannot be placed in the world: joint '{joint}' is not an independent joint")]
    NotIndependent {
        /// The joint, as the config names it.
        joint: String,
    },
    /// A mimic joint whose leader rapier placed in another multibody.
    #[error(
        "robot cannot be placed in the world: mimic joint '{joint}' and its leader '{leader}' are not in one multibody"
    )]
    MimicApart {
        /// The mimic joint.
        joint: String,
        /// Its leader.
        leader: String,
    },
}

/// What is wrong with one scene setting ([`WorldError::Scene`] names it).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SceneProblem {
    /// NaN or infinite.
    #[error("must be finite")]
    NotFinite,
    /// Some number of a keep-out volume is NaN or infinite.
    #[error("every number must be finite")]
    NumbersNotFinite,
    /// Zero or negative where only a positive value makes sense.
    #[error("must be positive")]
    NotPositive,
    /// A keep-out box's size or a capsule's radius is zero or negative.
    #[error("sizes and radius must be positive")]
    SizesNotPositive,
    /// A ball radius or mass that is zero or negative.
    #[error("radius and mass must be positive")]
    BallNotPositive,
    /// A solver iteration count of zero.
    #[error("must be at least 1")]
    Zero,
    /// Two balls closer than a diameter: they would start inside each other.
    #[error("a ball at ({:.3}, {:.3}) is {apart:.3} m from another, under a diameter", at[0], at[1])]
    Overlapping {
        /// The place of the later ball of the two.
        at: [f64; 2],
        /// How far apart their centres are (m).
        apart: f64,
    },
    /// A count over its limit.
    #[error("{count} is over the limit of {limit}")]
    OverLimit {
        /// The count given.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// A negative friction or restitution.
    #[error("{0} is negative")]
    Negative(f64),
    /// A restitution over 1.
    #[error("{0} is over 1 (a bounce would gain energy)")]
    GainsEnergy(f64),
    /// Outside its range (the value is not repeated: `physics_hz`).
    #[error("must be within {range}")]
    Outside {
        /// The range accepted, with its unit.
        range: &'static str,
    },
    /// A value outside its range.
    #[error("{value} must be within {range}")]
    OutOfRange {
        /// The value given.
        value: f64,
        /// The range accepted, with its unit and what its ends mean.
        range: &'static str,
    },
    /// A guard distance outside `0..=limit` m.
    #[error("{value} must be within 0..{limit} m")]
    Distance {
        /// The value given (m).
        value: f64,
        /// [`MAX_SAFETY_DISTANCE`](super::keep_out::MAX_SAFETY_DISTANCE).
        limit: f64,
    },
    /// `singular_hold` at or above `singular_slow`.
    #[error("{value} must be within 0..singular_slow ({slow})")]
    AboveSlow {
        /// `singular_hold` as given.
        value: f64,
        /// `singular_slow` as given.
        slow: f64,
    },
}

impl WorldError {
    /// A [`WorldError::Scene`] for `field`.
    pub(crate) fn scene(field: impl Into<String>, problem: SceneProblem) -> Self {
        Self::Scene {
            field: field.into(),
            problem,
        }
    }
}
