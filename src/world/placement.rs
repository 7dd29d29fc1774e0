//! Random ball places within the reachable part of the table, for `demo --seed`: a
//! [`PlacementConfig`] sector (the scene's, or the robot's own from [`super::workspace`]),
//! where the table leaves room for the carry.

use rand::{Rng, SeedableRng, rngs::SmallRng};

use super::WorldError;
use super::workspace::reachable_placement;
use super::{PlacementConfig, SceneConfig};
use crate::robot::Robot;
use crate::scenario::Scenario;

/// The placement for `robot` in `scene` performing `scenario`: the scene's `[placement]` when
/// it sets one, else the sector the robot can perform the scenario over (sampled with its IK;
/// a fraction of a second).
pub fn placement_for(
    robot: &Robot,
    scene: &SceneConfig,
    scenario: &Scenario,
) -> Result<PlacementConfig, WorldError> {
    if let Some(p) = &scene.placement {
        return Ok(p.clone());
    }
    reachable_placement(robot, scene, scenario).ok_or_else(|| WorldError::NoPlacement {
        robot: robot.model().name.clone(),
    })
}

/// The scenario carries the ball this far towards the base (−x) before setting it down, so a
/// place must leave that much table behind it.
pub const CARRY_BACK: f64 = 0.08;

/// Whether the ball can start at `xy` (world) and be carried back and set down on the table.
pub fn is_valid_place(scene: &SceneConfig, p: &PlacementConfig, xy: [f64; 2]) -> bool {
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
    (p.min_radius..=p.max_radius).contains(&r)
        && bearing.abs() <= p.max_bearing
        && on_table(xy[0], xy[1])
        && on_table(xy[0] - CARRY_BACK, xy[1])
}

/// A valid ball place (x, y in the world) drawn from `seed`, deterministic; uniform over the
/// valid area. Falls back to the scene's own ball place if the table leaves no valid area.
pub fn random_ball_place(scene: &SceneConfig, p: &PlacementConfig, seed: u64) -> [f64; 2] {
    let mut rng = SmallRng::seed_from_u64(seed);
    for _ in 0..10_000 {
        let r = rng
            .random_range(p.min_radius * p.min_radius..=p.max_radius * p.max_radius)
            .sqrt();
        let bearing = rng.random_range(-p.max_bearing..=p.max_bearing);
        let xy = [
            scene.base_xyz[0] + r * bearing.cos(),
            scene.base_xyz[1] + r * bearing.sin(),
        ];
        if is_valid_place(scene, p, xy) {
            return xy;
        }
    }
    scene.ball.position
}

/// The extreme valid places: nearest and farthest radius, at the widest valid bearing each side.
pub fn corners(scene: &SceneConfig, p: &PlacementConfig) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for r in [p.min_radius, p.max_radius] {
        for sign in [-1.0, 1.0] {
            // Widest bearing that is still valid at this radius, found by bisection.
            let at = |b: f64| {
                [
                    scene.base_xyz[0] + r * b.cos(),
                    scene.base_xyz[1] + sign * r * b.sin(),
                ]
            };
            let (mut lo, mut hi) = (0.0, p.max_bearing);
            if is_valid_place(scene, p, at(hi)) {
                lo = hi;
            } else {
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if is_valid_place(scene, p, at(mid)) {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
            }
            if is_valid_place(scene, p, at(lo)) {
                out.push(at(lo));
            }
        }
    }
    out
}

/// How far apart [`balls_beside`] puts the balls, along their arc (m): 5 cm between a 7 cm
/// ball's surfaces, nearer than a pointing hand's scatter makes them easy to tell apart.
pub const OTHER_BALL_SPACING: f64 = 0.12;

/// `n` places for other balls beside the scene's ball, alternately on its left and right,
/// each [`OTHER_BALL_SPACING`] further along the arc around the arm's base axis the ball lies
/// on: as far from the base as the ball, so as reachable.
pub fn balls_beside(scene: &SceneConfig, n: usize) -> Vec<[f64; 2]> {
    let [bx, by] = scene.ball.position;
    let (dx, dy) = (bx - scene.base_xyz[0], by - scene.base_xyz[1]);
    let r = dx.hypot(dy).max(OTHER_BALL_SPACING);
    let bearing = dy.atan2(dx);
    (1..=n)
        .map(|k| {
            let side = if k % 2 == 1 { 1.0 } else { -1.0 };
            let a = bearing + side * k.div_ceil(2) as f64 * OTHER_BALL_SPACING / r;
            [
                scene.base_xyz[0] + r * a.cos(),
                scene.base_xyz[1] + r * a.sin(),
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn places_are_deterministic_and_valid() {
        let scene = SceneConfig::default();
        let p = PlacementConfig::default();
        let mut spread = (f64::MAX, f64::MIN);
        for seed in 0..500 {
            let xy = random_ball_place(&scene, &p, seed);
            assert_eq!(xy, random_ball_place(&scene, &p, seed));
            assert!(is_valid_place(&scene, &p, xy), "seed {seed}: {xy:?}");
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
        let p = PlacementConfig::default();
        let c = corners(&scene, &p);
        assert_eq!(c.len(), 4);
        assert!(c.iter().all(|&xy| is_valid_place(&scene, &p, xy)));
        let edge = scene.table.center[0] - scene.table.size[0] / 2.0;
        assert!(!is_valid_place(&scene, &p, [edge + 0.05, 0.0]));
    }

    #[test]
    fn the_scene_sets_where_balls_go() {
        let mut scene = SceneConfig::default();
        let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
        let scenario = Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"));
        scene.placement = Some(PlacementConfig {
            min_radius: 0.40,
            max_radius: 0.45,
            max_bearing: 0.2,
        });
        let p = placement_for(&robot, &scene, &scenario).unwrap_or_else(|e| panic!("{e}"));
        for seed in 0..100 {
            let [x, y] = random_ball_place(&scene, &p, seed);
            let (dx, dy) = (x - scene.base_xyz[0], y - scene.base_xyz[1]);
            assert!(
                (0.40..=0.45).contains(&dx.hypot(dy)),
                "seed {seed}: {x}, {y}"
            );
            assert!(dy.atan2(dx).abs() <= 0.2);
        }
        scene.placement = Some(PlacementConfig {
            min_radius: 0.4,
            max_radius: 0.3,
            max_bearing: 0.2,
        });
        assert!(scene.validate().is_err());
    }

    #[test]
    fn other_balls_lie_beside_the_ball_as_far_from_the_base_and_apart() {
        let scene = SceneConfig::default();
        let others = balls_beside(&scene, 3);
        let r = |p: [f64; 2]| (p[0] - scene.base_xyz[0]).hypot(p[1] - scene.base_xyz[1]);
        let all: Vec<[f64; 2]> = std::iter::once(scene.ball.position).chain(others).collect();
        for (i, a) in all.iter().enumerate() {
            assert!((r(*a) - r(scene.ball.position)).abs() < 1e-12);
            for b in &all[i + 1..] {
                assert!((a[0] - b[0]).hypot(a[1] - b[1]) > 0.1, "{a:?} {b:?}");
            }
        }
        let mut with = scene.clone();
        with.other_balls = all[1..].to_vec();
        with.validate().unwrap();
    }
}
