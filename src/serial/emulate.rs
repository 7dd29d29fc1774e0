//! A glove without hardware: a synthetic glove session turned into the lines a real glove
//! would send, in either format, due at the times it would send them, and played onto a port.

use std::io::Write;
use std::time::{Duration, Instant};

use super::{Pacer, RawLine, wire_time};
use crate::estimate::{Estimator, SeedEstimator};
use crate::glove::synthetic::SyntheticSession;
use crate::glove::{GloveSample, Phase};

/// What goes over the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WireFormat {
    /// The 2010 firmware's printed estimate: `angle,x,y,z,index,thumb` CRLF, 9600 baud.
    Seed,
    /// glovetwin's checksummed sensor samples (assets/glove-raw-protocol.md), 115200 baud.
    Raw,
}

impl WireFormat {
    pub fn default_baud(self) -> u32 {
        match self {
            WireFormat::Seed => 9600,
            WireFormat::Raw => 115_200,
        }
    }
}

/// Where a `seed`-format glove's printed pose comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SeedSource {
    /// The 2010 firmware's own estimate, quirks included (what that glove really sent).
    #[default]
    Firmware,
    /// The true hand pose, printed the firmware's way: a glove with perfect guidance, to
    /// exercise the protocol and the mapping without the 2010 estimator's errors.
    Truth,
}

/// A line and when the glove has finished sending it (s of session time).
#[derive(Clone, Debug, PartialEq)]
pub struct TimedLine {
    pub t: f64,
    pub text: String,
}

/// The lines a glove performing `session` sends at `baud`.
///
/// `raw`: one line per sample (its run-phase samples: the burst of a 2010-style profile is the
/// glove's own business), sent as it is read; lines that do not fit the baud rate are late,
/// never dropped. `seed`: the 2010 firmware's loop — calibrate on the burst, then per pass read
/// the sensors (the sample nearest the pass), integrate, print; a pass lasts as long as its
/// line takes to send plus the loop's 1 ms wait, so at 9600 baud the glove prints ~15 lines/s.
pub fn lines(session: &SyntheticSession, format: WireFormat, baud: u32) -> Vec<TimedLine> {
    lines_from(session, format, baud, SeedSource::Firmware)
}

/// [`lines`], choosing what a `seed` glove prints.
pub fn lines_from(
    session: &SyntheticSession,
    format: WireFormat,
    baud: u32,
    source: SeedSource,
) -> Vec<TimedLine> {
    let mut out = Vec::new();
    let mut line_free = 0.0f64;
    match format {
        WireFormat::Raw => {
            let run = session.samples.iter().filter(|s| s.raw.phase == Phase::Run);
            for (seq, s) in run.enumerate() {
                let text = RawLine {
                    seq: seq as u32,
                    t_us: (s.t * 1e6).round() as u32,
                    gyro: s.raw.gyro,
                    accel: s.raw.accel,
                    flex: s.raw.flex.clone(),
                }
                .encode();
                let start = s.t.max(line_free);
                line_free = start + wire_time(text.len(), baud).as_secs_f64();
                out.push(TimedLine { t: line_free, text });
            }
        }
        WireFormat::Seed => {
            let mut firmware = SeedEstimator::new(&session.profile);
            let samples: &[GloveSample] = &session.samples;
            let mut i = 0;
            while i < samples.len() && samples[i].raw.phase == Phase::Calibration {
                firmware.update(&samples[i]);
                i += 1;
            }
            let mut pass_at = samples.get(i).map_or(0.0, |s| s.t);
            while i < samples.len() {
                // The read of this pass: the sample nearest the pass's start, later than the
                // previous pass's.
                while i + 1 < samples.len() && samples[i + 1].t <= pass_at {
                    i += 1;
                }
                if i + 1 < samples.len()
                    && samples[i].t < pass_at
                    && samples[i + 1].t - pass_at < pass_at - samples[i].t
                {
                    i += 1;
                }
                let Some(s) = samples.get(i) else { break };
                firmware.update(s);
                let Some(mut printed) = firmware.last_output().copied() else {
                    i += 1;
                    continue;
                };
                if let (SeedSource::Truth, Some(truth)) = (source, session.truth.get(i)) {
                    let p = truth.position * 100.0;
                    printed.angle = truth.orientation.euler_angles().2 as f32;
                    printed.position_cm = [p.x as f32, p.y as f32, p.z as f32];
                }
                let text = crate::estimate::seed_firmware::format_line(&printed);
                let send = wire_time(text.len(), baud).as_secs_f64();
                out.push(TimedLine {
                    t: s.t + send,
                    text,
                });
                pass_at = s.t + send + 0.001;
                i += 1;
            }
        }
    }
    out
}

