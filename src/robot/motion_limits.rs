//! The arm's joint targets kept inside what the joints can do: a soft position margin inside
//! each URDF limit, the URDF velocity limit, and an acceleration limit.
//!
//! Each tick a joint heads for its goal (the IK answer, moved inside the soft limits) at the
//! goal's own speed plus a correction that brakes in time: towards a goal `e` away the
//! correction is at most √(2·a·e), the speed from which the acceleration limit `a` still stops
//! the joint at the goal. Without the goal's speed in it the braking curve alone lags a goal
//! moving at `v` by v²/2a (7.8 mrad at 0.5 rad/s and 16 rad/s²), measured as a steady
//! tracking error before the goal speed was added. The speed is then held within the velocity
//! limit and within `a·dt` of the last tick's, and the target is clamped into the soft limits.
//!
//! Why soft limits: a joint stopped by its URDF limit in the physics hits it with the motor's
//! full effort, and IK answers pinned at a limit lose a direction of motion. A margin keeps
//! both away; the approach to it brakes like any other goal, so the joint arrives at the margin
//! at zero speed instead of being clipped there.

use super::Robot;
use crate::teleop::{Intervention, InterventionKind};

/// A joint target this far (rad or m) behind its goal is a speed limit worth showing: about
/// 1 cm at the tool of an arm with half a metre of reach. The brief lag of an ordinary change
/// of pace stays below it (the scripted grasps lag at most v²/2a ≈ 8 mrad there).
pub const LAG_NOTICEABLE: f64 = 0.02;

/// How the arm's joint targets are limited (TOML `[safety]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLimitsConfig {
    /// Kept inside each URDF position limit (rad or m); at most a quarter of the joint's range.
    pub position_margin: f64,
    /// Acceleration limit as a multiple of each joint's URDF velocity limit (1/s): 8 reaches
    /// full speed in 1/8 s. 0: no acceleration limit.
    pub accel_per_velocity: f64,
}

impl MotionLimitsConfig {
    /// No margin, no acceleration limit: only the URDF velocity limits (how the controller
    /// worked before, and how older recordings resimulate).
    pub const VELOCITY_ONLY: Self = Self {
        position_margin: 0.0,
        accel_per_velocity: 0.0,
    };
}

struct JointLimit {
    name: String,
    /// The soft limits: the URDF limits moved in by the margin.
    lower: f64,
    upper: f64,
    urdf: (f64, f64),
    velocity: f64,
    accel: f64,
}

/// Steps the arm's joint targets towards their goals within the limits (see the module's
/// doc), remembering each joint's target speed.
pub struct MotionLimiter {
    joints: Vec<JointLimit>,
    speed: Vec<f64>,
    last_goal: Option<Vec<f64>>,
}

impl MotionLimiter {
    /// The limiter for `robot`'s arm joints.
    pub fn new(robot: &Robot, config: MotionLimitsConfig) -> Self {
        let chain = &robot.chain;
        let joints: Vec<JointLimit> = chain
            .names
            .iter()
            .zip(&chain.limits)
            .map(|(name, l)| {
                let margin = if l.is_bounded() {
                    config.position_margin.min(0.25 * (l.upper - l.lower))
                } else {
                    0.0
                };
                let velocity = if l.velocity > 0.0 {
                    l.velocity
                } else {
                    f64::INFINITY
                };
                let accel = if config.accel_per_velocity > 0.0 {
                    config.accel_per_velocity * velocity
                } else {
                    f64::INFINITY
                };
                JointLimit {
                    name: name.clone(),
                    lower: l.lower + margin,
                    upper: l.upper - margin,
                    urdf: (l.lower, l.upper),
                    velocity,
                    accel,
                }
            })
            .collect();
        Self {
            speed: vec![0.0; joints.len()],
            joints,
            last_goal: None,
        }
    }

    /// Where [`Self::step`] would move `current` towards `goal` over `dt` seconds at full
    /// speed, without taking the step: the step the singularity damper judges.
    pub fn preview(&self, current: &[f64], goal: &[f64], dt: f64) -> Vec<f64> {
        (0..current.len())
            .map(|i| match (self.joints.get(i), goal.get(i)) {
                (Some(_), Some(&g)) if dt > 0.0 => self.advance(i, current[i], g, dt, 1.0),
                _ => current[i],
            })
            .collect()
    }

