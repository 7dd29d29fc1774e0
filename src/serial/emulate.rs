//! A glove without hardware: a synthetic glove session turned into the `raw` lines a glove
//! would send, due at the times it would send them ([`raw_lines`]), and any timed lines played
//! onto a port in real time ([`play`]). The `seed` format's lines come from the 2010 firmware,
//! which lives downstream in `estimate::seed_glove` (with the one dispatcher over both
//! formats, `estimate::seed_glove::wire_lines`).

use std::io::Write;
use std::time::{Duration, Instant};

use super::{Pacer, RawLine, wire_time};
use crate::glove::Phase;
use crate::glove::synthetic::SyntheticSession;

/// A line and when the glove has finished sending it (s of session time).
#[derive(Clone, Debug, PartialEq)]
pub struct TimedLine {
    /// When the line's last byte has left the glove (s of session time).
    pub t: f64,
    /// The line, line ending included.
    pub text: String,
}

/// The `raw` lines a glove performing `session` sends at `baud`: one line per run-phase sample
/// (the burst of a 2010-style profile is the glove's own business), sent as it is read; lines
/// that do not fit the baud rate are late, never dropped.
pub fn raw_lines(session: &SyntheticSession, baud: u32) -> Vec<TimedLine> {
    let mut out = Vec::new();
    let mut line_free = 0.0f64;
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
    out
}

/// How a played session went.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PlayReport {
    /// Lines written.
    pub lines: usize,
    /// Bytes written.
    pub bytes: usize,
    /// Lines the port did not take (nobody reading and its buffer full).
    pub not_taken: usize,
    /// Wall-clock seconds from `start` to the end of playing.
    pub seconds: f64,
}

/// Writes `lines` to `port` in real time from `start`: each line once its time has come and
/// the line is free at `baud`. A write the port does not take in time (nobody reading) drops
/// that line, as a glove streaming into nothing would. Stops early when `stop` returns true.
pub fn play_lines(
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

    fn session(profile: SensorProfile) -> SyntheticSession {
        crate::glove::synthetic::reach_session(&profile)
    }

    #[test]
    fn raw_lines_carry_every_run_sample_in_order() {
        let s = session(SensorProfile::imu6());
        let run: Vec<_> = s
            .samples
            .iter()
            .filter(|x| x.raw.phase == Phase::Run)
            .collect();
        let lines = raw_lines(&s, 115_200);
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
}
