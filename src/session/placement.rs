//! Random ball places within the reachable part of the table, for `demo --seed`.

use rand::{Rng, SeedableRng, rngs::SmallRng};

use crate::world::SceneConfig;

/// The annulus around the arm's base where a top-down grasp stays inside the arm's workspace
/// (m from the base axis).
pub const MIN_RADIUS: f64 = 0.36;
/// Outer radius of that annulus (m).
pub const MAX_RADIUS: f64 = 0.58;
/// Half-angle of the sector in front of the arm (rad).
pub const MAX_BEARING: f64 = 0.9;
/// The scenario carries the ball this far towards the base (−x) before setting it down, so a
/// place must leave that much table behind it.
pub const CARRY_BACK: f64 = 0.08;

/// Whether the ball can start at `xy` (world) and be carried back and set down on the table.
pub fn is_valid_place(scene: &SceneConfig, xy: [f64; 2]) -> bool {
    let (dx, dy) = (xy[0] - scene.base_xyz[0], xy[1] - scene.base_xyz[1]);
    let r = dx.hypot(dy);
    let bearing = dy.atan2(dx);
    let t = &scene.table;
    // Two ball radii of table left around the ball, at the start and where it is set down.
    let margin = 2.0 * scene.ball.radius;
    let on_table = |x: f64, y: f64| {
        (x - t.center[0]).abs() <= t.size[0] / 2.0 - margin
            && (y - t.center[1]).abs() <= t.size[1] / 2.0 - margin
    };
    (MIN_RADIUS..=MAX_RADIUS).contains(&r)
        && bearing.abs() <= MAX_BEARING
        && on_table(xy[0], xy[1])
        && on_table(xy[0] - CARRY_BACK, xy[1])
}

/// A valid ball place (x, y in the world) drawn from `seed`, deterministic; uniform over the
/// valid area. Falls back to the scene's own ball place if the table leaves no valid area.
pub fn random_ball_place(scene: &SceneConfig, seed: u64) -> [f64; 2] {
    let mut rng = SmallRng::seed_from_u64(seed);
    for _ in 0..10_000 {
        let r = rng
            .random_range(MIN_RADIUS * MIN_RADIUS..=MAX_RADIUS * MAX_RADIUS)
            .sqrt();
        let bearing = rng.random_range(-MAX_BEARING..=MAX_BEARING);
        let xy = [
            scene.base_xyz[0] + r * bearing.cos(),
            scene.base_xyz[1] + r * bearing.sin(),
        ];
        if is_valid_place(scene, xy) {
            return xy;
        }
    }
    scene.ball.position
}

/// The extreme valid places: nearest and farthest radius, at the widest valid bearing each side.
pub fn corners(scene: &SceneConfig) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for r in [MIN_RADIUS, MAX_RADIUS] {
        for sign in [-1.0, 1.0] {
            // Widest bearing that is still valid at this radius, found by bisection.
            let at = |b: f64| {
                [
                    scene.base_xyz[0] + r * b.cos(),
                    scene.base_xyz[1] + sign * r * b.sin(),
                ]
            };
            let (mut lo, mut hi) = (0.0, MAX_BEARING);
            if is_valid_place(scene, at(hi)) {
                lo = hi;
            } else {
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if is_valid_place(scene, at(mid)) {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
            }
            if is_valid_place(scene, at(lo)) {
                out.push(at(lo));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn places_are_deterministic_and_valid() {
        let scene = SceneConfig::default();
        let mut spread = (f64::MAX, f64::MIN);
        for seed in 0..500 {
            let xy = random_ball_place(&scene, seed);
            assert_eq!(xy, random_ball_place(&scene, seed));
            assert!(is_valid_place(&scene, xy), "seed {seed}: {xy:?}");
            spread = (spread.0.min(xy[1]), spread.1.max(xy[1]));
        }
        assert!(
            spread.0 < -0.3 && spread.1 > 0.3,
            "places should cover the table's width: {spread:?}"
        );
    }

    #[test]
    fn corners_are_valid_and_the_table_edge_is_not() {
        let scene = SceneConfig::default();
        let c = corners(&scene);
        assert_eq!(c.len(), 4);
        assert!(c.iter().all(|&xy| is_valid_place(&scene, xy)));
        let edge = scene.table.center[0] - scene.table.size[0] / 2.0;
        assert!(!is_valid_place(&scene, [edge + 0.05, 0.0]));
    }
}
