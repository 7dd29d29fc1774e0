//! The session description: everything a replay needs to run a session again — scene,
//! robot, input, rates — typed and versioned. The writer, `info`, `replay --resim` and `eval`
//! share it; it travels in the recording's `glovetwin.session` metadata record.
//!
//! Layouts from version 2 on (this build writes [`DESCRIPTION_VERSION`]) store the description as one JSON
//! entry, `description`, beside `version`: one serde type, no per-key encodings. Each later
//! version added fields (listed at [`DESCRIPTION_VERSION`]); a recording of an earlier one is read with the
//! values it was made with. Version 1 recordings (before the description had a type: about 18
//! string keys mixing TOML, JSON and text, no `version`) are still read, by
//! [`SessionDescription::from_v1`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::estimate::EstimatorKind;
use crate::glove::synthetic::{HandLimits, Tremor};
use crate::glove::{SensorCalibration, SensorProfile};
use crate::record::SessionMetadata;
use crate::robot::{IkMode, RobotConfig};
use crate::scenario::Scenario;
use crate::serial::WireFormat;
use crate::session::input::GloveConditions;
use crate::teleop::MappingConfig;
use crate::world::{FrictionCombine, SceneConfig};

/// The layout version this build writes. Version 3: the scene's `friction_combine`, which
/// recordings of versions 1 and 2 lack; they were made with rapier's average rule and
/// resimulate with it. Version 4: `ik`, the controller's IK mode; recordings before it solved
/// with random restarts ([`IkMode::Restarts`]) and resimulate so. Version 5: the scene's
/// `safety` (the clearance guard) and `keep_out`; recordings before it ran without a guard and
/// resimulate so. Version 6: the safety layer's joint margins, acceleration limits and
/// singularity slow-down; recordings before it had none and resimulate without. Version 7:
/// the glove mapping's `mode`, `rate`, `mode_gesture` and `hold_at_rest`; recordings before
/// it had no mode gesture (two clutch taps were two clutches) and no hold at rests, and
/// resimulate so. Version 8: the scene's `gravity_compensation`; recordings before it had
/// none (the motors held the arm's weight), and resimulate so. Version 9: the grasp assist's
/// `clearance`, `over` and `beside`; recordings before it let the assisted gripper go down beside an
/// object, and resimulate so. Version 10: the ball's
/// `rolling_resistance`; recordings before it rolled without, and resimulate so. Version 11: the
/// safety layer's `slide`; recordings before it held a limited step's sideways part too, and
/// resimulate so.
pub const DESCRIPTION_VERSION: u32 = 11;

/// Why a recording's description cannot be read or patched.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// No `glovetwin.session` record, or one without what a replay needs.
    #[error("no '{key}' in the session metadata: not a glovetwin session recording")]
    Missing {
        /// The metadata key that is absent (`description`, or a version 1 key).
        key: String,
    },
    /// An entry that does not parse.
    #[error("session metadata '{key}': {message}")]
    Invalid {
        /// The metadata key.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// A layout newer than this build reads.
    #[error(
        "session description version {0} is newer than this glovetwin reads ({DESCRIPTION_VERSION})"
    )]
    Version(u32),
    /// A `--param` override that does not fit.
    #[error("--param {key}: {message}")]
    Param {
        /// The parameter as given.
        key: String,
        /// Why it does not fit.
        message: String,
    },
}

/// Everything a replay needs to run a session again.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SessionDescription {
    /// Layout version ([`DESCRIPTION_VERSION`]).
    pub version: u32,
    /// What kind of session: `demo`, `teleop`, a resim.
    pub session: String,
    /// Control-loop rate (Hz); the physics rate is the scene's.
    pub control_hz: f64,
    /// Time simulated after the script ends (s).
    pub tail: f64,
    /// Where the scenario was anchored (x, y), when not on the ball.
    pub anchor: Option<[f64; 2]>,
    /// Physics, table, ball and mount.
    pub scene: SceneConfig,
    /// The robot as loaded.
    pub robot: RobotDescription,
    /// What drove the arm.
    pub input: InputDescription,
    /// Free-form notes: command line, ball seed, serial port, what a resim re-ran.
    #[serde(default)]
    pub notes: BTreeMap<String, String>,
    /// How the controller solved IK (absent before version 4, which read it as restarts).
    #[serde(default)]
    pub ik: IkMode,
}

