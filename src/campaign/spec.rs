//! A campaign spec (TOML) and its expansion into trials.
//!
//! ```toml
//! name = "friction-sweep"
//! seed = 1                  # draws the ball places
//! places = 10               # ball places per combination, drawn in each robot's reach
//! robots = ["assist6"]      # or robot configs naming their URDF, or URDF paths with their
//!                           # config beside them; paths relative to the spec
//! inputs = ["glove"]        # direct, glove
//! recordings = []           # recorded sessions to re-run against each physics variation
//!
//! [scene]                   # each list is a dimension; left out: the default scene's value
//! ball_friction = [0.2, 0.5, 0.8]
//! table_friction = [0.5]
//! ball_radius = [0.03]
//! ball_mass = [0.05]
//!
//! [glove]                   # for `glove` inputs
//! profile = ["imu6-datasheet"]
//! estimator = ["full"]
//! noise_seeds = 2           # seeds 0, 1 (or `noise_seed = [...]`)
//! calibrated = [true]
//! error_scale = [1.0, 3.0]
//! latency = [0.0, 0.05]     # s
//! sample_loss = [0.0, 0.2]
//! user = ["healthy", "imprecise"]   # healthy, essential_tremor, parkinsonian_tremor,
//!                                   # imprecise, slow_weak
//! assist = [0.0, 1.0]       # grasp assist authority (0 off)
//! mode = ["position", "rate"]   # rate: a user who steers by tilting, watching the arm
//! closed_loop = [false, true]   # position: a user who watches the tool and corrects
//! scale = [1.0, 1.43]       # the mapping's translation scale (left out: 1)
//! ```
//!
//! `[scene] other_balls = [0, 2]` adds that many balls beside the ball (see
//! [`balls_beside`](crate::world::balls_beside)): the objects a grasp assist must tell apart.
//!
//! Trials are the product of every dimension, in a fixed order, numbered from 0; ball places
//! are drawn at plan time, so the manifest alone says what each trial is.

use std::path::Path;

use serde::Deserialize;

use super::trial::{DEFAULT_ROBOT, GloveTrial, Trial, TrialError, TrialInput, load_robot};
use super::{CampaignError, SpecProblem};
use crate::estimate::EstimatorKind;
use crate::glove::synthetic::UserModel;
use crate::scenario::Scenario;
use crate::session::GloveConditions;
use crate::teleop::TeleopMode;
use crate::world::SceneConfig;
use crate::world::{placement_for, random_ball_place};

/// Most trials one spec may expand to: a manifest line is ~400 bytes, so 10 MB of manifest.
pub const MAX_TRIALS: usize = 25_000;

/// A campaign spec, as its TOML says.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// The campaign's name.
    pub name: String,
    /// Seed of the ball-place draws.
    #[serde(default)]
    pub seed: u64,
    /// Ball places per combination, drawn in the robot's reach; 0: the scene's default place.
    #[serde(default)]
    pub places: usize,
    /// `assist6` or URDF paths (relative to the spec).
    #[serde(default = "default_robots")]
    pub robots: Vec<String>,
    /// `direct` and/or `glove`.
    #[serde(default = "default_inputs")]
    pub inputs: Vec<TrialInput>,
    /// Recorded sessions (relative to the spec) re-run against each scene variation.
    #[serde(default)]
    pub recordings: Vec<String>,
    /// Scene perturbations.
    #[serde(default)]
    pub scene: SceneDims,
    /// Glove conditions.
    #[serde(default)]
    pub glove: GloveDims,
}

fn default_robots() -> Vec<String> {
    vec![DEFAULT_ROBOT.into()]
}

fn default_inputs() -> Vec<TrialInput> {
    vec![TrialInput::Glove]
}

/// The scene's dimensions; an empty list keeps the default scene's value.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneDims {
    /// Ball radii (m).
    pub ball_radius: Vec<f64>,
    /// Ball masses (kg).
    pub ball_mass: Vec<f64>,
    /// Ball friction coefficients.
    pub ball_friction: Vec<f64>,
    /// Table friction coefficients.
    pub table_friction: Vec<f64>,
    /// How many other balls lie beside the ball.
    pub other_balls: Vec<usize>,
}

