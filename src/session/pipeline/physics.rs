//! The physics part of a control tick: a step observed by the grasp monitor, and the
//! ball's slip in the fingers at the tick's end.

use crate::world::GraspObservation;

use super::{Session, Ticks};

impl Session<'_> {
    /// One physics step, observed by the grasp monitor; false when the world is not sane.
    pub(super) fn physics_step(&mut self, gripper_closed: bool, ticks: &mut Ticks) -> bool {
        self.world.step();
        let contacts = self.world.finger_contacts();
        ticks.monitor.observe(&GraspObservation {
            t: self.world.time(),
            gripper_closed,
            all_fingers_in_contact: !contacts.is_empty() && contacts.iter().all(|&c| c),
            lift: self.world.ball_lift(),
            ball: self.world.world_from_ball().translation.vector.into(),
        });
        ticks.max_penetration = ticks.max_penetration.max(self.world.finger_penetration());
        if gripper_closed && !contacts.is_empty() && contacts.iter().all(|&c| c) {
            ticks.max_mimic_error = ticks.max_mimic_error.max(self.world.mimic_error());
        }
        if !self.world.is_sane() {
            ticks.sane = false;
            return false;
        }
        true
    }

    /// The ball's slip in the fingers and the grip, from one read of the world after a tick.
    pub(super) fn measure_slip(&mut self, ticks: &mut Ticks, gripper_closed: bool) {
        let after = self.world.state();
        ticks.grip.observe(&after.finger_forces, gripper_closed);
        let world_from_tool =
            *self.world.world_from_base() * self.controller.solver().chain().forward(&after.arm_q);
        let ball_in_tool = world_from_tool
            .inverse_transform_point(&after.world_from_ball.translation.vector.into())
            .coords;
        ticks.slip.observe(ball_in_tool, ticks.monitor.is_lifted());
    }
}