/// The robot of a session (its URDF travels as the `robot.urdf` attachment).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotDescription {
    /// The URDF's robot name.
    pub name: String,
    /// Where the URDF was read from (meshes and packages resolve from there).
    pub urdf_origin: String,
    /// The robot config, paths resolved.
    pub config: RobotConfig,
}

/// What drove the arm.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum InputDescription {
    /// The scenario's tool targets, no glove.
    Direct {
        /// The scenario.
        scenario: Scenario,
    },
    /// A glove: synthetic, replayed from a recording, or live.
    Glove(Box<GloveDescription>),
}

/// Where a glove's samples came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GloveSource {
    /// A synthetic glove performing the scenario.
    Synthetic,
    /// A recorded stream replayed.
    Recorded,
    /// A glove on a serial port.
    Live,
}

/// A glove input.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GloveDescription {
    /// Where the samples came from.
    pub source: GloveSource,
    /// The scenario the hand performed (none for a live glove).
    pub scenario: Option<Scenario>,
    /// Sensor profile name.
    pub profile: String,
    /// Estimator.
    pub estimator: EstimatorKind,
    /// Seed of the synthetic sensor noise.
    pub noise_seed: u64,
    /// Synthetic sensor noise on.
    pub noise: bool,
    /// Rest before the scenario (s).
    pub rest: f64,
    /// Hand → tool mapping.
    pub mapping: MappingConfig,
    /// A live glove's wire format.
    pub format: Option<WireFormat>,
    /// The glove's own sensor calibration the session applied (none in older recordings).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<Box<SensorCalibration>>,
    /// A synthetic glove's conditions (error scale, added latency, sample loss), where not
    /// nominal.
    #[serde(default, skip_serializing_if = "GloveConditions::is_nominal")]
    pub conditions: GloveConditions,
    /// The sensor profile itself, where it is not the one built in under its name (a profile
    /// file, or grip readings given on the command line): a recording re-runs without the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<Box<SensorProfile>>,
    /// A live glove's link settings, so `replay --resim` re-runs the session from its
    /// `/glove/link` as it ran live. Recordings without it (made before it was recorded)
    /// re-run from `/glove/raw` at the ticks, which is close but not bit for bit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live: Option<Box<LiveLinkDescription>>,
    /// A synthetic hand's tremor, where it had one (a re-run's recorded samples carry it
    /// anyway; `campaign` and `demo` re-generate from it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tremor: Option<Box<Tremor>>,
    /// A synthetic hand's aim off the script's places (m, world x and y), where it had one:
    /// an imprecise user's endpoint error (`GloveSettings::aim`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aim: Option<[f64; 2]>,
    /// A synthetic hand's range and speed against the script, where they were not its own: a
    /// weak user's (`GloveSettings::limits`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<HandLimits>,
    /// A synthetic glove's user watched the tool and corrected, in position mode
    /// (`GloveSettings::closed_loop`); absent: performed the script.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub closed_loop: bool,
}

/// How a live session treated its glove's link (`teleop`'s flags).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiveLinkDescription {
    /// No sample for this long (s): the arm held.
    pub stale_after: f64,
    /// Fastest the tool target moved (m/s).
    pub max_tool_speed: f64,
    /// Fastest the tool target turned (rad/s).
    pub max_tool_turn_rate: f64,
    /// The grip calibration at the start: seconds of each pose; none: the stored values.
    pub grip_calibration: Option<f64>,
    /// The guided six-face sensor calibration ran first (`teleop --calibrate`).
    pub sensor_calibration: bool,
}

impl GloveDescription {
    /// The sensor profile the session ran with: the one recorded, else the built-in one of its
    /// name; `None` for a name no longer known.
    pub fn sensor_profile(&self) -> Option<SensorProfile> {
        self.sensor
            .as_deref()
            .cloned()
            .or_else(|| SensorProfile::by_name(&self.profile))
    }
}

