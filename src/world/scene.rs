//! What the world holds besides the arm: where the arm is mounted, the table, the ball, and the
//! physics settings. Plain data with defaults, loadable from TOML.

use serde::{Deserialize, Serialize};

use super::keep_out::{KeepOut, MAX_KEEP_OUTS, SafetyConfig};
use super::{SceneProblem, WorldError};
use crate::robot::{OriginConfig, Pose};

/// Radius of the pedestal under a raised base (m; see [`SceneConfig::pedestal`]).
pub const PEDESTAL_RADIUS: f64 = 0.07;

/// Most solver (and PGS) iterations per physics step accepted. The default is 1 and 4; each
/// is a full pass over the contacts and the arm's joints, so 1e9 of them never finished.
pub const MAX_ITERATIONS: usize = 1000;
/// Most other balls a scene holds besides the ball.
pub const MAX_OTHER_BALLS: usize = 8;

/// The world's physics settings and layout; every field has a default (TOML sets only what it
/// changes), and [`SceneConfig::validate`] rejects values the physics cannot run with.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// Physics rate (Hz). The control loop runs at its own, lower rate.
    pub physics_hz: f64,
    /// Solver substeps per step (rapier's `num_solver_iterations`). Each one rebuilds the arm's
    /// joint-space mass matrix, which dominates the step time.
    pub solver_iterations: usize,
    /// Velocity (PGS) iterations inside each substep: cheaper than substeps, since the mass
    /// matrix is reused.
    pub pgs_iterations: usize,
    /// rapier's `length_unit`: the typical size of the moving objects (m). It scales the allowed
    /// penetration (0.5 % of it), the contact prediction distance and the corrective velocity;
    /// rapier's default of 1 m allows 5 mm of overlap, too much for a 7 cm ball in 12 mm pads.
    pub length_unit: f64,
    /// Natural frequency of the soft contact constraints (Hz; rapier's default is 30).
    pub contact_hz: f64,
    /// Gravity along the world z axis (m/s²; negative: down).
    pub gravity: f64,
    /// Where the arm's base link sits in the world (Z up, floor at z = 0).
    pub base_xyz: [f64; 3],
    /// The base link's orientation in the world: URDF roll, pitch, yaw (rad, fixed axes).
    pub base_rpy: [f64; 3],
    /// The table the ball rests on.
    pub table: TableConfig,
    /// The ball to grasp.
    pub ball: BallConfig,
    /// Other balls like the ball, resting on the table at these places (x, y in the world):
    /// objects a user might head for instead, which the grasp assist must tell apart. They are
    /// real, graspable bodies, but only the ball's grasp is the session's (at most
    /// [`MAX_OTHER_BALLS`], none by default).
    pub other_balls: Vec<[f64; 2]>,
    /// Where `demo --seed` may place the ball: an annulus sector around the arm's base. When
    /// the scene sets none, the session finds the robot's own (sampled with its IK over the
    /// scenario: `world::workspace`).
    pub placement: Option<PlacementConfig>,
    /// Coulomb friction coefficient of the arm's links and finger pads.
    pub arm_friction: f64,
    /// How two surfaces' friction coefficients combine at a contact (see [`FrictionCombine`]).
    pub friction_combine: FrictionCombine,
    /// The guard that keeps the arm's links clear of the table, the floor, the pedestal and
    /// the keep-outs, and of each other (`robot::guard`).
    pub safety: SafetyConfig,
    /// Volumes the arm must stay out of (the person's body, a wheelchair); not simulated.
    pub keep_out: Vec<KeepOut>,
    /// The share of the arm's own weight its joint controllers cancel, 0..=1. Real assistive
    /// and collaborative arms (JACO, xArm, Panda) compensate gravity with their dynamic
    /// model; 1 (the default) is that model exact, the arm's links weightless to its motors
    /// (the ball and what it presses on still weigh). With 0 the PD motors alone hold the arm
    /// up and sag under it: a heavy hand (the Panda's) then rests on the table 5 mm below
    /// targets the clearance guard keeps 5 mm above it. Recordings before layout version 8
    /// had none, and resimulate so.
    pub gravity_compensation: f64,
}