/// The glove's dimensions.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GloveDims {
    /// Sensor profiles.
    pub profile: Vec<String>,
    /// Estimators.
    pub estimator: Vec<EstimatorKind>,
    /// Noise seeds `0..noise_seeds` (when `noise_seed` is empty).
    pub noise_seeds: u64,
    /// Noise seeds by value.
    pub noise_seed: Vec<u64>,
    /// Whether the glove calibrates itself first.
    pub calibrated: Vec<bool>,
    /// Error scales.
    pub error_scale: Vec<f64>,
    /// Added latencies (s).
    pub latency: Vec<f64>,
    /// Shares of samples lost.
    pub sample_loss: Vec<f64>,
    /// Who wears the glove (a tremor user's mapping cancels the tremor; an imprecise user's
    /// aim is drawn per trial from its noise seed and ball place).
    pub user: Vec<UserModel>,
    /// Grasp assist authorities (0 off).
    pub assist: Vec<f64>,
    /// The mapping's translation scales (a weak user's gain); empty: the mapping's default.
    pub scale: Vec<f64>,
    /// How the hand drives the tool: `position` (the hand performs the scenario) or `rate`
    /// (a user who steers by tilting, watching the arm); empty: position.
    pub mode: Vec<TeleopMode>,
    /// Position mode: whether the user watches the tool and corrects (`true`) or performs
    /// the script blind; empty: blind.
    pub closed_loop: Vec<bool>,
}

impl Default for GloveDims {
    fn default() -> Self {
        Self {
            profile: vec!["imu6-datasheet".into()],
            estimator: vec![EstimatorKind::Full],
            noise_seeds: 1,
            noise_seed: Vec::new(),
            calibrated: vec![true],
            error_scale: vec![1.0],
            latency: vec![0.0],
            sample_loss: vec![0.0],
            user: vec![UserModel::Healthy],
            assist: vec![0.0],
            scale: Vec::new(),
            mode: Vec::new(),
            closed_loop: Vec::new(),
        }
    }
}

impl CampaignSpec {
    /// Parses and checks a spec; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, CampaignError> {
        let spec: CampaignSpec = toml::from_str(text).map_err(|e| CampaignError::SpecSyntax {
            origin: origin.to_string(),
            source: Box::new(e),
        })?;
        let bad = |problem| {
            Err(CampaignError::Spec {
                origin: origin.to_string(),
                problem,
            })
        };
        if spec.robots.is_empty() {
            return bad(SpecProblem::NoRobots);
        }
        if spec.inputs.contains(&TrialInput::Recording) {
            return bad(SpecProblem::RecordingInput);
        }
        if spec.inputs.is_empty() && spec.recordings.is_empty() {
            return bad(SpecProblem::NothingToRun);
        }
        let s = &spec.scene;
        for (name, values) in [
            ("ball_radius", &s.ball_radius),
            ("ball_mass", &s.ball_mass),
            ("ball_friction", &s.ball_friction),
            ("table_friction", &s.table_friction),
        ] {
            if values.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return bad(SpecProblem::SceneValue {
                    field: name,
                    values: values.clone(),
                });
            }
        }
        let n = spec.trial_count();
        if n > MAX_TRIALS as u128 {
            return bad(SpecProblem::TooManyTrials(n));
        }
        Ok(spec)
    }

    /// How many trials the spec expands to (computed without expanding, so that a spec of a
    /// billion trials is refused at once).
    pub fn trial_count(&self) -> u128 {
        let len = |n: usize| n.max(1) as u128;
        let s = &self.scene;
        let scene = len(s.ball_radius.len())
            * len(s.ball_mass.len())
            * len(s.ball_friction.len())
            * len(s.table_friction.len())
            * len(s.other_balls.len());
        let g = &self.glove;
        let seeds = if g.noise_seed.is_empty() {
            g.noise_seeds.max(1) as u128
        } else {
            g.noise_seed.len() as u128
        };
        let glove = len(g.profile.len())
            * len(g.estimator.len())
            * seeds
            * len(g.calibrated.len())
            * len(g.error_scale.len())
            * len(g.latency.len())
            * len(g.sample_loss.len())
            * len(g.user.len())
            * len(g.assist.len())
            * len(g.mode.len())
            * len(g.closed_loop.len())
            * len(g.scale.len());
        let per_input = |i: &TrialInput| match i {
            TrialInput::Glove => glove,
            _ => 1,
        };
        let inputs: u128 = self.inputs.iter().map(per_input).sum();
        self.robots.len() as u128 * inputs * scene * len(self.places)
            + self.recordings.len() as u128 * scene
    }
}

