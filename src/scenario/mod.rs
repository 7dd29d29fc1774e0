//! Scripted hand motion: timed tool waypoints and gripper commands, as data.
//!
//! This is the stand-in for the glove until the inertial stage exists, and later the script the
//! synthetic glove plays: the same waypoints describe where the hand goes. A scenario is
//! relative to an anchor (the ball's starting place), so one script serves every ball position.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::geometry::Pose;
use crate::teleop::{GripperCommand, IkWeights};

/// The embedded default scenario (reach for the ball, grasp it, lift it), as TOML.
pub const DEFAULT_SCENARIO: &str = include_str!("../../assets/scenarios/reach-grasp-lift.toml");

/// Why a scenario cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario TOML does not parse.
    #[error("scenario {origin}: {source}")]
    Parse {
        /// The scenario at fault: its path, or the name of an embedded one.
        origin: String,
        /// The TOML reader's error, with its line and column.
        source: toml::de::Error,
    },
    /// The waypoints are inconsistent.
    #[error("scenario {origin}: {problem}")]
    Invalid {
        /// The scenario at fault: its path, or the name of an embedded one.
        origin: String,
        /// What is wrong.
        problem: ScenarioProblem,
    },
}

/// What is wrong with a scenario's waypoints; a waypoint's problem names it by its `phase`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioProblem {
    /// No waypoint at all.
    #[error("no waypoints")]
    NoWaypoints,
    /// More waypoints than [`MAX_WAYPOINTS`].
    #[error("{count} waypoints, over the limit of {limit}")]
    TooManyWaypoints {
        /// Waypoints given.
        count: usize,
        /// [`MAX_WAYPOINTS`].
        limit: usize,
    },
    /// The last waypoint is past [`MAX_DURATION_S`].
    #[error("the last waypoint at {last} s is past the {limit} s a scenario may last")]
    TooLong {
        /// The last waypoint's time (s).
        last: f64,
        /// [`MAX_DURATION_S`].
        limit: f64,
    },
    /// A time that is not finite, or earlier than the waypoint's before it.
    #[error("waypoint '{phase}': times must be finite and non-decreasing")]
    Time {
        /// The waypoint's phase.
        phase: String,
    },
    /// Both `home = true` and `at`.
    #[error("waypoint '{phase}': both `home` and `at`")]
    HomeAndAt {
        /// The waypoint's phase.
        phase: String,
    },
    /// Neither `home = true` nor `at`.
    #[error("waypoint '{phase}': needs `at` or `home = true`")]
    NoPlace {
        /// The waypoint's phase.
        phase: String,
    },
    /// An `at` with a number that is not finite.
    #[error("waypoint '{phase}': `at` is not finite")]
    AtNotFinite {
        /// The waypoint's phase.
        phase: String,
    },
}

/// Longest a scenario may last (s): a synthetic glove generates every sample of it up front
/// (at 200 Hz, an hour is 720 000 samples).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Most waypoints in one scenario. A scripted motion has tens; a million once took 3.2 GB.
pub const MAX_WAYPOINTS: usize = 100_000;

/// A scripted hand motion: timed tool waypoints relative to an anchor, with gripper commands.
/// Validated on load: at least one waypoint, times finite and non-decreasing.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The scenario's name; labels the session that plays it.
    pub name: String,
    /// Leave the tool's rotation about the vertical to the IK.
    #[serde(default)]
    pub yaw_free: bool,
    /// The waypoints in time order (TOML `[[waypoint]]` tables); never empty.
    #[serde(rename = "waypoint")]
    pub waypoints: Vec<Waypoint>,
}

/// Where the tool is at one instant of a scenario, and what the gripper does from then on.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time of arrival (s from the start).
    pub t: f64,
    /// A label for the stretch that starts here (`approach`, `hover`, …); every target sampled
    /// until the next waypoint carries it.
    pub phase: String,
    /// Tool position relative to the anchor, in world axes (m).
    #[serde(default)]
    pub at: Option<[f64; 3]>,
    /// The arm's home tool pose instead of `at`.
    #[serde(default)]
    pub home: bool,
    /// The gripper command from this waypoint until the next.
    pub gripper: GripperCommand,
}

