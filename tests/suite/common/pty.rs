//! Live sessions over real pseudo-terminals: the binary, the emulator, a pty pair the test
//! plays lines onto (and unplugs), a `teleop` process, and what its recording holds.

use glovetwin::serial;
use std::io::Write;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use glovetwin::serial::TimedLine;
use serialport::{SerialPort, TTYPort};

pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glovetwin"));
    c.current_dir(env!("CARGO_MANIFEST_DIR")).env(
        "GLOVETWIN_RECORDINGS",
        std::env::temp_dir().join(format!("glovetwin-teleop-tests-{}", std::process::id())),
    );
    c
}

/// The whole-session pty tests run one at a time: each is an emulator and a real-time teleop
/// session (physics at 500 Hz against the wall clock). Three at once on a 2-core machine
/// starved the 9600-baud glove once in CI (101 lines with wrong fields, a lost link).
pub fn live_session() -> std::sync::MutexGuard<'static, ()> {
    static LIVE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The texts of a recording's `/log` messages (foxglove.Log, protobuf).
pub fn log_messages(recording: &glovetwin::record::Recording) -> Vec<String> {
    use prost::Message;
    recording
        .messages
        .iter()
        .filter(|m| m.0 == "/log")
        .filter_map(|m| foxglove::messages::Log::decode(m.2.as_slice()).ok())
        .map(|l| l.message)
        .collect()
}

/// Starts the emulator on a fresh pty with a link at `link`; returns once the link exists.
pub fn emulator(args: &[&str], link: &Path) -> Child {
    let child = bin()
        .args(["glove", "emulate", "--pty", "--link"])
        .arg(link)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("emulator: {e}"));
    let start = Instant::now();
    while std::fs::symlink_metadata(link).is_err() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "emulator made no pty"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

/// The demo's reach-grasp-lift performed by a synthetic glove with `profile` (noise seed 3).
pub fn demo_glove(
    profile: glovetwin::glove::SensorProfile,
) -> glovetwin::glove::synthetic::SyntheticSession {
    let robot = glovetwin::robot::Robot::default_arm().unwrap();
    let glove = glovetwin::session::GloveSettings::new(
        profile,
        glovetwin::estimate::EstimatorKind::Full,
        3,
    );
    glovetwin::session::glove_session(
        &robot,
        &glovetwin::world::SceneConfig::default(),
        &glovetwin::scenario::Scenario::default_scenario().unwrap(),
        None,
        &glove,
    )
}

/// A pty pair whose master is not inherited by the processes other tests spawn meanwhile (a
/// copy of it in a child would keep an "unplugged" pty alive).
pub fn pair() -> (TTYPort, TTYPort) {
    let (master, slave) = TTYPort::pair().unwrap();
    use std::os::fd::AsRawFd;
    // SAFETY: fcntl on a descriptor this process owns.
    unsafe { libc::fcntl(master.as_raw_fd(), libc::F_SETFD, libc::FD_CLOEXEC) };
    (master, slave)
}

/// A new pty, with `link` pointing at it.
pub fn plug(link: &Path) -> TTYPort {
    let (mut master, slave) = pair();
    let name = slave.name().unwrap();
    drop(slave);
    master.set_timeout(Duration::from_millis(50)).unwrap();
    let tmp = link.with_extension("new");
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(&name, &tmp).unwrap();
    std::fs::rename(&tmp, link).unwrap();
    master
}

/// Waits until someone reads the pty: a pty master's writes fail while no one has the other
/// end open. The probe is a blank line, which receivers skip.
pub fn wait_for_reader(port: &mut TTYPort) {
    let start = Instant::now();
    while port.write_all(b"\r\n").is_err() {
        assert!(
            start.elapsed() < Duration::from_secs(15),
            "teleop never opened the port"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Plays `lines` (their times shifted to start now) onto the port.
pub fn send(port: &mut TTYPort, lines: &[TimedLine]) {
    let t0 = lines[0].t;
    let shifted: Vec<TimedLine> = lines
        .iter()
        .map(|l| TimedLine {
            t: l.t - t0 + 0.001,
            text: l.text.clone(),
        })
        .collect();
    let r = serial::play_lines(&shifted, port, 115_200, Instant::now(), &|| false);
    assert_eq!(r.not_taken, 0);
}

/// Starts `teleop` on the glove at `link` (which need not exist yet: it retries) for `seconds`,
/// recording to `rec`, streaming to Foxglove on a free port; its report comes as `--json`.
pub fn spawn_teleop(format: &str, link: &Path, seconds: f64, rec: &Path) -> Child {
    bin()
        .args(["teleop", "--format", format, "--port"])
        .arg(link)
        .args(["--duration", &seconds.to_string(), "--json", "--quiet"])
        .args(["--foxglove", "127.0.0.1:0", "--record"])
        .arg(rec)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The `/tool/target` positions of a recording, with their times (s).
pub fn tool_targets(
    recording: &glovetwin::record::Recording,
) -> Vec<(f64, nalgebra::Vector3<f64>)> {
    use prost::Message;
    recording
        .messages
        .iter()
        .filter(|m| m.0 == "/tool/target")
        .filter_map(|m| {
            let p = foxglove::messages::PoseInFrame::decode(m.2.as_slice()).ok()?;
            let v = p.pose?.position?;
            Some((m.1 as f64 * 1e-9, nalgebra::Vector3::new(v.x, v.y, v.z)))
        })
        .collect()
}

pub fn json(o: &Output) -> serde_json::Value {
    let out = String::from_utf8_lossy(&o.stdout);
    serde_json::from_str(&out).unwrap_or_else(|e| {
        panic!(
            "teleop --json printed no JSON ({e}):\n{out}\n{}",
            String::from_utf8_lossy(&o.stderr)
        )
    })
}

/// Stops the emulator and returns the successful session's `--json` outcome.
pub fn outcome(o: &Output, emu: &mut Child) -> serde_json::Value {
    let _ = emu.kill();
    let _ = emu.wait();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    json(o)
}
