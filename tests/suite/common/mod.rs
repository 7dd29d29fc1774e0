//! What several end-to-end tests share: the robots shipped in `robots/`, the independent
//! check of a recording's JSON topics, how near a recording came to an obstacle
//! ([`clearance`]), live sessions over pseudo-terminals ([`pty`]), and the demo's
//! self-calibrated glove.
//! (Each test module uses some of these.)

pub mod campaign;
pub mod clearance;
pub mod pty;

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

use glovetwin::estimate::EstimatorKind;
use glovetwin::glove::SensorProfile;
use glovetwin::robot::Robot;
use glovetwin::session::GloveSettings;

/// Runs the glovetwin binary as a user would, from the repository root, and waits for it.
pub fn glovetwin(args: &[&str]) -> Output {
    glovetwin_with(args, &[])
}

/// [`glovetwin`] with `env` added to this process's environment. Mesa's drivers warn on a
/// machine without a runtime directory, so one is given where this process has none.
pub fn glovetwin_with(args: &[&str], env: &[(&str, &OsStr)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_glovetwin"));
    cmd.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        cmd.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output()
        .unwrap_or_else(|e| panic!("cannot run glovetwin {args:?}: {e}"))
}

/// The shipped robot `robots/NAME/NAME.urdf` with its config `NAME.toml`.
pub fn shipped(name: &str) -> Robot {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(name);
    Robot::load(
        Some(&dir.join(format!("{name}.urdf"))),
        Some(&dir.join(format!("{name}.toml"))),
        &[],
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Validates every JSON message of the recording at `path` against its channel's JSON Schema
/// with Python's `jsonschema` (draft 2020-12), not with the code that wrote both; fails the
/// test on the first invalid message, a schema that names no fields, or a field the schema
/// does not name. Returns the validator's `<topic> <count>` lines.
pub fn json_topics_validated(path: &Path) -> String {
    let script = r#"
import json, sys
try:
    from mcap.reader import make_reader
    from jsonschema import Draft202012Validator
except ImportError as e:
    print(f"{e.name} is missing: scripts/test installs mcap and jsonschema", file=sys.stderr)
    sys.exit(3)
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    validators, counts = {}, {}
    for schema, channel, message in reader.iter_messages():
        if schema.encoding != "jsonschema":
            continue
        if channel.topic not in validators:
            doc = json.loads(schema.data)
            Draft202012Validator.check_schema(doc)
            if not doc.get("properties"):
                sys.exit(f"{channel.topic}: its schema names no fields")
            validators[channel.topic] = (Draft202012Validator(doc), set(doc["properties"]))
        validator, fields = validators[channel.topic]
        value = json.loads(message.data)
        errors = list(validator.iter_errors(value))
        if errors:
            sys.exit(f"{channel.topic}: {errors[0].message}")
        extra = set(value) - fields
        if extra:
            sys.exit(f"{channel.topic}: fields the schema does not name: {sorted(extra)}")
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
for topic, n in sorted(counts.items()):
    print(topic, n)
"#;
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
        .unwrap_or_else(|e| panic!("python3: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{}{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The demo's default glove for noise seed `seed`: the datasheet part, which performs the
/// six-face procedure first and has its fit applied.
pub fn self_calibrated(seed: u64) -> GloveSettings {
    use glovetwin::glove::synthetic::SyntheticOptions;
    let profile = SensorProfile::imu6_datasheet();
    let options = SyntheticOptions {
        seed,
        noise: true,
        quantise: true,
    };
    let fit = glovetwin::estimate::calibrate::fit_synthetic(&profile, options).unwrap();
    let mut glove = GloveSettings::new(profile, EstimatorKind::Full, seed);
    glove.calibration = Some(fit.calibration);
    glove
}
