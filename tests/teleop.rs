//! Live teleoperation over real pseudo-terminals (no mocks): the glove emulator on one end and
//! `glovetwin teleop` on the other, in both formats; the 2010 format's pacing and values at
//! 9600 baud; and a glove that misbehaves in every way a cable and a firmware can.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a failed test with its message

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use glovetwin::serial::WireFormat;
use glovetwin::serial::emulate::{self, TimedLine};
use glovetwin::serial::link::{LinkEvent, LinkOptions, read_link};
use glovetwin::serial::{RawLine, SeedLine, wire_time};
use serialport::{SerialPort, TTYPort};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glovetwin"));
    c.current_dir(env!("CARGO_MANIFEST_DIR")).env(
        "GLOVETWIN_RECORDINGS",
        std::env::temp_dir().join(format!("glovetwin-teleop-tests-{}", std::process::id())),
    );
    c
}

fn json(o: &Output) -> serde_json::Value {
    let out = String::from_utf8_lossy(&o.stdout);
    serde_json::from_str(&out).unwrap_or_else(|e| {
        panic!(
            "teleop --json printed no JSON ({e}):\n{out}\n{}",
            String::from_utf8_lossy(&o.stderr)
        )
    })
}

/// The whole-session pty tests run one at a time: each is an emulator and a real-time teleop
/// session (physics at 500 Hz against the wall clock). Three at once on a 2-core machine
/// starved the 9600-baud glove once in CI (101 lines with wrong fields, a lost link).
fn live_session() -> std::sync::MutexGuard<'static, ()> {
    static LIVE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Stops the emulator and returns the successful session's `--json` outcome.
fn outcome(o: &Output, emu: &mut Child) -> serde_json::Value {
    let _ = emu.kill();
    let _ = emu.wait();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    json(o)
}

