//! A live glove on a serial link, as input to a session: link events (lines with arrival
//! times, bad bytes, losses) → glove samples or glove-side estimates, with every fault counted
//! and none fatal.

use std::collections::BTreeMap;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::estimate::HandEstimate;
use crate::glove::{GloveSample, Phase, RawSample, SensorProfile};
use crate::serial::emulate::WireFormat;
use crate::serial::link::LinkEvent;
use crate::serial::{RawLine, SeedLine};

/// A device clock step larger than this (s), or backwards, is a gap: the sample is placed at
/// its arrival time and the estimator freezes across it.
pub const MAX_CLOCK_STEP: f64 = 0.5;

/// What the feed made of the link since the last poll.
#[derive(Clone, Debug, PartialEq)]
pub enum LiveItem {
    /// A sensor sample (`raw` format), timed by the device clock.
    Sample(GloveSample),
    /// The glove's own estimate (`seed` format): pose and flex counts, timed by arrival.
    Pose {
        estimate: HandEstimate,
        flex: Vec<f64>,
    },
    /// Every line as received (good or bad), for the recording's `/glove/serial`.
    Serial(SerialRecord),
    /// The link went away or came back.
    Link {
        t: f64,
        connected: bool,
        why: String,
    },
}

/// One received line (or bad piece), as the recording keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct SerialRecord {
    /// Arrival (s of session time).
    pub t: f64,
    pub line: String,
    /// Why it was skipped; `None` when it became a sample.
    pub error: Option<String>,
}

/// Counts of what came over the link.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LiveCounters {
    pub lines: usize,
    pub samples: usize,
    /// Bad lines by reason (`overlong`, `not text`, `partial`, `checksum`, `fields`, `value`,
    /// `range`, `not a sample`).
    pub bad: BTreeMap<String, usize>,
    /// Samples missing by the sequence numbers (`raw`).
    pub lost_samples: u64,
    /// Device clock gaps (> 0.5 s) and steps backwards.
    pub clock_gaps: usize,
    pub connects: usize,
    pub losses: usize,
    /// Longest time between two samples (s of session time).
    pub longest_silence: f64,
}

impl LiveCounters {
    pub fn bad_lines(&self) -> usize {
        self.bad.values().sum()
    }
}

/// Converts link events into samples for one session.
pub struct LiveFeed {
    rx: Receiver<LinkEvent>,
    format: WireFormat,
    profile: SensorProfile,
    start: Instant,
    counters: LiveCounters,
    last_seq: Option<u32>,
    /// Unwrapped device clock of the last sample (s) and its session time.
    last_device: Option<(f64, f64)>,
    wraps: u64,
    last_t_us: Option<u32>,
    last_sample_at: Option<f64>,
    connected: bool,
    last_warn: Option<Instant>,
    warned_since: usize,
    /// Events taken off the channel by [`LiveFeed::wait`], not yet polled.
    pending: std::collections::VecDeque<LinkEvent>,
    /// When the newest line polled arrived.
    last_arrival: Option<Instant>,
}

impl std::fmt::Debug for LiveFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveFeed")
            .field("format", &self.format)
            .field("counters", &self.counters)
            .finish()
    }
}

fn reason(e: &crate::serial::RawLineError) -> &'static str {
    use crate::serial::RawLineError as E;
    match e {
        E::NotASample => "not a sample",
        E::NoChecksum | E::Checksum { .. } => "checksum",
        E::FieldCount(_) => "fields",
        E::Field { .. } => "value",
        E::TooLong(_) => "overlong",
    }
}

impl LiveFeed {
    /// `start` is the session's time zero (wall clock).
    pub fn new(
        rx: Receiver<LinkEvent>,
        format: WireFormat,
        profile: SensorProfile,
        start: Instant,
    ) -> Self {
        Self {
            rx,
            format,
            profile,
            start,
            counters: LiveCounters::default(),
            last_seq: None,
            last_device: None,
            wraps: 0,
            last_t_us: None,
            last_sample_at: None,
            connected: false,
            last_warn: None,
            warned_since: 0,
            pending: std::collections::VecDeque::new(),
            last_arrival: None,
        }
    }

