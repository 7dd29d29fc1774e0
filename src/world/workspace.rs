//! Where a robot can perform the scenario over the table: the ball placement `demo --seed`
//! draws from when the scene file sets none, sampled once with the session's own IK.
//!
//! A ball place is reachable when the whole scenario anchored there (approach, grasp, lift,
//! carry, set-down, the way home) can be tracked from the home pose by the tracking IK
//! ([`IkOptions::tracking`]: one branch, no restarts), every sample converged and away from a
//! singularity. The placement is the largest sector of reachable places: the radii reachable
//! straight ahead, then the widest bearing over which the near, middle and far radius stay
//! reachable on both sides.
//!
//! Why the scenario and not just the grasp pose: an iiwa-like arm reaches a ball 0.45 m out,
//! but not the carry 8 cm back towards its base with the tool pointing down (its elbow limit
//! keeps the wrist 0.4 m from the shoulder): 464 of 1400 ticks went unreachable there.

use nalgebra::{DMatrix, Vector3};
use rayon::prelude::*;

use super::{PlacementConfig, SceneConfig};
use crate::robot::{IkOptions, IkSolver, Pose, Robot};
use crate::scenario::{Scenario, ScriptedDriver};

/// Radii tried straight ahead (m): from this…
const MIN_RADIUS: f64 = 0.10;
/// …to this, in steps of…
const MAX_RADIUS: f64 = 1.60;
/// …this.
const RADIUS_STEP: f64 = 0.02;
/// Bearings tried (rad), in steps of this up to π/2.
const BEARING_STEP: f64 = 0.05;
/// Samples of the scenario's tool path per second.
const SAMPLES_PER_S: f64 = 4.0;
/// Smallest singular value of the position Jacobian (m/rad) a sample may have: below it the
/// arm is near a singularity (stretched out, or the wrist over the shoulder), where tracking
/// needs large joint speeds. assist6 stretched out straight ahead has 0.04 at its last
/// reachable radius; at its working radii 0.15–0.4.
const MIN_POSITION_SINGULAR: f64 = 0.10;

/// The reachable placement for `robot` in `scene` performing `scenario`, or `None` when no
/// radius straight ahead is reachable.
pub fn reachable_placement(
    robot: &Robot,
    scene: &SceneConfig,
    scenario: &Scenario,
) -> Option<PlacementConfig> {
    let probe = Probe::new(robot, scene, scenario);
    let steps = ((MAX_RADIUS - MIN_RADIUS) / RADIUS_STEP).round() as usize;
    let radii: Vec<f64> = (0..=steps)
        .map(|i| MIN_RADIUS + i as f64 * RADIUS_STEP)
        .collect();
    // Each place is probed on its own, so the probes share the cores: the answer is the
    // sequential one, in about half the time on two (the probe was most of `demo`'s set-up).
    let ok: Vec<bool> = radii.par_iter().map(|&r| probe.reachable(r, 0.0)).collect();
    // The longest run of reachable radii.
    let (mut best, mut start) = (None::<(usize, usize)>, None);
    for (i, &good) in ok.iter().chain([&false]).enumerate() {
        match (good, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| i - s > b - a + 1) {
                    best = Some((s, i - 1));
                }
                start = None;
            }
            _ => {}
        }
    }
    let (a, b) = best?;
    let (min_radius, max_radius) = (radii[a], radii[b]);
    if max_radius <= min_radius {
        return None;
    }
    let mid = 0.5 * (min_radius + max_radius);
    let mut max_bearing = 0.0;
    let bearings = (std::f64::consts::FRAC_PI_2 / BEARING_STEP).floor() as usize;
    for k in 1..=bearings {
        let bearing = k as f64 * BEARING_STEP;
        let all = [min_radius, mid, max_radius]
            .par_iter()
            .flat_map(|&r| [(r, bearing), (r, -bearing)])
            .all(|(r, b)| probe.reachable(r, b));
        if !all {
            break;
        }
        max_bearing = bearing;
    }
    Some(PlacementConfig {
        min_radius,
        max_radius,
        max_bearing,
    })
}

/// The scenario's tool path for a ball place, tracked by the session's IK.
struct Probe<'a> {
    robot: &'a Robot,
    scene: &'a SceneConfig,
    scenario: &'a Scenario,
    solver: IkSolver,
    world_from_base: Pose,
}

impl<'a> Probe<'a> {
    fn new(robot: &'a Robot, scene: &'a SceneConfig, scenario: &'a Scenario) -> Self {
        Self {
            robot,
            scene,
            scenario,
            solver: IkSolver::new(robot.chain.clone(), IkOptions::tracking()),
            world_from_base: scene.world_from_base(),
        }
    }

    /// Whether the scenario anchored at `radius`, `bearing` from the base axis can be tracked.
    fn reachable(&self, radius: f64, bearing: f64) -> bool {
        let base = self.scene.base_xyz;
        let table_top = self.scene.table.center[2] + self.scene.table.size[2] / 2.0;
        let anchor = Vector3::new(
            base[0] + radius * bearing.cos(),
            base[1] + radius * bearing.sin(),
            table_top + self.scene.ball.radius,
        );
        let home = self.robot.chain.forward(&self.robot.config.home);
        let driver =
            ScriptedDriver::new(self.scenario.clone(), anchor, self.world_from_base * home);
        let base_from_world = self.world_from_base.inverse();
        let n = (self.scenario.duration() * SAMPLES_PER_S).ceil().max(1.0) as usize;
        let mut q = self.robot.config.home.clone();
        let mut jacobian = DMatrix::zeros(6, self.robot.chain.dof());
        (0..=n).all(|i| {
            let target = driver.sample(self.scenario.duration() * i as f64 / n as f64);
            let base_from_tool = base_from_world * target.world_from_tool;
            let s = self.solver.solve(&base_from_tool, &target.weights, &q);
            let converged = s.converged();
            q = s.q;
            converged && well_conditioned(self.robot, &q, &mut jacobian)
        })
    }
}

/// Whether the position Jacobian at `q` keeps every direction of motion within reach.
fn well_conditioned(robot: &Robot, q: &[f64], jacobian: &mut DMatrix<f64>) -> bool {
    robot.chain.forward_with_jacobian(q, jacobian);
    let position = jacobian.rows(0, 3).into_owned();
    position
        .singular_values()
        .iter()
        .all(|&s| s >= MIN_POSITION_SINGULAR)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assist6s_placement_is_near_its_hand_tuned_one() {
        let robot = Robot::default_arm().unwrap_or_else(|e| panic!("{e}"));
        let scenario = Scenario::default_scenario().unwrap_or_else(|e| panic!("{e}"));
        let p = reachable_placement(&robot, &SceneConfig::default(), &scenario)
            .unwrap_or_else(|| panic!("assist6 reaches nothing"));
        eprintln!("{p:?}");
        assert!(p.min_radius < 0.4 && p.max_radius > 0.55, "{p:?}");
        assert!(p.max_bearing >= 0.8, "{p:?}");
    }
}
