//! The mapping's tests: anchor, scale, clamp, clutch, reliability, prediction, modes.

use super::*;

/// A hand estimate in motion (not at rest) at `p`, turned `yaw_deg` about the vertical.
fn hand(t: f64, p: [f64; 3], yaw_deg: f64) -> HandEstimate {
    HandEstimate {
        position: Vector3::from(p),
        orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians()),
        still: false,
        calibrated: true,
        ..HandEstimate::at_start(t)
    }
}

fn teleop() -> Teleop {
    let config = MappingConfig {
        smoothing_tau: 0.0,
        ..MappingConfig::default()
    };
    Teleop::new(config, Pose::translation(0.4, 0.0, 0.2))
}

#[test]
fn start_maps_to_home_and_motion_is_scaled() {
    let mut t = Teleop::new(
        MappingConfig {
            translation_scale: 2.0,
            smoothing_tau: 0.0,
            ..MappingConfig::default()
        },
        Pose::translation(0.4, 0.0, 0.2),
    );
    let out = t.update(&hand(0.0, [1.0, 1.0, 1.0], 0.0), false);
    assert!((out.base_from_tool.translation.vector - Vector3::new(0.4, 0.0, 0.2)).norm() < 1e-12);
    let out = t.update(&hand(0.1, [1.05, 1.0, 0.98], 30.0), false);
    assert!((out.base_from_tool.translation.vector - Vector3::new(0.5, 0.0, 0.16)).norm() < 1e-12);
    let yaw = out.base_from_tool.rotation.euler_angles().2;
    assert!((yaw - 30f64.to_radians()).abs() < 1e-9);
}

#[test]
fn the_workspace_clamps_the_target() {
    let mut t = teleop();
    t.update(&hand(0.0, [0.0; 3], 0.0), false);
    let out = t.update(&hand(0.1, [5.0, 0.0, -3.0], 0.0), false);
    assert!(out.clamped);
    let why = out.interventions();
    assert_eq!(why.len(), 1);
    assert_eq!(why[0].kind, InterventionKind::Workspace);
    assert!((out.clamped_by - (4.55f64.powi(2) + 2.77f64.powi(2)).sqrt()).abs() < 1e-9);
    let p = out.base_from_tool.translation.vector;
    assert!((p.x - 0.85).abs() < 1e-12 && (p.z + 0.03).abs() < 1e-12);
}

#[test]
fn the_clutch_holds_and_re_centres() {
    let mut t = teleop();
    t.update(&hand(0.0, [0.0; 3], 0.0), false);
    let moved = t
        .update(&hand(0.1, [0.1, 0.0, 0.0], 0.0), false)
        .base_from_tool;
    // Clutched: the hand goes back to the start, the target stays.
    for i in 0..5 {
        let out = t.update(
            &hand(0.2 + 0.1 * i as f64, [0.1 - 0.02 * i as f64, 0.0, 0.0], 0.0),
            true,
        );
        assert!(out.clutched);
        assert_eq!(out.base_from_tool, moved);
    }
    // Released at the start position: moving 5 cm now moves the target 5 cm from where it held.
    t.update(&hand(1.0, [0.0; 3], 0.0), false);
    let out = t.update(&hand(1.1, [0.05, 0.0, 0.0], 0.0), false);
    assert!(
        (out.base_from_tool.translation.vector
            - (moved.translation.vector + Vector3::new(0.05, 0.0, 0.0)))
        .norm()
            < 1e-12
    );
}