    /// Blocks up to `timeout` for something from the link; whether something came.
    pub fn wait(&mut self, timeout: std::time::Duration) -> bool {
        if !self.pending.is_empty() {
            return true;
        }
        match self.rx.recv_timeout(timeout) {
            Ok(e) => {
                self.pending.push_back(e);
                true
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => false,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                std::thread::sleep(timeout);
                false
            }
        }
    }

    /// When the newest line taken by [`LiveFeed::poll`] arrived.
    pub fn last_arrival(&self) -> Option<Instant> {
        self.last_arrival
    }

    /// Re-bases session time on `start` (the session's own clock start).
    pub fn restart_clock(&mut self, start: Instant) {
        self.start = start;
    }

    pub fn counters(&self) -> &LiveCounters {
        &self.counters
    }

    pub fn connected(&self) -> bool {
        self.connected
    }

    /// Session time of the newest sample, if any.
    pub fn last_sample_at(&self) -> Option<f64> {
        self.last_sample_at
    }

    fn session_t(&self, at: Instant) -> f64 {
        at.saturating_duration_since(self.start).as_secs_f64()
    }

    fn bad(&mut self, t: f64, line: String, why: &str, detail: String, out: &mut Vec<LiveItem>) {
        *self.counters.bad.entry(why.to_string()).or_default() += 1;
        // At most one warning a second, with how many were skipped since.
        self.warned_since += 1;
        let now = Instant::now();
        if self
            .last_warn
            .is_none_or(|w| now.duration_since(w).as_secs_f64() >= 1.0)
        {
            tracing::warn!(
                "glove: skipped {} bad line(s), latest: {detail}",
                self.warned_since
            );
            self.last_warn = Some(now);
            self.warned_since = 0;
        }
        out.push(LiveItem::Serial(SerialRecord {
            t,
            line,
            error: Some(detail),
        }));
    }