/// The values of one dimension, or the one "unset" value.
fn dim<T: Clone>(values: &[T]) -> Vec<Option<T>> {
    if values.is_empty() {
        vec![None]
    } else {
        values.iter().cloned().map(Some).collect()
    }
}

/// One scene variation: ball radius, mass, friction, table friction; other balls.
type SceneCell = ([Option<f64>; 4], Option<usize>);

fn scene_cells(s: &SceneDims) -> Vec<SceneCell> {
    let mut out = Vec::new();
    for r in dim(&s.ball_radius) {
        for m in dim(&s.ball_mass) {
            for f in dim(&s.ball_friction) {
                for t in dim(&s.table_friction) {
                    for n in dim(&s.other_balls) {
                        out.push(([r, m, f, t], n));
                    }
                }
            }
        }
    }
    out
}

fn glove_cells(g: &GloveDims) -> Vec<GloveTrial> {
    let seeds: Vec<u64> = if g.noise_seed.is_empty() {
        (0..g.noise_seeds.max(1)).collect()
    } else {
        g.noise_seed.clone()
    };
    let mut conditions = Vec::new();
    for &error_scale in &g.error_scale {
        for &latency in &g.latency {
            for &sample_loss in &g.sample_loss {
                conditions.push(GloveConditions {
                    error_scale,
                    latency,
                    sample_loss,
                });
            }
        }
    }
    let users = if g.user.is_empty() {
        vec![UserModel::Healthy]
    } else {
        g.user.clone()
    };
    let assists = if g.assist.is_empty() {
        vec![0.0]
    } else {
        g.assist.clone()
    };
    let modes = if g.mode.is_empty() {
        vec![TeleopMode::Position]
    } else {
        g.mode.clone()
    };
    let mut out = Vec::new();
    for profile in &g.profile {
        for &estimator in &g.estimator {
            for &noise_seed in &seeds {
                for &calibrated in &g.calibrated {
                    for &conditions in &conditions {
                        out.push(GloveTrial {
                            profile: profile.clone(),
                            estimator,
                            noise_seed,
                            calibrated,
                            conditions,
                            user: UserModel::Healthy,
                            mode: TeleopMode::Position,
                            closed_loop: false,
                            aim: None,
                            assist: 0.0,
                            scale: None,
                        });
                    }
                }
            }
        }
    }
    // The user's dimensions, innermost, in this order.
    let out = times(out, &users, |t, &user| t.user = user);
    let out = times(out, &modes, |t, &mode| t.mode = mode);
    let loops = if g.closed_loop.is_empty() {
        vec![false]
    } else {
        g.closed_loop.clone()
    };
    let out = times(out, &loops, |t, &closed| t.closed_loop = closed);
    let out = times(out, &assists, |t, &assist| t.assist = assist);
    times(out, &dim(&g.scale), |t, &scale| t.scale = scale)
}

/// Each trial of `cells` once per value of a dimension, set by `set` (the dimension varying
/// fastest).
fn times<T>(
    cells: Vec<GloveTrial>,
    values: &[T],
    set: impl Fn(&mut GloveTrial, &T),
) -> Vec<GloveTrial> {
    let mut out = Vec::with_capacity(cells.len() * values.len());
    for cell in cells {
        for v in values {
            let mut t = cell.clone();
            set(&mut t, v);
            out.push(t);
        }
    }
    out
}

/// `g` with its user's aim drawn for the ball place numbered `place`: each trial of an
/// imprecise user aims afresh (seeded by the noise seed and the place), and the manifest says
/// where.
fn aimed(mut g: GloveTrial, place: usize) -> GloveTrial {
    let seed = g.noise_seed.wrapping_mul(1_000_003) ^ place as u64;
    g.aim = Some(g.user.aim(seed)).filter(|a| *a != [0.0; 2]);
    g
}

