//! The recorded glove input: a recording's raw glove stream through the current estimator,
//! mapping, IK and physics (`replay --resim`); bit-exact on the same build and machine.

use crate::glove::{GloveSample, RawSample};
use crate::robot::Pose;
use crate::scenario::ScriptedDriver;

use super::description::{GloveSource, InputDescription};
use super::glove_path::GlovePath;
use super::input::{Command, GloveSettings, Input, InputReport, SessionStart};
use super::outputs::Outputs;
use super::synthetic_glove::{describe_glove, feed_until};

/// A recorded raw stream, replayed.
pub struct RecordedGloveInput {
    settings: GloveSettings,
    /// The scenario the recorded hand performed: its targets score the re-run.
    driver: Option<ScriptedDriver>,
    base_from_world: Pose,
    path: GlovePath,
    samples: Vec<GloveSample>,
    next: usize,
}

impl RecordedGloveInput {
    /// Replays `raw` through the glove's profile.
    pub fn new(
        settings: GloveSettings,
        driver: Option<ScriptedDriver>,
        raw: &[RawSample],
        start: &SessionStart,
    ) -> Self {
        Self {
            path: GlovePath::new(&settings, &start.base_from_home_tool),
            samples: raw.iter().map(|r| settings.profile.to_si(r)).collect(),
            settings,
            driver,
            base_from_world: start.world_from_base.inverse(),
            next: 0,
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
            Some(d) => self.settings.rest + d.scenario().duration() + tail,
            None => self.samples.last().map_or(0.0, |s| s.t) + tail,
        })
    }

    fn command(&mut self, t: f64, out: &mut Outputs) -> Command {
        feed_until(&mut self.path, &self.samples, &[], &mut self.next, t, out);
        let scripted = self
            .driver
            .as_ref()
            .map(|d| self.base_from_world * d.sample(t - self.settings.rest).world_from_tool);
        let (mapped, _) = self.path.map();
        self.path
            .command(mapped.base_from_tool, mapped.clamped, scripted.as_ref())
    }

    fn report(&self) -> InputReport {
        InputReport {
            glove: Some(self.path.report(self.samples.len())),
            ..InputReport::default()
        }
    }
}