    /// Everything that arrived since the last call.
    pub fn poll(&mut self) -> Vec<LiveItem> {
        let mut out = Vec::new();
        loop {
            let event = match self
                .pending
                .pop_front()
                .map(Ok)
                .unwrap_or_else(|| self.rx.try_recv())
            {
                Ok(e) => e,
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if self.connected {
                        self.connected = false;
                        self.counters.losses += 1;
                        let t = self.session_t(Instant::now());
                        out.push(LiveItem::Link {
                            t,
                            connected: false,
                            why: "the reader stopped".into(),
                        });
                    }
                    break;
                }
            };
            match event {
                LinkEvent::Connected { at } => {
                    self.connected = true;
                    self.counters.connects += 1;
                    // A device that restarted sends from seq 0: do not count that as lost.
                    self.last_seq = None;
                    out.push(LiveItem::Link {
                        t: self.session_t(at),
                        connected: true,
                        why: "connected".into(),
                    });
                }
                LinkEvent::Lost { at, why } => {
                    if self.connected {
                        self.counters.losses += 1;
                    }
                    self.connected = false;
                    out.push(LiveItem::Link {
                        t: self.session_t(at),
                        connected: false,
                        why,
                    });
                }
                LinkEvent::Bad { at, why } => {
                    let t = self.session_t(at);
                    self.counters.lines += 1;
                    let kind = if why.starts_with("Overlong") {
                        "overlong"
                    } else if why.starts_with("NotText") {
                        "not text"
                    } else {
                        "partial"
                    };
                    self.bad(t, String::new(), kind, why, &mut out);
                }
                LinkEvent::Line { at, text } => {
                    self.last_arrival = Some(at);
                    let t = self.session_t(at);
                    self.counters.lines += 1;
                    self.line(t, text, &mut out);
                }
            }
        }
        out
    }

    fn line(&mut self, t: f64, text: String, out: &mut Vec<LiveItem>) {
        match self.format {
            WireFormat::Seed => match SeedLine::parse(&text) {
                Ok(l) => {
                    let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), l.angle);
                    let estimate = HandEstimate {
                        t,
                        position: Vector3::from(l.position_cm) / 100.0,
                        orientation: yaw,
                        velocity: Vector3::zeros(),
                        still: false,
                        zupt: false,
                        calibrated: true,
                    };
                    self.sample_arrived(t);
                    out.push(LiveItem::Serial(SerialRecord {
                        t,
                        line: text,
                        error: None,
                    }));
                    out.push(LiveItem::Pose {
                        estimate,
                        flex: vec![l.index as f64, l.thumb as f64],
                    });
                }
                Err(e) => {
                    let kind = if e.contains("fields") {
                        "fields"
                    } else {
                        "value"
                    };
                    self.bad(t, text, kind, e, out);
                }
            },
            WireFormat::Raw => match RawLine::parse(&text) {
                Ok(l) => {
                    let (lo, hi) = self.profile.count_range();
                    let in_range = l.gyro.iter().chain(&l.accel).all(|c| (lo..=hi).contains(c))
                        && l.flex.iter().all(|c| (0..=65_535).contains(c));
                    if !in_range {
                        let why = format!(
                            "counts outside {lo}..{hi} for profile {}",
                            self.profile.name
                        );
                        self.bad(t, text, "range", why, out);
                        return;
                    }
                    let sample_t = self.device_time(t, &l);
                    let raw = RawSample {
                        t: sample_t,
                        clock_ms: Some(l.t_us / 1000),
                        phase: Phase::Run,
                        gyro: l.gyro,
                        accel: l.accel,
                        flex: l.flex,
                    };
                    self.sample_arrived(t);
                    out.push(LiveItem::Serial(SerialRecord {
                        t,
                        line: text,
                        error: None,
                    }));
                    out.push(LiveItem::Sample(self.profile.to_si(&raw)));
                }
                Err(e) => {
                    let kind = reason(&e);
                    self.bad(t, text, kind, e.to_string(), out);
                }
            },
        }
    }

    fn sample_arrived(&mut self, t: f64) {
        if let Some(prev) = self.last_sample_at {
            self.counters.longest_silence = self.counters.longest_silence.max(t - prev);
        }
        self.last_sample_at = Some(t);
        self.counters.samples += 1;
    }

    /// The sample's session time from the device clock (jitter-free), anchored to its arrival
    /// on the first sample and after a clock gap; seq jumps count lost samples.
    fn device_time(&mut self, arrival: f64, l: &RawLine) -> f64 {
        if let Some(prev) = self.last_seq {
            let step = l.seq.wrapping_sub(prev);
            if step > 1 && step < u32::MAX / 2 {
                self.counters.lost_samples += u64::from(step - 1);
            }
        }
        self.last_seq = Some(l.seq);
        if let Some(prev) = self.last_t_us
            && l.t_us < prev
            && prev - l.t_us > u32::MAX / 2
        {
            self.wraps += 1;
        }
        self.last_t_us = Some(l.t_us);
        let device = (self.wraps as f64 * 4_294_967_296.0 + l.t_us as f64) * 1e-6;
        let t = match self.last_device {
            Some((d0, t0)) => {
                let step = device - d0;
                if (0.0..=MAX_CLOCK_STEP).contains(&step) {
                    t0 + step
                } else {
                    self.counters.clock_gaps += 1;
                    arrival.max(t0 + 1e-6)
                }
            }
            None => arrival,
        };
        self.last_device = Some((device, t));
        t
    }
}

/// How promptly a live session acted on its input.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LiveTiming {
    /// From a line's arrival on the host to the motor targets it led to (µs): updates made as
    /// input arrives, between physics ticks.
    pub latency_p50_us: f64,
    pub latency_p99_us: f64,
    pub latency_max_us: f64,
    pub updates: usize,
    /// How late control ticks started against the wall clock (µs).
    pub tick_late_p50_us: f64,
    pub tick_late_p99_us: f64,
    pub tick_late_max_us: f64,
}

/// p-th percentile (0–100) of `v` (sorted in place); 0 when empty.
pub fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[i.min(v.len() - 1)]
}

impl LiveTiming {
    pub fn from_samples(latency_us: &mut [f64], late_us: &mut [f64]) -> Self {
        Self {
            latency_p50_us: percentile(latency_us, 50.0),
            latency_p99_us: percentile(latency_us, 99.0),
            latency_max_us: latency_us.last().copied().unwrap_or(0.0),
            updates: latency_us.len(),
            tick_late_p50_us: percentile(late_us, 50.0),
            tick_late_p99_us: percentile(late_us, 99.0),
            tick_late_max_us: late_us.last().copied().unwrap_or(0.0),
        }
    }
}