#[test]
fn an_unreliable_position_holds_the_target_and_says_so_until_it_is_reliable_again() {
    let mut t = teleop();
    t.update(&hand(0.0, [0.0; 3], 0.0), false);
    let moved = t
        .update(&hand(0.1, [0.1, 0.0, 0.0], 0.0), false)
        .base_from_tool;
    // The estimate runs off while unreliable: the target does not follow.
    for i in 0..5 {
        let lost = HandEstimate {
            position_reliable: false,
            ..hand(0.2 + 0.1 * i as f64, [0.1 + 3.0 * i as f64, 0.0, 0.0], 0.0)
        };
        let out = t.update(&lost, false);
        assert!(out.unreliable && !out.clutched);
        assert_eq!(out.base_from_tool, moved);
        let why = out.interventions();
        assert_eq!(why.len(), 1);
        assert_eq!(why[0].kind, InterventionKind::PositionUnreliable);
        assert_eq!(why[0].scale, 0.0);
    }
    // Reliable again (re-anchored wherever the estimate now is): only motion from here on
    // moves the target.
    t.update(&hand(1.0, [7.0, 0.0, 0.0], 0.0), false);
    let out = t.update(&hand(1.1, [7.05, 0.0, 0.0], 0.0), false);
    assert!(!out.unreliable);
    let step = out.base_from_tool.translation.vector - moved.translation.vector;
    assert!(
        (step - Vector3::new(0.05, 0.0, 0.0)).norm() < 1e-12,
        "{step:?}"
    );
}
#[test]
fn a_clutch_released_after_the_hand_moved_20_cm_leaves_no_step() {
    let mut t = teleop();
    t.update(&hand(0.0, [0.0; 3], 0.0), false);
    let held = t.update(&hand(0.1, [0.0; 3], 0.0), false).base_from_tool;
    for i in 0..20 {
        t.update(
            &hand(0.2 + 0.01 * i as f64, [0.01 * i as f64, 0.0, 0.0], 0.0),
            true,
        );
    }
    // Released 20 cm from where the clutch engaged: the target stays, then follows the
    // hand's motion from here.
    let out = t.update(&hand(0.5, [0.2, 0.0, 0.0], 0.0), false);
    assert_eq!(out.base_from_tool, held);
    let out = t.update(&hand(0.6, [0.21, 0.0, 0.0], 0.0), false);
    let moved = out.base_from_tool.translation.vector - held.translation.vector;
    assert!((moved - Vector3::new(0.01, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn a_takeover_restarts_from_where_the_arm_was_held() {
    let mut t = teleop();
    t.update(&hand(0.0, [0.0; 3], 0.0), false);
    t.update(&hand(0.1, [0.1, 0.0, 0.0], 0.0), false);
    let held = Pose::translation(0.45, 0.05, 0.2);
    t.reanchor(held);
    // The hand is elsewhere now: the target starts from the held pose regardless.
    let out = t.update(&hand(0.2, [0.3, 0.2, 0.0], 0.0), false);
    assert_eq!(out.base_from_tool, held);
}

/// A hand moving at a steady 0.3 m/s along x, its velocity estimated exactly.
fn moving(t: f64) -> HandEstimate {
    HandEstimate {
        velocity: Vector3::new(0.3, 0.0, 0.0),
        still: false,
        ..hand(t, [0.3 * t, 0.0, 0.0], 0.0)
    }
}

fn predicting(predict: Prediction, smoothing_tau: f64) -> Teleop {
    let config = MappingConfig {
        smoothing_tau,
        predict,
        ..MappingConfig::default()
    };
    Teleop::new(config, Pose::translation(0.4, 0.0, 0.2))
}

/// How far behind the hand's displacement the target is after 1 s at steady speed, from
/// rest (m).
fn lag(t: &mut Teleop) -> f64 {
    let mut out = t.update(&hand(0.0, [0.0; 3], 0.0), false);
    for i in 1..=100 {
        out = t.update(&moving(i as f64 * 0.01), false);
    }
    0.3 - (out.base_from_tool.translation.x - 0.4)
}

#[test]
fn prediction_takes_back_the_smoothings_lag_at_steady_speed() {
    // A first-order low-pass lags a ramp by its time constant: 30 ms at 0.3 m/s is 9 mm.
    let off = lag(&mut predicting(Prediction::Off, 0.03));
    assert!((off - 0.009).abs() < 1e-3, "{off}");
    let auto = lag(&mut predicting(Prediction::Auto, 0.03));
    assert!(auto.abs() < 1e-3, "{auto}");
    // A fixed lead runs ahead by what exceeds the lag.
    let ahead = lag(&mut predicting(Prediction::Lead(0.05), 0.03));
    assert!((ahead + 0.3 * 0.02).abs() < 1e-3, "{ahead}");
    // Without smoothing, a lead is exactly v · lead ahead of the hand.
    let exact = lag(&mut predicting(Prediction::Lead(0.05), 0.0));
    assert!((exact + 0.015).abs() < 1e-9, "{exact}");
}

#[test]
fn auto_leads_by_the_smoothing_plus_the_estimates_age_capped() {
    let t = predicting(Prediction::Auto, 0.03);
    let h = moving(1.0);
    assert!((t.lead(&h, 1.0) - 0.03).abs() < 1e-12);
    assert!((t.lead(&h, 1.004) - 0.034).abs() < 1e-12);
    assert!((t.lead(&h, 5.0) - (0.03 + MAX_PREDICTED_AGE_S)).abs() < 1e-12);
    // A clock that ran backwards is no age.
    assert!((t.lead(&h, 0.9) - 0.03).abs() < 1e-12);
    assert_eq!(predicting(Prediction::Off, 0.03).lead(&h, 2.0), 0.0);
}

#[test]
fn a_moving_hand_anchored_with_prediction_on_steps_nothing() {
    // The anchor is the extrapolated hand, so the first target is the tool's own pose.
    let mut t = predicting(Prediction::Lead(0.1), 0.0);
    let out = t.update(&moving(3.0), false);
    assert_eq!(out.base_from_tool, Pose::translation(0.4, 0.0, 0.2));
    assert!((out.lead - 0.1).abs() < 1e-12);
    let held = Pose::translation(0.45, 0.05, 0.2);
    t.reanchor(held);
    assert_eq!(t.update(&moving(3.1), false).base_from_tool, held);
}

#[test]
fn predict_parses_off_auto_and_a_bounded_lead() {
    assert_eq!(Prediction::parse("off").unwrap(), Prediction::Off);
    assert_eq!(Prediction::parse("auto").unwrap(), Prediction::Auto);
    assert_eq!(Prediction::parse("0.04").unwrap(), Prediction::Lead(0.04));
    for bad in ["-0.01", "0.5", "nan", "inf", "soon"] {
        assert!(Prediction::parse(bad).is_err(), "{bad}");
    }
    let config: MappingConfig = toml::from_str("predict = { lead = 0.03 }").unwrap();
    assert_eq!(config.predict, Prediction::Lead(0.03));
    let config: MappingConfig = toml::from_str("predict = \"auto\"").unwrap();
    assert_eq!(config.predict, Prediction::Auto);
    let bad: MappingConfig = toml::from_str("predict = { lead = 1.0 }").unwrap();
    assert!(bad.validate().is_err());
}

/// A hand at `p`, pitched by `pitch_deg` (fingers down) from level.
fn tilted(t: f64, p: [f64; 3], pitch_deg: f64) -> HandEstimate {
    HandEstimate {
        orientation: UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_deg.to_radians()),
        ..hand(t, p, 0.0)
    }
}

/// The same pose to rounding (the low-pass's arithmetic, not motion).
fn same(a: &Pose, b: &Pose) -> bool {
    (a.translation.vector - b.translation.vector).norm() < 1e-12
        && a.rotation.angle_to(&b.rotation) < 1e-9
}

fn rate_teleop() -> Teleop {
    let config = MappingConfig {
        mode: TeleopMode::Rate,
        ..MappingConfig::default()
    };
    Teleop::new(config, Pose::translation(0.4, 0.0, 0.2))
}

#[test]
fn in_rate_mode_a_tilt_drives_the_tool_and_neutral_stops_it_within_0_2_s() {
    let mut t = rate_teleop();
    let start = Vector3::new(0.4, 0.0, 0.2);
    // The first pose is the neutral; 1 s pitched 13° (5° past the band: 5 cm/s), then back.
    let mut ticks = Vec::new();
    for i in 0..=300 {
        let time = i as f64 * 0.01;
        let pitch = if (0.5..1.5).contains(&time) {
            13.0
        } else {
            0.0
        };
        let out = t.update(&tilted(time, [0.0; 3], pitch), false);
        assert_eq!(out.mode, TeleopMode::Rate);
        ticks.push((time, out.base_from_tool.translation.vector));
    }
    let at = |s: f64| ticks[(s * 100.0).round() as usize].1;
    // 1 s at 5 cm/s forward, the tool's orientation held.
    let moved = at(3.0) - start;
    assert!(
        (moved.x - 0.05).abs() < 1e-3 && moved.yz().norm() < 1e-12,
        "{moved}"
    );
    // Steady speed within the hold is the law's (the 30 ms smoothing has settled by 1.2 s).
    assert!(((at(1.3) - at(1.2)).x / 0.1 - 0.05).abs() < 1e-4);
    // Back to neutral at 1.5 s: under 1 mm/s from 0.2 s on.
    let speed = |s: f64| (at(s + 0.01) - at(s)).norm() / 0.01;
    assert!(speed(1.7) < 1e-3, "{} m/s", speed(1.7));
    // Within the dead band nothing moves at all.
    assert!((at(0.4) - start).norm() < 1e-12);
}

#[test]
fn rate_mode_reads_no_position_so_drift_and_unreliability_move_nothing() {
    let mut t = rate_teleop();
    let start = t.update(&tilted(0.0, [0.0; 3], 0.0), false).base_from_tool;
    for i in 1..200 {
        let mut h = tilted(i as f64 * 0.01, [0.3 * i as f64, f64::NAN, 0.0], 5.0);
        h.position_reliable = false;
        let out = t.update(&h, false);
        assert!(!out.unreliable && out.interventions().is_empty());
        assert!(
            same(&out.base_from_tool, &start),
            "{:?}",
            out.base_from_tool
        );
    }
}

#[test]
fn a_mode_switch_moves_nothing_and_the_wall_winds_nothing_up() {
    let mut t = teleop();
    t.update(&hand(0.0, [0.0; 3], 0.0), false);
    let held = t
        .update(&hand(0.1, [0.05, 0.0, 0.0], 20.0), false)
        .base_from_tool;
    // Into rate mode with the hand turned 20° and tilted: that pose is the neutral.
    t.set_mode(TeleopMode::Rate);
    assert_eq!(t.mode(), TeleopMode::Rate);
    let out = t.update(&hand(0.2, [0.05, 0.0, 0.0], 20.0), false);
    assert!(same(&out.base_from_tool, &held));
    // Pitched 30° for 20 s: 12 cm/s forward into the box's edge (x 0.85), clamped there.
    let mut turned = hand(0.3, [0.0; 3], 20.0);
    let pitch = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 30f64.to_radians());
    turned.orientation = pitch * turned.orientation;
    let mut out = t.update(&turned, false);
    for i in 0..2000 {
        turned.t = 0.3 + 0.01 * i as f64;
        out = t.update(&turned, false);
    }
    assert!(out.clamped && (out.base_from_tool.translation.x - 0.85).abs() < 1e-9);
    assert!((out.velocity.norm() - 0.12).abs() < 1e-9);
    // Pitched back the other way: it leaves the wall at once.
    turned.orientation = pitch.inverse() * hand(0.0, [0.0; 3], 20.0).orientation;
    turned.t += 0.5;
    let back = t.update(&turned, false).base_from_tool;
    assert!(back.translation.x < 0.85 - 1e-3, "{}", back.translation.x);
    // And back to position mode: the switch moves nothing there either.
    t.set_mode(TeleopMode::Position);
    turned.t += 0.01;
    assert!(same(&t.update(&turned, false).base_from_tool, &back));
}

#[test]
fn what_a_rest_corrects_is_absorbed_not_played_out_as_motion() {
    let mut t = teleop();
    t.update(&hand(0.0, [0.0; 3], 0.0), false);
    let reached = t
        .update(&hand(1.0, [0.10, 0.0, 0.0], 0.0), false)
        .base_from_tool;
    // At rest the estimator takes back 3 cm of drift and re-levels: the target holds.
    for i in 1..=50 {
        let mut h = hand(
            1.0 + 0.01 * i as f64,
            [0.10 - 0.0006 * i as f64, 0.0, 0.0],
            0.0,
        );
        h.still = true;
        let out = t.update(&h, false);
        assert!(out.resting && out.interventions().is_empty());
        assert!(same(&out.base_from_tool, &reached));
    }
    // Moving again from the corrected 7 cm: the target follows the motion, less a tenth of it
    // paid back of the 3 cm held at the rest.
    t.update(&hand(1.6, [0.07, 0.0, 0.0], 0.0), false);
    let out = t.update(&hand(1.7, [0.12, 0.0, 0.0], 0.0), false);
    let moved = out.base_from_tool.translation.vector - reached.translation.vector;
    assert!(
        (moved - Vector3::new(0.045, 0.0, 0.0)).norm() < 1e-12,
        "{moved}"
    );
    // After 25 cm more the 3 cm are paid back: the target is where the hand maps to again.
    for i in 1..=25 {
        let x = 0.12 + 0.01 * i as f64;
        t.update(&hand(1.7 + 0.01 * i as f64, [x, 0.0, 0.0], 0.0), false);
    }
    let out = t.update(&hand(2.0, [0.37, 0.0, 0.0], 0.0), false);
    let x = out.base_from_tool.translation.x;
    assert!((x - (0.4 + 0.37)).abs() < 1e-9, "{x}");
    // Without the hold (recordings made before it), the correction is played out.
    let mut old = Teleop::new(
        MappingConfig {
            hold_at_rest: false,
            smoothing_tau: 0.0,
            ..MappingConfig::default()
        },
        Pose::translation(0.4, 0.0, 0.2),
    );
    old.update(&hand(0.0, [0.0; 3], 0.0), false);
    let mut h = hand(1.0, [0.07, 0.0, 0.0], 0.0);
    h.still = true;
    assert!((old.update(&h, false).base_from_tool.translation.x - 0.47).abs() < 1e-12);
}
