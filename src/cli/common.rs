//! Set-up that several subcommands share: the robot, the scene, the scenario, the sensor
//! profile, the Ctrl-C flag, where a session is recorded, and the parsers of list arguments.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;

use glovetwin::glove::synthetic::{HandLimits, HandMotion, Tremor};
use glovetwin::glove::{RawStream, SensorCalibration, SensorProfile, read_raw_stream};
use glovetwin::robot::Robot;
use glovetwin::scenario::Scenario;
use glovetwin::session::SessionReport;
use glovetwin::world::SceneConfig;

/// Which robot a session drives: the embedded assist6, or a URDF with its config.
#[derive(Args, Clone, Debug, Default)]
pub struct RobotArgs {
    /// URDF of another robot (default: the embedded assist6).
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Robot config (TOML) for --robot (default: NAME.toml beside the URDF).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Directories holding `package://` packages.
    #[arg(long = "package-path")]
    pub package_paths: Vec<PathBuf>,
}

impl RobotArgs {
    /// Loads and validates the robot. A URDF without a config beside it is told how to get one.
    pub fn load(&self) -> Result<Robot> {
        match (&self.robot, &self.config) {
            (None, None) => Ok(Robot::default_arm()?),
            (Some(urdf), None) if !urdf.with_extension("toml").exists() => {
                let wanted = urdf.with_extension("toml");
                bail!(
                    "no robot config for {}: looked for {} beside it. A config says what a URDF \
                     cannot: base_link, tool_link, arm_joints, finger_joints, home and [gripper] \
                     open/closed (see robots/assist6/assist6.toml and docs/robots.md, \"Robot config\"); \
                     draft one with `glovetwin robot init {} --out {}` and review it, or give \
                     --config FILE",
                    urdf.display(),
                    wanted.display(),
                    urdf.display(),
                    wanted.display()
                )
            }
            (urdf, config) => Ok(Robot::load(
                urdf.as_deref(),
                config.as_deref(),
                &self.package_paths,
            )?),
        }
    }
}

/// A settings file's text, bounded by [`glovetwin::lines::MAX_TOML_BYTES`].
pub fn read_toml(path: &Path) -> Result<String> {
    glovetwin::lines::read_text(path, glovetwin::lines::MAX_TOML_BYTES)
        .with_context(|| format!("cannot read {}", path.display()))
}

/// The scene in `path` (TOML of [`SceneConfig`]), or the default scene.
pub fn load_scene(path: Option<&Path>) -> Result<SceneConfig> {
    let Some(path) = path else {
        return Ok(SceneConfig::default());
    };
    let text = read_toml(path)?;
    toml::from_str(&text).with_context(|| format!("scene {}", path.display()))
}

/// The scenario in `path`, or the embedded reach-grasp-lift.
pub fn load_scenario(path: Option<&Path>) -> Result<Scenario> {
    Ok(match path {
        Some(path) => {
            let text = read_toml(path)?;
            Scenario::from_toml(&text, &path.display().to_string())?
        }
        None => Scenario::default_scenario()?,
    })
}

/// A hand motion file (`glove emulate --motion`).
pub fn load_motion(path: &Path) -> Result<HandMotion> {
    let text = read_toml(path)?;
    Ok(HandMotion::from_toml(&text, &path.display().to_string())?)
}

/// The sensor profile `name`: a built-in one, or a profile file (`.toml`, see
/// `assets/profiles/`).
pub fn profile(name: &str) -> Result<SensorProfile> {
    if name.ends_with(".toml") {
        return Ok(SensorProfile::load(Path::new(name))?);
    }
    SensorProfile::by_name(name).with_context(|| {
        format!(
            "unknown profile '{name}' (known: {}; or a profile file, NAME.toml)",
            SensorProfile::NAMES.join(", ")
        )
    })
}

/// A logged raw glove stream and the profile to read it through: `profile` if given, else the
/// one the file names.
pub fn raw_stream(path: &Path, profile: Option<&str>) -> Result<(RawStream, SensorProfile)> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let stream = read_raw_stream(std::io::BufReader::new(file), &path.display().to_string())?;
    let name = profile
        .map(str::to_string)
        .or(stream.profile.clone())
        .context("the file names no sensor profile: give --profile")?;
    let profile = self::profile(&name)?;
    Ok((stream, profile))
}