/// Where a live session reports its state (a terminal's status line, say).
pub type StatusSink = Arc<dyn Fn(&LiveStatus) + Send + Sync>;

/// A live glove as a session input.
#[derive(Clone)]
pub struct LiveInput {
    pub glove: crate::session::demo::GloveInput,
    pub format: WireFormat,
    pub feed: Arc<Mutex<LiveFeed>>,
    /// No sample for this long (s): the arm holds where it is.
    pub stale_after: f64,
    /// Fastest the tool target may move (m/s).
    pub max_tool_speed: f64,
    /// Called about 4 times a second with the session's state.
    pub status: Option<StatusSink>,
    /// Calibrate the flex sensors at the start (after the rest): hand open, then a fist,
    /// this many seconds each. `None`: use the profile's stored values.
    pub grip_calibration: Option<f64>,
}

impl std::fmt::Debug for LiveInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveInput")
            .field("format", &self.format)
            .field("stale_after", &self.stale_after)
            .field("max_tool_speed", &self.max_tool_speed)
            .finish()
    }
}

/// The live session's state, for a status line.
#[derive(Clone, Debug, Serialize)]
pub struct LiveStatus {
    pub t: f64,
    pub connected: bool,
    pub stale: bool,
    pub calibrated: bool,
    /// Samples per second over the last second.
    pub rate: f64,
    pub counters: LiveCounters,
    pub hand: [f64; 3],
    pub grip: f64,
    pub clutched: bool,
    pub grasp: String,
    /// Control-loop work of the last tick (µs).
    pub loop_us: f64,
    /// During grip calibration: what the user should do.
    pub prompt: Option<String>,
    /// Seconds since the first sample (calibration progress).
    pub since_first_sample: f64,
}