impl InputDescription {
    /// `direct`, `synthetic`, `recorded` or `live`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Direct { .. } => "direct",
            Self::Glove(g) => match g.source {
                GloveSource::Synthetic => "synthetic",
                GloveSource::Recorded => "recorded",
                GloveSource::Live => "live",
            },
        }
    }

    /// The scenario the input followed, if any.
    pub fn scenario(&self) -> Option<&Scenario> {
        match self {
            Self::Direct { scenario } => Some(scenario),
            Self::Glove(g) => g.scenario.as_ref(),
        }
    }
}

impl SessionDescription {
    /// The `glovetwin.session` metadata record: version, build and the description as JSON.
    pub fn to_metadata(&self) -> SessionMetadata {
        let mut m = SessionMetadata::new();
        m.set("version", self.version.to_string());
        // Floats round-trip exactly (serde_json's float_roundtrip): a resim starts from the
        // very same numbers.
        match serde_json::to_string(self) {
            Ok(json) => m.set("description", json),
            Err(e) => m.set("description_error", e.to_string()),
        };
        m
    }

    /// Reads the description from a `glovetwin.session` record, of either layout.
    pub fn from_metadata(entries: &BTreeMap<String, String>) -> Result<Self, DescriptionError> {
        let Some(version) = entries.get("version") else {
            return Self::from_v1(entries);
        };
        let version: u32 = version.parse().map_err(|_| DescriptionError::Invalid {
            key: "version".into(),
            message: format!("'{version}' is not a version number"),
        })?;
        if version > DESCRIPTION_VERSION {
            return Err(DescriptionError::Version(version));
        }
        let json = entries
            .get("description")
            .ok_or_else(|| DescriptionError::Missing {
                key: "description".into(),
            })?;
        let mut description: Self =
            serde_json::from_str(json).map_err(|e| DescriptionError::Invalid {
                key: "description".into(),
                message: e.to_string(),
            })?;
        if version < 3 {
            description.scene.friction_combine = FrictionCombine::Average;
        }
        if version < 4 {
            description.ik = IkMode::Restarts;
        }
        if version < 5 {
            description.scene.safety.enabled = false;
        }
        if version < 6 {
            description.scene.safety = description.scene.safety.guard_only();
        }
        if version < 7 {
            description.without_mode_gesture();
        }
        if version < 8 {
            description.scene.gravity_compensation = 0.0;
        }
        if version < 9
            && let InputDescription::Glove(glove) = &mut description.input
        {
            glove.mapping.assist.clearance = 0.0;
        }
        if version < 10 {
            description.scene.ball.rolling_resistance = 0.0;
        }
        if version < 11 {
            description.scene.safety.slide = false;
        }
        Ok(description)
    }

    /// A glove input's mapping as it was before version 7: two clutch taps are two clutches,
    /// and the target follows the estimate through rests.
    fn without_mode_gesture(&mut self) {
        if let InputDescription::Glove(glove) = &mut self.input {
            glove.mapping.mode_gesture = false;
            glove.mapping.hold_at_rest = false;
        }
    }

    /// The layout of recordings made before the description had a type: one string entry
    /// per parameter (`scene` and `robot_config` TOML, `scenario`, `anchor`, `mapping` JSON,
    /// numbers as text).
    pub fn from_v1(entries: &BTreeMap<String, String>) -> Result<Self, DescriptionError> {
        let v1 = V1 { entries };
        let scenario: Scenario = v1.json("scenario")?;
        let input = match v1.text("input")? {
            "direct" => InputDescription::Direct { scenario },
            kind => InputDescription::Glove(Box::new(GloveDescription {
                source: match kind {
                    "live" => GloveSource::Live,
                    "recorded" => GloveSource::Recorded,
                    _ => GloveSource::Synthetic,
                },
                scenario: Some(scenario),
                profile: v1.text("profile")?.to_string(),
                estimator: v1.parse("estimator")?,
                noise_seed: v1.parse("noise_seed").unwrap_or(0),
                noise: v1.parse("noise").unwrap_or(true),
                rest: v1.parse("rest")?,
                mapping: v1.json("mapping")?,
                format: entries.get("glove_format").and_then(|f| f.parse().ok()),
                calibration: None,
                conditions: GloveConditions::default(),
                sensor: None,
                live: None,
                tremor: None,
                aim: None,
                limits: None,
                closed_loop: false,
            })),
        };
        let notes = [
            "command_line",
            "ball_seed",
            "serial_port",
            "baud",
            "resim_of",
        ]
        .iter()
        .filter_map(|k| entries.get(*k).map(|v| (k.to_string(), v.clone())))
        .collect();
        let mut description = Self {
            version: 1,
            session: v1.text("session").unwrap_or("demo").to_string(),
            control_hz: v1.parse("control_hz")?,
            tail: v1.parse("tail")?,
            anchor: v1.json("anchor")?,
            // Made with rapier's average friction rule and no gravity compensation, before the
            // scene could say.
            scene: SceneConfig {
                friction_combine: FrictionCombine::Average,
                gravity_compensation: 0.0,
                ..v1.toml("scene")?
            },
            robot: RobotDescription {
                name: v1.text("robot")?.to_string(),
                urdf_origin: v1.text("robot_urdf_origin")?.to_string(),
                config: v1.toml("robot_config")?,
            },
            input,
            notes,
            ik: IkMode::Restarts,
        };
        description.without_mode_gesture();
        description.scene.ball.rolling_resistance = 0.0;
        description.scene.safety.slide = false;
        Ok(description)
    }

