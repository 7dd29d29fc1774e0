//! Random ball places within the reachable part of the table, for `demo --seed`.

use rand::{Rng, SeedableRng, rngs::SmallRng};

use crate::world::SceneConfig;

/// The annulus around the arm's base where a top-down grasp, and the scenario's carry 8 cm
/// towards the base, stay inside the arm's workspace and on the table (m from the base axis).
pub const MIN_RADIUS: f64 = 0.36;
pub const MAX_RADIUS: f64 = 0.58;
/// Half-angle of the sector in front of the arm (rad).
pub const MAX_BEARING: f64 = 0.9;

/// A ball place (x, y in the world) drawn from `seed`, deterministic.
pub fn random_ball_place(scene: &SceneConfig, seed: u64) -> [f64; 2] {
    let mut rng = SmallRng::seed_from_u64(seed);
    // Uniform over the annular sector's area.
    let r2 = rng.random_range(MIN_RADIUS * MIN_RADIUS..=MAX_RADIUS * MAX_RADIUS);
    let bearing = rng.random_range(-MAX_BEARING..=MAX_BEARING);
    let r = r2.sqrt();
    [
        scene.base_xyz[0] + r * bearing.cos(),
        scene.base_xyz[1] + r * bearing.sin(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn places_are_deterministic_on_the_table_and_in_the_annulus() {
        let scene = SceneConfig::default();
        let t = &scene.table;
        for seed in 0..200 {
            let [x, y] = random_ball_place(&scene, seed);
            assert_eq!([x, y], random_ball_place(&scene, seed));
            let r = (x - scene.base_xyz[0]).hypot(y - scene.base_xyz[1]);
            assert!((MIN_RADIUS..=MAX_RADIUS).contains(&r));
            assert!((x - t.center[0]).abs() < t.size[0] / 2.0 - scene.ball.radius);
            assert!((y - t.center[1]).abs() < t.size[1] / 2.0 - scene.ball.radius);
        }
    }
}
