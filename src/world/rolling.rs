//! Rolling resistance, which rapier does not have: a sphere's contact is one point, so its
//! friction stops a slide but never a roll, and a ball nudged by a pad rolled on at a few
//! cm/s for more than 10 s (the viscous angular damping it also has is what stopped it).
//!
//! After each step, the spin of a ball touching a support (the table, the floor) is slowed
//! about the axes of the contact's plane by the angular impulse of a resisting couple,
//! `coefficient × normal impulse × radius`, as the solver's normal impulses on that pair
//! last carried it. The spin is never reversed: the impulse stops it at most. The support's
//! friction at the contact then turns the slowed spin into a slowed roll, so a rolling ball
//! decelerates at `coefficient × g / 1.4` (a solid sphere: I = 2/5 m r²).
//!
//! Trade-offs:
//! - Box2D's rolling resistance is a constraint in the solver, so it also holds a ball still
//!   on a slope; this one acts between steps, so on a slope steeper than the coefficient the
//!   ball creeps (the table is level, and a ball on the floor has left the scene anyway).
//! - Spin about the contact's normal is left to the body's angular damping: it moves nothing
//!   over the table.
//! - Pads pressing on a held ball are not supports: a gripped ball does not roll, and a
//!   resistance there would only fight the grasp's own contact solution.

use rapier3d::prelude::*;

/// A ball and what it rolls on, for [`resist_rolling`].
pub(super) struct Rolling<'a> {
    /// The ball's body and its collider.
    pub ball: (RigidBodyHandle, ColliderHandle),
    /// The colliders it rolls on.
    pub supports: &'a [ColliderHandle],
    /// Coefficient of rolling resistance (dimensionless).
    pub coefficient: f64,
    /// The ball's radius (m)…
    pub radius: f64,
    /// …and its moment of inertia about a diameter (kg·m²).
    pub inertia: f64,
}

/// Slows the ball's roll by the resisting couple's angular impulse over the last step (see
/// the module doc).
pub(super) fn resist_rolling(physics: &mut PhysicsWorld, rolling: &Rolling<'_>) {
    if rolling.coefficient <= 0.0 || rolling.inertia <= 0.0 {
        return;
    }
    let (body, collider) = rolling.ball;
    let mut pressed = 0.0f64;
    let mut normal = Vector::ZERO;
    for &support in rolling.supports {
        if let Some(pair) = physics.narrow_phase.contact_pair(support, collider) {
            pressed += f64::from(pair.total_impulse_magnitude());
            normal += pair.total_impulse();
        }
    }
    let normal = normal.normalize_or_zero();
    if pressed <= 0.0 || normal == Vector::ZERO {
        return;
    }
    let Some(ball) = physics.bodies.get_mut(body) else {
        return;
    };
    let spin = ball.angvel();
    let roll = spin - normal * spin.dot(normal);
    let rolling_rate = f64::from(roll.length());
    if rolling_rate == 0.0 {
        return;
    }
    let slowed = rolling.coefficient * pressed * rolling.radius / rolling.inertia;
    let kept = ((rolling_rate - slowed) / rolling_rate).max(0.0) as f32;
    ball.set_angvel(spin - roll * (1.0 - kept), true);
}