/// The part of the table `demo --seed` draws ball places from: between two radii of the arm's
/// base axis, within a bearing either side of straight ahead (its x axis in the world). The
/// defaults are assist6's top-down workspace; an arm of another reach sets its own.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlacementConfig {
    /// Nearest ball place to the base axis (m).
    pub min_radius: f64,
    /// Farthest (m).
    pub max_radius: f64,
    /// Widest bearing either side of straight ahead (rad).
    pub max_bearing: f64,
}

impl Default for PlacementConfig {
    fn default() -> Self {
        // Where a top-down grasp stays inside assist6's workspace.
        Self {
            min_radius: 0.36,
            max_radius: 0.58,
            max_bearing: 0.9,
        }
    }
}

/// How the friction coefficients of two surfaces in contact combine into the contact's.
///
/// rapier gives each collider a rule and uses the stronger of the two (average < min <
/// multiply < max); glovetwin gives every collider the same one, so every pair combines the
/// same way. With `min` every coefficient in the scene means what it says: the ball's grip in
/// the pads is `min(ball.friction, arm_friction)`, on the table `min(ball.friction,
/// table.friction)`. With `average` (rapier's default, and this project's before recordings of
/// description version 3) a slippery ball in rubber pads grips at half the pads' coefficient:
/// `ball.friction = 0.1` held a 2 kg ball under 18 N per finger, where the textbook
/// (2 · 0.1 · 18 N = 3.7 N against 19.6 N of weight) says it slips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionCombine {
    /// The lower of the two coefficients.
    #[default]
    Min,
    /// Their mean: how recordings made before description version 3 resimulate.
    Average,
}

/// The table: a fixed box in the world frame.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TableConfig {
    /// Centre of the table top's box (m).
    pub center: [f64; 3],
    /// Full extent of the box along world x, y, z (m; all positive).
    pub size: [f64; 3],
    /// Coulomb friction coefficient of its surfaces (combined with the other surface's by
    /// [`SceneConfig::friction_combine`]).
    pub friction: f64,
    /// Restitution (bounciness, 0–1) of its surfaces.
    pub restitution: f64,
}

/// The graspable ball: a dynamic rigid sphere with CCD, starting at rest on the table.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallConfig {
    /// Radius (m; positive).
    pub radius: f64,
    /// Mass (kg; positive).
    pub mass: f64,
    /// Coulomb friction coefficient of its surface: with the default `friction_combine = "min"`,
    /// the grip in the pads is `min(ball.friction, arm_friction)`.
    pub friction: f64,
    /// Restitution (bounciness, 0–1); a contact with the ball uses the lower of the two
    /// surfaces' restitutions.
    pub restitution: f64,
    /// Coefficient of rolling resistance on the table and the floor (0–1; 0 turns it off),
    /// which rapier does not have: a couple of this × the normal force × the radius opposes
    /// the ball's roll, so a solid ball rolling at v stops within v² · 1.4 / (2 · this · g).
    /// Without it a ball a pad nudged rolled on for more than 10 s.
    pub rolling_resistance: f64,
    /// Where the ball rests on the table (x, y in the world).
    pub position: [f64; 2],
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            physics_hz: 500.0,
            solver_iterations: 1,
            pgs_iterations: 4,
            length_unit: 0.1,
            contact_hz: 480.0,
            gravity: -9.81,
            base_xyz: [0.0, 0.0, 0.74],
            base_rpy: [0.0, 0.0, 0.0],
            table: TableConfig::default(),
            ball: BallConfig::default(),
            other_balls: Vec::new(),
            placement: None,
            arm_friction: 1.0,
            friction_combine: FrictionCombine::Min,
            safety: SafetyConfig::default(),
            keep_out: Vec::new(),
            gravity_compensation: 1.0,
        }
    }
}

impl Default for TableConfig {
    fn default() -> Self {
        // A 0.8 m × 1.2 m table in front of the arm, from 0.15 m to 0.95 m ahead of the base,
        // its top at z = 0.72 m (2 cm below the base).
        Self {
            center: [0.55, 0.0, 0.70],
            size: [0.8, 1.2, 0.04],
            friction: 0.5,
            restitution: 0.3,
        }
    }
}