impl LiveStatus {
    /// One line for a terminal.
    pub fn line(&self) -> String {
        let prompt = self.prompt.clone();
        let calibrating: String;
        let state = if let Some(p) = prompt.as_deref() {
            p
        } else if !self.connected {
            "GLOVE LOST: holding"
        } else if self.stale {
            "no data: holding"
        } else if !self.calibrated {
            calibrating = format!("calibrating {:.1} s: hold still", self.since_first_sample);
            &calibrating
        } else if self.clutched {
            "clutch"
        } else {
            "live"
        };
        format!(
            "{:7.1} s  {state:<22} {:5.1} /s  bad {:<4} lost {:<4} hand {:+.2} {:+.2} {:+.2} m  grip {:.2}  {}  loop {:.0} µs",
            self.t,
            self.rate,
            self.counters.bad_lines(),
            self.counters.lost_samples,
            self.hand[0],
            self.hand[1],
            self.hand[2],
            self.grip,
            self.grasp,
            self.loop_us
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    fn feed(format: WireFormat) -> (mpsc::Sender<LinkEvent>, LiveFeed, Instant) {
        let (tx, rx) = mpsc::channel();
        let start = Instant::now();
        (
            tx,
            LiveFeed::new(rx, format, SensorProfile::imu6(), start),
            start,
        )
    }

    fn raw(seq: u32, t_us: u32) -> String {
        RawLine {
            seq,
            t_us,
            gyro: [1, 2, 3],
            accel: [0, 0, 16384],
            flex: vec![500, 400],
        }
        .encode()
        .trim_end()
        .to_string()
    }

    #[test]
    fn raw_lines_become_samples_timed_by_the_device_clock() {
        let (tx, mut f, start) = feed(WireFormat::Raw);
        let at = |s: f64| start + std::time::Duration::from_secs_f64(s);
        tx.send(LinkEvent::Connected { at: at(0.0) }).unwrap();
        for (k, arrival) in [(0u32, 1.0), (1, 1.013), (2, 1.014), (4, 1.030)] {
            tx.send(LinkEvent::Line {
                at: at(arrival),
                text: raw(k, 5_000_000 + k * 5_000),
            })
            .unwrap();
        }
        let items = f.poll();
        let times: Vec<f64> = items
            .iter()
            .filter_map(|i| match i {
                LiveItem::Sample(s) => Some(s.t),
                _ => None,
            })
            .collect();
        // Anchored at the first arrival, then 5 ms device steps regardless of jitter.
        let want = [1.0, 1.005, 1.010, 1.020];
        for (t, w) in times.iter().zip(want) {
            assert!((t - w).abs() < 1e-9, "{times:?}");
        }
        assert_eq!(f.counters().lost_samples, 1);
        assert_eq!(f.counters().samples, 4);
    }

    #[test]
    fn every_fault_is_counted_by_kind_and_nothing_stops() {
        let (tx, mut f, start) = feed(WireFormat::Raw);
        let now = start;
        tx.send(LinkEvent::Connected { at: now }).unwrap();
        let mut bad_checksum = raw(0, 0);
        bad_checksum.replace_range(4..5, "9");
        for text in [
            "hello".to_string(),
            bad_checksum,
            raw(1, 1000),
            "$GT,1,2*00".to_string(),
        ] {
            tx.send(LinkEvent::Line { at: now, text }).unwrap();
        }
        let huge = RawLine {
            seq: 2,
            t_us: 2000,
            gyro: [40_000, 0, 0],
            accel: [0, 0, 0],
            flex: vec![1],
        };
        tx.send(LinkEvent::Line {
            at: now,
            text: huge.encode(),
        })
        .unwrap();
        tx.send(LinkEvent::Bad {
            at: now,
            why: "Overlong { bytes: 9000 }".into(),
        })
        .unwrap();
        tx.send(LinkEvent::Lost {
            at: now,
            why: "unplugged".into(),
        })
        .unwrap();
        let items = f.poll();
        let c = f.counters();
        assert_eq!(c.samples, 1);
        assert_eq!(c.bad.get("not a sample"), Some(&1));
        assert_eq!(c.bad.get("checksum"), Some(&2));
        assert_eq!(c.bad.get("range"), Some(&1));
        assert_eq!(c.bad.get("overlong"), Some(&1));
        assert_eq!(c.lines, 6);
        assert_eq!(c.losses, 1);
        assert!(!f.connected());
        assert!(items.iter().any(|i| matches!(
            i,
            LiveItem::Link {
                connected: false,
                ..
            }
        )));
    }

    #[test]
    fn a_clock_jump_is_a_gap_placed_at_arrival() {
        let (tx, mut f, start) = feed(WireFormat::Raw);
        let at = |s: f64| start + std::time::Duration::from_secs_f64(s);
        tx.send(LinkEvent::Line {
            at: at(1.0),
            text: raw(0, 1_000),
        })
        .unwrap();
        tx.send(LinkEvent::Line {
            at: at(1.005),
            text: raw(1, 6_000),
        })
        .unwrap();
        // The device restarted: its clock went back.
        tx.send(LinkEvent::Line {
            at: at(4.0),
            text: raw(2, 10),
        })
        .unwrap();
        let times: Vec<f64> = f
            .poll()
            .into_iter()
            .filter_map(|i| match i {
                LiveItem::Sample(s) => Some(s.t),
                _ => None,
            })
            .collect();
        assert!((times[2] - 4.0).abs() < 1e-9, "{times:?}");
        assert_eq!(f.counters().clock_gaps, 1);
    }

    #[test]
    fn seed_lines_become_poses_in_metres() {
        let (tx, mut f, start) = feed(WireFormat::Seed);
        tx.send(LinkEvent::Line {
            at: start,
            text: "0.5000000000,12.0000000000,-3.0000000000,0.0000000000,640,512".into(),
        })
        .unwrap();
        tx.send(LinkEvent::Line {
            at: start,
            text: "nan,1,2,3,4,5".into(),
        })
        .unwrap();
        let items = f.poll();
        let pose = items.iter().find_map(|i| match i {
            LiveItem::Pose { estimate, flex } => Some((estimate.clone(), flex.clone())),
            _ => None,
        });
        let (e, flex) = pose.unwrap();
        assert!((e.position - Vector3::new(0.12, -0.03, 0.0)).norm() < 1e-12);
        assert!((e.orientation.angle() - 0.5).abs() < 1e-9);
        assert_eq!(flex, vec![640.0, 512.0]);
        assert_eq!(f.counters().bad_lines(), 1);
    }
}