/// Expands `spec` (read from `dir`, against which its paths resolve) into trials.
pub fn plan(spec: &CampaignSpec, dir: &Path) -> Result<Vec<Trial>, CampaignError> {
    let resolve = |p: &str| dir.join(p).display().to_string();
    let scenes = scene_cells(&spec.scene);
    let gloves = glove_cells(&spec.glove);
    let mut trials = Vec::new();
    let mut push = |mut t: Trial, cell: &SceneCell| {
        [
            t.ball_radius,
            t.ball_mass,
            t.ball_friction,
            t.table_friction,
        ] = cell.0;
        t.other_balls = cell.1;
        t.id = format!("{:06}", trials.len());
        trials.push(t);
    };
    for robot_name in &spec.robots {
        let robot_ref = if robot_name == DEFAULT_ROBOT {
            robot_name.clone()
        } else {
            resolve(robot_name)
        };
        let places = ball_places(spec, &robot_ref)?;
        for input in &spec.inputs {
            let glove_list: Vec<Option<GloveTrial>> = match input {
                TrialInput::Glove => gloves.iter().cloned().map(Some).collect(),
                _ => vec![None],
            };
            for cell in &scenes {
                for glove in &glove_list {
                    for (place, ball) in places.iter().enumerate() {
                        let mut t = Trial::new("", robot_ref.clone(), *input);
                        t.ball = *ball;
                        t.glove = glove.clone().map(|g| aimed(g, place));
                        push(t, cell);
                    }
                }
            }
        }
    }
    for recording in &spec.recordings {
        let path = resolve(recording);
        let robot = recorded_robot_name(spec, &path)?;
        for cell in &scenes {
            let mut t = Trial::new("", robot.clone(), TrialInput::Recording);
            t.recording = Some(path.clone().into());
            push(t, cell);
        }
    }
    Ok(trials)
}

/// The name of the robot a recorded session ran, as its description gives it: what the report
/// shows for its trials. A recording that cannot be read fails the plan, naming it.
fn recorded_robot_name(spec: &CampaignSpec, path: &str) -> Result<String, CampaignError> {
    let setup = |e: TrialError| CampaignError::Setup {
        origin: format!("campaign '{}', recording {path}", spec.name),
        source: Box::new(e),
    };
    let rec = crate::record::read(Path::new(path)).map_err(|e| setup(e.into()))?;
    let summary = crate::analysis::summarise(&rec).map_err(|e| setup(e.into()))?;
    Ok(summary.robot)
}