/// The calibration in `path` (`glove calibrate --out`), checked against the glove's profile.
pub fn calibration(
    path: Option<&Path>,
    profile: &SensorProfile,
) -> Result<Option<SensorCalibration>> {
    let Some(path) = path else {
        return Ok(None);
    };
    let c = SensorCalibration::load(path)?;
    c.check_profile(&profile.name)
        .with_context(|| format!("calibration {}", path.display()))?;
    Ok(Some(c))
}

/// A flag that Ctrl-C sets: sessions end at their next tick and finish their recording.
pub fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed)) {
        eprintln!("warning: Ctrl-C will not finish the session cleanly: {e}");
    }
    stop
}

/// `--force`: whether outputs that already exist may be replaced.
#[derive(Args, Clone, Copy, Debug, Default)]
pub struct Overwrite {
    /// Replace output files that already exist. Without it an existing output is an error,
    /// reported before anything runs, and nothing is written.
    #[arg(long)]
    pub force: bool,
}

impl Overwrite {
    /// Refuses any of `outputs` that exists, unless `--force`.
    pub fn check<'a>(&self, outputs: impl IntoIterator<Item = &'a Path>) -> Result<()> {
        for path in outputs {
            glovetwin::files::ensure_new(path, self.force)?;
        }
        Ok(())
    }
}

/// Where a session of `kind` is recorded: `--record PATH`, nothing with `--no-record`, else
/// `recordings/<UTC time>-<kind>.mcap` (or under `GLOVETWIN_RECORDINGS`).
pub fn recording_path(record: Option<&Path>, no_record: bool, kind: &str) -> Option<PathBuf> {
    if no_record {
        return None;
    }
    Some(record.map_or_else(|| default_recording_path(kind), Path::to_path_buf))
}

fn default_recording_path(kind: &str) -> PathBuf {
    let dir = std::env::var_os("GLOVETWIN_RECORDINGS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("recordings"));
    let stamp = humantime::format_rfc3339_millis(std::time::SystemTime::now())
        .to_string()
        .replace([':', '-'], "")
        .replace('.', "-");
    dir.join(format!("{stamp}-{kind}.mcap"))
}

/// A session's outcome on standard output, as JSON or through `text`; then a recording that
/// was asked for and failed is an error (the outcome is printed first: the session ran).
pub fn print_outcome(report: &SessionReport, json: bool, text: fn(&SessionReport)) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        text(report);
    }
    match &report.recording_error {
        Some(e) => bail!("the session ran, but its recording failed: {e}"),
        None => Ok(()),
    }
}

/// The command line as typed, for a recording's metadata.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// A clap parser for a library enum that has `NAMES` and `FromStr`: the possible values are
/// listed in `--help` and in errors, and the library needs no clap.
pub fn named<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: std::str::FromStr + Clone + Send + Sync + 'static,
    T::Err: std::error::Error + Send + Sync + 'static,
{
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(names).try_map(|s| s.parse::<T>())
}

/// A comma-separated list of numbers as one argument (`--fk -0.5,0,1`).
#[derive(Clone, Debug, PartialEq)]
pub struct Numbers(pub Vec<f64>);

/// [`parse_list`] as a [`Numbers`] argument.
pub fn parse_numbers(s: &str) -> Result<Numbers> {
    parse_list(s).map(Numbers)
}

/// Comma-separated finite numbers; a leading minus is a number, not a flag (the flags that
/// take lists set `allow_hyphen_values`).
pub fn parse_list(s: &str) -> Result<Vec<f64>> {
    s.split(',')
        .map(|p| {
            let v = p
                .trim()
                .parse::<f64>()
                .map_err(|e| anyhow!("'{}' in '{s}': {e}", p.trim()))?;
            if !v.is_finite() {
                bail!("'{s}': values must be finite");
            }
            Ok(v)
        })
        .collect()
}

