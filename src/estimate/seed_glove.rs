//! The 2010 glove as a line source for the emulator: its firmware loop
//! (assets/seed-glove-2010.md, "Firmware algorithm (per sample)") run over a synthetic
//! session, each pass's estimate printed in the `seed` format
//! ([`crate::serial::seed_format`]) and timed as the 9600-baud line would leave the glove.
//!
//! This lives on the estimate side because the printed values are the firmware's estimate;
//! the serial stage only knows how a line is printed and paced. [`wire_lines`] is the one
//! place that picks the lines of either format.

use super::{Estimator, SeedEstimator};
use crate::glove::synthetic::SyntheticSession;
use crate::glove::{GloveSample, Phase};
use crate::serial::print_line;
use crate::serial::{SeedSource, WireFormat, wire_time};
use crate::serial::{TimedLine, raw_lines};

/// The loop's wait at the end of each pass (`delay(1)`), s.
const LOOP_WAIT: f64 = 0.001;

/// The lines a glove performing `session` sends at `baud` in `format`; for `seed`, `source`
/// picks what it prints (the firmware's estimate or the true pose).
///
/// `raw`: [`raw_lines`]. `seed`: [`printed_lines`].
pub fn wire_lines(
    session: &SyntheticSession,
    format: WireFormat,
    baud: u32,
    source: SeedSource,
) -> Vec<TimedLine> {
    match format {
        WireFormat::Raw => raw_lines(session, baud),
        WireFormat::Seed => printed_lines(session, baud, source),
    }
}

/// The 2010 firmware's loop over `session`: calibrate on the burst, then per pass read the
/// sensors (the sample nearest the pass), integrate, print; a pass lasts as long as its line
/// takes to send at `baud` plus the loop's 1 ms wait, so at 9600 baud the glove prints ~15
/// lines/s. With [`SeedSource::Truth`] each line carries the true pose instead of the
/// firmware's estimate (flex counts as read either way).
pub fn printed_lines(session: &SyntheticSession, baud: u32, source: SeedSource) -> Vec<TimedLine> {
    let mut out = Vec::new();
    let mut firmware = SeedEstimator::new(&session.profile);
    let samples: &[GloveSample] = &session.samples;
    let mut i = 0;
    while i < samples.len() && samples[i].raw.phase == Phase::Calibration {
        firmware.update(&samples[i]);
        i += 1;
    }
    let mut pass_at = samples.get(i).map_or(0.0, |s| s.t);
    while i < samples.len() {
        i = read_of_pass(samples, i, pass_at);
        let Some(s) = samples.get(i) else { break };
        firmware.update(s);
        let Some(printed) = firmware.last_output() else {
            i += 1;
            continue;
        };
        let (mut angle, mut position_cm) = (printed.angle, printed.position_cm);
        if let (SeedSource::Truth, Some(truth)) = (source, session.truth.get(i)) {
            let p = truth.position * 100.0;
            angle = truth.orientation.euler_angles().2 as f32;
            position_cm = [p.x as f32, p.y as f32, p.z as f32];
        }
        let text = print_line(angle, position_cm, printed.index, printed.thumb);
        let send = wire_time(text.len(), baud).as_secs_f64();
        out.push(TimedLine {
            t: s.t + send,
            text,
        });
        pass_at = s.t + send + LOOP_WAIT;
        i += 1;
    }
    out
}

/// The read of a pass starting at `pass_at`: from sample `i` on, the sample nearest the
/// pass's start (later than the previous pass's).
fn read_of_pass(samples: &[GloveSample], mut i: usize, pass_at: f64) -> usize {
    while i + 1 < samples.len() && samples[i + 1].t <= pass_at {
        i += 1;
    }
    if i + 1 < samples.len()
        && samples[i].t < pass_at
        && samples[i + 1].t - pass_at < pass_at - samples[i].t
    {
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::glove::SensorProfile;
    use crate::serial::SeedLine;

    fn session(profile: SensorProfile) -> SyntheticSession {
        crate::glove::synthetic::reach_session(&profile)
    }

    #[test]
    fn seed_lines_come_at_the_2010_pace() {
        let s = session(SensorProfile::seed2010());
        let lines = wire_lines(&s, WireFormat::Seed, 9600, SeedSource::Firmware);
        let span = lines.last().unwrap().t - lines[0].t;
        let rate = (lines.len() - 1) as f64 / span;
        assert!((12.0..18.0).contains(&rate), "{rate} lines/s");
        for l in &lines {
            assert!(l.text.ends_with("\r\n"));
            assert!(SeedLine::parse(&l.text).is_ok(), "{:?}", l.text);
        }
    }

    #[test]
    fn a_truth_glove_prints_the_true_pose_at_the_same_pace() {
        let s = session(SensorProfile::seed2010());
        let firmware = printed_lines(&s, 9600, SeedSource::Firmware);
        let truth = printed_lines(&s, 9600, SeedSource::Truth);
        assert_eq!(firmware.len(), truth.len());
        let last = truth.last().map(|l| SeedLine::parse(&l.text).unwrap());
        let x = last.map_or(0.0, |l| l.position_cm[0]);
        assert!((x - 20.0).abs() < 0.5, "{x} cm");
    }

    #[test]
    fn raw_goes_through_the_serial_emulator() {
        let s = session(SensorProfile::imu6());
        assert_eq!(
            wire_lines(&s, WireFormat::Raw, 115_200, SeedSource::Truth),
            raw_lines(&s, 115_200)
        );
    }
}