/// The ball places of a robot's trials: `places` draws in its reach on the default table, or
/// the scene's default place.
fn ball_places(spec: &CampaignSpec, robot: &str) -> Result<Vec<Option<[f64; 2]>>, CampaignError> {
    if spec.places == 0 {
        return Ok(vec![None]);
    }
    let origin = format!("campaign '{}', robot {robot}", spec.name);
    let setup = |e: TrialError| CampaignError::Setup {
        origin: origin.clone(),
        source: Box::new(e),
    };
    let arm = load_robot(robot).map_err(|e| setup(e.into()))?;
    let scene = SceneConfig::default();
    let scenario = Scenario::default_scenario().map_err(|e| setup(e.into()))?;
    let reach = placement_for(&arm, &scene, &scenario).map_err(|e| setup(e.into()))?;
    Ok((0..spec.places as u64)
        .map(|i| {
            Some(random_ball_place(
                &scene,
                &reach,
                spec.seed.wrapping_mul(1_000_003) + i,
            ))
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = r#"
name = "t"
places = 2
inputs = ["direct", "glove"]
[scene]
ball_friction = [0.3, 0.9]
[glove]
noise_seeds = 2
latency = [0.0, 0.05]
"#;

    #[test]
    fn a_spec_expands_to_the_product_of_its_dimensions() {
        let spec = CampaignSpec::from_toml(SPEC, "t.toml").unwrap();
        // direct: 2 frictions × 2 places; glove: 2 frictions × 2 seeds × 2 latencies × 2 places.
        assert_eq!(spec.trial_count(), 4 + 16);
        let trials = plan(&spec, Path::new(".")).unwrap();
        assert_eq!(trials.len(), 20);
        assert_eq!(trials[0].id, "000000");
        assert_eq!(trials[19].id, "000019");
        let ids: std::collections::BTreeSet<_> = trials.iter().map(|t| &t.id).collect();
        assert_eq!(ids.len(), 20);
        assert!(
            trials[..4]
                .iter()
                .all(|t| t.input == TrialInput::Direct && t.glove.is_none())
        );
        assert!(
            trials
                .iter()
                .all(|t| t.ball.is_some() && t.ball_friction.is_some())
        );
        // The same spec plans the same trials (places included).
        assert_eq!(trials, plan(&spec, Path::new(".")).unwrap());
    }

    #[test]
    fn users_assists_and_other_balls_are_dimensions_and_an_imprecise_aim_is_drawn_per_seed() {
        let spec = CampaignSpec::from_toml(
            r#"
name = "assist"
[scene]
other_balls = [0, 2]
[glove]
noise_seeds = 3
user = ["healthy", "imprecise", "slow_weak"]
assist = [0.0, 1.0]
scale = [1.0, 1.4]
"#,
            "a.toml",
        )
        .unwrap();
        assert_eq!(spec.trial_count(), 2 * 3 * 3 * 2 * 2);
        let trials = plan(&spec, Path::new(".")).unwrap();
        assert_eq!(trials.len(), 72);
        for (user, scale) in [(UserModel::SlowWeak, 1.4), (UserModel::Healthy, 1.0)] {
            let n = trials
                .iter()
                .filter(|t| {
                    t.glove
                        .as_ref()
                        .is_some_and(|g| g.user == user && g.scale == Some(scale))
                })
                .count();
            assert_eq!(n, 2 * 3 * 2, "{user:?} at {scale}");
        }
        let glove = |t: &Trial| t.glove.clone().unwrap();
        for t in &trials {
            let g = glove(t);
            assert_eq!(g.aim.is_some(), g.user == UserModel::Imprecise, "{t:?}");
            // One place: the aim is drawn from the noise seed alone.
            let seed = g.noise_seed.wrapping_mul(1_000_003);
            assert_eq!(g.aim.unwrap_or_default(), g.user.aim(seed));
        }
        // Each seed has its own aim, the same for both assist settings of it.
        let aims: std::collections::BTreeSet<String> = trials
            .iter()
            .filter_map(|t| glove(t).aim.map(|a| format!("{a:?}")))
            .collect();
        assert_eq!(aims.len(), 3);
        assert!(trials.iter().any(|t| t.other_balls == Some(2)));
        // The manifest line round-trips, the new fields included.
        let line = serde_json::to_string(&trials[71]).unwrap();
        let back: Trial = serde_json::from_str(&line).unwrap();
        assert_eq!(back, trials[71]);
        assert!(
            line.contains("\"scale\":1.4") && line.contains("slow_weak"),
            "{line}"
        );
    }

    #[test]
    fn bad_specs_are_refused_with_their_name() {
        let err = |text: &str| {
            CampaignSpec::from_toml(text, "s.toml")
                .unwrap_err()
                .to_string()
        };
        assert!(err("name = \"x\"\nrobots = []\n").contains("s.toml: no robots"));
        assert!(err("name = \"x\"\nfriction = 1\n").contains("unknown field"));
        assert!(err("name = \"x\"\n[scene]\nball_mass = [-1.0]\n").contains("ball_mass"));
        let huge = "name = \"x\"\nplaces = 100000\n[glove]\nnoise_seeds = 100000\n";
        assert!(err(huge).contains("more than"));
        assert!(err("name = \"x\"\ninputs = []\n").contains("nothing to run"));
        assert!(err("name = \"x\"\n[glove]\nmode = [\"joystick\"]\n").contains("joystick"));
    }

    #[test]
    fn the_mode_is_a_dimension_and_a_position_trial_s_line_is_as_before() {
        let spec = |modes: &str| {
            CampaignSpec::from_toml(
                &format!("name = \"m\"\n[glove]\nuser = [\"healthy\", \"slow_weak\"]\n{modes}"),
                "m.toml",
            )
            .unwrap()
        };
        let both = spec("mode = [\"position\", \"rate\"]\nassist = [0.0, 1.0]\n");
        let trials = plan(&both, Path::new(".")).unwrap();
        // Users × modes × assists.
        assert_eq!(both.trial_count(), 2 * 2 * 2);
        assert_eq!(trials.len(), 8);
        let mode = |t: &Trial| t.glove.as_ref().unwrap().mode;
        let rate = trials
            .iter()
            .filter(|t| mode(t) == TeleopMode::Rate)
            .count();
        assert_eq!(rate, 4);
        // A mode left out is position, and its manifest line does not name it: a spec written
        // before the mode existed plans the very same lines.
        let before = plan(&spec(""), Path::new(".")).unwrap();
        assert!(before.iter().all(|t| mode(t) == TeleopMode::Position));
        let line = serde_json::to_string(&before[0]).unwrap();
        assert!(!line.contains("mode"), "{line}");
        // The mode varies inside the user, outside the assist: trial 2 is healthy, rate, off.
        let line = serde_json::to_string(&trials[2]).unwrap();
        assert!(line.contains("\"mode\":\"rate\""), "{line}");
    }
}
