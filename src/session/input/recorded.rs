//! The recorded glove input: a recording's raw glove stream through the current estimator,
//! mapping, IK and physics (`replay --resim`); bit-exact on the same build and machine.

use crate::glove::{GloveSample, RawSample};
use crate::record::SensorCalibrationApplied;
use crate::robot::Pose;
use crate::scenario::ScriptedDriver;

use super::glove_path::GlovePath;
use super::synthetic::describe_glove;
use super::{Command, GloveSettings, Input, InputRecord, InputReport, SessionStart};
use crate::session::description::{GloveSource, InputDescription};

/// A recorded raw stream, replayed.
pub struct RecordedGloveInput {
    settings: GloveSettings,
    /// The scenario the recorded hand performed: its targets score the re-run.
    driver: Option<ScriptedDriver>,
    base_from_world: Pose,
    path: GlovePath,
    samples: Vec<GloveSample>,
    next: usize,
    /// A calibration the recorded session applied part-way, until its sample is reached; the
    /// arm holds its first target until then, as it held for the live procedure.
    calibrated_at: Option<Box<SensorCalibrationApplied>>,
    held: Option<Pose>,
    start: SessionStart,
}

impl RecordedGloveInput {
    /// Replays `raw` through the glove's profile, with the calibration `calibrated_at` applied
    /// from its sample on.
    pub fn new(
        settings: GloveSettings,
        driver: Option<ScriptedDriver>,
        raw: &[RawSample],
        calibrated_at: Option<Box<SensorCalibrationApplied>>,
        start: &SessionStart,
    ) -> Self {
        Self {
            path: GlovePath::new(&settings, start),
            samples: raw.iter().map(|r| settings.profile.to_si(r)).collect(),
            settings,
            driver,
            base_from_world: start.world_from_base.inverse(),
            next: 0,
            calibrated_at,
            held: None,
            start: start.clone(),
        }
    }

    /// Feeds the samples up to `t`; at the recorded calibration's sample the glove's path
    /// starts afresh with it, as the live session's did.
    fn feed_until(&mut self, t: f64, records: &mut Vec<InputRecord>) {
        // A synthetic session's added latency delays its recorded samples the same way.
        let latency = self.settings.conditions.latency;
        while let Some(s) = self
            .samples
            .get(self.next)
            .filter(|s| s.t + latency <= t + 1e-9)
        {
            if let Some(applied) = self.calibrated_at.take_if(|a| s.t >= a.t) {
                let mut settings = self.settings.clone();
                settings.calibration = Some(applied.calibration);
                self.path = GlovePath::new(&settings, &self.start);
            }
            self.path.consume(s, None, records);
            self.next += 1;
        }
    }
}

impl Input for RecordedGloveInput {
    fn describe(&self) -> InputDescription {
        let scenario = self.driver.as_ref().map(ScriptedDriver::scenario);
        describe_glove(&self.settings, GloveSource::Recorded, scenario)
    }

    fn label(&self) -> String {
        self.driver
            .as_ref()
            .map_or_else(|| "recorded glove".into(), |d| d.scenario().name.clone())
    }

    fn end(&self, tail: f64) -> Option<f64> {
        Some(match &self.driver {
            Some(d) => self.settings.rest + self.settings.hand_time(d.scenario().duration()) + tail,
            None => self.samples.last().map_or(0.0, |s| s.t) + tail,
        })
    }

    fn command(&mut self, t: f64, records: &mut Vec<InputRecord>) -> Command {
        self.feed_until(t, records);
        let scripted = self
            .driver
            .as_ref()
            .map(|d| self.base_from_world * d.sample(self.settings.script_at(t)).world_from_tool);
        let (mapped, _) = self.path.map(t, records);
        let target = if self.calibrated_at.is_some() {
            *self.held.get_or_insert(mapped.base_from_tool)
        } else {
            mapped.base_from_tool
        };
        self.path
            .command(target, mapped.interventions(), scripted.as_ref())
    }

    fn report(&self) -> InputReport {
        InputReport {
            glove: Some(self.path.report(self.samples.len())),
            ..InputReport::default()
        }
    }
}