impl Default for BallConfig {
    fn default() -> Self {
        // A 7 cm rubber ball of 80 g.
        Self {
            radius: 0.035,
            mass: 0.08,
            friction: 0.9,
            restitution: 0.5,
            // Chosen, not measured: a soft ball loses energy to hysteresis where it touches,
            // so its rolling resistance is high as rolling resistances go (a steel ball on
            // steel is near 0.001). At 0.02, rolling at 10 cm/s it stops within 4 cm.
            rolling_resistance: 0.02,
            position: [0.45, 0.0],
        }
    }
}

impl SceneConfig {
    /// Where the arm's base link sits in the world frame, from `base_xyz` and `base_rpy`.
    pub fn world_from_base(&self) -> Pose {
        OriginConfig {
            xyz: self.base_xyz,
            rpy: self.base_rpy,
        }
        .pose()
    }

    /// rapier's combine rule for [`SceneConfig::friction_combine`], given to every collider.
    pub fn friction_rule(&self) -> rapier3d::prelude::CoefficientCombineRule {
        match self.friction_combine {
            FrictionCombine::Min => rapier3d::prelude::CoefficientCombineRule::Min,
            FrictionCombine::Average => rapier3d::prelude::CoefficientCombineRule::Average,
        }
    }

    /// The pedestal under a raised base (more than 5 cm above the floor), as the renderer
    /// draws it and the guard keeps clear of: a cylinder from the floor to the base, of
    /// [`PEDESTAL_RADIUS`]. Its centre (world frame) and height (m). Not simulated.
    pub fn pedestal(&self) -> Option<([f64; 3], f64)> {
        let base = self.world_from_base().translation.vector;
        (base.z > 0.05).then(|| ([base.x, base.y, 0.5 * base.z], base.z))
    }

    /// Height of the table's top surface in the world (m).
    pub fn table_top(&self) -> f64 {
        self.table.center[2] + self.table.size[2] / 2.0
    }

    /// The ball centre's height when resting on the table.
    pub fn ball_rest_z(&self) -> f64 {
        self.table_top() + self.ball.radius
    }

    /// Rejects settings the physics cannot run with, naming the field.
    pub fn validate(&self) -> Result<(), WorldError> {
        let bad = |field: &str, problem| Err(WorldError::scene(field, problem));
        let all = [
            ("physics_hz", self.physics_hz),
            ("gravity", self.gravity),
            ("length_unit", self.length_unit),
            ("contact_hz", self.contact_hz),
            ("ball.radius", self.ball.radius),
            ("ball.mass", self.ball.mass),
            ("ball.friction", self.ball.friction),
            ("ball.restitution", self.ball.restitution),
            ("ball.rolling_resistance", self.ball.rolling_resistance),
            ("table.friction", self.table.friction),
            ("table.restitution", self.table.restitution),
            ("arm_friction", self.arm_friction),
            ("gravity_compensation", self.gravity_compensation),
        ];
        for (name, v) in all {
            if !v.is_finite() {
                return bad(name, SceneProblem::NotFinite);
            }
        }
        let vectors = [
            self.base_xyz,
            self.base_rpy,
            self.table.center,
            self.table.size,
        ];
        if vectors
            .iter()
            .flatten()
            .chain(&self.ball.position)
            .any(|v| !v.is_finite())
        {
            return bad("positions and sizes", SceneProblem::NotFinite);
        }
        if !(50.0..=20_000.0).contains(&self.physics_hz) {
            return bad(
                "physics_hz",
                SceneProblem::Outside {
                    range: "50..20000 Hz",
                },
            );
        }
        if self.length_unit <= 0.0 || self.contact_hz <= 0.0 {
            return bad("length_unit and contact_hz", SceneProblem::NotPositive);
        }
        if self.ball.radius <= 0.0 || self.ball.mass <= 0.0 {
            return bad("ball", SceneProblem::BallNotPositive);
        }
        if self.table.size.iter().any(|&s| s <= 0.0) {
            return bad("table.size", SceneProblem::NotPositive);
        }
        if self.solver_iterations == 0 || self.pgs_iterations == 0 {
            return bad("solver_iterations and pgs_iterations", SceneProblem::Zero);
        }
        // Each iteration is a full solver pass per step: 1e9 of them never finished.
        for (name, n) in [
            ("solver_iterations", self.solver_iterations),
            ("pgs_iterations", self.pgs_iterations),
        ] {
            if n > MAX_ITERATIONS {
                return bad(
                    name,
                    SceneProblem::OverLimit {
                        count: n,
                        limit: MAX_ITERATIONS,
                    },
                );
            }
        }
        // A negative friction or restitution made the world blow up a few steps in.
        for (name, v) in [
            ("ball.friction", self.ball.friction),
            ("table.friction", self.table.friction),
            ("arm_friction", self.arm_friction),
            ("ball.restitution", self.ball.restitution),
            ("table.restitution", self.table.restitution),
        ] {
            if v < 0.0 {
                return bad(name, SceneProblem::Negative(v));
            }
        }
        if !(0.0..=1.0).contains(&self.ball.rolling_resistance) {
            return bad(
                "ball.rolling_resistance",
                SceneProblem::OutOfRange {
                    value: self.ball.rolling_resistance,
                    range: "0..=1 (0: none; a soft ball on a table is about 0.02)",
                },
            );
        }
        if !(0.0..=1.0).contains(&self.gravity_compensation) {
            return bad(
                "gravity_compensation",
                SceneProblem::OutOfRange {
                    value: self.gravity_compensation,
                    range: "0..=1 (0: none, 1: the arm's whole weight)",
                },
            );
        }
        if let Some(p) = &self.placement {
            p.validate()?;
        }
        self.validate_other_balls()?;
        for (name, v) in [
            ("ball.restitution", self.ball.restitution),
            ("table.restitution", self.table.restitution),
        ] {
            if v > 1.0 {
                return bad(name, SceneProblem::GainsEnergy(v));
            }
        }
        self.validate_safety()
    }