/// Where the tool should be at one instant, in the world frame.
#[derive(Clone, Debug)]
pub struct ToolTarget {
    /// The tool pose in the world frame, on a minimum-jerk path between waypoints; pointing
    /// straight down at `at` waypoints.
    pub world_from_tool: Pose,
    /// How much each axis matters: full, or the yaw about the vertical left free when the
    /// scenario is `yaw_free`.
    pub weights: IkWeights,
    /// The gripper command of the latest waypoint reached (the first one before the start).
    pub gripper: GripperCommand,
    /// The `phase` of the latest waypoint reached (the first one before the start).
    pub phase: String,
}

impl Scenario {
    /// The embedded reach-grasp-lift scenario, [`DEFAULT_SCENARIO`].
    pub fn default_scenario() -> Result<Self, ScenarioError> {
        Self::from_toml(DEFAULT_SCENARIO, "reach-grasp-lift (embedded)")
    }

    /// Parses and validates scenario TOML; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let scenario: Self = toml::from_str(text).map_err(|source| ScenarioError::Parse {
            origin: origin.to_string(),
            source,
        })?;
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// Checks the waypoints (`origin` names the scenario in the error): at least one, times
    /// finite, non-decreasing and within [`MAX_DURATION_S`], each with `at` or `home`, `at`
    /// finite. Files are checked when loaded; a recorded scenario is checked again before a
    /// session runs it.
    pub fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        let err = |problem| {
            Err(ScenarioError::Invalid {
                origin: origin.to_string(),
                problem,
            })
        };
        if self.waypoints.is_empty() {
            return err(ScenarioProblem::NoWaypoints);
        }
        if self.waypoints.len() > MAX_WAYPOINTS {
            return err(ScenarioProblem::TooManyWaypoints {
                count: self.waypoints.len(),
                limit: MAX_WAYPOINTS,
            });
        }
        if self.duration() > MAX_DURATION_S {
            return err(ScenarioProblem::TooLong {
                last: self.duration(),
                limit: MAX_DURATION_S,
            });
        }
        let mut last = f64::NEG_INFINITY;
        for w in &self.waypoints {
            let phase = || w.phase.clone();
            if !w.t.is_finite() || w.t < last {
                return err(ScenarioProblem::Time { phase: phase() });
            }
            last = w.t;
            match (w.home, w.at) {
                (true, Some(_)) => return err(ScenarioProblem::HomeAndAt { phase: phase() }),
                (false, None) => return err(ScenarioProblem::NoPlace { phase: phase() }),
                (false, Some(at)) if at.iter().any(|v| !v.is_finite()) => {
                    return err(ScenarioProblem::AtNotFinite { phase: phase() });
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The time of the last waypoint (s from the start): when the script ends.
    pub fn duration(&self) -> f64 {
        self.waypoints.last().map(|w| w.t).unwrap_or(0.0)
    }

    /// Every gripper command replaced by `open`: the "gripper never closes" variant.
    pub fn never_closing(mut self) -> Self {
        for w in &mut self.waypoints {
            w.gripper = GripperCommand::Open;
        }
        self
    }
}

/// A scenario bound to one world: anchor and home pose known, so it can be sampled.
#[derive(Clone, Debug)]
pub struct ScriptedDriver {
    scenario: Scenario,
    world_from_anchor: Vector3<f64>,
    world_from_home_tool: Pose,
}

/// Tool pointing straight down (tool z = world −z).
fn top_down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

/// Minimum-jerk time scaling: zero velocity and acceleration at both ends.
fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

impl ScriptedDriver {
    /// Binds `scenario` to a world: `anchor` is the world position that waypoints' `at` is
    /// relative to (the ball's start, at its centre height), `world_from_home_tool` the arm's
    /// home tool pose.
    pub fn new(scenario: Scenario, anchor: Vector3<f64>, world_from_home_tool: Pose) -> Self {
        Self {
            scenario,
            world_from_anchor: anchor,
            world_from_home_tool,
        }
    }

    /// The same script anchored `offset` (m, world axes) away: where a hand that misjudges
    /// the anchor goes (an imprecise user's aim).
    pub fn shifted(&self, offset: Vector3<f64>) -> Self {
        Self {
            world_from_anchor: self.world_from_anchor + offset,
            ..self.clone()
        }
    }

    /// The scenario being played.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The tool pose (world) and gripper command at each waypoint, in order.
    pub fn waypoint_targets(&self) -> Vec<(f64, Pose, GripperCommand)> {
        self.scenario
            .waypoints
            .iter()
            .map(|w| (w.t, self.pose_of(w), w.gripper))
            .collect()
    }

    fn pose_of(&self, w: &Waypoint) -> Pose {
        match w.at {
            Some(at) if !w.home => Pose::from_parts(
                Translation3::from(self.world_from_anchor + Vector3::from(at)),
                top_down(),
            ),
            _ => self.world_from_home_tool,
        }
    }

    /// The tool target at time `t` (clamped to the scenario's span).
    pub fn sample(&self, t: f64) -> ToolTarget {
        let wps = &self.scenario.waypoints;
        let next = wps.iter().position(|w| w.t > t).unwrap_or(wps.len());
        let (pose, current) = if next == 0 {
            (self.pose_of(&wps[0]), &wps[0])
        } else if next == wps.len() {
            let last = &wps[wps.len() - 1];
            (self.pose_of(last), last)
        } else {
            let (a, b) = (&wps[next - 1], &wps[next]);
            let s = min_jerk((t - a.t) / (b.t - a.t));
            let (pa, pb) = (self.pose_of(a), self.pose_of(b));
            let translation = pa.translation.vector.lerp(&pb.translation.vector, s);
            let rotation = pa
                .rotation
                .try_slerp(&pb.rotation, s, 1e-9)
                .unwrap_or(pb.rotation);
            (
                Pose::from_parts(Translation3::from(translation), rotation),
                a,
            )
        };
        let weights = if self.scenario.yaw_free {
            // Rotation about the tool's own z (the vertical, when pointing down) is free.
            IkWeights {
                position: [1.0; 3],
                rotation: [1.0, 1.0, 0.0],
            }
        } else {
            IkWeights::FULL
        };
        ToolTarget {
            world_from_tool: pose,
            weights,
            gripper: current.gripper,
            phase: current.phase.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn driver() -> ScriptedDriver {
        let scenario = Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"));
        ScriptedDriver::new(
            scenario,
            Vector3::new(0.5, 0.1, 0.755),
            Pose::translation(0.3, 0.0, 1.0),
        )
    }

    #[test]
    fn waypoints_are_hit_exactly_and_motion_is_smooth() {
        let d = driver();
        let at = |t| d.sample(t).world_from_tool.translation.vector;
        assert!((at(0.0) - Vector3::new(0.3, 0.0, 1.0)).norm() < 1e-12);
        assert!((at(4.0) - Vector3::new(0.5, 0.1, 0.755)).norm() < 1e-12);
        assert!((at(7.0) - Vector3::new(0.5, 0.1, 0.875)).norm() < 1e-12);
        // Minimum jerk: the speed at a waypoint is zero.
        assert!((at(4.0 + 1e-4) - at(4.0)).norm() < 1e-6);
        assert_eq!(d.sample(4.7).gripper, GripperCommand::Closed);
        assert_eq!(d.sample(4.4).gripper, GripperCommand::Open);
        assert_eq!(d.sample(99.0).phase, "end");
    }

    #[test]
    fn bad_scenarios_are_rejected_with_the_waypoint_named() {
        let text = "name='x'\n[[waypoint]]\nt=1.0\nphase='a'\nat=[0,0,0]\ngripper='open'\n[[waypoint]]\nt=0.5\nphase='b'\nat=[0,0,0]\ngripper='open'\n";
        let err = Scenario::from_toml(text, "t")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("'b'"), "{err}");
        let err = Scenario::from_toml(
            "name='x'\n[[waypoint]]\nt=0\nphase='p'\ngripper='open'\n",
            "t",
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
        assert!(err.contains("needs `at`"), "{err}");
        let e = Scenario::from_toml(text, "t").err();
        assert!(
            matches!(
                e,
                Some(ScenarioError::Invalid {
                    problem: ScenarioProblem::Time { ref phase },
                    ..
                }) if phase == "b"
            ),
            "{e:?}"
        );
        let e = Scenario::from_toml("name = 3", "t").err();
        assert!(matches!(e, Some(ScenarioError::Parse { .. })), "{e:?}");
    }
}