fn parse_array<const N: usize>(s: &str, what: &str) -> Result<[f64; N]> {
    let v = parse_list(s)?;
    <[f64; N]>::try_from(v.as_slice()).map_err(|_| anyhow!("expected {what}, got '{s}'"))
}

/// `x,y,z` in metres.
pub fn parse_vec3(s: &str) -> Result<[f64; 3]> {
    parse_array(s, "x,y,z")
}

/// `X,Y` in metres.
pub fn parse_xy(s: &str) -> Result<[f64; 2]> {
    parse_array(s, "X,Y")
}

/// `WIDTHxHEIGHT`, each 1 to 8192.
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("'{s}' is not WIDTHxHEIGHT (e.g. 1280x720)"))?;
    let n = |v: &str| match v.trim().parse::<u32>() {
        Ok(n) if (1..=8192).contains(&n) => Ok(n),
        Ok(_) => Err(anyhow!("'{s}': sizes go from 1 to 8192")),
        Err(e) => Err(anyhow!("'{s}': {e}")),
    };
    Ok((n(w)?, n(h)?))
}

/// `KEY=VALUE`.
pub fn parse_param(s: &str) -> Result<(String, String)> {
    s.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .filter(|(k, _)| !k.is_empty())
        .with_context(|| format!("expected KEY=VALUE, got '{s}'"))
}

/// A positive, finite number, or an error naming the flag.
pub fn positive(value: f64, flag: &str, unit: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        bail!("{flag} must be a positive number{unit}, not {value}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_take_negative_numbers_and_refuse_non_finite_ones() {
        assert_eq!(parse_vec3("-0.5,0,1e-3").ok(), Some([-0.5, 0.0, 1e-3]));
        assert_eq!(parse_xy("-0.1,-0.2").ok(), Some([-0.1, -0.2]));
        assert!(parse_vec3("1,2").is_err());
        assert!(parse_xy("nan,1").is_err());
        assert!(parse_list("1,,2").is_err());
    }

    #[test]
    fn sizes_are_bounded() {
        assert_eq!(parse_size("640x480").ok(), Some((640, 480)));
        assert!(parse_size("0x480").is_err());
        assert!(parse_size("9000x10").is_err());
        assert!(parse_size("640").is_err());
    }
}

/// A weak synthetic hand's range and speed (`demo`, `glove emulate`).
#[derive(Clone, Copy, Debug, Args)]
pub struct HandLimitArgs {
    /// A weak hand: the farthest it reaches from where it starts (m, 0.05 to 2; 0.25 for a
    /// campaign's `slow_weak` user). Where the script sends it farther it stops on the way.
    #[arg(long)]
    pub reach: Option<f64>,
    /// A slow hand: the seconds it takes per second of the script (1 to 4; 1.5 for a
    /// campaign's `slow_weak` user).
    #[arg(long, default_value_t = 1.0)]
    pub slowdown: f64,
}

impl HandLimitArgs {
    /// The limits the flags give, checked.
    pub fn limits(&self) -> Result<HandLimits> {
        let limits = HandLimits {
            reach: self.reach,
            slowdown: self.slowdown,
        };
        if !limits.is_valid() {
            bail!(
                "--reach must be within {} and {} m and --slowdown within 1 and {}, not {:?} and {}",
                glovetwin::glove::synthetic::MIN_REACH_M,
                glovetwin::glove::synthetic::MAX_REACH_M,
                glovetwin::glove::synthetic::MAX_SLOWDOWN,
                self.reach,
                self.slowdown
            );
        }
        Ok(limits)
    }
}

/// The synthetic hand's tremors `--tremor` names.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum TremorKind {
    /// A steady hand.
    None,
    /// Essential tremor (`Tremor::ESSENTIAL`).
    Essential,
    /// Parkinsonian tremor (`Tremor::PARKINSONIAN`).
    Parkinsonian,
}

impl TremorKind {
    /// The tremor this names.
    pub fn tremor(self) -> Tremor {
        match self {
            Self::None => Tremor::NONE,
            Self::Essential => Tremor::ESSENTIAL,
            Self::Parkinsonian => Tremor::PARKINSONIAN,
        }
    }
}