/// The texts of a recording's `/log` messages (foxglove.Log, protobuf).
fn log_messages(recording: &glovetwin::record::Recording) -> Vec<String> {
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
fn emulator(args: &[&str], link: &Path) -> Child {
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

fn teleop_over_emulator(format: &str, extra_emulator: &[&str]) {
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("glove");
    let rec = dir.path().join("session.mcap");
    let mut emu_args = vec!["--format", format, "--delay", "1.5"];
    emu_args.extend_from_slice(extra_emulator);
    let mut emu = emulator(&emu_args, &link);
    let o = bin()
        .args(["teleop", "--format", format, "--port"])
        .arg(&link)
        .args([
            "--duration",
            "20.5",
            "--json",
            "--quiet",
            "--foxglove",
            "127.0.0.1:0",
            "--record",
        ])
        .arg(&rec)
        .output()
        .unwrap();
    let r = outcome(&o, &mut emu);
    assert_eq!(r["grasp"]["success"], true, "{format}: no grasp: {r}");
    // What the emulated glove received the other way: vibration patterns (raw only).
    let mut heard = String::new();
    use std::io::Read;
    let _ = emu.stderr.take().unwrap().read_to_string(&mut heard);
    let felt: Vec<&str> = heard
        .lines()
        .filter_map(|l| l.strip_prefix("feedback "))
        .collect();
    eprintln!("{format}: the glove felt {felt:?}");
    if format == "raw" {
        for pattern in ["regained", "contact", "held"] {
            assert!(
                felt.iter().any(|l| l.ends_with(&format!(" {pattern}"))),
                "no {pattern} feedback at the glove: {heard}"
            );
        }
        assert!(!heard.contains("feedback: skipped"), "{heard}");
    } else {
        assert!(felt.is_empty(), "a seed glove got feedback: {heard}");
    }
    let live = &r["live"];
    let samples = live["samples"].as_u64().unwrap();
    let expected = if format == "raw" { 3000 } else { 200 };
    assert!(samples > expected, "{format}: {samples} samples");
    // At most the first piece after opening may be partial (seed); nothing else is bad.
    let bad: u64 = live["bad"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert!(bad <= 1, "{format}: {live}");
    assert_eq!(live["lost_samples"], 0);
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    assert!(recording.truncated.is_none());
    let serial = &recording.topics["/glove/serial"];
    assert_eq!(serial.count as u64, live["lines"].as_u64().unwrap());
    if format == "raw" {
        assert_eq!(recording.topics["/glove/raw"].count as u64, samples);
    }
    assert!(recording.topics["/joints"].count > 1500);
    let events: Vec<serde_json::Value> = recording.json("/grasp").unwrap();
    assert!(events.iter().any(|e| e["kind"] == "held"), "{events:?}");
    // Every sample's way through the stages is traced, and the stages add up to the total.
    let traced: Vec<glovetwin::record::LatencyMsg> = recording.json("/latency").unwrap();
    assert!(
        traced.len() as u64 > samples / 2,
        "{format}: {} traces for {samples} samples",
        traced.len()
    );
    for m in &traced {
        let sum = m.queued_us + m.estimate_us + m.map_us + m.ik_us + m.motors_us + m.physics_us;
        assert!(
            (sum - m.total_us).abs() < 2.0 && m.total_us > 0.0 && m.recorded_us.is_some(),
            "{m:?}"
        );
    }
    let mut totals: Vec<f64> = traced.iter().map(|m| m.total_us).collect();
    totals.sort_by(f64::total_cmp);
    let p50 = totals[totals.len() / 2];
    // A live session steps its physics every 2 ms against the wall clock, acting on lines
    // between the steps: a sample's targets are used within a step (1.2-1.7 ms at the median
    // in the bench; 5.6-7.6 ms when the five steps of a tick ran together).
    assert!(p50 < 5_000.0, "{format}: median latency {p50:.0} µs");
}

#[test]
fn the_emulated_raw_glove_grasps_through_teleop() {
    teleop_over_emulator("raw", &[]);
}

#[test]
fn the_emulated_seed_glove_grasps_through_teleop() {
    // The 2010 firmware's own estimate loses the reach (its tests show it); a glove printing
    // the true pose in its format exercises the protocol, the 9600-baud pacing and the mapping.
    teleop_over_emulator("seed", &["--seed-source", "truth"]);
}

fn reader(path: &str, baud: u32) -> (mpsc::Receiver<LinkEvent>, Arc<AtomicBool>) {
    let (tx, rx) = mpsc::channel();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let options = LinkOptions {
        path: path.to_string(),
        baud,
        max_line: 256,
        max_backoff: Duration::from_millis(200),
        trust_first_line: false,
    };
    std::thread::spawn(move || read_link(options, s, tx));
    (rx, stop)
}

fn wait_connected(rx: &mpsc::Receiver<LinkEvent>) {
    loop {
        match rx.recv_timeout(Duration::from_secs(5)) {
            Ok(LinkEvent::Connected { .. }) => return,
            Ok(_) => {}
            Err(e) => panic!("the reader did not connect: {e}"),
        }
    }
}

#[test]
fn seed_lines_at_9600_baud_read_back_as_sent() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/seed2010/seed2010-reach-turn-grasp.serial.txt"),
    )
    .unwrap();
    let sent: Vec<String> = text
        .split_inclusive("\r\n")
        .take(30)
        .map(String::from)
        .collect();
    let mut t = 0.0;
    let lines: Vec<TimedLine> = sent
        .iter()
        .map(|l| {
            t += wire_time(l.len(), 9600).as_secs_f64();
            TimedLine { t, text: l.clone() }
        })
        .collect();
    let (mut master, slave) = pair();
    let path = slave.name().unwrap();
    drop(slave);
    master.set_timeout(Duration::from_millis(200)).unwrap();
    let (rx, stop) = reader(&path, 9600);
    wait_connected(&rx);
    // A line boundary first, so the reader's first line is whole.
    master.write_all(b"\r\n").unwrap();
    let start = Instant::now();
    let report = emulate::play(&lines, &mut master, 9600, start, &|| false);
    assert_eq!(report.lines, sent.len());
    let mut got = Vec::new();
    let mut last_at = start;
    while got.len() < sent.len() {
        match rx.recv_timeout(Duration::from_secs(3)) {
            Ok(LinkEvent::Line { at, text }) => {
                got.push(text);
                last_at = at;
            }
            Ok(LinkEvent::Bad { why, .. }) => panic!("bad line: {why}"),
            Ok(_) => {}
            Err(e) => panic!("{} of {} lines: {e}", got.len(), sent.len()),
        }
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    for (s, g) in sent.iter().zip(&got) {
        assert_eq!(SeedLine::parse(s).unwrap(), SeedLine::parse(g).unwrap());
        assert_eq!(s.trim_end(), g);
    }
    // The 2010 pacing: ~15 lines/s, the wire time of the bytes at 9600 baud.
    let span = last_at.duration_since(start).as_secs_f64();
    let wire = lines.last().unwrap().t;
    assert!(
        span > 0.95 * wire && span < wire + 0.5,
        "{span:.2} s for {wire:.2} s of wire time"
    );
    let rate = sent.len() as f64 / span;
    assert!((13.0..17.0).contains(&rate), "{rate:.1} lines/s");
}

/// The demo's reach-grasp-lift performed by a synthetic glove with `profile` (noise seed 3).
fn demo_glove(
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

fn raw_lines() -> Vec<TimedLine> {
    emulate::raw_lines(
        &demo_glove(glovetwin::glove::SensorProfile::imu6()),
        115_200,
    )
}

fn nan_line(seq: u32) -> String {
    let body = format!("GT,{seq},1000,nan,0,0,0,0,16384,500,400");
    let cs = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{cs:02X}\r\n")
}

/// A pty pair whose master is not inherited by the processes other tests spawn meanwhile (a
/// copy of it in a child would keep an "unplugged" pty alive).
fn pair() -> (TTYPort, TTYPort) {
    let (master, slave) = TTYPort::pair().unwrap();
    use std::os::fd::AsRawFd;
    // SAFETY: fcntl on a descriptor this process owns.
    unsafe { libc::fcntl(master.as_raw_fd(), libc::F_SETFD, libc::FD_CLOEXEC) };
    (master, slave)
}

/// A new pty, with `link` pointing at it.
fn plug(link: &Path) -> TTYPort {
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
fn wait_for_reader(port: &mut TTYPort) {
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
fn send(port: &mut TTYPort, lines: &[TimedLine]) {
    let t0 = lines[0].t;
    let shifted: Vec<TimedLine> = lines
        .iter()
        .map(|l| TimedLine {
            t: l.t - t0 + 0.001,
            text: l.text.clone(),
        })
        .collect();
    let r = emulate::play(&shifted, port, 115_200, Instant::now(), &|| false);
    assert_eq!(r.not_taken, 0);
}

/// Starts `teleop` on the glove at `link` (which need not exist yet: it retries) for `seconds`,
/// recording to `rec`, streaming to Foxglove on a free port; its report comes as `--json`.
fn spawn_teleop(format: &str, link: &Path, seconds: f64, rec: &Path) -> Child {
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

#[test]
fn a_misbehaving_glove_costs_counted_lines_never_the_session() {
    let dir = tempfile::tempdir().unwrap();
    let link: PathBuf = dir.path().join("glove");
    let rec = dir.path().join("faults.mcap");
    let lines = raw_lines();
    // teleop starts first: a child inherits open descriptors, and a copy of the pty's master
    // in it would keep the "unplugged" pty alive. Until the port exists it retries.
    let teleop = spawn_teleop("raw", &link, 13.0, &rec);
    let mut port = plug(&link);
    wait_for_reader(&mut port);
    std::thread::sleep(Duration::from_millis(200));
    // 2 s of good samples (the hand at rest), then every kind of fault.
    let per_s = 200;
    send(&mut port, &lines[..2 * per_s]);
    let junk: Vec<Vec<u8>> = vec![
        b"hello glove\r\n".to_vec(),
        b"GT,1,2,3\r\n".to_vec(),
        b"$$$$\r\n".to_vec(),
    ];
    for j in &junk {
        port.write_all(j).unwrap();
    }
    for l in &lines[2 * per_s..2 * per_s + 3] {
        // Truncated: cut before the checksum.
        let cut = &l.text[..l.text.len() / 2];
        port.write_all(format!("{cut}\r\n").as_bytes()).unwrap();
    }
    for _ in 0..2 {
        port.write_all(&[b'7'; 400]).unwrap();
        port.write_all(b"\r\n").unwrap();
    }
    port.write_all(nan_line(5000).as_bytes()).unwrap();
    port.write_all(nan_line(5001).as_bytes()).unwrap();
    port.write_all(b"\xff\xfe\x00\x01binary\r\n").unwrap();
    send(&mut port, &lines[2 * per_s + 3..3 * per_s]);
    // A pause: the glove stops talking for 1.5 s.
    std::thread::sleep(Duration::from_millis(1500));
    send(&mut port, &lines[3 * per_s..4 * per_s]);
    // Unplugged: the pty goes away; plugged back 0.8 s later under the same name. (Bytes still
    // in the pty when it goes are lost, as on a real cable: let the reader drain them first, so
    // the counts below are exact.)
    std::thread::sleep(Duration::from_millis(150));
    drop(port);
    std::thread::sleep(Duration::from_millis(800));
    let mut port = plug(&link);
    wait_for_reader(&mut port);
    std::thread::sleep(Duration::from_millis(200));
    send(&mut port, &lines[4 * per_s..5 * per_s]);
    // And the glove closes early: the session runs to its end, holding.
    std::thread::sleep(Duration::from_millis(150));
    drop(port);
    let o = teleop.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let r = json(&o);
    let live = &r["live"];
    let bad = &live["bad"];
    let count = |k: &str| bad[k].as_u64().unwrap_or(0);
    assert_eq!(count("not a sample"), 3, "{live}");
    assert_eq!(count("checksum"), 3, "{live}");
    assert_eq!(count("overlong"), 2, "{live}");
    assert_eq!(count("value"), 2, "{live}");
    assert_eq!(count("not text"), 1, "{live}");
    assert_eq!(count("partial"), 0, "{live}");
    // The three truncated lines took their samples' sequence numbers with them.
    assert_eq!(live["samples"].as_u64().unwrap(), 5 * per_s as u64 - 3);
    assert_eq!(live["lost_samples"], 3);
    assert_eq!(live["connects"], 2);
    assert!(live["losses"].as_u64().unwrap() >= 2, "{live}");
    assert!(live["longest_silence"].as_f64().unwrap() >= 1.4, "{live}");
    // The recording holds it all, marks the loss, and is whole.
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    assert!(recording.truncated.is_none());
    assert_eq!(
        recording.topics["/glove/serial"].count as u64,
        live["lines"].as_u64().unwrap()
    );
    let logs = log_messages(&recording);
    assert!(logs.iter().any(|l| l.starts_with("glove lost")), "{logs:?}");
    assert!(
        logs.iter()
            .filter(|l| l.starts_with("glove connected"))
            .count()
            >= 2
    );
    // While the glove was silent, the tool target held still.
    let serial: Vec<serde_json::Value> = recording.json("/glove/serial").unwrap();
    let times: Vec<f64> = serial.iter().map(|s| s["t"].as_f64().unwrap()).collect();
    let (g0, g1) = times
        .windows(2)
        .map(|w| (w[0], w[1]))
        .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)))
        .unwrap();
    let targets: Vec<_> = tool_targets(&recording)
        .into_iter()
        .filter(|(t, _)| *t > g0 + 0.6 && *t < g1)
        .collect();
    assert!(
        targets.len() > 20,
        "{} targets in the silence {g0:.2}..{g1:.2}",
        targets.len()
    );
    assert!(
        targets.iter().all(|t| t.1 == targets[0].1),
        "the target moved while stale"
    );
    // Each hold is an intervention the user can see: on /safety with its cause and duration,
    // on /log, and as the red target marker.
    let safety: Vec<glovetwin::record::SafetyMsg> = recording.json("/safety").unwrap();
    let stale: Vec<_> = safety
        .iter()
        .filter(|m| m.kind == glovetwin::teleop::InterventionKind::StaleGlove)
        .collect();
    let ends: Vec<_> = stale
        .iter()
        .filter(|m| m.edge == glovetwin::record::SafetyEdge::End)
        .collect();
    assert!(
        ends.iter()
            .any(|m| m.t > g0 && m.t < g1 + 0.2 && m.duration > 0.8 && m.scale == 0.0),
        "no stale-glove hold over the silence {g0:.2}..{g1:.2}: {stale:?}"
    );
    assert!(
        stale.iter().any(|m| m.cause.contains("glove lost")),
        "the unplug is not named: {stale:?}"
    );
    assert!(
        logs.iter().any(|l| l.starts_with("stale_glove: held")),
        "{logs:?}"
    );
    let red_in_silence = recording
        .messages
        .iter()
        .filter(|m| m.0 == "/tool/target/marker")
        .filter(|m| (m.1 as f64 * 1e-9) > g0 + 0.6 && (m.1 as f64 * 1e-9) < g1)
        .filter_map(|m| {
            use prost::Message;
            let u = foxglove::messages::SceneUpdate::decode(m.2.as_slice()).ok()?;
            u.entities.first()?.spheres.first()?.color
        })
        .collect::<Vec<_>>();
    assert!(
        red_in_silence.len() > 20 && red_in_silence.iter().all(|c| c.r > 0.9 && c.g < 0.2),
        "the marker is not red while the glove is silent: {red_in_silence:?}"
    );
    let _ = RawLine::parse(&lines[0].text).unwrap();
}

/// A free TCP port on localhost.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .unwrap()
}

#[test]
fn the_live_session_streams_its_topics_to_a_foxglove_client() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("glove");
    let port = free_port();
    let mut emu = emulator(&["--format", "raw", "--delay", "1.0"], &link);
    let mut teleop = bin()
        .args(["teleop", "--port"])
        .arg(&link)
        .args(["--duration", "8", "--quiet", "--no-record", "--foxglove"])
        .arg(format!("127.0.0.1:{port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Connect as Foxglove does: WebSocket with the SDK's subprotocol.
    let start = Instant::now();
    let mut socket = loop {
        let mut request = tungstenite::client::IntoClientRequest::into_client_request(format!(
            "ws://127.0.0.1:{port}"
        ))
        .unwrap();
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        match tungstenite::connect(request) {
            Ok((s, _)) => break s,
            Err(e) => {
                assert!(
                    start.elapsed() < Duration::from_secs(15),
                    "no live view: {e}"
                );
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    };
    let wanted = [
        "/tf",
        "/joints",
        "/glove/raw",
        "/hand/pose",
        "/grip",
        "/scene",
        "/glove/serial",
    ];
    let mut topics = std::collections::BTreeMap::new();
    let mut server_name = String::new();
    while !wanted.iter().all(|t| topics.contains_key(*t))
        && start.elapsed() < Duration::from_secs(15)
    {
        let Ok(msg) = socket.read() else { break };
        if let tungstenite::Message::Text(text) = msg {
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            match v["op"].as_str() {
                Some("serverInfo") => server_name = v["name"].as_str().unwrap_or("").into(),
                Some("advertise") => {
                    for c in v["channels"].as_array().unwrap() {
                        topics.insert(
                            c["topic"].as_str().unwrap().to_string(),
                            c["id"].as_u64().unwrap(),
                        );
                    }
                }
                _ => {}
            }
        }
    }
    assert_eq!(server_name, "glovetwin");
    for t in wanted {
        assert!(topics.contains_key(t), "{t} not advertised: {topics:?}");
    }
    // Subscribe to /joints and receive binary message data.
    let sub = serde_json::json!({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": topics["/joints"]}]});
    socket
        .send(tungstenite::Message::Text(sub.to_string().into()))
        .unwrap();
    let mut data = 0;
    while data < 5 && start.elapsed() < Duration::from_secs(20) {
        match socket.read() {
            Ok(tungstenite::Message::Binary(b)) if b.first() == Some(&1) => data += 1,
            Ok(_) => {}
            Err(_) => break,
        }
    }
    assert!(data >= 5, "only {data} /joints messages arrived");
    let _ = socket.close(None);
    let status = teleop.wait().unwrap();
    let _ = emu.kill();
    let _ = emu.wait();
    assert!(status.success());
}

/// Raw lines of a hand that rests open until `fist_at`, then holds a fist until `end`, read by a
/// glove whose flex sensors span 300 (open) … 700 (fist) counts.
fn glove_300_700() -> glovetwin::glove::SensorProfile {
    let mut profile = glovetwin::glove::SensorProfile::imu6();
    profile.flex_open = vec![300.0, 300.0];
    profile.flex_closed = vec![700.0, 700.0];
    profile
}

/// When the estimator, resting, reports itself calibrated (the grip calibration starts then).
fn calibrated_at() -> f64 {
    use glovetwin::glove::synthetic::{HandKeyframe, HandMotion, SyntheticOptions, generate};
    let profile = glove_300_700();
    let motion = HandMotion {
        name: "rest".into(),
        keyframes: vec![
            HandKeyframe::at_start(0.0, "rest"),
            HandKeyframe::at_start(6.0, "rest"),
        ],
    };
    let options = SyntheticOptions {
        seed: 2,
        noise: true,
        quantise: true,
    };
    let session = generate(&motion, &profile, options);
    let mut estimator = glovetwin::estimate::EstimatorKind::Full.build(&profile);
    session
        .samples
        .iter()
        .map(|s| estimator.update(s))
        .find(|e| e.calibrated)
        .map(|e| e.t)
        .unwrap()
}

fn open_then_fist(fist_at: f64, end: f64) -> Vec<TimedLine> {
    use glovetwin::glove::synthetic::{HandKeyframe, HandMotion, SyntheticOptions, generate};
    let profile = glove_300_700();
    let mut closing = HandKeyframe::at_start(fist_at, "close");
    closing.grip = 0.0;
    let mut fist = HandKeyframe::at_start(fist_at + 0.3, "fist");
    fist.grip = 1.0;
    let mut hold = HandKeyframe::at_start(end, "hold");
    hold.grip = 1.0;
    let motion = HandMotion {
        name: "grip calibration".into(),
        keyframes: vec![HandKeyframe::at_start(0.0, "rest"), closing, fist, hold],
    };
    let session = generate(
        &motion,
        &profile,
        SyntheticOptions {
            seed: 2,
            noise: true,
            quantise: true,
        },
    );
    emulate::raw_lines(&session, 115_200)
}

/// Runs a live session over `lines` (all delivered at once: samples are timed by the device
/// clock) with stored flex values that are wrong for this glove; returns the last /grip.
fn last_grip(lines: &[TimedLine], calibrate: Option<f64>) -> serde_json::Value {
    use glovetwin::serial::LiveFeed;
    use glovetwin::session::{GloveSettings, LiveSettings, SessionInput, SessionOptions};
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("grip.mcap");
    let (tx, rx) = mpsc::channel();
    let now = Instant::now();
    tx.send(LinkEvent::Connected { at: now }).unwrap();
    for l in lines {
        tx.send(LinkEvent::Line {
            at: now,
            text: l.text.trim_end().to_string(),
        })
        .unwrap();
    }
    let mut stored = glovetwin::glove::SensorProfile::imu6();
    stored.flex_open = vec![600.0, 600.0];
    stored.flex_closed = vec![900.0, 900.0];
    let glove = GloveSettings::new(stored.clone(), glovetwin::estimate::EstimatorKind::Full, 0);
    let input = SessionInput::Live(Box::new(LiveSettings {
        glove,
        format: WireFormat::Raw,
        feed: LiveFeed::new(rx, WireFormat::Raw, stored, now),
        stale_after: 0.5,
        max_tool_speed: 0.5,
        max_tool_turn_rate: 120f64.to_radians(),
        status: None,
        grip_calibration: calibrate,
        sensor_calibration: None,
        feedback: None,
    }));
    let options = SessionOptions {
        duration: Some(0.3),
        record: Some(rec.clone()),
        ..SessionOptions::default()
    };
    let robot = glovetwin::robot::Robot::default_arm().unwrap();
    glovetwin::session::run(robot, &options, input).unwrap_or_else(|e| panic!("{e}"));
    let r = glovetwin::record::read(&rec).unwrap();
    let grips: Vec<serde_json::Value> = r.json("/grip").unwrap();
    grips.last().cloned().unwrap()
}

#[test]
fn grip_calibration_learns_the_gloves_open_and_fist() {
    // With the stored values (600 … 900) this glove's fist (700) reads a third closed: the
    // gripper never closes. Calibrated (open, then fist, 1.5 s each, after the rest), it does.
    // The hand follows the prompts: open for the first 1.5 s after calibration, then a fist.
    let fist_at = calibrated_at() + 1.5 + 0.05;
    let lines = open_then_fist(fist_at, fist_at + 4.0);
    let stored = last_grip(&lines, None);
    assert_eq!(stored["closed"], false, "{stored}");
    assert!(stored["value"].as_f64().unwrap() < 0.5, "{stored}");
    let calibrated = last_grip(&lines, Some(1.5));
    assert_eq!(calibrated["closed"], true, "{calibrated}");
    assert!(calibrated["value"].as_f64().unwrap() > 0.9, "{calibrated}");
}

#[test]
fn teleop_guides_the_six_face_calibration_saves_it_and_grasps_with_it() {
    // A datasheet-grade glove performs the six-face procedure, then the scenario; teleop
    // --calibrate collects the procedure while the arm waits, fits and saves it, waits for the
    // glove to rest palm down, and goes on with the calibration applied.
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("glove");
    let rec = dir.path().join("session.mcap");
    let cal = dir.path().join("glove.toml");
    let glove = [
        "--format",
        "raw",
        "--profile",
        "imu6-datasheet",
        "--seed",
        "3",
    ];
    let mut emu_args = vec!["--delay", "1.5", "--six-face"];
    emu_args.extend_from_slice(&glove);
    let mut emu = emulator(&emu_args, &link);
    let o = bin()
        .arg("teleop")
        .args(glove.iter().take(4))
        .arg("--port")
        .arg(&link)
        .arg("--calibrate")
        .arg(&cal)
        .args([
            "--duration",
            "50",
            "--json",
            "--quiet",
            "--foxglove",
            "127.0.0.1:0",
        ])
        .arg("--record")
        .arg(&rec)
        .output()
        .unwrap();
    let r = outcome(&o, &mut emu);
    assert_eq!(r["grasp"]["success"], true, "no grasp: {r}");
    let c = glovetwin::glove::SensorCalibration::load(&cal).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.profile, "imu6-datasheet");
    // The fit corrected something: an uncalibrated datasheet part is off by tens of mg.
    assert!(c.accel.offset().norm() > 0.02, "{c:?}");
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    let logs = log_messages(&recording);
    assert!(
        logs.iter()
            .any(|l| l.starts_with("sensor calibration applied")),
        "{logs:?}"
    );
    // The recording carries the calibration and the sample it took effect at…
    let applied: Vec<glovetwin::record::SensorCalibrationApplied> = recording
        .json(glovetwin::record::topics_names::GLOVE_CALIBRATION)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(applied.len(), 1, "{applied:?}");
    assert_eq!(
        applied[0].calibration, c,
        "the recorded calibration is the saved one"
    );
    // …and its re-run applies it there: calibrated, the ball grasped again. (A live session's
    // re-run is not bit for bit: its samples reached the control loop by the wall clock.)
    let resim = bin()
        .args(["replay", "--resim", "--json"])
        .arg(&rec)
        .output()
        .unwrap();
    let report: serde_json::Value = serde_json::from_slice(&resim.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&resim.stderr)));
    assert_eq!(report["report"]["glove"]["calibrated"], true, "{report}");
    assert_eq!(report["report"]["grasp"]["success"], true, "{report}");
}

/// The `/tool/target` positions of a recording, with their times (s).
fn tool_targets(recording: &glovetwin::record::Recording) -> Vec<(f64, nalgebra::Vector3<f64>)> {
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

#[test]
fn a_glove_unplugged_mid_reach_takes_over_where_the_arm_was_without_a_step() {
    let _one_at_a_time = live_session();
    let dir = tempfile::tempdir().unwrap();
    let link: PathBuf = dir.path().join("glove");
    let rec = dir.path().join("replug.mcap");
    // A glove printing its absolute pose (the seed format with the true pose): after the
    // outage its first line is wherever the hand went meanwhile.
    let lines = glovetwin::estimate::seed_glove::lines_from(
        &demo_glove(glovetwin::glove::SensorProfile::seed2010()),
        WireFormat::Seed,
        9600,
        glovetwin::serial::SeedSource::Truth,
    );
    let (cut, back) = (4.0, 5.2);
    let before: Vec<TimedLine> = lines.iter().filter(|l| l.t < cut).cloned().collect();
    let after: Vec<TimedLine> = lines
        .iter()
        .filter(|l| l.t >= back && l.t < back + 2.5)
        .cloned()
        .collect();
    let at = |l: &TimedLine| {
        let p = SeedLine::parse(l.text.trim_end()).unwrap().position_cm;
        nalgebra::Vector3::from(p) / 100.0
    };
    let moved = (at(&after[0]) - at(before.last().unwrap())).norm();
    assert!(
        moved > 0.05,
        "the hand moved only {moved:.3} m in the outage"
    );
    let teleop = spawn_teleop("seed", &link, 9.0, &rec);
    let mut port = plug(&link);
    wait_for_reader(&mut port);
    send(&mut port, &before);
    std::thread::sleep(Duration::from_millis(150));
    drop(port);
    std::thread::sleep(Duration::from_millis(900));
    let mut port = plug(&link);
    wait_for_reader(&mut port);
    send(&mut port, &after);
    let o = teleop.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let recording = glovetwin::record::read(&rec).unwrap_or_else(|e| panic!("{e}"));
    // The takeover: the end of the stale-glove hold.
    let safety: Vec<glovetwin::record::SafetyMsg> = recording.json("/safety").unwrap();
    let targets = tool_targets(&recording);
    let last_target = targets.last().unwrap().0;
    // (The glove falls silent again at the end, until the session ends: not a takeover.)
    let returned = safety
        .iter()
        .filter(|m| {
            m.kind == glovetwin::teleop::InterventionKind::StaleGlove
                && m.edge == glovetwin::record::SafetyEdge::End
                && m.duration > 0.5
                && m.t < last_target - 1.0
        })
        .map(|m| m.t)
        .next_back()
        .unwrap_or_else(|| panic!("no stale-glove hold ended: {safety:?}"));
    let held = targets.iter().rfind(|t| t.0 <= returned).unwrap().1;
    // In the first 0.15 s back the target stays within 1 cm of where the arm was held
    // (without the takeover it heads for the hand's new place, over 5 cm away, at 0.5 m/s),
    // and no tick steps it more than the ramped-in speed limit allows.
    let next: Vec<_> = targets
        .iter()
        .filter(|t| t.0 > returned && t.0 < returned + 0.15)
        .collect();
    assert!(next.len() > 5, "{} targets after the return", next.len());
    let drift = next.iter().map(|t| (t.1 - held).norm()).fold(0.0, f64::max);
    assert!(
        drift < 0.01,
        "the target moved {drift:.3} m right after the glove came back"
    );
    // From then on the tool follows the hand's motion since the return, not the hand's
    // place: the outage's motion is never made up for.
    let hands: Vec<glovetwin::record::HandEstimateMsg> = recording.json("/hand/estimate").unwrap();
    let hand_at = |t: f64| {
        let h = hands.iter().rfind(|h| h.t <= t).unwrap();
        nalgebra::Vector3::from(h.position)
    };
    // (The hold's end is its last tick: the first estimate after it is the glove's return.)
    let hand0 = nalgebra::Vector3::from(hands.iter().find(|h| h.t > returned).unwrap().position);
    let late: Vec<f64> = targets
        .iter()
        .filter(|t| t.0 > returned + 0.7 && t.0 < returned + 1.2)
        .map(|t| ((t.1 - held) - (hand_at(t.0) - hand0)).norm())
        .collect();
    assert!(late.len() > 20, "{} targets", late.len());
    let off = late.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "takeover: hand moved {moved:.3} m in the outage; target drift in 0.15 s {drift:.4} m; off the hand's motion {off:.4} m"
    );
    assert!(
        off < 0.02,
        "the target is {off:.3} m off the hand's motion since the return"
    );
    let steps = targets
        .windows(2)
        .filter(|w| w[0].0 >= returned)
        .map(|w| (w[1].1 - w[0].1).norm() / (w[1].0 - w[0].0).max(1e-3))
        .fold(0.0, f64::max);
    // (Live commands are timed by the wall clock, the recorded ticks by session time: a few
    // percent between the two.)
    assert!(steps <= 0.5 * 1.1, "a target step at {steps:.3} m/s");
}