/// How a played session went.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PlayReport {
    pub lines: usize,
    pub bytes: usize,
    /// Lines the port did not take (nobody reading and its buffer full).
    pub not_taken: usize,
    pub seconds: f64,
}

/// Writes `lines` to `port` in real time from `start`: each line once its time has come and
/// the line is free at `baud`. A write the port does not take in time (nobody reading) drops
/// that line, as a glove streaming into nothing would. Stops early when `stop` returns true.
pub fn play(
    lines: &[TimedLine],
    port: &mut dyn Write,
    baud: u32,
    start: Instant,
    stop: &dyn Fn() -> bool,
) -> PlayReport {
    let mut pacer = Pacer::new(baud);
    let mut report = PlayReport::default();
    for line in lines {
        if stop() {
            break;
        }
        let send_start = line.t - wire_time(line.text.len(), baud).as_secs_f64();
        let due = start + Duration::from_secs_f64(send_start.max(0.0));
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        pacer.book(line.text.len());
        match port
            .write_all(line.text.as_bytes())
            .and_then(|_| port.flush())
        {
            Ok(()) => {
                report.lines += 1;
                report.bytes += line.text.len();
            }
            Err(_) => report.not_taken += 1,
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::glove::SensorProfile;
    use crate::glove::synthetic::{HandKeyframe, HandMotion, SyntheticOptions, generate};

    fn session(profile: SensorProfile) -> SyntheticSession {
        let mut reach = HandKeyframe::at_start(2.0, "reach");
        reach.position = [0.2, 0.0, 0.0];
        let motion = HandMotion {
            name: "reach".into(),
            keyframes: vec![HandKeyframe::at_start(0.0, "rest"), reach],
        };
        generate(
            &motion,
            &profile,
            SyntheticOptions {
                seed: 1,
                noise: true,
                quantise: true,
            },
        )
    }

    #[test]
    fn raw_lines_carry_every_run_sample_in_order() {
        let s = session(SensorProfile::imu6());
        let run: Vec<_> = s
            .samples
            .iter()
            .filter(|x| x.raw.phase == Phase::Run)
            .collect();
        let lines = lines(&s, WireFormat::Raw, 115_200);
        assert_eq!(lines.len(), run.len());
        for (k, (l, s)) in lines.iter().zip(&run).enumerate() {
            let parsed = RawLine::parse(&l.text).unwrap();
            assert_eq!(parsed.seq as usize, k);
            assert_eq!((parsed.gyro, parsed.accel), (s.raw.gyro, s.raw.accel));
            assert_eq!(parsed.flex, s.raw.flex);
            assert!(l.t >= s.t);
        }
        assert!(lines.windows(2).all(|w| w[1].t > w[0].t));
    }

    #[test]
    fn seed_lines_come_at_the_2010_pace() {
        let s = session(SensorProfile::seed2010());
        let lines = lines(&s, WireFormat::Seed, 9600);
        let span = lines.last().unwrap().t - lines[0].t;
        let rate = (lines.len() - 1) as f64 / span;
        assert!((12.0..18.0).contains(&rate), "{rate} lines/s");
        for l in &lines {
            assert!(l.text.ends_with("\r\n"));
            assert!(
                super::super::SeedLine::parse(&l.text).is_ok(),
                "{:?}",
                l.text
            );
        }
    }
}
