//! Live teleoperation over real pseudo-terminals (no mocks): the glove emulator on one end and
//! `glovetwin teleop` on the other, in both formats; the 2010 format's pacing and values at
//! 9600 baud; and a glove that misbehaves in every way a cable and a firmware can.

use glovetwin::serial;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use glovetwin::serial::TimedLine;
use glovetwin::serial::{LinkEvent, LinkOptions, read_link};
use glovetwin::serial::{RawLine, SeedLine, wire_time};
use serialport::SerialPort;

use crate::common::pty::{
    bin, demo_glove, emulator, json, live_session, log_messages, outcome, pair, plug, send,
    spawn_teleop, tool_targets, wait_for_reader,
};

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
    // Every control tick is timed against the wall clock: 20.5 s at 100 Hz; those that started
    // a whole period late are counted (a loaded 2-core host may have a few).
    let timing = &r["live_timing"];
    let ticks = timing["ticks"].as_u64().unwrap();
    let overruns = timing["tick_overruns"].as_u64().unwrap();
    assert!((2040..=2060).contains(&ticks), "{format}: {timing}");
    assert!(overruns < ticks / 10, "{format}: {timing}");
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
        // And how late its tick started: what the loop's lateness was when it acted on it.
        assert!(m.tick_late_us.is_some_and(|l| l >= 0.0), "{m:?}");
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
    let report = serial::play_lines(&lines, &mut master, 9600, start, &|| false);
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

fn raw_lines() -> Vec<TimedLine> {
    serial::raw_lines(
        &demo_glove(glovetwin::glove::SensorProfile::imu6()),
        115_200,
    )
}

fn nan_line(seq: u32) -> String {
    let body = format!("GT,{seq},1000,nan,0,0,0,0,16384,500,400");
    let cs = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("${body}*{cs:02X}\r\n")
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
    // And it re-runs from its recorded link bit for bit: bad lines, the pause, the unplug and
    // the early close included.
    assert_rerun_is_identical(&rec);
}

/// `replay --resim` of a live recording reproduces every joint state and grasp event.
pub(crate) fn assert_rerun_is_identical(rec: &std::path::Path) {
    let recording = glovetwin::record::read(rec).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        recording.topics["/glove/link"].count > 0,
        "no /glove/link recorded"
    );
    let out =
        glovetwin::analysis::resim(&recording, None, &[], None).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        out.identical() && out.compared == out.recorded_states && out.compared > 500,
        "{} of {} joint states differ ({} compared), events same: {}; {:?}",
        out.differing,
        out.recorded_states,
        out.compared,
        out.same_events,
        out.differences
    );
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
