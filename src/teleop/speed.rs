//! The tool target's speed limit: the target moves at most so fast and turns at most so fast
//! between two commands, whatever the hand did. A live glove's pose can jump (a line lost, a
//! re-anchor, a bad sample within range); the arm's own joint limits would follow a jump at
//! their full speed, so the target is limited first, in the tool's own terms (m/s and rad/s),
//! and the limit says that it acted and how hard ([`InterventionKind::SpeedLimit`]).

use super::{Intervention, InterventionKind};
use crate::geometry::Pose;

/// `wanted`, moved from `prev` at most at `max_speed` (m/s) and turned at most at
/// `max_turn_rate` (rad/s) over `dt` (s of session time), and the speed limit that acted, if
/// one did.
pub fn limit_tool_speed(
    prev: &Pose,
    wanted: &Pose,
    dt: f64,
    max_speed: f64,
    max_turn_rate: f64,
) -> (Pose, Option<Intervention>) {
    if dt <= 0.0 {
        // Two commands at one instant (a line and a tick together): no time, no motion, and
        // no limit acting either.
        return (*prev, None);
    }
    let d = wanted.translation.vector - prev.translation.vector;
    let (step, turn) = (d.norm(), prev.rotation.angle_to(&wanted.rotation));
    let share = |asked: f64, allowed: f64| {
        if asked > allowed {
            allowed / asked
        } else {
            1.0
        }
    };
    let linear = share(step, max_speed * dt);
    let angular = share(turn, max_turn_rate * dt);
    if linear >= 1.0 && angular >= 1.0 {
        return (*wanted, None);
    }
    let position = prev.translation.vector + d * linear;
    let rotation = prev
        .rotation
        .try_slerp(&wanted.rotation, angular, 1e-9)
        .unwrap_or(wanted.rotation);
    let per_s = |v: f64| v / dt;
    let cause = if linear <= angular {
        format!(
            "tool speed: asked {:.2} m/s, limit {:.2} m/s",
            per_s(step),
            max_speed
        )
    } else {
        format!(
            "tool turn rate: asked {:.0}°/s, limit {:.0}°/s",
            per_s(turn).to_degrees(),
            max_turn_rate.to_degrees()
        )
    };
    let limit = Intervention::new(InterventionKind::SpeedLimit, linear.min(angular), cause);
    (Pose::from_parts(position.into(), rotation), Some(limit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    #[test]
    fn the_tool_target_is_limited_in_speed_and_turn_rate_and_says_which() {
        let prev = Pose::identity();
        let far = Pose::translation(0.1, 0.0, 0.0);
        let (p, why) = limit_tool_speed(&prev, &far, 0.01, 0.5, 2.0);
        assert!((p.translation.vector.x - 0.005).abs() < 1e-12);
        let why = why.unwrap();
        assert_eq!(why.kind, InterventionKind::SpeedLimit);
        assert!((why.scale - 0.05).abs() < 1e-12);
        assert!(why.cause.contains("10.00 m/s"), "{}", why.cause);
        let turned = Pose::from_parts(
            nalgebra::Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0),
        );
        let (p, why) = limit_tool_speed(&prev, &turned, 0.01, 0.5, 2.0);
        assert!((p.rotation.angle() - 0.02).abs() < 1e-9);
        assert!(why.unwrap().cause.contains("turn rate"));
        let near = Pose::translation(0.001, 0.0, 0.0);
        assert_eq!(limit_tool_speed(&prev, &near, 0.01, 0.5, 2.0), (near, None));
        assert_eq!(limit_tool_speed(&prev, &far, 0.0, 0.5, 2.0), (prev, None));
    }
}
