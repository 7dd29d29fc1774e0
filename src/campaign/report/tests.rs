use super::*;

#[test]
fn the_wilson_interval_matches_its_textbook_values() {
    let r = Rate::new(10, 10);
    assert!(
        (r.ci95[0] - 0.7225).abs() < 1e-3 && r.ci95[1] == 1.0,
        "{r:?}"
    );
    let r = Rate::new(0, 10);
    assert!(
        r.ci95[0] == 0.0 && (r.ci95[1] - 0.2775).abs() < 1e-3,
        "{r:?}"
    );
    let r = Rate::new(50, 100);
    assert!((r.ci95[0] - 0.4038).abs() < 1e-3 && (r.ci95[1] - 0.5962).abs() < 1e-3);
    assert_eq!(Rate::new(0, 0).ci95, [0.0, 1.0]);
}

fn rate(number: f64, k: usize, n: usize) -> ValueRate {
    ValueRate {
        value: number.to_string(),
        number: Some(number),
        rate: Rate::new(k, n),
        time_to_grasp_median: None,
        target_path_median: None,
        phantom_path_median: None,
        interventions_mean: 0.0,
    }
}

#[test]
fn the_margin_is_the_run_of_holding_values_around_the_best() {
    let v = [
        rate(0.1, 0, 10),
        rate(0.2, 5, 10),
        rate(0.4, 9, 10),
        rate(0.6, 10, 10),
        rate(0.8, 10, 10),
    ];
    assert_eq!(holds_over(&v), Some([0.4, 0.8]));
    let v = [rate(0.1, 0, 10), rate(0.2, 5, 10)];
    assert_eq!(holds_over(&v), None);
}

fn result(mass: f64, friction: f64, seed: u64, success: bool) -> TrialResult {
    use crate::campaign::trial::{GloveTrial, TrialInput};
    let mut t = Trial::new(
        format!("{mass}-{friction}-{seed}"),
        "assist6",
        TrialInput::Glove,
    );
    t.ball_mass = Some(mass);
    t.ball_friction = Some(friction);
    t.glove = Some(GloveTrial {
        profile: "imu6".into(),
        estimator: crate::estimate::EstimatorKind::Full,
        noise_seed: seed,
        calibrated: true,
        conditions: crate::session::GloveConditions::default(),
        user: Default::default(),
        mode: Default::default(),
        closed_loop: false,
        aim: None,
        scale: None,
        assist: 0.0,
    });
    TrialResult {
        id: t.id.clone(),
        trial: t,
        success,
        error: None,
        // Heavier and later; a failure grasped too, late, then dropped.
        time_to_grasp: Some(if success { 10.0 + mass } else { 20.0 }),
        max_lift: 0.0,
        max_hold: 0.0,
        drops: usize::from(!success),
        max_slip: 0.0,
        world_sane: true,
        assist_goal_at_grip: None,
        target_path: Some(0.5 + friction + seed as f64),
        phantom_path: Some(0.01 * (1 + seed) as f64),
        interventions: seed as usize,
        sim_time: 0.0,
        wall_time: 0.0,
        digest: String::new(),
    }
}

#[test]
fn margins_hold_the_other_parameters_and_pool_only_the_seeds() {
    // A light ball holds at every friction; a heavy one only at the highest. Two seeds each.
    let mut results = Vec::new();
    for seed in 0..2 {
        for f in [0.05, 0.3, 0.8] {
            results.push(result(0.1, f, seed, true));
            results.push(result(2.0, f, seed, f > 0.5));
        }
    }
    let r = report(&results, 0, None);
    let friction: Vec<&Margin> = r
        .margins
        .iter()
        .filter(|m| m.parameter == "ball_friction")
        .collect();
    assert_eq!(friction.len(), 2, "{:?}", r.margins);
    assert_eq!(friction[0].given, ["ball_mass=0.1"]);
    assert_eq!(friction[0].holds_over, Some([0.05, 0.8]));
    assert_eq!(friction[1].given, ["ball_mass=2"]);
    assert_eq!(friction[1].holds_over, Some([0.8, 0.8]));
    assert_eq!(friction[1].values[0].rate.trials, 2, "the seeds are pooled");
    // Pooled over the masses, the low friction looks half as good as it is for light balls.
    let pooled = r
        .parameters
        .iter()
        .find(|p| p.name == "ball_friction")
        .unwrap();
    assert_eq!(pooled.values[0].rate.rate, 0.5);
    assert!(r.to_markdown().contains(
        "| ball_friction | ball_mass=2 | 0.05: 0/2 (–, 1.050 m, 0.015 m, 0.50), 0.3: 0/2 (–, 1.300 m, 0.015 m, 0.50), 0.8: 2/2 (12.00 s, 1.800 m, 0.015 m, 0.50) | 0.8 … 0.8 |"
    ));
}

#[test]
fn each_value_reports_the_time_to_grasp_of_its_successes_its_path_and_interventions() {
    let results: Vec<TrialResult> = (0..3)
        .flat_map(|seed| {
            [
                result(0.1, 0.8, seed, true),
                result(2.0, 0.8, seed, seed == 0),
            ]
        })
        .collect();
    let r = report(&results, 0, None);
    let mass = r.parameters.iter().find(|p| p.name == "ball_mass").unwrap();
    let (light, heavy) = (&mass.values[0], &mass.values[1]);
    // Every light trial succeeded at 10.1 s; of the heavy ones only seed 0, at 12 s: the
    // failures' late grasps do not count.
    assert_eq!(light.time_to_grasp_median, Some(10.1));
    assert_eq!(heavy.time_to_grasp_median, Some(12.0));
    // Paths 1.3, 2.3, 3.3 m per seed at each mass; interventions 0, 1, 2.
    assert!(
        (light.target_path_median.unwrap() - 2.3).abs() < 1e-12,
        "{light:?}"
    );
    assert!((heavy.interventions_mean - 1.0).abs() < 1e-12, "{heavy:?}");
    let text = r.to_markdown();
    assert!(
        text.contains("| 2 | 1/3 = 33.3 % [6.1, 79.2] | 12.00 s | 2.300 m | 0.020 m | 1.00 |"),
        "{text}"
    );
    let none = report(
        &[result(2.0, 0.8, 1, false), result(0.1, 0.8, 1, false)],
        0,
        None,
    );
    assert_eq!(none.parameters[0].values[0].time_to_grasp_median, None);
    assert_eq!(median(vec![3.0, 1.0]), Some(2.0));
}
