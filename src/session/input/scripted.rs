//! The scripted input: the scenario's tool targets straight to the arm, no glove.

use crate::scenario::ScriptedDriver;

use super::{Command, Input, InputRecord};
use crate::session::description::InputDescription;

/// Tool targets from a scenario.
pub struct ScriptedInput {
    driver: ScriptedDriver,
    base_from_world: crate::robot::Pose,
}

impl ScriptedInput {
    /// Follows `driver`'s targets.
    pub fn new(driver: ScriptedDriver, start: &super::SessionStart) -> Self {
        Self {
            driver,
            base_from_world: start.world_from_base.inverse(),
        }
    }
}

impl Input for ScriptedInput {
    fn describe(&self) -> InputDescription {
        InputDescription::Direct {
            scenario: self.driver.scenario().clone(),
        }
    }

    fn label(&self) -> String {
        self.driver.scenario().name.clone()
    }

    fn end(&self, tail: f64) -> Option<f64> {
        Some(self.driver.scenario().duration() + tail)
    }

    fn command(&mut self, t: f64, _records: &mut Vec<InputRecord>) -> Command {
        let target = self.driver.sample(t);
        Command {
            base_from_tool: self.base_from_world * target.world_from_tool,
            gripper: target.gripper,
            weights: target.weights,
            interventions: Vec::new(),
        }
    }
}