    /// Moves `current` towards `goal` over `dt` seconds within the limits, at `scale` (0–1)
    /// of the speed it would ask for — the singularity damper's share, which the acceleration
    /// limit then reaches as fast as it allows, never in one tick. The limits that cut the
    /// step noticeably are appended to `why`.
    pub fn step(
        &mut self,
        current: &mut [f64],
        goal: &[f64],
        dt: f64,
        scale: f64,
        why: &mut Vec<Intervention>,
    ) {
        let last_goal = self.last_goal.replace(goal.to_vec());
        if dt <= 0.0 {
            return;
        }
        let mut worst: Option<(usize, f64, f64)> = None;
        for (i, j) in self.joints.iter().enumerate() {
            let (Some(c), Some(&g)) = (current.get(i).copied(), goal.get(i)) else {
                continue;
            };
            let soft = g.clamp(j.lower, j.upper);
            if (soft - g).abs() > 1e-9 && (g - c).abs() > 1e-9 {
                why.push(Intervention::new(
                    InterventionKind::JointLimit,
                    ((soft - c) / (g - c)).clamp(0.0, 1.0),
                    format!(
                        "{}: goal {:.3} held at its soft limit {:.3} (URDF {:.3}..{:.3})",
                        j.name, g, soft, j.urdf.0, j.urdf.1
                    ),
                ));
            }
            let next = self.advance_from(i, c, g, last_goal.as_deref(), dt, scale);
            current[i] = next;
            // The limits only show as an intervention once they leave the joint noticeably
            // behind its goal; the brief lag of every change of pace is how they work. (A lag
            // the singularity damper asked for is the damper's.)
            let lag = (soft - next).abs();
            if scale >= 1.0 && lag > LAG_NOTICEABLE && worst.is_none_or(|(_, l, _)| lag > l) {
                let e = soft - c;
                let share = if e.abs() > 0.0 {
                    ((next - c) / e).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                worst = Some((i, lag, share));
            }
        }
        if let Some((i, lag, share)) = worst {
            let j = &self.joints[i];
            let what = if self.speed[i].abs() >= j.velocity * 0.999 || share >= 1.0 {
                format!("speed limit {:.2}/s", j.velocity)
            } else {
                format!("acceleration limit {:.1}/s²", j.accel)
            };
            let cause = format!("{}: {lag:.3} behind its goal ({what})", j.name);
            why.push(Intervention::new(
                InterventionKind::SpeedLimit,
                share,
                cause,
            ));
        }
    }

    fn advance(&self, i: usize, c: f64, g: f64, dt: f64, scale: f64) -> f64 {
        self.advance_from(i, c, g, self.last_goal.as_deref(), dt, scale)
    }

    /// Joint `i` from `c` one tick towards goal `g` (see the module's doc), the goal's speed
    /// taken from `last_goal`.
    fn advance_from(
        &self,
        i: usize,
        c: f64,
        g: f64,
        last_goal: Option<&[f64]>,
        dt: f64,
        scale: f64,
    ) -> f64 {
        let j = &self.joints[i];
        let soft = g.clamp(j.lower, j.upper);
        let goal_speed = last_goal
            .and_then(|l| l.get(i))
            .map_or(0.0, |&l| (soft - l.clamp(j.lower, j.upper)) / dt);
        let e = soft - c;
        // The goal's own motion this tick, fed forward; the rest of the way, braked.
        let rest = e - goal_speed * dt;
        let brake = braking_speed(rest.abs(), j.accel, dt);
        let asked = goal_speed + (rest / dt).clamp(-brake, brake);
        let asked = if asked.is_finite() { asked } else { e / dt };
        let prev = self.speed[i];
        let v = (asked * scale.clamp(0.0, 1.0))
            .clamp(-j.velocity, j.velocity)
            .clamp(prev - j.accel * dt, prev + j.accel * dt);
        (c + v * dt).clamp(j.lower.min(c), j.upper.max(c))
    }

    /// Records the step the targets finally took (after the guard and the singularity damper
    /// scaled it), so the next tick's acceleration limit starts from the real speed.
    pub fn taken(&mut self, before: &[f64], after: &[f64], dt: f64) {
        if dt <= 0.0 {
            return;
        }
        for (s, (b, a)) in self.speed.iter_mut().zip(before.iter().zip(after)) {
            *s = (a - b) / dt;
        }
    }
}

/// The fastest speed from which decelerating by at most `accel × dt` per tick of `dt` lands
/// exactly on a goal `distance` away: this tick at `v`, then `v − s`, …, `v − k·s` (s = a·dt)
/// and then still, with `k` the most whole ticks of braking that fit. The continuous √(2·a·d)
/// sampled each tick overshoots by up to a·dt².
fn braking_speed(distance: f64, accel: f64, dt: f64) -> f64 {
    if !accel.is_finite() {
        return f64::INFINITY;
    }
    let s = accel * dt;
    let ticks = distance / dt;
    // (k + 1)·v − s·k(k + 1)/2 = ticks, with v − k·s within [0, s].
    let k = (-0.5 + (0.25 + 2.0 * ticks / s).sqrt()).floor().max(0.0);
    ticks / (k + 1.0) + 0.5 * s * k
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limiter() -> (Robot, MotionLimiter) {
        let robot = Robot::default_arm().unwrap();
        let config = MotionLimitsConfig {
            position_margin: 0.05,
            accel_per_velocity: 8.0,
        };
        let l = MotionLimiter::new(&robot, config);
        (robot, l)
    }

    #[test]
    fn a_joint_accelerates_brakes_and_stops_at_its_goal_within_its_limits() {
        let (robot, mut l) = limiter();
        let v_max = robot.chain.limits[0].velocity;
        let a_max = 8.0 * v_max;
        let mut q = robot.config.home.clone();
        let mut goal = q.clone();
        goal[0] += 1.0;
        let dt = 0.01;
        let (mut prev_v, mut peak) = (0.0, 0.0f64);
        for _ in 0..400 {
            let before = q.clone();
            let mut why = Vec::new();
            l.step(&mut q, &goal, dt, 1.0, &mut why);
            l.taken(&before, &q, dt);
            let v = (q[0] - before[0]) / dt;
            assert!(v.abs() <= v_max + 1e-9, "speed {v}");
            assert!((v - prev_v).abs() <= a_max * dt + 1e-9, "acceleration");
            assert!(q[0] <= goal[0] + 1e-9, "overshoot {}", q[0] - goal[0]);
            prev_v = v;
            peak = peak.max(v);
        }
        assert!((q[0] - goal[0]).abs() < 1e-6 && prev_v.abs() < 1e-6);
        assert!(peak > 0.99 * v_max, "reached full speed: {peak}");
    }

    #[test]
    fn a_moving_goal_is_tracked_without_lag() {
        let (robot, mut l) = limiter();
        let mut q = robot.config.home.clone();
        let dt = 0.01;
        let mut goal = q.clone();
        for _ in 0..200 {
            goal[1] += 0.3 * dt;
            let before = q.clone();
            l.step(&mut q, &goal, dt, 1.0, &mut Vec::new());
            l.taken(&before, &q, dt);
        }
        assert!((q[1] - goal[1]).abs() < 1e-6, "lag {}", goal[1] - q[1]);
    }

    #[test]
    fn a_goal_past_the_urdf_limit_stops_at_the_soft_limit_and_says_so() {
        let (robot, mut l) = limiter();
        let upper = robot.chain.limits[2].upper;
        let mut q = robot.config.home.clone();
        let mut goal = q.clone();
        goal[2] = upper + 0.5;
        let mut limited = false;
        for _ in 0..500 {
            let before = q.clone();
            let mut why = Vec::new();
            l.step(&mut q, &goal, 0.01, 1.0, &mut why);
            l.taken(&before, &q, 0.01);
            limited |= why.iter().any(|w| w.kind == InterventionKind::JointLimit);
            assert!(q[2] <= upper - 0.05 + 1e-9);
        }
        assert!(limited);
        assert!((q[2] - (upper - 0.05)).abs() < 1e-6);
    }
}