    /// At most [`MAX_OTHER_BALLS`], finite, none overlapping the ball or another.
    fn validate_other_balls(&self) -> Result<(), WorldError> {
        let bad = |problem| Err(WorldError::scene("other_balls", problem));
        if self.other_balls.len() > MAX_OTHER_BALLS {
            return bad(SceneProblem::OverLimit {
                count: self.other_balls.len(),
                limit: MAX_OTHER_BALLS,
            });
        }
        if self.other_balls.iter().flatten().any(|v| !v.is_finite()) {
            return bad(SceneProblem::NumbersNotFinite);
        }
        let places: Vec<[f64; 2]> = std::iter::once(self.ball.position)
            .chain(self.other_balls.iter().copied())
            .collect();
        for (i, a) in places.iter().enumerate() {
            for b in &places[i + 1..] {
                let apart = (a[0] - b[0]).hypot(a[1] - b[1]);
                if apart < 2.0 * self.ball.radius {
                    return bad(SceneProblem::Overlapping { at: *b, apart });
                }
            }
        }
        Ok(())
    }

    /// The places of every ball, the ball first, then [`SceneConfig::other_balls`].
    pub fn ball_places(&self) -> Vec<[f64; 2]> {
        std::iter::once(self.ball.position)
            .chain(self.other_balls.iter().copied())
            .collect()
    }

    /// The guard's distances and the keep-outs (at most [`MAX_KEEP_OUTS`]).
    fn validate_safety(&self) -> Result<(), WorldError> {
        self.safety.validate()?;
        if self.keep_out.len() > MAX_KEEP_OUTS {
            return Err(WorldError::TooManyKeepOuts {
                count: self.keep_out.len(),
                limit: MAX_KEEP_OUTS,
            });
        }
        for k in &self.keep_out {
            k.validate()?;
        }
        Ok(())
    }
}

impl PlacementConfig {
    /// Radii and bearing in range: `0 <= min_radius < max_radius`, `max_bearing` in `0..=π`.
    pub fn validate(&self) -> Result<(), WorldError> {
        let p = self;
        if ![p.min_radius, p.max_radius, p.max_bearing]
            .iter()
            .all(|v| v.is_finite())
            || p.min_radius < 0.0
            || p.min_radius >= p.max_radius
            || !(0.0..=std::f64::consts::PI).contains(&p.max_bearing)
        {
            return Err(WorldError::Placement {
                min_radius: p.min_radius,
                max_radius: p.max_radius,
                max_bearing: p.max_bearing,
            });
        }
        Ok(())
    }
}