    /// Applies `key=value` overrides: `mapping.<field>` (the teleop mapping), `rest`,
    /// `control_hz`, `tail`, and `scene.<field>` / `scene.<table|ball>.<field>`. The patched
    /// description is checked by deserialising it again: a value of the wrong type is an
    /// error, not a silent default.
    pub fn with_params(&self, params: &[(String, String)]) -> Result<Self, DescriptionError> {
        let mut doc = serde_json::to_value(self).map_err(|e| DescriptionError::Invalid {
            key: "description".into(),
            message: e.to_string(),
        })?;
        for (key, value) in params {
            let bad = |message: String| DescriptionError::Param {
                key: key.clone(),
                message,
            };
            let path: Vec<&str> = match key.split_once('.') {
                None if ["control_hz", "tail"].contains(&key.as_str()) => vec![key],
                None if key == "rest" => vec!["input", "rest"],
                Some(("scene", rest)) if !rest.is_empty() => {
                    std::iter::once("scene").chain(rest.split('.')).collect()
                }
                Some(("mapping", rest)) if !rest.is_empty() => ["input", "mapping"]
                    .into_iter()
                    .chain(rest.split('.'))
                    .collect(),
                _ => {
                    return Err(bad(
                        "unknown parameter (mapping.*, scene.*, rest, control_hz, tail)".into(),
                    ));
                }
            };
            let mut slot = &mut doc;
            for part in &path {
                slot = slot
                    .get_mut(*part)
                    .ok_or_else(|| bad(format!("the recording has no '{part}' here")))?;
            }
            *slot = serde_json::from_str(value)
                .unwrap_or_else(|_| serde_json::Value::String(value.clone()));
        }
        serde_json::from_value(doc).map_err(|e| DescriptionError::Param {
            key: params
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" "),
            message: e.to_string(),
        })
    }
}

/// Reads version-1 entries.
struct V1<'a> {
    entries: &'a BTreeMap<String, String>,
}

impl V1<'_> {
    fn text(&self, key: &str) -> Result<&str, DescriptionError> {
        self.entries
            .get(key)
            .map(String::as_str)
            .ok_or_else(|| DescriptionError::Missing {
                key: key.to_string(),
            })
    }

    fn invalid(key: &str, e: impl std::fmt::Display) -> DescriptionError {
        DescriptionError::Invalid {
            key: key.to_string(),
            message: e.to_string(),
        }
    }

    fn parse<T: std::str::FromStr>(&self, key: &str) -> Result<T, DescriptionError>
    where
        T::Err: std::fmt::Display,
    {
        self.text(key)?.parse().map_err(|e| Self::invalid(key, e))
    }

    fn json<T: serde::de::DeserializeOwned>(&self, key: &str) -> Result<T, DescriptionError> {
        serde_json::from_str(self.text(key)?).map_err(|e| Self::invalid(key, e))
    }

    fn toml<T: serde::de::DeserializeOwned>(&self, key: &str) -> Result<T, DescriptionError> {
        toml::from_str(self.text(key)?).map_err(|e| Self::invalid(key, e))
    }
}

#[cfg(test)]
mod tests;
